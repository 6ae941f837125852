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
#else
#define ADCS_TEST_EPS 2.0e-6
#endif

/** Traceability tag: prints the requirement ids (docs/requirements.md) a test case verifies. */
#define ADCS_REQUIREMENT(ids) print_message("[REQ] %s\n", ids)

/** Assert |actual - expected| <= tol with a readable message. */
#define ADCS_ASSERT_NEAR(actual, expected, tol)                                                         \
    do {                                                                                                \
        const double adcs_a_ = (double)(actual);                                                        \
        const double adcs_e_ = (double)(expected);                                                      \
        if (!(fabs(adcs_a_ - adcs_e_) <= (double)(tol))) {                                              \
            fail_msg("%s = %.17g, expected %.17g (tol %.3g)", #actual, adcs_a_, adcs_e_, (double)(tol)); \
        }                                                                                               \
    } while (0)

#endif /* ADCS_TEST_H */
