/**
 * @file adcs_real_fix.c
 * @brief Fixed-point primitives of ADCS_REAL_FIX (formats and error bounds in adcs_real_fix.h and
 *        docs/fixed-point.md). Integer operations only; every loop has a constant bound; 64-bit
 *        intermediates only (products are assembled from 32x32->64 partial products).
 *        Compiled to an empty unit in the floating-point variants.
 */
#include "adcs/adcs_real.h"

#if defined(ADCS_REAL_FIX)

/* The one piece of static storage of the fix core: a sticky saturation counter (the ARM Q flag of this
 * layer; docs/deviations.md). It is reset by adcs_fsw_init and read into the step output. */
static int32_t fix_sat_count = 0;

void adcs_fix_sat_note(void)
{
    if (fix_sat_count < INT32_MAX) {
        fix_sat_count = fix_sat_count + 1;
    }
}

int32_t adcs_num_sat_count(void) { return fix_sat_count; }

void adcs_num_sat_reset(void) { fix_sat_count = 0; }

#define FIX_M32 0xFFFFFFFFu
#define FIX_UMAX ((uint64_t)ADCS_FIX_MAX)

/* |a| as unsigned (INT64_MIN maps to 2^63). */
static uint64_t fix_mag(int64_t a)
{
    return (a < 0) ? ((uint64_t)0 - (uint64_t)a) : (uint64_t)a;
}

/* Signed result from a magnitude, saturating at ADCS_FIX_MAX. */
static int64_t fix_signed(uint64_t m, int neg)
{
    int64_t r;
    if (m > FIX_UMAX) {
        adcs_fix_sat_note();
        r = neg ? -ADCS_FIX_MAX : ADCS_FIX_MAX;
    } else {
        r = neg ? -(int64_t)m : (int64_t)m;
    }
    return r;
}

/* 64 x 64 -> 128 unsigned product as (hi, lo), from four 32 x 32 -> 64 partial products. */
static inline void fix_umul128(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo)
{
    const uint64_t al = a & FIX_M32;
    const uint64_t ah = a >> 32;
    const uint64_t bl = b & FIX_M32;
    const uint64_t bh = b >> 32;
    const uint64_t ll = al * bl;
    const uint64_t lh = al * bh;
    const uint64_t hl = ah * bl;
    const uint64_t hh = ah * bh;
    const uint64_t mid = (ll >> 32) + (lh & FIX_M32) + (hl & FIX_M32);
    *lo = (mid << 32) | (ll & FIX_M32);
    *hi = hh + (lh >> 32) + (hl >> 32) + (mid >> 32);
}

/* The full product (adcs_mul in adcs_real_fix.h takes the common case inline, with the same result). */
adcs_real_t adcs_fix_mul_full(adcs_real_t a, adcs_real_t b)
{
    const uint64_t ua = fix_mag(a);
    const uint64_t ub = fix_mag(b);
    if (((ua | ub) >> 63) != 0u) { /* only the NaN code has the magnitude 2^63 */
        return ADCS_FIX_NAN; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    const int neg = ((a < 0) != (b < 0)) ? (int)1 : (int)0;
    /* p = ua * ub < 2^126 from 32 x 32 -> 64 partial products (UMULL). round(p / 2^40) = (p + 2^39) >> 40
     * does not depend on the low 32 bits of p (2^39 is a multiple of 2^32), so only the partial sums from
     * bit 32 up are formed: mid = (p >> 32) mod 2^64 - hh 2^32 < 2^64 (ah, bh < 2^31). */
    const uint64_t al = ua & FIX_M32;
    const uint64_t ah = ua >> 32;
    const uint64_t bl = ub & FIX_M32;
    const uint64_t bh = ub >> 32;
    uint64_t mid = ((al * bl) >> 32) + (ah * bl);
    uint64_t hh = 0u;
    if (bh != 0u) { /* |b| >= 2^32: covariance-class values and small signals skip two products */
        mid = mid + (al * bh);
        hh = ah * bh;
    }
    uint64_t m = FIX_UMAX + 1u; /* the result is >= 2^63 when hh >= 2^39: saturates */
    if (hh < ((uint64_t)1 << 39)) {
        m = (hh << 24) + ((mid + 128u) >> 8);
    }
    return fix_signed(m, neg);
}

adcs_real_t adcs_fix_mac_full(adcs_real_t a, adcs_real_t b, adcs_real_t c)
{
    return adcs_add(adcs_mul(a, b), c);
}

/* Number of leading zero bits of x != 0: the CLZ instruction on ARMv7-M (GCC, Clang), else a binary search. */
#if defined(__GNUC__)
static inline unsigned fix_clz64(uint64_t x) { return (unsigned)__builtin_clzll(x); }
#else
static inline unsigned fix_clz64(uint64_t x)
{
    unsigned n = 0u;
    uint64_t v = x;
    for (unsigned w = 32u; w > 0u; w = w >> 1) { /* 32, 16, 8, 4, 2, 1 */
        const unsigned rs = 64u - w;
        if ((v >> rs) == 0u) {
            n = n + w;
            v = v << w;
        }
    }
    return n;
}
#endif

/* Knuth's test of a quotient digit estimate qh with remainder estimate rh (both may be up to 2 too big):
 * decrement while qh * vlo > rh * base + ulo and rh < base. Knuth (TAOCP 4.3.1, Algorithm D, step D3): at most
 * twice, and with the whole lower divisor digit vlo the result is the exact digit. */
static inline void fix_digit_fix(uint64_t *qh, uint64_t *rh, uint64_t vhi, uint64_t vlo, uint64_t ulo, unsigned bits)
{
    const uint64_t base = (uint64_t)1 << bits;
    for (int k = 0; k < 2; ++k) {
        if ((*rh < base) && ((*qh >= base) || ((*qh * vlo) > ((*rh << bits) | ulo)))) {
            *qh = *qh - 1u;
            *rh = *rh + vhi;
        }
    }
}

/* The same test for 16-bit digits in 32-bit registers (qh < 2^17, rh < 2^16 on entry). */
static inline uint32_t fix_digit_fix16(uint32_t qh, uint32_t rh, uint32_t vhi, uint32_t vlo, uint32_t ulo)
{
    uint32_t q = qh;
    uint32_t r = rh;
    for (int k = 0; k < 2; ++k) {
        if ((r < 0x10000u) && ((q >= 0x10000u) || ((q * vlo) > ((r << 16) | ulo)))) {
            q = q - 1u;
            r = r + vhi;
        }
    }
    return q;
}

/* u / v for u < v * 2^32 and v >= 2^31 (normalised): the 32-bit quotient and *r the remainder, with two
 * 32/32 divisions (UDIV) on 16-bit digits (Hacker's Delight, divlu). */
static inline uint32_t fix_div64_32(uint64_t u, uint32_t v, uint32_t *r)
{
    const uint32_t vn1 = v >> 16;
    const uint32_t vn0 = v & 0xFFFFu;
    const uint32_t un32 = (uint32_t)(u >> 32);
    const uint32_t un1 = (uint32_t)u >> 16;
    const uint32_t un0 = (uint32_t)u & 0xFFFFu;
    uint32_t q1 = un32 / vn1;
    q1 = fix_digit_fix16(q1, un32 - (q1 * vn1), vn1, vn0, un1);
    const uint32_t un21 = ((un32 << 16) | un1) - (q1 * v); /* < v: wraps to the exact value */
    uint32_t q0 = un21 / vn1;
    q0 = fix_digit_fix16(q0, un21 - (q0 * vn1), vn1, vn0, un0);
    *r = ((un21 << 16) | un0) - (q0 * v);
    return (q1 << 16) | q0;
}

/* (top * 2^32 + ulo) / v for top < v, v >= 2^63 (normalised): one 32-bit quotient digit, *rem the remainder. */
static uint32_t fix_div_digit(uint64_t top, uint32_t ulo, uint64_t v, uint64_t *rem)
{
    const uint32_t v1 = (uint32_t)(v >> 32);
    uint64_t qh;
    uint64_t rh;
    if ((uint32_t)(top >> 32) >= v1) { /* top < v: the high digits are equal, the digit estimate is base - 1 */
        qh = (uint64_t)FIX_M32;
        rh = top - (qh * (uint64_t)v1);
    } else {
        uint32_t r32;
        qh = (uint64_t)fix_div64_32(top, v1, &r32);
        rh = (uint64_t)r32;
    }
    fix_digit_fix(&qh, &rh, (uint64_t)v1, v & FIX_M32, (uint64_t)ulo, 32u);
    *rem = ((top << 32) | (uint64_t)ulo) - (qh * v); /* < v: wraps to the exact value */
    return (uint32_t)qh;
}

/* (nhi * 2^64 + nlo) / d for nhi < d (the quotient fits in 64 bits): Knuth's Algorithm D in base 2^32 after a
 * CLZ normalisation of d; *rem the remainder. */
static inline uint64_t fix_udiv128(uint64_t nhi, uint64_t nlo, uint64_t d, uint64_t *rem)
{
    const unsigned s = fix_clz64(d);
    const uint64_t v = d << s;
    const unsigned cs = 64u - s;
    const uint64_t spill = (s == 0u) ? 0u : (nlo >> cs);
    const uint64_t top = (nhi << s) | spill;
    const uint64_t lo = nlo << s;
    uint64_t r;
    const uint32_t q1 = fix_div_digit(top, (uint32_t)(lo >> 32), v, &r);
    const uint32_t q0 = fix_div_digit(r, (uint32_t)lo, v, &r);
    *rem = r >> s;
    return ((uint64_t)q1 << 32) | (uint64_t)q0;
}

adcs_real_t adcs_div(adcs_real_t a, adcs_real_t b)
{
    if ((a == ADCS_FIX_NAN) || (b == ADCS_FIX_NAN)) {
        return ADCS_FIX_NAN; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    const int sa = (a < 0) ? (int)1 : (int)0;
    const int sb = (b < 0) ? (int)1 : (int)0;
    const int neg = (sa != sb) ? (int)1 : (int)0;
    const uint64_t d = fix_mag(b);
    if (d == 0u) {
        adcs_fix_sat_note();
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return (a < 0) ? -ADCS_FIX_MAX : ((a > 0) ? ADCS_FIX_MAX : 0);
    }
    /* n = |a| * 2^40 as (nhi, nlo); a quotient of 64 bits or more saturates. */
    const uint64_t ua = fix_mag(a);
    const uint64_t nhi = ua >> (64u - (unsigned)ADCS_FIX_FRAC);
    const uint64_t nlo = ua << (unsigned)ADCS_FIX_FRAC;
    uint64_t rem = 0u;
    uint64_t q = 0u;
    int ovf = (nhi >= d) ? (int)1 : (int)0;
    if (ovf == 0) {
        q = fix_udiv128(nhi, nlo, d, &rem);
    }
    /* round to nearest: remainder >= d / 2 */
    if ((rem >= (d - rem)) && (ovf == 0)) {
        if (q == UINT64_MAX) {
            ovf = 1;
        } else {
            q = q + 1u;
        }
    }
    return fix_signed((ovf != 0) ? (FIX_UMAX + 1u) : q, neg);
}

/* floor(sqrt(m)) for m in [2^30, 2^32): integer Newton steps x = (x + m / x) / 2 (one UDIV each) from above. The
 * start, the tangent of sqrt at 2^31 plus 1.5, is above sqrt(m) (sqrt is concave) by at most 6.1 %; from any start
 * >= floor(sqrt(m)) the steps decrease until the first that does not, and the last x is floor(sqrt(m)); the error
 * goes 6.1 %, 0.18 %, 1.7e-6, and the fourth step finds no decrease (at most 8 are allowed). */
static uint32_t fix_isqrt32(uint32_t m)
{
    uint32_t x = 23172u + (m / 92682u); /* sqrt(2^31) / 2 + m / (2 sqrt(2^31)) + 1.5 */
    int done = 0;
    for (int i = 0; (i < 8) && (done == 0); ++i) {
        const uint32_t y = (x + (m / x)) >> 1; /* < 2^17 + 2^17 */
        if (y >= x) {
            done = 1;
        } else {
            x = y;
        }
    }
    return x;
}

/* One integer Newton step on n = ux * 2^40 (ux > 0): floor((r + n / r) / 2) from an estimate r within 2^-29
 * relative plus 1 of sqrt(n). T = ux * 2^k (k even, the largest with T < 2^64) has 63 or 64 bits and
 * sqrt(n) = sqrt(T) * 2^(20 - k/2). The 16-bit root s of the top word of T, S = s 2^16 + 2^16 - 1 (within 2^16
 * of sqrt(T) >= 2^31, and < 2^32), and one Newton step on 64/32 digits s1 = (S + T / S) / 2 give
 * floor(sqrt(T)) <= s1 <= sqrt(T) + 2. For k <= 40 the estimate is r = s1 2^u, u = 20 - k/2, and the step is
 * r + floor((n - r^2) / (2 r)) = s1 2^u + floor((T - s1^2) 2^u / (2 s1)): |T - s1^2| <= 4 sqrt(T) + 4 < 2^35, so
 * one 64/32 division (the quotient < 2^24) replaces the 128/64 one. For k > 40 (ux < 2^22) r = s1 / 2^(k/2 - 20)
 * and the step divides n by r. */
/* The start of both roots: T = ux 2^k (k even, the largest with T < 2^64) and s1 = (S + T / S) / 2 with S from
 * the 16-bit root of T's top word, floor(sqrt(T)) <= s1 <= sqrt(T) + 2, in [2^31, 2^32). */
static inline uint32_t fix_root_start(uint64_t ux, unsigned *k, uint64_t *t)
{
    *k = fix_clz64(ux) & ~1u;
    *t = ux << *k;
    const uint32_t th = (uint32_t)(*t >> 32);
    const uint32_t sv = (fix_isqrt32(th) << 16) | 0xFFFFu;
    uint32_t q = FIX_M32; /* T / S >= 2^32 only when T is within 2^32 of 2^64: S = 2^32 - 1 is then exact */
    if (th < sv) {
        uint32_t r32;
        q = fix_div64_32(*t, sv, &r32);
    }
    return (uint32_t)(((uint64_t)sv + (uint64_t)q) >> 1);
}

static uint64_t fix_sqrt_newton(uint64_t ux, uint64_t nhi, uint64_t nlo)
{
    unsigned k;
    uint64_t t;
    const uint32_t s1 = fix_root_start(ux, &k, &t); /* in [2^31, 2^32) */
    const unsigned hk = k / 2u;
    uint64_t root;
    if (hk <= 20u) {
        const unsigned up = 20u - hk;
        const uint64_t sq = (uint64_t)s1 * (uint64_t)s1;
        uint32_t r32;
        if (t >= sq) {
            const uint64_t m = (t - sq) << up;
            root = ((uint64_t)s1 << up) + (uint64_t)fix_div64_32(m >> 1, s1, &r32);
        } else {
            /* floor(-m / (2 s1)) = -(floor((m - 1) / (2 s1)) + 1) */
            const uint64_t m = (sq - t) << up;
            root = ((uint64_t)s1 << up) - ((uint64_t)fix_div64_32((m - 1u) >> 1, s1, &r32) + 1u);
        }
    } else {
        const unsigned down = hk - 20u;
        const uint64_t r1 = (uint64_t)s1 >> down;
        uint64_t rem;
        root = (r1 + fix_udiv128(nhi, nlo, r1, &rem)) >> 1;
    }
    return root;
}

adcs_real_t adcs_sqrt(adcs_real_t x)
{
    if (x == ADCS_FIX_NAN) {
        return ADCS_FIX_NAN; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    if (x <= 0) {
        if (x < 0) {
            adcs_fix_sat_note();
        }
        return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    /* Integer square root of n = x * 2^40 (41 .. 103 bits): one integer Newton step r = (r + n / r) / 2 from the
     * estimate gives at least floor(sqrt(n)) (AM-GM, also with the floors) and, as the estimate's error e
     * satisfies e^2 / (2 r) < 1, at most floor(sqrt(n)) + 1; the exact check r^2 > n takes the excess off. */
    const uint64_t ux = (uint64_t)x;
    const unsigned frac = (unsigned)ADCS_FIX_FRAC;
    const unsigned hs = 64u - frac;
    const uint64_t nhi = ux >> hs;
    const uint64_t nlo = ux << frac;
    uint64_t root = fix_sqrt_newton(ux, nhi, nlo);
    uint64_t sq_hi;
    uint64_t sq_lo;
    fix_umul128(root, root, &sq_hi, &sq_lo);
    if ((sq_hi > nhi) || ((sq_hi == nhi) && (sq_lo > nlo))) {
        root = root - 1u;
        sq_lo = sq_lo - ((root << 1) + 1u); /* (r - 1)^2 = r^2 - 2 (r - 1) - 1, low word: n - r^2 < 2^64 */
    }
    /* n - root^2 = rem; round up when n > (root + 1/2)^2, i.e. rem > root */
    const uint64_t rem = nlo - sq_lo;
    if (rem > root) {
        root = root + 1u;
    }
    return (adcs_real_t)root;
}

/* 1/sqrt(x) in one Newton step of the reciprocal root (docs/fixed-point.md, "Arithmetic"). For the raw X = x 2^40
 * (>= 1) the result is Y = 2^60 / sqrt(X) <= 2^60 (never saturates). With T = X 2^k (k even, the largest with
 * T < 2^64) Y = Z / 2^(34 - k/2), Z = 2^94 / sqrt(T). Start: s1 as in fix_sqrt_newton (floor(sqrt T) <= s1 <=
 * sqrt(T) + 2, s1 >= 2^31) and q0 = floor(2^62 / s1) = z (1 + e), z = 2^62 / sqrt(T), -2^-29 <= e <= 2^-31 (one
 * 64/32 division). Newton: z1 = q0 (1 + dl / 2), dl = 1 - T q0^2 / 2^124 = -2e - e^2, gives z (1 - 3e^2/2 - e^3/2).
 * It is formed as Z = q0 2^32 + floor(q0 d / 2^28) with d = floor(dl 2^59) (|d| < 2^31; the two floors cost
 * < 0.22 2^-57 relative), so Z = 2^94 / sqrt(T) (1 + h), |h| < 2^-57, and the rounded shift
 * gives Y within 0.5 LSB + 2^-57 Y: at most 0.532 LSB for x >= 2^-24 (Y <= 2^52), every use in the step. */
adcs_real_t adcs_rsqrt(adcs_real_t x)
{
    adcs_real_t r = ADCS_FIX_NAN;
    if (x == ADCS_FIX_NAN) {
        /* NaN stays NaN */
    } else if (x <= 0) {
        adcs_fix_sat_note(); /* 1/sqrt(0) is infinite, 1/sqrt(x < 0) not real: saturated, counted */
        r = ADCS_FIX_MAX;
    } else {
        unsigned k;
        uint64_t t; /* [2^62, 2^64) */
        const uint32_t s1 = fix_root_start((uint64_t)x, &k, &t); /* [2^31, 2^32) */
        uint32_t r32;
        const uint32_t q0 = fix_div64_32((uint64_t)1 << 62, s1, &r32);   /* [2^30, 2^31] */
        uint64_t hi;
        uint64_t lo;
        fix_umul128(t, (uint64_t)q0 * (uint64_t)q0, &hi, &lo); /* T q0^2 = 2^124 (1 + e)^2, hi < 2^61 */
        (void)lo;
        /* d = floor((2^60 - hi) / 2) = dl 2^59 in (-2^31, 2^31), carried with the offset 2^31 (du in [0, 2^32)) so
         * that q0 d / 2^28 is one unsigned 32 x 32 product: floor(q0 du / 2^28) - q0 2^3 = floor(q0 d / 2^28) */
        const uint32_t du = (uint32_t)((((uint64_t)1 << 60) + ((uint64_t)1 << 32) - hi) >> 1);
        const uint64_t corr = ((uint64_t)q0 * (uint64_t)du) >> 28;
        const uint64_t z = (((uint64_t)q0 << 32) + corr) - ((uint64_t)q0 << 3); /* (2^62, 2^63 + 2^7] */
        const unsigned hk = k / 2u;
        const unsigned sh = 34u - hk;  /* [3, 34] */
        const unsigned sh1 = 33u - hk; /* sh - 1: the place of one half */
        const uint64_t half = (uint64_t)1 << sh1;
        const uint64_t y = (z + half) >> sh;
        r = (adcs_real_t)y;
    }
    return r;
}

/* ---- sin / cos / atan2: exact range reduction, then polynomial kernels in Q0.64 ----------------------------- */
#define FIX_Q61_SHIFT 21u /* Q61 = Q40 << 21 */
#define FIX_Q61_PER_Q40 ((int64_t)2097152) /* 2^21 */
#define FIX_Q61_HALF_Q40 ((uint64_t)1048576u) /* 2^20: half a Q40 LSB in Q61 */

/* Constants from tools/fix_tables.py (exact integer arithmetic, rounded to nearest once; --check verifies them). */
#define FIX_PI_Q61 7244019458077122842     /* pi */
#define FIX_HALF_PI_Q61 3622009729038561421 /* pi / 2 */
#define FIX_QUARTER_PI_Q61 1811004864519280711 /* pi / 4 */
#define FIX_TWO_PI_Q40 6908435304715       /* 2 pi in Q23.40 */
#define FIX_TWO_PI_Q61_RESID 574005        /* 2 pi in Q61 minus FIX_TWO_PI_Q40 << 21 */
#define FIX_PI_Q40 3454217652358           /* pi in Q23.40 */
#define FIX_INV_TWO_PI_Q42 2734261102u     /* floor(2^42 / (2 pi 2^8)) */

/* High 64 bits of a * b for Q0.64 fractions, truncated, from three 32 x 32 -> 64 partial products (the low one
 * and the low words of the cross products are left out): the result is low by less than 3 units of 2^-64. */
static inline uint64_t fix_mulhi(uint64_t a, uint64_t b)
{
    const uint64_t al = a & FIX_M32;
    const uint64_t ah = a >> 32;
    const uint64_t bl = b & FIX_M32;
    const uint64_t bh = b >> 32;
    return (ah * bh) + ((ah * bl) >> 32) + ((al * bh) >> 32);
}

/* Q0.64 -> Q40, round to nearest. */
static inline uint64_t fix_q64_to_q40(uint64_t v) { return (v >> 24) + ((v >> 23) & 1u); }

/* sin a (co 0) or cos a (co 1) for a in [0, pi/4] (Q0.64), as a Q40 magnitude: Taylor polynomials to a^13 and
 * a^14 in Horner form on u = a^2, every nested term positive (1/(2k+1)! > u / (2k+3)!), so unsigned. The first
 * omitted terms are a^15/15! <= 2.1e-14 (0.023 LSB of Q23.40) and a^16/16! <= 1.0e-15. */
static uint64_t fix_sincos_kernel(uint64_t a, int co)
{
    /* 1/n! for n = 3, 5, .., 13, in Q0.64 */
    static const uint64_t fix_sin_q64[6] = {3074457345618258603u, 153722867280912930u, 3660068268593165u,
                                            50834281508238u, 462129831893u, 2962370717u};
    /* 1/n! for n = 2, 4, .., 14, in Q0.64 */
    static const uint64_t fix_cos_q64[7] = {9223372036854775808u, 768614336404564651u, 25620477880152155u,
                                            457508533574146u, 5083428150824u, 38510819324u, 211597908u};
    const uint64_t u = fix_mulhi(a, a);
    uint64_t r;
    if (co == 0) {
        uint64_t t = fix_sin_q64[5];
        for (int i = 4; i >= 0; --i) {
            t = fix_sin_q64[i] - fix_mulhi(u, t);
        }
        r = fix_q64_to_q40(a - fix_mulhi(a, fix_mulhi(u, t)));
    } else {
        uint64_t t = fix_cos_q64[6];
        for (int i = 5; i >= 0; --i) {
            t = fix_cos_q64[i] - fix_mulhi(u, t);
        }
        r = (uint64_t)ADCS_FIX_ONE - fix_q64_to_q40(fix_mulhi(u, t)); /* 1 - (1 - cos a) */
    }
    return r;
}

/* Reduce x (Q40) to r in [-pi/2, pi/2] (Q61) with x = r + k pi; *flip = k odd. Error of r: |k| * 2^-62. */
static int64_t fix_reduce(adcs_real_t x, int *flip)
{
    /* k2 = |x| / 2 pi from the high word of |x| (units of 2^-8 rad), rounded down: 0 .. 1.002 turns below the
     * exact count, so one correction by 2 pi brings x - k2 * 2pi_Q40 (exact) into [-pi, pi]. The 2 pi
     * representation error is then corrected in Q61. */
    const uint64_t ux = fix_mag(x);
    const uint64_t xh = ux >> 32; /* < 2^31 */
    const int64_t k2m = (int64_t)((xh * (uint64_t)FIX_INV_TWO_PI_Q42) >> 42);
    const int64_t k2 = (x < 0) ? -k2m : k2m;
    int64_t r40 = x - (k2 * FIX_TWO_PI_Q40);
    int64_t k1 = 0;
    if (r40 > FIX_PI_Q40) {
        r40 = r40 - FIX_TWO_PI_Q40;
        k1 = 1;
    } else if (r40 < -FIX_PI_Q40) {
        r40 = r40 + FIX_TWO_PI_Q40;
        k1 = -1;
    } else {
        /* in range */
    }
    const int64_t k = k2 + k1;
    int64_t r = (r40 * FIX_Q61_PER_Q40) - (k * FIX_TWO_PI_Q61_RESID);
    *flip = 0;
    if (r > FIX_HALF_PI_Q61) {
        r = r - FIX_PI_Q61;
        *flip = 1;
    } else if (r < -FIX_HALF_PI_Q61) {
        r = r + FIX_PI_Q61;
        *flip = 1;
    } else {
        /* |r| <= pi/2 */
    }
    return r;
}

/* sin x (want_cos 0) or cos x (1), Q40, for x not NaN: r = x - k pi, then |r| > pi/4 is folded to pi/2 - |r|
 * (exchanging sine and cosine), and the kernel runs on [0, pi/4]. */
static adcs_real_t fix_sin_cos(adcs_real_t x, int want_cos)
{
    int flip;
    const int64_t r = fix_reduce(x, &flip);
    uint64_t a = fix_mag(r);
    int co = want_cos;
    if (a > (uint64_t)FIX_QUARTER_PI_Q61) {
        a = (uint64_t)FIX_HALF_PI_Q61 - a;
        co = 1 - co;
    }
    const uint64_t m = fix_sincos_kernel(a << 3, co); /* Q61 -> Q0.64: a < 2^61 */
    int neg = flip;
    if ((want_cos == 0) && (r < 0)) {
        neg = 1 - neg; /* sine is odd, cosine even */
    }
    return (neg != 0) ? -(int64_t)m : (int64_t)m;
}

adcs_real_t adcs_sin(adcs_real_t x)
{
    return (x == ADCS_FIX_NAN) ? ADCS_FIX_NAN : fix_sin_cos(x, 0);
}

adcs_real_t adcs_cos(adcs_real_t x)
{
    return (x == ADCS_FIX_NAN) ? ADCS_FIX_NAN : fix_sin_cos(x, 1);
}

/* Q61 -> Q40, round to nearest (ties away from zero); v >= 0. */
static int64_t fix_q61_to_q40(int64_t v)
{
    const uint64_t r = ((uint64_t)v + FIX_Q61_HALF_Q40) >> FIX_Q61_SHIFT;
    return (int64_t)r;
}

/* atan(uy / ux) in Q2.61 for 0 <= uy <= ux, ux != 0, both scaled so that ux is in [2^58, 2^59). */
static int64_t fix_atan_octant(uint64_t ux, uint64_t uy)
{
    /* 1/3, 1/5, 1/7 in Q0.64 */
    static const uint64_t fix_atan_odd_q64[3] = {6148914691236517205u, 3689348814741910323u,
                                                 2635249153387078802u};
    /* atan(j / 16), j = 0 .. 16, in Q2.61 */
    static const int64_t fix_atan16_q61[17] = {
        0, 143927976672616092, 286743094836456889, 427383274769662090, 564882337777596249, 698404956339037671,
        827268841954310215, 950953733684067931, 1069098597953152948, 1181489655052292037, 1288042326236509171,
        1388780066623175492, 1483812533132255525, 1573314858128709648, 1657509129440605134, 1736648616087014600,
        1811004864519280711};
    /* j = round(16 t) from the high words (one 32-bit division), then atan t = atan(j/16) + atan d with
     * d = (t - j/16) / (1 + t j/16) = (16 uy - j ux) / (16 ux + j uy), formed exactly; |d| <= 1/32 + 2^-26. */
    const uint32_t xh = (uint32_t)(ux >> 32); /* [2^26, 2^27) */
    const uint32_t yh = (uint32_t)(uy >> 32); /* <= xh */
    const uint32_t j = ((yh << 4) + (xh >> 1)) / xh; /* 0 .. 16 */
    const uint64_t num_p = uy << 4;
    const uint64_t num_m = ux * (uint64_t)j;
    const uint64_t den = (ux << 4) + (uy * (uint64_t)j); /* < 2^63 + 2^63 */
    const int dneg = (num_m > num_p) ? (int)1 : (int)0;
    uint64_t num = num_p - num_m; /* |num| < den / 30 */
    if (dneg != 0) {
        num = num_m - num_p;
    }
    uint64_t rem;
    const uint64_t d = fix_udiv128(num, 0u, den, &rem); /* |d| in Q0.64, < 2^59.1 */
    /* atan d = d - d v (1/3 - v (1/5 - v / 7)), v = d^2; the first omitted term d^9 / 9 < 3.1e-15 */
    const uint64_t v = fix_mulhi(d, d);
    uint64_t t = fix_atan_odd_q64[1] - fix_mulhi(v, fix_atan_odd_q64[2]);
    t = fix_atan_odd_q64[0] - fix_mulhi(v, t);
    const uint64_t ad = d - fix_mulhi(d, fix_mulhi(v, t));
    const int64_t ad61 = (int64_t)((ad + 4u) >> 3); /* Q0.64 -> Q61 */
    return (dneg != 0) ? (fix_atan16_q61[j] - ad61) : (fix_atan16_q61[j] + ad61);
}

adcs_real_t adcs_atan2(adcs_real_t y, adcs_real_t x)
{
    if ((x == ADCS_FIX_NAN) || (y == ADCS_FIX_NAN)) {
        return ADCS_FIX_NAN; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    uint64_t ux = fix_mag(x);
    uint64_t uy = fix_mag(y);
    if ((ux == 0u) && (uy == 0u)) {
        return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    /* Octant: the larger magnitude is the denominator, t = small / big in [0, 1]. */
    const int swap = (uy > ux) ? (int)1 : (int)0;
    if (swap != 0) {
        const uint64_t tmp = ux;
        ux = uy;
        uy = tmp;
    }
    /* Scale both so the larger is in [2^58, 2^59) (atan2 does not depend on a common scale). */
    const unsigned lz = fix_clz64(ux); /* >= 1: ux < 2^63 */
    if (lz >= 5u) {
        const unsigned up = lz - 5u;
        ux = ux << up;
        uy = uy << up;
    } else {
        const unsigned down = 5u - lz;
        ux = ux >> down;
        uy = uy >> down;
    }
    int64_t z = fix_atan_octant(ux, uy);
    if (swap != 0) {
        z = FIX_HALF_PI_Q61 - z;
    }
    if (x < 0) {
        z = FIX_PI_Q61 - z;
    }
    const int64_t r = fix_q61_to_q40(z);
    return (y < 0) ? -r : r;
}

/* x * 2^shift, saturating (counted when count is 1); NaN stays NaN. Shared by the class conversions below. */
static adcs_real_t fix_scale_up(adcs_real_t x, uint32_t shift, int32_t count)
{
    if (x == ADCS_FIX_NAN) {
        return ADCS_FIX_NAN; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    const uint64_t ulim = (uint64_t)ADCS_FIX_MAX >> shift;
    const uint64_t ufactor = (uint64_t)1U << shift;
    const int64_t lim = (int64_t)ulim;
    adcs_real_t r;
    if (x > lim) {
        if (count != 0) {
            adcs_fix_sat_note();
        }
        r = ADCS_FIX_MAX;
    } else if (x < -lim) {
        if (count != 0) {
            adcs_fix_sat_note();
        }
        r = -ADCS_FIX_MAX;
    } else {
        r = x * (int64_t)ufactor;
    }
    return r;
}

/* The quadratic form is a NIS, only ever compared with the innovation gate (tens) and reported: its top of range
 * (8.39e6) is a designed limit of the value, like adcs_clamp, not an arithmetic fault, so it is not counted (an
 * outlier after an outage reaches it; a count there would make every such sample a FAULT_NUM_SAT step). */
adcs_real_t adcs_icov_form(adcs_real_t x)
{
    return fix_scale_up(x, (uint32_t)ADCS_FIX_COV_SHIFT, 0);
}

adcs_real_t adcs_hgain_form(adcs_real_t x)
{
    return fix_scale_up(x, (uint32_t)ADCS_FIX_HGAIN_SHIFT, 1);
}

#else
/* ISO C forbids an empty translation unit. */
/* cppcheck-suppress misra-c2012-2.3 ; compile-time check, docs/deviations.md */
typedef int adcs_real_fix_unused_t;
#endif /* ADCS_REAL_FIX */
