/**
 * @file bench_fsw.c
 * @brief Host benchmark of adcs_fsw_step (prints, asserts nothing): median and 99th-percentile ns per
 *        step over many steps, sizeof of the FSW state/input/output. Inputs: UYS-1 table, EKF, a 2 Hz
 *        star tracker seeing a slow rotation, so prediction-only and update steps are both timed.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <math.h>

#include "adcs/adcs_fsw.h"
#include "adcs_cfg_uys1.h"

#define BENCH_STEPS 20000

static int cmp_ll(const void *a, const void *b)
{
    const long long x = *(const long long *)a;
    const long long y = *(const long long *)b;
    return (x > y) - (x < y);
}

static long long now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000000000LL + (long long)ts.tv_nsec;
}

static long long samples[BENCH_STEPS];
static adcs_fsw_state_t fsw_state;

static int run(int32_t estimator, const char *name)
{
    adcs_fsw_params_t p;
    adcs_cfg_uys1_fill(&p);
    p.estimator = estimator;
    if (adcs_fsw_init(&fsw_state, &p) != ADCS_OK) {
        fprintf(stderr, "init failed\n");
        return 1;
    }
    adcs_fsw_in_t in;
    in.gyro_w_B = adcs_v3_zero();
    in.gyro_status = ADCS_GYRO_STATUS_VALID;
    adcs_fsw_out_t out;
    double checksum = 0.0;
    for (int k = 0; k < BENCH_STEPS; ++k) {
        const int ks = k - (k % 50);
        const double th = 0.01 + 1e-5 * (double)ks;
        in.utime_us = (int64_t)k * 10000;
        in.st_sample_utime_us = (int64_t)ks * 10000;
        in.st_q_BN.q[0] = adcs_r(sin(0.5 * th));
        in.st_q_BN.q[1] = adcs_r(0.0);
        in.st_q_BN.q[2] = adcs_r(0.0);
        in.st_q_BN.q[3] = adcs_r(cos(0.5 * th));
        in.st_w_BN_B = adcs_v3_zero();
        in.st_w_BN_B.v[0] = adcs_r(1e-3);
        in.st_status = ADCS_ST_STATUS_VALID;
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            in.tach_h_Nms[j] = adcs_r(1e-3);
            in.tach_status[j] = ADCS_TACH_STATUS_OK;
        }
        const long long t0 = now_ns();
        (void)adcs_fsw_step(&fsw_state, &in, &out);
        const long long t1 = now_ns();
        samples[k] = t1 - t0;
        checksum += adcs_to_double(out.torque_wheel_Nm[0]);
    }
    qsort(samples, BENCH_STEPS, sizeof samples[0], cmp_ll);
    printf("[bench] %s %-12s median %lld ns/step, p99 %lld ns, max %lld ns over %d steps (checksum %.3e)\n",
           ADCS_VARIANT_NAME, name, samples[BENCH_STEPS / 2], samples[(BENCH_STEPS * 99) / 100],
           samples[BENCH_STEPS - 1], BENCH_STEPS, checksum);
    return 0;
}

int main(void)
{
    int rc = 0;
    rc |= run(ADCS_EST_EKF, "ekf");
    rc |= run(ADCS_EST_EKF_AS_PUBLISHED, "as_published");
    rc |= run(ADCS_EST_MEKF, "mekf");
    rc |= run(ADCS_EST_RAW, "raw");
    printf("[bench] %s sizeof(adcs_fsw_state_t) = %zu B (target <= 4096)\n", ADCS_VARIANT_NAME,
           sizeof(adcs_fsw_state_t));
    printf("[bench] %s sizeof(adcs_fsw_params_t) = %zu B, sizeof(adcs_fsw_in_t) = %zu B, "
           "sizeof(adcs_fsw_out_t) = %zu B\n",
           ADCS_VARIANT_NAME, sizeof(adcs_fsw_params_t), sizeof(adcs_fsw_in_t), sizeof(adcs_fsw_out_t));
    return rc;
}
