/**
 * @file test_adcs_ctrl_pd.c
 * @brief PD-empirical [001 3.7-3.10]: hand-computed torques and the sign on a one-axis double integrator.
 */
#include "adcs_test.h"
#include "adcs/adcs_ctrl_pd.h"

static const double J_UYS1[3] = {0.1521, 0.1521, 0.0375}; /* [kg m^2] [001 3.1] */

static adcs_quat_t quat_of(double x, double y, double z, double w)
{
    adcs_quat_t q;
    q.q[0] = adcs_r(x);
    q.q[1] = adcs_r(y);
    q.q[2] = adcs_r(z);
    q.q[3] = adcs_r(w);
    return q;
}

/* Hand computation: q_ref = identity, q_est = (0.1, -0.2, 0.3, sqrt(1 - 0.14)); q_e = conj(q_est)
 * = (-0.1, 0.2, -0.3, c) with c = sqrt(0.86); w_est = (0.01, -0.02, 0.03), w_ref = 0, so
 * tau_i = 2 kp J_i q_e,i c + kd J_i (0 - w_i). */
static void test_hand_computed_torque(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-CTRL-01");
    adcs_ctrl_pd_params_t p;
    adcs_ctrl_pd_params_default(&p, J_UYS1);
    assert_int_equal(adcs_ctrl_pd_params_validate(&p), ADCS_OK);
    const double c = sqrt(0.86);
    adcs_ctrl_pd_in_t in;
    adcs_ctrl_pd_out_t out;
    in.q_BN_est = quat_of(0.1, -0.2, 0.3, c);
    in.q_BN_ref = quat_of(0.0, 0.0, 0.0, 1.0);
    in.w_BN_B_est.v[0] = adcs_r(0.01);
    in.w_BN_B_est.v[1] = adcs_r(-0.02);
    in.w_BN_B_est.v[2] = adcs_r(0.03);
    in.w_BN_B_ref = adcs_v3_zero();
    assert_int_equal(adcs_ctrl_pd_step(&p, &in, &out), ADCS_OK);
    const double qe[3] = {-0.1, 0.2, -0.3};
    const double w[3] = {0.01, -0.02, 0.03};
    for (int i = 0; i < 3; ++i) {
        const double expected = 2.0 * 1.0 * J_UYS1[i] * qe[i] * c + 2.5 * J_UYS1[i] * (0.0 - w[i]);
        ADCS_ASSERT_NEAR(out.torque_B.v[i], expected, 4.0 * ADCS_TEST_EPS);
        ADCS_ASSERT_NEAR(out.err_B.v[i], 2.0 * qe[i] * c, 4.0 * ADCS_TEST_EPS);
        ADCS_ASSERT_NEAR(out.q_err.q[i], qe[i], ADCS_TEST_EPS);
    }
    ADCS_ASSERT_NEAR(out.err_angle, 2.0 * acos(c), 8.0 * ADCS_TEST_EPS);
}

/* Reference rate and non-identity reference: with q_est = q_ref the proportional term is zero and
 * tau = kd J (w_ref - w_est); kp = 3, kd = 0.5 to see both gains used. */
static void test_rate_term_and_gains(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-CTRL-01");
    adcs_ctrl_pd_params_t p;
    adcs_ctrl_pd_params_default(&p, J_UYS1);
    p.kp = adcs_r(3.0);
    p.kd = adcs_r(0.5);
    adcs_ctrl_pd_in_t in;
    adcs_ctrl_pd_out_t out;
    in.q_BN_est = quat_of(0.0, 0.6, 0.0, 0.8);
    in.q_BN_ref = in.q_BN_est;
    in.w_BN_B_est = adcs_v3_zero();
    in.w_BN_B_ref.v[0] = adcs_r(0.1);
    in.w_BN_B_ref.v[1] = adcs_r(0.0);
    in.w_BN_B_ref.v[2] = adcs_r(-0.2);
    (void)adcs_ctrl_pd_step(&p, &in, &out);
    ADCS_ASSERT_NEAR(out.torque_B.v[0], 0.5 * J_UYS1[0] * 0.1, 4.0 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(out.torque_B.v[1], 0.0, 4.0 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(out.torque_B.v[2], 0.5 * J_UYS1[2] * -0.2, 4.0 * ADCS_TEST_EPS);
    /* pure attitude error about y: 90 deg -> q_e = (0, -sin 45, 0, cos 45), tau_y = 2*3*J2*(-0.5) */
    in.q_BN_est = quat_of(0.0, sqrt(0.5), 0.0, sqrt(0.5));
    in.q_BN_ref = quat_of(0.0, 0.0, 0.0, 1.0);
    in.w_BN_B_ref = adcs_v3_zero();
    (void)adcs_ctrl_pd_step(&p, &in, &out);
    ADCS_ASSERT_NEAR(out.torque_B.v[1], 2.0 * 3.0 * J_UYS1[1] * -0.5, 4.0 * ADCS_TEST_EPS);
}

/* One-axis double integrator J theta'' = u about z (exact zero-order-hold update per 10 ms): the loop
 * kp = 1, kd = 2.5 (poles -0.5 and -2 for small angles) brings theta = 0.5 rad, theta' = 0.02 rad/s to
 * rest; 60 s ~ 30 slow time constants, so |theta| < 1e-6 is a loose bound. The first torque opposes theta. */
static void test_double_integrator_sign(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-CTRL-02");
    adcs_ctrl_pd_params_t p;
    adcs_ctrl_pd_params_default(&p, J_UYS1);
    double th = 0.5;
    double om = 0.02;
    const double dt = 0.01;
    const double jz = J_UYS1[2];
    adcs_ctrl_pd_in_t in;
    adcs_ctrl_pd_out_t out;
    in.q_BN_ref = quat_of(0.0, 0.0, 0.0, 1.0);
    in.w_BN_B_ref = adcs_v3_zero();
    for (int k = 0; k < 6000; ++k) {
        in.q_BN_est = quat_of(0.0, 0.0, sin(0.5 * th), cos(0.5 * th));
        in.w_BN_B_est.v[0] = adcs_r(0.0);
        in.w_BN_B_est.v[1] = adcs_r(0.0);
        in.w_BN_B_est.v[2] = adcs_r(om);
        (void)adcs_ctrl_pd_step(&p, &in, &out);
        const double u = adcs_to_double(out.torque_B.v[2]);
        if (k == 0) {
            assert_true(u < 0.0);
            ADCS_ASSERT_NEAR(u, -jz * sin(0.5) - 2.5 * jz * 0.02, 8.0 * ADCS_TEST_EPS);
            ADCS_ASSERT_NEAR(out.torque_B.v[0], 0.0, ADCS_TEST_EPS);
        }
        const double a = u / jz;
        th += om * dt + 0.5 * a * dt * dt;
        om += a * dt;
    }
    ADCS_ASSERT_NEAR(th, 0.0, 1e-6);
    ADCS_ASSERT_NEAR(om, 0.0, 1e-6);
}

static void test_params_validation(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01");
    adcs_ctrl_pd_params_t p;
    adcs_ctrl_pd_params_default(&p, J_UYS1);
    assert_int_equal(adcs_ctrl_pd_params_validate(NULL), ADCS_E_NULL);
    p.kp = adcs_r(-1.0);
    assert_int_equal(adcs_ctrl_pd_params_validate(&p), ADCS_E_PARAM);
    adcs_ctrl_pd_params_default(&p, J_UYS1);
    p.kd = adcs_r(NAN);
    assert_int_equal(adcs_ctrl_pd_params_validate(&p), ADCS_E_PARAM);
    adcs_ctrl_pd_params_default(&p, J_UYS1);
    p.J_B[2] = adcs_r(0.0);
    assert_int_equal(adcs_ctrl_pd_params_validate(&p), ADCS_E_PARAM);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hand_computed_torque),
        cmocka_unit_test(test_rate_term_and_gains),
        cmocka_unit_test(test_double_integrator_sign),
        cmocka_unit_test(test_params_validation),
    };
    return cmocka_run_group_tests_name("adcs_ctrl_pd_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
