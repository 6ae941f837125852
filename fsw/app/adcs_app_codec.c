/**
 * @file adcs_app_codec.c
 * @brief LCM message <-> flight-core conversion, validation and the run check (see adcs_app_codec.h).
 */
#include "adcs_app_codec.h"

#include <limits.h>
#include <math.h>
#include <string.h>

/* lcm-gen fingerprints, big endian, in the first 8 bytes of every payload. */
static int64_t payload_hash(const void *data, size_t size)
{
    const uint8_t *b = (const uint8_t *)data;
    uint64_t h = 0;
    for (size_t i = 0; i < 8U && i < size; ++i) { h = (h << 8) | (uint64_t)b[i]; }
    return (int64_t)h;
}

/* The size handed to an lcm-gen decoder (an int): -1 when the payload cannot be one message (then the prelude
 * reports it), never a size_t -> int conversion out of range. */
static int decode_len(size_t size)
{
    return ((size > 8U) && (size <= (size_t)INT_MAX)) ? (int)size : -1;
}

static int all_finite(const double *x, int n)
{
    for (int i = 0; i < n; ++i) {
        if (!isfinite(x[i])) { return 0; }
    }
    return 1;
}

/* Every value converts to this build's scalar without overflow (and is finite): what adcs_app_real takes. */
static int all_real(const double *x, int n)
{
    for (int i = 0; i < n; ++i) {
        if (adcs_r_no_overflow(x[i]) == 0) { return 0; }
    }
    return 1;
}

int adcs_app_drop_is_foreign(adcs_app_drop_t r)
{
    return ((r == ADCS_APP_DROP_RUN_ID) || (r == ADCS_APP_DROP_SEQUENCE)) ? 1 : 0;
}

void adcs_app_run_reset(adcs_app_run_t *run)
{
    run->run_id = 0;
    run->last_step = -1;
    run->answered = 0;
}

void adcs_app_run_begin(adcs_app_run_t *run, int64_t run_id, int64_t first_step)
{
    run->run_id = run_id;
    run->last_step = first_step - 1; /* first_step >= 0 (adcs_app_run_control): no overflow */
    run->answered = 0;
}

void adcs_app_run_answered(adcs_app_run_t *run, int64_t step)
{
    run->last_step = step;
    run->answered = 1;
}

adcs_app_drop_t adcs_app_run_accepts(const adcs_app_run_t *run, int64_t run_id)
{
    if (run->run_id == 0) { return ADCS_APP_DROP_NO_RUN; }
    return (run_id == run->run_id) ? ADCS_APP_DROP_NONE : ADCS_APP_DROP_RUN_ID;
}

adcs_app_drop_t adcs_app_run_check(const adcs_app_run_t *run, int64_t run_id, int64_t step, int *repeat)
{
    *repeat = 0;
    const adcs_app_drop_t r = adcs_app_run_accepts(run, run_id);
    if (r != ADCS_APP_DROP_NONE) { return r; }
    if (step == run->last_step) {
        if (run->answered != 0) {
            *repeat = 1;
            return ADCS_APP_DROP_NONE;
        }
        return ADCS_APP_DROP_STALE_STEP;
    }
    if (step < run->last_step) { return ADCS_APP_DROP_STALE_STEP; }
    /* step > last_step >= -1, so step - 1 cannot overflow */
    return ((step - 1) > run->last_step) ? ADCS_APP_DROP_SEQUENCE : ADCS_APP_DROP_NONE;
}

adcs_app_ctl_t adcs_app_run_control(const adcs_app_run_t *run, const adcs_run_control_t *msg, adcs_app_drop_t *drop)
{
    *drop = ADCS_APP_DROP_NONE;
    if (msg->command == ADCS_RUN_CONTROL_T_CMD_START) {
        if (msg->icd_version != ADCS_RUN_CONTROL_T_ICD_VERSION) {
            *drop = ADCS_APP_DROP_FINGERPRINT; /* another version of the interface */
        } else if (msg->step < 0) {
            *drop = ADCS_APP_DROP_SIZE;
        } else if ((msg->run_id != 0) && (run->run_id == 0)) {
            return ADCS_APP_CTL_START;
        } else if ((msg->run_id != 0) && (msg->run_id == run->run_id)) {
            return ADCS_APP_CTL_REPEAT;
        } else {
            *drop = ADCS_APP_DROP_RUN_ID; /* 0 is never a run's nonce; another one mid-run is not ours */
        }
    } else if (msg->command == ADCS_RUN_CONTROL_T_CMD_STOP) {
        *drop = adcs_app_run_accepts(run, msg->run_id);
        if (*drop == ADCS_APP_DROP_NONE) { return ADCS_APP_CTL_STOP; }
    } else {
        *drop = ADCS_APP_DROP_SIZE; /* a command value out of range */
    }
    return ADCS_APP_CTL_DROP;
}

adcs_app_drop_t adcs_app_reply_check(int64_t run_id, int64_t want_step, int64_t msg_run_id, int64_t msg_step)
{
    if ((run_id == 0) || (msg_run_id != run_id)) { return ADCS_APP_DROP_RUN_ID; }
    if (msg_step < want_step) { return ADCS_APP_DROP_STALE_STEP; }
    return (msg_step > want_step) ? ADCS_APP_DROP_SEQUENCE : ADCS_APP_DROP_NONE;
}

/* Field checks of a decoded message, shared by its own decoder and the one-message-per-step bundles. */
static adcs_app_drop_t check_star_tracker(const adcs_star_tracker_t *msg)
{
    return (all_real(msg->q_BN, 4) && all_real(msg->w_BN_B, 3)) ? ADCS_APP_DROP_NONE : ADCS_APP_DROP_NONFINITE;
}

static adcs_app_drop_t check_wheel_tach(const adcs_wheel_tach_t *msg)
{
    if (msg->n_wheels < 1 || msg->n_wheels > ADCS_WHEEL_TACH_T_MAX_WHEELS) { return ADCS_APP_DROP_SIZE; }
    /* the speed stays a double (logged, not an FSW input); the momentum goes into the core */
    if (!all_finite(msg->speed_rad_s, 4) || !all_real(msg->h_Nms, 4)) { return ADCS_APP_DROP_NONFINITE; }
    return ADCS_APP_DROP_NONE;
}

static adcs_app_drop_t check_gyro(const adcs_gyro_t *msg)
{
    return all_real(msg->w_BN_B, 3) ? ADCS_APP_DROP_NONE : ADCS_APP_DROP_NONFINITE;
}

static adcs_app_drop_t check_wheel_cmd(const adcs_wheel_cmd_t *msg)
{
    if (msg->n_wheels < 1 || msg->n_wheels > ADCS_WHEEL_TACH_T_MAX_WHEELS) { return ADCS_APP_DROP_SIZE; }
    if (!all_finite(msg->torque_Nm, 4)) { return ADCS_APP_DROP_NONFINITE; }
    return ADCS_APP_DROP_NONE;
}

/* Shared prelude: truncated / wrong type / decode result / trailing bytes. */
adcs_app_drop_t adcs_app_check_decode(const void *data, size_t size, int64_t hash, int decoded)
{
    if (size < 8U) { return ADCS_APP_DROP_TRUNCATED; }
    if (payload_hash(data, size) != hash) { return ADCS_APP_DROP_FINGERPRINT; }
    if (size > (size_t)INT_MAX) { return ADCS_APP_DROP_SIZE; }
    if (decoded < 0) { return ADCS_APP_DROP_TRUNCATED; }
    if ((size_t)decoded != size) { return ADCS_APP_DROP_SIZE; }
    return ADCS_APP_DROP_NONE;
}

adcs_app_drop_t adcs_app_decode_star_tracker(const void *data, size_t size, adcs_star_tracker_t *msg)
{
    const int len = decode_len(size);
    const int n = (len > 0) ? adcs_star_tracker_t_decode(data, 0, len, msg) : -1;
    const adcs_app_drop_t r = adcs_app_check_decode(data, size, __adcs_star_tracker_t_get_hash(), n);
    return (r != ADCS_APP_DROP_NONE) ? r : check_star_tracker(msg);
}

adcs_app_drop_t adcs_app_decode_wheel_tach(const void *data, size_t size, adcs_wheel_tach_t *msg)
{
    const int len = decode_len(size);
    const int n = (len > 0) ? adcs_wheel_tach_t_decode(data, 0, len, msg) : -1;
    const adcs_app_drop_t r = adcs_app_check_decode(data, size, __adcs_wheel_tach_t_get_hash(), n);
    return (r != ADCS_APP_DROP_NONE) ? r : check_wheel_tach(msg);
}

adcs_app_drop_t adcs_app_decode_gyro(const void *data, size_t size, adcs_gyro_t *msg)
{
    const int len = decode_len(size);
    const int n = (len > 0) ? adcs_gyro_t_decode(data, 0, len, msg) : -1;
    const adcs_app_drop_t r = adcs_app_check_decode(data, size, __adcs_gyro_t_get_hash(), n);
    return (r != ADCS_APP_DROP_NONE) ? r : check_gyro(msg);
}

adcs_app_drop_t adcs_app_decode_wheel_cmd(const void *data, size_t size, adcs_wheel_cmd_t *msg)
{
    const int len = decode_len(size);
    const int n = (len > 0) ? adcs_wheel_cmd_t_decode(data, 0, len, msg) : -1;
    const adcs_app_drop_t r = adcs_app_check_decode(data, size, __adcs_wheel_cmd_t_get_hash(), n);
    return (r != ADCS_APP_DROP_NONE) ? r : check_wheel_cmd(msg);
}

adcs_app_drop_t adcs_app_decode_sensors(const void *data, size_t size, adcs_fsw_sensors_t *msg)
{
    const int len = decode_len(size);
    const int n = (len > 0) ? adcs_fsw_sensors_t_decode(data, 0, len, msg) : -1;
    adcs_app_drop_t r = adcs_app_check_decode(data, size, __adcs_fsw_sensors_t_get_hash(), n);
    if (r != ADCS_APP_DROP_NONE) { return r; }
    if (msg->has_gyro != 0 && msg->has_gyro != 1) { return ADCS_APP_DROP_SIZE; }
    /* one step of one run: parts that disagree were not made by one sim step */
    if (msg->tach.step != msg->st.step || msg->tach.run_id != msg->st.run_id ||
        (msg->has_gyro != 0 && (msg->gyro.step != msg->st.step || msg->gyro.run_id != msg->st.run_id))) {
        return ADCS_APP_DROP_SIZE;
    }
    r = check_star_tracker(&msg->st);
    if (r == ADCS_APP_DROP_NONE) { r = check_wheel_tach(&msg->tach); }
    if (r == ADCS_APP_DROP_NONE && msg->has_gyro != 0) { r = check_gyro(&msg->gyro); }
    return r;
}

adcs_app_drop_t adcs_app_decode_answer(const void *data, size_t size, adcs_fsw_answer_t *msg)
{
    const int len = decode_len(size);
    const int n = (len > 0) ? adcs_fsw_answer_t_decode(data, 0, len, msg) : -1;
    const adcs_app_drop_t r = adcs_app_check_decode(data, size, __adcs_fsw_answer_t_get_hash(), n);
    if (r != ADCS_APP_DROP_NONE) { return r; }
    if (msg->tlm.step != msg->cmd.step || msg->tlm.run_id != msg->cmd.run_id) { return ADCS_APP_DROP_SIZE; }
    return check_wheel_cmd(&msg->cmd);
}

adcs_app_drop_t adcs_app_decode_telemetry(const void *data, size_t size, adcs_fsw_telemetry_t *msg)
{
    const int len = decode_len(size);
    const int n = (len > 0) ? adcs_fsw_telemetry_t_decode(data, 0, len, msg) : -1;
    return adcs_app_check_decode(data, size, __adcs_fsw_telemetry_t_get_hash(), n);
}

adcs_app_drop_t adcs_app_decode_run_control(const void *data, size_t size, adcs_run_control_t *msg)
{
    const int len = decode_len(size);
    const int n = (len > 0) ? adcs_run_control_t_decode(data, 0, len, msg) : -1;
    return adcs_app_check_decode(data, size, __adcs_run_control_t_get_hash(), n);
}

adcs_real_t adcs_app_real(double x)
{
    /* f32: (float)x of a finite |x| > FLT_MAX is undefined in C99 6.3.1.5; fix: adcs_r would saturate (and count a
     * core saturation for a link value). Both become the NaN the core's input validation refuses. */
    return (adcs_r_no_overflow(x) != 0) ? adcs_r(x) : adcs_r((double)NAN);
}

void adcs_app_sensors_to_in(const adcs_star_tracker_t *st, const adcs_wheel_tach_t *tach, adcs_fsw_in_t *in)
{
    memset(in, 0, sizeof *in);
    in->utime_us = st->utime;
    in->st_sample_utime_us = st->sample_utime;
    for (int i = 0; i < 4; ++i) { in->st_q_BN.q[i] = adcs_app_real(st->q_BN[i]); }
    for (int i = 0; i < 3; ++i) { in->st_w_BN_B.v[i] = adcs_app_real(st->w_BN_B[i]); }
    in->st_status = st->status;
    for (int i = 0; i < ADCS_WHEELS_MAX; ++i) {
        const int present = (i < tach->n_wheels) ? 1 : 0;
        in->tach_h_Nms[i] = present ? adcs_app_real(tach->h_Nms[i]) : adcs_r(0.0);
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
    for (int i = 0; i < 3; ++i) { in->gyro_w_B.v[i] = adcs_app_real(gyro->w_BN_B[i]); }
    in->gyro_status = gyro->status;
}

int32_t adcs_app_u32_bits(uint32_t x)
{
    /* above INT32_MAX: x - 2^32, computed without converting an out-of-range value */
    return (x <= (uint32_t)INT32_MAX) ? (int32_t)x : (int32_t)(x - 2147483648U) - INT32_MAX - 1;
}

void adcs_app_out_to_cmd(const adcs_fsw_out_t *out, int64_t step, int64_t utime, int64_t run_id, adcs_wheel_cmd_t *cmd)
{
    memset(cmd, 0, sizeof *cmd);
    cmd->utime = utime;
    cmd->step = step;
    cmd->run_id = run_id;
    cmd->n_wheels = (int8_t)out->n_wheels;
    for (int i = 0; i < ADCS_WHEELS_MAX; ++i) {
        cmd->torque_Nm[i] = adcs_to_double(out->torque_wheel_Nm[i]);
        cmd->enabled[i] = (int8_t)out->wheel_enabled[i];
    }
}

void adcs_app_out_to_tlm(const adcs_fsw_out_t *out, int64_t step, int64_t utime, int64_t run_id,
                         const int32_t drops[ADCS_APP_DROP_SLOTS], adcs_fsw_telemetry_t *tlm)
{
    memset(tlm, 0, sizeof *tlm);
    tlm->utime = utime;
    tlm->step = step;
    tlm->run_id = run_id;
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
    /* The NIS is a quadratic form with the inverse of a covariance-class matrix: adcs_icov_form has removed
     * the class scale (fix: 2^-24), so it is an ordinary real (adcs_to_double, not adcs_cov_to_double). */
    tlm->nis = adcs_to_double(out->nis);
    tlm->nis_dof = (int8_t)out->nis_dof;
    tlm->nis_rejected = (int8_t)out->nis_rejected;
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
    tlm->table_version = out->table_version;
    tlm->table_crc32 = adcs_app_u32_bits(out->table_crc);
    tlm->table_load_count = out->table_load_count;
    tlm->table_reject_count = out->table_reject_count;
    tlm->table_scrub_count = out->table_scrub_count;
}
