/**
 * @file adcs_real.h
 * @brief The numeric layer: the scalar type of the flight core and the few operations the algorithms use.
 *
 * The variant is chosen at compile time (one library per variant, same sources):
 *   ADCS_REAL_F64 -> double, ADCS_REAL_F32 -> float, ADCS_REAL_FIX -> integer fixed point (docs/fixed-point.md).
 * Algorithms never use a bare arithmetic operator on adcs_real_t values: they call the functions below, so
 * the fixed-point variant can map each to saturating integer arithmetic without touching the algorithms.
 * Signal-class aliases (unit-range, rate, torque, covariance) mark which format each value needs.
 */
#ifndef ADCS_REAL_H
#define ADCS_REAL_H

#include <float.h>
#include <math.h>
#include <stdint.h>

#if defined(ADCS_REAL_FIX)
/* Integer fixed point (docs/fixed-point.md): everything, including the signal-class aliases, the class
 * operations and the trig / sqrt, is defined by adcs_real_fix.h. */
#include "adcs/adcs_real_fix.h"
#elif defined(ADCS_REAL_F64)
typedef double adcs_real_t;
/* cppcheck-suppress misra-c2012-2.5 ; interface macro, docs/deviations.md */
#define ADCS_VARIANT_NAME "f64"
#elif defined(ADCS_REAL_F32)
typedef float adcs_real_t;
#define ADCS_VARIANT_NAME "f32"
#else
#error "define one of ADCS_REAL_F64, ADCS_REAL_F32, ADCS_REAL_FIX"
#endif

#if !defined(ADCS_REAL_FIX)

/* Signal classes. In the floating-point variants they are the same type; in the fixed-point variant each
 * class may get its own Q format (docs/fixed-point.md). */
typedef adcs_real_t adcs_unit_t;   /**< |x| <= ~2: quaternion elements, direction cosines [-] */
typedef adcs_real_t adcs_rate_t;   /**< angular rate [rad/s] */
typedef adcs_real_t adcs_torque_t; /**< torque [N m] and momentum [N m s] */
typedef adcs_real_t adcs_cov_t;    /**< covariance entries [state unit^2] */

/** Convert a literal or parameter (double) to the flight scalar; used at init and for constants. */
static inline adcs_real_t adcs_r(double x) { return (adcs_real_t)x; }
/** Convert a flight scalar to double for telemetry at the app boundary (never inside algorithms). */
static inline double adcs_to_double(adcs_real_t x) { return (double)x; }

static inline adcs_real_t adcs_add(adcs_real_t a, adcs_real_t b) { return a + b; }
static inline adcs_real_t adcs_sub(adcs_real_t a, adcs_real_t b) { return a - b; }
static inline adcs_real_t adcs_mul(adcs_real_t a, adcs_real_t b) { return a * b; }
static inline adcs_real_t adcs_neg(adcs_real_t a) { return -a; }
/** Division; callers guarantee |b| is bounded away from zero. */
static inline adcs_real_t adcs_div(adcs_real_t a, adcs_real_t b) { return a / b; }
static inline adcs_real_t adcs_abs(adcs_real_t a) { return (a < (adcs_real_t)0) ? -a : a; }
static inline adcs_real_t adcs_min(adcs_real_t a, adcs_real_t b) { return (a < b) ? a : b; }
static inline adcs_real_t adcs_max(adcs_real_t a, adcs_real_t b) { return (a > b) ? a : b; }
static inline adcs_real_t adcs_clamp(adcs_real_t x, adcs_real_t lo, adcs_real_t hi)
{
    return adcs_min(adcs_max(x, lo), hi);
}
/** a*b + c (not fused: results stay bit-comparable across host and target). */
static inline adcs_real_t adcs_mac(adcs_real_t a, adcs_real_t b, adcs_real_t c) { return (a * b) + c; }

/** 1 when x is neither NaN nor infinite. */
static inline int adcs_isfinite(adcs_real_t x) { return isfinite(x) ? 1 : 0; }

/* Checking many values at once: acc = adcs_fin_add(acc, x) over them from adcs_fin_start(), then
 * adcs_fin_ok(acc). x - x is exactly 0 for a finite x and NaN for NaN or +-Inf (IEEE 754; the core is never
 * built with -ffinite-math-only), and NaN survives the sum: two FPU instructions per value instead of a
 * classification and a branch. */
typedef adcs_real_t adcs_fin_t;  /**< accumulator of a batch finiteness check */
static inline adcs_fin_t adcs_fin_start(void) { return (adcs_real_t)0; }
static inline adcs_fin_t adcs_fin_add(adcs_fin_t acc, adcs_real_t x) { return acc + (x - x); }
/** 1 when every value added was finite. */
static inline int adcs_fin_ok(adcs_fin_t acc) { return (acc == (adcs_real_t)0) ? 1 : 0; }

#if defined(ADCS_REAL_F64)
static inline adcs_real_t adcs_sqrt(adcs_real_t x) { return sqrt(x); }
#else
static inline adcs_real_t adcs_sqrt(adcs_real_t x) { return sqrtf(x); }
#endif
/** 1/sqrt(x): here exactly 1 / sqrt(x) (two roundings, the bits of the expression it replaces); the fixed-point
 *  variant forms it in one Newton step without a division (adcs_real_fix.h). */
static inline adcs_real_t adcs_rsqrt(adcs_real_t x) { return adcs_div((adcs_real_t)1, adcs_sqrt(x)); }
/** 1/x given r = adcs_rsqrt(x): here the division 1 / x (its bits); the fixed-point variant squares r. */
static inline adcs_real_t adcs_inv_sq(adcs_real_t x, adcs_real_t r)
{
    (void)r;
    return adcs_div((adcs_real_t)1, x);
}
/** sin x, cos x from +, -, *, / only (adcs_real.c), not libm's: the same bits on host and target. Within 2 ulp
 *  (and 1.2e-7 / 2.3e-16 absolute, f32 / f64) for |x| <= 6000 rad (f32) / 1e6 rad (f64), NaN beyond and for a
 *  non-finite x; sin(-0) is +0. */
adcs_real_t adcs_sin(adcs_real_t x);
adcs_real_t adcs_cos(adcs_real_t x);
/** atan2(y, x) in [-pi, pi] [rad] from +, -, *, / only (adcs_real.c), not libm's: the same bits on host and
 *  target. Within 2 ulp of the exact value (f32 and f64, measured on a dense grid); IEEE special cases
 *  (signed zeros, infinities, NaN) as atan2. */
adcs_real_t adcs_atan2(adcs_real_t y, adcs_real_t x);

/* Class-aware operations. The fixed-point variant stores covariance-class values scaled by a fixed power
 * of two (docs/fixed-point.md); in the floating-point variants the scale is 1 and these are identities, so
 * f64 / f32 results are bit-identical to code written without them. */
/** Convert a covariance-class parameter or constant (double, [state unit^2]) to adcs_cov_t. */
static inline adcs_cov_t adcs_cov_r(double x) { return (adcs_cov_t)x; }
/** Covariance-class value to double at the app boundary. */
static inline double adcs_cov_to_double(adcs_cov_t x) { return (double)x; }
/** A quadratic form x^T S^-1 x with S^-1 the inverse of a covariance-class matrix, to a plain scalar. */
static inline adcs_real_t adcs_icov_form(adcs_real_t x) { return x; }
/** Convert a high-gain-class parameter (the H-infinity gains of [001 4.3, 4.4], up to ~1e9) to adcs_real_t. */
static inline adcs_real_t adcs_hgain_r(double x) { return (adcs_real_t)x; }
/** High-gain-class value to double. */
static inline double adcs_hgain_to_double(adcs_real_t x) { return (double)x; }
/** A factor that multiplies a high-gain-class product, so that the result is a plain scalar. */
static inline adcs_real_t adcs_hgain_form(adcs_real_t x) { return x; }
/* Representability of a table value (a double) in the variant, checked before it is converted (table load).
 * no_overflow: within the range of the class, so the conversion does not saturate; fits: also a non-zero value
 * does not become 0. f64 holds every finite double; f32 up to FLT_MAX, a double below the smallest subnormal
 * float becomes 0. The classes are one format here, so cov and hgain values fit like any other. */
#if defined(ADCS_REAL_F64)
static inline int adcs_r_no_overflow(double x) { return (isfinite(x) != 0) ? 1 : 0; }
static inline int adcs_r_fits(double x) { return adcs_r_no_overflow(x); }
#else
static inline int adcs_r_no_overflow(double x) { return (fabs(x) <= (double)FLT_MAX) ? 1 : 0; }
static inline int adcs_r_fits(double x)
{
    return ((adcs_r_no_overflow(x) != 0) && ((x == 0.0) || ((float)x != 0.0F))) ? 1 : 0;
}
#endif
static inline int adcs_cov_no_overflow(double x) { return adcs_r_no_overflow(x); }
static inline int adcs_cov_fits(double x) { return adcs_r_fits(x); }
static inline int adcs_hgain_no_overflow(double x) { return adcs_r_no_overflow(x); }
static inline int adcs_hgain_fits(double x) { return adcs_r_fits(x); }

/** Arithmetic saturations since the last reset (always 0: IEEE arithmetic does not saturate). */
static inline int32_t adcs_num_sat_count(void) { return 0; }
/** Reset the saturation counter (no-op in the floating-point variants). */
static inline void adcs_num_sat_reset(void) { }

#endif /* !ADCS_REAL_FIX */

#endif /* ADCS_REAL_H */
