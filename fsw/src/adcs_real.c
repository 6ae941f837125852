/**
 * @file adcs_real.c
 * @brief atan2 of the floating-point variants (adcs_real.h) built from +, -, *, / only, so that host and target
 *        give the same bits: IEEE 754 rounds each of these operations identically everywhere (with
 *        -ffp-contract=off), while libm's atan2 / atan2f differ between glibc and newlib in the last bit.
 *        Compiled to an empty unit in the fixed-point variant (CORDIC there, adcs_real_fix.c).
 *
 * Method: with mn = min(|y|, |x|), mx = max(|y|, |x|): for mn < mx / 2, a = atan(mn / mx); otherwise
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

#if defined(ADCS_REAL_F64)
#define ATAN_NQ 13
/* Q(s), highest power first */
static const adcs_real_t atan_q[ATAN_NQ] = {
    (adcs_real_t)-0.0092157920470898591016, (adcs_real_t)0.025006503566489507529,
    (adcs_real_t)-0.038066536720573659072, (adcs_real_t)0.046280248685701532364,
    (adcs_real_t)-0.052400995079947131128, (adcs_real_t)0.058795784295824248582,
    (adcs_real_t)-0.066664356772359478186, (adcs_real_t)0.076922947125402844808,
    (adcs_real_t)-0.090909086203225222475, (adcs_real_t)0.11111111100917375127,
    (adcs_real_t)-0.14285714285599187982, (adcs_real_t)0.19999999999999487945, (adcs_real_t)-0.33333333333333332955};
#define ATAN_PIO4_HI 7.85398163397448278999e-01
#define ATAN_PIO4_LO 3.06161699786838301793e-17
#define ATAN_PIO2_HI 1.57079632679489655800e+00
#define ATAN_PIO2_LO 6.12323399573676603587e-17
#define ATAN_3PIO4_HI 2.35619449019234483700e+00
#define ATAN_3PIO4_LO 9.18485099360514843751e-17
#define ATAN_PI_HI 3.14159265358979311600e+00
#define ATAN_PI_LO 1.22464679914735320717e-16
#else
#define ATAN_NQ 6
static const adcs_real_t atan_q[ATAN_NQ] = {
    (adcs_real_t)0.04225685963021551939, (adcs_real_t)-0.082355057636362814052, (adcs_real_t)0.11006880681346317976,
    (adcs_real_t)-0.14279801095810956163, (adcs_real_t)0.19999875249782640675, (adcs_real_t)-0.33333332901484685444};
/* float heads (exact binary32 values) and the rest of the constant */
#define ATAN_PIO4_HI 7.85398185253143310547e-01
#define ATAN_PIO4_LO -2.18556950009312128182e-08
#define ATAN_PIO2_HI 1.57079637050628662109e+00
#define ATAN_PIO2_LO -4.37113900018624256365e-08
#define ATAN_3PIO4_HI 2.35619449615478515625e+00
#define ATAN_3PIO4_LO -5.96244022740301759061e-09
#define ATAN_PI_HI 3.14159274101257324219e+00
#define ATAN_PI_LO -8.74227800037248512729e-08
#endif

/* atan u for |u| <= 1/2: u + u s Q(s). */
static adcs_real_t atan_small(adcs_real_t u)
{
    const adcs_real_t s = adcs_mul(u, u);
    adcs_real_t q = atan_q[0];
    for (int k = 1; k < ATAN_NQ; ++k) {
        q = adcs_mac(q, s, atan_q[k]);
    }
    return adcs_mac(adcs_mul(u, s), q, u);
}

/* k pi/4 + r for k = 0..4 (the head first, then the tail: r is small against the head or of the other sign). */
static adcs_real_t add_kpio4(int32_t k, adcs_real_t r)
{
    static const adcs_real_t hi[5] = {(adcs_real_t)0, (adcs_real_t)ATAN_PIO4_HI, (adcs_real_t)ATAN_PIO2_HI,
                                      (adcs_real_t)ATAN_3PIO4_HI, (adcs_real_t)ATAN_PI_HI};
    static const adcs_real_t lo[5] = {(adcs_real_t)0, (adcs_real_t)ATAN_PIO4_LO, (adcs_real_t)ATAN_PIO2_LO,
                                      (adcs_real_t)ATAN_3PIO4_LO, (adcs_real_t)ATAN_PI_LO};
    return adcs_add(adcs_add(hi[k], r), lo[k]);
}

adcs_real_t adcs_atan2(adcs_real_t y, adcs_real_t x)
{
    const adcs_real_t ax = adcs_abs(x);
    const adcs_real_t ay = adcs_abs(y);
    const int32_t xneg = (signbit(x) != 0) ? (int32_t)1 : (int32_t)0; /* x < 0 or x = -0 */
    adcs_real_t r;
    if ((isnan(x) != 0) || (isnan(y) != 0)) {
        r = adcs_add(x, y); /* NaN in, NaN out */
    } else {
        /* |atan2| = k pi/4 + sgn a with a = atan of a reduced ratio: the quadrant, the octant (|y| > |x|) and the
         * reduction about 1 (t > tan(pi/8)) folded into one constant, added once */
        int32_t k;
        int32_t neg; /* 1: k pi/4 - a */
        adcs_real_t a;
        const int32_t swap = (ay > ax) ? (int32_t)1 : (int32_t)0;
        const adcs_real_t mn = (swap != 0) ? ax : ay;
        const adcs_real_t mx = (swap != 0) ? ay : ax;
        if (ax == ay) {
            k = 1; /* t = 1, also both infinite; atan2(+-0, +-0): 0 or pi below */
            a = (adcs_real_t)0;
            if (ax == (adcs_real_t)0) {
                k = 0;
            }
        } else if (isinf(mx) != 0) {
            k = 0; /* t = 0 */
            a = (adcs_real_t)0;
        } else if (mn >= adcs_mul((adcs_real_t)0.5, mx)) {
            /* u = (t - 1) / (t + 1) in [-1/3, 0) with t = mn / mx, from mn and mx: mn - mx is exact (Sterbenz) */
            k = 1;
            a = atan_small(adcs_div(adcs_sub(mn, mx), adcs_add(mn, mx)));
        } else {
            k = 0;
            a = atan_small(adcs_div(mn, mx)); /* t in [0, 1/2) */
        }
        /* atan t = k pi/4 + a; swap: pi/2 - that; x < 0: pi - that */
        neg = 0;
        if (swap != 0) {
            k = 2 - k;
            neg = 1;
        }
        if (xneg != 0) {
            k = 4 - k;
            neg = 1 - neg;
        }
        r = add_kpio4(k, (neg != 0) ? adcs_neg(a) : a);
    }
    if ((isnan(r) == 0) && (signbit(y) != 0)) {
        r = adcs_neg(r);
    }
    return r;
}

#else
/* ISO C forbids an empty translation unit. */
/* cppcheck-suppress misra-c2012-2.3 ; compile-time check, docs/deviations.md */
typedef int adcs_real_float_unused_t;
#endif /* !ADCS_REAL_FIX */
