/**
 * @file test_adcs_fsw.c
 * @brief adcs_fsw_init parameter validation (one failure at a time), adcs_fsw_step modes, every input
 *        rejection path, finite outputs. Uses the UYS-1 table (fsw/cfg/adcs_cfg_uys1).
 */
#include "adcs_test.h"
#include "adcs_test_fsw.h"
#include "adcs/adcs_fsw.h"
#include "adcs_cfg_uys1.h"

static void test_uys1_table_valid(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01, FSW-PARAM-02");
    adcs_fsw_params_t p = adcs_test_uys1();
    adcs_fsw_state_t s;
    assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
    ADCS_ASSERT_NEAR(s.params.J_B[0][0], 0.1521, ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(s.params.J_B[2][2], 0.0375, ADCS_TEST_EPS);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        ADCS_ASSERT_NEAR(s.params.wheels.torque_max_Nm[j], 2e-3, 2e-3 * ADCS_TEST_EPS);
        ADCS_ASSERT_NEAR(s.params.wheels.h_max_Nms[j], 30e-3, 30e-3 * ADCS_TEST_EPS);
    }
    assert_int_equal(s.params.robust_pd.integral, 0); /* derived from the law */
    assert_int_equal(s.params.robust_pid.integral, 1);
    ADCS_ASSERT_NEAR(s.params.robust_pid.u_max_Nm, 2e-3, 2e-3 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(adcs_cov_to_double(s.params.ekf.R_diag[3]), 1.1458e-11, ADCS_TEST_PICK(1.1458e-11 * ADCS_TEST_EPS, 1.1458e-11 * ADCS_TEST_EPS, 1e-19)); /* fix: 1 LSB of the cov format is 5.4e-20 */
    ADCS_ASSERT_NEAR(s.pd.kd, 2.5, 0.0);
    assert_int_equal(s.params.ekf.form, ADCS_EKF_FORM_TANGENT);
    p.estimator = ADCS_EST_EKF_AS_PUBLISHED;
    assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
    assert_int_equal(s.params.ekf.form, ADCS_EKF_FORM_AS_PUBLISHED);
    assert_int_equal(adcs_fsw_init(NULL, &p), ADCS_E_NULL);
    assert_int_equal(adcs_fsw_init(&s, NULL), ADCS_E_NULL);
}

/* One invalid entry at a time: init must refuse it and leave the FSW not runnable. */
static void test_param_failures_one_by_one(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01");
    enum { N_CASES = 36 };
    for (int c = 0; c < N_CASES; ++c) {
        adcs_fsw_params_t p = adcs_test_uys1();
        switch (c) {
        case 0: p.dt_s = adcs_r(0.0); break;
        case 1: p.dt_s = adcs_r(NAN); break;
        case 2: p.J_B[1][1] = adcs_r(-0.1); break;                          /* not positive definite */
        case 3: p.J_B[0][1] = adcs_r(0.2); p.J_B[1][0] = adcs_r(0.2); break;  /* indefinite: 0.2 > 0.1521 */
        case 4: p.J_B[0][2] = adcs_r(0.01); break;                           /* not symmetric */
        case 5: p.J_B[2][2] = adcs_r(INFINITY); break;
        case 6: p.estimator = 7; break;
        case 7: p.controller = ADCS_CTRL_RATE_DAMPING; break;                /* a mode law, not selectable */
        case 8: p.kp = adcs_r(-1.0); break;
        case 9: p.kd = adcs_r(NAN); break;
        case 10: p.q_BN_ref.q[3] = adcs_r(0.9); break;                       /* not unit */
        case 11: p.w_BN_B_ref.v[1] = adcs_r(1.0); break;                     /* beyond w_meas_max 0.5 */
        case 12: p.ekf.R_diag[3] = adcs_cov_r(0.0); break;
        case 13: p.ekf.Q_diag[0] = adcs_cov_r(-1e-12); break;
        case 14: p.ekf.gate_nis = adcs_r(0.0); break;
        case 15: p.ekf.max_consecutive_rejects = 0; break;
        case 16: p.ekf.P0_diag[2] = adcs_cov_r(NAN); break;
        case 17: p.wheels.n_wheels = 0; break;
        case 18: p.wheels.axis_B[0].v[1] = adcs_r(0.5); break;               /* not unit */
        case 19: p.wheels.torque_max_Nm[1] = adcs_r(-2e-3); break;
        case 20: p.wheels.h_max_Nms[2] = adcs_r(0.0); break;
        case 21: p.wheels.enabled[0] = 0; p.wheels.enabled[1] = 0; p.wheels.enabled[2] = 0; break;
        case 22: p.q_unit_tol = adcs_r(0.5); break;
        case 23: p.w_meas_max_rad_s = adcs_r(0.0); break;
        case 24: p.h_meas_max_Nms = adcs_r(10e-3); break;                    /* below h_max */
        case 25: p.st_outage_us = 0; break;
        case 26: p.robust_pd.Kp1[0][1] = adcs_hgain_r(5.0e6); p.robust_pd.Kp1[1][0] = adcs_hgain_r(5.0e6); break; /* indefinite */
        case 27: p.robust_pid.ki = adcs_r(0.0); break;                       /* (3.21) k_i > 0 */
        case 28: p.robust_pd.b2 = adcs_r(0.0); break;
        case 29: p.ua.law = 3; break;
        case 30: p.ua.g = adcs_r(NAN); break;
        case 31: p.ua_axis = 3; break;
        case 32: p.rd_exit_rad_s = p.rd_enter_rad_s; break;                  /* no hysteresis */
        case 33: p.fdir.n_persist = 0; break;
        case 34: p.st_fallback_us = p.st_outage_us - 1; break;
        default: p.wheels.limit_mode = 2; break;                             /* neither clip nor scale */
        }
        adcs_fsw_state_t s;
        adcs_fsw_out_t o;
        if (adcs_fsw_init(&s, &p) != ADCS_E_PARAM) {
            fail_msg("parameter case %d was accepted", c);
        }
        adcs_fsw_in_t in = adcs_test_good_in(0, adcs_quat_identity());
        assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_E_STATE);
        assert_true(adcs_to_double(o.torque_wheel_Nm[0]) == 0.0);
    }
}

/* STANDBY with zero torque until the first valid sample initialises the estimator; then POINTING with a
 * restoring command, for each estimator choice. */
static void test_standby_then_pointing(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MODE-01");
    const int32_t est[3] = {ADCS_EST_RAW, ADCS_EST_EKF, ADCS_EST_EKF_AS_PUBLISHED};
    for (int e = 0; e < 3; ++e) {
        adcs_fsw_params_t p = adcs_test_uys1();
        p.estimator = est[e];
        adcs_fsw_state_t s;
        adcs_fsw_out_t o;
        assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
        adcs_fsw_in_t in = adcs_test_good_in(1, adcs_test_rot_x(1.0));
        in.st_status = 2; /* no solution yet */
        assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_E_INPUT);
        assert_int_equal(o.mode, ADCS_MODE_STANDBY);
        assert_int_equal(o.est_initialized, 0);
        for (int j = 0; j < 4; ++j) { assert_true(adcs_to_double(o.torque_wheel_Nm[j]) == 0.0); }
        in = adcs_test_good_in(50, adcs_test_rot_x(1.0));
        assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
        assert_int_equal(o.mode, ADCS_MODE_POINTING);
        assert_int_equal(o.est_initialized, 1);
        assert_int_equal(o.estimator, est[e]);
        assert_int_equal(o.controller, ADCS_CTRL_PD_EMPIRICAL);
        assert_int_equal(o.n_state, (est[e] == ADCS_EST_RAW) ? 0 : 4);
        /* +1 deg about x: restoring body torque -kp J1 sin(1 deg); wheel motor torque the opposite */
        const double u = -0.1521 * sin(ADCS_TEST_PI / 180.0);
        ADCS_ASSERT_NEAR(o.torque_body_Nm.v[0], u, 1e-4 * fabs(u));
        ADCS_ASSERT_NEAR(o.torque_wheel_Nm[0], -u > 2e-3 ? 2e-3 : -u, 1e-4 * fabs(u));
        ADCS_ASSERT_NEAR(o.err_B_deg.v[0], -1.0, 1e-3);
        ADCS_ASSERT_NEAR(o.err_angle_deg, 1.0, 1e-3);
        assert_int_equal(o.wheel_enabled[0], 1);
        assert_int_equal(o.wheel_enabled[3], 0);
        assert_int_equal(o.n_wheels, 3);
        adcs_test_assert_out_finite(&o);
    }
}

/* Runs one good initial step, then a bad input; checks the reason counter, fault bit and output. */
static void check_rejection(adcs_fsw_in_t bad, adcs_reject_t why, int32_t fault, int same_tag_second)
{
    adcs_fsw_params_t p = adcs_test_uys1();
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
    adcs_fsw_in_t in = adcs_test_good_in(50, adcs_quat_identity());
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
    const int32_t before = o.input_reject_count[why];
    assert_int_equal(adcs_fsw_step(&s, &bad, &o), ADCS_E_INPUT);
    assert_int_equal(o.input_reject_count[why], before + 1);
    assert_true((o.fault_flags & fault) != 0);
    adcs_test_assert_out_finite(&o);
    if (same_tag_second != 0) {
        /* re-sent unchanged: counted once only (no new sample) */
        bad.utime_us += 10000;
        (void)adcs_fsw_step(&s, &bad, &o);
        assert_int_equal(o.input_reject_count[why], before + 1);
    }
    int32_t total = 0;
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) { total += o.input_reject_count[i]; }
    assert_int_equal(total, before + 1);
}

static void test_reject_star_tracker(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-01, FSW-IN-02, FSW-IN-03, FSW-IN-04, FSW-IN-05");
    adcs_fsw_in_t in = adcs_test_good_in(100, adcs_quat_identity());
    in.st_q_BN.q[1] = adcs_r(NAN);
    check_rejection(in, ADCS_REJECT_NONFINITE, ADCS_FAULT_ST_INVALID, 1);
    in = adcs_test_good_in(100, adcs_quat_identity());
    in.st_w_BN_B.v[2] = adcs_r(INFINITY);
    check_rejection(in, ADCS_REJECT_NONFINITE, ADCS_FAULT_ST_INVALID, 1);
    in = adcs_test_good_in(100, adcs_quat_identity());
    in.st_q_BN.q[3] = adcs_r(1.01); /* |q| - 1 = 0.01 > 1e-3 */
    check_rejection(in, ADCS_REJECT_NOT_UNIT, ADCS_FAULT_ST_INVALID, 1);
    in = adcs_test_good_in(100, adcs_quat_identity());
    in.st_status = 1; /* sun blind */
    check_rejection(in, ADCS_REJECT_STATUS, ADCS_FAULT_ST_INVALID, 1);
    in = adcs_test_good_in(100, adcs_quat_identity());
    in.st_w_BN_B.v[0] = adcs_r(0.6); /* > 0.5 rad/s */
    check_rejection(in, ADCS_REJECT_RANGE, ADCS_FAULT_ST_INVALID, 1);
    in = adcs_test_good_in(100, adcs_quat_identity());
    in.st_sample_utime_us = in.utime_us + 1; /* sample from the future */
    check_rejection(in, ADCS_REJECT_FUTURE, ADCS_FAULT_ST_INVALID, 0);
    in = adcs_test_good_in(100, adcs_quat_identity());
    in.st_sample_utime_us = 0; /* older than the accepted 500000 us sample: time going backwards */
    check_rejection(in, ADCS_REJECT_NONMONOTONIC, ADCS_FAULT_ST_INVALID, 0);
}

static void test_reject_step_time_backwards(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-03");
    adcs_fsw_in_t in = adcs_test_good_in(40, adcs_quat_identity()); /* step time 400000 < 500000 */
    in.st_sample_utime_us = 0;
    check_rejection(in, ADCS_REJECT_STALE, ADCS_FAULT_ST_INVALID, 0);
}

/* An unchanged time tag is "no new sample": not a fault, nothing counted, the EKF only propagates. */
static void test_unchanged_tag_is_not_a_fault(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-03, FSW-EKF-03");
    adcs_fsw_params_t p = adcs_test_uys1();
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
    adcs_fsw_in_t in = adcs_test_good_in(50, adcs_quat_identity());
    (void)adcs_fsw_step(&s, &in, &o);
    const double p0 = adcs_cov_to_double(o.P_diag[0]);
    for (int k = 51; k < 60; ++k) {
        in = adcs_test_good_in(k, adcs_test_rot_x(3.0)); /* same tag 500000, different content: ignored */
        assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
        assert_int_equal(o.fault_flags, 0);
    }
    ADCS_ASSERT_NEAR(o.q_BN_est.q[0], 0.0, 0.0);
    ADCS_ASSERT_NEAR(adcs_cov_to_double(o.P_diag[0]), p0 + 9.0 * 1.3538e-12, 1e-3 * 1.3538e-12 + p0 * ADCS_TEST_EPS * 10.0);
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) { assert_int_equal(o.input_reject_count[i], 0); }
    assert_int_equal(o.step, 9);
}

static void test_reject_tach(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-06");
    adcs_fsw_in_t in = adcs_test_good_in(51, adcs_quat_identity());
    in.tach_status[1] = 1; /* no data */
    check_rejection(in, ADCS_REJECT_STATUS, ADCS_FAULT_TACH_INVALID, 0);
    in = adcs_test_good_in(51, adcs_quat_identity());
    in.tach_h_Nms[2] = adcs_r(NAN);
    check_rejection(in, ADCS_REJECT_NONFINITE, ADCS_FAULT_TACH_INVALID, 0);
    in = adcs_test_good_in(51, adcs_quat_identity());
    in.tach_h_Nms[0] = adcs_r(-0.05); /* beyond 36 mNms plausibility */
    check_rejection(in, ADCS_REJECT_RANGE, ADCS_FAULT_TACH_INVALID, 0);
    /* the 4th tach slot is not installed on UYS-1: garbage there is ignored */
    adcs_fsw_params_t p = adcs_test_uys1();
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
    in = adcs_test_good_in(50, adcs_quat_identity());
    in.tach_h_Nms[3] = adcs_r(NAN);
    in.tach_status[3] = 1;
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
    assert_int_equal(o.fault_flags, 0);
}

/* Momentum near the limit is refused by the step (tach held), saturation bits and counters propagate. */
static void test_saturation_reported(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-04");
    adcs_fsw_params_t p = adcs_test_uys1();
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
    adcs_fsw_in_t in = adcs_test_good_in(50, adcs_test_rot_x(10.0)); /* kp J1 sin 10 deg = 26 mNm: clipped to 2 */
    in.tach_h_Nms[0] = adcs_r(29.995e-3);            /* wheel x: only 0.5 mNm of room */
    (void)adcs_fsw_step(&s, &in, &o);
    assert_true((o.fault_flags & ADCS_FAULT_TORQUE_SAT) != 0);
    assert_true((o.fault_flags & ADCS_FAULT_MOMENTUM_SAT) != 0);
    assert_int_equal(o.torque_clip_count, 1);
    assert_int_equal(o.momentum_limit_count, 1);
    ADCS_ASSERT_NEAR(o.torque_wheel_Nm[0], 0.5e-3, 1e-6);
}

/* Outage: no accepted sample for more than 2 s raises FAULT_ST_OUTAGE; the EKF keeps propagating. */
static void test_outage_flag(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-07");
    adcs_fsw_params_t p = adcs_test_uys1();
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
    adcs_fsw_in_t in = adcs_test_good_in(50, adcs_quat_identity());
    (void)adcs_fsw_step(&s, &in, &o);
    for (int k = 51; k <= 251; ++k) {
        in = adcs_test_good_in(50, adcs_quat_identity());
        in.utime_us = (int64_t)k * 10000;
        (void)adcs_fsw_step(&s, &in, &o);
        assert_int_equal((o.fault_flags & ADCS_FAULT_ST_OUTAGE) != 0, (k > 250) ? 1 : 0);
    }
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
}

/* Closed loop on a rigid body about x (J1 w' = u, exact per-step integration, truth fed back through a
 * 2 Hz star tracker): from 2 deg the PD + EKF brings the error below 0.05 deg in 60 s, outputs finite. */
static void test_closed_loop_single_axis(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MODE-01, FSW-CTRL-02");
    adcs_fsw_params_t p = adcs_test_uys1();
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
    double th = 2.0 * ADCS_TEST_PI / 180.0;
    double w = 0.0;
    double h = 0.0;
    for (int k = 0; k < 6000; ++k) {
        adcs_fsw_in_t in = adcs_test_good_in(k, adcs_test_rot_x(th * 180.0 / ADCS_TEST_PI));
        if ((k % 50) == 0) {
            in.st_q_BN = adcs_test_rot_x(th * 180.0 / ADCS_TEST_PI);
            in.st_w_BN_B.v[0] = adcs_r(w);
        } else {
            in.st_q_BN = adcs_test_rot_x(0.0); /* content of a re-sent (same tag) sample is ignored */
        }
        in.tach_h_Nms[0] = adcs_r(h);
        (void)adcs_fsw_step(&s, &in, &o);
        adcs_test_assert_out_finite(&o);
        const double tau = adcs_to_double(o.torque_wheel_Nm[0]);
        const double u = -tau; /* body gets the opposite of the motor torque */
        th += w * 0.01 + 0.5 * (u / 0.1521) * 1e-4;
        w += (u / 0.1521) * 0.01;
        h += tau * 0.01;
    }
    print_message("[record] %s closed loop x: final error %.3e deg, rate %.3e rad/s, h %.3e Nms\n",
                  ADCS_VARIANT_NAME, th * 180.0 / ADCS_TEST_PI, w, h);
    ADCS_ASSERT_NEAR(th * 180.0 / ADCS_TEST_PI, 0.0, 0.05);
}

/* The estimator's own output for the step just run: the estimator state before the step, stepped again on the
 * inputs the FSW gave it (the validated sample in the state, the torque applied over the last period). */
static void own_estimate(const adcs_fsw_state_t *s, const adcs_ekf_state_t *ekf0, const adcs_mekf_state_t *mekf0,
                         adcs_vec3_t u_applied, int32_t meas_new, adcs_real_t *nis, int32_t *gated,
                         int32_t *rejected)
{
    if (s->params.estimator == ADCS_EST_MEKF) {
        static adcs_mekf_state_t m;
        adcs_mekf_in_t in;
        adcs_mekf_out_t out;
        m = *mekf0;
        in.u_B = u_applied;
        in.h_B = adcs_v3_zero();
        for (int j = 0; j < s->params.wheels.n_wheels; ++j) {
            in.h_B = adcs_v3_add(in.h_B, adcs_v3_scale(s->params.wheels.axis_B[j], s->h_Nms[j]));
        }
        in.w_gyro = s->w_gyro;
        in.gyro_valid = s->gyro_ok;
        in.q_BN_meas = s->q_BN_meas;
        in.w_BN_B_meas = s->w_BN_B_meas;
        in.meas_new = meas_new;
        (void)adcs_mekf_step(&s->params.mekf, &m, &in, &out);
        *nis = out.nis;
        *gated = out.gated;
        *rejected = out.rejected;
        return;
    }
    adcs_ekf_state_t e = *ekf0;
    adcs_ekf_in_t in;
    adcs_ekf_out_t out;
    in.w_BN_B = s->w_BN_B_meas;
    in.q_BN_meas = s->q_BN_meas;
    in.meas_new = meas_new;
    (void)adcs_ekf_step(&s->params.ekf, &e, &in, &out);
    *nis = out.nis;
    *gated = out.gated;
    *rejected = out.rejected;
}

/* The NIS of each step's sample in the output: the estimator's own, with its degrees of freedom and the gate's
 * decision; 0 and dof 0 without a gated sample (initialisation, propagation only, the raw estimator). */
static void run_nis(int32_t estimator, int32_t dof)
{
    static adcs_fsw_state_t s;
    static adcs_ekf_state_t ekf0;
    static adcs_mekf_state_t mekf0;
    adcs_fsw_params_t p = adcs_test_uys1();
    p.estimator = estimator;
    p.q_BN_ref = adcs_test_rot_x(1.0); /* (almost) no torque: the held zero rate stays consistent with the MEKF's */
    assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
    int updates = 0;
    int rejects = 0;
    for (int k = 0; k <= 250; ++k) {
        /* about 1 deg about x, moving (so that each innovation is not zero); an outlier 30 deg off at 150 */
        const double deg = 1.0 + 0.0002 * (double)(k - (k % 50));
        adcs_fsw_in_t in = adcs_test_good_in(k, adcs_test_rot_x((k >= 150 && k < 200) ? deg + 30.0 : deg));
        ekf0 = s.ekf;
        mekf0 = s.mekf;
        const adcs_vec3_t u_applied = s.u_prev_B;
        const int32_t meas_new = (k % 50 == 0) ? 1 : 0;
        adcs_fsw_out_t o;
        assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
        adcs_real_t nis = adcs_r(0.0);
        int32_t gated = 0;
        int32_t rejected = 0;
        if (estimator != ADCS_EST_RAW) {
            own_estimate(&s, &ekf0, &mekf0, u_applied, meas_new, &nis, &gated, &rejected);
        }
        if (gated != 0) {
            assert_true(o.nis == nis); /* bit for bit: the same computation */
            assert_true(adcs_to_double(o.nis) > 0.0);
            assert_int_equal(o.nis_dof, dof);
            assert_int_equal(o.nis_rejected, rejected);
            updates += (rejected == 0) ? 1 : 0;
            rejects += rejected;
        } else {
            assert_true(adcs_to_double(o.nis) == 0.0);
            assert_int_equal(o.nis_dof, 0);
            assert_int_equal(o.nis_rejected, 0);
        }
        if ((estimator != ADCS_EST_RAW) && (k > 0) && (k % 50 == 0)) {
            assert_int_equal(gated, 1); /* every sample after the first goes through the gate */
        } else {
            assert_int_equal(gated, 0); /* initialisation, propagation only, raw */
        }
        if (k == 150 && estimator != ADCS_EST_RAW) {
            print_message("estimator %d: outlier NIS %.6g (dof %d), rejected %d\n", (int)estimator,
                          adcs_to_double(o.nis), (int)o.nis_dof, (int)o.nis_rejected);
            assert_int_equal(o.nis_rejected, 1);
            assert_true(o.nis > ((estimator == ADCS_EST_MEKF) ? p.mekf.gate_nis : p.ekf.gate_nis));
        }
    }
    if (estimator != ADCS_EST_RAW) {
        assert_int_equal(updates, 4); /* steps 50, 100, 200 (the outlier left the estimate as it was), 250 */
        assert_int_equal(rejects, 1); /* step 150 */
    }
}

static void test_nis_in_the_output(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-TLM-01");
    run_nis(ADCS_EST_EKF, 3);
    run_nis(ADCS_EST_EKF_AS_PUBLISHED, 4);
    run_nis(ADCS_EST_MEKF, 6);
    run_nis(ADCS_EST_RAW, 0);
}

static void test_null_and_uninitialised(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-08");
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    adcs_fsw_in_t in = adcs_test_good_in(0, adcs_quat_identity());
    assert_int_equal(adcs_fsw_step(&s, &in, NULL), ADCS_E_NULL);
    assert_int_equal(adcs_fsw_step(NULL, &in, &o), ADCS_E_NULL);
    adcs_test_assert_out_finite(&o);
    assert_int_equal(adcs_fsw_step(&s, NULL, &o), ADCS_E_NULL);
    s.initialized = 0;
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_E_STATE);
    adcs_test_assert_out_finite(&o);
}

/* The whole FSW state, every estimator and law included, fits the 4 KiB budget of one instance. */
static void test_state_fits_its_budget(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("MIS-MEM-02");
    const size_t budget_B = 4096u;
    print_message("[mem] sizeof(adcs_fsw_state_t) = %zu B (budget %zu B)\n", sizeof(adcs_fsw_state_t), budget_B);
    assert_true(sizeof(adcs_fsw_state_t) <= budget_B);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_uys1_table_valid),
        cmocka_unit_test(test_param_failures_one_by_one),
        cmocka_unit_test(test_standby_then_pointing),
        cmocka_unit_test(test_reject_star_tracker),
        cmocka_unit_test(test_reject_step_time_backwards),
        cmocka_unit_test(test_unchanged_tag_is_not_a_fault),
        cmocka_unit_test(test_reject_tach),
        cmocka_unit_test(test_saturation_reported),
        cmocka_unit_test(test_outage_flag),
        cmocka_unit_test(test_closed_loop_single_axis),
        cmocka_unit_test(test_nis_in_the_output),
        cmocka_unit_test(test_null_and_uninitialised),
        cmocka_unit_test(test_state_fits_its_budget),
    };
    return cmocka_run_group_tests_name("adcs_fsw_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
