/**
 * @file adcs_replay.c
 * @brief Replay a recorded run: feed its sensor channels into the flight core (in-process, through the same
 *        codec as the FSW node; the reader of adcs_app_replay.h) and diff every output against the recorded
 *        telemetry and command.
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

#include "adcs_app_replay.h"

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

typedef struct {
    diff_t d[D_N];
    long first_diff;
} replay_diff_t;

static void on_tlm(void *ctx, const adcs_fsw_state_t *fsw, const adcs_fsw_telemetry_t *tlm_rec,
                   adcs_fsw_telemetry_t *tlm_new)
{
    static uint8_t buf_a[4096], buf_b[4096];
    replay_diff_t *r = (replay_diff_t *)ctx;
    diff_t *d = r->d;
    (void)fsw;
    memcpy(tlm_new->link_drop_count, tlm_rec->link_drop_count, sizeof tlm_new->link_drop_count);
    const int na = adcs_fsw_telemetry_t_encode(buf_a, 0, (int)sizeof buf_a, tlm_rec);
    const int nb = adcs_fsw_telemetry_t_encode(buf_b, 0, (int)sizeof buf_b, tlm_new);
    if (na != nb || memcmp(buf_a, buf_b, (size_t)na) != 0) {
        if (r->first_diff < 0) { r->first_diff = (long)tlm_rec->step; }
        upd(&d[D_Q_EST], tlm_rec->q_BN_est, tlm_new->q_BN_est, 4);
        upd(&d[D_W_EST], tlm_rec->w_BN_B_est, tlm_new->w_BN_B_est, 3);
        upd(&d[D_P], tlm_rec->P_diag, tlm_new->P_diag, 9);
        upd(&d[D_Q_ERR], tlm_rec->q_err, tlm_new->q_err, 4);
        upd(&d[D_ERR_ANG], &tlm_rec->err_angle_deg, &tlm_new->err_angle_deg, 1);
        upd(&d[D_TAU_BODY], tlm_rec->torque_body_Nm, tlm_new->torque_body_Nm, 3);
        upd(&d[D_NIS], &tlm_rec->nis, &tlm_new->nis, 1);
        upd_int(&d[D_NIS_GATE], 2L * tlm_rec->nis_dof + tlm_rec->nis_rejected,
                2L * tlm_new->nis_dof + tlm_new->nis_rejected);
        upd_int(&d[D_MODE], tlm_rec->mode, tlm_new->mode);
        upd_int(&d[D_FLAGS], tlm_rec->fault_flags, tlm_new->fault_flags);
        upd_int(&d[D_COUNTERS], tlm_rec->torque_clip_count + tlm_rec->innov_reject_count,
                tlm_new->torque_clip_count + tlm_new->innov_reject_count);
    }
}

static void on_cmd(void *ctx, const adcs_wheel_cmd_t *cmd_rec, const adcs_wheel_cmd_t *cmd_new)
{
    static uint8_t buf_a[4096], buf_b[4096];
    replay_diff_t *r = (replay_diff_t *)ctx;
    const int na = adcs_wheel_cmd_t_encode(buf_a, 0, (int)sizeof buf_a, cmd_rec);
    const int nb = adcs_wheel_cmd_t_encode(buf_b, 0, (int)sizeof buf_b, cmd_new);
    if (na != nb || memcmp(buf_a, buf_b, (size_t)na) != 0) {
        if (r->first_diff < 0) { r->first_diff = (long)cmd_rec->step; }
        upd(&r->d[D_TAU_WHEEL], cmd_rec->torque_Nm, cmd_new->torque_Nm, 4);
    }
}

int main(int argc, char **argv)
{
    static adcs_fsw_state_t fsw;
    if (argc != 2) {
        fprintf(stderr, "usage: %s LOG\n", argv[0]);
        return 2;
    }
    replay_diff_t r = {{{"q_BN_est", 0}, {"w_BN_B_est", 0}, {"P_diag", 0}, {"q_err", 0}, {"err_angle_deg", 0},
                        {"torque_body_Nm", 0}, {"torque_wheel_Nm", 0}, {"nis", 0}, {"nis_dof_rejected", 0},
                        {"mode", 0}, {"fault_flags", 0}, {"counters", 0}},
                       -1};
    const adcs_app_replay_hooks_t hooks = {NULL, on_tlm, on_cmd, &r};
    adcs_app_replay_stats_t st;
    if (adcs_app_replay_log(argv[1], "adcs_replay", &fsw, &hooks, &st) != 0) { return 2; }
    const long first_diff = r.first_diff;
    const long steps = st.steps, bad_events = st.bad_events;
    printf("{\"variant\": \"%s\", \"steps\": %ld, \"identical\": %s, \"first_diff_step\": ", ADCS_VARIANT_NAME,
           steps, (first_diff < 0 && bad_events == 0) ? "true" : "false");
    if (first_diff < 0) { printf("null"); } else { printf("%ld", first_diff); }
    printf(", \"undecodable_events\": %ld, \"tables_loaded\": %ld, \"tables_refused\": %ld, \"max_abs\": {",
           bad_events, st.tables_loaded, st.tables_refused);
    for (int i = 0; i < D_N; ++i) { printf("%s\"%s\": %.17g", i ? ", " : "", r.d[i].name, r.d[i].max_abs); }
    printf("}}\n");
    return (first_diff < 0 && bad_events == 0 && steps > 0) ? 0 : 1;
}
