/**
 * @file adcs_test_fsw.h
 * @brief Arrange helpers shared by the tests that drive the whole FSW through its public step API.
 */
#ifndef ADCS_TEST_FSW_H
#define ADCS_TEST_FSW_H

#include <math.h>

#include "adcs_test.h"
#include "adcs/adcs_fsw.h"
#include "adcs_cfg_uys1.h"

/** Every real output of a step is finite (the step never passes a NaN or an infinity on). */
static inline void adcs_test_assert_out_finite(const adcs_fsw_out_t *o)
{
    for (int i = 0; i < 4; ++i) {
        assert_true(isfinite(adcs_to_double(o->q_BN_est.q[i])));
        assert_true(isfinite(adcs_to_double(o->q_err.q[i])));
        assert_true(isfinite(adcs_to_double(o->torque_wheel_Nm[i])));
    }
    for (int i = 0; i < 3; ++i) {
        assert_true(isfinite(adcs_to_double(o->w_BN_B_est.v[i])));
        assert_true(isfinite(adcs_to_double(o->err_B_deg.v[i])));
        assert_true(isfinite(adcs_to_double(o->torque_body_Nm.v[i])));
    }
    for (int i = 0; i < ADCS_FSW_P_DIAG_MAX; ++i) { assert_true(isfinite(adcs_cov_to_double(o->P_diag[i]))); }
    assert_true(isfinite(adcs_to_double(o->err_angle_deg)));
    assert_true(isfinite(adcs_to_double(o->nis)));
}

/** The compiled-in UYS-1 table. */
static inline adcs_fsw_params_t adcs_test_uys1(void)
{
    adcs_fsw_params_t p;
    adcs_cfg_uys1_fill(&p);
    return p;
}

/** A valid input at step k (10 ms), star-tracker sample every 50 steps tagged at its step time. */
static inline adcs_fsw_in_t adcs_test_good_in(int k, adcs_quat_t q)
{
    adcs_fsw_in_t in;
    in.gyro_w_B = adcs_v3_zero();
    in.gyro_status = ADCS_GYRO_STATUS_VALID;
    in.utime_us = (int64_t)k * 10000;
    in.st_sample_utime_us = (int64_t)(k - (k % 50)) * 10000;
    in.st_q_BN = q;
    in.st_w_BN_B = adcs_v3_zero();
    in.st_status = ADCS_ST_STATUS_VALID;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        in.tach_h_Nms[j] = adcs_r(0.0);
        in.tach_status[j] = ADCS_TACH_STATUS_OK;
    }
    return in;
}

/** Rotation by deg about body x. */
static inline adcs_quat_t adcs_test_rot_x(double deg)
{
    adcs_quat_t q;
    const double h = 0.5 * deg * ADCS_TEST_PI / 180.0;
    q.q[0] = adcs_r(sin(h));
    q.q[1] = adcs_r(0.0);
    q.q[2] = adcs_r(0.0);
    q.q[3] = adcs_r(cos(h));
    return q;
}

#endif /* ADCS_TEST_FSW_H */
