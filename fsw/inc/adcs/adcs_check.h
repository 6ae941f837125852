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

/**
 * 1 when x is finite and lo <= x <= hi (table validation; lo and hi are converted with adcs_r). A bound beyond
 * the variant's range (fix: 1e12 in Q23.40) bounds nothing and is not converted: converting it would saturate
 * and count in the run's saturation counter, which a table validated in flight must not touch.
 */
static inline int adcs_in_range(adcs_real_t x, double lo, double hi)
{
    return (adcs_isfinite(x) != 0) && ((adcs_r_no_overflow(lo) == 0) || !(x < adcs_r(lo))) &&
           ((adcs_r_no_overflow(hi) == 0) || !(x > adcs_r(hi)));
}

/** The same for a covariance-class value (lo and hi are converted with adcs_cov_r). */
static inline int adcs_cov_in_range(adcs_cov_t x, double lo, double hi)
{
    return (adcs_isfinite(x) != 0) && ((adcs_cov_no_overflow(lo) == 0) || !(x < adcs_cov_r(lo))) &&
           ((adcs_cov_no_overflow(hi) == 0) || !(x > adcs_cov_r(hi)));
}

#endif /* ADCS_CHECK_H */
