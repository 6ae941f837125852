/**
 * @file test_adcs_ctrl_ua.c
 * @brief Underactuated laws [001 3.3.3]: hand-computed Horri-Palmer rates (3.41), the property
 *        q3' = -(g/2) q3 of the unsaturated law (3.46) algebraically and by integrating the simplified
 *        kinematics (3.39), k_D of (3.44), the hybrid latch [4.6], the rate loop (3.50) with its clamp, and the
 *        axis relabelling for a failed x or y wheel.
 */
#include "adcs_test.h"
#include "adcs/adcs_ctrl_ua.h"

static const double J_UYS1[3] = {0.1521, 0.1521, 0.0375};

static adcs_quat_t quat_of(const double q[4])
{
    adcs_quat_t o;
    for (int i = 0; i < 4; ++i) { o.q[i] = adcs_r(q[i]); }
    return o;
}

static adcs_ctrl_ua_in_t make_in(const double q[4], const double w[3], int32_t axis)
{
    adcs_ctrl_ua_in_t in;
    in.q_BN_est = quat_of(q); /* reference identity: q_BR = q_est */
    const double id[4] = {0.0, 0.0, 0.0, 1.0};
    in.q_BN_ref = quat_of(id);
    for (int i = 0; i < 3; ++i) { in.w_BN_B_est.v[i] = adcs_r(w[i]); }
    in.w_BN_B_ref = adcs_v3_zero();
    in.failed_axis = axis;
    return in;
}

/* q = (0.3, 0.1, 0.2, .): n = 0.1, q2 q3/n = 0.2 -> sat 0.04, q1 q3/n = 0.6 -> sat 0.04.
 * w_d1 = -0.4*0.3 + 1.2*0.04 = -0.072, w_d2 = -0.4*0.1 - 1.2*0.04 = -0.088 (3.41). */
static void test_horri_palmer_hand(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-UA-01");
    adcs_ctrl_ua_params_t p;
    adcs_ctrl_ua_params_default(&p, J_UYS1, 0.01);
    assert_int_equal(adcs_ctrl_ua_params_validate(&p), ADCS_OK);
    const adcs_real_t q[4] = {adcs_r(0.3), adcs_r(0.1), adcs_r(0.2), adcs_r(0.927)};
    adcs_real_t w1;
    adcs_real_t w2;
    adcs_ctrl_ua_desired_rates(&p, q, adcs_r(0.0), &w1, &w2);
    ADCS_ASSERT_NEAR(w1, -0.072, 10.0 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(w2, -0.088, 10.0 * ADCS_TEST_EPS);
    /* CNBQ as printed (3.49), k_D = 0.5: + g k_D/2 sat(q1 q3/n, a3) = 0.3*0.04, + 0.3 sat(q2 q3/n, a4) = 0.3*0.04 */
    adcs_ctrl_ua_desired_rates(&p, q, adcs_r(0.5), &w1, &w2);
    ADCS_ASSERT_NEAR(w1, -0.072 + 0.3 * 0.04, 10.0 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(w2, -0.088 + 0.3 * 0.04, 10.0 * ADCS_TEST_EPS);
    /* unsaturated (3.40) / (3.48) */
    p.saturate = 0;
    adcs_ctrl_ua_desired_rates(&p, q, adcs_r(0.5), &w1, &w2);
    ADCS_ASSERT_NEAR(w1, -0.12 + 1.2 * 0.2 + 0.3 * 0.6, 10.0 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(w2, -0.04 - 1.2 * 0.6 + 0.3 * 0.2, 10.0 * ADCS_TEST_EPS);
}

/* Near the target (q1, q2 ~ 1e-5) the ratios keep their precision: q = (3e-5, 4e-5, 2e-5, .), n = 2.5e-9,
 * q2 q3/n = 0.32, q1 q3/n = 0.24; unsaturated, k_D = 0: w_d1 = -0.4*3e-5 + 1.2*0.32, w_d2 = -0.4*4e-5 - 1.2*0.24.
 * In fixed point n is 2749 LSB of Q23.40, so dividing by n itself would be off by ~1.8e-4 relative (7e-5 here);
 * the bound 2e-6 holds for every variant. At q1 = q2 = 0 the guard den_min applies and the ratios are 0. */
static void test_ratio_near_target(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-UA-01, FSW-NUM-02");
    adcs_ctrl_ua_params_t p;
    adcs_ctrl_ua_params_default(&p, J_UYS1, 0.01);
    p.saturate = 0;
    const adcs_real_t q[4] = {adcs_r(3.0e-5), adcs_r(4.0e-5), adcs_r(2.0e-5), adcs_r(1.0)};
    adcs_real_t w1;
    adcs_real_t w2;
    adcs_ctrl_ua_desired_rates(&p, q, adcs_r(0.0), &w1, &w2);
    ADCS_ASSERT_NEAR(w1, -0.4 * 3.0e-5 + 1.2 * 0.32, 2.0e-6);
    ADCS_ASSERT_NEAR(w2, -0.4 * 4.0e-5 - 1.2 * 0.24, 2.0e-6);
    const adcs_real_t q0[4] = {adcs_r(0.0), adcs_r(0.0), adcs_r(0.3), adcs_r(0.954)};
    adcs_ctrl_ua_desired_rates(&p, q0, adcs_r(0.5), &w1, &w2);
    assert_true(adcs_to_double(w1) == 0.0);
    assert_true(adcs_to_double(w2) == 0.0);
}

/* (3.46): with w3 = 0, q3' = (w_d2 q1 - w_d1 q2)/2 (3.39c) = -(g/2) q3 for any k, k_D and q (unsaturated). */
static void test_q3_rate_property(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-UA-02");
    adcs_ctrl_ua_params_t p;
    adcs_ctrl_ua_params_default(&p, J_UYS1, 0.01);
    p.saturate = 0;
    uint32_t seed = 12345U;
    for (int n = 0; n < 200; ++n) {
        double v[4];
        double nn = 0.0;
        for (int i = 0; i < 4; ++i) {
            seed = seed * 1664525U + 1013904223U;
            v[i] = ((double)(seed >> 8) / 16777216.0) - 0.5;
            nn += v[i] * v[i];
        }
        nn = sqrt(nn);
        adcs_real_t q[4];
        for (int i = 0; i < 4; ++i) { q[i] = adcs_r(v[i] / nn); }
        const double kD = (n % 3 == 0) ? 0.0 : ((n % 3 == 1) ? 0.5 : -0.5);
        adcs_real_t w1;
        adcs_real_t w2;
        adcs_ctrl_ua_desired_rates(&p, q, adcs_r(kD), &w1, &w2);
        const double q1 = adcs_to_double(q[0]);
        const double q2 = adcs_to_double(q[1]);
        const double q3 = adcs_to_double(q[2]);
        const double q3dot = 0.5 * (adcs_to_double(w2) * q1 - adcs_to_double(w1) * q2);
        /* the ratios are divided by q1^2 + q2^2: the rounding grows as 1 / (q1^2 + q2^2) */
        const double tol = 50.0 * ADCS_TEST_EPS * (1.0 + fabs(q3) / (q1 * q1 + q2 * q2));
        ADCS_ASSERT_NEAR(q3dot, -0.5 * 1.2 * q3, tol);
    }
}

/* Integrate (3.39) with w = w_d (unsaturated law, RK4 in doubles, 1 ms) for 5 s: q3(t) = q3(0) e^{-g t/2} (3.47). */
static void test_q3_exponential_decay(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-UA-02");
    adcs_ctrl_ua_params_t p;
    adcs_ctrl_ua_params_default(&p, J_UYS1, 0.01);
    p.saturate = 0;
    double x[4] = {0.2235916, 0.2235916, 0.2235916, 0.9219655}; /* [001 4.4] */
    const double q30 = x[2];
    const double h = 1e-3;
    for (int k = 0; k < 5000; ++k) {
        double kk[4][4];
        double y[4];
        for (int st = 0; st < 4; ++st) {
            const double c = (st == 0) ? 0.0 : ((st == 3) ? 1.0 : 0.5);
            for (int i = 0; i < 4; ++i) { y[i] = x[i] + ((st == 0) ? 0.0 : c * h * kk[st - 1][i]); }
            adcs_real_t qr[4];
            for (int i = 0; i < 4; ++i) { qr[i] = adcs_r(y[i]); }
            const double kD = 0.5 * ((y[2] > 0.0) ? 1.0 : -1.0) * ((y[3] > 0.0) ? 1.0 : -1.0);
            adcs_real_t w1r;
            adcs_real_t w2r;
            adcs_ctrl_ua_desired_rates(&p, qr, adcs_r(kD), &w1r, &w2r);
            const double w1 = adcs_to_double(w1r);
            const double w2 = adcs_to_double(w2r);
            kk[st][0] = 0.5 * (w1 * y[3] - w2 * y[2]);
            kk[st][1] = 0.5 * (w1 * y[2] + w2 * y[3]);
            kk[st][2] = 0.5 * (w2 * y[0] - w1 * y[1]);
            kk[st][3] = -0.5 * (w1 * y[0] + w2 * y[1]);
        }
        for (int i = 0; i < 4; ++i) { x[i] += h / 6.0 * (kk[0][i] + 2.0 * kk[1][i] + 2.0 * kk[2][i] + kk[3][i]); }
    }
    const double expected = q30 * exp(-0.6 * 5.0);
    print_message("[record] %s q3(5 s) = %.9f, q3(0) e^{-g t/2} = %.9f\n", ADCS_VARIANT_NAME, x[2], expected);
    ADCS_ASSERT_NEAR(x[2], expected, 1e-4 * q30 + 1e3 * ADCS_TEST_EPS);
}

/* k_D = k'_D sign(q3) sign(q4) (3.44), hybrid latch [4.6], rate loop (3.50) with the clamp, failed axis 0. */
static void test_step_kd_hybrid_rate_loop(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-UA-03, FSW-UA-04");
    adcs_ctrl_ua_params_t p;
    adcs_ctrl_ua_params_default(&p, J_UYS1, 0.01);
    adcs_ctrl_ua_state_t s;
    adcs_ctrl_ua_init(&s);
    const double q[4] = {1e-3, -2e-3, -3e-3, 0.99999300};
    const double w[3] = {1e-4, 2e-4, 0.0};
    adcs_ctrl_ua_in_t in = make_in(q, w, 2);
    adcs_ctrl_ua_out_t out;
    assert_int_equal(adcs_ctrl_ua_step(&p, &s, &in, &out), ADCS_OK);
    ADCS_ASSERT_NEAR(out.kD, -0.5, 0.0); /* sign(q3) = -1, sign(q4) = +1 */
    /* first step: w_d' = 0; u_i = J_i (-10 (w_i - w_d,i)), clamp 2 mNm; z exactly 0 */
    for (int i = 0; i < 2; ++i) {
        const double ui = J_UYS1[i] * (-10.0 * (w[i] - adcs_to_double(out.w_d_B.v[i])));
        const double uc = (ui > 2e-3) ? 2e-3 : ((ui < -2e-3) ? -2e-3 : ui);
        ADCS_ASSERT_NEAR(out.torque_B.v[i], uc, 1e3 * ADCS_TEST_EPS * 2e-3);
    }
    assert_true(adcs_to_double(out.torque_B.v[2]) == 0.0);
    /* second step, same input: w_d' = 0 again (w_d unchanged) */
    (void)adcs_ctrl_ua_step(&p, &s, &in, &out);
    /* the step sees w_d change: feed-forward J (w_d,k - w_d,k-1)/dt */
    const adcs_vec3_t wd_prev = out.w_d_B;
    const double q2[4] = {2e-3, -2e-3, -3e-3, 0.99998850};
    in = make_in(q2, w, 2);
    (void)adcs_ctrl_ua_step(&p, &s, &in, &out);
    const double u0 = J_UYS1[0] * (-10.0 * (w[0] - adcs_to_double(out.w_d_B.v[0])) +
                                   (adcs_to_double(out.w_d_B.v[0]) - adcs_to_double(wd_prev.v[0])) / 0.01);
    const double u0c = (u0 > 2e-3) ? 2e-3 : ((u0 < -2e-3) ? -2e-3 : u0);
    ADCS_ASSERT_NEAR(out.torque_B.v[0], u0c, 1e4 * ADCS_TEST_EPS * 2e-3);
    assert_true(s.sat_count >= 0);
    /* hybrid: |1 - q4| = 1.15e-5 <= 1e-4 latches k_D = 0 for good */
    p.law = ADCS_UA_LAW_HYBRID;
    adcs_ctrl_ua_init(&s);
    const double far[4] = {0.2235916, 0.2235916, 0.2235916, 0.9219655};
    in = make_in(far, w, 2);
    (void)adcs_ctrl_ua_step(&p, &s, &in, &out);
    ADCS_ASSERT_NEAR(out.kD, 0.5, 0.0);
    in = make_in(q2, w, 2);
    (void)adcs_ctrl_ua_step(&p, &s, &in, &out);
    ADCS_ASSERT_NEAR(out.kD, 0.0, 0.0);
    in = make_in(far, w, 2);
    (void)adcs_ctrl_ua_step(&p, &s, &in, &out);
    ADCS_ASSERT_NEAR(out.kD, 0.0, 0.0); /* latched */
    p.law = ADCS_UA_LAW_HORRI_PALMER;
    (void)adcs_ctrl_ua_step(&p, &s, &in, &out);
    ADCS_ASSERT_NEAR(out.kD, 0.0, 0.0);
    /* a large rate error saturates and is counted */
    const double wbig[3] = {0.1, -0.1, 0.0};
    adcs_ctrl_ua_init(&s);
    in = make_in(far, wbig, 2);
    (void)adcs_ctrl_ua_step(&p, &s, &in, &out);
    assert_int_equal(out.saturated, 2);
    assert_int_equal(s.sat_count, 1);
    for (int i = 0; i < 2; ++i) {
        /* w_d at q0 of [001 4.4]: (-0.4*0.2236 + 1.2*0.04, -0.4*0.2236 - 1.2*0.04) = (-0.0414, -0.1374) */
        const double e = wbig[i] - adcs_to_double(out.w_d_B.v[i]);
        ADCS_ASSERT_NEAR(out.torque_B.v[i], (e > 0.0) ? -2e-3 : 2e-3, 2e-3 * ADCS_TEST_EPS);
    }
    ADCS_ASSERT_NEAR(out.w_d_B.v[1], -0.4 * 0.2235916 - 1.2 * 0.04, 10.0 * ADCS_TEST_EPS);
}

/* Failed x wheel: the law runs on (y, z, x) as thesis (1, 2, 3); the torques are the z case relabelled. */
static void test_axis_permutation(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-UA-05");
    const double Jiso[3] = {0.1, 0.1, 0.1};
    adcs_ctrl_ua_params_t p;
    adcs_ctrl_ua_params_default(&p, Jiso, 0.01);
    adcs_ctrl_ua_state_t s;
    adcs_ctrl_ua_out_t oz;
    adcs_ctrl_ua_out_t ox;
    adcs_ctrl_ua_out_t oy;
    const double qz[4] = {0.05, 0.02, 0.03, 0.998};  /* (q1, q2, q3) in thesis order, failed z */
    const double wz[3] = {1e-3, -2e-3, 0.0};
    adcs_ctrl_ua_init(&s);
    adcs_ctrl_ua_in_t in = make_in(qz, wz, 2);
    (void)adcs_ctrl_ua_step(&p, &s, &in, &oz);
    /* failed x: body (x, y, z) = (q3, q1, q2) */
    const double qx[4] = {0.03, 0.05, 0.02, 0.998};
    const double wx[3] = {0.0, 1e-3, -2e-3};
    adcs_ctrl_ua_init(&s);
    in = make_in(qx, wx, 0);
    (void)adcs_ctrl_ua_step(&p, &s, &in, &ox);
    /* failed y: body (x, y, z) = (q2, q3, q1) */
    const double qy[4] = {0.02, 0.03, 0.05, 0.998};
    const double wy[3] = {-2e-3, 0.0, 1e-3};
    adcs_ctrl_ua_init(&s);
    in = make_in(qy, wy, 1);
    (void)adcs_ctrl_ua_step(&p, &s, &in, &oy);
    const double tol = 10.0 * ADCS_TEST_EPS;
    ADCS_ASSERT_NEAR(ox.torque_B.v[1], oz.torque_B.v[0], tol);
    ADCS_ASSERT_NEAR(ox.torque_B.v[2], oz.torque_B.v[1], tol);
    assert_true(adcs_to_double(ox.torque_B.v[0]) == 0.0);
    ADCS_ASSERT_NEAR(oy.torque_B.v[2], oz.torque_B.v[0], tol);
    ADCS_ASSERT_NEAR(oy.torque_B.v[0], oz.torque_B.v[1], tol);
    assert_true(adcs_to_double(oy.torque_B.v[1]) == 0.0);
    assert_int_equal(adcs_ctrl_ua_step(&p, &s, &in, NULL), ADCS_E_NULL);
    in.failed_axis = 3;
    assert_int_equal(adcs_ctrl_ua_step(&p, &s, &in, &oy), ADCS_E_INPUT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_horri_palmer_hand),
        cmocka_unit_test(test_ratio_near_target),
        cmocka_unit_test(test_q3_rate_property),
        cmocka_unit_test(test_q3_exponential_decay),
        cmocka_unit_test(test_step_kd_hybrid_rate_loop),
        cmocka_unit_test(test_axis_permutation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
