/**
 * @file adcs_time.h
 * @brief Time-tag arithmetic of the FSW step: saturating differences of int64 microsecond tags (a
 *        tag is input data, any int64 value may arrive: a plain a - b would be signed overflow, undefined
 *        behaviour) and the conversion of a bounded duration to seconds in the variant's scalar.
 */
#ifndef ADCS_TIME_H
#define ADCS_TIME_H

#include <stdint.h>

#include "adcs/adcs_real.h"

/** The most negative tag, INT64_MIN (written out: the C library's macro trips MISRA rule 7.2). */
#define ADCS_TIME_MIN_US ((-INT64_MAX) - 1)

/** a - b [us], saturated to [INT64_MIN, INT64_MAX]: defined for every pair of tags. */
static inline int64_t adcs_time_diff_us(int64_t a, int64_t b)
{
    /* The difference in two's complement, without signed overflow: the unsigned difference wraps (defined), and
     * it overflowed exactly when a and b differ in sign and the result's sign is not a's. Cheaper on a 32-bit core
     * than two 64-bit range comparisons (a few instructions, one branch). */
    const uint64_t ua = (uint64_t)a;
    const uint64_t ub = (uint64_t)b;
    const uint64_t ud = ua - ub;
    const uint64_t signs_differ = ua ^ ub;
    const uint64_t sign_changed = ua ^ ud;
    const uint64_t overflow = (signs_differ & sign_changed) >> 63U;
    int64_t d;
    if (overflow != 0U) {
        d = (a < 0) ? ADCS_TIME_MIN_US : INT64_MAX;
    } else if (ud > (uint64_t)INT64_MAX) {
        const uint64_t m = ~ud; /* 2^64 - 1 - ud, at most INT64_MAX */
        d = -(int64_t)m - 1;    /* = ud - 2^64, without an out-of-range conversion */
    } else {
        d = (int64_t)ud;
    }
    return d;
}

/** Largest duration adcs_time_s converts [us] (1e9 s, the table's longest time entry is 1e5 s); beyond it the
 *  result is this bound's value (a duration the caller has bounded never gets there). */
#define ADCS_TIME_S_MAX_US ((int64_t)1000000000000000)

/**
 * A duration of us microseconds in seconds, us clamped to [0, ADCS_TIME_S_MAX_US]. f64 / f32: us / 1e6,
 * correctly rounded for us < 2^53 (f64) or 2^24 (f32) us. fix: integer only (the step links no float routine),
 * s = us div 1e6 whole seconds plus the remainder r in Q23.40, (r 2^40 + 5e5) div 1e6 (round to nearest; an
 * exact half cannot occur); ADCS_TIME_S_MAX_US is beyond Q23.40's 8388607 s, so the fix result saturates
 * there (counted) for a duration above that.
 */
static inline adcs_real_t adcs_time_s(int64_t us)
{
    const int64_t d = (us < 0) ? (int64_t)0 : ((us > ADCS_TIME_S_MAX_US) ? ADCS_TIME_S_MAX_US : us);
#if defined(ADCS_REAL_FIX)
    const int64_t whole_s = d / (int64_t)1000000;
    const int64_t rem_us = d % (int64_t)1000000;
    adcs_real_t r;
    if (whole_s > (int64_t)8388607) {
        adcs_fix_sat_note();
        r = ADCS_FIX_MAX;
    } else {
        r = (whole_s * ADCS_FIX_ONE) + (((rem_us * ADCS_FIX_ONE) + (int64_t)500000) / (int64_t)1000000);
    }
    return r;
#else
    return adcs_div((adcs_real_t)d, adcs_r(1.0e6));
#endif
}

#endif /* ADCS_TIME_H */
