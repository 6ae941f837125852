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

#include <stddef.h>

#include "adcs/adcs_spd3.h"

#define ADCS_FSW_RAD2DEG 57.295779513082320876798
#define ADCS_FSW_Q_REF_TOL 1.0e-6   /* the reference attitude must be unit to this */
#define ADCS_FSW_J_SYM_TOL 1.0e-9   /* [kg m^2] inertia symmetry */
#define ADCS_FSW_J_MIN_PIVOT 1.0e-9 /* [kg m^2] inertia Cholesky pivots */

static void fsw_count_inc(int32_t *c)
{
    if (*c < INT32_MAX) {
        *c = *c + 1;
    }
}

static int fsw_in_range(adcs_real_t x, double lo, double hi)
{
    return (adcs_isfinite(x) != 0) && !(x < adcs_r(lo)) && !(x > adcs_r(hi));
}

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

static adcs_status_t validate_inertia(const adcs_fsw_params_t *p)
{
    adcs_mat3_t j;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            if (!fsw_in_range(p->J_B[r][c], -1.0e6, 1.0e6)) {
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
    if (!fsw_in_range(p->dt_s, 1.0e-4, 1.0)) {
        return ADCS_E_PARAM;
    }
    if (validate_inertia(p) != ADCS_OK) {
        return ADCS_E_PARAM;
    }
    if ((p->estimator != (int32_t)ADCS_EST_RAW) && (p->estimator != (int32_t)ADCS_EST_EKF) &&
        (p->estimator != (int32_t)ADCS_EST_EKF_AS_PUBLISHED)) {
        return ADCS_E_PARAM;
    }
    if (p->controller != (int32_t)ADCS_CTRL_PD_EMPIRICAL) {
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
    if (!fsw_in_range(p->q_unit_tol, 1.0e-9, 0.1) || !fsw_in_range(p->w_meas_max_rad_s, 1.0e-6, 10.0) ||
        !fsw_in_range(p->h_meas_max_Nms, 0.0, 1.0e3) || (p->h_meas_max_Nms < wh.h_max_Nms)) {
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
        if (!fsw_in_range(p->w_BN_B_ref.v[i], -1.0e3, 1.0e3) ||
            (adcs_abs(p->w_BN_B_ref.v[i]) > p->w_meas_max_rad_s)) {
            return ADCS_E_PARAM;
        }
    }
    return ADCS_OK;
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
    state->params = *params;
    derive(params, &state->params.ekf, &state->params.wheels, &state->pd);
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
    adcs_wheels_init(&state->wheels);
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) { state->input_reject_count[i] = 0; }
    state->initialized = 1;
    return ADCS_OK;
}

static void reject(adcs_fsw_state_t *s, adcs_reject_t why, adcs_fault_t fault, int32_t *faults)
{
    fsw_count_inc(&s->input_reject_count[(int)why]);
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
    if (in->st_status != ADCS_ST_STATUS_VALID) {
        ok = 0;
    } else if ((adcs_quat_isfinite(in->st_q_BN) == 0) || (adcs_v3_isfinite(in->st_w_BN_B) == 0)) {
        ok = 0;
        why = ADCS_REJECT_NONFINITE;
    } else if (adcs_abs(adcs_sub(adcs_quat_norm(in->st_q_BN), adcs_r(1.0))) > p->q_unit_tol) {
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
    adcs_quat_t q = in->st_q_BN;
    (void)adcs_quat_normalize(&q, adcs_r(0.5)); /* |q| is within q_unit_tol <= 0.1 of 1 */
    s->q_BN_meas = q;
    s->w_BN_B_meas = in->st_w_BN_B;
    s->last_accepted_sample_us = tag;
    s->have_accepted = 1;
    return 1;
}

static void check_tach(adcs_fsw_state_t *s, const adcs_fsw_in_t *in, int32_t *faults)
{
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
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
        }
    }
}

/* Safe output: zero commands, identity attitudes, counters copied. */
static void out_clear(adcs_fsw_out_t *out)
{
    out->utime_us = 0;
    out->step = 0;
    out->mode = (int32_t)ADCS_MODE_STANDBY;
    out->controller = (int32_t)ADCS_CTRL_NONE;
    out->estimator = (int32_t)ADCS_EST_RAW;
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
    out->n_wheels = 0;
    out->fault_flags = 0;
    out->torque_clip_count = 0;
    out->momentum_limit_count = 0;
    out->innov_reject_count = 0;
    out->est_reinit_count = 0;
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) { out->input_reject_count[i] = 0; }
}

static void out_counters(const adcs_fsw_state_t *s, adcs_fsw_out_t *out)
{
    out->controller = s->params.controller;
    out->estimator = s->params.estimator;
    out->n_wheels = s->params.wheels.n_wheels;
    out->torque_clip_count = s->wheels.torque_clip_count;
    out->momentum_limit_count = s->wheels.momentum_limit_count;
    out->innov_reject_count = s->ekf.reject_count;
    out->est_reinit_count = s->ekf.reinit_count;
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) { out->input_reject_count[i] = s->input_reject_count[i]; }
}

/* Estimation. Returns 1 when the estimate is initialised. */
static int32_t estimate(adcs_fsw_state_t *s, int32_t meas_new, adcs_fsw_out_t *out, int32_t *faults)
{
    if (s->params.estimator == (int32_t)ADCS_EST_RAW) {
        /* Raw sensor [001 4.1]: the last accepted measurement is the estimate, held between samples. */
        out->q_BN_est = s->q_BN_meas;
        out->n_state = 0;
        return s->have_accepted;
    }
    adcs_ekf_in_t ein;
    adcs_ekf_out_t eout;
    ein.w_BN_B = s->w_BN_B_meas;
    ein.q_BN_meas = s->q_BN_meas;
    ein.meas_new = meas_new;
    (void)adcs_ekf_step(&s->params.ekf, &s->ekf, &ein, &eout);
    if (eout.diverged != 0) {
        *faults = (int32_t)(*faults | (int32_t)ADCS_FAULT_EST_DIVERGED);
    }
    out->q_BN_est = eout.q_BN;
    out->n_state = 4;
    for (int i = 0; i < 4; ++i) { out->P_diag[i] = eout.P_diag[i]; }
    return s->ekf.initialized;
}

/* Control and wheel limits (POINTING only; STANDBY leaves the zero commands of out_clear). */
static void control(adcs_fsw_state_t *s, adcs_fsw_out_t *out, int32_t *faults)
{
    adcs_ctrl_pd_in_t cin;
    adcs_ctrl_pd_out_t cout;
    cin.q_BN_est = out->q_BN_est;
    cin.w_BN_B_est = out->w_BN_B_est;
    cin.q_BN_ref = s->params.q_BN_ref;
    cin.w_BN_B_ref = s->params.w_BN_B_ref;
    (void)adcs_ctrl_pd_step(&s->pd, &cin, &cout);
    out->q_err = cout.q_err;
    out->err_B_deg = adcs_v3_scale(cout.err_B, adcs_r(ADCS_FSW_RAD2DEG));
    out->err_angle_deg = adcs_mul(cout.err_angle, adcs_r(ADCS_FSW_RAD2DEG));
    if (s->mode != (int32_t)ADCS_MODE_POINTING) {
        return;
    }
    out->torque_body_Nm = cout.torque_B;
    adcs_wheels_in_t win;
    adcs_wheels_out_t wout;
    win.torque_B = cout.torque_B;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        win.h_Nms[j] = s->h_Nms[j];
        win.enabled[j] = 1;
    }
    (void)adcs_wheels_step(&s->params.wheels, &s->wheels, &win, &wout);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        out->torque_wheel_Nm[j] = wout.torque_Nm[j];
        out->wheel_enabled[j] = wout.enabled[j];
    }
    if (wout.clipped > 0) {
        *faults = (int32_t)(*faults | (int32_t)ADCS_FAULT_TORQUE_SAT);
    }
    if (wout.momentum_limited > 0) {
        *faults = (int32_t)(*faults | (int32_t)ADCS_FAULT_MOMENTUM_SAT);
    }
}

static int out_finite(const adcs_fsw_out_t *out)
{
    int ok = adcs_quat_isfinite(out->q_BN_est) & adcs_v3_isfinite(out->w_BN_B_est);
    ok = ok & adcs_quat_isfinite(out->q_err) & adcs_v3_isfinite(out->err_B_deg);
    ok = ok & adcs_isfinite(out->err_angle_deg) & adcs_v3_isfinite(out->torque_body_Nm);
    for (int i = 0; i < ADCS_FSW_P_DIAG_MAX; ++i) { ok = ok & adcs_isfinite(out->P_diag[i]); }
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { ok = ok & adcs_isfinite(out->torque_wheel_Nm[j]); }
    return ok;
}

adcs_status_t adcs_fsw_step(adcs_fsw_state_t *state, const adcs_fsw_in_t *in, adcs_fsw_out_t *out)
{
    if (out == NULL) {
        return ADCS_E_NULL;
    }
    out_clear(out);
    if ((state == NULL) || (in == NULL)) {
        return ADCS_E_NULL;
    }
    if (state->initialized == 0) {
        return ADCS_E_STATE;
    }
    int32_t faults = 0;
    out->utime_us = in->utime_us;
    out->step = state->step;
    out_counters(state, out);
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
    check_tach(state, in, &faults);
    if ((state->have_accepted != 0) &&
        ((in->utime_us - state->last_accepted_sample_us) > state->params.st_outage_us)) {
        faults = (int32_t)(faults | (int32_t)ADCS_FAULT_ST_OUTAGE);
    }

    out->w_BN_B_est = state->w_BN_B_meas;
    out->est_initialized = estimate(state, meas_new, out, &faults);
    state->mode = (out->est_initialized != 0) ? (int32_t)ADCS_MODE_POINTING : (int32_t)ADCS_MODE_STANDBY;
    control(state, out, &faults);

    if (out_finite(out) == 0) {
        /* Last line of defence: never emit NaN/Inf. */
        adcs_ekf_reset(&state->ekf);
        state->mode = (int32_t)ADCS_MODE_STANDBY;
        const int64_t utime = out->utime_us;
        out_clear(out);
        out->utime_us = utime;
        out->step = state->step;
        faults = (int32_t)(faults | (int32_t)ADCS_FAULT_EST_DIVERGED);
    }
    out->mode = state->mode;
    out_counters(state, out);
    out->fault_flags = faults;
    if (state->step < INT64_MAX) {
        state->step = state->step + 1;
    }
    const int32_t input_faults =
        (int32_t)(faults & ((int32_t)ADCS_FAULT_ST_INVALID | (int32_t)ADCS_FAULT_TACH_INVALID));
    return (input_faults != 0) ? ADCS_E_INPUT : ADCS_OK;
}
