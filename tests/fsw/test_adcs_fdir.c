/**
 * @file test_adcs_fdir.c
 * @brief Wheel FDIR (adcs_fdir) and the mode manager of adcs_fsw: detection time of a dead wheel, no alarm
 *        on a 4e-4 N m bias or a bang-bang command, latching; mode transition table (STANDBY, RATE_DAMPING,
 *        POINTING, UNDERACTUATED, outage fallback and recovery); a 1000 s closed loop on a rigid body
 *        with the robust PD law and wheel bias without false alarm; a failure injected in that loop is
 *        detected within the stated time and the wheel is never commanded again.
 */
#include "adcs_test.h"
#include "adcs/adcs_fdir.h"
#include "adcs/adcs_fsw.h"
#include "adcs_cfg_uys1.h"

/* Dead wheel (h constant) under a sustained 2 mNm command: detected at step n with
 * t_det = tau_f ln(2/(2-1)) + n_persist dt = 0.1 ln 2 + 0.5 = 0.569 s (alpha discrete: within 2 steps). */
static void test_detection_time(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-FDIR-01");
    adcs_fdir_params_t p;
    adcs_fdir_params_default(&p, 0.01);
    assert_int_equal(adcs_fdir_params_validate(&p), ADCS_OK);
    adcs_fdir_state_t s;
    adcs_fdir_init(&s);
    adcs_fdir_in_t in;
    adcs_fdir_out_t out;
    adcs_torque_t tau[ADCS_WHEELS_MAX] = {adcs_r(2e-3), adcs_r(2e-3), adcs_r(0.0), adcs_r(0.0)};
    double h0 = 0.0;
    int detected_at = -1;
    for (int k = 0; k < 200; ++k) {
        in.h_Nms[0] = adcs_r(0.0); /* wheel 0 dead */
        in.h_Nms[1] = adcs_r(h0);  /* wheel 1 follows its command */
        in.h_Nms[2] = adcs_r(0.0);
        in.h_Nms[3] = adcs_r(0.0);
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { in.h_valid[j] = 1; }
        (void)adcs_fdir_step(&p, &s, 3, &in, &out);
        if ((out.newly_failed > 0) && (detected_at < 0)) {
            detected_at = k;
        }
        adcs_fdir_command(&s, tau);
        h0 += 2e-3 * 0.01;
    }
    print_message("[record] %s dead wheel detected after %d steps\n", ADCS_VARIANT_NAME, detected_at);
    const double expected = (0.1 * log(2.0) + 0.5) / 0.01;
    assert_true(detected_at > 0);
    ADCS_ASSERT_NEAR((double)detected_at, expected, 2.0);
    assert_int_equal(out.failed[0], 1);
    assert_int_equal(out.failed[1], 0);
    assert_int_equal(out.failed[2], 0);
}

/* A 4e-4 N m bias (the perturbed case) and a command alternating +-2 mNm every step through a 20 ms motor lag:
 * no alarm in 100 s. */
static void test_no_false_alarm_bias_and_chatter(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-FDIR-02");
    adcs_fdir_params_t p;
    adcs_fdir_params_default(&p, 0.01);
    adcs_fdir_state_t s;
    adcs_fdir_init(&s);
    adcs_fdir_in_t in;
    adcs_fdir_out_t out;
    double h[2] = {0.0, 0.0};
    double m = 0.0; /* motor torque with lag */
    int any = 0;
    for (int k = 0; k < 10000; ++k) {
        in.h_Nms[0] = adcs_r(h[0]);
        in.h_Nms[1] = adcs_r(h[1]);
        in.h_valid[0] = 1;
        in.h_valid[1] = 1;
        (void)adcs_fdir_step(&p, &s, 2, &in, &out);
        any |= out.newly_failed;
        const double c0 = (k % 2 == 0) ? 2e-3 : -2e-3;
        const double c1 = 1.5e-3;
        adcs_torque_t tau[ADCS_WHEELS_MAX] = {adcs_r(c0), adcs_r(c1), adcs_r(0.0), adcs_r(0.0)};
        adcs_fdir_command(&s, tau);
        for (int sub = 0; sub < 10; ++sub) {
            m += (c0 - m) * (1e-3 / 0.02);
            h[0] += (m + 4e-4) * 1e-3;
        }
        h[1] += (c1 + 4e-4) * 0.01;
    }
    assert_int_equal(any, 0);
    assert_int_equal(out.failed[0], 0);
    assert_int_equal(out.failed[1], 0);
    /* invalid tach steps do not update, a set failure latches */
    adcs_fdir_set_failed(&s, 1);
    in.h_valid[1] = 0;
    (void)adcs_fdir_step(&p, &s, 2, &in, &out);
    assert_int_equal(out.failed[1], 1);
    p.n_persist = 0;
    assert_int_equal(adcs_fdir_params_validate(&p), ADCS_E_PARAM);
}

/* ---- FSW mode table ---- */

static adcs_fsw_in_t in_at(int k, adcs_vec3_t w, int fresh, const double h[3])
{
    adcs_fsw_in_t in;
    in.gyro_w_B = adcs_v3_zero();
    in.gyro_status = ADCS_GYRO_STATUS_VALID;
    in.utime_us = (int64_t)k * 10000;
    in.st_sample_utime_us = fresh ? in.utime_us : 0;
    in.st_q_BN = adcs_quat_identity();
    in.st_w_BN_B = w;
    in.st_status = ADCS_ST_STATUS_VALID;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        in.tach_h_Nms[j] = adcs_r((j < 3) ? h[j] : 0.0);
        in.tach_status[j] = ADCS_TACH_STATUS_OK;
    }
    return in;
}

static adcs_vec3_t v3(double x, double y, double z)
{
    adcs_vec3_t v;
    v.v[0] = adcs_r(x);
    v.v[1] = adcs_r(y);
    v.v[2] = adcs_r(z);
    return v;
}

/* STANDBY -(est ready, |w| > 20 deg/s)-> RATE_DAMPING(RATE_HIGH) -(|w| < 2 deg/s for 5 s)-> POINTING(RATE_LOW)
 * -(no sample for 30 s)-> RATE_DAMPING(ST_OUTAGE) -(samples back, 5 s dwell)-> POINTING(ST_RECOVERED).
 * The wheel momenta follow the commands (no FDIR alarm). Each transition carries its time. */
static void test_mode_table(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MODE-02, FSW-MODE-03, FSW-MODE-04");
    adcs_fsw_params_t p;
    adcs_cfg_uys1_fill(&p);
    p.estimator = ADCS_EST_RAW;
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
    double h[3] = {0.0, 0.0, 0.0};
    int k = 1;
    adcs_fsw_in_t in = in_at(k, v3(0.0, 0.4, 0.0), 1, h);
    (void)adcs_fsw_step(&s, &in, &o);
    assert_int_equal(o.mode, ADCS_MODE_RATE_DAMPING);
    assert_int_equal(o.mode_reason, ADCS_REASON_RATE_HIGH);
    assert_int_equal(o.controller, ADCS_CTRL_RATE_DAMPING);
    assert_true(o.mode_since_utime_us == 10000);
    ADCS_ASSERT_NEAR(o.torque_wheel_Nm[1], 2e-3, 1e-9); /* u_y = -2 mNm on the body: motor +2 mNm */
    /* rate falls to 1 deg/s: stays until 5 s have passed below 2 deg/s */
    int left_at = -1;
    for (k = 2; k < 1000; ++k) {
        for (int j = 0; j < 3; ++j) { h[j] += adcs_to_double(o.torque_wheel_Nm[j]) * 0.01; }
        in = in_at(k, v3(0.0, 0.0175, 0.0), 1, h);
        (void)adcs_fsw_step(&s, &in, &o);
        if ((o.mode == ADCS_MODE_POINTING) && (left_at < 0)) {
            left_at = k;
        }
    }
    assert_int_equal(left_at, 2 + 500);
    assert_int_equal(o.mode_reason, ADCS_REASON_RATE_LOW);
    assert_int_equal(o.controller, ADCS_CTRL_PD_EMPIRICAL);
    /* hysteresis: 10 deg/s (between exit and enter) does not re-enter */
    in = in_at(k++, v3(0.0, 0.1745, 0.0), 1, h);
    (void)adcs_fsw_step(&s, &in, &o);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    /* outage: the sample tag freezes; after 30 s RATE_DAMPING(ST_OUTAGE) on the dead-reckoned rate */
    const int64_t last_tag = in.utime_us;
    int fallback_at = -1;
    for (int n = 0; n < 3200; ++n, ++k) {
        for (int j = 0; j < 3; ++j) { h[j] += adcs_to_double(o.torque_wheel_Nm[j]) * 0.01; }
        in = in_at(k, v3(0.0, 0.0, 0.0), 0, h);
        in.st_sample_utime_us = last_tag;
        (void)adcs_fsw_step(&s, &in, &o);
        if ((o.mode == ADCS_MODE_RATE_DAMPING) && (fallback_at < 0)) {
            fallback_at = n;
            assert_int_equal(o.mode_reason, ADCS_REASON_ST_OUTAGE);
        }
    }
    assert_int_equal(fallback_at, 3000);
    assert_true(fabs(adcs_to_double(o.w_BN_B_est.v[1])) < 0.1745); /* damped dead-reckoned rate */
    /* samples back: recovery after the 5 s minimum dwell counted from the fallback */
    int back_at = -1;
    for (int n = 0; n < 800; ++n, ++k) {
        for (int j = 0; j < 3; ++j) { h[j] += adcs_to_double(o.torque_wheel_Nm[j]) * 0.01; }
        in = in_at(k, v3(0.0, 0.0, 0.0), 1, h);
        (void)adcs_fsw_step(&s, &in, &o);
        if ((o.mode == ADCS_MODE_POINTING) && (back_at < 0)) {
            back_at = n;
            assert_int_equal(o.mode_reason, ADCS_REASON_ST_RECOVERED);
        }
    }
    assert_int_equal(back_at, 500 - 200); /* fallback at n = 3000, 200 steps before the samples return */
    assert_int_equal(o.mode_transition_count, 4);
    assert_int_equal(o.fault_flags & ADCS_FAULT_WHEEL_FAILED, 0);
}

/* Tiny rigid-body plant (diagonal J, wheels on the axes, Euler at 1 ms, q' = 1/2 [q4 w + e x w; -w.e]),
 * a 4e-4 N m wheel bias, perfect 100 Hz star tracker, robust PD law. fail_at < 0: no failure. */
static int closed_loop(double t_end, int fail_at_step, adcs_fsw_out_t *last, int *detect_step, int *cmd_after)
{
    adcs_fsw_params_t p;
    adcs_cfg_uys1_fill(&p);
    p.estimator = ADCS_EST_RAW;
    p.controller = ADCS_CTRL_ROBUST_PD;
    static adcs_fsw_state_t s;
    if (adcs_fsw_init(&s, &p) != ADCS_OK) {
        return -1;
    }
    const double J[3] = {0.1521, 0.1521, 0.0375};
    double q[4] = {0.2235916, 0.2235916, 0.2235916, 0.9219655};
    double w[3] = {0.0, 0.0, 0.0};
    double h[3] = {0.0, 0.0, 0.0};
    double tau[3] = {0.0, 0.0, 0.0};
    int alarms = 0;
    *detect_step = -1;
    *cmd_after = 0;
    const int n = (int)(t_end / 0.01);
    for (int k = 0; k < n; ++k) {
        adcs_fsw_in_t in;
        in.gyro_w_B = adcs_v3_zero();
        in.gyro_status = ADCS_GYRO_STATUS_VALID;
        in.utime_us = (int64_t)(k + 1) * 10000;
        in.st_sample_utime_us = in.utime_us;
        for (int i = 0; i < 4; ++i) { in.st_q_BN.q[i] = adcs_r(q[i]); }
        for (int i = 0; i < 3; ++i) { in.st_w_BN_B.v[i] = adcs_r(w[i]); }
        in.st_status = ADCS_ST_STATUS_VALID;
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            in.tach_h_Nms[j] = adcs_r((j < 3) ? h[j] : 0.0);
            in.tach_status[j] = ADCS_TACH_STATUS_OK;
        }
        (void)adcs_fsw_step(&s, &in, last);
        if ((last->fault_flags & ADCS_FAULT_WHEEL_FAILED) != 0) {
            alarms++;
            if (*detect_step < 0) {
                *detect_step = k;
            }
            if (adcs_to_double(last->torque_wheel_Nm[2]) != 0.0) {
                (*cmd_after)++;
            }
        }
        for (int j = 0; j < 3; ++j) { tau[j] = adcs_to_double(last->torque_wheel_Nm[j]); }
        for (int sub = 0; sub < 10; ++sub) {
            double u[3];
            double H[3];
            for (int j = 0; j < 3; ++j) {
                const int dead = (fail_at_step >= 0) && (k >= fail_at_step) && (j == 2);
                const double hd = dead ? 0.0 : (tau[j] + 4e-4);
                h[j] += hd * 1e-3;
                u[j] = -hd;
                H[j] = J[j] * w[j] + h[j];
            }
            const double g[3] = {w[1] * H[2] - w[2] * H[1], w[2] * H[0] - w[0] * H[2], w[0] * H[1] - w[1] * H[0]};
            const double e[3] = {q[0], q[1], q[2]};
            const double c[3] = {e[1] * w[2] - e[2] * w[1], e[2] * w[0] - e[0] * w[2], e[0] * w[1] - e[1] * w[0]};
            const double q4d = -0.5 * (w[0] * e[0] + w[1] * e[1] + w[2] * e[2]);
            for (int i = 0; i < 3; ++i) { q[i] += 0.5 * (q[3] * w[i] + c[i]) * 1e-3; }
            q[3] += q4d * 1e-3;
            for (int i = 0; i < 3; ++i) { w[i] += (u[i] - g[i]) / J[i] * 1e-3; }
            const double nq = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
            for (int i = 0; i < 4; ++i) { q[i] /= nq; }
        }
    }
    return alarms;
}

static void test_closed_loop_1000s_no_false_alarm(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-FDIR-02, FSW-CTRL-05");
    adcs_fsw_out_t o;
    int det = 0;
    int cmd = 0;
    const int alarms = closed_loop(1000.0, -1, &o, &det, &cmd);
    print_message("[record] %s 1000 s robust PD + 4e-4 N m bias: alarms %d, final error %.4f deg, mode %d\n",
                  ADCS_VARIANT_NAME, alarms, adcs_to_double(o.err_angle_deg), (int)o.mode);
    assert_int_equal(alarms, 0);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_true(adcs_to_double(o.err_angle_deg) < 0.5);
}

/* z wheel dies at t = 10 s of the slew: detected within 1 s, UNDERACTUATED about z, z never commanded. */
static void test_closed_loop_failure_detected(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-FDIR-01, FSW-FDIR-03");
    adcs_fsw_out_t o;
    int det = 0;
    int cmd = 0;
    (void)closed_loop(30.0, 1000, &o, &det, &cmd);
    print_message("[record] %s z wheel dead at step 1000: detected at step %d\n", ADCS_VARIANT_NAME, det);
    assert_true(det >= 1000);
    assert_true(det <= 1100);
    assert_int_equal(cmd, 0);
    assert_int_equal(o.mode, ADCS_MODE_UNDERACTUATED);
    assert_int_equal(o.ua_axis, 2);
    assert_int_equal(o.wheel_failed[2], 1);
    assert_int_equal(o.controller, ADCS_CTRL_UNDERACTUATED);
    assert_int_equal(o.mode_reason, ADCS_REASON_WHEEL_FAILED);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_detection_time),
        cmocka_unit_test(test_no_false_alarm_bias_and_chatter),
        cmocka_unit_test(test_mode_table),
        cmocka_unit_test(test_closed_loop_1000s_no_false_alarm),
        cmocka_unit_test(test_closed_loop_failure_detected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
