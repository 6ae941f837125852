/**
 * @file adcs_pil_bridge.c
 * @brief PIL bridge: takes the FSW node's place on LCM and runs the flight core on an emulated Cortex-M4F or M3.
 *
 * Starts QEMU (mps2-an386 for --target cortex-m4f, mps2-an385 for cortex-m3; -icount for deterministic instruction counts) with the PIL image, its
 * semihosting stdin/stdout piped to this process, and moves frames (fsw/target/adcs_frame.h) between the
 * emulator and LCM. The lockstep bookkeeping is the host node's (fsw/app/adcs_fsw_node.c): one STEP frame
 * per new step k once both sensor messages of k are in, a repeated step is answered from the cache, older
 * steps and malformed messages are counted and dropped. The telemetry and command bytes the target returns
 * are published as they are. The parameter table is the target's business, as it is the host node's: the
 * bridge forwards every ADCS_FSW_TABLE message, cut into TABLE frames, and publishes the target's
 * fsw_table_status_t answer on ADCS_FSW_TABLE_STATUS; run control CMD_START becomes a RESET frame (the target
 * restarts on its compiled-in table; the run's table follows). When the emulator exits or stops answering, the bridge says so (status and log
 * file), keeps its statistics and its log, stays on LCM without answering until the run ends (run control
 * STOP or idle timeout) and then exits with EXIT_EMULATOR.
 * Transport (docs/pil.md): the frames travel on QEMU's semihosting stdin/stdout (pipes, the default), on a
 * serial device (--port PATH: a pty or /dev/ttyUSB*, raw, --baud) or on the UART of a QEMU started with
 * -serial pty (--port qemu, with the UART image). Whatever the channel, the link is checked: a request
 * without a valid answer within its timeout, or answered by a damaged frame, is sent again with the same seq
 * (at most --link-retries times; the target answers a request it already executed from its cache); an answer
 * seen twice is dropped, an answer to an older request is dropped; all of it is counted per kind
 * (pil_stats.json "link"). When the retries are exhausted the link is lost: one ERROR line, exit 6.
 * The run check is the host node's too (docs/security.md): the first valid CMD_START gives the bridge its run
 * nonce; a message of another run, or a step past the next, is refused and counted (DROP_RUN_ID, DROP_SEQUENCE),
 * never forwarded to the target. The target tags its telemetry and command with the nonce of the sensors.
 *
 * usage: adcs_pil_bridge --url LCM_URL [--reply-url LCM_URL] --image ELF [--idle-timeout-s S]
 *        [--qemu PROGRAM] [--icount-shift N] [--emulator-log FILE] [--stats FILE] [--reply-timeout-s S]
 *        [--target cortex-m4f|cortex-m3] (default cortex-m4f: QEMU machine and cpu of the image)
 *        [--summary FILE]   (the FSW node's summary JSON: run_id, steps, drops per reason, foreign messages)
 *        [--port PATH|qemu] [--baud N] [--link-timeout-ms MS] [--link-retries N]
 * exit:  0 stopped by run control or signal, 2 usage error, 3 LCM error, 4 idle timeout,
 *        5 emulator exited or stopped answering during the run, 6 link lost (retries exhausted)
 */
#define _DEFAULT_SOURCE /* cfmakeraw, CRTSCTS */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#if defined(__linux__)
#include <sys/prctl.h>
#endif
#include <inttypes.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "adcs_app_codec.h"
#include "adcs_app_opt.h"
#include "adcs_app_table.h"
#include "adcs_frame.h"

#define EXIT_USAGE 2
#define EXIT_LCM 3
#define EXIT_IDLE 4
#define EXIT_EMULATOR 5
#define EXIT_LINK 6
#define REPLY_TIMEOUT_MAX_S 3600.0 /* [s] bound of --reply-timeout-s: the poll() timeout is an int of ms */

static volatile sig_atomic_t g_signalled = 0;
static void on_signal(int sig)
{
    (void)sig;
    g_signalled = 1;
}

typedef struct {
    const char *qemu, *image, *emu_log, *stats, *summary;
    const char *target, *machine, *cpu; /* --target and its QEMU -M and -cpu */
    int icount_shift;
    double reply_timeout_s;
    const char *port;      /* NULL: semihosting pipes; "qemu": QEMU's UART on a pty; else a serial device */
    int baud;              /* [bit/s] of a serial device */
    double link_timeout_s; /* [s] wait for an answer before the request is sent again (plus the wire time) */
    int link_retries;      /* retransmissions of one request before the link is declared lost */
} opts_t;

/* Link integrity counters (pil_stats.json "link"). */
typedef struct {
    long retransmits;  /* requests sent again (same seq) */
    long timeouts;     /* no valid answer within the timeout */
    long bad_crc;      /* frames from the target with a bad CRC */
    long oversize;     /* frames from the target with a length above the maximum (a damaged header) */
    long peer_bad_crc; /* ERROR frames of the target: a request arrived damaged */
    long duplicates;   /* the answer to the last request seen again: dropped */
    long stale;        /* an answer to an older request (or to none): dropped */
} link_stats_t;

typedef struct {
    opts_t o;
    lcm_t *lcm;    /* sensors and run control in */
    lcm_t *lcm_tx; /* telemetry and commands out (== lcm without --reply-url) */
    pid_t pid;
    int to_emu, from_emu; /* pipe ends, or the serial device twice */
    int serial;           /* frames on a serial device (pty, tty) */
    char port_path[256];  /* the device opened */
    link_stats_t link;
    uint32_t last_done;   /* seq of the last request answered */
    int link_lost;
    int emu_alive;
    int emu_status;       /* waitpid status once exited */
    char emu_error[256];  /* first error about the emulator, "" while healthy */
    adcs_frame_rx_t rx;
    uint32_t seq;
    /* lockstep and run check, as the host node */
    adcs_app_run_t run;
    int have_st, have_tach, have_cache;
    uint8_t st[512], tach[512];
    size_t n_st, n_tach;
    int64_t st_step, tach_step;
    uint8_t tlm[1024], cmd[512];
    size_t n_tlm, n_cmd;
    int32_t drops[ADCS_APP_DROP_SLOTS]; /* since the bridge started */
    long foreign;                       /* DROP_RUN_ID + DROP_SEQUENCE */
    int stop, activity;
    long steps_run, repeats, unanswered, error_frames, control_repeats, runs_started;
    /* measurements */
    uint32_t *instr;
    size_t n_instr, cap_instr;
    uint32_t stack_worst; /* [B] largest stack of one adcs_fsw_step call (painted on the target) */
    uint32_t tstats[16];
    int have_tstats;
    double t_start, wall_in_target;
} bridge_t;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void emu_failed(bridge_t *b, const char *what)
{
    if (b->emu_error[0] == '\0') {
        snprintf(b->emu_error, sizeof b->emu_error, "%.200s at step %lld", what, (long long)b->run.last_step + 1);
        if (b->pid > 0) {
            fprintf(stderr, "pil_bridge: ERROR: %s; emulator log kept in %s; no further steps will be answered\n",
                    b->emu_error, b->o.emu_log);
        } else {
            fprintf(stderr, "pil_bridge: ERROR: %s; no further steps will be answered\n", b->emu_error);
        }
    }
}

/* Reap the emulator if it has exited; describe its status. */
static void reap(bridge_t *b, int block)
{
    if (b->pid <= 0 || !b->emu_alive) { return; }
    int st = 0;
    const pid_t r = waitpid(b->pid, &st, block ? 0 : WNOHANG);
    if (r != b->pid) { return; }
    b->emu_alive = 0;
    b->emu_status = st;
    char what[160];
    if (WIFEXITED(st)) {
        const int c = WEXITSTATUS(st);
        const char *m = c == 0 ? "clean exit" : c == 10 ? "target channel error" : c == 11 ? "target fault"
                      : c == 12 ? "unexpected interrupt" : c == 13 ? "heap used after init" : "emulator error";
        snprintf(what, sizeof what, "emulator exited with status %d (%s)", c, m);
    } else if (WIFSIGNALED(st)) {
        snprintf(what, sizeof what, "emulator killed by signal %d", WTERMSIG(st));
    } else {
        snprintf(what, sizeof what, "emulator stopped (status 0x%x)", st);
    }
    if (!b->stop && !g_signalled) { emu_failed(b, what); }
    else { fprintf(stderr, "pil_bridge: %s\n", what); }
}

/* Raw 8N1 at the given rate, no flow control, no echo, no line discipline. */
static int open_serial(bridge_t *b, const char *path)
{
    static const struct { int baud; speed_t sp; } rates[] = {
        {9600, B9600}, {19200, B19200}, {38400, B38400}, {57600, B57600}, {115200, B115200}, {230400, B230400},
        {460800, B460800}, {921600, B921600}, {1000000, B1000000}, {2000000, B2000000}, {3000000, B3000000}};
    speed_t sp = 0;
    for (size_t i = 0; i < sizeof rates / sizeof rates[0]; ++i) {
        if (rates[i].baud == b->o.baud) { sp = rates[i].sp; }
    }
    const int fd = open(path, O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) { fprintf(stderr, "pil_bridge: cannot open serial port %s: %s\n", path, strerror(errno)); return -1; }
    struct termios t;
    if (tcgetattr(fd, &t) != 0) {
        fprintf(stderr, "pil_bridge: %s is not a serial device: %s\n", path, strerror(errno));
        close(fd);
        return -1;
    }
    cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cflag &= ~(tcflag_t)CRTSCTS;
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    if (cfsetispeed(&t, sp) != 0 || cfsetospeed(&t, sp) != 0 || tcsetattr(fd, TCSANOW, &t) != 0) {
        fprintf(stderr, "pil_bridge: cannot set %s raw at %d bit/s: %s\n", path, b->o.baud, strerror(errno));
        close(fd);
        return -1;
    }
    (void)tcflush(fd, TCIOFLUSH);
    snprintf(b->port_path, sizeof b->port_path, "%s", path);
    b->to_emu = b->from_emu = fd;
    b->serial = 1;
    return 0;
}

/* The pty QEMU created for -serial pty, from its "char device redirected to /dev/pts/N" line (stdout, in the log). */
static int qemu_pty(bridge_t *b, char *path, size_t cap)
{
    static const char key[] = "char device redirected to ";
    for (int i = 0; i < 500; ++i) { /* 10 s */
        FILE *fp = fopen(b->o.emu_log, "r");
        char line[512];
        while (fp != NULL && fgets(line, sizeof line, fp) != NULL) {
            const char *at = strstr(line, key);
            if (at != NULL && sscanf(at + sizeof key - 1U, "%255s", path) == 1 && cap > 255U) {
                fclose(fp);
                return 0;
            }
        }
        if (fp != NULL) { fclose(fp); }
        int st = 0;
        if (waitpid(b->pid, &st, WNOHANG) == b->pid) { b->emu_alive = 0; b->emu_status = st; break; }
        const struct timespec ts = {0, 20000000L};
        nanosleep(&ts, NULL);
    }
    fprintf(stderr, "pil_bridge: QEMU did not report its serial pty (log %s)\n", b->o.emu_log);
    return -1;
}

static int launch(bridge_t *b)
{
    const int qemu_serial = (b->o.port != NULL);
    int in_p[2], out_p[2];
    if (pipe(in_p) != 0 || pipe(out_p) != 0) { perror("pil_bridge: pipe"); return -1; }
    const int log_fd = open(b->o.emu_log, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (log_fd < 0) { fprintf(stderr, "pil_bridge: cannot write %s: %s\n", b->o.emu_log, strerror(errno)); return -1; }
    char icount[64];
    snprintf(icount, sizeof icount, "shift=%d,align=off,sleep=off", b->o.icount_shift);
    char *const argv[] = {(char *)b->o.qemu, "-M", (char *)b->o.machine, "-cpu", (char *)b->o.cpu, "-nodefaults",
                          "-display", "none", "-monitor", "none", "-serial", qemu_serial ? "pty" : "none", "-net", "none",
                          "-semihosting-config", "enable=on,target=native", "-icount", icount,
                          "-kernel", (char *)b->o.image, NULL};
    const pid_t pid = fork();
    if (pid < 0) { perror("pil_bridge: fork"); return -1; }
    if (pid == 0) {
#if defined(__linux__)
        (void)prctl(PR_SET_PDEATHSIG, SIGKILL); /* QEMU goes with the bridge */
#endif
        dup2(in_p[0], 0);
        dup2(qemu_serial ? log_fd : out_p[1], 1); /* QEMU names its pty on stdout */
        dup2(log_fd, 2);
        close(in_p[0]); close(in_p[1]); close(out_p[0]); close(out_p[1]); close(log_fd);
        execvp(argv[0], argv);
        fprintf(stderr, "pil_bridge: cannot run %s: %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    close(in_p[0]);
    close(out_p[1]);
    close(log_fd);
    b->pid = pid;
    b->to_emu = in_p[1];
    b->from_emu = out_p[0];
    b->emu_alive = 1;
    fprintf(stderr, "pil_bridge: emulator pid %d: %s -M %s -cpu %s -icount %s -kernel %s%s\n", (int)pid, b->o.qemu,
            b->o.machine, b->o.cpu, icount, b->o.image, qemu_serial ? " -serial pty" : "");
    if (qemu_serial) { /* the frames go over the UART: the pipes only keep QEMU's stdin/stdout quiet */
        char path[256];
        if (qemu_pty(b, path, sizeof path) != 0) { return -1; }
        const int in_fd = b->to_emu, out_fd = b->from_emu;
        if (open_serial(b, path) != 0) { return -1; }
        close(in_fd);
        close(out_fd);
    }
    return 0;
}

/* A board may hold part of a frame from an earlier run: bytes that are no sync pattern complete it (its
 * CRC fails and the board resynchronises); whatever it answers is discarded before the first request. */
static void flush_board(bridge_t *b)
{
    static const uint8_t zeros[ADCS_FRAME_MAX];
    (void)write(b->to_emu, zeros, sizeof zeros);
    const double wire_s = 10.0 * (double)sizeof zeros / (double)b->o.baud;
    const struct timespec ts = {0, (long)(1e9 * (wire_s < 0.8 ? wire_s + 0.1 : 0.9))};
    nanosleep(&ts, NULL);
    (void)tcflush(b->from_emu, TCIFLUSH);
}

static int write_all(int fd, const uint8_t *p, size_t n)
{
    while (n > 0U) {
        const ssize_t w = write(fd, p, n);
        if (w < 0 && errno == EINTR) { continue; }
        if (w <= 0) { return -1; }
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

static const char *frame_name(uint8_t type)
{
    return type == ADCS_FRAME_T_STEP ? "STEP" : type == ADCS_FRAME_T_TABLE ? "TABLE" : type == ADCS_FRAME_T_RESET
         ? "RESET" : type == ADCS_FRAME_T_STATS ? "STATS" : "request";
}

/* The channel closed (QEMU gone, device unplugged). */
static void channel_closed(bridge_t *b, const char *what)
{
    if (b->pid > 0) {
        reap(b, 1);
        emu_failed(b, what);
    } else {
        char m[320];
        snprintf(m, sizeof m, "serial port %s closed", b->port_path);
        emu_failed(b, m);
    }
}

static int send_frame(bridge_t *b, const uint8_t *frame, size_t len)
{
    if (write_all(b->to_emu, frame, len) == 0) { return 0; }
    channel_closed(b, "emulator input closed");
    return -1;
}

/* Wait for bytes until the deadline: 1 bytes received, 0 timeout, -1 the channel closed or a signal. */
static int receive(bridge_t *b, double deadline)
{
    for (;;) {
        const double left = deadline - now_s(); /* <= REPLY_TIMEOUT_MAX_S + wire time: the int holds it */
        if (!(left > 0.0)) { return 0; }
        struct pollfd pfd = {b->from_emu, POLLIN, 0};
        const int pr = poll(&pfd, 1, (int)(left * 1000.0) + 1);
        if (pr < 0 && errno == EINTR) {
            if (g_signalled) { return -1; }
            continue;
        }
        if (pr == 0) { continue; }
        size_t space = 0U;
        uint8_t *tail = adcs_frame_rx_tail(&b->rx, &space);
        const ssize_t r = read(b->from_emu, tail, space);
        if (r < 0 && (errno == EINTR || errno == EAGAIN)) { continue; }
        if (r <= 0) { /* pipe EOF, or EIO on a pty whose other side is gone */
            channel_closed(b, "emulator output closed");
            return -1;
        }
        adcs_frame_rx_commit(&b->rx, (size_t)r);
        return 1;
    }
}

/* [s] wait for an answer to a request of len bytes: the link timeout plus both frames on the wire. */
static double attempt_timeout(const bridge_t *b, size_t len)
{
    const double wire = b->serial ? 10.0 * (double)(len + ADCS_FRAME_MAX) / (double)b->o.baud : 0.0;
    return b->o.link_timeout_s + wire;
}

/*
 * Send one request and wait for the frame answering it (same seq). A timeout, a damaged frame from the target
 * or an ERROR frame saying our request arrived damaged sends the request again, same seq, at most
 * link_retries times; a repeated answer to the last request and answers to older ones are dropped. All counted.
 * first_timeout_s: the wait of the first attempt (the boot of the emulator for the first request).
 * 0: *f is the reply; -1: the emulator is gone or the link is lost.
 */
static int transact_wait(bridge_t *b, uint8_t type, const uint8_t *payload, size_t n, adcs_frame_t *f,
                         double first_timeout_s)
{
    static uint8_t frame[ADCS_FRAME_MAX];
    if (b->emu_error[0] != '\0') { return -1; }
    const uint32_t seq = ++b->seq;
    const size_t len = adcs_frame_encode(type, seq, payload, n, frame, sizeof frame);
    if (len == 0U) { fprintf(stderr, "pil_bridge: request of %zu bytes does not fit a frame\n", n); return -1; }
    const double t0 = now_s();
    if (send_frame(b, frame, len) != 0) { return -1; }
    double deadline = t0 + first_timeout_s;
    int attempts = 0;
    for (;;) {
        const adcs_frame_status_t s = adcs_frame_rx_poll(&b->rx, f);
        int again = 0;
        if (s == ADCS_FRAME_OK) {
            if (f->type == ADCS_FRAME_T_ERROR && f->seq == 0U && f->len >= 1U &&
                (f->payload[0] == ADCS_FRAME_E_CRC || f->payload[0] == ADCS_FRAME_E_OVERSIZE)) {
                b->link.peer_bad_crc++; /* a frame reached the target damaged: ours */
                again = 1;
            } else if (f->seq == seq) {
                b->last_done = seq;
                b->wall_in_target += now_s() - t0;
                return 0;
            } else if (f->seq == b->last_done && b->last_done != 0U) {
                b->link.duplicates++;
            } else {
                b->link.stale++;
            }
        } else if (s == ADCS_FRAME_E_CRC || s == ADCS_FRAME_E_OVERSIZE) {
            if (s == ADCS_FRAME_E_CRC) { b->link.bad_crc++; } else { b->link.oversize++; }
            again = 1; /* most likely our answer: ask for it again (a repeat of it is dropped as a duplicate) */
        } else {
            const int r = receive(b, deadline);
            if (r < 0) { return -1; }
            if (r == 0) {
                b->link.timeouts++;
                again = 1;
            }
        }
        if (!again) { continue; }
        if (attempts >= b->o.link_retries) {
            char what[224];
            snprintf(what, sizeof what,
                     "link lost: no valid answer to %s seq %u after %d retransmissions (timeouts %ld, bad CRC %ld, "
                     "damaged requests %ld)", frame_name(type), seq, attempts, b->link.timeouts, b->link.bad_crc,
                     b->link.peer_bad_crc);
            emu_failed(b, what);
            b->link_lost = 1;
            if (b->pid > 0 && b->emu_alive) {
                kill(b->pid, SIGKILL);
                reap(b, 1);
            }
            return -1;
        }
        attempts++;
        b->link.retransmits++;
        if (send_frame(b, frame, len) != 0) { return -1; }
        deadline = now_s() + attempt_timeout(b, len);
    }
}

static int transact(bridge_t *b, uint8_t type, const uint8_t *payload, size_t n, adcs_frame_t *f)
{
    return transact_wait(b, type, payload, n, f, attempt_timeout(b, ADCS_FRAME_HEADER + n + ADCS_FRAME_TRAILER));
}

/* RESET: the target restarts its core on the compiled-in table (run start, as the host node's CMD_START). */
static int send_reset(bridge_t *b, int boot)
{
    adcs_frame_t f;
    const double first = boot ? b->o.reply_timeout_s : attempt_timeout(b, ADCS_FRAME_HEADER + ADCS_FRAME_TRAILER);
    if (transact_wait(b, ADCS_FRAME_T_RESET, NULL, 0U, &f, first) != 0) { return -1; }
    if (f.type != ADCS_FRAME_T_RESET_ACK || f.len < 1U || f.payload[0] != 0U) {
        fprintf(stderr, "pil_bridge: the target could not restart on its compiled-in table\n");
        return -2;
    }
    return 0;
}

static void publish_cache(bridge_t *b)
{
    (void)lcm_publish(b->lcm_tx, "ADCS_FSW_TLM", b->tlm, (unsigned int)b->n_tlm);
    (void)lcm_publish(b->lcm_tx, "ADCS_WHEEL_CMD", b->cmd, (unsigned int)b->n_cmd);
}

static void record_instr(bridge_t *b, uint32_t v)
{
    if (b->n_instr == b->cap_instr) {
        const size_t cap = b->cap_instr ? 2U * b->cap_instr : 4096U;
        uint32_t *p = realloc(b->instr, cap * sizeof *p);
        if (p == NULL) { return; }
        b->instr = p;
        b->cap_instr = cap;
    }
    b->instr[b->n_instr++] = v;
}

static void try_run(bridge_t *b)
{
    static uint8_t pl[ADCS_FRAME_MAX_PAYLOAD];
    if (!b->have_st || !b->have_tach || b->st_step != b->tach_step) { return; }
    const int64_t k = b->st_step;
    b->have_st = b->have_tach = 0;
    if (b->emu_error[0] != '\0') { b->unanswered++; return; }
    size_t at = 0U;
    for (size_t i = 0U; i < ADCS_APP_DROP_SLOTS; ++i) { adcs_frame_put_u32(&pl[4U * i], (uint32_t)b->drops[i]); }
    at = 4U * ADCS_APP_DROP_SLOTS;
    adcs_frame_put_u16(&pl[at], (uint16_t)b->n_st);
    memcpy(&pl[at + 2U], b->st, b->n_st);
    at += 2U + b->n_st;
    adcs_frame_put_u16(&pl[at], (uint16_t)b->n_tach);
    memcpy(&pl[at + 2U], b->tach, b->n_tach);
    at += 2U + b->n_tach;
    adcs_frame_t f;
    if (transact(b, ADCS_FRAME_T_STEP, pl, at, &f) != 0) { b->unanswered++; return; }
    if (f.type != ADCS_FRAME_T_STEP_REPLY || f.len < 12U) {
        b->error_frames++;
        fprintf(stderr, "pil_bridge: step %lld answered with frame type 0x%02x reason %d\n", (long long)k, f.type,
                f.len > 0 ? f.payload[0] : -1);
        return;
    }
    const size_t n_tlm = adcs_frame_get_u16(&f.payload[8]);
    const size_t n_cmd = (12U + n_tlm <= f.len) ? adcs_frame_get_u16(&f.payload[10U + n_tlm]) : 0U;
    if (12U + n_tlm + n_cmd != f.len || n_tlm > sizeof b->tlm || n_cmd > sizeof b->cmd) {
        b->error_frames++;
        fprintf(stderr, "pil_bridge: step %lld: malformed STEP_REPLY\n", (long long)k);
        return;
    }
    record_instr(b, adcs_frame_get_u32(&f.payload[0]));
    const uint32_t stack = adcs_frame_get_u32(&f.payload[4]);
    if (stack > b->stack_worst) { b->stack_worst = stack; }
    memcpy(b->tlm, &f.payload[10], n_tlm);
    memcpy(b->cmd, &f.payload[12U + n_tlm], n_cmd);
    b->n_tlm = n_tlm;
    b->n_cmd = n_cmd;
    b->have_cache = 1;
    adcs_app_run_answered(&b->run, k);
    b->steps_run++;
    publish_cache(b);
}

static void count_drop(bridge_t *b, adcs_app_drop_t r)
{
    if (r >= 0 && r < ADCS_APP_DROP_SLOTS && b->drops[r] < INT32_MAX) { b->drops[r]++; }
    if (adcs_app_drop_is_foreign(r) != 0) { b->foreign++; }
}

/* A table message: to the target in parts, its fsw_table_status_t answer back on LCM. */
static void on_table(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    bridge_t *b = (bridge_t *)user;
    static adcs_fsw_table_t msg;
    static uint8_t pl[ADCS_FRAME_MAX_PAYLOAD];
    b->activity = 1;
    adcs_app_drop_t r = adcs_app_decode_table(rbuf->data, rbuf->data_size, &msg);
    if (r == ADCS_APP_DROP_NONE) { r = adcs_app_run_accepts(&b->run, msg.run_id); }
    if (r != ADCS_APP_DROP_NONE) { count_drop(b, r); return; } /* not forwarded: not our run's */
    if (rbuf->data_size > ADCS_FRAME_TABLE_MAX) { count_drop(b, ADCS_APP_DROP_SIZE); return; }
    const size_t chunk = ADCS_FRAME_MAX_PAYLOAD - 4U;
    adcs_frame_t f;
    for (size_t off = 0U; off < rbuf->data_size; off += chunk) {
        const size_t n = (rbuf->data_size - off < chunk) ? (rbuf->data_size - off) : chunk;
        adcs_frame_put_u16(&pl[0], (uint16_t)off);
        adcs_frame_put_u16(&pl[2], (uint16_t)rbuf->data_size);
        memcpy(&pl[4], (const uint8_t *)rbuf->data + off, n);
        if (transact(b, ADCS_FRAME_T_TABLE, pl, 4U + n, &f) != 0) { return; }
        const int last = (off + n == rbuf->data_size);
        if (f.type != (last ? ADCS_FRAME_T_TABLE_STATUS : ADCS_FRAME_T_TABLE_PART)) {
            b->error_frames++;
            fprintf(stderr, "pil_bridge: table part at %zu answered with frame type 0x%02x\n", off, f.type);
            return;
        }
    }
    (void)lcm_publish(b->lcm_tx, "ADCS_FSW_TABLE_STATUS", f.payload, f.len);
}

static int accept_step(bridge_t *b, int64_t run_id, int64_t step)
{
    int repeat = 0;
    const adcs_app_drop_t r = adcs_app_run_check(&b->run, run_id, step, &repeat);
    if (r != ADCS_APP_DROP_NONE) {
        count_drop(b, r);
        return 0;
    }
    if (repeat != 0) {
        b->repeats++;
        publish_cache(b);
        return 0;
    }
    return 1;
}

static void on_star_tracker(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    bridge_t *b = (bridge_t *)user;
    adcs_star_tracker_t msg;
    b->activity = 1;
    const adcs_app_drop_t r = adcs_app_decode_star_tracker(rbuf->data, rbuf->data_size, &msg);
    if (r != ADCS_APP_DROP_NONE) { count_drop(b, r); return; }
    if (rbuf->data_size > sizeof b->st) { count_drop(b, ADCS_APP_DROP_SIZE); return; }
    if (!accept_step(b, msg.run_id, msg.step)) { return; }
    memcpy(b->st, rbuf->data, rbuf->data_size);
    b->n_st = rbuf->data_size;
    b->st_step = msg.step;
    b->have_st = 1;
    if (b->have_tach && b->tach_step < msg.step) { b->have_tach = 0; }
    try_run(b);
}

static void on_wheel_tach(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    bridge_t *b = (bridge_t *)user;
    adcs_wheel_tach_t msg;
    b->activity = 1;
    const adcs_app_drop_t r = adcs_app_decode_wheel_tach(rbuf->data, rbuf->data_size, &msg);
    if (r != ADCS_APP_DROP_NONE) { count_drop(b, r); return; }
    if (rbuf->data_size > sizeof b->tach) { count_drop(b, ADCS_APP_DROP_SIZE); return; }
    if (!accept_step(b, msg.run_id, msg.step)) { return; }
    memcpy(b->tach, rbuf->data, rbuf->data_size);
    b->n_tach = rbuf->data_size;
    b->tach_step = msg.step;
    b->have_tach = 1;
    if (b->have_st && b->st_step < msg.step) { b->have_st = 0; }
    try_run(b);
}

static void on_run_control(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    bridge_t *b = (bridge_t *)user;
    adcs_run_control_t msg;
    b->activity = 1;
    adcs_app_drop_t r = adcs_app_decode_run_control(rbuf->data, rbuf->data_size, &msg);
    if (r != ADCS_APP_DROP_NONE) { count_drop(b, r); return; }
    switch (adcs_app_run_control(&b->run, &msg, &r)) {
    case ADCS_APP_CTL_START:
        /* The host node re-initialises the core: the target does the same on a RESET frame. */
        (void)send_reset(b, 0);
        adcs_app_run_begin(&b->run, msg.run_id, msg.step);
        b->have_st = b->have_tach = b->have_cache = 0;
        b->runs_started++;
        break;
    case ADCS_APP_CTL_REPEAT:
        b->control_repeats++;
        break;
    case ADCS_APP_CTL_STOP:
        b->stop = 1;
        break;
    default:
        count_drop(b, r); /* another run's CMD_START / CMD_STOP is never acted on */
        break;
    }
}

static void write_summary(const bridge_t *b)
{
    FILE *fp = fopen(b->o.summary, "w");
    if (fp == NULL) { fprintf(stderr, "pil_bridge: cannot write %s\n", b->o.summary); return; }
    fprintf(fp, "{\n  \"variant\": \"pil\",\n  \"run_id\": %" PRId64 ",\n  \"runs_started\": %ld,\n", b->run.run_id,
            b->runs_started);
    fprintf(fp, "  \"steps_run\": %ld,\n  \"repeats\": %ld,\n  \"control_repeats\": %ld,\n  \"link_drops\": [",
            b->steps_run, b->repeats, b->control_repeats);
    for (int i = 0; i < ADCS_APP_DROP_SLOTS; ++i) { fprintf(fp, "%s%d", i ? ", " : "", (int)b->drops[i]); }
    fprintf(fp, "],\n  \"foreign_messages\": %ld\n}\n", b->foreign);
    fclose(fp);
}

/* A decimal integer option within [lo, hi]; 0 on success, else -1 and a line naming the option (atoi has no error
 * report and is undefined on overflow). */
static int parse_int(const char *name, const char *s, long lo, long hi, int *out)
{
    char *end = NULL;
    errno = 0;
    const long v = strtol(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v < lo || v > hi) {
        fprintf(stderr, "pil_bridge: %s needs a whole number in [%ld, %ld], got '%s'\n", name, lo, hi, s);
        return -1;
    }
    *out = (int)v;
    return 0;
}

/* A decimal real option within [lo, hi] (adcs_app_parse_real); 0 on success, else -1 and a line naming the
 * option. */
static int parse_real(const char *name, const char *s, double lo, double hi, double *out)
{
    if (adcs_app_parse_real(s, lo, hi, out) != 0) {
        fprintf(stderr, "pil_bridge: %s needs a number in [%g, %g], got '%s'\n", name, lo, hi, s);
        return -1;
    }
    return 0;
}

static int cmp_u32(const void *a, const void *c)
{
    const uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)c;
    return (x > y) - (x < y);
}

static void query_stats(bridge_t *b)
{
    adcs_frame_t f;
    if (!b->emu_alive || transact(b, ADCS_FRAME_T_STATS, NULL, 0U, &f) != 0) { return; }
    if (f.type != ADCS_FRAME_T_STATS_REPLY || f.len != 4U * 16U) { return; }
    for (size_t i = 0U; i < 16U; ++i) { b->tstats[i] = adcs_frame_get_u32(&f.payload[4U * i]); }
    b->have_tstats = 1;
}

static void write_stats(bridge_t *b)
{
    FILE *fp = fopen(b->o.stats, "w");
    if (fp == NULL) { fprintf(stderr, "pil_bridge: cannot write %s\n", b->o.stats); return; }
    uint32_t mn = 0, med = 0, mx = 0;
    double mean = 0.0;
    uint32_t *sorted = b->n_instr ? malloc(b->n_instr * sizeof *sorted) : NULL;
    if (sorted != NULL) {
        memcpy(sorted, b->instr, b->n_instr * sizeof *sorted);
        qsort(sorted, b->n_instr, sizeof *sorted, cmp_u32);
        mn = sorted[0];
        med = sorted[b->n_instr / 2U];
        mx = sorted[b->n_instr - 1U];
        for (size_t i = 0; i < b->n_instr; ++i) { mean += (double)sorted[i]; }
        mean /= (double)b->n_instr;
        free(sorted);
    }
    const double wall = now_s() - b->t_start;
    fprintf(fp, "{\n  \"image\": \"%s\",\n  \"emulator\": \"%s\",\n  \"machine\": \"%s\",\n  \"processor\": \"%s\",\n",
            b->o.image, b->o.qemu, b->o.machine, b->o.target);
    fprintf(fp, "  \"icount_shift\": %d,\n  \"steps_run\": %ld,\n  \"repeats_answered\": %ld,\n", b->o.icount_shift,
            b->steps_run, b->repeats);
    fprintf(fp, "  \"steps_unanswered\": %ld,\n  \"error_frames\": %ld,\n", b->unanswered, b->error_frames);
    fprintf(fp, "  \"instructions_per_step\": {\"min\": %u, \"median\": %u, \"max\": %u, \"mean\": %.1f},\n", mn, med,
            mx, mean);
    fprintf(fp, "  \"stack_worst_bytes\": %u,\n", b->stack_worst);
    fprintf(fp, "  \"transport\": \"%s\",\n  \"port\": ", b->serial ? "serial" : "semihosting");
    if (b->serial) { fprintf(fp, "\"%s\",\n  \"baud\": %d,\n", b->port_path, b->o.baud); }
    else { fprintf(fp, "null,\n  \"baud\": null,\n"); }
    const link_stats_t *l = &b->link;
    fprintf(fp, "  \"link\": {\"retransmits\": %ld, \"timeouts\": %ld, \"bad_crc\": %ld, \"oversize\": %ld, "
            "\"peer_bad_crc\": %ld, \"duplicates\": %ld, \"stale\": %ld, \"lost\": %s, \"timeout_ms\": %.0f, "
            "\"retries\": %d},\n", l->retransmits, l->timeouts, l->bad_crc, l->oversize, l->peer_bad_crc,
            l->duplicates, l->stale, b->link_lost ? "true" : "false", 1000.0 * b->o.link_timeout_s, b->o.link_retries);
    if (b->have_tstats) {
        static const char *names[16] = {"frames_ok", "bad_crc", "oversize", "sync_skipped", "bad_type",
                                        "bad_payload", "steps", "instr_min", "instr_max", "stack_used_bytes",
                                        "stack_size_bytes", "init_arena_bytes", "calib_overhead_ticks",
                                        "calib_ticks_per_1000_instr", "replays", "rx_overruns"};
        fprintf(fp, "  \"target\": {");
        for (size_t i = 0; i < 16U; ++i) { fprintf(fp, "%s\"%s\": %u", i ? ", " : "", names[i], b->tstats[i]); }
        fprintf(fp, "},\n");
    } else {
        fprintf(fp, "  \"target\": null,\n");
    }
    fprintf(fp, "  \"wall_s\": %.3f,\n  \"wall_in_target_s\": %.3f,\n", wall, b->wall_in_target);
    fprintf(fp, "  \"round_trips_per_s\": %.1f,\n", b->wall_in_target > 0 ? (double)b->steps_run / b->wall_in_target : 0.0);
    fprintf(fp, "  \"emulator_error\": ");
    if (b->emu_error[0] != '\0') { fprintf(fp, "\"%s\",\n", b->emu_error); } else { fprintf(fp, "null,\n"); }
    fprintf(fp, "  \"emulator_log\": \"%s\",\n  \"per_step\": [", b->o.emu_log);
    for (size_t i = 0; i < b->n_instr; ++i) { fprintf(fp, "%s%u", i ? ", " : "", b->instr[i]); }
    fprintf(fp, "]\n}\n");
    fclose(fp);
}

static void usage(const char *argv0)
{
    fprintf(stderr,
            "usage: %s --url LCM_URL [--reply-url LCM_URL] --image ELF [--idle-timeout-s S] [--qemu PROGRAM]\n"
            "       [--icount-shift N] [--emulator-log FILE] [--stats FILE] [--reply-timeout-s S] [--summary FILE]\n"
            "       [--port PATH|qemu] [--baud N] [--link-timeout-ms MS] [--link-retries N]\n"
            "       [--target cortex-m4f|cortex-m3]\n",
            argv0);
}

int main(int argc, char **argv)
{
    static bridge_t b;
#if defined(__linux__)
    (void)prctl(PR_SET_PDEATHSIG, SIGKILL); /* die with the launcher: no node outlives a killed harness */
#endif
    const char *url = NULL;
    const char *reply_url = NULL;
    double idle_timeout_s = 30.0;
    b.o.qemu = "qemu-system-arm";
    b.o.emu_log = "emulator.log";
    b.o.stats = "pil_stats.json";
    b.o.icount_shift = 8;
    b.o.reply_timeout_s = 10.0;
    b.o.baud = 115200;
    b.o.link_timeout_s = 1.0;
    b.o.link_retries = 5;
    int link_timeout_ms = 1000;
    b.o.target = "cortex-m4f";
    adcs_app_run_reset(&b.run);
    int bad_value = 0; /* an option value out of its range or not a number: usage error */
    for (int i = 1; i < argc; ++i) {
        const int more = i + 1 < argc;
        if (strcmp(argv[i], "--url") == 0 && more) { url = argv[++i]; }
        else if (strcmp(argv[i], "--reply-url") == 0 && more) { reply_url = argv[++i]; }
        else if (strcmp(argv[i], "--image") == 0 && more) { b.o.image = argv[++i]; }
        else if (strcmp(argv[i], "--qemu") == 0 && more) { b.o.qemu = argv[++i]; }
        else if (strcmp(argv[i], "--emulator-log") == 0 && more) { b.o.emu_log = argv[++i]; }
        else if (strcmp(argv[i], "--stats") == 0 && more) { b.o.stats = argv[++i]; }
        else if (strcmp(argv[i], "--summary") == 0 && more) { b.o.summary = argv[++i]; }
        else if (strcmp(argv[i], "--icount-shift") == 0 && more) { bad_value |= parse_int("--icount-shift", argv[++i], 0, 10, &b.o.icount_shift); }
        else if (strcmp(argv[i], "--port") == 0 && more) { b.o.port = argv[++i]; }
        else if (strcmp(argv[i], "--baud") == 0 && more) { bad_value |= parse_int("--baud", argv[++i], 1, 4000000, &b.o.baud); }
        else if (strcmp(argv[i], "--link-timeout-ms") == 0 && more) { bad_value |= parse_int("--link-timeout-ms", argv[++i], 1, 60000, &link_timeout_ms); }
        else if (strcmp(argv[i], "--link-retries") == 0 && more) { bad_value |= parse_int("--link-retries", argv[++i], 0, 100, &b.o.link_retries); }
        else if (strcmp(argv[i], "--reply-timeout-s") == 0 && more) { bad_value |= parse_real("--reply-timeout-s", argv[++i], 1e-3, REPLY_TIMEOUT_MAX_S, &b.o.reply_timeout_s); }
        else if (strcmp(argv[i], "--idle-timeout-s") == 0 && more) { bad_value |= parse_real("--idle-timeout-s", argv[++i], 1e-3, 1e9, &idle_timeout_s); }
        else if (strcmp(argv[i], "--target") == 0 && more) { b.o.target = argv[++i]; }
        else {
            usage(argv[0]);
            return EXIT_USAGE;
        }
    }
    if (strcmp(b.o.target, "cortex-m4f") == 0) { b.o.machine = "mps2-an386"; b.o.cpu = "cortex-m4"; }
    else if (strcmp(b.o.target, "cortex-m3") == 0) { b.o.machine = "mps2-an385"; b.o.cpu = "cortex-m3"; }
    else {
        fprintf(stderr, "pil_bridge: unknown --target %s (cortex-m4f or cortex-m3)\n", b.o.target);
        return EXIT_USAGE;
    }
    if (url == NULL || b.o.image == NULL || bad_value != 0) { /* every number was checked against its range above */
        usage(argv[0]);
        return EXIT_USAGE;
    }
    b.o.link_timeout_s = 1e-3 * (double)link_timeout_ms;
    static const int bauds[] = {9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600, 1000000, 2000000, 3000000};
    int baud_ok = 0;
    for (size_t i = 0; i < sizeof bauds / sizeof bauds[0]; ++i) { baud_ok |= (bauds[i] == b.o.baud); }
    if (!baud_ok) {
        fprintf(stderr, "pil_bridge: --baud %d is not a standard rate (9600 ... 3000000)\n", b.o.baud);
        return EXIT_USAGE;
    }
    const int qemu = (b.o.port == NULL || strcmp(b.o.port, "qemu") == 0); /* else: a board on a serial port */
    signal(SIGPIPE, SIG_IGN); /* a dead emulator shows up as EPIPE on write */
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    b.t_start = now_s();
    adcs_frame_rx_init(&b.rx);
    if (qemu) {
        if (launch(&b) != 0) {
            if (b.pid > 0 && b.emu_alive) { kill(b.pid, SIGKILL); reap(&b, 1); }
            return EXIT_EMULATOR;
        }
    } else {
        if (open_serial(&b, b.o.port) != 0) { return EXIT_USAGE; }
        b.emu_alive = 1; /* the board: reachable as long as the port is open */
        flush_board(&b);
        fprintf(stderr, "pil_bridge: target on serial port %s at %d bit/s\n", b.o.port, b.o.baud);
    }
    const int c = send_reset(&b, 1);
    if (c == -2) {
        if (b.pid > 0) { kill(b.pid, SIGKILL); reap(&b, 1); }
        return EXIT_USAGE;
    }
    b.lcm = lcm_create(url);
    b.lcm_tx = (b.lcm != NULL && reply_url != NULL) ? lcm_create(reply_url) : b.lcm;
    if (b.lcm == NULL || b.lcm_tx == NULL) {
        fprintf(stderr, "pil_bridge: cannot open LCM URL %s\n", b.lcm == NULL ? url : reply_url);
        if (b.pid > 0) { kill(b.pid, SIGKILL); reap(&b, 1); }
        return EXIT_LCM;
    }
    (void)lcm_subscribe(b.lcm, "ADCS_STAR_TRACKER", on_star_tracker, &b);
    (void)lcm_subscribe(b.lcm, "ADCS_WHEEL_TACH", on_wheel_tach, &b);
    (void)lcm_subscribe(b.lcm, "ADCS_RUN_CONTROL", on_run_control, &b);
    (void)lcm_subscribe(b.lcm, "ADCS_FSW_TABLE", on_table, &b);

    int rc = 0;
    double idle_s = 0.0;
    while (!b.stop && !g_signalled) {
        reap(&b, 0);
        const int r = lcm_handle_timeout(b.lcm, 100);
        if (r < 0) { rc = EXIT_LCM; fprintf(stderr, "pil_bridge: LCM error\n"); break; }
        if (r == 0) {
            idle_s = b.activity ? 0.0 : idle_s + 0.1;
            b.activity = 0;
            if (idle_s >= idle_timeout_s) {
                fprintf(stderr, "pil_bridge: no traffic for %.1f s, exiting\n", idle_timeout_s);
                rc = EXIT_IDLE;
                break;
            }
        } else {
            idle_s = 0.0;
        }
    }
    query_stats(&b);
    if (b.emu_alive && b.pid > 0) { /* an emulator is halted; a board stays up for the next run */
        adcs_frame_t f;
        static uint8_t halt[ADCS_FRAME_MAX];
        const size_t n = adcs_frame_encode(ADCS_FRAME_T_HALT, ++b.seq, NULL, 0U, halt, sizeof halt);
        (void)f;
        (void)write_all(b.to_emu, halt, n);
        close(b.to_emu);
        for (int i = 0; i < 50 && b.emu_alive; ++i) { reap(&b, 0); if (b.emu_alive) { const struct timespec ts = {0, 20000000L}; nanosleep(&ts, NULL); } }
        if (b.emu_alive) { kill(b.pid, SIGKILL); reap(&b, 1); }
    }
    if (b.emu_error[0] != '\0') { rc = b.link_lost ? EXIT_LINK : EXIT_EMULATOR; }
    if (b.serial && b.pid <= 0) { close(b.to_emu); }
    write_stats(&b);
    if (b.o.summary != NULL) { write_summary(&b); }
    if (b.foreign != 0) { fprintf(stderr, "pil_bridge: FOREIGN TRAFFIC refused: %ld messages\n", b.foreign); }
    fprintf(stderr, "pil_bridge: %ld steps run on the target, %ld repeats answered, %ld unanswered, drops:",
            b.steps_run, b.repeats, b.unanswered);
    for (int i = 0; i < ADCS_APP_DROP_SLOTS; ++i) { fprintf(stderr, " %d", (int)b.drops[i]); }
    fprintf(stderr, "; stats in %s%s%s\n", b.o.stats, b.emu_error[0] ? "; ERROR: " : "", b.emu_error);
    fprintf(stderr, "pil_bridge: link (%s): %ld retransmits, %ld timeouts, %ld bad CRC, %ld oversize, %ld damaged "
            "requests, %ld duplicates, %ld stale\n", b.serial ? b.port_path : "semihosting", b.link.retransmits,
            b.link.timeouts, b.link.bad_crc, b.link.oversize, b.link.peer_bad_crc, b.link.duplicates, b.link.stale);
    if (b.lcm_tx != b.lcm) { lcm_destroy(b.lcm_tx); }
    lcm_destroy(b.lcm);
    free(b.instr);
    return rc;
}
