/**
 * @file adcs_check.h
 * @brief Checks and counters shared by every module: saturating event counters and the range check that
 *        parameter-table validation applies to each entry.
 */
#ifndef ADCS_CHECK_H
#define ADCS_CHECK_H

#include <stdint.h>

#include "adcs/adcs_real.h"

/** Increment an event counter, saturating at INT32_MAX (a counter never wraps to a negative value). */
static inline void adcs_count_inc(int32_t *c)
{
    if (*c < INT32_MAX) {
        *c = *c + 1;
    }
}

/** flags with bit set. Fault and status flags are int32_t (as they travel in the telemetry); the bit operation
 *  is done on their unsigned representation (MISRA 10.1: no bitwise operator on a signed operand). Every flag
 *  value is below 2^31, so the conversion back is exact. */
static inline int32_t adcs_flag_set(int32_t flags, int32_t bit)
{
    const uint32_t u = (uint32_t)flags | (uint32_t)bit;
    return (int32_t)u;
}

/** 1 when flags has any bit of mask set. */
static inline int adcs_flag_any(int32_t flags, int32_t mask)
{
    return (((uint32_t)flags & (uint32_t)mask) != 0U) ? (int)1 : (int)0;
}

/**
 * 1 when x is finite and lo <= x <= hi (table validation; lo and hi are converted with adcs_r). A bound beyond
 * the variant's range (fix: 1e12 in Q23.40) bounds nothing and is not converted: converting it would saturate
 * and count in the run's saturation counter, which a table validated in flight must not touch.
 */
static inline int adcs_in_range(adcs_real_t x, double lo, double hi)
{
    /* if statements, not && / ||: in fix, adcs_r counts saturations (a side effect, MISRA 13.5) */
    int ok = (adcs_isfinite(x) != 0) ? (int)1 : (int)0;
    if ((ok != 0) && (adcs_r_no_overflow(lo) != 0)) {
        if (x < adcs_r(lo)) {
            ok = 0;
        }
    }
    if ((ok != 0) && (adcs_r_no_overflow(hi) != 0)) {
        if (x > adcs_r(hi)) {
            ok = 0;
        }
    }
    return ok;
}

/** The same for a covariance-class value (lo and hi are converted with adcs_cov_r). */
static inline int adcs_cov_in_range(adcs_cov_t x, double lo, double hi)
{
    int ok = (adcs_isfinite(x) != 0) ? (int)1 : (int)0;
    if ((ok != 0) && (adcs_cov_no_overflow(lo) != 0)) {
        if (x < adcs_cov_r(lo)) {
            ok = 0;
        }
    }
    if ((ok != 0) && (adcs_cov_no_overflow(hi) != 0)) {
        if (x > adcs_cov_r(hi)) {
            ok = 0;
        }
    }
    return ok;
}

/* Validation by accumulation: each check adds 1 to *bad when it fails, so that a validation function is a
 * straight list of checks with one exit (MISRA 15.5) and no call in an && / || operand (13.5). The checks are
 * free of side effects: evaluating all of them refuses the same tables as stopping at the first failure. */

/** *bad + 1 unless ok != 0. */
static inline void adcs_req(int32_t *bad, int ok)
{
    if (ok == 0) {
        adcs_count_inc(bad);
    }
}

/** *bad + 1 unless adcs_in_range(x, lo, hi). */
static inline void adcs_req_range(int32_t *bad, adcs_real_t x, double lo, double hi)
{
    adcs_req(bad, adcs_in_range(x, lo, hi));
}

/** *bad + 1 unless adcs_cov_in_range(x, lo, hi). */
static inline void adcs_req_cov_range(int32_t *bad, adcs_cov_t x, double lo, double hi)
{
    adcs_req(bad, adcs_cov_in_range(x, lo, hi));
}

/** *bad + 1 unless x > 0 (NaN fails; 0 is 0 in every class, so it serves adcs_cov_t values too). */
static inline void adcs_req_pos(int32_t *bad, adcs_real_t x)
{
    if (!(x > adcs_r(0.0))) {
        adcs_count_inc(bad);
    }
}

/** *bad + 1 unless lo <= v <= hi (integer entries: counts, flags, enumerations). */
static inline void adcs_req_int(int32_t *bad, int32_t v, int32_t lo, int32_t hi)
{
    if ((v < lo) || (v > hi)) {
        adcs_count_inc(bad);
    }
}

#endif /* ADCS_CHECK_H */
