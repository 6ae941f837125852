/**
 * @file adcs_input.c
 * @brief Input checks of the FSW step: star tracker, tachometers, gyro (rules in adcs_input.h).
 */
#include "adcs/adcs_input.h"

#include "adcs/adcs_check.h"

void adcs_input_reject(adcs_fsw_state_t *s, adcs_reject_t why, adcs_fault_t fault, int32_t *faults)
{
    adcs_count_inc(&s->input_reject_count[(int)why]);
    *faults = (int32_t)(*faults | (int32_t)fault);
}

int32_t adcs_input_star_tracker(adcs_fsw_state_t *s, const adcs_fsw_in_t *in, int32_t *faults)
{
    const adcs_fsw_params_t *p = &s->params;
    const int64_t tag = in->st_sample_utime_us;
    if ((s->have_sample != 0) && (tag == s->last_seen_sample_us)) {
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return 0; /* no new sample */
    }
    if ((s->have_sample != 0) && (tag < s->last_seen_sample_us)) {
        adcs_input_reject(s, ADCS_REJECT_STALE, ADCS_FAULT_ST_INVALID, faults);
        return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    s->have_sample = 1;
    s->last_seen_sample_us = tag;
    int ok = 1;
    adcs_reject_t why = ADCS_REJECT_STATUS;
    const adcs_real_t n = adcs_quat_norm(in->st_q_BN); /* NaN for a non-finite q: rejected below first */
    if (in->st_status != ADCS_ST_STATUS_VALID) {
        ok = 0;
    } else if ((adcs_quat_isfinite(in->st_q_BN) == 0) || (adcs_v3_isfinite(in->st_w_BN_B) == 0)) {
        ok = 0;
        why = ADCS_REJECT_NONFINITE;
    } else if (adcs_abs(adcs_sub(n, adcs_r(1.0))) > p->q_unit_tol) {
        ok = 0;
        why = ADCS_REJECT_NOT_UNIT;
    } else if (tag > in->utime_us) {
        ok = 0;
        why = ADCS_REJECT_RANGE;
    } else {
        for (int i = 0; i < 3; ++i) {
            if (adcs_abs(in->st_w_BN_B.v[i]) > p->w_meas_max_rad_s) {
                ok = 0;
                why = ADCS_REJECT_RANGE;
            }
        }
    }
    if (ok == 0) {
        adcs_input_reject(s, why, ADCS_FAULT_ST_INVALID, faults);
        return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    s->q_BN_meas = adcs_quat_unit(in->st_q_BN, n); /* |q| is within q_unit_tol <= 0.1 of 1 */
    s->w_BN_B_meas = in->st_w_BN_B;
    s->last_accepted_sample_us = tag;
    s->have_accepted = 1;
    return 1;
}

void adcs_input_tach(adcs_fsw_state_t *s, const adcs_fsw_in_t *in, int32_t *faults, int32_t valid[ADCS_WHEELS_MAX])
{
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        valid[j] = 0;
        if (j >= s->params.wheels.n_wheels) {
            continue;
        }
        const adcs_torque_t h = in->tach_h_Nms[j];
        if (in->tach_status[j] != ADCS_TACH_STATUS_OK) {
            adcs_input_reject(s, ADCS_REJECT_STATUS, ADCS_FAULT_TACH_INVALID, faults);
        } else if (adcs_isfinite(h) == 0) {
            adcs_input_reject(s, ADCS_REJECT_NONFINITE, ADCS_FAULT_TACH_INVALID, faults);
        } else if (adcs_abs(h) > s->params.h_meas_max_Nms) {
            adcs_input_reject(s, ADCS_REJECT_RANGE, ADCS_FAULT_TACH_INVALID, faults);
        } else {
            s->h_Nms[j] = h;
            valid[j] = 1;
        }
    }
}

void adcs_input_gyro(adcs_fsw_state_t *s, const adcs_fsw_in_t *in, int32_t *faults)
{
    s->gyro_ok = 0;
    if (s->params.gyro == 0) {
        return; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    if (in->gyro_status != ADCS_GYRO_STATUS_VALID) {
        adcs_input_reject(s, ADCS_REJECT_STATUS, ADCS_FAULT_GYRO_INVALID, faults);
        return; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    if (adcs_v3_isfinite(in->gyro_w_B) == 0) {
        adcs_input_reject(s, ADCS_REJECT_NONFINITE, ADCS_FAULT_GYRO_INVALID, faults);
        return; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    for (int i = 0; i < 3; ++i) {
        if (adcs_abs(in->gyro_w_B.v[i]) > s->params.w_meas_max_rad_s) {
            adcs_input_reject(s, ADCS_REJECT_RANGE, ADCS_FAULT_GYRO_INVALID, faults);
            return; /* cppcheck-suppress misra-c2012-15.5 ; early return */
        }
    }
    s->w_gyro = in->gyro_w_B;
    s->gyro_ok = 1;
}
