/**
 * @file adcs_real_fix.h
 * @brief Fixed-point numeric layer (ADCS_REAL_FIX), included by adcs_real.h. Formats in docs/fixed-point.md.
 *
 * adcs_real_t is int64_t in Q23.40 (1 sign, 23 integer, 40 fraction bits): range +-8388608 - 2^-40,
 * resolution 2^-40 = 9.09e-13. Unit-range quantities, rates, torques, momenta, inertias, gains and angles
 * all use it (their ranges and the resolution they need are tabulated in docs/fixed-point.md).
 * Covariance-class values (adcs_cov_t) use the same int64 container with the value scaled by 2^24, i.e.
 * Q(-1).64: range +-0.5, resolution 2^-64 = 5.4e-20; products cov x unit keep the class, cov x cov never
 * occur without a square root in between (Cholesky), and the inverse of a cov-class matrix comes out
 * scaled by 2^-24, which adcs_icov_form() removes from a quadratic form.
 *
 * Every operation saturates (never wraps) to [-ADCS_FIX_MAX, ADCS_FIX_MAX] and counts the event in one
 * sticky counter (the analogue of the ARM Q flag, adcs_num_sat_count()). INT64_MIN is reserved as the
 * "not a number" code: adcs_r(NaN or +-Inf) gives it, every operation propagates it (as IEEE NaN) and
 * adcs_isfinite() reports it, so the input
 * validation of the floating-point variants works unchanged. Products use 64-bit partial products only
 * (no __int128: 32-bit ARM has none) and round to nearest, ties away from zero; division and sqrt round to
 * nearest. The H-infinity gains of [001 4.4] (up to 1.3e9) are stored scaled by 2^-10 (adcs_hgain_r).
 * sin/cos: exact reduction by 2 pi and pi/2, Taylor kernels on [0, pi/4] in Q0.64; atan2: octant, a 17-entry
 * table of atan(j/16) and a Taylor kernel on the rest (|d| <= 1/32); error <= 1 LSB of Q23.40.
 */
#ifndef ADCS_REAL_FIX_H
#define ADCS_REAL_FIX_H

#include <math.h>
#include <stdint.h>

typedef int64_t adcs_real_t;
#define ADCS_VARIANT_NAME "fix"

typedef adcs_real_t adcs_unit_t;   /**< Q23.40 [-], |x| <= ~2 */
typedef adcs_real_t adcs_rate_t;   /**< Q23.40 [rad/s] */
typedef adcs_real_t adcs_torque_t; /**< Q23.40 [N m], [N m s] */
typedef adcs_real_t adcs_cov_t;    /**< Q(-1).64 [state unit^2]: value * 2^24 stored in Q23.40 */

#define ADCS_FIX_FRAC 40              /**< fraction bits of Q23.40 */
#define ADCS_FIX_COV_SHIFT 24         /**< cov-class values are stored multiplied by 2^24 */
#define ADCS_FIX_MAX ((int64_t)9223372036854775807) /**< largest magnitude; -ADCS_FIX_MAX the most negative */
#define ADCS_FIX_NAN (-ADCS_FIX_MAX - 1) /**< "not a number" code (INT64_MIN) */
#define ADCS_FIX_ONE ((int64_t)1099511627776) /**< 1.0 = 2^40 */

/** Count one saturation (sticky, saturating counter). */
void adcs_fix_sat_note(void);
/** Saturations since the last reset. */
int32_t adcs_num_sat_count(void);
/** Reset the saturation counter (done by adcs_fsw_init). */
void adcs_num_sat_reset(void);

/** Q23.40 product, round to nearest (ties away from zero), saturating; 64-bit partial products (any operands;
 * adcs_mul calls it outside its inline case). */
adcs_real_t adcs_fix_mul_full(adcs_real_t a, adcs_real_t b);
/** adcs_add(adcs_mul(a, b), c): adcs_mac outside its inline case. */
adcs_real_t adcs_fix_mac_full(adcs_real_t a, adcs_real_t b, adcs_real_t c);
/** Q23.40 quotient, round to nearest, saturating (b == 0 saturates with the sign of a, counted). */
adcs_real_t adcs_div(adcs_real_t a, adcs_real_t b);
/** Q23.40 square root, round to nearest (error <= 0.5 LSB); x < 0 gives 0 (counted). */
adcs_real_t adcs_sqrt(adcs_real_t x);
/** Q23.40 1/sqrt(x) in one Newton step, error <= 0.5 LSB + 2^-57 relative (<= 0.532 LSB for x >= 2^-24); x <= 0
 *  saturates to ADCS_FIX_MAX (counted). Replaces adcs_div(1, adcs_sqrt(x)) (two roundings, one division). */
adcs_real_t adcs_rsqrt(adcs_real_t x);
/** Q23.40 sine / cosine over the whole input range, error <= 1 LSB (exact reduction, Taylor kernels in Q0.64). */
adcs_real_t adcs_sin(adcs_real_t x);
adcs_real_t adcs_cos(adcs_real_t x);
/** Q23.40 atan2 in [-pi, pi], error <= 1 LSB; atan2(0, 0) = 0. */
adcs_real_t adcs_atan2(adcs_real_t y, adcs_real_t x);
/** Quadratic form with an inverse covariance (scaled 2^-24) to Q23.40: shift left by 24, clamped at the top of
 *  Q23.40 without counting (a NIS: a designed limit, adcs_real_fix.c). */
adcs_real_t adcs_icov_form(adcs_real_t x);

/** double -> Q23.40 (round to nearest, saturating, NaN/Inf -> ADCS_FIX_NAN). Init and app boundary only:
 * a literal argument is folded by the compiler (checked by the no-float test of the step). */
static inline adcs_real_t adcs_r(double x)
{
    adcs_real_t r;
    if (isnan(x) || isinf(x)) {
        r = ADCS_FIX_NAN;
    } else {
        const double y = x * 1099511627776.0; /* 2^40 */
        if (y >= 9.2233720368547748e18) {
            adcs_fix_sat_note();
            r = ADCS_FIX_MAX;
        } else if (y <= -9.2233720368547748e18) {
            adcs_fix_sat_note();
            r = -ADCS_FIX_MAX;
        } else if ((y >= 4503599627370496.0) || (y <= -4503599627370496.0)) {
            r = (adcs_real_t)y; /* |y| >= 2^52: already an integer; y +- 0.5 would be a tie rounded to even */
        } else {
            const double h = (y < 0.0) ? -0.5 : 0.5;
            const double yr = y + h;
            r = (adcs_real_t)yr;
        }
    }
    return r;
}
/** Q23.40 -> double (app boundary, telemetry, tests). */
static inline double adcs_to_double(adcs_real_t x)
{
    return (x == ADCS_FIX_NAN) ? (double)NAN : ((double)x / 1099511627776.0);
}
/** High-gain class ([001 4.3, 4.4] H-infinity gains up to 1.3e9): value * 2^-10 in Q23.40. */
#define ADCS_FIX_HGAIN_SHIFT 10
static inline adcs_real_t adcs_hgain_r(double x) { return adcs_r(x / 1024.0); }
static inline double adcs_hgain_to_double(adcs_real_t x) { return adcs_to_double(x) * 1024.0; }
/** Factor applied to a high-gain-class product: saturating multiplication by 2^10. */
adcs_real_t adcs_hgain_form(adcs_real_t x);
/** double -> cov class (value * 2^24 in Q23.40). */
static inline adcs_cov_t adcs_cov_r(double x) { return adcs_r(x * 16777216.0); }
/** cov class -> double. */
static inline double adcs_cov_to_double(adcs_cov_t x) { return adcs_to_double(x) / 16777216.0; }

/* Representability of a table value before it is converted (table load): y is the value in LSB of the
 * container (x 2^40, times the class scale). adcs_r saturates from |y| = 2^63 on and rounds |y| < 0.5 to 0. */
static inline int adcs_fix_no_overflow_lsb(double y) { return (fabs(y) < 9.2233720368547748e18) ? 1 : 0; }
static inline int adcs_fix_fits_lsb(double y)
{
    return ((adcs_fix_no_overflow_lsb(y) != 0) && ((y == 0.0) || (fabs(y) >= 0.5))) ? 1 : 0;
}
/** 1 when adcs_r(x) neither saturates (Q23.40: |x| < 2^23) ... */
static inline int adcs_r_no_overflow(double x) { return adcs_fix_no_overflow_lsb(x * 1099511627776.0); }
/** ... and, also, a non-zero x does not become 0 (|x| >= 2^-41). */
static inline int adcs_r_fits(double x) { return adcs_fix_fits_lsb(x * 1099511627776.0); }
/** The same for adcs_cov_r (x 2^24: |x| < 0.5, a non-zero |x| >= 2^-65). */
static inline int adcs_cov_no_overflow(double x) { return adcs_r_no_overflow(x * 16777216.0); }
static inline int adcs_cov_fits(double x) { return adcs_r_fits(x * 16777216.0); }
/** The same for adcs_hgain_r (/ 1024: |x| < 2^33). */
static inline int adcs_hgain_no_overflow(double x) { return adcs_r_no_overflow(x / 1024.0); }
static inline int adcs_hgain_fits(double x) { return adcs_r_fits(x / 1024.0); }

static inline int adcs_isfinite(adcs_real_t x) { return (x != ADCS_FIX_NAN) ? 1 : 0; }
/* Batch finiteness check (adcs_real.h): any "not a number" code sets the accumulator. */
typedef int32_t adcs_fin_t;
static inline adcs_fin_t adcs_fin_start(void) { return 0; }
static inline adcs_fin_t adcs_fin_add(adcs_fin_t acc, adcs_real_t x)
{
    return (x == ADCS_FIX_NAN) ? (adcs_fin_t)1 : acc;
}
static inline int adcs_fin_ok(adcs_fin_t acc) { return (acc == 0) ? 1 : 0; }

/* 1 when a and b are both in [-2^61, 2^61) (|x| < 2^21 in Q23.40, every signal of the step): neither is the NaN
 * code and their sum or difference cannot saturate. One test on the high words (2^61 has a zero low word). */
static inline int adcs_fix_small2(adcs_real_t a, adcs_real_t b)
{
    const uint64_t off = (uint64_t)1 << 61;
    const uint64_t ua = (uint64_t)a + off;
    const uint64_t ub = (uint64_t)b + off;
    return (((ua | ub) >> 62) == 0u) ? 1 : 0;
}
static inline adcs_real_t adcs_add(adcs_real_t a, adcs_real_t b)
{
    adcs_real_t r;
    if (adcs_fix_small2(a, b) != 0) {
        r = a + b; /* fast path: the result of the checks below, without them */
    } else if ((a == ADCS_FIX_NAN) || (b == ADCS_FIX_NAN)) {
        r = ADCS_FIX_NAN;
    } else if ((b > 0) && (a > (ADCS_FIX_MAX - b))) {
        adcs_fix_sat_note();
        r = ADCS_FIX_MAX;
    } else if ((b < 0) && (a < (-ADCS_FIX_MAX - b))) {
        adcs_fix_sat_note();
        r = -ADCS_FIX_MAX;
    } else {
        r = a + b;
    }
    return r;
}
static inline adcs_real_t adcs_neg(adcs_real_t a)
{
    adcs_real_t r;
    if (a == ADCS_FIX_NAN) {
        r = ADCS_FIX_NAN;
    } else {
        r = -a;
    }
    return r;
}
static inline adcs_real_t adcs_sub(adcs_real_t a, adcs_real_t b)
{
    adcs_real_t r;
    if (adcs_fix_small2(a, b) != 0) {
        r = a - b;
    } else if ((a == ADCS_FIX_NAN) || (b == ADCS_FIX_NAN)) {
        r = ADCS_FIX_NAN;
    } else if ((b < 0) && (a > (ADCS_FIX_MAX + b))) {
        adcs_fix_sat_note();
        r = ADCS_FIX_MAX;
    } else if ((b > 0) && (a < (-ADCS_FIX_MAX + b))) {
        adcs_fix_sat_note();
        r = -ADCS_FIX_MAX;
    } else {
        r = a - b;
    }
    return r;
}
static inline adcs_real_t adcs_abs(adcs_real_t a) { return (a < 0) ? adcs_neg(a) : a; }
static inline adcs_real_t adcs_min(adcs_real_t a, adcs_real_t b) { return (a < b) ? a : b; }
static inline adcs_real_t adcs_max(adcs_real_t a, adcs_real_t b) { return (a > b) ? a : b; }
static inline adcs_real_t adcs_clamp(adcs_real_t x, adcs_real_t lo, adcs_real_t hi)
{
    return adcs_min(adcs_max(x, lo), hi);
}
/* X = ah bh 2^32 + ah bl + al bh + floor(al bl / 2^32) + 2^7 for magnitudes ua, ub < 2^48 (see adcs_mul). On
 * ARMv7-M GCC does not keep the UMLAL chain once the product is inlined into a loop, so the chain is written out
 * (the same sum; the PIL replay and tools/fix_bench compare the target's results with the host's bit for bit). */
static inline uint64_t adcs_fix_mul_small(uint64_t ua, uint64_t ub)
{
    const uint32_t al = (uint32_t)ua;
    const uint32_t ah = (uint32_t)(ua >> 32);
    const uint32_t bl = (uint32_t)ub;
    const uint32_t bh = (uint32_t)(ub >> 32);
#if defined(__GNUC__) && (defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_7EM__))
    uint32_t t;
    uint32_t lo;
    uint32_t hi;
    __asm__("umull %[t], %[lo], %[al], %[bl]\n\t"
            "mul %[hi], %[ah], %[bh]\n\t"
            "umlal %[lo], %[hi], %[ah], %[bl]\n\t"
            "umlal %[lo], %[hi], %[al], %[bh]\n\t"
            "adds %[lo], %[lo], #128\n\t"
            "adc %[hi], %[hi], #0"
            : [t] "=&r"(t), [lo] "=&r"(lo), [hi] "=&r"(hi)
            : [al] "r"(al), [ah] "r"(ah), [bl] "r"(bl), [bh] "r"(bh)
            : "cc");
    (void)t;
    return ((uint64_t)hi << 32) | (uint64_t)lo;
#else
    const uint64_t ll = (uint64_t)al * bl;
    const uint32_t hh = ah * bh; /* < 2^32: the high word of the sum, ll's high word its low word */
    uint64_t x = ((uint64_t)hh << 32) | (ll >> 32);
    x = x + ((uint64_t)ah * bl);
    x = x + ((uint64_t)al * bh);
    return x + 128u;
#endif
}
/** Q23.40 product, round to nearest (ties away from zero), saturating. Inline when |a|, |b| < 2^48 (|value| <
 * 256: every signal of the step except the high-gain class and the largest gains): then neither is the NaN code
 * and, with the high words ah, bh < 2^16, the whole sum X = ah bh 2^32 + ah bl + al bh + floor(al bl / 2^32) + 2^7
 * is below 2^64 - 2^16 (no carry lost, no saturation) and round(p / 2^40) = X >> 8 (the low 32 bits of p do not
 * change it, adcs_real_fix.c): the result of adcs_fix_mul_full bit for bit, in one UMULL, two UMLAL and one MUL. */
static inline adcs_real_t adcs_mul(adcs_real_t a, adcs_real_t b)
{
    const uint64_t ua = (a < 0) ? ((uint64_t)0 - (uint64_t)a) : (uint64_t)a;
    const uint64_t ub = (b < 0) ? ((uint64_t)0 - (uint64_t)b) : (uint64_t)b;
    const uint32_t ah = (uint32_t)(ua >> 32);
    const uint32_t bh = (uint32_t)(ub >> 32);
    adcs_real_t r;
    if ((ah | bh) < 0x10000u) {
        const uint64_t m = adcs_fix_mul_small(ua, ub) >> 8;
        r = ((a < 0) != (b < 0)) ? -(int64_t)m : (int64_t)m;
    } else {
        r = adcs_fix_mul_full(a, b);
    }
    return r;
}
/** 1/x given r = adcs_rsqrt(x): r * r, one product instead of a division. Error <= 2 r 0.532 + 0.5 LSB (1.57 LSB
 *  for x near 1, the squared norms it is used for; docs/fixed-point.md). */
static inline adcs_real_t adcs_inv_sq(adcs_real_t x, adcs_real_t r)
{
    (void)x;
    return adcs_mul(r, r);
}
/** a*b + c, each step rounded and saturating (the same two roundings as the floating-point variants): the result
 * of adcs_add(adcs_mul(a, b), c) bit for bit. When the product takes the inline path its magnitude is below 2^56,
 * so the sum cannot saturate and only c needs the range test of adcs_add's fast path (|c| < 2^61, not the NaN
 * code): one test fewer per multiply-add. Otherwise the two operations as written, out of line (adcs_fix_mac_full:
 * the inline body stays small enough for GCC to inline it everywhere). */
static inline adcs_real_t adcs_mac(adcs_real_t a, adcs_real_t b, adcs_real_t c)
{
    const uint64_t ua = (a < 0) ? ((uint64_t)0 - (uint64_t)a) : (uint64_t)a;
    const uint64_t ub = (b < 0) ? ((uint64_t)0 - (uint64_t)b) : (uint64_t)b;
    const uint32_t ah = (uint32_t)(ua >> 32);
    const uint32_t bh = (uint32_t)(ub >> 32);
    const uint64_t uc = (uint64_t)c + ((uint64_t)1 << 61);
    adcs_real_t r;
    if (((ah | bh) < 0x10000u) && ((uc >> 62) == 0u)) {
        const uint64_t m = adcs_fix_mul_small(ua, ub) >> 8; /* < 2^56 */
        const int64_t p = ((a < 0) != (b < 0)) ? -(int64_t)m : (int64_t)m;
        r = p + c;
    } else {
        r = adcs_fix_mac_full(a, b, c);
    }
    return r;
}
#endif /* ADCS_REAL_FIX_H */
