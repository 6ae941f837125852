/**
 * @file test_adcs_fsw_faults.c
 * @brief Fault paths of the whole FSW through its public API (adcs_fsw_init, adcs_fsw_step,
 *        adcs_fsw_table_load): estimator divergence (EKF and MEKF, non-finite or non-positive-definite
 *        covariance, degenerate quaternion), the numeric guard of the step (REASON_NUMERIC), the estimator lost
 *        (REASON_EST_LOST), POINTING -> RATE_DAMPING -> POINTING, gyro rejections, the wheels' momentum limit
 *        without the h_safe shortcut, table activations that change the actuation, the robust PID law, the
 *        scrub's own state hit, the step counter at its end. Each case asserts the exact flags, reason, mode,
 *        counters and the safe outputs.
 *
 * State corruption stands for a single-event upset between steps: the state struct is public (statically
 * allocated by the caller), and the estimator and law memories are outside the table the scrub protects.
 */
#include <string.h>

#include "adcs_test.h"
#include "adcs_test_fsw.h"
#include "adcs/adcs_fsw.h"
#include "adcs/adcs_fsw_table.h"

static adcs_fsw_state_t g_s; /* 4 KiB: static, not on the test's stack */

/* The safe output of a step that commands nothing: zero torques, identity estimate. */
static void assert_out_safe_zero(const adcs_fsw_out_t *o)
{
    adcs_test_assert_out_finite(o);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { ADCS_ASSERT_NEAR(o->torque_wheel_Nm[j], 0.0, 0.0); }
    for (int i = 0; i < 3; ++i) { ADCS_ASSERT_NEAR(o->torque_body_Nm.v[i], 0.0, 0.0); }
}

/* Wheel momentum the tachometers report: the commanded motor torques integrated over each 10 ms step (ideal
 * wheels), so that FDIR sees wheels that obey. */
static double g_h[ADCS_WHEELS_MAX];
static int g_stuck[ADCS_WHEELS_MAX]; /* 1 = that wheel ignores its command (its momentum stays) */

static void fsw_init(const adcs_fsw_params_t *p)
{
    assert_int_equal(adcs_fsw_init(&g_s, p), ADCS_OK);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        g_h[j] = 0.0;
        g_stuck[j] = 0;
    }
}

/* One step on in (tach from g_h), then the wheels integrate its command. */
static adcs_status_t step_in(adcs_fsw_in_t *in, adcs_fsw_out_t *o)
{
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { in->tach_h_Nms[j] = adcs_r(g_h[j]); }
    const adcs_status_t st = adcs_fsw_step(&g_s, in, o);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        g_h[j] += (g_stuck[j] != 0) ? 0.0 : adcs_to_double(o->torque_wheel_Nm[j]) * 0.01;
    }
    return st;
}

static adcs_fsw_out_t step_k(int k, adcs_quat_t q, adcs_status_t expect)
{
    adcs_fsw_out_t o;
    adcs_fsw_in_t in = adcs_test_good_in(k, q);
    assert_int_equal(step_in(&in, &o), expect);
    return o;
}

/* Init with p, then steps 0..k_end (sample every 50 steps from step 0, attitude q, zero rate); the last output. */
static adcs_fsw_out_t run_to(const adcs_fsw_params_t *p, int k_end, adcs_quat_t q)
{
    adcs_fsw_out_t o;
    fsw_init(p);
    for (int k = 0; k <= k_end; ++k) { o = step_k(k, q, ADCS_OK); }
    return o;
}

/* EKF covariance hit between samples (NaN): the filter finds its state invalid, clears itself; the FSW raises
 * FAULT_EST_DIVERGED, drops to STANDBY (REASON_EST_LOST) with zero torque, and points again from the next sample. */
static void test_ekf_lost_between_samples(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EST-01, FSW-MODE-04");
    const int32_t forms[2] = {ADCS_EST_EKF, ADCS_EST_EKF_AS_PUBLISHED};
    for (int f = 0; f < 2; ++f) {
        for (int how = 0; how < 3; ++how) {
            adcs_fsw_params_t p = adcs_test_uys1();
            p.estimator = forms[f];
            adcs_fsw_out_t o = run_to(&p, 60, adcs_test_rot_x(0.5));
            assert_int_equal(o.mode, ADCS_MODE_POINTING);
            assert_int_equal(o.mode_transition_count, 1);
            if (how == 0) {
                g_s.ekf.P.m[1][1] = adcs_cov_r(NAN);          /* covariance not finite */
            } else if (how == 1) {
                for (int i = 0; i < 4; ++i) { g_s.ekf.q_BN.q[i] = adcs_r(0.0); } /* prediction cannot normalise */
            } else {
                g_s.ekf.q_BN.q[0] = adcs_r(INFINITY);     /* non-finite norm */
            }
            o = step_k(61, adcs_test_rot_x(0.5), ADCS_OK);
            assert_int_equal(o.fault_flags, ADCS_FAULT_EST_DIVERGED);
            assert_int_equal(o.est_initialized, 0);
            assert_int_equal(o.est_reinit_count, 1);
            assert_int_equal(o.mode, ADCS_MODE_STANDBY);
            assert_int_equal(o.mode_reason, ADCS_REASON_EST_LOST);
            assert_int_equal(o.mode_since_utime_us, 610000);
            assert_int_equal(o.mode_transition_count, 2);
            assert_int_equal(o.controller, ADCS_CTRL_NONE);
            assert_out_safe_zero(&o);
            ADCS_ASSERT_NEAR(o.q_BN_est.q[3], 1.0, 0.0); /* cleared: identity, P = 0 */
            ADCS_ASSERT_NEAR(adcs_cov_to_double(o.P_diag[1]), 0.0, 0.0);
            /* nothing until the next sample, then pointing again from it */
            o = step_k(62, adcs_test_rot_x(0.5), ADCS_OK);
            assert_int_equal(o.fault_flags, 0);
            assert_int_equal(o.mode, ADCS_MODE_STANDBY);
            o = step_k(100, adcs_test_rot_x(0.5), ADCS_OK);
            assert_int_equal(o.mode, ADCS_MODE_POINTING);
            assert_int_equal(o.mode_reason, ADCS_REASON_EST_READY);
            assert_int_equal(o.mode_transition_count, 3);
            ADCS_ASSERT_NEAR(o.q_BN_est.q[0], sin(0.25 * ADCS_TEST_PI / 180.0), 10.0 * ADCS_TEST_EPS);
        }
    }
}

/* A covariance hit just before a sample (diagonal entry j negative): S = P + R has a non-positive pivot in
 * column j, so the sample cannot be weighed; the EKF restarts from it (reinit, FAULT_EST_DIVERGED) and the FSW
 * keeps pointing on the sample. No NIS is reported (none was formed). */
static void test_ekf_not_positive_definite_at_sample(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EST-01, FSW-TLM-01");
    for (int j = 0; j < 4; ++j) {
        adcs_fsw_params_t p = adcs_test_uys1();
        adcs_fsw_out_t o = run_to(&p, 99, adcs_test_rot_x(0.5));
        g_s.ekf.P.m[j][j] = adcs_cov_r(-1.0e-3);
        o = step_k(100, adcs_test_rot_x(0.6), ADCS_OK);
        assert_int_equal(o.fault_flags, ADCS_FAULT_EST_DIVERGED);
        assert_int_equal(o.est_initialized, 1);
        assert_int_equal(o.est_reinit_count, 1);
        assert_int_equal(o.innov_reject_count, 0);
        assert_int_equal(o.mode, ADCS_MODE_POINTING);
        assert_int_equal(o.mode_transition_count, 1);
        assert_int_equal(o.nis_dof, 0);
        ADCS_ASSERT_NEAR(o.nis, 0.0, 0.0);
        /* re-initialised on the sample: q = y, P = diag(R) projected (P_11 = R_1 (1 - q_1^2)) */
        const double h = 0.5 * 0.6 * ADCS_TEST_PI / 180.0;
        ADCS_ASSERT_NEAR(o.q_BN_est.q[0], sin(h), 10.0 * ADCS_TEST_EPS);
        ADCS_ASSERT_NEAR(adcs_cov_to_double(o.P_diag[1]), 3.3847e-7, 3.3847e-7 * 1e-4);
        adcs_test_assert_out_finite(&o);
    }
}

/* The sample passes the gate but the update leaves a quaternion of norm < 0.5 (a covariance hit that makes the
 * gain 0 on q1 and 0.99 on q4, a sample 170 deg away): the EKF restarts from the sample, FAULT_EST_DIVERGED,
 * the NIS it gated is reported. Literal form; R = 0.1 (q1..q3), 0.004 (q4) so that the NIS passes the gate
 * (covariances within the fix variant's +-0.5). */
static void test_ekf_degenerate_update(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EST-01, FSW-TLM-01");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.estimator = ADCS_EST_EKF_AS_PUBLISHED;
    for (int i = 0; i < 4; ++i) {
        p.ekf.R_diag[i] = adcs_cov_r((i < 3) ? 0.1 : 0.004);
        p.ekf.P0_diag[i] = p.ekf.R_diag[i];
        p.ekf.Q_diag[i] = adcs_cov_r(0.0);
    }
    adcs_fsw_out_t o = run_to(&p, 99, adcs_quat_identity());
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    for (int i = 0; i < 4; ++i) {
        for (int k = 0; k < 4; ++k) { g_s.ekf.P.m[i][k] = adcs_cov_r(0.0); }
    }
    g_s.ekf.P.m[3][3] = adcs_cov_r(0.396); /* K_44 = 0.396 / (0.396 + 0.004) = 0.99, K_11 = 0 */
    o = step_k(100, adcs_test_rot_x(170.0), ADCS_OK);
    assert_int_equal(o.fault_flags, ADCS_FAULT_EST_DIVERGED | ADCS_FAULT_TORQUE_SAT); /* 170 deg: clipped */
    assert_int_equal(o.est_initialized, 1);
    assert_int_equal(o.est_reinit_count, 1);
    assert_int_equal(o.innov_reject_count, 0);
    assert_int_equal(o.nis_dof, 4);
    assert_int_equal(o.nis_rejected, 0);
    /* nu = y - q = (sin 85, 0, 0, cos 85 - 1): NIS = nu_1^2 / 0.1 + nu_4^2 / 0.4; q+ = (0, 0, 0, 0.096) */
    const double s85 = sin(85.0 * ADCS_TEST_PI / 180.0);
    const double c85m1 = cos(85.0 * ADCS_TEST_PI / 180.0) - 1.0;
    ADCS_ASSERT_NEAR(o.nis, s85 * s85 / 0.1 + c85m1 * c85m1 / 0.4, ADCS_TEST_PICK(1e-11, 1e-4, 1e-5)); /* fix: the inverse-covariance class rounds to ~2e-7 relative */
    ADCS_ASSERT_NEAR(o.q_BN_est.q[0], s85, 10.0 * ADCS_TEST_EPS); /* restarted on the sample */
    adcs_test_assert_out_finite(&o);
}

/* MEKF: a negative variance before a sample (Cholesky of S fails: reinit, FAULT_EST_DIVERGED, still
 * initialised) and a NaN between samples (state invalid: reset, REASON_EST_LOST). */
static void test_mekf_numeric_faults(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EST-01, FSW-MEKF-05");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.estimator = ADCS_EST_MEKF;
    p.q_BN_ref = adcs_test_rot_x(1.0); /* no torque: the model rate stays zero */
    adcs_fsw_out_t o = run_to(&p, 99, adcs_test_rot_x(1.0));
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    g_s.mekf.P.m[4][4] = adcs_cov_r(-0.25);
    o = step_k(100, adcs_test_rot_x(1.0), ADCS_OK);
    assert_int_equal(o.fault_flags, ADCS_FAULT_EST_DIVERGED);
    assert_int_equal(o.est_initialized, 1);
    assert_int_equal(o.est_reinit_count, 1);
    assert_int_equal(o.nis_dof, 0);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(o.n_state, 6);
    /* restarted: P = R on the diagonal (rate variance R_rate > 0 again) */
    ADCS_ASSERT_NEAR(adcs_cov_to_double(o.P_diag[4]), adcs_cov_to_double(g_s.mekf.r_diag[4]), 0.0);
    assert_true(adcs_cov_to_double(o.P_diag[4]) > 0.0);
    g_s.mekf.w_BN_B.v[2] = adcs_r(NAN);
    o = step_k(101, adcs_test_rot_x(1.0), ADCS_OK);
    assert_int_equal(o.fault_flags, ADCS_FAULT_EST_DIVERGED);
    assert_int_equal(o.est_initialized, 0);
    assert_int_equal(o.est_reinit_count, 2);
    assert_int_equal(o.mode, ADCS_MODE_STANDBY);
    assert_int_equal(o.mode_reason, ADCS_REASON_EST_LOST);
    assert_out_safe_zero(&o);
    o = step_k(150, adcs_test_rot_x(1.0), ADCS_OK);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(o.fault_flags, 0);
    /* an infinite variance before a sample: not a usable pivot either */
    for (int k = 151; k < 200; ++k) { o = step_k(k, adcs_test_rot_x(1.0), ADCS_OK); }
    g_s.mekf.P.m[0][0] = adcs_cov_r(INFINITY);
    o = step_k(200, adcs_test_rot_x(1.0), ADCS_OK);
    assert_int_equal(o.fault_flags, ADCS_FAULT_EST_DIVERGED);
    assert_int_equal(o.est_initialized, 1);
    assert_int_equal(o.est_reinit_count, 3);
    adcs_test_assert_out_finite(&o);
}

/* The numeric guard of the step (raw estimator, nothing else checks the held sample): a hit held star-tracker
 * rate (NaN) makes the PD torque non-finite; the step emits the safe output (zero commands, identity estimate),
 * resets the estimators, goes to STANDBY with REASON_NUMERIC and FAULT_EST_DIVERGED. Every step keeps the safe
 * output until the next accepted sample replaces the rate, then the FSW points again. With the EKF the filter
 * catches the same hit first (its prediction cannot normalise): REASON_EST_LOST, and the guard still removes the
 * non-finite rate from the output. */
static void test_numeric_guard_pointing(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-08, FSW-EST-01, FSW-MODE-04");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.estimator = ADCS_EST_RAW;
    adcs_fsw_out_t o = run_to(&p, 60, adcs_test_rot_x(0.5));
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    g_s.w_BN_B_meas.v[0] = adcs_r(NAN);
    o = step_k(61, adcs_test_rot_x(0.5), ADCS_OK);
    assert_int_equal(o.fault_flags, ADCS_FAULT_EST_DIVERGED);
    assert_int_equal(o.mode, ADCS_MODE_STANDBY);
    assert_int_equal(o.mode_reason, ADCS_REASON_NUMERIC);
    assert_int_equal(o.mode_since_utime_us, 610000);
    assert_int_equal(o.mode_transition_count, 2);
    assert_int_equal(o.est_initialized, 0);
    assert_int_equal(o.step, 61);
    assert_int_equal(o.utime_us, 610000);
    assert_out_safe_zero(&o);
    ADCS_ASSERT_NEAR(o.q_BN_est.q[3], 1.0, 0.0);
    for (int k = 62; k < 100; ++k) {
        o = step_k(k, adcs_test_rot_x(0.5), ADCS_OK);
        assert_int_equal(o.fault_flags, ADCS_FAULT_EST_DIVERGED);
        assert_int_equal(o.mode, ADCS_MODE_STANDBY);
        assert_int_equal(o.mode_reason, ADCS_REASON_NUMERIC);
        assert_out_safe_zero(&o);
    }
    o = step_k(100, adcs_test_rot_x(0.5), ADCS_OK);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(o.mode_reason, ADCS_REASON_EST_READY);
    assert_int_equal(o.fault_flags, 0);
    adcs_test_assert_out_finite(&o);
    assert_true(adcs_to_double(o.torque_body_Nm.v[0]) < 0.0); /* restoring about +x */

    p.estimator = ADCS_EST_EKF;
    o = run_to(&p, 60, adcs_test_rot_x(0.5));
    g_s.w_BN_B_meas.v[0] = adcs_r(NAN);
    o = step_k(61, adcs_test_rot_x(0.5), ADCS_OK);
    assert_int_equal(o.fault_flags, ADCS_FAULT_EST_DIVERGED);
    assert_int_equal(o.mode, ADCS_MODE_STANDBY);
    assert_int_equal(o.mode_reason, ADCS_REASON_EST_LOST);
    assert_int_equal(o.est_reinit_count, 1);
    assert_out_safe_zero(&o);
    for (int i = 0; i < 3; ++i) { ADCS_ASSERT_NEAR(o.w_BN_B_est.v[i], 0.0, 0.0); }
}

/* The guard in STANDBY (no transition to log: mode and reason stay), and for the raw estimator: a hit held
 * rate makes every output non-finite until the next accepted sample replaces it. */
static void test_numeric_guard_standby(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-08, FSW-EST-01");
    adcs_fsw_params_t p = adcs_test_uys1();
    fsw_init(&p);
    p.estimator = ADCS_EST_RAW;
    fsw_init(&p);
    adcs_fsw_out_t o;
    g_s.w_BN_B_meas.v[1] = adcs_r(NAN); /* before any sample: STANDBY */
    adcs_fsw_in_t in = adcs_test_good_in(1, adcs_quat_identity());
    in.st_sample_utime_us = -10000; /* no sample yet: a tag older than any step, status not valid */
    in.st_status = 2;
    assert_int_equal(step_in(&in, &o), ADCS_E_INPUT);
    assert_int_equal(o.fault_flags, ADCS_FAULT_EST_DIVERGED | ADCS_FAULT_ST_INVALID);
    assert_int_equal(o.mode, ADCS_MODE_STANDBY);
    assert_int_equal(o.mode_reason, ADCS_REASON_INIT);
    assert_int_equal(o.mode_transition_count, 0);
    assert_out_safe_zero(&o);
    o = step_k(50, adcs_test_rot_x(0.5), ADCS_OK); /* accepted sample: the held rate is replaced */
    assert_int_equal(o.fault_flags, 0);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    adcs_test_assert_out_finite(&o);
}

/* POINTING -> RATE_DAMPING (a sample above rd_enter) with u = -rd_gain J w clamped to 2 mNm, then back to
 * POINTING (REASON_RATE_LOW) after rd_dwell below rd_exit. */
static void test_pointing_to_rate_damping(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MODE-02, FSW-MODE-04");
    adcs_fsw_params_t p = adcs_test_uys1();
    adcs_fsw_out_t o = run_to(&p, 60, adcs_quat_identity());
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    adcs_fsw_in_t in = adcs_test_good_in(100, adcs_quat_identity());
    in.st_w_BN_B.v[2] = adcs_r(0.4);    /* 0.4 rad/s > rd_enter 0.349 */
    in.st_w_BN_B.v[0] = adcs_r(-0.01);  /* unsaturated: 0.5 * 0.1521 * 0.01 = 0.76 mNm */
    assert_int_equal(step_in(&in, &o), ADCS_OK);
    assert_int_equal(o.mode, ADCS_MODE_RATE_DAMPING);
    assert_int_equal(o.mode_reason, ADCS_REASON_RATE_HIGH);
    assert_int_equal(o.mode_since_utime_us, 1000000);
    assert_int_equal(o.mode_transition_count, 2);
    assert_int_equal(o.controller, ADCS_CTRL_RATE_DAMPING);
    ADCS_ASSERT_NEAR(o.torque_body_Nm.v[0], 0.5 * 0.1521 * 0.01, 0.5 * 0.1521 * 0.01 * 10.0 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(o.torque_body_Nm.v[1], 0.0, 0.0);
    ADCS_ASSERT_NEAR(o.torque_body_Nm.v[2], -2.0e-3, 2.0e-3 * ADCS_TEST_EPS); /* 0.5 * 0.0375 * 0.4 = 7.5 mNm */
    assert_int_equal(o.ctrl_sat_count, 1);
    assert_int_equal(o.fault_flags, 0);
    /* rate zero from the next sample on: 5 s below rd_exit, then POINTING */
    int back = -1;
    for (int k = 101; k <= 800 && back < 0; ++k) {
        o = step_k(k, adcs_quat_identity(), ADCS_OK);
        if (o.mode == ADCS_MODE_POINTING) {
            back = k;
        }
    }
    /* |w| < rd_exit from the sample at step 150 (1.5 s): dwell 5 s -> step 650 */
    assert_int_equal(back, 650);
    assert_int_equal(o.mode_reason, ADCS_REASON_RATE_LOW);
    assert_int_equal(o.mode_transition_count, 3);
}

/* Gyro installed (EKF on the gyro rate): a bad status, a non-finite or an out-of-range sample is rejected with
 * its reason, FAULT_GYRO_INVALID and ADCS_E_INPUT; the last good gyro rate is held for the controller. */
static void test_gyro_rejection(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-09");
    for (int c = 0; c < 3; ++c) {
        adcs_fsw_params_t p = adcs_test_uys1();
        p.gyro = 1;
        fsw_init(&p);
        adcs_fsw_out_t o;
        adcs_fsw_in_t in = adcs_test_good_in(50, adcs_quat_identity());
        in.gyro_w_B.v[0] = adcs_r(1.0e-3); /* k_d J w below the 2 mNm clip */
        in.gyro_w_B.v[2] = adcs_r(-2.0e-3);
        assert_int_equal(step_in(&in, &o), ADCS_OK);
        ADCS_ASSERT_NEAR(o.w_BN_B_est.v[2], in.gyro_w_B.v[2], 0.0);
        const adcs_vec3_t good = in.gyro_w_B;
        in = adcs_test_good_in(51, adcs_quat_identity());
        adcs_reject_t why;
        if (c == 0) {
            in.gyro_status = 1;
            why = ADCS_REJECT_STATUS;
        } else if (c == 1) {
            in.gyro_w_B.v[1] = adcs_r(NAN);
            why = ADCS_REJECT_NONFINITE;
        } else {
            in.gyro_w_B.v[1] = adcs_r(-0.6); /* |w| > w_meas_max 0.5 */
            why = ADCS_REJECT_RANGE;
        }
        assert_int_equal(step_in(&in, &o), ADCS_E_INPUT);
        assert_int_equal(o.fault_flags, ADCS_FAULT_GYRO_INVALID);
        for (int r = 0; r < ADCS_REJECT_SLOTS; ++r) {
            assert_int_equal(o.input_reject_count[r], (r == (int)why) ? 1 : 0);
        }
        for (int i = 0; i < 3; ++i) { ADCS_ASSERT_NEAR(o.w_BN_B_est.v[i], good.v[i], 0.0); } /* held */
        assert_int_equal(o.mode, ADCS_MODE_POINTING);
        adcs_test_assert_out_finite(&o);
    }
}

/* h_max below 2 torque_max dt: no |h| is safe (h_safe = -1), so every wheel goes through the momentum limit
 * every step; at h = 0 the 2 mNm command stays (room 3 mNm), at h = 25 uNms it is cut to the room
 * (30 - 25) uNms / 10 ms = 0.5 mNm and counted. */
static void test_wheels_without_h_safe(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-03, FSW-WHL-04");
    adcs_fsw_params_t p = adcs_test_uys1();
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { p.wheels.h_max_Nms[j] = adcs_r(30.0e-6); }
    fsw_init(&p);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { ADCS_ASSERT_NEAR(g_s.wheels.h_safe_Nms[j], -1.0, 0.0); }
    adcs_fsw_out_t o;
    adcs_fsw_in_t in = adcs_test_good_in(50, adcs_test_rot_x(10.0)); /* 26 mNm requested: clipped to 2 */
    assert_int_equal(step_in(&in, &o), ADCS_OK);
    ADCS_ASSERT_NEAR(o.torque_wheel_Nm[0], 2.0e-3, 2.0e-3 * ADCS_TEST_EPS);
    assert_int_equal(o.fault_flags, ADCS_FAULT_TORQUE_SAT);
    assert_int_equal(o.momentum_limit_count, 0);
    in = adcs_test_good_in(51, adcs_test_rot_x(10.0));
    g_h[0] = 25.0e-6;
    assert_int_equal(step_in(&in, &o), ADCS_OK);
    ADCS_ASSERT_NEAR(o.torque_wheel_Nm[0], 0.5e-3, 0.5e-3 * 1e3 * ADCS_TEST_EPS);
    assert_int_equal(o.fault_flags, ADCS_FAULT_TORQUE_SAT | ADCS_FAULT_MOMENTUM_SAT);
    assert_int_equal(o.momentum_limit_count, 1);
    assert_int_equal(o.torque_clip_count, 2);
}

/* A table activated in flight that changes the usable wheels: in POINTING the mode the new actuation allows
 * follows at once (UNDERACTUATED about z, REASON_WHEEL_FAILED), and back to POINTING when the wheel returns;
 * in STANDBY nothing is logged. */
static void test_table_changes_actuation(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-03, FSW-MODE-04");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.controller = ADCS_CTRL_UNDERACTUATED; /* a 3-axis law refuses a table whose wheels span a plane */
    p.ua_axis = 2;
    adcs_fsw_params_t no_z = p;
    no_z.wheels.enabled[2] = 0;
    const adcs_table_id_t id2 = {2, 0x2222U};
    const adcs_table_id_t id3 = {3, 0x3333U};
    adcs_table_diag_t d;
    /* STANDBY: the axis changes, no transition */
    fsw_init(&p);
    assert_int_equal(adcs_fsw_table_load(&g_s, &no_z, &id2, &d), ADCS_OK);
    assert_int_equal(g_s.ua_axis, 2);
    assert_int_equal(g_s.mode_transitions, 0);
    /* POINTING -> UNDERACTUATED -> POINTING */
    adcs_fsw_out_t o = run_to(&p, 60, adcs_test_rot_x(1.0));
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(adcs_fsw_table_load(&g_s, &no_z, &id2, &d), ADCS_OK);
    o = step_k(61, adcs_test_rot_x(1.0), ADCS_OK);
    assert_int_equal(o.mode, ADCS_MODE_UNDERACTUATED);
    assert_int_equal(o.mode_reason, ADCS_REASON_WHEEL_FAILED);
    assert_int_equal(o.mode_since_utime_us, 600000); /* the time of the last step before the load */
    assert_int_equal(o.ua_axis, 2);
    assert_int_equal(o.controller, ADCS_CTRL_UNDERACTUATED);
    assert_int_equal(o.wheel_enabled[2], 0);
    ADCS_ASSERT_NEAR(o.torque_wheel_Nm[2], 0.0, 0.0);
    assert_int_equal(o.table_version, 2);
    assert_int_equal(adcs_fsw_table_load(&g_s, &p, &id3, &d), ADCS_OK);
    o = step_k(62, adcs_test_rot_x(1.0), ADCS_OK);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(o.mode_reason, ADCS_REASON_WHEEL_FAILED);
    assert_int_equal(o.mode_transition_count, 3);
    assert_int_equal(o.controller, ADCS_CTRL_UNDERACTUATED); /* the selected law, about the configured axis */
    assert_int_equal(o.ua_axis, -1);
    assert_int_equal(o.table_load_count, 2);
}

/* Two wheels configured (x, y: UNDERACTUATED about z), then FDIR declares x failed: one wheel cannot hold the
 * underactuated law, the mode becomes RATE_DAMPING (REASON_WHEEL_FAILED) and stays there however long the rate
 * is low (no mode the remaining actuation allows but damping); the failed wheel is never commanded again. */
static void test_rate_damping_with_no_pointing_left(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-FDIR-03, FSW-MODE-02, FSW-MODE-04");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.controller = ADCS_CTRL_UNDERACTUATED;
    p.ua_axis = 2;
    p.wheels.enabled[2] = 0;
    fsw_init(&p);
    adcs_fsw_out_t o = step_k(0, adcs_test_rot_x(5.0), ADCS_OK);
    assert_int_equal(o.mode, ADCS_MODE_UNDERACTUATED);
    assert_int_equal(o.mode_reason, ADCS_REASON_WHEEL_FAILED);
    g_stuck[0] = 1;
    int failed_at = -1;
    for (int k = 1; k <= 1500; ++k) {
        o = step_k(k, adcs_test_rot_x(5.0), ADCS_OK);
        if ((failed_at < 0) && (o.wheel_failed[0] != 0)) {
            failed_at = k;
            assert_int_equal(o.mode, ADCS_MODE_RATE_DAMPING);
            assert_int_equal(o.mode_reason, ADCS_REASON_WHEEL_FAILED);
        }
        if (failed_at >= 0) {
            assert_int_equal(o.mode, ADCS_MODE_RATE_DAMPING);
            ADCS_ASSERT_NEAR(o.torque_wheel_Nm[0], 0.0, 0.0);
            assert_int_equal(o.wheel_enabled[0], 0);
            assert_true((o.fault_flags & ADCS_FAULT_WHEEL_FAILED) != 0);
        }
    }
    print_message("[record] %s wheel x stuck from step 1: failed at step %d\n", ADCS_VARIANT_NAME, failed_at);
    assert_true((failed_at > 50) && (failed_at < 200)); /* 2 mNm ignored: 0.57 s (FSW-FDIR-01) */
    assert_true((1500 - failed_at) * 10000 > 2 * 5000000); /* twice rd_dwell with |w| = 0 < rd_exit */
    assert_int_equal(o.mode_reason, ADCS_REASON_WHEEL_FAILED);
}

/* The robust PID law in POINTING: the FSW's torque is the law's own on the estimate (bit for bit, a fresh law
 * state stepped on the same input), the clamp counted in ctrl_sat_count. */
static void test_robust_pid_in_the_step(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-CTRL-04, FSW-CTRL-05");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.controller = ADCS_CTRL_ROBUST_PID;
    fsw_init(&p);
    adcs_fsw_out_t o = step_k(50, adcs_test_rot_x(5.0), ADCS_OK);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(o.controller, ADCS_CTRL_ROBUST_PID);
    adcs_ctrl_robust_state_t rs;
    adcs_ctrl_robust_init(&rs);
    adcs_ctrl_pd_in_t ci;
    ci.q_BN_est = o.q_BN_est;
    ci.w_BN_B_est = o.w_BN_B_est;
    ci.q_BN_ref = p.q_BN_ref;
    ci.w_BN_B_ref = p.w_BN_B_ref;
    adcs_ctrl_robust_out_t ro;
    (void)adcs_ctrl_robust_step(&g_s.params.robust_pid, &rs, &ci, &ro);
    for (int i = 0; i < 3; ++i) { assert_true(o.torque_body_Nm.v[i] == ro.torque_B.v[i]); }
    ADCS_ASSERT_NEAR(o.torque_body_Nm.v[0], -2.0e-3, 2.0e-3 * ADCS_TEST_EPS); /* 5 deg: clamped */
    assert_int_equal(o.ctrl_sat_count, 1);
}

/* RATE_DAMPING for a high rate, then the scrub finds the table changed: the reason becomes TABLE_CORRUPT
 * (safe mode) at the step of the discovery. */
static void test_table_corrupt_in_rate_damping(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-04, FSW-MODE-04");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.table_scrub_bytes = 4096; /* the whole table every step */
    fsw_init(&p);
    adcs_fsw_in_t in = adcs_test_good_in(50, adcs_quat_identity());
    in.st_w_BN_B.v[2] = adcs_r(0.4);
    adcs_fsw_out_t o;
    assert_int_equal(step_in(&in, &o), ADCS_OK);
    assert_int_equal(o.mode, ADCS_MODE_RATE_DAMPING);
    assert_int_equal(o.mode_reason, ADCS_REASON_RATE_HIGH);
    g_s.params.kd = adcs_r(2.6); /* an upset in the active table */
    in.utime_us += 10000;
    assert_int_equal(step_in(&in, &o), ADCS_OK);
    assert_int_equal(o.mode, ADCS_MODE_RATE_DAMPING);
    assert_int_equal(o.mode_reason, ADCS_REASON_TABLE_CORRUPT);
    assert_int_equal(o.fault_flags, ADCS_FAULT_TABLE_CORRUPT);
    assert_int_equal(o.mode_transition_count, 2);
}

/* The scrub's own position hit beyond the table: the pass restarts from byte 0 (no false corruption). The step
 * counter stops at INT64_MAX instead of wrapping. */
static void test_scrub_state_hit_and_step_counter_end(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-04, FSW-IN-08");
    adcs_fsw_params_t p = adcs_test_uys1();
    fsw_init(&p);
    g_s.tbl.scrub_pos = 0xFFFFFFF0U;
    g_s.tbl.scrub_crc = 0xDEADBEEFU;
    adcs_fsw_out_t o = step_k(50, adcs_quat_identity(), ADCS_OK);
    assert_int_equal(g_s.tbl.scrub_pos, (uint32_t)p.table_scrub_bytes);
    assert_int_equal(o.fault_flags, 0);
    g_s.step = INT64_MAX;
    o = step_k(51, adcs_quat_identity(), ADCS_OK);
    assert_true(o.step == INT64_MAX);
    assert_true(g_s.step == INT64_MAX);
}

/* Saturation is a fault. A valid table for a large body (J = 1e4 kg m^2 per axis, kd = 100 1/s: kd J = 1e6 N m s
 * fits Q23.40) and a valid sample at 9 rad/s (w_meas_max 10 rad/s): the PD torque kd J w_e = -9e6 N m is beyond
 * Q23.40 (|x| < 2^23 = 8388608), so in the fix variant the arithmetic saturates in the step. That step and every
 * step after it on the held 9 rad/s sample raise FAULT_NUM_SAT with the safe output (zero commands), the
 * estimator reset and STANDBY (REASON_NUM_SAT); the next sample at rest re-initialises the estimator, and the FSW
 * points again with no new saturation. f64 / f32 never raise the flag (count 0): the same sample puts them in
 * RATE_DAMPING with a clamped torque. */
static void test_saturation_is_a_fault(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-05, FSW-MODE-04");
    const double J = 1.0e4;  /* [kg m^2] */
    const double kd = 100.0; /* [1/s] */
    const double w = 9.0;    /* [rad/s] */
    adcs_fsw_params_t p = adcs_test_uys1();
    p.estimator = ADCS_EST_EKF;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) { p.J_B[r][c] = adcs_r((r == c) ? J : 0.0); }
    }
    p.kd = adcs_r(kd);
    p.w_meas_max_rad_s = adcs_r(10.0);
    assert_int_equal(adcs_fsw_params_validate(&p), ADCS_OK); /* a table the validation accepts */
    adcs_fsw_out_t o = run_to(&p, 99, adcs_quat_identity());
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(o.num_sat_count, 0); /* nothing saturates at rest */
    assert_int_equal(o.fault_flags & ADCS_FAULT_NUM_SAT, 0);
#if defined(ADCS_REAL_FIX)
    const int fix = 1; /* 9e6 N m is beyond Q23.40 */
#else
    const int fix = 0;
#endif
    adcs_fsw_in_t in;
    const int32_t side = ADCS_FAULT_TORQUE_SAT | ADCS_FAULT_MOMENTUM_SAT; /* the wheels' own limits, also allowed */
    int32_t sat_last = 0;
    for (int k = 100; k < 150; ++k) {
        in = adcs_test_good_in(k, adcs_quat_identity());
        in.st_w_BN_B.v[0] = adcs_r(w); /* the sample of step 100, re-sent until the next one */
        assert_int_equal(step_in(&in, &o), ADCS_OK);
        if (fix != 0) {
            assert_true((o.fault_flags & ADCS_FAULT_NUM_SAT) != 0);
            assert_int_equal(o.fault_flags & ~(side | ADCS_FAULT_NUM_SAT), 0);
            assert_true(o.num_sat_count > sat_last); /* new saturations in every such step */
            sat_last = o.num_sat_count;
            assert_int_equal(o.mode, ADCS_MODE_STANDBY);
            assert_int_equal(o.mode_reason, ADCS_REASON_NUM_SAT);
            assert_int_equal(o.mode_since_utime_us, 1000000);  /* logged once, at the first step */
            /* POINTING (step 0), RATE_DAMPING (the mode manager, step 100), STANDBY (the guard, same step) */
            assert_int_equal(o.mode_transition_count, 3);
            assert_int_equal(o.est_initialized, 0);
            assert_int_equal(o.controller, ADCS_CTRL_NONE);
            assert_out_safe_zero(&o);
            ADCS_ASSERT_NEAR(o.q_BN_est.q[3], 1.0, 0.0); /* estimate cleared */
            ADCS_ASSERT_NEAR(adcs_cov_to_double(o.P_diag[0]), 0.0, 0.0);
        } else {
            assert_int_equal(o.fault_flags & ADCS_FAULT_NUM_SAT, 0);
            assert_int_equal(o.num_sat_count, 0);
            assert_int_equal(o.mode, ADCS_MODE_RATE_DAMPING);
            assert_int_equal(o.mode_reason, ADCS_REASON_RATE_HIGH);
            assert_int_equal(o.est_initialized, 1);
            /* u = -rd_gain J w clamped to the smallest wheel limit: non-zero, restoring about x */
            assert_true(adcs_to_double(o.torque_body_Nm.v[0]) < 0.0);
            adcs_test_assert_out_finite(&o);
        }
    }
    /* the next sample at rest: no new saturation, the estimator starts from it */
    o = step_k(150, adcs_quat_identity(), ADCS_OK);
    assert_int_equal(o.fault_flags & ADCS_FAULT_NUM_SAT, 0);
    assert_int_equal(o.num_sat_count, sat_last);
    assert_int_equal(o.est_initialized, 1);
    adcs_test_assert_out_finite(&o);
    if (fix != 0) {
        assert_int_equal(o.mode, ADCS_MODE_POINTING);
        assert_int_equal(o.mode_reason, ADCS_REASON_EST_READY);
        assert_int_equal(o.mode_transition_count, 4);
        assert_int_equal(o.fault_flags, 0);
        assert_int_equal(o.controller, ADCS_CTRL_PD_EMPIRICAL);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ekf_lost_between_samples),
        cmocka_unit_test(test_ekf_not_positive_definite_at_sample),
        cmocka_unit_test(test_ekf_degenerate_update),
        cmocka_unit_test(test_mekf_numeric_faults),
        cmocka_unit_test(test_numeric_guard_pointing),
        cmocka_unit_test(test_numeric_guard_standby),
        cmocka_unit_test(test_pointing_to_rate_damping),
        cmocka_unit_test(test_gyro_rejection),
        cmocka_unit_test(test_wheels_without_h_safe),
        cmocka_unit_test(test_table_changes_actuation),
        cmocka_unit_test(test_rate_damping_with_no_pointing_left),
        cmocka_unit_test(test_robust_pid_in_the_step),
        cmocka_unit_test(test_table_corrupt_in_rate_damping),
        cmocka_unit_test(test_scrub_state_hit_and_step_counter_end),
        cmocka_unit_test(test_saturation_is_a_fault),
    };
    return cmocka_run_group_tests_name("adcs_fsw_faults_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
