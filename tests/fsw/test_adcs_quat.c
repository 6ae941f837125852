/**
 * @file test_adcs_quat.c
 * @brief Quaternion identities of docs/sim.md / [001 2.9-2.22, 3.9-3.10], every numeric variant.
 */
#include "adcs_test.h"
#include "adcs/adcs_quat.h"

static adcs_quat_t quat_of(double x, double y, double z, double w)
{
    adcs_quat_t q = {{adcs_r(x), adcs_r(y), adcs_r(z), adcs_r(w)}};
    (void)adcs_quat_normalize(&q, adcs_r(1e-6));
    return q;
}

static adcs_vec3_t vec_of(double x, double y, double z)
{
    adcs_vec3_t v = {{adcs_r(x), adcs_r(y), adcs_r(z)}};
    return v;
}

/* A(q (x) q') = A(q') A(q) [001 2.11] for two generic attitudes. */
static void test_composition_matches_dcm_product(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MATH-01");
    const adcs_quat_t q = quat_of(0.1, -0.5, 0.3, 0.8);
    const adcs_quat_t qp = quat_of(-0.7, 0.2, 0.4, 0.5);
    adcs_mat3_t a, ap, prod, a_comp;
    adcs_quat_to_dcm(q, &a);
    adcs_quat_to_dcm(qp, &ap);
    adcs_m3_mul(&ap, &a, &prod);
    adcs_quat_t qq = adcs_quat_mul(q, qp);
    adcs_quat_to_dcm(qq, &a_comp);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) { ADCS_ASSERT_NEAR(a_comp.m[i][j], prod.m[i][j], 4.0 * ADCS_TEST_EPS); }
    }
}

/* 90 deg about z gives the frame rotation A_z(90 deg) of [001 2.3c]: x_N seen in B is -y_B. */
static void test_dcm_of_z_rotation(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MATH-01");
    const adcs_quat_t q = adcs_quat_from_axis_angle(vec_of(0, 0, 1), adcs_r(ADCS_TEST_PI / 2.0));
    adcs_mat3_t a;
    adcs_quat_to_dcm(q, &a);
    const double expected[3][3] = {{0, 1, 0}, {-1, 0, 0}, {0, 0, 1}};
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) { ADCS_ASSERT_NEAR(a.m[i][j], expected[i][j], 2.0 * ADCS_TEST_EPS); }
    }
    const adcs_vec3_t x_B = adcs_m3_mul_v3(&a, vec_of(1, 0, 0));
    ADCS_ASSERT_NEAR(x_B.v[1], -1.0, 2.0 * ADCS_TEST_EPS);
}

/* Exact discrete propagation [001 2.19-2.21] with a constant rate about a fixed axis reproduces the
 * closed-form rotation (e sin(wt/2), cos(wt/2)). 1000 steps: float rounding grows ~linearly, so the f32
 * bound is 1000 x a few ulp. */
static void test_propagation_equals_fixed_axis_rotation(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MATH-02");
    const double rate = 0.05; /* rad/s */
    const double e[3] = {0.48, -0.6, 0.64};      /* unit axis */
    adcs_vec3_t w = vec_of(rate * e[0], rate * e[1], rate * e[2]);
    adcs_quat_t q = adcs_quat_identity();
    const int n = 1000;
    for (int k = 0; k < n; ++k) { q = adcs_quat_propagate(q, w, adcs_r(0.01)); }
    const double half = 0.5 * rate * 0.01 * n;
    /* fix: ~1 LSB (9e-13) of rounding per step over 1000 steps */
    const double tol = ADCS_TEST_PICK(1e-11, 2e-4, 1e-9);
    for (int i = 0; i < 3; ++i) { ADCS_ASSERT_NEAR(q.q[i], e[i] * sin(half), tol); }
    ADCS_ASSERT_NEAR(q.q[3], cos(half), tol);
}

/* The small-angle branch (sinc series) and the exact branch agree where they meet. */
static void test_transition_small_rate_branch_continuous(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MATH-02");
    adcs_mat4_t lo, hi;
    /* x = |w| dt/2 just below and just above 1e-4 */
    adcs_quat_transition(vec_of(0.0199998, 0, 0), adcs_r(0.01), &lo);
    adcs_quat_transition(vec_of(0.0200002, 0, 0), adcs_r(0.01), &hi);
    /* Psi_x = sin(|w| dt / 2) exactly for w along x; the bound is a few ulp of a 1e-4 quantity. */
    ADCS_ASSERT_NEAR(lo.m[0][3], sin(0.0199998 * 0.005), 4.0 * ADCS_TEST_EPS * 1e-4);
    ADCS_ASSERT_NEAR(hi.m[0][3], sin(0.0200002 * 0.005), 4.0 * ADCS_TEST_EPS * 1e-4);
    ADCS_ASSERT_NEAR(lo.m[0][0], cos(0.0199998 * 0.005), ADCS_TEST_EPS);
    /* Zero rate: identity transition. */
    adcs_mat4_t z;
    adcs_quat_transition(vec_of(0, 0, 0), adcs_r(0.01), &z);
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { ADCS_ASSERT_NEAR(z.m[i][j], (i == j) ? 1.0 : 0.0, 0.0); }
    }
}

/* q_e of identical attitudes is identity; q (x) q* is identity [001 2.13, 3.9]. */
static void test_error_of_identical_is_identity(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MATH-03");
    const adcs_quat_t q = quat_of(0.3, 0.1, -0.2, 0.9);
    const adcs_quat_t qe = adcs_quat_error(q, q);
    ADCS_ASSERT_NEAR(qe.q[0], 0.0, ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(qe.q[1], 0.0, ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(qe.q[2], 0.0, ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(fabs(adcs_to_double(qe.q[3])), 1.0, ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(adcs_quat_angle(qe), 0.0, ADCS_TEST_EPS);
}

/* Error of a 0.1 rad rotation about x: Phi = (sin 0.1, 0, 0) [001 3.10], angle = 0.1 rad. */
static void test_error_vector_and_angle(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MATH-03");
    const adcs_quat_t q_ref = adcs_quat_from_axis_angle(vec_of(1, 0, 0), adcs_r(0.1));
    const adcs_quat_t qe = adcs_quat_error(adcs_quat_identity(), q_ref);
    const adcs_vec3_t phi = adcs_quat_small_angle(qe);
    ADCS_ASSERT_NEAR(phi.v[0], sin(0.1), 2.0 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(phi.v[1], 0.0, ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(adcs_quat_angle(qe), 0.1, 2.0 * ADCS_TEST_EPS);
    /* The angle of a tiny error (1e-4 deg) is resolved, which 2 acos(q4) cannot do in float. */
    const adcs_quat_t tiny = adcs_quat_from_axis_angle(vec_of(0, 1, 0), adcs_r(1.745329e-6));
    /* fix: |q_v|^2 = 7.6e-13 is below 1 LSB of Q23.40, so the norm resolves only sqrt(LSB) = 9.5e-7
     * (docs/fixed-point.md, limitations) */
    ADCS_ASSERT_NEAR(adcs_quat_angle(tiny), 1.745329e-6, ADCS_TEST_PICK(1e-12, 1e-12, 4e-7));
}

/* Degenerate inputs to normalize: zero and NaN become identity with ADCS_E_NUMERIC; NULL is refused. */
static void test_normalize_degenerate(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MATH-04");
    adcs_quat_t z = {{adcs_r(0), adcs_r(0), adcs_r(0), adcs_r(0)}};
    assert_int_equal(adcs_quat_normalize(&z, adcs_r(1e-6)), ADCS_E_NUMERIC);
    ADCS_ASSERT_NEAR(z.q[3], 1.0, 0.0);
    adcs_quat_t n = {{adcs_r(NAN), adcs_r(0), adcs_r(0), adcs_r(1)}};
    assert_int_equal(adcs_quat_normalize(&n, adcs_r(1e-6)), ADCS_E_NUMERIC);
    assert_true(adcs_quat_isfinite(n));
    assert_int_equal(adcs_quat_normalize(NULL, adcs_r(1e-6)), ADCS_E_NULL);
    /* A valid input with negative scalar part: unit norm and q4 >= 0 afterwards (same attitude). */
    adcs_quat_t m = {{adcs_r(0), adcs_r(0), adcs_r(3), adcs_r(-4)}};
    assert_int_equal(adcs_quat_normalize(&m, adcs_r(1e-6)), ADCS_OK);
    ADCS_ASSERT_NEAR(m.q[2], -0.6, ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(m.q[3], 0.8, ADCS_TEST_EPS);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_composition_matches_dcm_product),
        cmocka_unit_test(test_dcm_of_z_rotation),
        cmocka_unit_test(test_propagation_equals_fixed_axis_rotation),
        cmocka_unit_test(test_transition_small_rate_branch_continuous),
        cmocka_unit_test(test_error_of_identical_is_identity),
        cmocka_unit_test(test_error_vector_and_angle),
        cmocka_unit_test(test_normalize_degenerate),
    };
    return cmocka_run_group_tests_name("adcs_quat_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
