/**
 * @file adcs_replay.c
 * @brief Replay a recorded run: feed its sensor channels into the flight core (in-process, through the same
 *        codec as the FSW node) and diff every output against the recorded telemetry and command.
 *
 * The core runs on the table the run flew: the log's ADCS_FSW_TABLE messages are loaded as the FSW node loads
 * them (checked, converted, validated, activated), in their place in the log; before the first one the core
 * runs on the compiled-in default table, as the node boots.
 *
 * usage: adcs_replay_<variant> LOG
 * Prints one JSON object: steps, identical (bit-exact encoded messages), first_diff_step, tables loaded and
 * refused, and per output the max absolute difference. Exit 0 identical, 1 different, 2 usage/log error.
 * The recorded link_drop_count (a property of the link, not of the core) is copied before comparing.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "adcs_app_codec.h"
#include "adcs_app_table.h"

typedef struct {
    const char *name;
    double max_abs;
} diff_t;

enum { D_Q_EST, D_W_EST, D_P, D_Q_ERR, D_ERR_ANG, D_TAU_BODY, D_TAU_WHEEL, D_NIS, D_NIS_GATE, D_MODE, D_FLAGS,
       D_COUNTERS, D_N };

static void upd(diff_t *d, const double *a, const double *b, int n)
{
    for (int i = 0; i < n; ++i) {
        const double e = fabs(a[i] - b[i]);
        if (e > d->max_abs || isnan(e)) { d->max_abs = isnan(e) ? (double)INFINITY : e; }
    }
}

static void upd_int(diff_t *d, long a, long b)
{
    const double e = fabs((double)(a - b));
    if (e > d->max_abs) { d->max_abs = e; }
}

int main(int argc, char **argv)
{
    static adcs_fsw_params_t inactive;
    static adcs_fsw_state_t fsw;
    static adcs_table_image_t img;
    static adcs_fsw_table_t tmsg;
    if (argc != 2) {
        fprintf(stderr, "usage: %s LOG\n", argv[0]);
        return 2;
    }
    adcs_table_id_t id;
    adcs_table_diag_t diag;
    adcs_cfg_uys1_image(&img);
    id.version = 0;
    id.crc = adcs_table_image_crc(&img);
    if (adcs_app_table_activate(&fsw, &inactive, &img, &id, &diag) != ADCS_OK) {
        fprintf(stderr, "adcs_replay: the compiled-in table does not validate\n");
        return 2;
    }
    long tables_loaded = 0, tables_refused = 0;
    lcm_eventlog_t *log = lcm_eventlog_create(argv[1], "r");
    if (log == NULL) {
        fprintf(stderr, "adcs_replay: cannot read %s\n", argv[1]);
        return 2;
    }
    diff_t d[D_N] = {{"q_BN_est", 0}, {"w_BN_B_est", 0}, {"P_diag", 0}, {"q_err", 0}, {"err_angle_deg", 0},
                     {"torque_body_Nm", 0}, {"torque_wheel_Nm", 0}, {"nis", 0}, {"nis_dof_rejected", 0},
                     {"mode", 0}, {"fault_flags", 0}, {"counters", 0}};
    adcs_star_tracker_t st;
    adcs_wheel_tach_t tach;
    adcs_gyro_t gyro;
    int have_gyro = 0;

    adcs_fsw_telemetry_t tlm_rec, tlm_new;
    adcs_wheel_cmd_t cmd_rec, cmd_new;
    int have_st = 0, have_tach = 0, have_new = 0;
    long steps = 0, first_diff = -1, bad_events = 0;
    static uint8_t buf_a[4096], buf_b[4096];
    lcm_eventlog_event_t *ev;
    while ((ev = lcm_eventlog_read_next_event(log)) != NULL) {
        const size_t n = (size_t)ev->datalen;
        if (strcmp(ev->channel, "ADCS_FSW_TABLE") == 0) {
            if (adcs_app_decode_table(ev->data, n, &tmsg) != ADCS_APP_DROP_NONE ||
                adcs_app_table_from_msg(&tmsg, &img, &id, &diag) != ADCS_OK) {
                bad_events++;
            } else if (adcs_app_table_activate(&fsw, &inactive, &img, &id, &diag) == ADCS_OK) {
                tables_loaded++;
            } else {
                tables_refused++;
            }
        } else if (strcmp(ev->channel, "ADCS_STAR_TRACKER") == 0) {
            have_st = adcs_app_decode_star_tracker(ev->data, n, &st) == ADCS_APP_DROP_NONE;
        } else if (strcmp(ev->channel, "ADCS_WHEEL_TACH") == 0) {
            have_tach = adcs_app_decode_wheel_tach(ev->data, n, &tach) == ADCS_APP_DROP_NONE;
        } else if (strcmp(ev->channel, "ADCS_GYRO") == 0) {
            have_gyro = adcs_app_decode_gyro(ev->data, n, &gyro) == ADCS_APP_DROP_NONE;
        } else if (strcmp(ev->channel, "ADCS_FSW_TLM") == 0 && have_new) {
            if (adcs_fsw_telemetry_t_decode(ev->data, 0, ev->datalen, &tlm_rec) < 0) { bad_events++; }
            else {
                memcpy(tlm_new.link_drop_count, tlm_rec.link_drop_count, sizeof tlm_new.link_drop_count);
                const int na = adcs_fsw_telemetry_t_encode(buf_a, 0, (int)sizeof buf_a, &tlm_rec);
                const int nb = adcs_fsw_telemetry_t_encode(buf_b, 0, (int)sizeof buf_b, &tlm_new);
                if (na != nb || memcmp(buf_a, buf_b, (size_t)na) != 0) {
                    if (first_diff < 0) { first_diff = (long)tlm_rec.step; }
                    upd(&d[D_Q_EST], tlm_rec.q_BN_est, tlm_new.q_BN_est, 4);
                    upd(&d[D_W_EST], tlm_rec.w_BN_B_est, tlm_new.w_BN_B_est, 3);
                    upd(&d[D_P], tlm_rec.P_diag, tlm_new.P_diag, 9);
                    upd(&d[D_Q_ERR], tlm_rec.q_err, tlm_new.q_err, 4);
                    upd(&d[D_ERR_ANG], &tlm_rec.err_angle_deg, &tlm_new.err_angle_deg, 1);
                    upd(&d[D_TAU_BODY], tlm_rec.torque_body_Nm, tlm_new.torque_body_Nm, 3);
                    upd(&d[D_NIS], &tlm_rec.nis, &tlm_new.nis, 1);
                    upd_int(&d[D_NIS_GATE], 2L * tlm_rec.nis_dof + tlm_rec.nis_rejected,
                            2L * tlm_new.nis_dof + tlm_new.nis_rejected);
                    upd_int(&d[D_MODE], tlm_rec.mode, tlm_new.mode);
                    upd_int(&d[D_FLAGS], tlm_rec.fault_flags, tlm_new.fault_flags);
                    upd_int(&d[D_COUNTERS], tlm_rec.torque_clip_count + tlm_rec.innov_reject_count,
                            tlm_new.torque_clip_count + tlm_new.innov_reject_count);
                }
            }
        } else if (strcmp(ev->channel, "ADCS_WHEEL_CMD") == 0 && have_new) {
            if (adcs_wheel_cmd_t_decode(ev->data, 0, ev->datalen, &cmd_rec) < 0) { bad_events++; }
            else {
                const int na = adcs_wheel_cmd_t_encode(buf_a, 0, (int)sizeof buf_a, &cmd_rec);
                const int nb = adcs_wheel_cmd_t_encode(buf_b, 0, (int)sizeof buf_b, &cmd_new);
                if (na != nb || memcmp(buf_a, buf_b, (size_t)na) != 0) {
                    if (first_diff < 0) { first_diff = (long)cmd_rec.step; }
                    upd(&d[D_TAU_WHEEL], cmd_rec.torque_Nm, cmd_new.torque_Nm, 4);
                }
            }
            have_new = 0;
        }
        const int need_gyro = (fsw.params.gyro != 0); /* each step also needs its ADCS_GYRO event */
        if (have_st && have_tach && st.step == tach.step &&
            (!need_gyro || (have_gyro && gyro.step == st.step))) {
            adcs_fsw_in_t in;
            adcs_fsw_out_t out;
            static const int32_t no_drops[ADCS_APP_DROP_SLOTS] = {0};
            adcs_app_sensors_to_in(&st, &tach, &in);
            if (need_gyro) { adcs_app_gyro_to_in(&gyro, &in); }
            (void)adcs_fsw_step(&fsw, &in, &out);
            /* tagged with the recorded sensors' run nonce, as the FSW node tags its answers */
            adcs_app_out_to_tlm(&out, st.step, st.utime, st.run_id, no_drops, &tlm_new);
            adcs_app_out_to_cmd(&out, st.step, st.utime, st.run_id, &cmd_new);
            have_st = have_tach = have_gyro = 0;
            have_new = 1;
            steps++;
        }
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    printf("{\"variant\": \"%s\", \"steps\": %ld, \"identical\": %s, \"first_diff_step\": ", ADCS_VARIANT_NAME,
           steps, (first_diff < 0 && bad_events == 0) ? "true" : "false");
    if (first_diff < 0) { printf("null"); } else { printf("%ld", first_diff); }
    printf(", \"undecodable_events\": %ld, \"tables_loaded\": %ld, \"tables_refused\": %ld, \"max_abs\": {",
           bad_events, tables_loaded, tables_refused);
    for (int i = 0; i < D_N; ++i) { printf("%s\"%s\": %.17g", i ? ", " : "", d[i].name, d[i].max_abs); }
    printf("}}\n");
    return (first_diff < 0 && bad_events == 0 && steps > 0) ? 0 : 1;
}
