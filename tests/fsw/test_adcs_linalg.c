/**
 * @file test_adcs_linalg.c
 * @brief Fixed-size linear algebra: SPD inverse (Cholesky, in place), cross products, symmetrisation.
 */
#include "adcs_test.h"
#include "adcs/adcs_linalg.h"

/* A A^-1 = I for an SPD matrix with entries spanning the EKF's scales (1e-5 .. 1e-11 on the diagonal is
 * covered by the EKF tests; here a well-conditioned matrix checks the algebra). Bound: cond ~ 10, so a few
 * ulp times 4 accumulated products. */
static void test_spd_inverse_times_matrix_is_identity(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MATH-05");
    const double a_d[4][4] = {{4.0, 1.0, 0.5, 0.2}, {1.0, 3.0, 0.3, 0.1}, {0.5, 0.3, 2.0, 0.4},
                              {0.2, 0.1, 0.4, 1.5}};
    adcs_mat4_t a, ai, prod;
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { a.m[i][j] = adcs_r(a_d[i][j]); }
    }
    assert_int_equal(adcs_m4_spd_inverse(&a, adcs_r(1e-9), &ai), ADCS_OK);
    adcs_m4_mul(&a, &ai, &prod);
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            ADCS_ASSERT_NEAR(prod.m[i][j], (i == j) ? 1.0 : 0.0, 20.0 * ADCS_TEST_EPS);
            ADCS_ASSERT_NEAR(ai.m[i][j], ai.m[j][i], 0.0); /* exactly symmetric */
        }
    }
}

/* Not positive definite (a zero pivot, a NaN): refused with ADCS_E_NUMERIC and out zero (no partial factor:
 * the factor is formed in out). */
static void test_spd_inverse_refuses_indefinite(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MATH-05");
    adcs_mat4_t a, out;
    adcs_m4_identity(&a);
    a.m[2][2] = adcs_r(0.0);
    adcs_m4_identity(&out);
    out.m[0][1] = adcs_r(7.0);
    assert_int_equal(adcs_m4_spd_inverse(&a, adcs_r(1e-9), &out), ADCS_E_NUMERIC);
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { ADCS_ASSERT_NEAR(out.m[i][j], 0.0, 0.0); }
    }
    adcs_m4_identity(&a);
    a.m[1][1] = adcs_r(NAN);
    out.m[3][3] = adcs_r(7.0);
    assert_int_equal(adcs_m4_spd_inverse(&a, adcs_r(1e-9), &out), ADCS_E_NUMERIC);
    ADCS_ASSERT_NEAR(out.m[3][3], 0.0, 0.0);
}

/* In place (a and out the same matrix): the same bits as into a separate out. */
static void test_spd_inverse_in_place_is_bit_identical(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MATH-05, MIS-MEM-01");
    const double a_d[4][4] = {{4.0, 1.0, 0.5, 0.2}, {1.0, 3.0, 0.3, 0.1}, {0.5, 0.3, 2.0, 0.4},
                              {0.2, 0.1, 0.4, 1.5}};
    adcs_mat4_t a, ai, b;
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { a.m[i][j] = adcs_r(a_d[i][j]); }
    }
    b = a;
    const adcs_mat4_t a0 = a;
    assert_int_equal(adcs_m4_spd_inverse(&a, adcs_r(1e-9), &ai), ADCS_OK);
    assert_int_equal(adcs_m4_spd_inverse(&b, adcs_r(1e-9), &b), ADCS_OK);
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            assert_memory_equal(&b.m[i][j], &ai.m[i][j], sizeof(adcs_real_t));
            assert_memory_equal(&a.m[i][j], &a0.m[i][j], sizeof(adcs_real_t)); /* out of place: a as it was */
        }
    }
}

/* Cross product via S(a) b = a x b [001 2.22], and e_x x e_y = e_z. */
static void test_skew_matches_cross(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MATH-05");
    const adcs_vec3_t a = {{adcs_r(0.3), adcs_r(-1.2), adcs_r(2.0)}};
    const adcs_vec3_t b = {{adcs_r(-0.7), adcs_r(0.4), adcs_r(1.1)}};
    adcs_mat3_t s;
    adcs_m3_skew(a, &s);
    const adcs_vec3_t sb = adcs_m3_mul_v3(&s, b);
    const adcs_vec3_t c = adcs_v3_cross(a, b);
    for (int i = 0; i < 3; ++i) { ADCS_ASSERT_NEAR(sb.v[i], c.v[i], 4.0 * ADCS_TEST_EPS); }
    ADCS_ASSERT_NEAR(c.v[0], -1.2 * 1.1 - 2.0 * 0.4, 4.0 * ADCS_TEST_EPS);
    const adcs_vec3_t ex = {{adcs_r(1), adcs_r(0), adcs_r(0)}};
    const adcs_vec3_t ey = {{adcs_r(0), adcs_r(1), adcs_r(0)}};
    ADCS_ASSERT_NEAR(adcs_v3_cross(ex, ey).v[2], 1.0, 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_spd_inverse_times_matrix_is_identity),
        cmocka_unit_test(test_spd_inverse_refuses_indefinite),
        cmocka_unit_test(test_spd_inverse_in_place_is_bit_identical),
        cmocka_unit_test(test_skew_matches_cross),
    };
    return cmocka_run_group_tests_name("adcs_linalg_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
