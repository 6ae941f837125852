/**
 * @file adcs_test.h
 * @brief Shared helpers for the CMocka flight-core tests: requirement tags and per-variant tolerances.
 *
 * Tolerances say what they bound: ADCS_TEST_EPS is a few units in the last place of the variant's scalar
 * for quantities of order 1 (rounding of a handful of operations); tests needing more state why.
 */
#ifndef ADCS_TEST_H
#define ADCS_TEST_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <stdio.h>
#include <math.h>
#include <cmocka.h>

#include "adcs/adcs_real.h"

#define ADCS_TEST_PI 3.14159265358979323846

#if defined(ADCS_REAL_F64)
#define ADCS_TEST_EPS 1.0e-12
#elif defined(ADCS_REAL_FIX)
/* ~110 LSB of Q23.40 (9.1e-13): a handful of roundings of order-1 quantities plus the trig bound. */
#define ADCS_TEST_EPS 1.0e-10
#else
#define ADCS_TEST_EPS 2.0e-6
#endif

/** Per-variant value (f64, f32, fix) for tolerances that are not a multiple of ADCS_TEST_EPS. */
#if defined(ADCS_REAL_F64)
#define ADCS_TEST_PICK(f64, f32, fix) (f64)
#elif defined(ADCS_REAL_FIX)
#define ADCS_TEST_PICK(f64, f32, fix) (fix)
#else
#define ADCS_TEST_PICK(f64, f32, fix) (f32)
#endif

/* Traceability tag ADCS_REQUIREMENT("ID, ID"): the requirement ids (docs/requirements.md) a case verifies. */
#include "adcs_req.h"

/* A flight scalar or a plain number to double: the fixed-point scalar is an integer code (tests are C11). */
#if defined(ADCS_REAL_FIX)
static inline double adcs_test_real_d(adcs_real_t x) { return adcs_to_double(x); }
static inline double adcs_test_other_d(double x) { return x; }
#define ADCS_TEST_D(x) _Generic((x), adcs_real_t: adcs_test_real_d, default: adcs_test_other_d)(x)
/* Absolute floor added to every tolerance in the fix build: 8 LSB of Q23.40 = quantisation of the
 * expected value (0.5 LSB) plus the rounding of the last few operations (0.5 LSB each). */
#define ADCS_TEST_ABS_FLOOR(x) _Generic((x), adcs_real_t: (8.0 / 1099511627776.0), default: 0.0)
#else
#define ADCS_TEST_ABS_FLOOR(x) 0.0
#define ADCS_TEST_D(x) ((double)(x))
#endif

/** Assert |actual - expected| <= tol with a readable message. */
#define ADCS_ASSERT_NEAR(actual, expected, tol)                                                         \
    do {                                                                                                \
        const double adcs_a_ = ADCS_TEST_D(actual);                                                     \
        const double adcs_e_ = ADCS_TEST_D(expected);                                                   \
        if (!(fabs(adcs_a_ - adcs_e_) <= ((double)(tol) + ADCS_TEST_ABS_FLOOR(actual)))) {                                              \
            fail_msg("%s = %.17g, expected %.17g (tol %.3g)", #actual, adcs_a_, adcs_e_, (double)(tol)); \
        }                                                                                               \
    } while (0)

#endif /* ADCS_TEST_H */
