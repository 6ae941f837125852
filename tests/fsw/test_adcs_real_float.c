/**
 * @file test_adcs_real_float.c
 * @brief adcs_atan2, adcs_sin and adcs_cos of every variant against the long-double atan2l / sinl / cosl of the same
 *        (converted) arguments over dense grids: f32 and f64 (the polynomials of adcs_real.c) within 2 ulp of the
 *        result, fix (CORDIC) within 2 LSB of Q23.40 (1 LSB stated, plus the rounding of the result to Q23.40);
 *        the IEEE special cases of atan2 equal libm's; sin / cos NaN outside their domain.
 */
#include <float.h>
#include <math.h>

#include "adcs_test.h"
#include "adcs/adcs_real.h"

/* Error of r against the reference ref: in ulp of the result type (floating point) or LSB (fix). */
static double err_units(adcs_real_t r, long double ref)
{
#if defined(ADCS_REAL_FIX)
    return (double)fabsl((long double)adcs_to_double(r) - ref) * 1099511627776.0;
#else
    const adcs_real_t a = (adcs_real_t)fabsl(ref);
#if defined(ADCS_REAL_F64)
    const double ulp = nextafter(a, INFINITY) - a;
#else
    const double ulp = (double)(nextafterf(a, INFINITY) - a);
#endif
    return (double)(fabsl((long double)r - ref) / (long double)ulp);
#endif
}

/* Worst error over the grid, and the count of points (the grid is not empty). */
typedef struct {
    double worst;
    double worst_abs; /* [rad] */
    long n;
} grid_err_t;

static void check_point(grid_err_t *g, double yd, double xd)
{
    const adcs_real_t y = adcs_r(yd);
    const adcs_real_t x = adcs_r(xd);
    const long double ref = atan2l((long double)adcs_to_double(y), (long double)adcs_to_double(x));
    const adcs_real_t r = adcs_atan2(y, x);
    const double e = err_units(r, ref);
    const double ea = (double)fabsl((long double)adcs_to_double(r) - ref);
    if (e > g->worst) {
        g->worst = e;
    }
    if (ea > g->worst_abs) {
        g->worst_abs = ea;
    }
    g->n += 1;
}

static void test_atan2_dense_grid(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-06");
    grid_err_t g = {0.0, 0.0, 0};
    /* 1. every direction (400,001 angles over the circle) at radii from 1e-6 to 1e3 */
    const double radii[4] = {1.0e-6, 1.0e-2, 1.0, 1.0e3};
    for (int ri = 0; ri < 4; ++ri) {
        for (long k = 0; k <= 400000; ++k) {
            const double th = -ADCS_TEST_PI + (2.0 * ADCS_TEST_PI * (double)k / 400000.0);
            check_point(&g, radii[ri] * sin(th), radii[ri] * cos(th));
        }
    }
    /* 2. a square grid of (y, x) in [-2, 2]^2, 801 x 801 points */
    for (int i = 0; i <= 800; ++i) {
        for (int j = 0; j <= 800; ++j) {
            check_point(&g, -2.0 + (0.005 * (double)i), -2.0 + (0.005 * (double)j));
        }
    }
    /* 3. the ratios around the branch points (tan(pi/8), 1) and small ratios, both orders and all quadrants */
    const double t0[3] = {0.41421356237309504880, 1.0, 1.0e-4};
    for (int b = 0; b < 3; ++b) {
        for (int k = -2000; k <= 2000; ++k) {
            const double t = t0[b] * (1.0 + (1.0e-6 * (double)k));
            for (int q = 0; q < 4; ++q) {
                const double sy = ((q & 1) != 0) ? -1.0 : 1.0;
                const double sx = ((q & 2) != 0) ? -1.0 : 1.0;
                check_point(&g, sy * t, sx);
                check_point(&g, sy, sx * t);
            }
        }
    }
    print_message("adcs_atan2 (%s): %ld points, worst %.3f %s, worst |error| %.3e rad\n", ADCS_VARIANT_NAME, g.n,
                  g.worst, "ulp (f32/f64) or LSB (fix)", g.worst_abs);
    assert_true(g.n > 2000000);
    assert_true(g.worst <= 2.0);
#if defined(ADCS_REAL_F32)
    assert_true(g.worst_abs <= 4.8e-7); /* 2 ulp at pi */
#elif defined(ADCS_REAL_F64)
    assert_true(g.worst_abs <= 8.9e-16); /* 2 ulp at pi */
#else
    assert_true(g.worst_abs <= 2.0 * 9.0949470177292824e-13);
#endif
    /* the error angle's use: 2 atan2(|q_v|, |q4|) is exact at 0 and symmetric */
    ADCS_ASSERT_NEAR(adcs_atan2(adcs_r(0.0), adcs_r(1.0)), 0.0, 0.0);
    ADCS_ASSERT_NEAR(adcs_atan2(adcs_r(1.0), adcs_r(0.0)), ADCS_TEST_PI / 2.0, 1.0e-12 + 2.0 * ADCS_TEST_EPS);
}

#if !defined(ADCS_REAL_FIX)
/* Signed zeros, infinities and NaN as libm's atan2 (bit for bit where the result is a constant). */
static void test_atan2_special_cases(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-06");
    const adcs_real_t z = (adcs_real_t)0;
    const adcs_real_t inf = (adcs_real_t)INFINITY;
    const adcs_real_t v[9] = {z, -z, (adcs_real_t)1, (adcs_real_t)-1, inf, -inf, (adcs_real_t)3, (adcs_real_t)-3,
                              (adcs_real_t)1.0e-30};
    for (int i = 0; i < 9; ++i) {
        for (int j = 0; j < 9; ++j) {
            const adcs_real_t r = adcs_atan2(v[i], v[j]);
#if defined(ADCS_REAL_F64)
            const adcs_real_t want = atan2(v[i], v[j]);
#else
            const adcs_real_t want = atan2f(v[i], v[j]);
#endif
            /* constants: equal bits (also the sign of a zero); others within 2 ulp */
            if ((want == z) || (isinf(v[i]) != 0) || (isinf(v[j]) != 0) || (v[i] == z) || (v[j] == z)) {
                assert_true(r == want);
                assert_int_equal(signbit(r) != 0, signbit(want) != 0);
            } else {
                assert_true(err_units(r, atan2l((long double)v[i], (long double)v[j])) <= 2.0);
            }
        }
    }
    assert_true(isnan(adcs_atan2((adcs_real_t)NAN, (adcs_real_t)1)) != 0);
    assert_true(isnan(adcs_atan2((adcs_real_t)1, (adcs_real_t)NAN)) != 0);
    assert_true(isnan(adcs_atan2((adcs_real_t)NAN, -inf)) != 0);
}
#else
/* The fixed-point special cases: the axes, the extremes of the range and the "not a number" code. */
static void test_atan2_special_cases(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-06");
    const adcs_real_t lsb = (adcs_real_t)1;
    const adcs_real_t one = adcs_r(1.0);
    assert_true(adcs_atan2(0, 0) == 0);
    assert_true(adcs_atan2(0, one) == 0);
    assert_true(adcs_atan2(0, ADCS_FIX_MAX) == 0);
    const adcs_real_t pi = adcs_r(ADCS_TEST_PI);
    const adcs_real_t half_pi = adcs_r(ADCS_TEST_PI / 2.0);
    const adcs_real_t quarter_pi = adcs_r(ADCS_TEST_PI / 4.0);
    assert_true(adcs_abs(adcs_sub(adcs_atan2(0, -one), pi)) <= lsb);
    assert_true(adcs_abs(adcs_sub(adcs_atan2(one, 0), half_pi)) <= lsb);
    assert_true(adcs_abs(adcs_add(adcs_atan2(-one, 0), half_pi)) <= lsb);
    assert_true(adcs_abs(adcs_sub(adcs_atan2(ADCS_FIX_MAX, ADCS_FIX_MAX), quarter_pi)) <= lsb);
    assert_true(adcs_abs(adcs_sub(adcs_atan2(lsb, lsb), quarter_pi)) <= lsb);
    assert_true(adcs_abs(adcs_sub(adcs_atan2(-ADCS_FIX_MAX, -lsb), adcs_neg(half_pi))) <= lsb);
    assert_true(adcs_atan2(ADCS_FIX_NAN, one) == ADCS_FIX_NAN);
    assert_true(adcs_atan2(one, ADCS_FIX_NAN) == ADCS_FIX_NAN);
    assert_true(adcs_atan2(ADCS_FIX_NAN, ADCS_FIX_NAN) == ADCS_FIX_NAN);
}
#endif

/* sin and cos on x: error of each against sinl / cosl of the same (converted) argument. */
static void check_trig(grid_err_t *g, double xd)
{
    const adcs_real_t x = adcs_r(xd);
    const long double xl = (long double)adcs_to_double(x);
    const adcs_real_t r[2] = {adcs_sin(x), adcs_cos(x)};
    const long double ref[2] = {sinl(xl), cosl(xl)};
    for (int i = 0; i < 2; ++i) {
        const double e = err_units(r[i], ref[i]);
        const double ea = (double)fabsl((long double)adcs_to_double(r[i]) - ref[i]);
        g->worst = (e > g->worst) ? e : g->worst;
        g->worst_abs = (ea > g->worst_abs) ? ea : g->worst_abs;
        g->n += 1;
    }
}

static void test_sin_cos_dense_grid(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-06");
    grid_err_t g = {0.0, 0.0, 0};
    /* 1. [-2 pi, 2 pi], 1,000,001 points */
    for (long k = 0; k <= 1000000; ++k) {
        check_trig(&g, -2.0 * ADCS_TEST_PI + (4.0 * ADCS_TEST_PI * (double)k / 1.0e6));
    }
    /* 2. around the zeros and extrema k pi/2 (k up to 2000: 3142 rad), 200 points each side */
    for (int k = -2000; k <= 2000; k += 7) {
        for (int j = -200; j <= 200; ++j) { check_trig(&g, ((double)k * ADCS_TEST_PI / 2.0) + (1.0e-7 * (double)j)); }
    }
    /* 3. the flight's arguments: half rotation angles |w| dt / 2 from 1e-9 to 5 rad, log-spaced */
    for (int k = 0; k <= 20000; ++k) { check_trig(&g, 1.0e-9 * pow(5.0e9, (double)k / 20000.0)); }
#if !defined(ADCS_REAL_FIX)
    /* 4. up to the domain limit (f32 6000 rad, f64 1e6 rad) */
    const double xmax = (sizeof(adcs_real_t) == sizeof(float)) ? 6000.0 : 1.0e6;
    for (long k = 0; k <= 200000; ++k) { check_trig(&g, -xmax + (2.0 * xmax * (double)k / 200000.0)); }
#endif
    print_message("adcs_sin/cos (%s): %ld values, worst %.3f ulp (f32/f64) or LSB (fix), worst |error| %.3e\n",
                  ADCS_VARIANT_NAME, g.n, g.worst, g.worst_abs);
    assert_true(g.n > 2000000);
    assert_true(g.worst <= 2.0);
#if defined(ADCS_REAL_F32)
    assert_true(g.worst_abs <= 1.2e-7); /* 2 ulp at 1 */
#elif defined(ADCS_REAL_F64)
    assert_true(g.worst_abs <= 2.3e-16);
#else
    assert_true(g.worst_abs <= 2.0 * 9.0949470177292824e-13);
#endif
#if !defined(ADCS_REAL_FIX)
    /* outside the domain and non-finite: NaN (the step's guards act on it), never a value out of [-1, 1] */
    const adcs_real_t bad[4] = {(adcs_real_t)INFINITY, (adcs_real_t)-INFINITY, (adcs_real_t)NAN,
                                (adcs_real_t)(2.0 * xmax)};
    for (int i = 0; i < 4; ++i) {
        assert_true(isnan(adcs_sin(bad[i])) != 0);
        assert_true(isnan(adcs_cos(bad[i])) != 0);
    }
    /* exact at 0 (the sign of a zero argument is not kept: no caller needs it) */
    assert_true(adcs_sin((adcs_real_t)0) == (adcs_real_t)0);
    assert_true(adcs_cos((adcs_real_t)0) == (adcs_real_t)1);
#endif
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_atan2_dense_grid),
        cmocka_unit_test(test_sin_cos_dense_grid),
        cmocka_unit_test(test_atan2_special_cases),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
