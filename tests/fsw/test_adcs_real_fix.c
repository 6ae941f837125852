/**
 * @file test_adcs_real_fix.c
 * @brief Fixed-point primitives (fix variant) against a float reference over their input range: error in
 *        LSBs of Q23.40 and SNR (CMSIS-DSP style). Bounds (docs/fixed-point.md): sin/cos/atan2 <= 1 LSB,
 *        sqrt and div <= 0.5 LSB (+ the 2^-53 relative rounding of the double reference), mul exact to
 *        round-to-nearest (checked against __int128 on the host), saturation counted, NaN propagated.
 *        Built for the fix variant only (tests/fsw/CMakeLists.txt): f64 / f32 have no fixed-point layer.
 */
#include "adcs_test.h"

#include <math.h>

#if !defined(ADCS_REAL_FIX)
#error "test_adcs_real_fix tests the fixed-point layer: build it for the fix variant only"
#endif

/* __int128 is a GCC extension, used only as the exact host reference of the product (not flight code). */
__extension__ typedef __int128 i128_t;
#define LSB (1.0 / 1099511627776.0)

typedef struct {
    double max_lsb;
    double sig;
    double err;
} stats_t;

static void acc(stats_t *s, double got, double ref)
{
    const double e = got - ref;
    const double l = fabs(e) / LSB;
    if (l > s->max_lsb) { s->max_lsb = l; }
    s->sig += ref * ref;
    s->err += e * e;
}

static double snr_db(const stats_t *s) { return (s->err > 0.0) ? 10.0 * log10(s->sig / s->err) : 999.0; }

static void test_sin_cos(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01");
    stats_t ss = {0.0, 0.0, 0.0};
    stats_t sc = {0.0, 0.0, 0.0};
    stats_t sl = {0.0, 0.0, 0.0};
    for (int k = -20000; k <= 20000; ++k) { /* [-2 pi, 2 pi] and the kinematics' tiny half-angles */
        const adcs_real_t x = adcs_r(k * (2.0 * ADCS_TEST_PI / 20000.0) + 1e-7 * k);
        const double xd = adcs_to_double(x);
        acc(&ss, adcs_to_double(adcs_sin(x)), sin(xd));
        acc(&sc, adcs_to_double(adcs_cos(x)), cos(xd));
    }
    for (int k = 0; k < 2000; ++k) { /* large arguments, up to 8e6 rad: range reduction */
        const adcs_real_t x = adcs_r(-8.0e6 + 8000.0 * k + 0.123 * k);
        acc(&sl, adcs_to_double(adcs_sin(x)), sin(adcs_to_double(x)));
    }
    print_message("[fix] sin max %.3f LSB SNR %.1f dB, cos max %.3f LSB SNR %.1f dB, large |x| max %.3f LSB\n",
                  ss.max_lsb, snr_db(&ss), sc.max_lsb, snr_db(&sc), sl.max_lsb);
    assert_true(ss.max_lsb <= 1.0);
    assert_true(sc.max_lsb <= 1.0);
    assert_true(sl.max_lsb <= 1.0 + 1e-12 * 8e6 / LSB); /* + the double reference's own reduction error */
    assert_true(snr_db(&ss) > 230.0);
}

static void test_atan2(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01");
    stats_t s = {0.0, 0.0, 0.0};
    const double mags[5] = {1e-9, 1e-5, 0.1, 1.0, 1e3};
    for (int m = 0; m < 5; ++m) {
        for (int k = 0; k < 4000; ++k) {
            const double a = -ADCS_TEST_PI + (2.0 * ADCS_TEST_PI * k) / 4000.0 + 1e-4;
            const adcs_real_t y = adcs_r(mags[m] * sin(a));
            const adcs_real_t x = adcs_r(mags[m] * cos(a));
            acc(&s, adcs_to_double(adcs_atan2(y, x)), atan2(adcs_to_double(y), adcs_to_double(x)));
        }
    }
    print_message("[fix] atan2 max %.3f LSB SNR %.1f dB\n", s.max_lsb, snr_db(&s));
    assert_true(s.max_lsb <= 1.0);
    assert_true(adcs_atan2(adcs_r(0.0), adcs_r(0.0)) == 0);
}

static void test_sqrt_div_mul(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01");
    stats_t sq = {0.0, 0.0, 0.0};
    stats_t dv = {0.0, 0.0, 0.0};
    double mul_lsb = 0.0;
    for (int k = 0; k < 20000; ++k) {
        const adcs_real_t x = adcs_r(pow(10.0, -12.0 + 18.0 * k / 20000.0)); /* 1e-12 .. 1e6 */
        acc(&sq, adcs_to_double(adcs_sqrt(x)), sqrt(adcs_to_double(x)));
        const adcs_real_t b = adcs_r(pow(10.0, -3.0 + 6.0 * ((k * 7919) % 20000) / 20000.0) * ((k & 1) ? -1.0 : 1.0));
        const adcs_real_t a = adcs_r(sin(k * 0.37));
        acc(&dv, adcs_to_double(adcs_div(a, b)), adcs_to_double(a) / adcs_to_double(b));
        const i128_t p = (i128_t)a * (i128_t)b;
        const i128_t h = (i128_t)1 << 39;
        const i128_t r = (p >= 0) ? ((p + h) >> 40) : -((-p + h) >> 40);
        const double d = fabs((double)(adcs_mul(a, b) - (int64_t)r));
        if (d > mul_lsb) { mul_lsb = d; }
    }
    print_message("[fix] sqrt max %.3f LSB SNR %.1f dB, div max %.3f LSB SNR %.1f dB, mul max %.0f LSB from exact rounding\n",
                  sq.max_lsb, snr_db(&sq), dv.max_lsb, snr_db(&dv), mul_lsb);
    assert_true(sq.max_lsb <= 0.5 + 1e-3);
    assert_true(dv.max_lsb <= 0.5 + 1e-2); /* + the double reference's rounding of results up to 1e3 */
    assert_true(mul_lsb == 0.0);
}

static void test_saturation_and_nan(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-02");
    adcs_num_sat_reset();
    const adcs_real_t big = adcs_r(8.0e6);
    assert_true(adcs_add(big, big) == ADCS_FIX_MAX);
    assert_true(adcs_sub(adcs_neg(big), big) == -ADCS_FIX_MAX);
    assert_true(adcs_mul(big, big) == ADCS_FIX_MAX);
    assert_true(adcs_mul(big, adcs_neg(big)) == -ADCS_FIX_MAX);
    assert_true(adcs_div(adcs_r(1.0), 0) == ADCS_FIX_MAX);
    assert_true(adcs_div(big, adcs_r(1e-6)) == ADCS_FIX_MAX);
    assert_true(adcs_r(1e9) == ADCS_FIX_MAX);
    assert_int_equal(adcs_num_sat_count(), 7);
    /* the class shifts: the high-gain form saturates and counts; the NIS form clamps at the same top by design
     * and does not count (a NIS that large only meets the gate) */
    assert_true(adcs_hgain_form(big) == ADCS_FIX_MAX);
    assert_int_equal(adcs_num_sat_count(), 8);
    assert_true(adcs_icov_form(big) == ADCS_FIX_MAX);
    assert_true(adcs_icov_form(adcs_neg(big)) == -ADCS_FIX_MAX);
    assert_true(adcs_icov_form(adcs_r(0.25)) == adcs_r(0.25 * 16777216.0)); /* in range: exact shift by 24 */
    assert_int_equal(adcs_num_sat_count(), 8);
    const adcs_real_t n = adcs_r(NAN);
    assert_int_equal(adcs_isfinite(n), 0);
    assert_int_equal(adcs_isfinite(adcs_mul(n, adcs_r(1.0))), 0);
    assert_int_equal(adcs_isfinite(adcs_add(adcs_r(1.0), n)), 0);
    assert_int_equal(adcs_isfinite(adcs_sqrt(n)), 0);
    /* each NaN operand of a division or atan2 alone gives NaN */
    assert_true(adcs_div(n, adcs_r(2.0)) == ADCS_FIX_NAN);
    assert_true(adcs_div(adcs_r(2.0), n) == ADCS_FIX_NAN);
    assert_true(adcs_atan2(n, adcs_r(1.0)) == ADCS_FIX_NAN);
    assert_true(adcs_atan2(adcs_r(1.0), n) == ADCS_FIX_NAN);
    assert_int_equal(adcs_isfinite(adcs_r(INFINITY)), 0);
    /* the class formats round-trip */
    ADCS_ASSERT_NEAR(adcs_cov_to_double(adcs_cov_r(1.3538e-12)), 1.3538e-12, 3e-20);
    ADCS_ASSERT_NEAR(adcs_hgain_to_double(adcs_hgain_r(1.1004e9)), 1.1004e9, 1e-9);
}

/* double -> Q23.40 rounds to nearest (half away from zero) in every binade: the code of x is round(x * 2^40).
 * For 4096 <= |x| < 8192, x * 2^40 lies in [2^52, 2^53), where a double is an integer and x * 2^40 + 0.5 is a
 * tie the FPU rounds to even: 7358.75 * 2^40 = 8091031190896640 exactly, and that is its code, not one LSB above
 * (a finding of the LCM decoder fuzz target). */
static void test_conversion_rounds_to_nearest(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01");
    assert_true(adcs_r(7358.75) == (adcs_real_t)8091031190896640LL);
    assert_true(adcs_r(-7358.75) == -(adcs_real_t)8091031190896640LL);
    assert_true(adcs_r(4096.0 + 1.0 / 1099511627776.0) == (adcs_real_t)4503599627370497LL); /* 2^52 + 1 */
    assert_true(adcs_r(1.5 / 1099511627776.0) == (adcs_real_t)2); /* a half LSB rounds away from zero */
    assert_true(adcs_r(-1.5 / 1099511627776.0) == (adcs_real_t)-2);
    assert_true(adcs_r(1.25 / 1099511627776.0) == (adcs_real_t)1);
    for (int k = 0; k < 4000; ++k) { /* odd codes in every binade from 2^-30 to 2^22, both signs */
        const double x = ldexp(1.0 + (double)(2 * k + 1) / 8192.0, (k % 53) - 30) * (((k & 1) != 0) ? -1.0 : 1.0);
        assert_true((double)adcs_r(x) == round(ldexp(x, 40))); /* libm round: exact, half away from zero */
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sin_cos),
        cmocka_unit_test(test_atan2),
        cmocka_unit_test(test_sqrt_div_mul),
        cmocka_unit_test(test_saturation_and_nan),
        cmocka_unit_test(test_conversion_rounds_to_nearest),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
