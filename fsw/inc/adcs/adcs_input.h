/**
 * @file adcs_input.h
 * @brief Input checks of the FSW step (adcs_fsw_step): the star-tracker sample, the wheel tachometers and the
 *        gyro. Each rejection counts one per reason in the state's input_reject_count (adcs_reject_t) and sets
 *        its fault bit; what is accepted is stored in the state, what is rejected leaves the last good value.
 *
 * Rules:
 *  - step time: utime must increase from step to step; otherwise REJECT_STALE, FAULT_ST_INVALID and the
 *    step is not run (adcs_fsw.c: safe zero-torque output, state unchanged).
 *  - star tracker: a sample is new when its time tag is newer than the newest tag seen (accepted or
 *    rejected, so a re-sent bad sample is counted once); an unchanged tag is "no new sample", not a fault;
 *    a tag going backwards is REJECT_STALE. A new sample is rejected for a non-valid status
 *    (REJECT_STATUS), non-finite q or w (REJECT_NONFINITE), ||q| - 1| > q_unit_tol (REJECT_NOT_UNIT),
 *    |w_i| > w_meas_max or a tag later than the step time (REJECT_RANGE). Rejections set FAULT_ST_INVALID.
 *  - tach, per installed wheel: non-OK status, non-finite or |h| > h_meas_max are rejected
 *    (FAULT_TACH_INVALID) and the last accepted momentum is held for the momentum limit.
 *  - gyro (params.gyro = 1): non-valid status, non-finite or |w_i| > w_meas_max are rejected
 *    (FAULT_GYRO_INVALID) and the last good rate is held.
 */
#ifndef ADCS_INPUT_H
#define ADCS_INPUT_H

#include <stdint.h>

#include "adcs/adcs_fsw.h"

/** Count one rejection for why and set fault in *faults. */
void adcs_input_reject(adcs_fsw_state_t *s, adcs_reject_t why, adcs_fault_t fault, int32_t *faults);
/** The star-tracker sample of this step: 1 when a new sample was accepted (stored in the state). */
int32_t adcs_input_star_tracker(adcs_fsw_state_t *s, const adcs_fsw_in_t *in, int32_t *faults);
/** The tachometers: valid[j] = 1 for an installed wheel whose sample was accepted (stored in s->h_Nms). */
void adcs_input_tach(adcs_fsw_state_t *s, const adcs_fsw_in_t *in, int32_t *faults, int32_t valid[ADCS_WHEELS_MAX]);
/** The gyro sample when a gyro is installed (s->gyro_ok = 1 when accepted, s->w_gyro updated). */
void adcs_input_gyro(adcs_fsw_state_t *s, const adcs_fsw_in_t *in, int32_t *faults);

#endif /* ADCS_INPUT_H */
