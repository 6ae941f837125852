/*
 * Bare LCM ping-pong: the transport's round-trip limit, for comparison with the lockstep loop (tools/bench_loop).
 *
 * One process pongs, the other pings; each ping waits for its pong, as the sim waits for the FSW's answer. One
 * message each way per round trip, of the sizes of the lockstep link's messages (fsw_sensors_t to the FSW,
 * fsw_answer_t back), on the URL form adcs run uses (udpm, ttl=0, answers on a second URL when given).
 * Nothing is decoded: what is left is LCM, the kernel and the scheduler.
 *
 * usage: adcs_bench_pingpong pong --url URL [--reply-url URL]
 *        adcs_bench_pingpong ping --url URL [--reply-url URL] [--n N] [--to-bytes B] [--back-bytes B]
 * ping prints "pingpong: N round trips in S s: R round trips/s (to B bytes, back B bytes)" and stops the pong.
 * exit: 0 done, 2 usage, 3 LCM error or no answer within a second.
 */
#include <lcm/lcm.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "adcs_fsw_answer_t.h"
#include "adcs_fsw_sensors_t.h"

enum { MAX_BYTES = 65000 };

typedef struct {
    lcm_t *tx;
    int got;
    int stop;
    int back_bytes;
    uint8_t buf[MAX_BYTES];
} peer_t;

static void on_ping(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    peer_t *p = (peer_t *)user;
    if (rbuf->data_size == 0) { /* the stop message */
        p->stop = 1;
        return;
    }
    (void)lcm_publish(p->tx, "BENCH_PONG", p->buf, (unsigned)p->back_bytes);
}

static void on_pong(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)rbuf;
    (void)channel;
    ((peer_t *)user)->got = 1;
}

static double now_s(void)
{
    struct timespec t;
    (void)clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Handle messages on rx until *flag is set; -1 after 1 s without one, or on an LCM error. */
static int wait_for(lcm_t *rx, const int *flag)
{
    struct pollfd pfd = {lcm_get_fileno(rx), POLLIN, 0};
    while (*flag == 0) {
        const int r = poll(&pfd, 1, 1000);
        if (r <= 0 || lcm_handle(rx) != 0) { return -1; }
    }
    return 0;
}

int main(int argc, char **argv)
{
    static peer_t peer;
    const char *url = NULL;
    const char *reply_url = NULL;
    long n = 100000;
    /* The lockstep link's payloads per step (fixed-size messages, LCM fingerprint included). */
    static adcs_fsw_sensors_t sensors;
    static adcs_fsw_answer_t answer;
    int to_bytes = adcs_fsw_sensors_t_encoded_size(&sensors);
    int back_bytes = adcs_fsw_answer_t_encoded_size(&answer);
    if (argc < 2 || (strcmp(argv[1], "ping") != 0 && strcmp(argv[1], "pong") != 0)) { goto usage; }
    for (int i = 2; i < argc; ++i) {
        if (i + 1 >= argc) { goto usage; }
        if (strcmp(argv[i], "--url") == 0) {
            url = argv[++i];
        } else if (strcmp(argv[i], "--reply-url") == 0) {
            reply_url = argv[++i];
        } else if (strcmp(argv[i], "--n") == 0) {
            n = atol(argv[++i]);
        } else if (strcmp(argv[i], "--to-bytes") == 0) {
            to_bytes = atoi(argv[++i]);
        } else if (strcmp(argv[i], "--back-bytes") == 0) {
            back_bytes = atoi(argv[++i]);
        } else {
            goto usage;
        }
    }
    if (url == NULL || n <= 0 || to_bytes <= 0 || to_bytes > MAX_BYTES || back_bytes <= 0 || back_bytes > MAX_BYTES) {
        goto usage;
    }
    peer.back_bytes = back_bytes;
    lcm_t *a = lcm_create(url);
    lcm_t *b = (reply_url != NULL) ? lcm_create(reply_url) : a;
    if (a == NULL || b == NULL) {
        fprintf(stderr, "adcs_bench_pingpong: cannot open LCM URL\n");
        return 3;
    }
    int rc = 0;
    if (argv[1][1] == 'o') { /* pong: pings in on url, pongs out on the reply URL */
        peer.tx = b;
        (void)lcm_subscribe(a, "BENCH_PING", on_ping, &peer);
        struct pollfd pfd = {lcm_get_fileno(a), POLLIN, 0};
        while (peer.stop == 0) {
            const int r = poll(&pfd, 1, 20000);
            if (r <= 0 || lcm_handle(a) != 0) {
                rc = 3;
                break;
            }
        }
    } else {
        (void)lcm_subscribe(b, "BENCH_PONG", on_pong, &peer);
        /* Until the pong answers (it may still be subscribing), then a warm-up, then the timed round trips. */
        int up = 0;
        for (int tries = 0; tries < 50 && up == 0; ++tries) {
            peer.got = 0;
            (void)lcm_publish(a, "BENCH_PING", peer.buf, (unsigned)to_bytes);
            struct pollfd pfd = {lcm_get_fileno(b), POLLIN, 0};
            while (peer.got == 0 && poll(&pfd, 1, 100) > 0) { (void)lcm_handle(b); }
            up = peer.got;
        }
        double t0 = 0.0;
        const long warm = n / 10 + 1;
        for (long i = 0; up != 0 && i < warm + n; ++i) {
            if (i == warm) { t0 = now_s(); }
            peer.got = 0;
            (void)lcm_publish(a, "BENCH_PING", peer.buf, (unsigned)to_bytes);
            if (wait_for(b, &peer.got) != 0) {
                up = 0;
                break;
            }
        }
        const double dt = now_s() - t0;
        (void)lcm_publish(a, "BENCH_PING", peer.buf, 0U);
        if (up == 0) {
            fprintf(stderr, "adcs_bench_pingpong: no answer from the pong\n");
            rc = 3;
        } else {
            printf("pingpong: %ld round trips in %.3f s: %.0f round trips/s (to %d bytes, back %d bytes)\n", n, dt,
                   (double)n / dt, to_bytes, back_bytes);
        }
    }
    if (b != a) { lcm_destroy(b); }
    lcm_destroy(a);
    return rc;
usage:
    fprintf(stderr, "usage: adcs_bench_pingpong ping|pong --url URL [--reply-url URL] [--n N] [--to-bytes B] "
                    "[--back-bytes B]\n");
    return 2;
}
