/**
 * @file fuzz_seeds.c
 * @brief Writes the binary seed corpora of the fuzz targets (tests/fuzz/corpus/<target>/, docs/fuzzing.md):
 *        valid inputs in each target's input format, built with the project's own encoders (lcm-gen C,
 *        adcs_app_table_to_msg, adcs_frame_encode, the UYS-1 default image), so the fuzzer starts from
 *        messages, frames and tables the flight software accepts.
 *
 * usage: adcs_fuzz_seeds OUT_DIR   (writes OUT_DIR/<target>/<name>; the directories must exist)
 * The scenario corpus is the shipped scenarios, copied by tools/fuzz --regen-seeds.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "adcs_app_codec.h"
#include "adcs_app_table.h"
#include "adcs_cfg_uys1.h"
#include "adcs_frame.h"
#include "adcs_fsw_table_status_t.h"
#include "adcs_run_control_t.h"

#define BUF_MAX 8192
#define SEED_RUN_ID 0x2545F4914F6CDD1DLL /* a run nonce (63 bits, not 0) */

static const char *g_out;
static const char *const k_variants[3] = {"f64", "f32", "fix"};

static void put(const char *target, const char *name, const uint8_t *b, size_t n)
{
    char path[1024];
    (void)snprintf(path, sizeof path, "%s/%s/%s", g_out, target, name);
    FILE *f = fopen(path, "wb");
    if ((f == NULL) || (fwrite(b, 1U, n, f) != n) || (fclose(f) != 0)) {
        fprintf(stderr, "adcs_fuzz_seeds: cannot write %s\n", path);
        exit(1);
    }
}

static void put_variants(const char *prefix, const char *name, const uint8_t *b, size_t n)
{
    for (int v = 0; v < 3; ++v) {
        char target[64];
        (void)snprintf(target, sizeof target, "%s_%s", prefix, k_variants[v]);
        put(target, name, b, n);
    }
}

static adcs_star_tracker_t st_msg(int64_t step)
{
    adcs_star_tracker_t st;
    memset(&st, 0, sizeof st);
    st.utime = step * 10000;
    st.step = step;
    st.sample_utime = step * 10000;
    st.q_BN[0] = 0.25881904510252074; /* 30 deg about x */
    st.q_BN[3] = 0.96592582628906831;
    st.w_BN_B[2] = 0.01;
    st.status = ADCS_STAR_TRACKER_T_STATUS_VALID;
    st.run_id = SEED_RUN_ID;
    return st;
}

static adcs_wheel_tach_t tach_msg(int64_t step)
{
    adcs_wheel_tach_t t;
    memset(&t, 0, sizeof t);
    t.utime = step * 10000;
    t.step = step;
    t.n_wheels = 3;
    for (int j = 0; j < 3; ++j) {
        t.speed_rad_s[j] = 10.0 * (double)(j + 1);
        t.h_Nms[j] = 1.0e-3 * (double)(j + 1);
        t.status[j] = ADCS_WHEEL_TACH_T_STATUS_OK;
    }
    t.status[3] = ADCS_WHEEL_TACH_T_STATUS_NO_DATA;
    t.run_id = SEED_RUN_ID;
    return t;
}

/* u16 length, star tracker, tach (lcm_decode selector 0, and the frame STEP payload after the drops). */
static size_t st_tach_pair(uint8_t *b, size_t cap, int64_t step)
{
    const adcs_star_tracker_t st = st_msg(step);
    const adcs_wheel_tach_t tach = tach_msg(step);
    const int n_st = adcs_star_tracker_t_encode(b, 2, (int)cap - 2, &st);
    adcs_frame_put_u16(b, (uint16_t)n_st);
    const int n_tach = adcs_wheel_tach_t_encode(b, 2 + n_st, (int)cap - 2 - n_st, &tach);
    return (size_t)(2 + n_st + n_tach);
}

static void seeds_fsw_step(void)
{
    uint8_t b[512];
    /* header: estimator, controller, flags; then one mask byte per step (0: nominal) */
    static const uint8_t headers[6][3] = {{0, 0, 0}, {1, 1, 0}, {2, 0, 1}, {3, 2, 0}, {0, 3, 2}, {2, 2, 3}};
    static const char *const names[6] = {"ekf_pd", "as_published_robust_pd", "mekf_gyro_pd", "raw_robust_pid",
                                         "ekf_ua_scale", "mekf_gyro_pid_scale"};
    for (int h = 0; h < 6; ++h) {
        memset(b, 0, sizeof b);
        memcpy(b, headers[h], 3);
        put_variants("fsw_step", names[h], b, 3U + 48U);
    }
    /* 30 deg attitude change at step 1, then samples every step */
    size_t n = 0U;
    memset(b, 0, sizeof b);
    n = 3U;
    b[n++] = 0x04U; b[n++] = 0x01U; b[n++] = 30U; b[n++] = 0U; b[n++] = 0U;
    n += 40U;
    put_variants("fsw_step", "attitude_30deg", b, n);
    /* samples re-sent (no new sample) for 40 steps: an outage */
    memset(b, 0, sizeof b);
    n = 3U;
    for (int k = 0; k < 40; ++k) { b[n++] = 0x80U; }
    put_variants("fsw_step", "outage", b, n);
    /* tach momenta: 10 mNm s on every wheel (selector 11: i16 * 1e-6) */
    memset(b, 0, sizeof b);
    n = 3U;
    b[n++] = 0x20U;
    for (int j = 0; j < 4; ++j) { b[n++] = 11U; b[n++] = 0x27U; b[n++] = 0x10U; }
    n += 20U;
    put_variants("fsw_step", "tach_10mNms", b, n);
    /* a rejected sample (status 2) then nominal */
    memset(b, 0, sizeof b);
    n = 3U;
    b[n++] = 0x10U; b[n++] = 0x82U; b[n++] = 0U; b[n++] = 0U; b[n++] = 0U; b[n++] = 0U; b[n++] = 0U;
    n += 10U;
    put_variants("fsw_step", "st_status_bad", b, n);
    /* a step whose time goes backwards (selector 0, delta -20 ms) */
    memset(b, 0, sizeof b);
    n = 3U + 5U;
    b[n++] = 0x01U; b[n++] = 0U; b[n++] = 0xFFU; b[n++] = 0xECU;
    n += 5U;
    put_variants("fsw_step", "time_backwards", b, n);
}

static void seeds_lcm(void)
{
    static uint8_t b[BUF_MAX];
    int n;
    /* 0: star tracker + tach */
    b[0] = 0U;
    put_variants("lcm_decode", "star_tracker_tach", b, 1U + st_tach_pair(&b[1], BUF_MAX - 1U, 7));
    /* 2: gyro */
    adcs_gyro_t g;
    memset(&g, 0, sizeof g);
    g.utime = 70000;
    g.step = 7;
    g.w_BN_B[0] = 0.001;
    g.status = ADCS_GYRO_T_STATUS_VALID;
    g.run_id = SEED_RUN_ID;
    b[0] = 2U;
    n = adcs_gyro_t_encode(b, 1, BUF_MAX - 1, &g);
    put_variants("lcm_decode", "gyro", b, 1U + (size_t)n);
    /* 3: wheel command, 4: table, 6: telemetry: from one step of the core */
    static adcs_fsw_state_t fsw;
    adcs_fsw_params_t p;
    adcs_cfg_uys1_fill(&p);
    if (adcs_fsw_init(&fsw, &p) != ADCS_OK) { exit(1); }
    adcs_fsw_in_t in;
    const adcs_star_tracker_t st = st_msg(0);
    const adcs_wheel_tach_t tach = tach_msg(0);
    adcs_app_sensors_to_in(&st, &tach, &in);
    adcs_fsw_out_t out;
    (void)adcs_fsw_step(&fsw, &in, &out);
    (void)adcs_fsw_step(&fsw, &in, &out);
    adcs_wheel_cmd_t cmd;
    adcs_app_out_to_cmd(&out, 0, 0, SEED_RUN_ID, &cmd);
    b[0] = 3U;
    n = adcs_wheel_cmd_t_encode(b, 1, BUF_MAX - 1, &cmd);
    put_variants("lcm_decode", "wheel_cmd", b, 1U + (size_t)n);
    static const int32_t drops[ADCS_APP_DROP_SLOTS] = {0, 1, 0, 2, 0, 0, 0, 0};
    static adcs_fsw_telemetry_t tlm;
    adcs_app_out_to_tlm(&out, 0, 0, SEED_RUN_ID, drops, &tlm);
    b[0] = 6U;
    n = adcs_fsw_telemetry_t_encode(b, 1, BUF_MAX - 1, &tlm);
    put_variants("lcm_decode", "fsw_telemetry", b, 1U + (size_t)n);
    static adcs_table_image_t img;
    static adcs_fsw_table_t tmsg;
    adcs_cfg_uys1_image(&img);
    adcs_app_table_to_msg(&img, 3, 1000, 42, &tmsg);
    b[0] = 4U;
    n = adcs_fsw_table_t_encode(b, 1, BUF_MAX - 1, &tmsg);
    put_variants("lcm_decode", "fsw_table_default", b, 1U + (size_t)n);
    /* table load target, LCM form (mode 2, version byte 3) */
    b[0] = 2U;
    b[1] = 3U;
    n = adcs_fsw_table_t_encode(b, 2, BUF_MAX - 2, &tmsg);
    put_variants("table_load", "lcm_default_v3", b, 2U + (size_t)n);
    b[0] = 6U; /* the same at boot */
    put_variants("table_load", "lcm_default_v3_boot", b, 2U + (size_t)n);
    /* 5: run control */
    adcs_run_control_t rc;
    memset(&rc, 0, sizeof rc);
    rc.run_id = SEED_RUN_ID;
    rc.icd_version = ADCS_RUN_CONTROL_T_ICD_VERSION;
    rc.command = ADCS_RUN_CONTROL_T_CMD_START;
    b[0] = 5U;
    n = adcs_run_control_t_encode(b, 1, BUF_MAX - 1, &rc);
    put_variants("lcm_decode", "run_control_start", b, 1U + (size_t)n);
    /* 7: table status */
    adcs_fsw_table_status_t ts;
    adcs_table_diag_t diag = {3, 0, ADCS_TABLE_RULE_BOUND, 7.5};
    adcs_app_table_status(&tmsg, ADCS_FSW_TABLE_STATUS_T_STATUS_REJECTED, &diag, &fsw, &ts);
    b[0] = 7U;
    n = adcs_fsw_table_status_t_encode(b, 1, BUF_MAX - 1, &ts);
    put_variants("lcm_decode", "fsw_table_status", b, 1U + (size_t)n);
    /* 8: one sensor message of a step (with a gyro), 9: the answer to it (the command and telemetry above) */
    static adcs_fsw_sensors_t sens;
    memset(&sens, 0, sizeof sens);
    sens.st = st_msg(7);
    sens.tach = tach_msg(7);
    sens.has_gyro = 1;
    sens.gyro = g;
    b[0] = 8U;
    n = adcs_fsw_sensors_t_encode(b, 1, BUF_MAX - 1, &sens);
    put_variants("lcm_decode", "fsw_sensors", b, 1U + (size_t)n);
    static adcs_fsw_answer_t ans;
    ans.tlm = tlm;
    ans.cmd = cmd;
    b[0] = 9U;
    n = adcs_fsw_answer_t_encode(b, 1, BUF_MAX - 1, &ans);
    put_variants("lcm_decode", "fsw_answer", b, 1U + (size_t)n);
}

static void seeds_table(void)
{
    static uint8_t b[BUF_MAX];
    /* edits form: none (the default image, version 1), one edit (kp at its upper bound), at boot */
    b[0] = 0U;
    b[1] = 1U;
    put_variants("table_load", "default_v1", b, 2U);
    b[0] = 4U;
    put_variants("table_load", "default_v1_boot", b, 2U);
    b[0] = 0U;
    b[2] = (uint8_t)ADCS_TF_ID_kp;
    b[3] = 0U;
    b[4] = 9U; /* scaled: kp * (1 + 32/64) */
    b[5] = 32U;
    put_variants("table_load", "kp_x1p5", b, 6U);
    b[2] = (uint8_t)ADCS_TF_ID_estimator;
    b[3] = 0U;
    b[4] = 1U; /* hi: MEKF */
    put_variants("table_load", "estimator_mekf", b, 5U);
    /* raw image form: the default image's bytes */
    static adcs_table_image_t img;
    adcs_cfg_uys1_image(&img);
    b[0] = 1U;
    b[1] = 2U;
    memcpy(&b[2], &img, sizeof img);
    put_variants("table_load", "raw_default", b, 2U + sizeof img);
}

static void seeds_frame(void)
{
    static uint8_t b[BUF_MAX];
    static uint8_t pl[ADCS_FRAME_MAX_PAYLOAD];
    size_t n = 1U;
    b[0] = 7U; /* chunk seed */
    n += adcs_frame_encode(ADCS_FRAME_T_RESET, 1U, NULL, 0U, &b[n], BUF_MAX - n);
    put("frame", "reset", b, n);
    /* STEP: drops, then the star-tracker / tach pair */
    for (size_t i = 0U; i < ADCS_APP_DROP_SLOTS; ++i) { adcs_frame_put_u32(&pl[4U * i], (uint32_t)i); }
    const size_t at = 4U * ADCS_APP_DROP_SLOTS;
    const size_t n_pair = st_tach_pair(&pl[at], sizeof pl - at, 3);
    const size_t n_step = adcs_frame_encode(ADCS_FRAME_T_STEP, 2U, pl, at + n_pair, &b[n], BUF_MAX - n);
    put("frame", "reset_step", b, n + n_step);
    /* garbage before a frame, two frames back to back, then a truncated one */
    n = 1U;
    b[n++] = 0xADU;
    b[n++] = 0x00U;
    b[n++] = 0x55U;
    n += adcs_frame_encode(ADCS_FRAME_T_STATS, 3U, NULL, 0U, &b[n], BUF_MAX - n);
    n += adcs_frame_encode(ADCS_FRAME_T_STEP, 4U, pl, at + n_pair, &b[n], BUF_MAX - n);
    const size_t half = adcs_frame_encode(ADCS_FRAME_T_HALT, 5U, NULL, 0U, &b[n], BUF_MAX - n) / 2U;
    put("frame", "garbage_stats_step_truncated", b, n + half);
    /* TABLE part: u16 offset 0, u16 total 8, 8 bytes */
    adcs_frame_put_u16(&pl[0], 0U);
    adcs_frame_put_u16(&pl[2], 8U);
    memset(&pl[4], 0xA5, 8U);
    n = 1U;
    n += adcs_frame_encode(ADCS_FRAME_T_TABLE, 6U, pl, 12U, &b[n], BUF_MAX - n);
    put("frame", "table_part", b, n);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
        return 2;
    }
    g_out = argv[1];
    seeds_fsw_step();
    seeds_lcm();
    seeds_table();
    seeds_frame();
    return 0;
}
