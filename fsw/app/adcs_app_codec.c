/**
 * @file adcs_app_codec.c
 * @brief LCM message <-> flight-core conversion and validation (see adcs_app_codec.h).
 */
#include "adcs_app_codec.h"
#include "adcs_cfg_uys1.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* lcm-gen fingerprints, big endian, in the first 8 bytes of every payload. */
static int64_t payload_hash(const void *data, size_t size)
{
    const uint8_t *b = (const uint8_t *)data;
    uint64_t h = 0;
    for (size_t i = 0; i < 8U && i < size; ++i) { h = (h << 8) | (uint64_t)b[i]; }
    return (int64_t)h;
}

static int all_finite(const double *x, int n)
{
    for (int i = 0; i < n; ++i) {
        if (!isfinite(x[i])) { return 0; }
    }
    return 1;
}

/* Shared prelude: truncated / wrong type / decode result / trailing bytes. */
static adcs_app_drop_t check_decode(const void *data, size_t size, int64_t hash, int decoded)
{
    if (size < 8U) { return ADCS_APP_DROP_TRUNCATED; }
    if (payload_hash(data, size) != hash) { return ADCS_APP_DROP_FINGERPRINT; }
    if (decoded < 0) { return ADCS_APP_DROP_TRUNCATED; }
    if ((size_t)decoded != size) { return ADCS_APP_DROP_SIZE; }
    return ADCS_APP_DROP_NONE;
}

adcs_app_drop_t adcs_app_decode_star_tracker(const void *data, size_t size, adcs_star_tracker_t *msg)
{
    const int n = (size > 8U) ? adcs_star_tracker_t_decode(data, 0, (int)size, msg) : -1;
    adcs_app_drop_t r = check_decode(data, size, __adcs_star_tracker_t_get_hash(), n);
    if (r != ADCS_APP_DROP_NONE) { return r; }
    if (!all_finite(msg->q_BN, 4) || !all_finite(msg->w_BN_B, 3)) { return ADCS_APP_DROP_NONFINITE; }
    return ADCS_APP_DROP_NONE;
}

adcs_app_drop_t adcs_app_decode_wheel_tach(const void *data, size_t size, adcs_wheel_tach_t *msg)
{
    const int n = (size > 8U) ? adcs_wheel_tach_t_decode(data, 0, (int)size, msg) : -1;
    adcs_app_drop_t r = check_decode(data, size, __adcs_wheel_tach_t_get_hash(), n);
    if (r != ADCS_APP_DROP_NONE) { return r; }
    if (msg->n_wheels < 1 || msg->n_wheels > ADCS_WHEEL_TACH_T_MAX_WHEELS) { return ADCS_APP_DROP_SIZE; }
    if (!all_finite(msg->speed_rad_s, 4) || !all_finite(msg->h_Nms, 4)) { return ADCS_APP_DROP_NONFINITE; }
    return ADCS_APP_DROP_NONE;
}

adcs_app_drop_t adcs_app_decode_gyro(const void *data, size_t size, adcs_gyro_t *msg)
{
    const int n = (size > 8U) ? adcs_gyro_t_decode(data, 0, (int)size, msg) : -1;
    adcs_app_drop_t r = check_decode(data, size, __adcs_gyro_t_get_hash(), n);
    if (r != ADCS_APP_DROP_NONE) { return r; }
    if (!all_finite(msg->w_BN_B, 3)) { return ADCS_APP_DROP_NONFINITE; }
    return ADCS_APP_DROP_NONE;
}

adcs_app_drop_t adcs_app_decode_wheel_cmd(const void *data, size_t size, adcs_wheel_cmd_t *msg)
{
    const int n = (size > 8U) ? adcs_wheel_cmd_t_decode(data, 0, (int)size, msg) : -1;
    adcs_app_drop_t r = check_decode(data, size, __adcs_wheel_cmd_t_get_hash(), n);
    if (r != ADCS_APP_DROP_NONE) { return r; }
    if (msg->n_wheels < 1 || msg->n_wheels > ADCS_WHEEL_TACH_T_MAX_WHEELS) { return ADCS_APP_DROP_SIZE; }
    if (!all_finite(msg->torque_Nm, 4)) { return ADCS_APP_DROP_NONFINITE; }
    return ADCS_APP_DROP_NONE;
}

void adcs_app_sensors_to_in(const adcs_star_tracker_t *st, const adcs_wheel_tach_t *tach, adcs_fsw_in_t *in)
{
    memset(in, 0, sizeof *in);
    in->utime_us = st->utime;
    in->st_sample_utime_us = st->sample_utime;
    for (int i = 0; i < 4; ++i) { in->st_q_BN.q[i] = adcs_r(st->q_BN[i]); }
    for (int i = 0; i < 3; ++i) { in->st_w_BN_B.v[i] = adcs_r(st->w_BN_B[i]); }
    in->st_status = st->status;
    for (int i = 0; i < ADCS_WHEELS_MAX; ++i) {
        const int present = (i < tach->n_wheels) ? 1 : 0;
        in->tach_h_Nms[i] = present ? adcs_r(tach->h_Nms[i]) : adcs_r(0.0);
        in->tach_status[i] = present ? tach->status[i] : ADCS_WHEEL_TACH_T_STATUS_NO_DATA;
    }
    adcs_app_gyro_to_in(NULL, in);
}

void adcs_app_gyro_to_in(const adcs_gyro_t *gyro, adcs_fsw_in_t *in)
{
    if (gyro == NULL) {
        in->gyro_w_B = adcs_v3_zero();
        in->gyro_status = ADCS_GYRO_T_STATUS_NO_DATA;
        return;
    }
    for (int i = 0; i < 3; ++i) { in->gyro_w_B.v[i] = adcs_r(gyro->w_BN_B[i]); }
    in->gyro_status = gyro->status;
}

void adcs_app_out_to_cmd(const adcs_fsw_out_t *out, int64_t step, int64_t utime, adcs_wheel_cmd_t *cmd)
{
    memset(cmd, 0, sizeof *cmd);
    cmd->utime = utime;
    cmd->step = step;
    cmd->n_wheels = (int8_t)out->n_wheels;
    for (int i = 0; i < ADCS_WHEELS_MAX; ++i) {
        cmd->torque_Nm[i] = adcs_to_double(out->torque_wheel_Nm[i]);
        cmd->enabled[i] = (int8_t)out->wheel_enabled[i];
    }
}

void adcs_app_out_to_tlm(const adcs_fsw_out_t *out, int64_t step, int64_t utime,
                         const int32_t drops[ADCS_APP_DROP_SLOTS], adcs_fsw_telemetry_t *tlm)
{
    memset(tlm, 0, sizeof *tlm);
    tlm->utime = utime;
    tlm->step = step;
    tlm->mode = (int8_t)out->mode;
    tlm->controller = (int8_t)out->controller;
    tlm->estimator = (int8_t)out->estimator;
    tlm->est_initialized = (int8_t)out->est_initialized;
    for (int i = 0; i < 4; ++i) {
        tlm->q_BN_est[i] = adcs_to_double(out->q_BN_est.q[i]);
        tlm->q_err[i] = adcs_to_double(out->q_err.q[i]);
        tlm->torque_wheel_Nm[i] = adcs_to_double(out->torque_wheel_Nm[i]);
    }
    for (int i = 0; i < 3; ++i) {
        tlm->w_BN_B_est[i] = adcs_to_double(out->w_BN_B_est.v[i]);
        tlm->err_B_deg[i] = adcs_to_double(out->err_B_deg.v[i]);
        tlm->torque_body_Nm[i] = adcs_to_double(out->torque_body_Nm.v[i]);
    }
    tlm->n_state = (int8_t)out->n_state;
    for (int i = 0; i < ADCS_FSW_P_DIAG_MAX; ++i) { tlm->P_diag[i] = adcs_cov_to_double(out->P_diag[i]); }
    tlm->err_angle_deg = adcs_to_double(out->err_angle_deg);
    tlm->fault_flags = out->fault_flags;
    tlm->torque_clip_count = out->torque_clip_count;
    tlm->momentum_limit_count = out->momentum_limit_count;
    tlm->innov_reject_count = out->innov_reject_count;
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) { tlm->input_reject_count[i] = out->input_reject_count[i]; }
    for (int i = 0; i < ADCS_APP_DROP_SLOTS; ++i) { tlm->link_drop_count[i] = drops[i]; }
    tlm->mode_reason = (int8_t)out->mode_reason;
    tlm->mode_since_utime = out->mode_since_utime_us;
    tlm->mode_transition_count = out->mode_transition_count;
    tlm->ctrl_sat_count = out->ctrl_sat_count;
    for (int i = 0; i < 4; ++i) { tlm->wheel_failed[i] = (int8_t)out->wheel_failed[i]; }
    tlm->ua_axis = (int8_t)out->ua_axis;
    tlm->ua_kD = adcs_to_double(out->ua_kD);
}

/* Parse up to n comma-separated finite doubles; returns the count parsed or -1 on a syntax error. */
static int parse_list(const char *s, double *v, int n)
{
    int k = 0;
    const char *p = s;
    while (k < n) {
        char *end = NULL;
        errno = 0;
        const double x = strtod(p, &end);
        if (end == p || errno != 0 || !isfinite(x)) { return -1; }
        v[k++] = x;
        while (*end == ' ') { ++end; }
        if (*end == '\0') { return k; }
        if (*end != ',') { return -1; }
        p = end + 1;
    }
    return -1; /* more values than expected */
}

static adcs_status_t fail(char *err, size_t err_size, const char *key, const char *why)
{
    if (err != NULL && err_size > 0U) { (void)snprintf(err, err_size, "fsw config '%s': %s", key, why); }
    return ADCS_E_PARAM;
}

adcs_status_t adcs_app_config_set(adcs_fsw_params_t *p, const char *entry, char *err, size_t err_size)
{
    char key[64];
    const char *eq = strchr(entry, '=');
    if (eq == NULL || (size_t)(eq - entry) >= sizeof key || eq == entry) {
        return fail(err, err_size, entry, "expected key=value");
    }
    memcpy(key, entry, (size_t)(eq - entry));
    key[eq - entry] = '\0';
    const char *val = eq + 1;
    double v[4];

    if (strcmp(key, "estimator") == 0) {
        if (strcmp(val, "raw") == 0) { p->estimator = ADCS_EST_RAW; }
        else if (strcmp(val, "ekf") == 0) { p->estimator = ADCS_EST_EKF; }
        else if (strcmp(val, "ekf_as_published") == 0) { p->estimator = ADCS_EST_EKF_AS_PUBLISHED; }
        else if (strcmp(val, "mekf") == 0) { p->estimator = ADCS_EST_MEKF; }
        else { return fail(err, err_size, key, "expected raw, ekf, ekf_as_published or mekf"); }
        return ADCS_OK;
    }
    if (strcmp(key, "controller") == 0) {
        /* horri_palmer / proposed (= cnbq) / hybrid select the underactuated controller with that law */
        if (strcmp(val, "pd") == 0) { p->controller = ADCS_CTRL_PD_EMPIRICAL; }
        else if (strcmp(val, "robust_pd") == 0) { p->controller = ADCS_CTRL_ROBUST_PD; }
        else if (strcmp(val, "robust_pid") == 0) { p->controller = ADCS_CTRL_ROBUST_PID; }
        else if (strcmp(val, "underactuated") == 0) { p->controller = ADCS_CTRL_UNDERACTUATED; }
        else if (strcmp(val, "horri_palmer") == 0) {
            p->controller = ADCS_CTRL_UNDERACTUATED;
            p->ua.law = ADCS_UA_LAW_HORRI_PALMER;
        } else if (strcmp(val, "proposed") == 0 || strcmp(val, "cnbq") == 0) {
            p->controller = ADCS_CTRL_UNDERACTUATED;
            p->ua.law = ADCS_UA_LAW_CNBQ;
        } else if (strcmp(val, "hybrid") == 0) {
            p->controller = ADCS_CTRL_UNDERACTUATED;
            p->ua.law = ADCS_UA_LAW_HYBRID;
        } else {
            return fail(err, err_size, key,
                        "expected pd, robust_pd, robust_pid, underactuated, horri_palmer, proposed, cnbq or hybrid");
        }
        return ADCS_OK;
    }
    if (strcmp(key, "ua_law") == 0) {
        if (strcmp(val, "horri_palmer") == 0) { p->ua.law = ADCS_UA_LAW_HORRI_PALMER; }
        else if (strcmp(val, "cnbq") == 0 || strcmp(val, "proposed") == 0) { p->ua.law = ADCS_UA_LAW_CNBQ; }
        else if (strcmp(val, "hybrid") == 0) { p->ua.law = ADCS_UA_LAW_HYBRID; }
        else { return fail(err, err_size, key, "expected horri_palmer, cnbq (proposed) or hybrid"); }
        return ADCS_OK;
    }
    if (strcmp(key, "ua_axis") == 0) {
        if (strcmp(val, "x") == 0 || strcmp(val, "0") == 0) { p->ua_axis = 0; }
        else if (strcmp(val, "y") == 0 || strcmp(val, "1") == 0) { p->ua_axis = 1; }
        else if (strcmp(val, "z") == 0 || strcmp(val, "2") == 0) { p->ua_axis = 2; }
        else { return fail(err, err_size, key, "expected x, y or z"); }
        return ADCS_OK;
    }
    if (strcmp(key, "ua_a") == 0) {
        if (parse_list(val, v, 4) != 4) { return fail(err, err_size, key, "expected a1,a2,a3,a4"); }
        for (int i = 0; i < 4; ++i) { p->ua.a[i] = adcs_r(v[i]); }
        return ADCS_OK;
    }
    if (strcmp(key, "robust_pd_Kp1") == 0 || strcmp(key, "robust_pd_Kd1") == 0 ||
        strcmp(key, "robust_pid_Kp1") == 0 || strcmp(key, "robust_pid_Kd1") == 0) {
        /* symmetric 3x3 given as "diagonal,off_diagonal" (the structure of [001 4.3, 4.4]) */
        if (parse_list(val, v, 2) != 2) { return fail(err, err_size, key, "expected diagonal,off_diagonal"); }
        adcs_ctrl_robust_params_t *rp = (strncmp(key, "robust_pid", 10) == 0) ? &p->robust_pid : &p->robust_pd;
        const int is_kp = (strstr(key, "Kp1") != NULL) ? 1 : 0;
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                const adcs_real_t e = adcs_hgain_r((i == j) ? v[0] : v[1]);
                if (is_kp) { rp->Kp1[i][j] = e; } else { rp->Kd1[i][j] = e; }
            }
        }
        return ADCS_OK;
    }
    if (strcmp(key, "mekf_att_noise_deg") == 0 || strcmp(key, "mekf_rate_noise_deg_s") == 0) {
        /* 1-sigma per body axis -> variance [rad^2], [(rad/s)^2] */
        if (parse_list(val, v, 3) != 3) { return fail(err, err_size, key, "expected x,y,z"); }
        const int att = (strcmp(key, "mekf_att_noise_deg") == 0) ? 1 : 0;
        for (int i = 0; i < 3; ++i) {
            const double r = (v[i] * 0.017453292519943295) * (v[i] * 0.017453292519943295);
            if (att) { p->mekf.R_att[i] = adcs_cov_r(r); } else { p->mekf.R_rate[i] = adcs_cov_r(r); }
        }
        return ADCS_OK;
    }
    if (strcmp(key, "w_ref_deg_s") == 0) { /* the scenario's unit; w_ref is the same in rad/s */
        if (parse_list(val, v, 3) != 3) { return fail(err, err_size, key, "wrong number of values"); }
        for (int i = 0; i < 3; ++i) { p->w_BN_B_ref.v[i] = adcs_r(v[i] * 0.017453292519943295); }
        return ADCS_OK;
    }
    if (strcmp(key, "J_diag") == 0 || strcmp(key, "q_ref") == 0 || strcmp(key, "w_ref") == 0) {
        const int want = (strcmp(key, "q_ref") == 0) ? 4 : 3;
        if (parse_list(val, v, want) != want) { return fail(err, err_size, key, "wrong number of values"); }
        if (strcmp(key, "J_diag") == 0) {
            for (int i = 0; i < 3; ++i) {
                for (int j = 0; j < 3; ++j) { p->J_B[i][j] = adcs_r((i == j) ? v[i] : 0.0); }
            }
        } else if (want == 4) {
            for (int i = 0; i < 4; ++i) { p->q_BN_ref.q[i] = adcs_r(v[i]); }
        } else {
            for (int i = 0; i < 3; ++i) { p->w_BN_B_ref.v[i] = adcs_r(v[i]); }
        }
        return ADCS_OK;
    }
    if (parse_list(val, v, 1) != 1) { return fail(err, err_size, key, "expected one finite number"); }
    if (strcmp(key, "kp") == 0) { p->kp = adcs_r(v[0]); }
    else if (strcmp(key, "kd") == 0) { p->kd = adcs_r(v[0]); }
    else if (strcmp(key, "dt_s") == 0) { p->dt_s = adcs_r(v[0]); }
    else if (strcmp(key, "ekf_gate_nis") == 0) { p->ekf.gate_nis = adcs_r(v[0]); }
    else if (strcmp(key, "ekf_max_rejects") == 0) { p->ekf.max_consecutive_rejects = (int32_t)v[0]; }
    else if (strcmp(key, "gyro") == 0) {
        if (v[0] != 0.0 && v[0] != 1.0) { return fail(err, err_size, key, "expected 0 or 1"); }
        p->gyro = (int32_t)v[0];
    }
    else if (strcmp(key, "mekf_torque_noise_Nm") == 0) { p->mekf.sigma_torque_sq = adcs_mekf_noise_sq(v[0]); }
    else if (strcmp(key, "mekf_gate_nis") == 0) { p->mekf.gate_nis = adcs_r(v[0]); }
    else if (strcmp(key, "mekf_max_rejects") == 0) { p->mekf.max_consecutive_rejects = (int32_t)v[0]; }
    else if (strcmp(key, "mekf_gyro_arw_deg_rt_h") == 0) {
        p->mekf.gyro_arw_sq = adcs_mekf_noise_sq(v[0] * 0.017453292519943295 / 60.0); /* deg/sqrt(h) -> rad/sqrt(s) */
    }
    else if (strcmp(key, "mekf_gyro_rrw_deg_h_rt_h") == 0) {
        p->mekf.gyro_rrw_sq = adcs_mekf_noise_sq(v[0] * 0.017453292519943295 / 3600.0 / 60.0); /* deg/h/sqrt(h) -> rad/s^1.5 */
    }
    else if (strcmp(key, "mekf_gyro_bias_sigma_deg_h") == 0) {
        p->mekf.gyro_bias0_var = adcs_mekf_noise_sq(v[0] * 0.017453292519943295 / 3600.0); /* deg/h -> rad/s */
    }
    else if (strcmp(key, "st_outage_s") == 0) { p->st_outage_us = (int64_t)(v[0] * 1e6); }
    else if (strcmp(key, "torque_max_Nm") == 0) { /* the key sets every wheel's limit */
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { p->wheels.torque_max_Nm[j] = adcs_r(v[0]); }
    }
    else if (strcmp(key, "h_max_Nms") == 0) {
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { p->wheels.h_max_Nms[j] = adcs_r(v[0]); }
    }
    else if (strcmp(key, "robust_pd_kp2") == 0) { p->robust_pd.kp2 = adcs_hgain_r(v[0]); }
    else if (strcmp(key, "robust_pd_b2") == 0) { p->robust_pd.b2 = adcs_r(v[0]); }
    else if (strcmp(key, "robust_pid_kp2") == 0) { p->robust_pid.kp2 = adcs_hgain_r(v[0]); }
    else if (strcmp(key, "robust_pid_b1") == 0) { p->robust_pid.b1 = adcs_r(v[0]); }
    else if (strcmp(key, "robust_pid_b2") == 0) { p->robust_pid.b2 = adcs_r(v[0]); }
    else if (strcmp(key, "robust_pid_ki") == 0 || strcmp(key, "ki") == 0) { p->robust_pid.ki = adcs_r(v[0]); }
    else if (strcmp(key, "ua_k") == 0) { p->ua.k = adcs_r(v[0]); }
    else if (strcmp(key, "ua_g") == 0) { p->ua.g = adcs_r(v[0]); }
    else if (strcmp(key, "ua_kD") == 0) { p->ua.kD_prime = adcs_r(v[0]); }
    else if (strcmp(key, "ua_K") == 0) { p->ua.K_rate[0] = adcs_r(v[0]); p->ua.K_rate[1] = adcs_r(v[0]); }
    else if (strcmp(key, "ua_hybrid_eps") == 0) { p->ua.hybrid_eps = adcs_r(v[0]); }
    else if (strcmp(key, "ua_saturate") == 0) { p->ua.saturate = (int32_t)v[0]; }
    else if (strcmp(key, "fdir_enabled") == 0) { p->fdir.enabled = (int32_t)v[0]; }
    else if (strcmp(key, "fdir_threshold_Nm") == 0) { p->fdir.r_thr_Nm = adcs_r(v[0]); }
    else if (strcmp(key, "fdir_filter_s") == 0) { p->fdir.tau_f_s = adcs_r(v[0]); }
    else if (strcmp(key, "fdir_persist_s") == 0) {
        p->fdir.n_persist = (int32_t)lround(v[0] / adcs_to_double(p->dt_s));
    }
    else if (strcmp(key, "wheel_disabled") == 0) {
        const int j = (int)v[0];
        if (j < 0 || j >= ADCS_WHEELS_MAX || (double)j != v[0]) { return fail(err, err_size, key, "wheel index 0..3"); }
        p->wheels.enabled[j] = 0;
    }
    else if (strcmp(key, "rd_enter_deg_s") == 0) { p->rd_enter_rad_s = adcs_r(v[0] * 0.017453292519943295); }
    else if (strcmp(key, "rd_exit_deg_s") == 0) { p->rd_exit_rad_s = adcs_r(v[0] * 0.017453292519943295); }
    else if (strcmp(key, "rd_dwell_s") == 0) { p->rd_dwell_us = (int64_t)(v[0] * 1e6); }
    else if (strcmp(key, "rd_gain") == 0) { p->rd_gain = adcs_r(v[0]); }
    else if (strcmp(key, "st_fallback_s") == 0) { p->st_fallback_us = (int64_t)(v[0] * 1e6); }
    else if (strcmp(key, "mode_min_dwell_s") == 0) { p->mode_min_dwell_us = (int64_t)(v[0] * 1e6); }
    else { return fail(err, err_size, key, "unknown key"); }
    return ADCS_OK;
}

adcs_status_t adcs_app_config_build(adcs_fsw_params_t *p, const char *const *entries, size_t n, char *err,
                                    size_t err_size)
{
    adcs_cfg_uys1_fill(p);
    for (size_t i = 0; i < n; ++i) {
        if (adcs_app_config_set(p, entries[i], err, err_size) != ADCS_OK) { return ADCS_E_PARAM; }
    }
    if (adcs_fsw_params_validate(p) == ADCS_OK) { return ADCS_OK; }
    /* Diagnose: the first entry after which the table no longer validates. */
    adcs_cfg_uys1_fill(p);
    for (size_t i = 0; i < n; ++i) {
        (void)adcs_app_config_set(p, entries[i], err, err_size);
        if (adcs_fsw_params_validate(p) != ADCS_OK) {
            (void)snprintf(err, err_size, "fsw config '%s': the parameter table is out of range after this entry "
                           "(ranges: docs/controllers.md, fsw/inc/adcs/*.h)", entries[i]);
            return ADCS_E_PARAM;
        }
    }
    (void)snprintf(err, err_size, "fsw config: the parameter table is out of range (a combination of entries)");
    return ADCS_E_PARAM;
}
