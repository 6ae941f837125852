/**
 * @file adcs_range_probe.h
 * @brief Compile-time hook for the signal-range probe (docs/fixed-point.md, measured ranges).
 *
 * The flight libraries are built without ADCS_RANGE_PROBE: the hook then expands to nothing, its arguments
 * are not evaluated and the object code is the same as without the hook lines. The host range probe
 * (fsw/app/adcs_range_probe.c) builds the f64 core once more with ADCS_RANGE_PROBE defined and provides
 * adcs_range_probe_note, which records the magnitudes of intermediates that the state does not keep
 * (innovations, Cholesky factors, gains, high-gain products).
 */
#ifndef ADCS_RANGE_PROBE_H
#define ADCS_RANGE_PROBE_H

#include <stdint.h>

#include "adcs/adcs_real.h"

#if defined(ADCS_RANGE_PROBE)
/** Record n consecutive values under the signal name (host probe only; never in a flight build). */
void adcs_range_probe_note(const char *name, const adcs_real_t *x, int32_t n);
#define ADCS_RANGE_PROBE_NOTE(name, x, n) adcs_range_probe_note((name), (x), (n))
#else
#define ADCS_RANGE_PROBE_NOTE(name, x, n)
#endif

#endif /* ADCS_RANGE_PROBE_H */
