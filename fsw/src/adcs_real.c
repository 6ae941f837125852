/**
 * @file adcs_real.c
 * @brief atan2, sin and cos of the floating-point variants (adcs_real.h) built from +, -, *, / only, so that host
 *        and target give the same bits: IEEE 754 rounds each of these operations identically everywhere (with
 *        -ffp-contract=off), while libm's atan2f, sinf, cosf differ between glibc and newlib in the last bit.
 *        Compiled to an empty unit in the fixed-point variant (CORDIC there, adcs_real_fix.c).
 *
 * sin / cos: k = round(x 2/pi) (by adding and removing 1.5 2^23 / 1.5 2^52), r = x - k pi/2 with pi/2 in three
 * parts (Cody-Waite; the first two short enough that k times them is exact for |k| < 2^12 in f32, 2^20 in f64) and
 * the rounding error of the middle subtraction carried, |r| <= ~pi/4; then sin r = r + r z S(z) or
 * cos r = 1 - z/2 + z^2 C(z), z = r^2, by the quadrant k mod 4. S and C are near-minimax (Chebyshev) fits on
 * [0, (pi/4)^2]: f32 4 and 3 coefficients (truncation 1.7e-11 and 7.6e-10), f64 7 and 6 (7.1e-21, 4.9e-19).
 * Domain |x| <= 6000 rad (f32), 1e6 rad (f64), NaN beyond (the flight's arguments are half rotation angles of
 * one step, at most 5 rad). Measured against sinl / cosl on 2.9 million values: f32 worst 1.53 ulp (9.1e-8),
 * f64 worst 1.52 ulp (1.7e-16); bound stated and tested: 2 ulp.
 *
 * atan2: with mn = min(|y|, |x|), mx = max(|y|, |x|): for mn < mx / 2, a = atan(mn / mx); otherwise
 * a = atan u, u = (mn - mx) / (mn + mx) in [-1/3, 0) (mn - mx exact, Sterbenz) and atan(mn / mx) = pi/4 + a. atan u
 * = u + u s Q(s), s = u^2 <= 1/4, Q the near-minimax (Chebyshev) fit of (atan(sqrt s) / sqrt s - 1) / s on
 * [0, 1/4]: 6 coefficients in f32 (truncation 1.1e-9 relative), 13 in f64 (9.4e-19 relative). The octant
 * (|y| > |x|: pi/2 - atan t) and the quadrant (x < 0: pi - that) fold into one k pi/4 +- a, k = 0..4, added once
 * as a head and a tail so that the constant adds no error of its own; the sign of y last.
 * Measured against long-double atan2l on 2.3 million points (test_adcs_real_float): f32 worst 1.64 ulp of the
 * result (2.4e-7 rad), f64 worst 1.82 ulp (4.0e-16 rad); bound stated and tested: 2 ulp.
 */
#include "adcs/adcs_real.h"

#if !defined(ADCS_REAL_FIX)

/* The constants of one variant. Polynomials highest power first, unused trailing entries 0. */
typedef struct {
    adcs_real_t atan_q[13]; /* (atan(sqrt s) / sqrt s - 1) / s on [0, 1/4] */
    int32_t n_atan;
    adcs_real_t kpio4_hi[5]; /* k pi/4 rounded to the format */
    adcs_real_t kpio4_lo[5]; /* k pi/4 - kpio4_hi[k] */
    adcs_real_t sin_s[7];    /* (sin(sqrt z) / sqrt z - 1) / z on [0, (pi/4)^2] */
    int32_t n_sin;
    adcs_real_t cos_c[6];    /* (cos(sqrt z) - 1 + z/2) / z^2 on [0, (pi/4)^2] */
    int32_t n_cos;
    adcs_real_t p1;          /* pi/2 = p1 + p2 + p3 (Cody-Waite): p1, p2 short, so k p1 and k p2 are exact */
    adcs_real_t p2;
    adcs_real_t p3;
    adcs_real_t two_over_pi;
    adcs_real_t round;       /* 1.5 2^(p-1): (t + round) - round is t rounded to an integer */
    adcs_real_t x_max;       /* [rad] domain of sin / cos: |k| below the exactness limit of k p1, k p2 */
} real_consts_t;

#if defined(ADCS_REAL_F64)
/* p1, p2 of 33 bits: exact k p1, k p2 for |k| < 2^20, x_max 1e6 rad */
static const real_consts_t rc = {
    /* atan: Q(s), 13 coefficients */
    {
        (adcs_real_t)-0.0092157920470898591016, (adcs_real_t)0.025006503566489507529,
        (adcs_real_t)-0.038066536720573659072, (adcs_real_t)0.046280248685701532364,
        (adcs_real_t)-0.052400995079947131128, (adcs_real_t)0.058795784295824248582,
        (adcs_real_t)-0.066664356772359478186, (adcs_real_t)0.076922947125402844808,
        (adcs_real_t)-0.090909086203225222475, (adcs_real_t)0.11111111100917375127,
        (adcs_real_t)-0.14285714285599187982, (adcs_real_t)0.19999999999999487945,
        (adcs_real_t)-0.33333333333333332955},
    13,
    /* k pi/4, k = 0..4: head (double) and tail */
    {
        (adcs_real_t)0, (adcs_real_t)7.85398163397448278999e-01, (adcs_real_t)1.57079632679489655800e+00,
        (adcs_real_t)2.35619449019234483700e+00, (adcs_real_t)3.14159265358979311600e+00},
    {
        (adcs_real_t)0, (adcs_real_t)3.06161699786838301793e-17, (adcs_real_t)6.12323399573676603587e-17,
        (adcs_real_t)9.18485099360514843751e-17, (adcs_real_t)1.22464679914735320717e-16},
    /* sin: S(z); cos: C(z) */
    {
        (adcs_real_t)-7.5866971177069179847e-13, (adcs_real_t)1.6058531618986146836e-10,
        (adcs_real_t)-2.5052106232447577328e-8, (adcs_real_t)2.7557319219339166518e-6,
        (adcs_real_t)-0.00019841269841265064947, (adcs_real_t)0.0083333333333333314921,
        (adcs_real_t)-0.16666666666666666666},
    7,
    {
        (adcs_real_t)-1.1382632425521718005e-11, (adcs_real_t)2.0876146268403197893e-9,
        (adcs_real_t)-2.7557317271729792882e-7, (adcs_real_t)0.000024801587298765687927,
        (adcs_real_t)-0.0013888888888887397237, (adcs_real_t)0.041666666666666665389},
    6,
    (adcs_real_t)1.57079632673412561417e+00, (adcs_real_t)6.07710050630396597660e-11,
    (adcs_real_t)2.02226624879595063154e-21, (adcs_real_t)6.36619772367581382433e-01,
    (adcs_real_t)6755399441055744.0, (adcs_real_t)1.0e6};
#else
/* p1, p2 of 12 bits: exact k p1, k p2 for |k| < 2^12, x_max 6000 rad */
static const real_consts_t rc = {
    /* atan: Q(s), 6 coefficients */
    {
        (adcs_real_t)0.04225685963021551939, (adcs_real_t)-0.082355057636362814052,
        (adcs_real_t)0.11006880681346317976, (adcs_real_t)-0.14279801095810956163,
        (adcs_real_t)0.19999875249782640675, (adcs_real_t)-0.33333332901484685444, (adcs_real_t)0, (adcs_real_t)0,
        (adcs_real_t)0, (adcs_real_t)0, (adcs_real_t)0, (adcs_real_t)0, (adcs_real_t)0},
    6,
    /* k pi/4, k = 0..4: head (float) and tail */
    {
        (adcs_real_t)0, (adcs_real_t)7.85398185253143310547e-01, (adcs_real_t)1.57079637050628662109e+00,
        (adcs_real_t)2.35619449615478515625e+00, (adcs_real_t)3.14159274101257324219e+00},
    {
        (adcs_real_t)0, (adcs_real_t)-2.18556950009312128182e-08, (adcs_real_t)-4.37113900018624256365e-08,
        (adcs_real_t)-5.96244022740301759061e-09, (adcs_real_t)-8.74227800037248512729e-08},
    /* sin: S(z); cos: C(z) */
    {
        (adcs_real_t)2.7249925803059792302e-6, (adcs_real_t)-0.00019840086735384845598,
        (adcs_real_t)0.0083333318747102087881, (adcs_real_t)-0.16666666663855289533, (adcs_real_t)0, (adcs_real_t)0,
        (adcs_real_t)0},
    4,
    {
        (adcs_real_t)0.000024547942085071572513, (adcs_real_t)-0.0013888303035894866037,
        (adcs_real_t)0.041666664659502206772, (adcs_real_t)0, (adcs_real_t)0, (adcs_real_t)0},
    3,
    (adcs_real_t)1.57080078125, (adcs_real_t)-4.453584551811218e-06, (adcs_real_t)-8.70551575271605315720e-10,
    (adcs_real_t)0.6366197466850281, (adcs_real_t)12582912.0, (adcs_real_t)6000.0};
#endif

/* atan u for |u| <= 1/2: u + u s Q(s). */
static adcs_real_t atan_small(adcs_real_t u)
{
    const adcs_real_t s = adcs_mul(u, u);
    adcs_real_t q = rc.atan_q[0];
    for (int32_t k = 1; k < rc.n_atan; ++k) {
        q = adcs_mac(q, s, rc.atan_q[k]);
    }
    return adcs_mac(adcs_mul(u, s), q, u);
}

/* k pi/4 + r for k = 0..4 (the head first, then the tail: r is small against the head or of the other sign). */
static adcs_real_t add_kpio4(int32_t k, adcs_real_t r)
{
    return adcs_add(adcs_add(rc.kpio4_hi[k], r), rc.kpio4_lo[k]);
}

/* atan(mn / mx) = k pi/4 + a for 0 <= mn <= mx (not NaN): a of the reduced ratio, k 0 or 1. */
static adcs_real_t atan_ratio(adcs_real_t mn, adcs_real_t mx, int32_t *k)
{
    adcs_real_t a;
    if (mn == mx) {
        /* t = 1, also both infinite; atan2(+-0, +-0): 0 here, 0 or pi by the caller */
        *k = (mx == (adcs_real_t)0) ? (int32_t)0 : (int32_t)1;
        a = (adcs_real_t)0;
    } else if (isinf(mx) != 0) {
        *k = 0; /* t = 0 */
        a = (adcs_real_t)0;
    } else if (mn >= adcs_mul((adcs_real_t)0.5, mx)) {
        /* u = (t - 1) / (t + 1) in [-1/3, 0) with t = mn / mx, from mn and mx: mn - mx is exact (Sterbenz) */
        *k = 1;
        a = atan_small(adcs_div(adcs_sub(mn, mx), adcs_add(mn, mx)));
    } else {
        *k = 0;
        a = atan_small(adcs_div(mn, mx)); /* t in [0, 1/2) */
    }
    return a;
}

adcs_real_t adcs_atan2(adcs_real_t y, adcs_real_t x)
{
    const adcs_real_t ax = adcs_abs(x);
    const adcs_real_t ay = adcs_abs(y);
    adcs_real_t r;
    if ((isnan(x) != 0) || (isnan(y) != 0)) {
        r = adcs_add(x, y); /* NaN in, NaN out */
    } else {
        /* |atan2| = k pi/4 +- a: the quadrant, the octant (|y| > |x|) and the reduction about 1 folded into one
         * constant, added once */
        const int32_t swap = (ay > ax) ? (int32_t)1 : (int32_t)0;
        int32_t k;
        const adcs_real_t a = atan_ratio((swap != 0) ? ax : ay, (swap != 0) ? ay : ax, &k);
        int32_t neg = 0; /* 1: k pi/4 - a */
        if (swap != 0) {
            k = 2 - k; /* pi/2 - atan t */
            neg = 1;
        }
        if (signbit(x) != 0) {
            k = 4 - k; /* x < 0 or x = -0: pi - that */
            neg = 1 - neg;
        }
        r = add_kpio4(k, (neg != 0) ? adcs_neg(a) : a);
        if (signbit(y) != 0) {
            r = adcs_neg(r);
        }
    }
    return r;
}

/* Horner sum of c[0..n-1] at z (highest power first). */
static adcs_real_t trig_poly(const adcs_real_t *c, int32_t n, adcs_real_t z)
{
    adcs_real_t p = c[0];
    for (int32_t k = 1; k < n; ++k) {
        p = adcs_mac(p, z, c[k]);
    }
    return p;
}

/* sin (which = 0) or cos (which = 1) of x: x = k pi/2 + r, |r| <= ~pi/4, then the kernel of quadrant k.
 * NaN for a non-finite x or |x| > rc.x_max (the reduction is exact below it; far beyond the flight's
 * arguments, which are half rotation angles of one step, |w| dt / 2 <= 5 rad with validated rates). */
static adcs_real_t trig(adcs_real_t x, uint32_t which)
{
    adcs_real_t out;
    if (!(adcs_abs(x) <= rc.x_max)) {
        out = adcs_sub(x, x); /* NaN: also for +-Inf */
        if (isnan(out) == 0) {
            out = adcs_div(out, out); /* 0/0: NaN for a finite x beyond the domain */
        }
    } else {
        const adcs_real_t kf = adcs_sub(adcs_add(adcs_mul(x, rc.two_over_pi), rc.round),
                                        rc.round);
        const uint32_t quad = ((uint32_t)(int32_t)kf + which) & 3U; /* |kf| < 2^20: exact conversion */
        /* r = x - k (P1 + P2 + P3): a = x - k P1 and b = k P2 are exact (k P1, k P2 exact products, Sterbenz);
         * y = a - b rounded and its rounding error e = (a - y) - b (exact, |a| >= |b| or a ~ b), so r is
         * y - (k P3 - e) with one rounding of its own */
        const adcs_real_t a = adcs_sub(x, adcs_mul(kf, rc.p1));
        const adcs_real_t b = adcs_mul(kf, rc.p2);
        const adcs_real_t y = adcs_sub(a, b);
        const adcs_real_t e = adcs_sub(adcs_sub(a, y), b);
        const adcs_real_t r = adcs_sub(y, adcs_sub(adcs_mul(kf, rc.p3), e));
        const adcs_real_t z = adcs_mul(r, r);
        if ((quad & 1U) == 0U) {
            out = adcs_mac(adcs_mul(r, z), trig_poly(rc.sin_s, rc.n_sin, z), r); /* sin r = r + r z S(z) */
        } else {
            /* cos r = 1 - z/2 + z^2 C(z) */
            out = adcs_add(adcs_sub((adcs_real_t)1, adcs_mul(z, (adcs_real_t)0.5)),
                           adcs_mul(adcs_mul(z, z), trig_poly(rc.cos_c, rc.n_cos, z)));
        }
        if ((quad & 2U) != 0U) {
            out = adcs_neg(out);
        }
    }
    return out;
}

adcs_real_t adcs_sin(adcs_real_t x) { return trig(x, 0U); }

adcs_real_t adcs_cos(adcs_real_t x) { return trig(x, 1U); }

#else
/* ISO C forbids an empty translation unit. */
/* cppcheck-suppress misra-c2012-2.3 ; compile-time check, docs/deviations.md */
typedef int adcs_real_float_unused_t;
#endif /* !ADCS_REAL_FIX */
