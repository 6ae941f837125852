/**
 * @file adcs_fsw.c
 * @brief Fixed-step FSW: parameter-table validation and the step
 *        (validate inputs -> estimate -> control -> wheel limits -> outputs and telemetry).
 *
 * Input rules (each rejection sets a fault bit and counts one per reason in input_reject_count):
 *  - step time: utime must increase from step to step; otherwise REJECT_STALE, FAULT_ST_INVALID and the
 *    step is not run (safe zero-torque output, state unchanged).
 *  - star tracker: a sample is new when its time tag is newer than the newest tag seen (accepted or
 *    rejected, so a re-sent bad sample is counted once); an unchanged tag is "no new sample", not a fault;
 *    a tag going backwards is REJECT_STALE. A new sample is rejected for a non-valid status
 *    (REJECT_STATUS), non-finite q or w (REJECT_NONFINITE), ||q| - 1| > q_unit_tol (REJECT_NOT_UNIT),
 *    |w_i| > w_meas_max or a tag later than the step time (REJECT_RANGE). Rejections set FAULT_ST_INVALID.
 *  - tach, per installed wheel: non-OK status, non-finite or |h| > h_meas_max are rejected
 *    (FAULT_TACH_INVALID) and the last accepted momentum is held for the momentum limit.
 * The output is checked last: any non-finite value zeroes the commands, resets the estimator and raises
 * FAULT_EST_DIVERGED, so the step never emits NaN/Inf.
 */
#include "adcs/adcs_fsw.h"
#include "adcs/adcs_check.h"

#include <stddef.h>

#include "adcs/adcs_spd3.h"

#define ADCS_FSW_RAD2DEG 57.295779513082320876798
#define ADCS_FSW_Q_REF_TOL 1.0e-6   /* the reference attitude must be unit to this */
#define ADCS_FSW_J_SYM_TOL 1.0e-9   /* [kg m^2] inertia symmetry */
#define ADCS_FSW_J_MIN_PIVOT 1.0e-9 /* [kg m^2] inertia Cholesky pivots */

/* Derived module tables: the FSW period and the estimator choice are the single source of truth. */
static void derive(const adcs_fsw_params_t *p, adcs_ekf_params_t *ekf, adcs_wheels_params_t *wh,
                   adcs_ctrl_pd_params_t *pd)
{
    *ekf = p->ekf;
    ekf->dt_s = p->dt_s;
    ekf->form = (p->estimator == (int32_t)ADCS_EST_EKF_AS_PUBLISHED) ? (int32_t)ADCS_EKF_FORM_AS_PUBLISHED
                                                                      : (int32_t)ADCS_EKF_FORM_TANGENT;
    *wh = p->wheels;
    wh->dt_s = p->dt_s;
    pd->kp = p->kp;
    pd->kd = p->kd;
    for (int i = 0; i < 3; ++i) { pd->J_B[i] = p->J_B[i][i]; }
}

/* Derived MEKF entries: period, inertia (and its inverse) and the gyro flag come from the FSW table. */
static adcs_status_t derive_mekf(const adcs_fsw_params_t *p, adcs_mekf_params_t *m)
{
    *m = p->mekf;
    m->dt_s = p->dt_s;
    m->use_gyro = p->gyro;
    adcs_mat3_t j;
    adcs_mat3_t ji;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            j.m[r][c] = p->J_B[r][c];
            m->J_B[r][c] = p->J_B[r][c];
        }
    }
    if (adcs_m3_spd_inverse(&j, adcs_r(ADCS_FSW_J_MIN_PIVOT), &ji) != ADCS_OK) {
        return ADCS_E_PARAM;
    }
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) { m->J_inv[r][c] = ji.m[r][c]; }
    }
    return ADCS_OK;
}

/* Derived controller / FDIR entries: period, torque limit and inertia come from the FSW table. */
static void derive_ctrl(adcs_fsw_params_t *p)
{
    p->robust_pd.dt_s = p->dt_s;
    p->robust_pd.u_max_Nm = p->wheels.torque_max_Nm;
    p->robust_pid.dt_s = p->dt_s;
    p->robust_pid.u_max_Nm = p->wheels.torque_max_Nm;
    p->ua.dt_s = p->dt_s;
    p->ua.u_max_Nm = p->wheels.torque_max_Nm;
    for (int i = 0; i < 3; ++i) { p->ua.J_B[i] = p->J_B[i][i]; }
    p->fdir.dt_s = p->dt_s;
}

static int valid_controller(int32_t c)
{
    return (c == (int32_t)ADCS_CTRL_PD_EMPIRICAL) || (c == (int32_t)ADCS_CTRL_ROBUST_PD) ||
           (c == (int32_t)ADCS_CTRL_ROBUST_PID) || (c == (int32_t)ADCS_CTRL_UNDERACTUATED);
}

static adcs_status_t validate_modes(const adcs_fsw_params_t *p)
{
    adcs_fsw_params_t d = *p;
    derive_ctrl(&d);
    if ((adcs_ctrl_robust_params_validate(&d.robust_pd) != ADCS_OK) || (d.robust_pd.integral != 0) ||
        (adcs_ctrl_robust_params_validate(&d.robust_pid) != ADCS_OK) || (d.robust_pid.integral != 1) ||
        (adcs_ctrl_ua_params_validate(&d.ua) != ADCS_OK) || (adcs_fdir_params_validate(&d.fdir) != ADCS_OK)) {
        return ADCS_E_PARAM;
    }
    if ((p->ua_axis < 0) || (p->ua_axis > 2)) {
        return ADCS_E_PARAM;
    }
    if (!adcs_in_range(p->rd_exit_rad_s, 1.0e-6, 10.0) || !adcs_in_range(p->rd_enter_rad_s, 1.0e-6, 10.0) ||
        !(p->rd_enter_rad_s > p->rd_exit_rad_s) || !adcs_in_range(p->rd_gain, 1.0e-6, 100.0)) {
        return ADCS_E_PARAM;
    }
    if ((p->rd_dwell_us < 0) || (p->rd_dwell_us > (int64_t)1000000000) || (p->st_fallback_us < p->st_outage_us) ||
        (p->st_fallback_us > (int64_t)100000000000) || (p->mode_min_dwell_us < 0) ||
        (p->mode_min_dwell_us > (int64_t)1000000000)) {
        return ADCS_E_PARAM;
    }
    return ADCS_OK;
}

static adcs_status_t validate_inertia(const adcs_fsw_params_t *p)
{
    adcs_mat3_t j;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            if (!adcs_in_range(p->J_B[r][c], -1.0e6, 1.0e6)) {
                return ADCS_E_PARAM;
            }
            j.m[r][c] = p->J_B[r][c];
        }
    }
    return (adcs_m3_is_spd(&j, adcs_r(ADCS_FSW_J_SYM_TOL), adcs_r(ADCS_FSW_J_MIN_PIVOT)) != 0) ? ADCS_OK
                                                                                              : ADCS_E_PARAM;
}

adcs_status_t adcs_fsw_params_validate(const adcs_fsw_params_t *p)
{
    if (p == NULL) {
        return ADCS_E_NULL;
    }
    adcs_ekf_params_t ekf;
    adcs_wheels_params_t wh;
    adcs_ctrl_pd_params_t pd;
    if (!adcs_in_range(p->dt_s, 1.0e-4, 1.0)) {
        return ADCS_E_PARAM;
    }
    if (validate_inertia(p) != ADCS_OK) {
        return ADCS_E_PARAM;
    }
    if ((p->estimator != (int32_t)ADCS_EST_RAW) && (p->estimator != (int32_t)ADCS_EST_EKF) &&
        (p->estimator != (int32_t)ADCS_EST_EKF_AS_PUBLISHED) && (p->estimator != (int32_t)ADCS_EST_MEKF)) {
        return ADCS_E_PARAM;
    }
    if ((p->gyro != 0) && (p->gyro != 1)) {
        return ADCS_E_PARAM;
    }
    {
        adcs_mekf_params_t mk;
        if ((derive_mekf(p, &mk) != ADCS_OK) || (adcs_mekf_params_validate(&mk) != ADCS_OK)) {
            return ADCS_E_PARAM;
        }
    }
    if ((valid_controller(p->controller) == 0) || (validate_modes(p) != ADCS_OK)) {
        return ADCS_E_PARAM;
    }
    derive(p, &ekf, &wh, &pd);
    if ((adcs_ctrl_pd_params_validate(&pd) != ADCS_OK) || (adcs_ekf_params_validate(&ekf) != ADCS_OK) ||
        (adcs_wheels_params_validate(&wh) != ADCS_OK)) {
        return ADCS_E_PARAM;
    }
    int32_t n_en = 0;
    for (int j = 0; j < wh.n_wheels; ++j) { n_en = n_en + wh.enabled[j]; }
    if (n_en < 1) {
        return ADCS_E_PARAM;
    }
    if (!adcs_in_range(p->q_unit_tol, 1.0e-9, 0.1) || !adcs_in_range(p->w_meas_max_rad_s, 1.0e-6, 10.0) ||
        !adcs_in_range(p->h_meas_max_Nms, 0.0, 1.0e3) || (p->h_meas_max_Nms < wh.h_max_Nms)) {
        return ADCS_E_PARAM;
    }
    if ((p->st_outage_us <= 0) || (p->st_outage_us > (int64_t)1000000000)) {
        return ADCS_E_PARAM;
    }
    if (adcs_quat_isfinite(p->q_BN_ref) == 0) {
        return ADCS_E_PARAM;
    }
    if (adcs_abs(adcs_sub(adcs_quat_norm(p->q_BN_ref), adcs_r(1.0))) > adcs_r(ADCS_FSW_Q_REF_TOL)) {
        return ADCS_E_PARAM;
    }
    for (int i = 0; i < 3; ++i) {
        if (!adcs_in_range(p->w_BN_B_ref.v[i], -1.0e3, 1.0e3) ||
            (adcs_abs(p->w_BN_B_ref.v[i]) > p->w_meas_max_rad_s)) {
            return ADCS_E_PARAM;
        }
    }
    return ADCS_OK;
}

/*
 * Axis the usable wheels (configured enabled and not failed) cannot torque: -1 when they span 3-D,
 * 0..2 when they span a plane whose normal is within 8 deg of that body axis (|n_f| >= 0.99), -2 otherwise
 * (fewer than two independent axes, or a plane the underactuated law of [001 3.3.3] does not cover).
 */
static int32_t fsw_unactuated_axis(const adcs_wheels_params_t *wp, const int32_t failed[ADCS_WHEELS_MAX],
                                   adcs_mat3_t *g)
{
    int32_t use[ADCS_WHEELS_MAX];
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        use[j] = ((j < wp->n_wheels) && (wp->enabled[j] != 0) && (failed[j] == 0)) ? (int32_t)1 : (int32_t)0;
    }
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            adcs_real_t acc = adcs_r(0.0);
            for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
                if (use[j] != 0) {
                    acc = adcs_mac(wp->axis_B[j].v[r], wp->axis_B[j].v[c], acc);
                }
            }
            g->m[r][c] = acc;
        }
    }
    if (adcs_m3_is_spd(g, adcs_r(1.0e-6), adcs_r(1.0e-6)) != 0) {
        return -1;
    }
    adcs_vec3_t best = adcs_v3_zero();
    adcs_real_t best_n = adcs_r(0.0);
    for (int a = 0; a < ADCS_WHEELS_MAX; ++a) {
        for (int b = a + 1; b < ADCS_WHEELS_MAX; ++b) {
            if ((use[a] != 0) && (use[b] != 0)) {
                const adcs_vec3_t c = adcs_v3_cross(wp->axis_B[a], wp->axis_B[b]);
                const adcs_real_t n = adcs_v3_norm(c);
                if (n > best_n) {
                    best_n = n;
                    best = c;
                }
            }
        }
    }
    if (!(best_n > adcs_r(0.1))) {
        return -2;
    }
    int32_t f = 0;
    for (int i = 1; i < 3; ++i) {
        if (adcs_abs(best.v[i]) > adcs_abs(best.v[f])) {
            f = (int32_t)i;
        }
    }
    return (adcs_abs(best.v[f]) >= adcs_mul(adcs_r(0.99), best_n)) ? f : -2;
}

adcs_status_t adcs_fsw_init(adcs_fsw_state_t *state, const adcs_fsw_params_t *params)
{
    if (state == NULL) {
        return ADCS_E_NULL;
    }
    state->initialized = 0;
    if (params == NULL) {
        return ADCS_E_NULL;
    }
    const adcs_status_t st = adcs_fsw_params_validate(params);
    if (st != ADCS_OK) {
        return st;
    }
    adcs_num_sat_reset(); /* fix: the sticky arithmetic saturation counter starts with the run */
    state->params = *params;
    derive(params, &state->params.ekf, &state->params.wheels, &state->pd);
    derive_ctrl(&state->params);
    (void)derive_mekf(params, &state->params.mekf); /* validated above */
    state->mode = (int32_t)ADCS_MODE_STANDBY;
    state->step = 0;
    state->last_utime_us = 0;
    state->have_step = 0;
    state->last_seen_sample_us = 0;
    state->last_accepted_sample_us = 0;
    state->have_sample = 0;
    state->have_accepted = 0;
    state->q_BN_meas = adcs_quat_identity();
    state->w_BN_B_meas = adcs_v3_zero();
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { state->h_Nms[j] = adcs_r(0.0); }
    adcs_ekf_init(&state->ekf);
    adcs_mekf_init(&state->mekf);
    state->w_gyro = adcs_v3_zero();
    state->gyro_ok = 0;
    adcs_wheels_init(&state->wheels);
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) { state->input_reject_count[i] = 0; }
    adcs_ctrl_robust_init(&state->robust);
    adcs_ctrl_ua_init(&state->ua);
    adcs_fdir_init(&state->fdir);
    {
        /* Allocation cache of the wheels the first step will use (none failed yet): no costly first step. */
        int32_t usable[ADCS_WHEELS_MAX];
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            usable[j] = (state->fdir.failed[j] == 0) ? (int32_t)1 : (int32_t)0;
        }
        (void)adcs_wheels_prepare(&state->params.wheels, &state->wheels, usable);
    }
    state->active_ctrl = (int32_t)ADCS_CTRL_NONE;
    state->mode_reason = (int32_t)ADCS_REASON_INIT;
    state->mode_since_us = 0;
    state->mode_transitions = 0;
    state->rd_sat_count = 0;
    state->rd_low = 0;
    state->rd_low_since_us = 0;
    state->w_dr = adcs_v3_zero();
    state->u_prev_B = adcs_v3_zero();
    adcs_mat3_t j;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) { j.m[r][c] = params->J_B[r][c]; }
    }
    (void)adcs_m3_spd_inverse(&j, adcs_r(ADCS_FSW_J_MIN_PIVOT), &state->J_inv); /* SPD checked above */
    state->ua_axis = fsw_unactuated_axis(&state->params.wheels, state->fdir.failed, &state->work.gram);
    state->initialized = 1;
    return ADCS_OK;
}

static void reject(adcs_fsw_state_t *s, adcs_reject_t why, adcs_fault_t fault, int32_t *faults)
{
    adcs_count_inc(&s->input_reject_count[(int)why]);
    *faults = (int32_t)(*faults | (int32_t)fault);
}

/* Star-tracker sample: 1 when a new sample was accepted this step (stored in the state). */
static int32_t check_star_tracker(adcs_fsw_state_t *s, const adcs_fsw_in_t *in, int32_t *faults)
{
    const adcs_fsw_params_t *p = &s->params;
    const int64_t tag = in->st_sample_utime_us;
    if ((s->have_sample != 0) && (tag == s->last_seen_sample_us)) {
        return 0; /* no new sample */
    }
    if ((s->have_sample != 0) && (tag < s->last_seen_sample_us)) {
        reject(s, ADCS_REJECT_STALE, ADCS_FAULT_ST_INVALID, faults);
        return 0;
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
        reject(s, why, ADCS_FAULT_ST_INVALID, faults);
        return 0;
    }
    s->q_BN_meas = adcs_quat_unit(in->st_q_BN, n); /* |q| is within q_unit_tol <= 0.1 of 1 */
    s->w_BN_B_meas = in->st_w_BN_B;
    s->last_accepted_sample_us = tag;
    s->have_accepted = 1;
    return 1;
}

static void check_tach(adcs_fsw_state_t *s, const adcs_fsw_in_t *in, int32_t *faults,
                       int32_t valid[ADCS_WHEELS_MAX])
{
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        valid[j] = 0;
        if (j >= s->params.wheels.n_wheels) {
            continue;
        }
        const adcs_torque_t h = in->tach_h_Nms[j];
        if (in->tach_status[j] != ADCS_TACH_STATUS_OK) {
            reject(s, ADCS_REJECT_STATUS, ADCS_FAULT_TACH_INVALID, faults);
        } else if (adcs_isfinite(h) == 0) {
            reject(s, ADCS_REJECT_NONFINITE, ADCS_FAULT_TACH_INVALID, faults);
        } else if (adcs_abs(h) > s->params.h_meas_max_Nms) {
            reject(s, ADCS_REJECT_RANGE, ADCS_FAULT_TACH_INVALID, faults);
        } else {
            s->h_Nms[j] = h;
            valid[j] = 1;
        }
    }
}

/* Gyro sample (when installed): status, finite, |w_i| <= w_meas_max; otherwise the last good rate is held. */
static void check_gyro(adcs_fsw_state_t *s, const adcs_fsw_in_t *in, int32_t *faults)
{
    s->gyro_ok = 0;
    if (s->params.gyro == 0) {
        return;
    }
    if (in->gyro_status != ADCS_GYRO_STATUS_VALID) {
        reject(s, ADCS_REJECT_STATUS, ADCS_FAULT_GYRO_INVALID, faults);
        return;
    }
    if (adcs_v3_isfinite(in->gyro_w_B) == 0) {
        reject(s, ADCS_REJECT_NONFINITE, ADCS_FAULT_GYRO_INVALID, faults);
        return;
    }
    for (int i = 0; i < 3; ++i) {
        if (adcs_abs(in->gyro_w_B.v[i]) > s->params.w_meas_max_rad_s) {
            reject(s, ADCS_REJECT_RANGE, ADCS_FAULT_GYRO_INVALID, faults);
            return;
        }
    }
    s->w_gyro = in->gyro_w_B;
    s->gyro_ok = 1;
}

/* Wheel momentum in body axes, sum of a_j h_j over the installed wheels (last good tach values). */
static adcs_vec3_t wheel_momentum_B(const adcs_fsw_state_t *s)
{
    adcs_vec3_t h = adcs_v3_zero();
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if (j < s->params.wheels.n_wheels) {
            h = adcs_v3_add(h, adcs_v3_scale(s->params.wheels.axis_B[j], s->h_Nms[j]));
        }
    }
    return h;
}

/* Safe output, the fields out_counters does not write: zero commands, identity attitudes. */
static void out_clear_data(adcs_fsw_out_t *out)
{
    out->utime_us = 0;
    out->step = 0;
    out->mode = (int32_t)ADCS_MODE_STANDBY;
    out->est_initialized = 0;
    out->q_BN_est = adcs_quat_identity();
    out->w_BN_B_est = adcs_v3_zero();
    out->n_state = 0;
    for (int i = 0; i < ADCS_FSW_P_DIAG_MAX; ++i) { out->P_diag[i] = adcs_r(0.0); }
    out->q_err = adcs_quat_identity();
    out->err_B_deg = adcs_v3_zero();
    out->err_angle_deg = adcs_r(0.0);
    out->torque_body_Nm = adcs_v3_zero();
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        out->torque_wheel_Nm[j] = adcs_r(0.0);
        out->wheel_enabled[j] = 0;
    }
    out->fault_flags = 0;
    out->ua_kD = adcs_r(0.0);
}

/* The fields of out_counters, zero: when there is no state to copy them from. */
static void out_clear_counters(adcs_fsw_out_t *out)
{
    out->controller = (int32_t)ADCS_CTRL_NONE;
    out->estimator = (int32_t)ADCS_EST_RAW;
    out->n_wheels = 0;
    out->torque_clip_count = 0;
    out->momentum_limit_count = 0;
    out->innov_reject_count = 0;
    out->est_reinit_count = 0;
    out->num_sat_count = 0;
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) { out->input_reject_count[i] = 0; }
    out->mode_reason = (int32_t)ADCS_REASON_INIT;
    out->mode_since_utime_us = 0;
    out->mode_transition_count = 0;
    out->ctrl_sat_count = 0;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { out->wheel_failed[j] = 0; }
    out->ua_axis = -1;
}

/* Every field of out_counters must be written here (out_clear_data leaves them). */
static void out_counters(const adcs_fsw_state_t *s, adcs_fsw_out_t *out)
{
    out->controller = s->params.controller;
    out->estimator = s->params.estimator;
    out->n_wheels = s->params.wheels.n_wheels;
    out->torque_clip_count = s->wheels.torque_clip_count;
    out->momentum_limit_count = s->wheels.momentum_limit_count;
    const int32_t mekf = (s->params.estimator == (int32_t)ADCS_EST_MEKF) ? (int32_t)1 : (int32_t)0;
    out->innov_reject_count = (mekf != 0) ? s->mekf.reject_count : s->ekf.reject_count;
    out->est_reinit_count = (mekf != 0) ? s->mekf.reinit_count : s->ekf.reinit_count;
    out->num_sat_count = adcs_num_sat_count();
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) { out->input_reject_count[i] = s->input_reject_count[i]; }
    out->mode_reason = s->mode_reason;
    out->mode_since_utime_us = s->mode_since_us;
    out->mode_transition_count = s->mode_transitions;
    int64_t sat = (int64_t)s->robust.sat_count + (int64_t)s->ua.sat_count + (int64_t)s->rd_sat_count;
    out->ctrl_sat_count = (sat > (int64_t)INT32_MAX) ? INT32_MAX : (int32_t)sat;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { out->wheel_failed[j] = s->fdir.failed[j]; }
    out->ua_axis = (s->mode == (int32_t)ADCS_MODE_UNDERACTUATED) ? s->ua_axis : -1;
}

/* MEKF (docs/mekf.md): attitude and rate for the controller. */
static int32_t estimate_mekf(adcs_fsw_state_t *s, int32_t meas_new, adcs_vec3_t u_applied, adcs_fsw_out_t *out,
                             int32_t *faults)
{
    adcs_mekf_in_t *min = &s->work.mekf.in;
    adcs_mekf_out_t *mout = &s->work.mekf.out;
    min->u_B = u_applied;
    min->h_B = wheel_momentum_B(s);
    min->w_gyro = s->w_gyro;
    min->gyro_valid = s->gyro_ok;
    min->q_BN_meas = s->q_BN_meas;
    min->w_BN_B_meas = s->w_BN_B_meas;
    min->meas_new = meas_new;
    (void)adcs_mekf_step(&s->params.mekf, &s->mekf, min, mout);
    if (mout->diverged != 0) {
        *faults = (int32_t)(*faults | (int32_t)ADCS_FAULT_EST_DIVERGED);
    }
    out->q_BN_est = mout->q_BN;
    out->n_state = ADCS_MEKF_N;
    for (int i = 0; i < ADCS_MEKF_N; ++i) { out->P_diag[i] = mout->P_diag[i]; }
    if (s->mekf.initialized != 0) {
        out->w_BN_B_est = mout->w_BN_B;
    }
    return s->mekf.initialized;
}

/* Estimation. Returns 1 when the estimate is initialised. */
static int32_t estimate(adcs_fsw_state_t *s, int32_t meas_new, adcs_vec3_t u_applied, adcs_fsw_out_t *out,
                        int32_t *faults)
{
    if (s->params.estimator == (int32_t)ADCS_EST_MEKF) {
        return estimate_mekf(s, meas_new, u_applied, out, faults);
    }
    if (s->params.estimator == (int32_t)ADCS_EST_RAW) {
        /* Raw sensor [001 4.1]: the last accepted measurement is the estimate, held between samples. */
        out->q_BN_est = s->q_BN_meas;
        out->n_state = 0;
        return s->have_accepted;
    }
    adcs_ekf_in_t *ein = &s->work.ekf.in;
    adcs_ekf_out_t *eout = &s->work.ekf.out;
    ein->w_BN_B = (s->params.gyro != 0) ? s->w_gyro : s->w_BN_B_meas; /* held sample, or the gyro */
    ein->q_BN_meas = s->q_BN_meas;
    ein->meas_new = meas_new;
    (void)adcs_ekf_step(&s->params.ekf, &s->ekf, ein, eout);
    if (eout->diverged != 0) {
        *faults = (int32_t)(*faults | (int32_t)ADCS_FAULT_EST_DIVERGED);
    }
    out->q_BN_est = eout->q_BN;
    out->n_state = 4;
    for (int i = 0; i < 4; ++i) { out->P_diag[i] = eout->P_diag[i]; }
    return s->ekf.initialized;
}

/* Log a transition (mode change, or forced: an event inside a mode such as a wheel lost with 3-D
 * actuation left). Resets the rate-damping dwell timer. */
static void set_mode(adcs_fsw_state_t *s, int32_t mode, adcs_reason_t why, int64_t t_us, int force)
{
    if ((mode == s->mode) && (force == 0)) {
        return;
    }
    s->mode = mode;
    s->mode_reason = (int32_t)why;
    s->mode_since_us = t_us;
    adcs_count_inc(&s->mode_transitions);
    s->rd_low = 0;
    s->rd_low_since_us = t_us;
}

/* Mode the actuation allows: POINTING (3-D), UNDERACTUATED (one body axis lost), RATE_DAMPING (else). */
static int32_t base_mode(const adcs_fsw_state_t *s)
{
    int32_t m;
    if (s->ua_axis == -1) {
        m = (int32_t)ADCS_MODE_POINTING;
    } else if (s->ua_axis >= 0) {
        m = (int32_t)ADCS_MODE_UNDERACTUATED;
    } else {
        m = (int32_t)ADCS_MODE_RATE_DAMPING;
    }
    return m;
}

/* |w| over the axes the wheels can still torque [rad/s]. */
static adcs_real_t rate_metric(const adcs_fsw_state_t *s, adcs_vec3_t w)
{
    adcs_real_t acc = adcs_r(0.0);
    for (int i = 0; i < 3; ++i) {
        if ((int32_t)i != s->ua_axis) {
            acc = adcs_mac(w.v[i], w.v[i], acc);
        }
    }
    return adcs_sqrt(acc);
}

/* The mode manager (docs/controllers.md, "Mode transitions"). */
static void mode_update(adcs_fsw_state_t *s, int64_t t, int32_t est_ok, int32_t newly_failed, adcs_vec3_t w)
{
    const adcs_fsw_params_t *p = &s->params;
    const int32_t outage_long =
        ((s->have_accepted != 0) && ((t - s->last_accepted_sample_us) > p->st_fallback_us)) ? (int32_t)1 : (int32_t)0;
    const adcs_real_t r = rate_metric(s, w);
    const int32_t base = base_mode(s);
    if (est_ok == 0) {
        if (s->mode != (int32_t)ADCS_MODE_STANDBY) {
            set_mode(s, (int32_t)ADCS_MODE_STANDBY, ADCS_REASON_EST_LOST, t, 0);
        }
        return;
    }
    if (s->mode == (int32_t)ADCS_MODE_STANDBY) {
        if (r > p->rd_enter_rad_s) {
            set_mode(s, (int32_t)ADCS_MODE_RATE_DAMPING, ADCS_REASON_RATE_HIGH, t, 1);
        } else {
            set_mode(s, base, (base == (int32_t)ADCS_MODE_POINTING) ? ADCS_REASON_EST_READY
                                                                     : ADCS_REASON_WHEEL_FAILED, t, 1);
        }
    } else if (s->mode != (int32_t)ADCS_MODE_RATE_DAMPING) {
        if (newly_failed > 0) {
            set_mode(s, base, ADCS_REASON_WHEEL_FAILED, t, 1);
        } else if (outage_long != 0) {
            set_mode(s, (int32_t)ADCS_MODE_RATE_DAMPING, ADCS_REASON_ST_OUTAGE, t, 1);
        } else if (r > p->rd_enter_rad_s) {
            set_mode(s, (int32_t)ADCS_MODE_RATE_DAMPING, ADCS_REASON_RATE_HIGH, t, 1);
        } else {
            /* stay */
        }
    } else if (outage_long != 0) {
        if (s->mode_reason != (int32_t)ADCS_REASON_ST_OUTAGE) {
            set_mode(s, (int32_t)ADCS_MODE_RATE_DAMPING, ADCS_REASON_ST_OUTAGE, t, 1);
        }
    } else if (s->mode_reason == (int32_t)ADCS_REASON_ST_OUTAGE) {
        if ((t - s->mode_since_us) >= p->mode_min_dwell_us) {
            set_mode(s, base, ADCS_REASON_ST_RECOVERED, t, 1);
        }
    } else {
        if (newly_failed > 0) {
            set_mode(s, (int32_t)ADCS_MODE_RATE_DAMPING, ADCS_REASON_WHEEL_FAILED, t, 1);
        }
        if (!(r < p->rd_exit_rad_s)) {
            s->rd_low = 0;
        } else if (s->rd_low == 0) {
            s->rd_low = 1;
            s->rd_low_since_us = t;
        } else if (((t - s->rd_low_since_us) >= p->rd_dwell_us) && (base != (int32_t)ADCS_MODE_RATE_DAMPING)) {
            set_mode(s, base, ADCS_REASON_RATE_LOW, t, 1);
        } else {
            /* keep damping */
        }
    }
}

/* Rate damping u = -rd_gain J w, clamped per axis, zero on an axis without torque. */
static adcs_vec3_t rate_damping(adcs_fsw_state_t *s, adcs_vec3_t w)
{
    const adcs_torque_t umax = s->params.wheels.torque_max_Nm;
    adcs_vec3_t u;
    adcs_torque_t h[3];
    const adcs_fsw_params_t *prm = &s->params; /* const: the table as adcs_m3a_mul_to takes it */
    adcs_m3a_mul_to(prm->J_B, w.v, h);          /* J w */
    int32_t sat = 0;
    for (int i = 0; i < 3; ++i) {
        const adcs_torque_t ui = adcs_neg(adcs_mul(s->params.rd_gain, h[i]));
        u.v[i] = adcs_clamp(ui, adcs_neg(umax), umax);
        if (u.v[i] != ui) {
            sat = 1;
        }
        if ((int32_t)i == s->ua_axis) {
            u.v[i] = adcs_r(0.0);
        }
    }
    if (sat != 0) {
        adcs_count_inc(&s->rd_sat_count);
    }
    return u;
}

/* The control law of the current mode; resets a law's memory when it is (re)selected. */
static adcs_vec3_t run_law(adcs_fsw_state_t *s, adcs_fsw_out_t *out)
{
    const adcs_ctrl_pd_in_t *cin = &s->work.ctl.in;
    int32_t law;
    int32_t axis = s->ua_axis;
    if (s->mode == (int32_t)ADCS_MODE_POINTING) {
        law = s->params.controller;
        axis = s->params.ua_axis;
    } else if (s->mode == (int32_t)ADCS_MODE_UNDERACTUATED) {
        law = (int32_t)ADCS_CTRL_UNDERACTUATED;
    } else if (s->mode == (int32_t)ADCS_MODE_RATE_DAMPING) {
        law = (int32_t)ADCS_CTRL_RATE_DAMPING;
    } else {
        law = (int32_t)ADCS_CTRL_NONE;
    }
    if (law != s->active_ctrl) {
        adcs_ctrl_robust_reset(&s->robust);
        adcs_ctrl_ua_reset(&s->ua);
        s->active_ctrl = law;
    }
    adcs_vec3_t u;
    if (law == (int32_t)ADCS_CTRL_PD_EMPIRICAL) {
        u = s->work.ctl.law.pd.torque_B;
    } else if ((law == (int32_t)ADCS_CTRL_ROBUST_PD) || (law == (int32_t)ADCS_CTRL_ROBUST_PID)) {
        adcs_ctrl_robust_out_t *ro = &s->work.ctl.law.robust;
        const adcs_ctrl_robust_params_t *rp =
            (law == (int32_t)ADCS_CTRL_ROBUST_PD) ? &s->params.robust_pd : &s->params.robust_pid;
        (void)adcs_ctrl_robust_step(rp, &s->robust, cin, ro);
        u = ro->torque_B;
    } else if (law == (int32_t)ADCS_CTRL_UNDERACTUATED) {
        adcs_ctrl_ua_in_t *ui = &s->work.ctl.law.ua.in;
        adcs_ctrl_ua_out_t *uo = &s->work.ctl.law.ua.out;
        ui->q_BN_est = cin->q_BN_est;
        ui->w_BN_B_est = cin->w_BN_B_est;
        ui->q_BN_ref = cin->q_BN_ref;
        ui->w_BN_B_ref = cin->w_BN_B_ref;
        ui->failed_axis = (axis >= 0) ? axis : 2;
        (void)adcs_ctrl_ua_step(&s->params.ua, &s->ua, ui, uo);
        u = uo->torque_B;
        out->ua_kD = uo->kD;
    } else if (law == (int32_t)ADCS_CTRL_RATE_DAMPING) {
        u = rate_damping(s, cin->w_BN_B_est);
    } else {
        u = adcs_v3_zero();
    }
    return u;
}

/* Control and wheel limits (STANDBY leaves the zero commands of out_clear_data). */
static void control(adcs_fsw_state_t *s, adcs_fsw_out_t *out, int32_t *faults)
{
    adcs_ctrl_pd_in_t *cin = &s->work.ctl.in;
    const adcs_ctrl_pd_out_t *cout = &s->work.ctl.law.pd;
    cin->q_BN_est = out->q_BN_est;
    cin->w_BN_B_est = out->w_BN_B_est;
    cin->q_BN_ref = s->params.q_BN_ref;
    cin->w_BN_B_ref = s->params.w_BN_B_ref;
    (void)adcs_ctrl_pd_step(&s->pd, cin, &s->work.ctl.law.pd);
    out->q_err = cout->q_err;
    out->err_B_deg = adcs_v3_scale(cout->err_B, adcs_r(ADCS_FSW_RAD2DEG));
    out->err_angle_deg = adcs_mul(cout->err_angle, adcs_r(ADCS_FSW_RAD2DEG));
    const adcs_vec3_t u = run_law(s, out);
    out->controller = s->active_ctrl;
    if (s->mode == (int32_t)ADCS_MODE_STANDBY) {
        return;
    }
    out->torque_body_Nm = u;
    adcs_wheels_in_t *win = &s->work.ctl.law.wheels.in; /* the law's own outputs are no longer needed */
    adcs_wheels_out_t *wout = &s->work.ctl.law.wheels.out;
    win->torque_B = u;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        win->h_Nms[j] = s->h_Nms[j];
        win->enabled[j] = (s->fdir.failed[j] == 0) ? (int32_t)1 : (int32_t)0; /* never command a failed wheel */
    }
    (void)adcs_wheels_step(&s->params.wheels, &s->wheels, win, wout);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        out->torque_wheel_Nm[j] = wout->torque_Nm[j];
        out->wheel_enabled[j] = wout->enabled[j];
    }
    s->u_prev_B = wout->torque_B_achieved;
    if (wout->clipped > 0) {
        *faults = (int32_t)(*faults | (int32_t)ADCS_FAULT_TORQUE_SAT);
    }
    if (wout->momentum_limited > 0) {
        *faults = (int32_t)(*faults | (int32_t)ADCS_FAULT_MOMENTUM_SAT);
    }
}

static int out_finite(const adcs_fsw_out_t *out)
{
    adcs_fin_t f = adcs_fin_start();
    for (int i = 0; i < 4; ++i) {
        f = adcs_fin_add(f, out->q_BN_est.q[i]);
        f = adcs_fin_add(f, out->q_err.q[i]);
    }
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { f = adcs_fin_add(f, out->torque_wheel_Nm[j]); }
    for (int i = 0; i < 3; ++i) {
        f = adcs_fin_add(f, out->w_BN_B_est.v[i]);
        f = adcs_fin_add(f, out->err_B_deg.v[i]);
        f = adcs_fin_add(f, out->torque_body_Nm.v[i]);
    }
    for (int i = 0; i < ADCS_FSW_P_DIAG_MAX; ++i) { f = adcs_fin_add(f, out->P_diag[i]); }
    f = adcs_fin_add(f, out->err_angle_deg);
    f = adcs_fin_add(f, out->ua_kD);
    return adcs_fin_ok(f);
}

adcs_status_t adcs_fsw_step(adcs_fsw_state_t *state, const adcs_fsw_in_t *in, adcs_fsw_out_t *out)
{
    if (out == NULL) {
        return ADCS_E_NULL;
    }
    out_clear_data(out);
    if ((state == NULL) || (in == NULL)) {
        out_clear_counters(out);
        return ADCS_E_NULL;
    }
    if (state->initialized == 0) {
        out_clear_counters(out);
        return ADCS_E_STATE;
    }
    int32_t faults = 0;
    out->utime_us = in->utime_us;
    out->step = state->step;
    if ((state->have_step != 0) && (in->utime_us <= state->last_utime_us)) {
        reject(state, ADCS_REJECT_STALE, ADCS_FAULT_ST_INVALID, &faults);
        out_counters(state, out);
        out->mode = state->mode;
        out->fault_flags = faults;
        return ADCS_E_INPUT;
    }
    state->have_step = 1;
    state->last_utime_us = in->utime_us;

    const int32_t meas_new = check_star_tracker(state, in, &faults);
    int32_t tach_ok[ADCS_WHEELS_MAX];
    check_tach(state, in, &faults, tach_ok);
    check_gyro(state, in, &faults);
    if ((state->have_accepted != 0) &&
        ((in->utime_us - state->last_accepted_sample_us) > state->params.st_outage_us)) {
        faults = (int32_t)(faults | (int32_t)ADCS_FAULT_ST_OUTAGE);
    }
    /* FDIR: residual of the command held over the last period against the measured momentum rate */
    adcs_fdir_in_t *fin = &state->work.fdir.in;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        fin->h_Nms[j] = state->h_Nms[j];
        fin->h_valid[j] = tach_ok[j];
    }
    (void)adcs_fdir_step(&state->params.fdir, &state->fdir, state->params.wheels.n_wheels, fin,
                         &state->work.fdir.out);
    const int32_t newly_failed = state->work.fdir.out.newly_failed;
    if (newly_failed > 0) {
        state->ua_axis = fsw_unactuated_axis(&state->params.wheels, state->fdir.failed, &state->work.gram);
    }
    /* Rate dead-reckoned from the last accepted sample with the torques the wheels were told to give */
    if (meas_new != 0) {
        state->w_dr = state->w_BN_B_meas;
    } else {
        state->w_dr = adcs_v3_add(state->w_dr, adcs_v3_scale(adcs_m3_mul_v3(&state->J_inv, state->u_prev_B),
                                                             state->params.dt_s));
    }
    const adcs_vec3_t u_applied = state->u_prev_B; /* body torque of the last command, after wheel limits */
    state->u_prev_B = adcs_v3_zero();

    out->w_BN_B_est = (state->params.gyro != 0) ? state->w_gyro : state->w_BN_B_meas;
    out->est_initialized = estimate(state, meas_new, u_applied, out, &faults);
    mode_update(state, in->utime_us, out->est_initialized, newly_failed, out->w_BN_B_est);
    if ((state->mode == (int32_t)ADCS_MODE_RATE_DAMPING) &&
        (state->mode_reason == (int32_t)ADCS_REASON_ST_OUTAGE)) {
        out->w_BN_B_est = state->w_dr; /* fallback: the last good rate, propagated with our own torques */
    }
    control(state, out, &faults);

    if (out_finite(out) == 0) {
        /* Last line of defence: never emit NaN/Inf. */
        adcs_ekf_reset(&state->ekf);
        adcs_mekf_reset(&state->mekf);
        set_mode(state, (int32_t)ADCS_MODE_STANDBY, ADCS_REASON_NUMERIC, in->utime_us, 0);
        state->u_prev_B = adcs_v3_zero();
        state->w_dr = adcs_v3_zero();
        const int64_t utime = out->utime_us;
        out_clear_data(out); /* out_counters follows */
        out->utime_us = utime;
        out->step = state->step;
        faults = (int32_t)(faults | (int32_t)ADCS_FAULT_EST_DIVERGED);
    }
    adcs_fdir_command(&state->fdir, out->torque_wheel_Nm);
    out->mode = state->mode;
    out_counters(state, out);
    out->controller = state->active_ctrl;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if (state->fdir.failed[j] != 0) {
            faults = (int32_t)(faults | (int32_t)ADCS_FAULT_WHEEL_FAILED);
        }
    }
    out->fault_flags = faults;
    if (state->step < INT64_MAX) {
        state->step = state->step + 1;
    }
    const int32_t input_faults = (int32_t)(faults & ((int32_t)ADCS_FAULT_ST_INVALID | (int32_t)ADCS_FAULT_TACH_INVALID |
                                                     (int32_t)ADCS_FAULT_GYRO_INVALID));
    return (input_faults != 0) ? ADCS_E_INPUT : ADCS_OK;
}
