/**
 * @file adcs_fsw.c
 * @brief The fixed-step FSW: init and the step
 *        (table scrub -> validate inputs -> FDIR -> estimate -> mode manager -> control -> wheel limits ->
 *        outputs and telemetry). The table (adcs_params), the input checks (adcs_input), the mode manager
 *        (adcs_mode) and the table services (adcs_fsw_table) are their own units.
 *
 * The output is checked last: any non-finite value zeroes the commands, resets the estimator and raises
 * FAULT_EST_DIVERGED, so the step never emits NaN/Inf. In the fixed-point variant an arithmetic saturation
 * during the step gets the same response with FAULT_NUM_SAT and REASON_NUM_SAT (a clipped value is a wrong
 * value with no bound on its error, only not a visible one); the floating-point variants never saturate.
 */
#include "adcs/adcs_fsw.h"

#include <stddef.h>

#include "adcs/adcs_check.h"
#include "adcs/adcs_fsw_table.h"
#include "adcs/adcs_input.h"
#include "adcs/adcs_mode.h"
#include "adcs/adcs_params.h"
#include "adcs/adcs_stage.h"
#include "adcs/adcs_time.h"

#define ADCS_FSW_RAD2DEG 57.295779513082320876798

/* No step run and no star-tracker sample seen yet: the time marks and the held measurement. */
static void fsw_init_time(adcs_fsw_state_t *state)
{
    state->step = 0;
    state->last_utime_us = 0;
    state->have_step = 0;
    state->resync_utime_us = 0;
    state->resync_count = 0;
    state->last_seen_sample_us = 0;
    state->last_accepted_sample_us = 0;
    state->since_sample_us = 0;
    state->have_sample = 0;
    state->have_accepted = 0;
    state->have_order = 0;
    state->q_BN_meas = adcs_quat_identity();
    state->w_BN_B_meas = adcs_v3_zero();
}

adcs_status_t adcs_fsw_init(adcs_fsw_state_t *state, const adcs_fsw_params_t *params)
{
    if (state == NULL) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    state->initialized = 0;
    if (params == NULL) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    const adcs_status_t st = adcs_params_check(params, NULL);
    if (st != ADCS_OK) {
        return st; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    adcs_num_sat_reset(); /* fix: the sticky arithmetic saturation counter starts with the run */
    state->params = *params;
    adcs_params_derive(&state->params);
    adcs_params_pd(&state->params, &state->pd);
    state->mode = (int32_t)ADCS_MODE_STANDBY;
    fsw_init_time(state);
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
    state->ua_axis = adcs_mode_unactuated_axis(&state->params.wheels, state->fdir.failed, &state->work.gram);
    adcs_fsw_table_init(state);
    state->initialized = 1;
    return ADCS_OK;
}

/* Wheel momentum in body axes into h_B, sum of a_j h_j over the installed wheels (last good tach values);
 * element by element (no vec3 temporaries in the caller's frame). */
ADCS_STAGE static void wheel_momentum_B(const adcs_fsw_state_t *s, adcs_vec3_t *h_B)
{
    adcs_real_t h[3] = {adcs_r(0.0), adcs_r(0.0), adcs_r(0.0)};
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if (j < s->params.wheels.n_wheels) {
            for (int i = 0; i < 3; ++i) { h[i] = adcs_add(h[i], adcs_mul(s->params.wheels.axis_B[j].v[i], s->h_Nms[j])); }
        }
    }
    for (int i = 0; i < 3; ++i) { h_B->v[i] = h[i]; }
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
    out->nis = adcs_r(0.0);
    out->nis_dof = 0;
    out->nis_rejected = 0;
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
    out->table_version = 0;
    out->table_crc = 0U;
    out->table_load_count = 0;
    out->table_reject_count = 0;
    out->table_scrub_count = 0;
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
    adcs_fsw_table_out(s, out);
}

/* MEKF (docs/mekf.md): attitude and rate for the controller. */
ADCS_STAGE static int32_t estimate_mekf(adcs_fsw_state_t *s, int32_t meas_new, adcs_fsw_out_t *out, int32_t *faults)
{
    adcs_mekf_in_t *min = &s->work.mekf.in;
    adcs_mekf_out_t *mout = &s->work.mekf.out;
    min->u_B = s->u_prev_B; /* body torque of the last command, after wheel limits */
    wheel_momentum_B(s, &min->h_B);
    min->w_gyro = s->w_gyro;
    min->gyro_valid = s->gyro_ok;
    min->q_BN_meas = s->q_BN_meas;
    min->w_BN_B_meas = s->w_BN_B_meas;
    min->meas_new = meas_new;
    (void)adcs_mekf_step(&s->params.mekf, &s->mekf, min, mout);
    if (mout->diverged != 0) {
        *faults = adcs_flag_set(*faults, (int32_t)ADCS_FAULT_EST_DIVERGED);
    }
    out->nis = mout->nis; /* 0, and rejected 0, when no sample went through the gate */
    out->nis_rejected = mout->rejected;
    if (mout->gated != 0) {
        out->nis_dof = ADCS_MEKF_N; /* attitude and rate residual */
    }
    out->q_BN_est = mout->q_BN;
    out->n_state = ADCS_MEKF_N;
    for (int i = 0; i < ADCS_MEKF_N; ++i) { out->P_diag[i] = mout->P_diag[i]; }
    if (s->mekf.initialized != 0) {
        out->w_BN_B_est = mout->w_BN_B;
    }
    return s->mekf.initialized;
}

/* EKF (docs/ekf.md): attitude for the controller. */
static int32_t estimate_ekf(adcs_fsw_state_t *s, int32_t meas_new, adcs_fsw_out_t *out, int32_t *faults)
{
    adcs_ekf_in_t *ein = &s->work.ekf.in;
    adcs_ekf_out_t *eout = &s->work.ekf.out;
    ein->w_BN_B = (s->params.gyro != 0) ? s->w_gyro : s->w_BN_B_meas; /* held sample, or the gyro */
    ein->q_BN_meas = s->q_BN_meas;
    ein->meas_new = meas_new;
    (void)adcs_ekf_step(&s->params.ekf, &s->ekf, ein, eout);
    if (eout->diverged != 0) {
        *faults = adcs_flag_set(*faults, (int32_t)ADCS_FAULT_EST_DIVERGED);
    }
    out->nis = eout->nis; /* 0, and rejected 0, when no sample went through the gate */
    out->nis_rejected = eout->rejected;
    if (eout->gated != 0) {
        /* the tangent form gates the 3 tangent components of the innovation, the literal form all 4 */
        out->nis_dof = (s->params.ekf.form == (int32_t)ADCS_EKF_FORM_TANGENT) ? (int32_t)3 : (int32_t)4;
    }
    out->q_BN_est = eout->q_BN;
    out->n_state = 4;
    for (int i = 0; i < 4; ++i) { out->P_diag[i] = eout->P_diag[i]; }
    return s->ekf.initialized;
}

/* Estimation. Returns 1 when the estimate is initialised. */
static int32_t estimate(adcs_fsw_state_t *s, int32_t meas_new, adcs_fsw_out_t *out, int32_t *faults)
{
    if (s->params.estimator == (int32_t)ADCS_EST_MEKF) {
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return estimate_mekf(s, meas_new, out, faults);
    }
    if (s->params.estimator == (int32_t)ADCS_EST_RAW) {
        /* Raw sensor [001 4.1]: the last accepted measurement is the estimate, held between samples. */
        out->q_BN_est = s->q_BN_meas;
        out->n_state = 0;
        return s->have_accepted; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    return estimate_ekf(s, meas_new, out, faults);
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
        adcs_mode_rate_damping(s, &cin->w_BN_B_est, &u);
    } else {
        u = adcs_v3_zero();
    }
    return u;
}

/* Control: the errors and the law's body torque (STANDBY leaves the zero commands of out_clear_data). */
ADCS_STAGE static void control(adcs_fsw_state_t *s, adcs_fsw_out_t *out)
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
    /* cppcheck-suppress misra-c2012-9.3 ; struct copy, no partial initialiser, docs/deviations.md */
    const adcs_vec3_t u = run_law(s, out);
    out->controller = s->active_ctrl;
    if (s->mode != (int32_t)ADCS_MODE_STANDBY) {
        out->torque_body_Nm = u;
    }
}

/* Wheel limits: the body torque of control into wheel torques (none in STANDBY). A stage after control, not
 * inside it: the law's frame is gone when the wheels' (the allocation rebuild) is on the stack. */
ADCS_STAGE static void control_wheels(adcs_fsw_state_t *s, adcs_fsw_out_t *out, int32_t *faults)
{
    if (s->mode == (int32_t)ADCS_MODE_STANDBY) {
        return; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    adcs_wheels_in_t *win = &s->work.ctl.law.wheels.in; /* the law's own outputs are no longer needed */
    adcs_wheels_out_t *wout = &s->work.ctl.law.wheels.out;
    win->torque_B = out->torque_body_Nm;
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
        *faults = adcs_flag_set(*faults, (int32_t)ADCS_FAULT_TORQUE_SAT);
    }
    if (wout->momentum_limited > 0) {
        *faults = adcs_flag_set(*faults, (int32_t)ADCS_FAULT_MOMENTUM_SAT);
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
    f = adcs_fin_add(f, out->nis);
    return adcs_fin_ok(f);
}

/* FDIR: residual of the command held over the last period against the measured momentum rate; a newly failed
 * wheel changes the axis the remaining wheels cannot torque. Returns the wheels newly declared failed. */
ADCS_STAGE static int32_t fsw_fdir(adcs_fsw_state_t *state, const int32_t tach_ok[ADCS_WHEELS_MAX])
{
    adcs_fdir_in_t *fin = &state->work.fdir.in;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        fin->h_Nms[j] = state->h_Nms[j];
        fin->h_valid[j] = tach_ok[j];
    }
    (void)adcs_fdir_step(&state->params.fdir, &state->fdir, state->params.wheels.n_wheels, fin,
                         &state->work.fdir.out);
    const int32_t newly_failed = state->work.fdir.out.newly_failed;
    if (newly_failed > 0) {
        state->ua_axis = adcs_mode_unactuated_axis(&state->params.wheels, state->fdir.failed, &state->work.gram);
    }
    return newly_failed;
}

/* Rate dead-reckoned from the last accepted sample with the torques the wheels were told to give. */
ADCS_STAGE static void fsw_dead_reckon(adcs_fsw_state_t *state, int32_t meas_new)
{
    if (meas_new != 0) {
        state->w_dr = state->w_BN_B_meas;
    } else {
        /* cppcheck-suppress misra-c2012-9.3 ; struct copy, no partial initialiser, docs/deviations.md */
        adcs_vec3_t a = adcs_v3_zero(); /* every element written below */
        const adcs_fsw_params_t *prm = &state->params; /* const: the table as adcs_m3a_mul_to takes it */
        adcs_m3a_mul_to(prm->mekf.J_inv, state->u_prev_B.v, a.v); /* J^-1 u (derived with the MEKF's table) */
        state->w_dr = adcs_v3_add(state->w_dr, adcs_v3_scale(a, state->params.dt_s));
    }
}

/* Last line of defence: never emit NaN/Inf or a result computed from a saturated value (zero commands, estimator
 * reset, STANDBY with reason why, fault bit raised). */
static void fsw_numeric_guard(adcs_fsw_state_t *state, const adcs_fsw_in_t *in, adcs_fsw_out_t *out, int32_t *faults,
                              adcs_reason_t why, adcs_fault_t fault)
{
    adcs_ekf_reset(&state->ekf);
    adcs_mekf_reset(&state->mekf);
    adcs_mode_set(state, (int32_t)ADCS_MODE_STANDBY, why, in->utime_us, 0);
    state->u_prev_B = adcs_v3_zero();
    state->w_dr = adcs_v3_zero();
    const int64_t utime = out->utime_us;
    out_clear_data(out); /* out_counters follows */
    out->utime_us = utime;
    out->step = state->step;
    *faults = adcs_flag_set(*faults, (int32_t)fault);
}

/* 1 when the fixed-point arithmetic saturated since the count sat_before was taken (always 0 in f64 / f32). A
 * counter stuck at its end can show no new event: it counts as one every step (fail-safe, a ground re-init). */
static int32_t fsw_num_sat_new(int32_t sat_before)
{
    const int32_t n = adcs_num_sat_count();
    return ((n != sat_before) || (n == INT32_MAX)) ? (int32_t)1 : (int32_t)0;
}

/* The output checks after control: a non-finite output, or a saturation since the count sat_before (taken when
 * the step started), gets the numeric guard. A saturation also resets the law memories (an integrator may hold
 * the clipped value; the law restarts from zero when it runs again). */
ADCS_STAGE static void fsw_guards(adcs_fsw_state_t *state, const adcs_fsw_in_t *in, adcs_fsw_out_t *out, int32_t *faults,
                       int32_t sat_before)
{
    const int32_t sat = fsw_num_sat_new(sat_before);
    if (out_finite(out) == 0) {
        fsw_numeric_guard(state, in, out, faults, ADCS_REASON_NUMERIC, ADCS_FAULT_EST_DIVERGED);
    } else if (sat != 0) {
        fsw_numeric_guard(state, in, out, faults, ADCS_REASON_NUM_SAT, ADCS_FAULT_NUM_SAT);
    } else {
        /* finite and not saturated: the step's results stand */
    }
    if (sat != 0) {
        *faults = adcs_flag_set(*faults, (int32_t)ADCS_FAULT_NUM_SAT); /* also with the NaN guard's response */
        adcs_ctrl_robust_reset(&state->robust);
        adcs_ctrl_ua_reset(&state->ua);
        state->active_ctrl = (int32_t)ADCS_CTRL_NONE;
    }
}

/* The fields every run step ends with: mode, counters, wheel-failure and table faults. */
static void fsw_finish(adcs_fsw_state_t *state, adcs_fsw_out_t *out, int32_t faults)
{
    int32_t f = adcs_flag_set(faults, adcs_fsw_table_faults(state));
    adcs_fdir_command(&state->fdir, out->torque_wheel_Nm);
    out->mode = state->mode;
    out_counters(state, out);
    out->controller = state->active_ctrl;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if (state->fdir.failed[j] != 0) {
            f = adcs_flag_set(f, (int32_t)ADCS_FAULT_WHEEL_FAILED);
        }
    }
    out->fault_flags = f;
    if (state->step < INT64_MAX) {
        state->step = state->step + 1;
    }
}

/* A time mark of the state moved to the time base of step time t: it keeps its distance to the last step time
 * (a mark is never after the last step time, so it stays at or before t). */
static int64_t fsw_rebased(const adcs_fsw_state_t *s, int64_t mark, int64_t t)
{
    return adcs_time_diff_us(t, adcs_time_diff_us(s->last_utime_us, mark));
}

/* The step-time guard (rules in adcs_input.h): 1 when the step runs at time t [us] (then s->last_utime_us = t),
 * 0 when t is refused (counted). */
static int32_t fsw_step_time(adcs_fsw_state_t *s, int64_t t, int32_t *faults)
{
    const int64_t lim = s->params.st_outage_us;
    const int64_t dt = adcs_time_diff_us(t, s->last_utime_us);
    int32_t run = 0;
    if ((s->have_step == 0) || ((dt > 0) && (dt <= lim))) {
        run = 1;
    } else {
        const int64_t dr = adcs_time_diff_us(t, s->resync_utime_us);
        s->resync_count = ((s->resync_count > 0) && (dr > 0) && (dr <= lim)) ? (int32_t)(s->resync_count + 1)
                                                                              : (int32_t)1;
        s->resync_utime_us = t;
        if (s->resync_count >= ADCS_FSW_RESYNC_STEPS) {
            /* consistent step times in a row: the clock was set; carry the time marks to the new time base */
            s->last_accepted_sample_us = fsw_rebased(s, s->last_accepted_sample_us, t);
            s->mode_since_us = fsw_rebased(s, s->mode_since_us, t);
            s->rd_low_since_us = fsw_rebased(s, s->rd_low_since_us, t);
            s->have_sample = 0; /* the next sample is judged in the new time base */
            s->have_order = 0;
            run = 1;
        } else {
            adcs_input_reject(s, (dt > 0) ? ADCS_REJECT_FUTURE : ADCS_REJECT_STALE, ADCS_FAULT_ST_INVALID, faults);
        }
    }
    if (run != 0) {
        s->have_step = 1;
        s->last_utime_us = t;
        s->resync_count = 0;
    }
    return run;
}

adcs_status_t adcs_fsw_step(adcs_fsw_state_t *state, const adcs_fsw_in_t *in, adcs_fsw_out_t *out)
{
    if (out == NULL) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    out_clear_data(out);
    if ((state == NULL) || (in == NULL)) {
        out_clear_counters(out);
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    if (state->initialized == 0) {
        out_clear_counters(out);
        return ADCS_E_STATE; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    int32_t faults = 0;
    const int32_t sat_before = adcs_num_sat_count(); /* saturations of this step: those after this point */
    out->utime_us = in->utime_us;
    out->step = state->step;
    if (fsw_step_time(state, in->utime_us, &faults) == 0) {
        out_counters(state, out);
        out->mode = state->mode;
        out->fault_flags = adcs_flag_set(faults, adcs_fsw_table_faults(state));
        return ADCS_E_INPUT; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    adcs_fsw_table_scrub(state); /* before the mode manager: a corrupt table is acted on in this step */

    const int32_t meas_new = adcs_input_star_tracker(state, in, &faults);
    int32_t tach_ok[ADCS_WHEELS_MAX];
    adcs_input_tach(state, in, &faults, tach_ok);
    adcs_input_gyro(state, in, &faults);
    if ((meas_new == 0) && (state->have_accepted != 0)) { /* a sample accepted this step set it (its age) */
        state->since_sample_us = adcs_time_diff_us(in->utime_us, state->last_accepted_sample_us);
    }
    if ((state->have_accepted != 0) && (state->since_sample_us > state->params.st_outage_us)) {
        faults = adcs_flag_set(faults, (int32_t)ADCS_FAULT_ST_OUTAGE);
    }
    const int32_t newly_failed = fsw_fdir(state, tach_ok);
    fsw_dead_reckon(state, meas_new);
    out->w_BN_B_est = (state->params.gyro != 0) ? state->w_gyro : state->w_BN_B_meas;
    out->est_initialized = estimate(state, meas_new, out, &faults); /* the MEKF reads the last command u_prev_B */
    state->u_prev_B = adcs_v3_zero(); /* until the wheels of this step set it */
    adcs_mode_update(state, in->utime_us, out->est_initialized, newly_failed, &out->w_BN_B_est);
    if (adcs_mode_dead_reckoned(state) != 0) {
        out->w_BN_B_est = state->w_dr; /* fallback: the last good rate, propagated with our own torques */
    }
    control(state, out);
    control_wheels(state, out, &faults);

    fsw_guards(state, in, out, &faults, sat_before);
    fsw_finish(state, out, faults);
    const int32_t input_mask = (int32_t)ADCS_FAULT_ST_INVALID + (int32_t)ADCS_FAULT_TACH_INVALID +
                               (int32_t)ADCS_FAULT_GYRO_INVALID; /* distinct single bits */
    return (adcs_flag_any(faults, input_mask) != 0) ? ADCS_E_INPUT : ADCS_OK;
}
