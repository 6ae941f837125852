/**
 * @file adcs_fsw_node.c
 * @brief FSW host node: the only place where the flight core meets LCM.
 *
 * Boots with the compiled-in UYS-1 table (what a flight image boots with) and takes its parameter table from
 * the link: every ADCS_FSW_TABLE message is checked (fingerprint, layout, CRC-32), converted into an inactive
 * buffer, validated completely by the core and activated between two steps, or refused with the active table
 * kept; each is answered on ADCS_FSW_TABLE_STATUS (docs/tables.md). A scrub fault of the active table is
 * recovered by re-loading the last table accepted. Takes the sensors of step k as one ADCS_FSW_SENSORS message
 * (ICD 3, what the sim sends) or on the per-channel sensor channels (the star-tracker and tachometer messages of
 * k, and the ADCS_GYRO message of k when the active table says a gyro is installed), runs adcs_fsw_step once per
 * new step and answers in the same form: one ADCS_FSW_ANSWER (telemetry + wheel command tagged k), or
 * ADCS_FSW_TLM and ADCS_WHEEL_CMD. A repeated step k is answered from the cache (the core is not stepped twice);
 * older steps are dropped and counted. Lockstep protocol: docs/icd.md.
 *
 * The run check (docs/security.md): the node boots without a run and takes the run nonce (run_id) of the first
 * valid CMD_START; from then on it acts only on messages carrying that nonce and, for the sensors, the next step
 * (or the last one again). Another nonce (a second CMD_START of another run, a CMD_STOP, a table or a sensor
 * message of another run) and a step past the next one are refused and counted per reason (DROP_RUN_ID,
 * DROP_SEQUENCE: foreign traffic), never acted on; the counters go out in every telemetry message.
 *
 * usage: adcs_fsw_node_<variant> --url LCM_URL [--reply-url LCM_URL] [--idle-timeout-s S] [--summary FILE]
 * --reply-url: publish telemetry and commands on a second URL (the sim listens there). Each process then
 *              receives only its peer's traffic, not its own multicast echoes: about half the packets.
 * --summary:   at exit, write the node's counters as JSON (steps, repeats, run_id, drops per reason and the
 *              foreign messages per channel), which cover traffic after the last telemetry too.
 * --idle-timeout-s: exit 4 after S seconds without any message (default 30; a number > 0 and at most 1e9, the
 *              whole argument: "5x" or "nan" is a usage error).
 * exit:  0 stopped by run control or signal (SIGINT, SIGTERM), 2 usage error, 3 LCM error, 4 idle timeout
 */
#include <inttypes.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#if defined(__linux__)
#include <sys/prctl.h>
#endif

#include <lcm/lcm.h>

#include "adcs_app_codec.h"
#include "adcs_app_opt.h"
#include "adcs_app_table.h"

#define EXIT_USAGE 2
#define EXIT_LCM 3
#define EXIT_IDLE 4

static volatile sig_atomic_t g_signalled = 0;

static void on_signal(int sig)
{
    (void)sig;
    g_signalled = 1;
}

/* Channels the node listens to, for the per-channel count of foreign messages in the summary. */
enum { CH_STAR_TRACKER, CH_WHEEL_TACH, CH_GYRO, CH_RUN_CONTROL, CH_TABLE, CH_SENSORS, CH_N };
static const char *const k_channels[CH_N] = {"ADCS_STAR_TRACKER", "ADCS_WHEEL_TACH", "ADCS_GYRO",
                                             "ADCS_RUN_CONTROL", "ADCS_FSW_TABLE", "ADCS_FSW_SENSORS"};

typedef struct {
    lcm_t *lcm;     /* sensors and run control in */
    lcm_t *lcm_tx;  /* telemetry and commands out (== lcm without --reply-url) */
    adcs_fsw_state_t fsw;
    adcs_fsw_params_t inactive;  /* table load buffer (cFE's inactive buffer) */
    adcs_table_image_t good;     /* last table accepted: re-loaded after a scrub fault */
    adcs_table_id_t good_id;
    adcs_table_image_t rx;       /* table being received */
    long table_reloads;
    adcs_app_run_t run; /* the run's nonce and the step sequence (last step run) */
    int have_st, have_tach, have_gyro;
    adcs_star_tracker_t st;
    adcs_wheel_tach_t tach;
    adcs_gyro_t gyro;
    int have_cache;
    int bundled; /* the step's sensors came as one ADCS_FSW_SENSORS message: answer with one ADCS_FSW_ANSWER */
    adcs_fsw_answer_t ans; /* the answer of the last step run: telemetry and command (the cache) */
    int32_t drops[ADCS_APP_DROP_SLOTS]; /* since the node started (a run's CMD_START does not clear them) */
    long foreign[CH_N];                 /* DROP_RUN_ID + DROP_SEQUENCE per channel */
    int stop;
    int activity; /* messages seen since the last idle check */
    long steps_run;
    long repeats;
    long control_repeats; /* the run's CMD_START sent again (the sim re-sends it with each retry) */
    long runs_started;
} node_t;

static void count_drop(node_t *n, adcs_app_drop_t r, int channel)
{
    if (r >= 0 && r < ADCS_APP_DROP_SLOTS && n->drops[r] < INT32_MAX) { n->drops[r]++; }
    if (adcs_app_drop_is_foreign(r) != 0) { n->foreign[channel]++; }
}

static void publish_cache(node_t *n)
{
    if (n->bundled != 0) { /* one message per step (ICD 3): what the sim sends, and all it waits for */
        (void)adcs_fsw_answer_t_publish(n->lcm_tx, "ADCS_FSW_ANSWER", &n->ans);
        return;
    }
    /* Per-channel sensors (a PIL-era or test peer): telemetry first, then the command of the same step. */
    (void)adcs_fsw_telemetry_t_publish(n->lcm_tx, "ADCS_FSW_TLM", &n->ans.tlm);
    (void)adcs_wheel_cmd_t_publish(n->lcm_tx, "ADCS_WHEEL_CMD", &n->ans.cmd);
}

static void try_run(node_t *n)
{
    if (!n->have_st || !n->have_tach || n->st.step != n->tach.step) { return; }
    const int need_gyro = (n->fsw.params.gyro != 0);
    if (need_gyro && (!n->have_gyro || n->gyro.step != n->st.step)) { return; }
    const int64_t k = n->st.step;
    adcs_fsw_in_t in;
    adcs_fsw_out_t out;
    adcs_app_sensors_to_in(&n->st, &n->tach, &in);
    if (need_gyro) { adcs_app_gyro_to_in(&n->gyro, &in); }
    (void)adcs_fsw_step(&n->fsw, &in, &out); /* rejected inputs are in out's flags and counters */
    if ((out.fault_flags & ADCS_FAULT_TABLE_CORRUPT) != 0) {
        /* The scrub found the active table changed in memory: re-load the last accepted image (the core stays in
         * its safe mode for this step; the reload takes effect at the next). */
        adcs_table_diag_t diag;
        if (adcs_app_table_activate(&n->fsw, &n->inactive, &n->good, &n->good_id, &diag) == ADCS_OK) {
            n->table_reloads++;
        }
    }
    adcs_app_out_to_tlm(&out, k, n->st.utime, n->run.run_id, n->drops, &n->ans.tlm);
    adcs_app_out_to_cmd(&out, k, n->st.utime, n->run.run_id, &n->ans.cmd);
    n->have_cache = 1;
    adcs_app_run_answered(&n->run, k);
    n->have_st = 0;
    n->have_tach = 0;
    n->have_gyro = 0;
    n->steps_run++;
    publish_cache(n);
}

/* Run check and step bookkeeping of a sensor message: 1 = store it as pending, 0 = handled (repeat, or dropped
 * and counted: another run, no run yet, stale, out of sequence). A message taken sets the form of the answer:
 * one ADCS_FSW_ANSWER for a bundle, the two per-channel messages otherwise. */
static int accept_step(node_t *n, int64_t run_id, int64_t step, int channel)
{
    int repeat = 0;
    const adcs_app_drop_t r = adcs_app_run_check(&n->run, run_id, step, &repeat);
    if (r != ADCS_APP_DROP_NONE) {
        count_drop(n, r, channel);
        return 0;
    }
    n->bundled = (channel == CH_SENSORS) ? 1 : 0;
    if (repeat != 0) {
        n->repeats++;
        publish_cache(n); /* the sim re-published: our answer was lost */
        return 0;
    }
    return 1;
}

static void on_star_tracker(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    node_t *n = (node_t *)user;
    adcs_star_tracker_t msg;
    n->activity = 1;
    const adcs_app_drop_t r = adcs_app_decode_star_tracker(rbuf->data, rbuf->data_size, &msg);
    if (r != ADCS_APP_DROP_NONE) { count_drop(n, r, CH_STAR_TRACKER); return; }
    if (!accept_step(n, msg.run_id, msg.step, CH_STAR_TRACKER)) { return; }
    n->st = msg;
    n->have_st = 1;
    if (n->have_tach && n->tach.step < msg.step) { n->have_tach = 0; } /* older half of a lost pair */
    if (n->have_gyro && n->gyro.step < msg.step) { n->have_gyro = 0; }
    try_run(n);
}

static void on_wheel_tach(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    node_t *n = (node_t *)user;
    adcs_wheel_tach_t msg;
    n->activity = 1;
    const adcs_app_drop_t r = adcs_app_decode_wheel_tach(rbuf->data, rbuf->data_size, &msg);
    if (r != ADCS_APP_DROP_NONE) { count_drop(n, r, CH_WHEEL_TACH); return; }
    if (!accept_step(n, msg.run_id, msg.step, CH_WHEEL_TACH)) { return; }
    n->tach = msg;
    n->have_tach = 1;
    if (n->have_st && n->st.step < msg.step) { n->have_st = 0; }
    if (n->have_gyro && n->gyro.step < msg.step) { n->have_gyro = 0; }
    try_run(n);
}

static void on_gyro(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    node_t *n = (node_t *)user;
    adcs_gyro_t msg;
    n->activity = 1;
    const adcs_app_drop_t r = adcs_app_decode_gyro(rbuf->data, rbuf->data_size, &msg);
    if (r != ADCS_APP_DROP_NONE) { count_drop(n, r, CH_GYRO); return; }
    if (n->fsw.params.gyro == 0) {
        /* no gyro in the active table: not an input (its step is not checked: the sim sends it after the pair
         * that ran the step), but another run's message is still foreign traffic */
        const adcs_app_drop_t f = adcs_app_run_accepts(&n->run, msg.run_id);
        if (f != ADCS_APP_DROP_NONE) { count_drop(n, f, CH_GYRO); }
        return;
    }
    if (!accept_step(n, msg.run_id, msg.step, CH_GYRO)) { return; }
    n->gyro = msg;
    n->have_gyro = 1;
    if (n->have_st && n->st.step < msg.step) { n->have_st = 0; }
    if (n->have_tach && n->tach.step < msg.step) { n->have_tach = 0; }
    try_run(n);
}

static void on_sensors(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    node_t *n = (node_t *)user;
    static adcs_fsw_sensors_t msg; /* static: no large stack frame per message */
    n->activity = 1;
    const adcs_app_drop_t r = adcs_app_decode_sensors(rbuf->data, rbuf->data_size, &msg);
    if (r != ADCS_APP_DROP_NONE) { count_drop(n, r, CH_SENSORS); return; }
    if (!accept_step(n, msg.st.run_id, msg.st.step, CH_SENSORS)) { return; }
    /* the whole step at once: what was pending of another step is replaced */
    n->st = msg.st;
    n->tach = msg.tach;
    n->gyro = msg.gyro;
    n->have_st = 1;
    n->have_tach = 1;
    n->have_gyro = msg.has_gyro;
    try_run(n);
}

/* Boot (and the CMD_START that gives the node its run): the compiled-in UYS-1 table, the run's own table follows
 * on ADCS_FSW_TABLE. The drop counters are kept: they count since the node started. */
static int reinit(node_t *n)
{
    adcs_table_diag_t diag;
    adcs_cfg_uys1_image(&n->good);
    n->good_id.version = 0;
    n->good_id.crc = adcs_table_image_crc(&n->good);
    n->fsw.initialized = 0; /* a clean start, not a load in flight */
    const adcs_status_t s = adcs_app_table_activate(&n->fsw, &n->inactive, &n->good, &n->good_id, &diag);
    n->have_st = n->have_tach = n->have_gyro = n->have_cache = 0;
    return (s == ADCS_OK) ? 0 : -1;
}

static void on_table(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    node_t *n = (node_t *)user;
    static adcs_fsw_table_t msg;
    static adcs_fsw_table_status_t st;
    n->activity = 1;
    adcs_app_drop_t r = adcs_app_decode_table(rbuf->data, rbuf->data_size, &msg);
    if (r == ADCS_APP_DROP_NONE) { r = adcs_app_run_accepts(&n->run, msg.run_id); }
    if (r != ADCS_APP_DROP_NONE) { count_drop(n, r, CH_TABLE); return; } /* not answered: not our run's */
    adcs_table_id_t id;
    adcs_table_diag_t diag;
    int8_t code = ADCS_FSW_TABLE_STATUS_T_STATUS_ACCEPTED;
    if (adcs_app_table_from_msg(&msg, &n->rx, &id, &diag) != ADCS_OK) {
        code = ADCS_FSW_TABLE_STATUS_T_STATUS_CORRUPT;
        (void)adcs_fsw_table_refuse(&n->fsw, &diag);
    } else if (id.version == n->fsw.tbl.id.version && id.crc == n->fsw.tbl.id.crc) {
        /* already the active table (the sim re-sent it because our answer was lost): answer, do not reload */
    } else if (adcs_app_table_activate(&n->fsw, &n->inactive, &n->rx, &id, &diag) == ADCS_OK) {
        n->good = n->rx;
        n->good_id = id;
    } else {
        code = ADCS_FSW_TABLE_STATUS_T_STATUS_REJECTED;
    }
    adcs_app_table_status(&msg, code, (code == ADCS_FSW_TABLE_STATUS_T_STATUS_ACCEPTED) ? NULL : &diag, &n->fsw, &st);
    (void)adcs_fsw_table_status_t_publish(n->lcm_tx, "ADCS_FSW_TABLE_STATUS", &st);
}

static void on_run_control(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    node_t *n = (node_t *)user;
    adcs_run_control_t msg;
    n->activity = 1;
    adcs_app_drop_t r = adcs_app_decode_run_control(rbuf->data, rbuf->data_size, &msg);
    if (r != ADCS_APP_DROP_NONE) { count_drop(n, r, CH_RUN_CONTROL); return; }
    switch (adcs_app_run_control(&n->run, &msg, &r)) {
    case ADCS_APP_CTL_START:
        (void)reinit(n);
        adcs_app_run_begin(&n->run, msg.run_id, msg.step);
        n->runs_started++;
        break;
    case ADCS_APP_CTL_REPEAT:
        n->control_repeats++;
        break;
    case ADCS_APP_CTL_STOP:
        n->stop = 1;
        break;
    default:
        count_drop(n, r, CH_RUN_CONTROL); /* another run's CMD_START / CMD_STOP is never acted on */
        break;
    }
}

static void write_summary(const node_t *n, const char *path)
{
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        fprintf(stderr, "adcs_fsw_node: cannot write %s\n", path);
        return;
    }
    long foreign = 0;
    for (int i = 0; i < CH_N; ++i) { foreign += n->foreign[i]; }
    fprintf(f, "{\n  \"variant\": \"%s\",\n  \"run_id\": %" PRId64 ",\n  \"runs_started\": %ld,\n", ADCS_VARIANT_NAME,
            n->run.run_id, n->runs_started);
    fprintf(f, "  \"steps_run\": %ld,\n  \"repeats\": %ld,\n  \"control_repeats\": %ld,\n", n->steps_run, n->repeats,
            n->control_repeats);
    fprintf(f, "  \"table_version\": %d,\n  \"table_crc32\": %d,\n  \"table_reloads\": %ld,\n",
            (int)n->fsw.tbl.id.version, (int)adcs_app_u32_bits(n->fsw.tbl.id.crc), n->table_reloads);
    fprintf(f, "  \"link_drops\": [");
    for (int i = 0; i < ADCS_APP_DROP_SLOTS; ++i) { fprintf(f, "%s%d", i ? ", " : "", (int)n->drops[i]); }
    fprintf(f, "],\n  \"foreign_messages\": %ld,\n  \"foreign_by_channel\": {", foreign);
    for (int i = 0; i < CH_N; ++i) { fprintf(f, "%s\"%s\": %ld", i ? ", " : "", k_channels[i], n->foreign[i]); }
    fprintf(f, "}\n}\n");
    if (fclose(f) != 0) { fprintf(stderr, "adcs_fsw_node: cannot write %s\n", path); }
}

static void usage(const char *argv0)
{
    fprintf(stderr, "usage: %s --url LCM_URL [--reply-url LCM_URL] [--idle-timeout-s S] [--summary FILE]\n", argv0);
}

/* Command-line options. */
typedef struct {
    const char *url;
    const char *reply_url;
    const char *summary;
    double idle_timeout_s; /* [s] exit after this long without traffic */
} node_opts_t;

/* 1 when argv holds a valid option set (then in *o), else 0 (usage printed). */
static int parse_options(int argc, char **argv, node_opts_t *o)
{
    o->url = NULL;
    o->reply_url = NULL;
    o->summary = NULL;
    o->idle_timeout_s = 30.0;
    for (int i = 1; i < argc; ++i) {
        const int has_value = (i + 1) < argc;
        if ((strcmp(argv[i], "--url") == 0) && has_value) {
            o->url = argv[++i];
        } else if ((strcmp(argv[i], "--reply-url") == 0) && has_value) {
            o->reply_url = argv[++i];
        } else if ((strcmp(argv[i], "--idle-timeout-s") == 0) && has_value) {
            /* > 0: from the smallest positive double ("5x", "", "nan", "inf" refused: adcs_app_parse_real) */
            if (adcs_app_parse_real(argv[++i], nextafter(0.0, 1.0), 1.0e9, &o->idle_timeout_s) != 0) {
                fprintf(stderr, "adcs_fsw_node: --idle-timeout-s needs a number of seconds > 0, got '%s'\n", argv[i]);
                usage(argv[0]);
                return 0;
            }
        } else if ((strcmp(argv[i], "--summary") == 0) && has_value) {
            o->summary = argv[++i];
        } else {
            usage(argv[0]);
            return 0;
        }
    }
    if (o->url == NULL) {
        usage(argv[0]);
        return 0;
    }
    return 1;
}

/* Open the receive URL (and the reply URL when given) and subscribe; 0 on success, else EXIT_LCM (told why). */
static int open_link(node_t *n, const node_opts_t *o)
{
    n->lcm = lcm_create(o->url);
    if (n->lcm == NULL) {
        fprintf(stderr, "adcs_fsw_node: cannot open LCM URL %s\n", o->url);
        return EXIT_LCM;
    }
    n->lcm_tx = (o->reply_url != NULL) ? lcm_create(o->reply_url) : n->lcm;
    if (n->lcm_tx == NULL) {
        fprintf(stderr, "adcs_fsw_node: cannot open LCM URL %s\n", o->reply_url);
        lcm_destroy(n->lcm);
        return EXIT_LCM;
    }
    (void)lcm_subscribe(n->lcm, "ADCS_FSW_SENSORS", on_sensors, n);
    (void)lcm_subscribe(n->lcm, "ADCS_STAR_TRACKER", on_star_tracker, n);
    (void)lcm_subscribe(n->lcm, "ADCS_WHEEL_TACH", on_wheel_tach, n);
    (void)lcm_subscribe(n->lcm, "ADCS_GYRO", on_gyro, n);
    (void)lcm_subscribe(n->lcm, "ADCS_RUN_CONTROL", on_run_control, n);
    (void)lcm_subscribe(n->lcm, "ADCS_FSW_TABLE", on_table, n);
    return 0;
}

/* Handle traffic until the run's CMD_STOP, a signal, an LCM error (EXIT_LCM) or idle_timeout_s without any
 * message (EXIT_IDLE); 0 on a stop. */
static int serve(node_t *n, double idle_timeout_s)
{
    double idle_s = 0.0;
    while ((n->stop == 0) && (g_signalled == 0)) {
        const int r = lcm_handle_timeout(n->lcm, 100);
        if (r < 0) {
            if (g_signalled != 0) { return 0; } /* the wait was interrupted by SIGINT / SIGTERM: a stop, not an error */
            fprintf(stderr, "adcs_fsw_node: LCM error\n");
            return EXIT_LCM;
        }
        if (r > 0) {
            idle_s = 0.0;
            continue;
        }
        idle_s = (n->activity != 0) ? 0.0 : (idle_s + 0.1);
        n->activity = 0;
        if (idle_s >= idle_timeout_s) {
            fprintf(stderr, "adcs_fsw_node: no traffic for %.1f s, exiting\n", idle_timeout_s);
            return EXIT_IDLE;
        }
    }
    return 0;
}

/* The run's totals on stderr, and the foreign traffic refused, if any. */
static void print_totals(const node_t *n)
{
    fprintf(stderr, "adcs_fsw_node[%s]: %ld steps run, %ld repeats answered, table v%d crc 0x%08x (%d loaded, %d refused, "
            "%ld scrub reloads), drops:", ADCS_VARIANT_NAME, n->steps_run, n->repeats, (int)n->fsw.tbl.id.version,
            (unsigned)n->fsw.tbl.id.crc, (int)n->fsw.tbl.load_count, (int)n->fsw.tbl.reject_count, n->table_reloads);
    for (int i = 0; i < ADCS_APP_DROP_SLOTS; ++i) { fprintf(stderr, " %d", (int)n->drops[i]); }
    fprintf(stderr, "\n");
    if ((n->drops[ADCS_APP_DROP_RUN_ID] != 0) || (n->drops[ADCS_APP_DROP_SEQUENCE] != 0)) {
        fprintf(stderr, "adcs_fsw_node: FOREIGN TRAFFIC refused: %d messages of another run, %d out of sequence\n",
                (int)n->drops[ADCS_APP_DROP_RUN_ID], (int)n->drops[ADCS_APP_DROP_SEQUENCE]);
    }
}

int main(int argc, char **argv)
{
    static node_t n; /* static: the node state is large; one per process */
#if defined(__linux__)
    (void)prctl(PR_SET_PDEATHSIG, SIGKILL); /* die with the launcher: no node outlives a killed harness */
#endif
    node_opts_t o;
    if (parse_options(argc, argv, &o) == 0) { return EXIT_USAGE; }
    adcs_app_run_reset(&n.run);
    if (reinit(&n) != 0) {
        fprintf(stderr, "adcs_fsw_node: the compiled-in table does not validate\n");
        return EXIT_USAGE;
    }
    const int lrc = open_link(&n, &o);
    if (lrc != 0) { return lrc; }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    const int rc = serve(&n, o.idle_timeout_s);
    print_totals(&n);
    if (o.summary != NULL) { write_summary(&n, o.summary); }
    if (n.lcm_tx != n.lcm) { lcm_destroy(n.lcm_tx); }
    lcm_destroy(n.lcm);
    return rc;
}
