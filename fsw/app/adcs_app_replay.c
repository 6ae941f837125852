/**
 * @file adcs_app_replay.c
 * @brief Reading a recorded run back into the in-process core (adcs_app_replay.h).
 */
#include "adcs_app_replay.h"

#include <stdio.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "adcs_app_table.h"

int adcs_app_replay_log(const char *path, const char *who, adcs_fsw_state_t *fsw, const adcs_app_replay_hooks_t *h,
                        adcs_app_replay_stats_t *stats)
{
    static adcs_fsw_params_t inactive;
    static adcs_table_image_t img;
    static adcs_fsw_table_t tmsg;
    static adcs_fsw_telemetry_t tlm_rec, tlm_new;
    static adcs_wheel_cmd_t cmd_rec, cmd_new;
    adcs_table_id_t id;
    adcs_table_diag_t diag;
    memset(stats, 0, sizeof *stats);
    adcs_cfg_uys1_image(&img);
    id.version = 0;
    id.crc = adcs_table_image_crc(&img);
    if (adcs_app_table_activate(fsw, &inactive, &img, &id, &diag) != ADCS_OK) {
        fprintf(stderr, "%s: the compiled-in table does not validate\n", who);
        return 2;
    }
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    if (log == NULL) {
        fprintf(stderr, "%s: cannot read %s\n", who, path);
        return 2;
    }
    adcs_star_tracker_t st;
    adcs_wheel_tach_t tach;
    adcs_gyro_t gyro;
    adcs_fsw_in_t in;
    adcs_fsw_out_t out;
    int have_st = 0, have_tach = 0, have_gyro = 0, have_new = 0;
    lcm_eventlog_event_t *ev;
    while ((ev = lcm_eventlog_read_next_event(log)) != NULL) {
        const size_t n = (size_t)ev->datalen;
        if (strcmp(ev->channel, "ADCS_FSW_TABLE") == 0) {
            if (adcs_app_decode_table(ev->data, n, &tmsg) != ADCS_APP_DROP_NONE ||
                adcs_app_table_from_msg(&tmsg, &img, &id, &diag) != ADCS_OK) {
                stats->bad_events++;
            } else if (adcs_app_table_activate(fsw, &inactive, &img, &id, &diag) == ADCS_OK) {
                stats->tables_loaded++;
            } else {
                stats->tables_refused++;
            }
        } else if (strcmp(ev->channel, "ADCS_STAR_TRACKER") == 0) {
            have_st = adcs_app_decode_star_tracker(ev->data, n, &st) == ADCS_APP_DROP_NONE;
        } else if (strcmp(ev->channel, "ADCS_WHEEL_TACH") == 0) {
            have_tach = adcs_app_decode_wheel_tach(ev->data, n, &tach) == ADCS_APP_DROP_NONE;
        } else if (strcmp(ev->channel, "ADCS_GYRO") == 0) {
            have_gyro = adcs_app_decode_gyro(ev->data, n, &gyro) == ADCS_APP_DROP_NONE;
        } else if (strcmp(ev->channel, "ADCS_FSW_TLM") == 0 && have_new) {
            if (adcs_fsw_telemetry_t_decode(ev->data, 0, ev->datalen, &tlm_rec) < 0) {
                stats->bad_events++;
            } else if (h->tlm != NULL) {
                h->tlm(h->ctx, fsw, &tlm_rec, &tlm_new);
            }
        } else if (strcmp(ev->channel, "ADCS_WHEEL_CMD") == 0 && have_new) {
            if (adcs_wheel_cmd_t_decode(ev->data, 0, ev->datalen, &cmd_rec) < 0) {
                stats->bad_events++;
            } else if (h->cmd != NULL) {
                h->cmd(h->ctx, &cmd_rec, &cmd_new);
            }
            have_new = 0;
        }
        const int need_gyro = (fsw->params.gyro != 0); /* each step also needs its ADCS_GYRO event */
        if (have_st && have_tach && st.step == tach.step &&
            (!need_gyro || (have_gyro && gyro.step == st.step))) {
            static const int32_t no_drops[ADCS_APP_DROP_SLOTS] = {0};
            adcs_app_sensors_to_in(&st, &tach, &in);
            if (need_gyro) { adcs_app_gyro_to_in(&gyro, &in); }
            (void)adcs_fsw_step(fsw, &in, &out);
            /* tagged with the recorded sensors' run nonce, as the FSW node tags its answers */
            adcs_app_out_to_tlm(&out, st.step, st.utime, st.run_id, no_drops, &tlm_new);
            adcs_app_out_to_cmd(&out, st.step, st.utime, st.run_id, &cmd_new);
            if (h->step != NULL) { h->step(h->ctx, fsw, &in, &out); }
            have_st = have_tach = have_gyro = 0;
            have_new = 1;
            stats->steps++;
        }
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    return 0;
}
