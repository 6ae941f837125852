/**
 * @file adcs_input.h
 * @brief Input checks of the FSW step (adcs_fsw_step): the star-tracker sample, the wheel tachometers and the
 *        gyro. Each rejection counts one per reason in the state's input_reject_count (adcs_reject_t) and sets
 *        its fault bit; what is accepted is stored in the state, what is rejected leaves the last good value.
 *
 * Rules (times in us; every difference of two tags saturates, adcs_time.h, so any int64 value is defined):
 *  - step time t: it runs when it is 1 us .. st_outage_us after the last step run (the first step always
 *    runs). Otherwise it is refused: REJECT_STALE when it is not after the last one, REJECT_FUTURE when it is
 *    more than st_outage_us ahead; FAULT_ST_INVALID, safe zero-torque output, state unchanged but for the
 *    re-synchronisation count. ADCS_FSW_RESYNC_STEPS (3) such step times in a row, each 1 us .. st_outage_us
 *    after the one before, are a clock that was set: the first ADCS_FSW_RESYNC_STEPS - 1 are refused, the
 *    last runs and becomes the new time base (the time marks - last accepted tag, mode and dwell start - keep their distance to the last
 *    step run; the next sample is judged without the order rule). A single absurd step time (INT64_MAX, a
 *    jump) is refused and the next normal step runs; an absurd first step time is left after
 *    ADCS_FSW_RESYNC_STEPS normal steps. A step time repeated any number of times never re-synchronises.
 *  - star tracker, only what is accepted changes the estimator inputs and the freshness reference (the last
 *    accepted tag). A sample whose tag equals the last judged or the last accepted tag is a re-sent copy:
 *    "no new sample", not a fault. A new sample, age = t - tag:
 *      age < 0 (tag later than the step time): REJECT_FUTURE, not marked as judged (re-sent once the step
 *        time has reached it, it is judged again and may be accepted);
 *      tag before the last accepted tag: REJECT_NONMONOTONIC;
 *      age > st_outage_us: REJECT_STALE (a sample that old would be an outage on arrival);
 *      then non-valid status (REJECT_STATUS), non-finite q or w (REJECT_NONFINITE), ||q| - 1| > q_unit_tol
 *      (REJECT_NOT_UNIT), |w_i| > w_meas_max (REJECT_RANGE).
 *    Each rejection counts once per sample (its tag is remembered only to not count a re-sent copy again) and
 *    sets FAULT_ST_INVALID. An accepted q is normalised and carried from its tag to the step time with the
 *    measured rate, q (x) exp(w age / 2) (adcs_quat_propagate_to; nothing is done at age 0, so a sample
 *    tagged at the step time is used bit for bit as before); the rate is held as measured.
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
