/**
 * @file test_adcs_ctrl_robust.c
 * @brief Robust PD-type (3.11-3.12) and PID-type (3.20): hand-derived torques below saturation, the clamp
 *        and its counter, restoring sign, anti-windup (freeze and bound), table validation.
 */
#include "adcs_test.h"
#include "adcs/adcs_ctrl_robust.h"

static adcs_quat_t quat_of(double x, double y, double z, double w)
{
    adcs_quat_t q;
    q.q[0] = adcs_r(x);
    q.q[1] = adcs_r(y);
    q.q[2] = adcs_r(z);
    q.q[3] = adcs_r(w);
    return q;
}

/* Reference in doubles: u = -(1/b2) ((q4 I - S(q)) Kp1 q + kp2 (1 - q4) q + Kd1 w) with S(a) b = a x b. */
static void ref_pd(const adcs_ctrl_robust_params_t *p, const double q[4], const double w[3], double u[3])
{
    double kq[3];
    double kd[3];
    for (int r = 0; r < 3; ++r) {
        kq[r] = 0.0;
        kd[r] = 0.0;
        for (int c = 0; c < 3; ++c) {
            kq[r] += adcs_hgain_to_double(p->Kp1[r][c]) * q[c];
            kd[r] += adcs_hgain_to_double(p->Kd1[r][c]) * w[c];
        }
    }
    const double cx[3] = {q[1] * kq[2] - q[2] * kq[1], q[2] * kq[0] - q[0] * kq[2], q[0] * kq[1] - q[1] * kq[0]};
    for (int i = 0; i < 3; ++i) {
        const double k = q[3] * kq[i] - cx[i] + adcs_hgain_to_double(p->kp2) * (1.0 - q[3]) * q[i];
        u[i] = -(k + kd[i]) / adcs_to_double(p->b2);
    }
}

static adcs_ctrl_pd_in_t make_in(const double q[4], const double w[3])
{
    adcs_ctrl_pd_in_t in;
    /* q_est = conj(q_BR) with q_ref = identity, so that q_BR = conj(q_est^-1 (x) 1) = q */
    in.q_BN_est = quat_of(q[0], q[1], q[2], q[3]);
    in.q_BN_ref = quat_of(0.0, 0.0, 0.0, 1.0);
    for (int i = 0; i < 3; ++i) { in.w_BN_B_est.v[i] = adcs_r(w[i]); }
    in.w_BN_B_ref = adcs_v3_zero();
    return in;
}

/* The printed gains are ~1e6: a 1e-9 rad error gives ~1e-4 N m, below the 2 mNm clamp. */
static void test_pd_hand_torque_unsaturated(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-CTRL-03");
    adcs_ctrl_robust_params_t p;
    adcs_ctrl_robust_params_default_pd(&p, 0.01);
    assert_int_equal(adcs_ctrl_robust_params_validate(&p), ADCS_OK);
    adcs_ctrl_robust_state_t s;
    adcs_ctrl_robust_init(&s);
    const double q[4] = {3e-10, -2e-10, 1e-10, 1.0};
    const double w[3] = {-1e-10, 4e-10, 2e-10};
    adcs_ctrl_pd_in_t in = make_in(q, w);
    adcs_ctrl_robust_out_t out;
    assert_int_equal(adcs_ctrl_robust_step(&p, &s, &in, &out), ADCS_OK);
    double u[3];
    ref_pd(&p, q, w, u);
    /* first component by hand: Kp1 q = 1e6 (1.8721*3 +0.1969*2 -0.1969*1)e-10, Kd1 w = 1e6 (-1.8261 + 1.0435*6)e-10 */
    const double hand0 = -(1e6 * (1.8721 * 3.0 + 0.1969 * 2.0 - 0.1969) * 1e-10 +
                           1e6 * (-1.8261 + 1.0435 * 4.0 + 1.0435 * 2.0) * 1e-10) / 16.1222;
    /* the hand value omits q x (K_p1 q) and k_p2 (1 - q4) q, ~1e-10 relative here */
    ADCS_ASSERT_NEAR(u[0], hand0, 1e-9 * fabs(hand0));
    for (int i = 0; i < 3; ++i) {
        /* f32: the gains and inputs are rounded to float (~6e-8 relative each) */
        /* fix: the inputs are 100..400 LSB of Q23.40, each rounded by 0.5 LSB, times |K| / b2 ~ 2.3e5 -> 1e-7 */
        ADCS_ASSERT_NEAR(out.torque_B.v[i], u[i], (1e3 * ADCS_TEST_EPS) * fabs(u[i]) + ADCS_TEST_PICK(1e-15, 1e-15, 1e-7));
        ADCS_ASSERT_NEAR(out.torque_unsat_B.v[i], u[i], (1e3 * ADCS_TEST_EPS) * fabs(u[i]) + ADCS_TEST_PICK(1e-15, 1e-15, 1e-7));
    }
    assert_int_equal(out.saturated, 0);
    assert_int_equal(s.sat_count, 0);
}

/* Large error: every axis clamped to the 2 mNm limit with the sign of -(K q + Kd w), counted once per step. */
static void test_pd_saturation_and_sign(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-CTRL-03, FSW-CTRL-05");
    adcs_ctrl_robust_params_t p;
    adcs_ctrl_robust_params_default_pd(&p, 0.01);
    adcs_ctrl_robust_state_t s;
    adcs_ctrl_robust_init(&s);
    const double h = 0.5 * 10.0 * ADCS_TEST_PI / 180.0; /* body rotated +10 deg about y */
    const double q[4] = {0.0, sin(h), 0.0, cos(h)};
    const double w[3] = {0.0, 0.0, 0.0};
    adcs_ctrl_pd_in_t in = make_in(q, w);
    adcs_ctrl_robust_out_t out;
    for (int k = 0; k < 3; ++k) { (void)adcs_ctrl_robust_step(&p, &s, &in, &out); }
    double u[3];
    ref_pd(&p, q, w, u);
    for (int i = 0; i < 3; ++i) {
        const double expected = (u[i] > 2e-3) ? 2e-3 : ((u[i] < -2e-3) ? -2e-3 : u[i]);
        ADCS_ASSERT_NEAR(out.torque_B.v[i], expected, 1e-9);
    }
    assert_true(adcs_to_double(out.torque_B.v[1]) < 0.0); /* restoring about y */
    assert_int_equal(out.saturated, 3);                     /* the coupling of K_p1 saturates x and z too */
    assert_int_equal(s.sat_count, 3);
}

/* PID: with a sustained tiny error the integrator grows as eta += dt (q + b2/(2 b1) [(2-q4) I - S(q)] w) and
 * the integral term stays bounded by u_max; while the output is clamped and the integrand pushes further the
 * integrator is frozen. */
static void test_pid_integrator_and_antiwindup(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-CTRL-04");
    /* Unclamped hand vectors need |q|, |w| ~ 1e-13 with gains of ~1e6 / b2: 0.1 LSB of Q23.40, so the fix
     * variant uses 4e-10 (440 LSB, u = 1.6 mNm, still below the clamp) and states its own resolution: one step
     * of the integrator, dt q = 4.4 LSB, is rounded once (<= 0.5 LSB). */
    const double sc = ADCS_TEST_PICK(1e-13, 1e-13, 4e-10);
    adcs_ctrl_robust_params_t p;
    adcs_ctrl_robust_params_default_pid(&p, 0.01);
    assert_int_equal(adcs_ctrl_robust_params_validate(&p), ADCS_OK);
    adcs_ctrl_robust_state_t s;
    adcs_ctrl_robust_init(&s);
    /* unsaturated step: q = sc on x, w = 0: u = -(K q)/b2, eta = dt q after one step */
    const double q[4] = {ADCS_TEST_D(adcs_r(sc)), 0.0, 0.0, 1.0}; /* the value the variant holds */
    const double w0[3] = {0.0, 0.0, 0.0};
    adcs_ctrl_pd_in_t in = make_in(q, w0);
    adcs_ctrl_robust_out_t out;
    (void)adcs_ctrl_robust_step(&p, &s, &in, &out);
    assert_int_equal(out.saturated, 0);
    const adcs_real_t u1 = out.torque_B.v[0];
#if defined(ADCS_REAL_FIX)
    const double lsb = 1.0 / 1099511627776.0;
    assert_true(fabs(adcs_to_double(s.eta.v[0]) - 0.01 * q[0]) <= 0.5 * lsb * (1.0 + 1e-9));
#else
    ADCS_ASSERT_NEAR(s.eta.v[0], 0.01 * sc, 1e-6 * 0.01 * sc);
#endif
    const double eta1 = ADCS_TEST_D(s.eta.v[0]);
    (void)adcs_ctrl_robust_step(&p, &s, &in, &out);
    double u[3];
    ref_pd(&p, q, w0, u);
    /* the second step differs from the first by the integral term alone: -k_i eta (k_i = 13324) */
    ADCS_ASSERT_NEAR(out.torque_B.v[0], u[0] - 13324.0 * eta1, ADCS_TEST_PICK(1e-6 * fabs(u[0]), 1e-6 * fabs(u[0]),
                                                                             1e-4 * fabs(u[0])));
    const double du = ADCS_TEST_D(out.torque_B.v[0]) - ADCS_TEST_D(u1);
    /* fix: the difference of two torques each rounded to 0.5 LSB, and k_i eta to 0.5 LSB */
    if (!(fabs(du + 13324.0 * eta1) <= ADCS_TEST_PICK(1e-9, 1e-2, 1e-6) * 13324.0 * eta1 + ADCS_TEST_PICK(0.0, 0.0, 2.0e-12))) {
        fail_msg("integral step %.9g, expected %.9g", du, -13324.0 * eta1);
    }
    /* rate term of the integrand: q = 0 (q4 = 1), w on y: eta' = b2/(2 b1) (2 - 1) w */
    adcs_ctrl_robust_init(&s);
    const double qz[4] = {0.0, 0.0, 0.0, 1.0};
    /* fix: 2e-10 (K_d1 w / b2 = 1 mNm; 4e-10 would reach the clamp and hold the integrator) */
    const double wy[3] = {0.0, ADCS_TEST_D(adcs_r(ADCS_TEST_PICK(1e-13, 1e-13, 2e-10))), 0.0};
    in = make_in(qz, wy);
    (void)adcs_ctrl_robust_step(&p, &s, &in, &out);
    assert_int_equal(out.saturated, 0);
    const double eta_w = 0.01 * (265.8488 / (2.0 * 19.2771)) * wy[1];
#if defined(ADCS_REAL_FIX)
    /* the rate factor b2 / (2 b1) = 6.9 is rounded to 0.5 LSB, its product with w and dt once more each */
    if (!(fabs(adcs_to_double(s.eta.v[1]) - eta_w) <= 1.5 * lsb + 1e-6 * eta_w)) {
        fail_msg("eta_y %.9g, expected %.9g (%.2f LSB)", adcs_to_double(s.eta.v[1]), eta_w,
                 (adcs_to_double(s.eta.v[1]) - eta_w) / lsb);
    }
#else
    ADCS_ASSERT_NEAR(s.eta.v[1], eta_w, 1e-6 * eta_w);
#endif
    /* saturated, integrand pushing further (q > 0 -> u < -u_max, eta' > 0 makes u more negative): frozen */
    adcs_ctrl_robust_init(&s);
    const double h = 0.5 * 5.0 * ADCS_TEST_PI / 180.0;
    const double qb[4] = {sin(h), 0.0, 0.0, cos(h)};
    in = make_in(qb, w0);
    for (int k = 0; k < 100; ++k) { (void)adcs_ctrl_robust_step(&p, &s, &in, &out); }
    ADCS_ASSERT_NEAR(s.eta.v[0], 0.0, 0.0);
    assert_true(s.aw_hold_count >= 100);
    ADCS_ASSERT_NEAR(out.torque_B.v[0], -2e-3, 2e-3 * ADCS_TEST_EPS);
    /* the bound |k_i eta| <= u_max: an integrand that unwinds (u saturated negative, eta' < 0) is clamped */
    adcs_ctrl_robust_init(&s);
    const double qn[4] = {-1e-9, 0.0, 0.0, 1.0};
    const double wp[3] = {1e-6, 0.0, 0.0}; /* K_d w dominates: u < -u_max, integrand q + c w: c w > |q| */
    in = make_in(qn, wp);
    for (int k = 0; k < 20000; ++k) { (void)adcs_ctrl_robust_step(&p, &s, &in, &out); }
    assert_true(fabs(adcs_to_double(s.eta.v[0]) * 13324.0) <= 2e-3 * (1.0 + 1e-6));
}

/* The anti-windup decision, each condition on its own: clamped high (u > u_max) with an integrand that
 * would push further (d < 0) is held; clamped high with d >= 0 (a rate that unwinds) integrates; clamped low
 * (u < -u_max) with d > 0 is held, with d <= 0 integrates. */
static void test_pid_antiwindup_directions(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-CTRL-04");
    adcs_ctrl_robust_params_t p;
    adcs_ctrl_robust_params_default_pid(&p, 0.01);
    const double h = 0.5 * 5.0 * ADCS_TEST_PI / 180.0;
    /* sign of q, rate on x [rad/s]; d = q1 + 6.9 w1: (-, 0) -> d < 0; (-, 0.01) -> d > 0; (+, 0) -> d > 0;
     * (+, -0.01) -> d < 0. The rate term K_d1 w / b2 (~ 6e2 w) stays far below K_p1 q / b2 (~ 5e3). */
    const double sg[4] = {-1.0, -1.0, 1.0, 1.0};
    const double wx[4] = {0.0, 0.01, 0.0, -0.01};
    const int held[4] = {1, 0, 1, 0};
    for (int c = 0; c < 4; ++c) {
        adcs_ctrl_robust_state_t s;
        adcs_ctrl_robust_init(&s);
        const double q[4] = {sg[c] * sin(h), 0.0, 0.0, cos(h)};
        const double w[3] = {wx[c], 0.0, 0.0};
        adcs_ctrl_pd_in_t in = make_in(q, w);
        adcs_ctrl_robust_out_t out;
        (void)adcs_ctrl_robust_step(&p, &s, &in, &out);
        ADCS_ASSERT_NEAR(out.torque_B.v[0], -sg[c] * 2e-3, 2e-3 * ADCS_TEST_EPS); /* clamped, restoring */
        if (held[c] != 0) {
            ADCS_ASSERT_NEAR(s.eta.v[0], 0.0, 0.0);
        } else {
            /* eta = dt d, d = q1 + b2/(2 b1) [(2 - q4) w1 - (q x w)_1] with q x w = 0 here, clamped to
             * |eta| <= u_max / k_i (dt d = 2.5e-4 is beyond it) */
            const double d = q[0] + (265.8488 / (2.0 * 19.2771)) * (2.0 - q[3]) * w[0];
            const double eta_max = 2e-3 / 13324.0;
            const double e = (fabs(0.01 * d) > eta_max) ? ((d > 0.0) ? eta_max : -eta_max) : 0.01 * d;
            ADCS_ASSERT_NEAR(s.eta.v[0], e, 1e-5 * fabs(e));
        }
    }
}

static void test_params_validate(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01");
    adcs_ctrl_robust_params_t p;
    adcs_ctrl_robust_params_default_pid(&p, 0.01);
    assert_int_equal(adcs_ctrl_robust_params_validate(&p), ADCS_OK);
    assert_int_equal(adcs_ctrl_robust_params_validate(NULL), ADCS_E_NULL);
    for (int c = 0; c < 8; ++c) {
        adcs_ctrl_robust_params_default_pid(&p, 0.01);
        switch (c) {
        case 0: p.Kp1[0][1] = adcs_hgain_r(0.0); break; /* not symmetric */
        case 1: p.Kd1[0][0] = adcs_hgain_r(-1.0); break;
        case 2: p.kp2 = adcs_hgain_r(0.0); break;
        case 7: p.kp2 = adcs_hgain_r(-1.0); break;     /* below the range [0, 1e12] itself */
        case 3: p.b1 = adcs_r(NAN); break;
        case 4: p.ki = adcs_r(0.0); break;      /* (3.21) for the PID */
        case 5: p.u_max_Nm = adcs_r(0.0); break;
        default: p.integral = 2; break;
        }
        if (adcs_ctrl_robust_params_validate(&p) != ADCS_E_PARAM) {
            fail_msg("case %d accepted", c);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pd_hand_torque_unsaturated),
        cmocka_unit_test(test_pd_saturation_and_sign),
        cmocka_unit_test(test_pid_integrator_and_antiwindup),
        cmocka_unit_test(test_pid_antiwindup_directions),
        cmocka_unit_test(test_params_validate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
