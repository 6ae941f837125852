/**
 * @file adcs_input.c
 * @brief Input checks of the FSW step: star tracker, tachometers, gyro (rules in adcs_input.h).
 */
#include "adcs/adcs_input.h"

#include "adcs/adcs_check.h"
#include "adcs/adcs_time.h"

void adcs_input_reject(adcs_fsw_state_t *s, adcs_reject_t why, adcs_fault_t fault, int32_t *faults)
{
    adcs_count_inc(&s->input_reject_count[(int)why]);
    *faults = adcs_flag_set(*faults, (int32_t)fault);
}

/* 1 when tag is a re-sent copy: of the last sample judged, or of the last one accepted ("no new sample"). */
static int32_t sample_is_copy(const adcs_fsw_state_t *s, int64_t tag)
{
    return (((s->have_sample != 0) && (tag == s->last_seen_sample_us)) ||
            ((s->have_order != 0) && (tag == s->last_accepted_sample_us))) ? (int32_t)1 : (int32_t)0;
}

/* The time checks of a new sample: its age at the step time t [us] (>= 0, bounded), or -1 when it is refused
 * (counted). A future tag is not marked as seen: re-sent once the step time has reached it, it is judged again. */
static int64_t sample_age_us(adcs_fsw_state_t *s, int64_t tag, int64_t t, int32_t *faults)
{
    int64_t age = adcs_time_diff_us(t, tag); /* saturated: any pair of tags */
    if (age < 0) {
        adcs_input_reject(s, ADCS_REJECT_FUTURE, ADCS_FAULT_ST_INVALID, faults);
        age = -1;
    } else {
        s->have_sample = 1; /* judged once: a re-sent copy is "no new sample", not a second rejection */
        s->last_seen_sample_us = tag;
        if ((s->have_order != 0) && (tag < s->last_accepted_sample_us)) {
            adcs_input_reject(s, ADCS_REJECT_NONMONOTONIC, ADCS_FAULT_ST_INVALID, faults);
            age = -1;
        } else if (age > s->params.st_outage_us) {
            adcs_input_reject(s, ADCS_REJECT_STALE, ADCS_FAULT_ST_INVALID, faults);
            age = -1;
        } else {
            /* accepted by the time checks: age in [0, st_outage_us] */
        }
    }
    return age;
}

int32_t adcs_input_star_tracker(adcs_fsw_state_t *s, const adcs_fsw_in_t *in, int32_t *faults)
{
    const adcs_fsw_params_t *p = &s->params;
    const int64_t tag = in->st_sample_utime_us;
    if (sample_is_copy(s, tag) != 0) {
        return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return: no new sample */
    }
    const int64_t age_us = sample_age_us(s, tag, in->utime_us, faults);
    if (age_us < 0) {
        return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return: refused by the time checks */
    }
    int ok = 1;
    adcs_reject_t why = ADCS_REJECT_STATUS;
    const adcs_quat_t *qm = &in->st_q_BN;
    const adcs_real_t ss = adcs_mac(qm->q[3], qm->q[3], adcs_mac(qm->q[2], qm->q[2], adcs_mac(qm->q[1], qm->q[1],
                                                                                      adcs_mul(qm->q[0], qm->q[0]))));
    /* 1/|q| and |q| = |q|^2 / |q| without a square root and a division; a norm at or below 1/2 is refused as not
     * unit whatever its value (q_unit_tol <= 0.1), so it is not formed (0; NaN stays NaN: rejected below first) */
    const int32_t big = (ss > adcs_r(0.25)) ? (int32_t)1 : (int32_t)0;
    const adcs_real_t inv = (big != 0) ? adcs_rsqrt(ss) : adcs_r(0.0);
    const adcs_real_t n = (big != 0) ? adcs_mul(ss, inv) : ((adcs_isfinite(ss) != 0) ? adcs_r(0.0) : ss);
    if (in->st_status != ADCS_ST_STATUS_VALID) {
        ok = 0;
    } else if ((adcs_quat_isfinite(in->st_q_BN) == 0) || (adcs_v3_isfinite(in->st_w_BN_B) == 0)) {
        ok = 0;
        why = ADCS_REJECT_NONFINITE;
    } else if (adcs_abs(adcs_sub(n, adcs_r(1.0))) > p->q_unit_tol) {
        ok = 0;
        why = ADCS_REJECT_NOT_UNIT;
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
    s->q_BN_meas = adcs_quat_unit_inv(in->st_q_BN, inv); /* |q| is within q_unit_tol <= 0.1 of 1 */
    s->w_BN_B_meas = in->st_w_BN_B;
    if (age_us > 0) {
        /* the attitude of the tag carried to the step time with the measured rate: q (x) exp(w age / 2)
         * (age <= st_outage_us, |w_i| <= w_meas_max); the rate is held as measured */
        adcs_quat_propagate_to(&s->q_BN_meas, s->w_BN_B_meas.v, adcs_time_s(age_us));
    }
    s->last_accepted_sample_us = tag;
    s->since_sample_us = age_us; /* the step time minus this tag */
    s->have_accepted = 1;
    s->have_order = 1;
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
