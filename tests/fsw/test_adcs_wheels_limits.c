/**
 * @file test_adcs_wheels_limits.c
 * @brief The direction-keeping limit (LIMIT_SCALE) where a bound is the momentum room, a wheel that cannot
 *        take part in the null-space shift, and an allocation that cannot be built (non-finite axis): hand
 *        values of the scale, the wheel torques, the achieved body torque and the counters.
 */
#include "adcs_test.h"
#include "adcs/adcs_wheels.h"
#include "adcs_test_wheels.h"

/* Three wheels on the body axes (W = I, no null space), wheel x at -29.99 mNms: its bounds are
 * [max(-2, (-30 + 29.99) / 0.01), 2] = [-1, 2] mNm. u_x = 1.5 mNm asks tau0_x = -1.5 mNm: the request is scaled
 * by 1 / 1.5 (the momentum room binds, counted as a momentum limit, not a clip); at +29.99 mNms a request of
 * tau0_x = +0.5 mNm is inside its narrowed bound [-2, 1] and passes unchanged. */
static void test_scale_momentum_bound(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-02, FSW-WHL-03, FSW-WHL-04");
    adcs_wheels_params_t p;
    adcs_wheels_params_default(&p, 0.01);
    p.limit_mode = ADCS_WHEELS_LIMIT_SCALE;
    adcs_wheels_state_t s;
    adcs_wheels_init(&s);
    adcs_wheels_in_t in = adcs_test_wheels_in(1.5e-3, 0.3e-3, 0.0);
    in.h_Nms[0] = adcs_r(-29.99e-3);
    adcs_wheels_out_t o;
    assert_int_equal(adcs_wheels_step(&p, &s, &in, &o), ADCS_OK);
    const double sc = 1.0 / 1.5;
    /* rounding of the room (h_max - h) / dt: 1e-3 from a difference of two 30e-3 values */
    const double tol = ADCS_TEST_PICK(1e-12, 1e-6, 1e-10);
    ADCS_ASSERT_NEAR(o.torque_Nm[0], -1.0e-3, tol);
    ADCS_ASSERT_NEAR(o.torque_Nm[1], -0.3e-3 * sc, tol);
    ADCS_ASSERT_NEAR(o.torque_B_achieved.v[0], 1.5e-3 * sc, tol);
    ADCS_ASSERT_NEAR(o.torque_B_achieved.v[1], 0.3e-3 * sc, tol); /* direction of u kept */
    assert_int_equal(o.clipped, 0);
    assert_int_equal(o.momentum_limited, 1);
    assert_int_equal(s.momentum_limit_count, 1);
    in = adcs_test_wheels_in(-0.5e-3, 0.0, 0.0);
    in.h_Nms[0] = adcs_r(29.99e-3);
    assert_int_equal(adcs_wheels_step(&p, &s, &in, &o), ADCS_OK);
    ADCS_ASSERT_NEAR(o.torque_Nm[0], adcs_neg(in.torque_B.v[0]), 0.0); /* W = I: tau0 = -u exactly */
    assert_int_equal(o.momentum_limited, 0);
    assert_int_equal(s.momentum_limit_count, 1);
}

/* Four wheels x, y, z and (x + y)/sqrt 2: the null vector is (1, 1, 0, -sqrt 2)/2, so the z wheel cannot shift
 * (nv_z = 0). A z request beyond its 2 mNm, in either direction, can only be scaled: s = 2 / 5, the achieved body
 * torque is s u. */
static void test_scale_wheel_outside_the_null_space(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-02");
    adcs_wheels_params_t p;
    adcs_wheels_params_default(&p, 0.01);
    p.limit_mode = ADCS_WHEELS_LIMIT_SCALE;
    p.n_wheels = 4;
    p.enabled[3] = 1;
    p.axis_B[3].v[0] = adcs_r(sqrt(0.5));
    p.axis_B[3].v[1] = adcs_r(sqrt(0.5));
    p.axis_B[3].v[2] = adcs_r(0.0);
    adcs_wheels_state_t s;
    adcs_wheels_init(&s);
    for (int c = 0; c < 2; ++c) {
        const double uz = (c == 0) ? 5.0e-3 : -5.0e-3;
        adcs_wheels_in_t in = adcs_test_wheels_in(0.0, 0.0, uz);
        adcs_wheels_out_t o;
        assert_int_equal(adcs_wheels_step(&p, &s, &in, &o), ADCS_OK);
        assert_int_equal(s.cache_null, 1);
        ADCS_ASSERT_NEAR(s.nv_inv[2], 0.0, 0.0);
        /* 24 halvings: s within 2^-24 below 0.4 */
        ADCS_ASSERT_NEAR(o.torque_Nm[2], -0.4 * uz, 2e-3 * 1.2e-7 + 1e-15);
        assert_true(fabs(ADCS_TEST_D(o.torque_Nm[2])) <= ADCS_TEST_D(p.torque_max_Nm[2]));
        ADCS_ASSERT_NEAR(o.torque_B_achieved.v[2], 0.4 * uz, 2e-3 * 1.2e-7 + 1e-15);
        ADCS_ASSERT_NEAR(o.torque_B_achieved.v[0], 0.0, ADCS_TEST_PICK(1e-18, 1e-10, 1e-11));
        ADCS_ASSERT_NEAR(o.torque_B_achieved.v[1], 0.0, ADCS_TEST_PICK(1e-18, 1e-10, 1e-11));
        assert_int_equal(o.clipped, 1);
    }
}

/* A non-finite axis (a table the FSW would refuse, reaching the module directly): neither the exact nor the
 * damped allocation can be built, W = 0, no null space, every wheel torque 0. */
static void test_allocation_not_built(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-01, FSW-WHL-05");
    adcs_wheels_params_t p;
    adcs_wheels_params_default(&p, 0.01);
    p.axis_B[1].v[1] = adcs_r(NAN);
    adcs_wheels_state_t s;
    adcs_wheels_init(&s);
    adcs_wheels_in_t in = adcs_test_wheels_in(1e-3, 1e-3, 1e-3);
    adcs_wheels_out_t o;
    assert_int_equal(adcs_wheels_step(&p, &s, &in, &o), ADCS_OK);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        for (int c = 0; c < 3; ++c) { ADCS_ASSERT_NEAR(s.W[j][c], 0.0, 0.0); }
        ADCS_ASSERT_NEAR(o.torque_Nm[j], 0.0, 0.0);
    }
    assert_int_equal(s.cache_null, 0);
    assert_int_equal(s.cache_rank_deficient, 1);
    assert_int_equal(o.rank_deficient, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_scale_momentum_bound),
        cmocka_unit_test(test_scale_wheel_outside_the_null_space),
        cmocka_unit_test(test_allocation_not_built),
    };
    return cmocka_run_group_tests_name("adcs_wheels_limits_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
