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
static void fix_umul128(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo)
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

/* (hi, lo) >> s, rounded to nearest (half up on the magnitude); saturates when the result needs > 63 bits. */
static uint64_t fix_shr128_round(uint64_t hi, uint64_t lo, unsigned s, int *ovf)
{
    const unsigned sm1 = s - 1u;
    const unsigned cs = 64u - s;
    const uint64_t half = (uint64_t)1 << sm1;
    uint64_t l = lo + half;
    uint64_t h = hi + ((l < lo) ? 1u : 0u);
    const uint64_t top = h >> sm1;
    *ovf = (top != 0u) ? (int)1 : (int)0; /* result >= 2^63 */
    return (h << cs) | (l >> s);
}

adcs_real_t adcs_mul(adcs_real_t a, adcs_real_t b)
{
    uint64_t hi;
    uint64_t lo;
    int ovf;
    if ((a == ADCS_FIX_NAN) || (b == ADCS_FIX_NAN)) {
        return ADCS_FIX_NAN; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    const int sa = (a < 0) ? (int)1 : (int)0;
    const int sb = (b < 0) ? (int)1 : (int)0;
    const int neg = (sa != sb) ? (int)1 : (int)0;
    fix_umul128(fix_mag(a), fix_mag(b), &hi, &lo);
    const uint64_t m = fix_shr128_round(hi, lo, (unsigned)ADCS_FIX_FRAC, &ovf);
    return fix_signed((ovf != 0) ? (FIX_UMAX + 1u) : m, neg);
}

/* Restoring long division of n = ua * 2^40 (104 bits: hi = ua >> 24, lo = ua << 40) by d != 0: the quotient,
 * *rem the remainder, *ovf = 1 when the quotient needs more than 64 bits. The remainder stays below d < 2^64,
 * so (rem << 1) | bit never loses a bit: track the carry. */
static uint64_t fix_udiv_q40(uint64_t ua, uint64_t d, uint64_t *rem_out, int *ovf_out)
{
    const uint64_t nhi = ua >> (64u - (unsigned)ADCS_FIX_FRAC);
    const uint64_t nlo = ua << (unsigned)ADCS_FIX_FRAC;
    uint64_t rem = 0u;
    uint64_t q = 0u;
    int ovf = 0;
    for (int i = 103; i >= 0; --i) {
        const unsigned pos = (unsigned)i;
        const uint64_t one = 1u;
        uint64_t word;
        if (pos >= 64u) {
            const unsigned hpos = pos - 64u;
            word = nhi >> hpos;
        } else {
            word = nlo >> pos;
        }
        const uint64_t bit = word & one;
        const uint64_t carry = rem >> 63;
        rem = (rem << 1) | bit;
        if ((q >> 63) != 0u) {
            ovf = 1;
        }
        q = q << 1;
        if ((carry != 0u) || (rem >= d)) {
            rem = rem - d;
            q = q | 1u;
        }
    }
    *rem_out = rem;
    *ovf_out = ovf;
    return q;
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
    uint64_t rem = 0u;
    int ovf = 0;
    uint64_t q = fix_udiv_q40(fix_mag(a), d, &rem, &ovf);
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
    /* Digit-by-digit integer square root of n = x * 2^40 (x < 2^63: 52 bit pairs, the low 20 zero). The
     * remainder is below 2 root + 1 < 2^54, so everything fits in 64 bits. */
    const uint64_t ux = (uint64_t)x;
    uint64_t root = 0u;
    uint64_t rem = 0u;
    for (int i = 51; i >= 0; --i) {
        const int sh = (2 * i) - ADCS_FIX_FRAC; /* position of the pair in x */
        const uint64_t pair = (sh >= 0) ? ((ux >> (unsigned)sh) & 3u) : 0u;
        rem = (rem << 2) | pair;
        const uint64_t trial = (root << 2) | 1u;
        root = root << 1;
        if (rem >= trial) {
            rem = rem - trial;
            root = root | 1u;
        }
    }
    /* n - root^2 = rem; round up when n > (root + 1/2)^2, i.e. rem > root */
    if (rem > root) {
        root = root + 1u;
    }
    return (adcs_real_t)root;
}

/* ---- CORDIC in Q2.61 ---------------------------------------------------------------------------------- */
#define FIX_CORDIC_N 62
#define FIX_Q61_SHIFT 21u /* Q61 = Q40 << 21 */
#define FIX_Q61_PER_Q40 ((int64_t)2097152) /* 2^21 */
#define FIX_Q61_HALF_Q40 ((uint64_t)1048576u) /* 2^20: half a Q40 LSB in Q61 */

/* atan(2^-i) in Q2.61, round to nearest (computed offline at 200-bit precision, tools/fix_tables.py). */
static const int64_t fix_atan_q61[FIX_CORDIC_N] = {
    1811004864519280711, 1069098597953152948, 564882337777596249, 286743094836456889, 143927976672616092,
    72034151524184357, 36025865417378411, 18014032019027246, 9007153442175927, 4503593900760542,
    2251799097857775, 1125899817364151, 562949942236502, 281474975312555, 140737488180565,
    70368744155819, 35184372086101, 17592186044075, 8796093022165, 4398046511099,
    2199023255551, 1099511627776, 549755813888, 274877906944, 137438953472,
    68719476736, 34359738368, 17179869184, 8589934592, 4294967296,
    2147483648, 1073741824, 536870912, 268435456, 134217728,
    67108864, 33554432, 16777216, 8388608, 4194304,
    2097152, 1048576, 524288, 262144, 131072,
    65536, 32768, 16384, 8192, 4096,
    2048, 1024, 512, 256, 128,
    64, 32, 16, 8, 4,
    2, 1};
#define FIX_INV_K_Q61 1400229935014726477  /* prod 1/sqrt(1 + 2^-2i), i < 62 */
#define FIX_PI_Q61 7244019458077122842     /* pi */
#define FIX_HALF_PI_Q61 3622009729038561421 /* pi / 2 */
#define FIX_TWO_PI_Q40 6908435304715       /* 2 pi in Q23.40 */
#define FIX_TWO_PI_Q61_RESID 574005        /* 2 pi in Q61 minus FIX_TWO_PI_Q40 << 21 */
#define FIX_PI_Q40 3454217652358           /* pi in Q23.40 */

/* v / 2^s rounded toward zero (defined for negative v, unlike >> on signed values). */
static int64_t fix_asr(int64_t v, int s)
{
    const unsigned us = (unsigned)s;
    const uint64_t m = fix_mag(v) >> us;
    return (v < 0) ? -(int64_t)m : (int64_t)m;
}

/* Q61 -> Q40, round to nearest (ties away from zero). */
static int64_t fix_q61_to_q40(int64_t v)
{
    const uint64_t m = fix_mag(v);
    const uint64_t r = (m + FIX_Q61_HALF_Q40) >> FIX_Q61_SHIFT;
    return (v < 0) ? -(int64_t)r : (int64_t)r;
}

/* Reduce x (Q40) to r in [-pi/2, pi/2] (Q61) with x = r + k pi; *flip = k odd. Error of r: |k| * 2^-62. */
static int64_t fix_reduce(adcs_real_t x, int *flip)
{
    /* k2 = round(x / 2 pi): x - k2 * 2pi_Q40 is exact; the 2 pi representation error is then corrected in Q61. */
    const int64_t k2 = adcs_div(x, FIX_TWO_PI_Q40) / ADCS_FIX_ONE; /* truncated; k1 below completes it */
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
        /* |r| <= pi/2: CORDIC converges (|r| <= 1.74) */
    }
    return r;
}

/* Rotation-mode CORDIC: (cos z, sin z) in Q61 for |z| <= pi/2. */
static void fix_cordic_rot(int64_t z0, int64_t *c, int64_t *s)
{
    int64_t x = FIX_INV_K_Q61;
    int64_t y = 0;
    int64_t z = z0;
    for (int i = 0; i < FIX_CORDIC_N; ++i) {
        const int64_t dx = fix_asr(y, i);
        const int64_t dy = fix_asr(x, i);
        if (z >= 0) {
            x = x - dx;
            y = y + dy;
            z = z - fix_atan_q61[i];
        } else {
            x = x + dx;
            y = y - dy;
            z = z + fix_atan_q61[i];
        }
    }
    *c = x;
    *s = y;
}

adcs_real_t adcs_sin(adcs_real_t x)
{
    int flip;
    int64_t c;
    int64_t s;
    if (x == ADCS_FIX_NAN) {
        return ADCS_FIX_NAN; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    fix_cordic_rot(fix_reduce(x, &flip), &c, &s);
    const int64_t r = fix_q61_to_q40(s);
    return (flip != 0) ? -r : r;
}

adcs_real_t adcs_cos(adcs_real_t x)
{
    int flip;
    int64_t c;
    int64_t s;
    if (x == ADCS_FIX_NAN) {
        return ADCS_FIX_NAN; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    fix_cordic_rot(fix_reduce(x, &flip), &c, &s);
    const int64_t r = fix_q61_to_q40(c);
    return (flip != 0) ? -r : r;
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
    /* Scale both magnitudes so the larger is in [2^58, 2^59): the CORDIC gain (1.65) times sqrt 2 keeps
     * the iterates below 2^61. atan2 does not depend on a common scale. */
    const uint64_t big = (ux > uy) ? ux : uy;
    int up = 0;
    int down = 0;
    for (int i = 0; i < 64; ++i) {
        if ((big << (unsigned)up) < ((uint64_t)1 << 58)) {
            up = up + 1;
        }
        if ((big >> (unsigned)down) >= ((uint64_t)1 << 59)) {
            down = down + 1;
        }
    }
    ux = (ux << (unsigned)up) >> (unsigned)down;
    uy = (uy << (unsigned)up) >> (unsigned)down;
    /* Vectoring mode in the first quadrant: drive y to 0, accumulate the angle. */
    int64_t vx = (int64_t)ux;
    int64_t vy = (int64_t)uy;
    int64_t z = 0;
    for (int i = 0; i < FIX_CORDIC_N; ++i) {
        const int64_t dx = fix_asr(vy, i);
        const int64_t dy = fix_asr(vx, i);
        if (vy > 0) {
            vx = vx + dx;
            vy = vy - dy;
            z = z + fix_atan_q61[i];
        } else {
            vx = vx - dx;
            vy = vy + dy;
            z = z - fix_atan_q61[i];
        }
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
