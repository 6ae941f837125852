/**
 * @file test_adcs_wheels.c
 * @brief Wheel allocation (tau = -pinv(A) u), torque clip, momentum refusal, counters, exclusion; per-wheel
 *        limits and the direction-keeping LIMIT_SCALE (triad and 4-wheel pyramid, hand-derived vectors).
 */
#include "adcs_test.h"
#include "adcs/adcs_wheels.h"
#include "adcs_test_wheels.h"

/* Body-axis wheels: A = I, so tau = -u exactly, and the body gets u back. */
static void test_body_axes_allocation(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-01");
    adcs_wheels_params_t p;
    adcs_wheels_state_t s;
    adcs_wheels_out_t out;
    adcs_wheels_params_default(&p, 0.01);
    assert_int_equal(adcs_wheels_params_validate(&p), ADCS_OK);
    adcs_wheels_init(&s);
    const adcs_wheels_in_t in = adcs_test_wheels_in(1e-3, -0.5e-3, 0.2e-3);
    assert_int_equal(adcs_wheels_step(&p, &s, &in, &out), ADCS_OK);
    ADCS_ASSERT_NEAR(out.torque_Nm[0], -1e-3, 1e-3 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(out.torque_Nm[1], 0.5e-3, 1e-3 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(out.torque_Nm[2], -0.2e-3, 1e-3 * ADCS_TEST_EPS);
    assert_true(adcs_to_double(out.torque_Nm[3]) == 0.0);
    assert_int_equal(out.enabled[3], 0);
    for (int i = 0; i < 3; ++i) { ADCS_ASSERT_NEAR(out.torque_B_achieved.v[i], in.torque_B.v[i], 1e-3 * ADCS_TEST_EPS); }
    assert_int_equal(out.clipped, 0);
    assert_int_equal(s.torque_clip_count, 0);
}

/* Four wheels: x, y, z and a skew wheel along (1,1,1)/sqrt(3). A A^T = I + (1/3) 1 1^T, pinv gives the
 * minimum-norm split; the achieved body torque equals the request (checked through -A tau = u). For
 * u = (1,1,1) e-4: (A A^T)^-1 u = u / 2, so tau_xyz = -0.5e-4 and tau_skew = -sqrt(3)/2 e-4. */
static void test_four_wheel_pinv(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-01");
    adcs_wheels_params_t p;
    adcs_wheels_state_t s;
    adcs_wheels_out_t out;
    adcs_wheels_params_default(&p, 0.01);
    p.n_wheels = 4;
    p.enabled[3] = 1;
    const double k = 1.0 / sqrt(3.0);
    p.axis_B[3].v[0] = adcs_r(k);
    p.axis_B[3].v[1] = adcs_r(k);
    p.axis_B[3].v[2] = adcs_r(k);
    assert_int_equal(adcs_wheels_params_validate(&p), ADCS_OK);
    adcs_wheels_init(&s);
    const adcs_wheels_in_t in = adcs_test_wheels_in(1e-4, 1e-4, 1e-4);
    (void)adcs_wheels_step(&p, &s, &in, &out);
    for (int j = 0; j < 3; ++j) { ADCS_ASSERT_NEAR(out.torque_Nm[j], -0.5e-4, 1e-4 * 8.0 * ADCS_TEST_EPS); }
    ADCS_ASSERT_NEAR(out.torque_Nm[3], -0.5e-4 * sqrt(3.0), 1e-4 * 8.0 * ADCS_TEST_EPS);
    for (int i = 0; i < 3; ++i) { ADCS_ASSERT_NEAR(out.torque_B_achieved.v[i], 1e-4, 1e-4 * 8.0 * ADCS_TEST_EPS); }
    assert_int_equal(out.rank_deficient, 0);
}

/* Per-wheel clip at 2 mNm, counted once per clipped wheel-step. */
static void test_torque_clip_counted(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-02, FSW-WHL-04");
    adcs_wheels_params_t p;
    adcs_wheels_state_t s;
    adcs_wheels_out_t out;
    adcs_wheels_params_default(&p, 0.01);
    adcs_wheels_init(&s);
    const adcs_wheels_in_t in = adcs_test_wheels_in(5e-3, -3e-3, 1e-3);
    for (int k = 0; k < 3; ++k) { (void)adcs_wheels_step(&p, &s, &in, &out); }
    /* clipped values are the limit itself, exactly as stored in the variant */
    ADCS_ASSERT_NEAR(out.torque_Nm[0], -adcs_to_double(p.torque_max_Nm[0]), 0.0);
    ADCS_ASSERT_NEAR(out.torque_Nm[1], adcs_to_double(p.torque_max_Nm[1]), 0.0);
    ADCS_ASSERT_NEAR(out.torque_Nm[2], -1e-3, 1e-3 * ADCS_TEST_EPS);
    assert_int_equal(out.clipped, 2);
    assert_int_equal(s.torque_clip_count, 6);
    assert_int_equal(s.momentum_limit_count, 0);
}

/* Momentum refusal: h = 29.99 mNms, a motor torque of +2 mNm over 10 ms would reach 30.01 mNms: only
 * (30 - 29.99)/0.01 = 1 mNm is allowed. A wheel at +30 mNms may not be pushed further but may be
 * commanded back. Negative direction symmetric. */
static void test_momentum_refusal(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-03, FSW-WHL-04");
    adcs_wheels_params_t p;
    adcs_wheels_state_t s;
    adcs_wheels_out_t out;
    adcs_wheels_params_default(&p, 0.01);
    adcs_wheels_init(&s);
    adcs_wheels_in_t in = adcs_test_wheels_in(-2e-3, -2e-3, 2e-3); /* motor torques +2, +2, -2 mNm */
    in.h_Nms[0] = adcs_r(29.99e-3);
    in.h_Nms[1] = adcs_r(30.0e-3);
    in.h_Nms[2] = adcs_r(-29.995e-3);
    (void)adcs_wheels_step(&p, &s, &in, &out);
    /* The room (h_max - h)/dt differences nearby numbers: each stored h is off by up to half an ulp of 0.03
     * (f32: 9e-10, f64: 2e-18), divided by dt = 0.01 -> bound 2 ulp / dt (f32 4e-7, f64 1e-14). */
    /* fix: 0.5 LSB (4.5e-13) per stored h, / dt -> 1e-10; 4e-10 allows the rounding of the division */
    const double tol = ADCS_TEST_PICK(1e-14, 4e-7, 4e-10);
    ADCS_ASSERT_NEAR(out.torque_Nm[0], 1e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_Nm[1], 0.0, tol);
    ADCS_ASSERT_NEAR(out.torque_Nm[2], -0.5e-3, tol);
    assert_int_equal(out.momentum_limited, 3);
    assert_int_equal(s.momentum_limit_count, 3);
    /* back toward zero is always allowed */
    in = adcs_test_wheels_in(2e-3, 0.0, 0.0);
    in.h_Nms[0] = adcs_r(30.5e-3);
    (void)adcs_wheels_step(&p, &s, &in, &out);
    ADCS_ASSERT_NEAR(out.torque_Nm[0], -2e-3, 2e-3 * ADCS_TEST_EPS);
    assert_int_equal(out.momentum_limited, 0);
    /* beyond the limit, further out is refused entirely */
    in = adcs_test_wheels_in(-1e-3, 0.0, 0.0);
    in.h_Nms[0] = adcs_r(30.5e-3);
    (void)adcs_wheels_step(&p, &s, &in, &out);
    assert_true(adcs_to_double(out.torque_Nm[0]) == 0.0);
    assert_int_equal(s.momentum_limit_count, 4);
}

/* Excluded wheel (z, by input and by configuration): its torque is exactly 0 and the rest is the least-
 * squares allocation over x, y (rank 2: damped, 1e-6 relative shrink). */
static void test_excluded_wheel_zero(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-05");
    adcs_wheels_params_t p;
    adcs_wheels_state_t s;
    adcs_wheels_out_t out;
    adcs_wheels_params_default(&p, 0.01);
    adcs_wheels_init(&s);
    adcs_wheels_in_t in = adcs_test_wheels_in(1e-3, 1e-3, 1e-3);
    in.enabled[2] = 0;
    (void)adcs_wheels_step(&p, &s, &in, &out);
    assert_true(adcs_to_double(out.torque_Nm[2]) == 0.0);
    assert_int_equal(out.enabled[2], 0);
    assert_int_equal(out.rank_deficient, 1);
    assert_int_equal(s.rank_deficient_count, 1);
    ADCS_ASSERT_NEAR(out.torque_Nm[0], -1e-3, 1e-3 * 2e-6);
    ADCS_ASSERT_NEAR(out.torque_Nm[1], -1e-3, 1e-3 * 2e-6);
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[2], 0.0, 0.0);
    p.enabled[0] = 0;
    in.enabled[2] = 1;
    (void)adcs_wheels_step(&p, &s, &in, &out);
    assert_true(adcs_to_double(out.torque_Nm[0]) == 0.0);
    /* all excluded: all zero */
    p.enabled[1] = 0;
    p.enabled[2] = 0;
    (void)adcs_wheels_step(&p, &s, &in, &out);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { assert_true(adcs_to_double(out.torque_Nm[j]) == 0.0); }
}

/* Four wheels: x, y, z and a skew wheel; every output of a step (torques, body torque, flags). */
static void four_wheel_params(adcs_wheels_params_t *p)
{
    adcs_wheels_params_default(p, 0.01);
    p->n_wheels = 4;
    p->enabled[3] = 1;
    const double k = 1.0 / sqrt(3.0);
    for (int c = 0; c < 3; ++c) { p->axis_B[3].v[c] = adcs_r(k); }
}

static void assert_same_out(const adcs_wheels_out_t *a, const adcs_wheels_out_t *b)
{
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        assert_true(adcs_to_double(a->torque_Nm[j]) == adcs_to_double(b->torque_Nm[j]));
        assert_int_equal(a->enabled[j], b->enabled[j]);
    }
    for (int c = 0; c < 3; ++c) {
        assert_true(adcs_to_double(a->torque_B_achieved.v[c]) == adcs_to_double(b->torque_B_achieved.v[c]));
    }
    assert_int_equal(a->clipped, b->clipped);
    assert_int_equal(a->momentum_limited, b->momentum_limited);
    assert_int_equal(a->rank_deficient, b->rank_deficient);
}

/* The allocation is cached per enabled set: a running state whose set changes (a wheel excluded, as FDIR
 * does, then the configuration changed, then back) gives, step for step, exactly what a fresh state gives. */
static void test_cache_follows_enabled_set(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-01, FSW-WHL-05");
    adcs_wheels_params_t p;
    four_wheel_params(&p);
    adcs_wheels_state_t run;
    adcs_wheels_init(&run);
    /* enabled sets: all, skew wheel out, x out (exact with the skew wheel), x and skew out (rank 2), all */
    const int32_t sets[5][ADCS_WHEELS_MAX] = {{1, 1, 1, 1}, {1, 1, 1, 0}, {0, 1, 1, 1}, {0, 1, 1, 0}, {1, 1, 1, 1}};
    const int32_t rank_def[5] = {0, 0, 0, 1, 0};
    for (int k = 0; k < 5; ++k) {
        for (int rep = 0; rep < 2; ++rep) {
            adcs_wheels_in_t in = adcs_test_wheels_in(0.7e-3, -0.4e-3, 0.9e-3);
            for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { in.enabled[j] = sets[k][j]; }
            adcs_wheels_state_t fresh;
            adcs_wheels_init(&fresh);
            adcs_wheels_out_t o_run;
            adcs_wheels_out_t o_fresh;
            assert_int_equal(adcs_wheels_step(&p, &run, &in, &o_run), ADCS_OK);
            assert_int_equal(adcs_wheels_step(&p, &fresh, &in, &o_fresh), ADCS_OK);
            assert_same_out(&o_run, &o_fresh);
            assert_int_equal(o_run.rank_deficient, rank_def[k]);
            for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
                if (sets[k][j] == 0) {
                    assert_true(adcs_to_double(o_run.torque_Nm[j]) == 0.0);
                }
            }
            if (rank_def[k] == 0) {
                /* exact: the body gets the request */
                for (int c = 0; c < 3; ++c) {
                    ADCS_ASSERT_NEAR(o_run.torque_B_achieved.v[c], in.torque_B.v[c], 1e-3 * 8.0 * ADCS_TEST_EPS);
                }
            }
        }
    }
    assert_int_equal(run.rank_deficient_count, 2);
    /* the configuration flags take part in the set as well */
    p.enabled[1] = 0;
    adcs_wheels_in_t in = adcs_test_wheels_in(0.7e-3, -0.4e-3, 0.9e-3);
    adcs_wheels_state_t fresh;
    adcs_wheels_init(&fresh);
    adcs_wheels_out_t o_run;
    adcs_wheels_out_t o_fresh;
    (void)adcs_wheels_step(&p, &run, &in, &o_run);
    (void)adcs_wheels_step(&p, &fresh, &in, &o_fresh);
    assert_same_out(&o_run, &o_fresh);
    assert_true(adcs_to_double(o_run.torque_Nm[1]) == 0.0);
}

/* adcs_wheels_prepare builds the cache ahead of the first step; that step then gives what a lazily built
 * cache gives. A prepared set that the step does not use is simply rebuilt. */
static void test_prepare(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-01");
    adcs_wheels_params_t p;
    four_wheel_params(&p);
    const int32_t all[ADCS_WHEELS_MAX] = {1, 1, 1, 1};
    adcs_wheels_state_t prepared;
    adcs_wheels_state_t lazy;
    adcs_wheels_init(&prepared);
    adcs_wheels_init(&lazy);
    assert_int_equal(adcs_wheels_prepare(NULL, &prepared, all), ADCS_E_NULL);
    assert_int_equal(adcs_wheels_prepare(&p, NULL, all), ADCS_E_NULL);
    assert_int_equal(adcs_wheels_prepare(&p, &prepared, NULL), ADCS_E_NULL);
    assert_int_equal(adcs_wheels_prepare(&p, &prepared, all), ADCS_OK);
    assert_int_equal(prepared.cache_mask, 15);
    assert_int_equal(prepared.rank_deficient_count, 0);
    adcs_wheels_in_t in = adcs_test_wheels_in(1e-4, 1e-4, 1e-4);
    adcs_wheels_out_t o_p;
    adcs_wheels_out_t o_l;
    (void)adcs_wheels_step(&p, &prepared, &in, &o_p);
    (void)adcs_wheels_step(&p, &lazy, &in, &o_l);
    assert_same_out(&o_p, &o_l);
    in.enabled[0] = 0;
    (void)adcs_wheels_step(&p, &prepared, &in, &o_p);
    (void)adcs_wheels_step(&p, &lazy, &in, &o_l);
    assert_same_out(&o_p, &o_l);
    assert_int_equal(prepared.cache_mask, 14);
}

/* A non-finite request is refused: ADCS_E_INPUT, every torque 0, counters untouched; the step after it is
 * normal again. */
static void test_nonfinite_request_refused(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-05");
    adcs_wheels_params_t p;
    four_wheel_params(&p);
    adcs_wheels_state_t s;
    adcs_wheels_init(&s);
    adcs_wheels_in_t in = adcs_test_wheels_in(5e-3, 1e-3, 1e-3); /* would clip */
    in.torque_B.v[1] = adcs_r(NAN);
    adcs_wheels_out_t out;
    assert_int_equal(adcs_wheels_step(&p, &s, &in, &out), ADCS_E_INPUT);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        assert_true(adcs_to_double(out.torque_Nm[j]) == 0.0);
        assert_int_equal(out.enabled[j], 1);
    }
    for (int c = 0; c < 3; ++c) { assert_true(adcs_to_double(out.torque_B_achieved.v[c]) == 0.0); }
    assert_int_equal(out.clipped, 0);
    assert_int_equal(s.torque_clip_count, 0);
    assert_int_equal(s.momentum_limit_count, 0);
    assert_int_equal(s.rank_deficient_count, 0);
    in = adcs_test_wheels_in(1e-4, 1e-4, 1e-4);
    assert_int_equal(adcs_wheels_step(&p, &s, &in, &out), ADCS_OK);
    ADCS_ASSERT_NEAR(out.torque_Nm[3], -0.5e-4 * sqrt(3.0), 1e-4 * 8.0 * ADCS_TEST_EPS);
}

/* Four wheels in one plane (z = 0): rank 2, damped least squares; the in-plane part of the request is met
 * (to the 1e-6 relative damping), nothing reaches z, and it is counted as rank deficient every step. */
static void test_coplanar_wheels_damped(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-01");
    adcs_wheels_params_t p;
    adcs_wheels_params_default(&p, 0.01);
    p.n_wheels = 4;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        const double t = 0.25 * ADCS_TEST_PI + 0.5 * ADCS_TEST_PI * (double)j;
        p.axis_B[j].v[0] = adcs_r(cos(t));
        p.axis_B[j].v[1] = adcs_r(sin(t));
        p.axis_B[j].v[2] = adcs_r(0.0);
        p.enabled[j] = 1;
    }
    assert_int_equal(adcs_wheels_params_validate(&p), ADCS_OK);
    adcs_wheels_state_t s;
    adcs_wheels_init(&s);
    const adcs_wheels_in_t in = adcs_test_wheels_in(0.6e-3, -0.3e-3, 0.5e-3);
    adcs_wheels_out_t out;
    for (int k = 0; k < 3; ++k) { assert_int_equal(adcs_wheels_step(&p, &s, &in, &out), ADCS_OK); }
    assert_int_equal(out.rank_deficient, 1);
    assert_int_equal(s.rank_deficient_count, 3);
    /* f32: the damped inverse carries 1/lambda = 1e6 on the null space of A^T A: 1e6 x eps of the axes */
    const double tol = ADCS_TEST_PICK(1e-3 * 1e-5, 1e-3 * 0.05, 1e-3 * 1e-4);
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[0], 0.6e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[1], -0.3e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[2], 0.0, 0.0);
    /* minimum norm: tau_j = -a_j . u / 2 */
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        const double d = 0.6e-3 * adcs_to_double(p.axis_B[j].v[0]) - 0.3e-3 * adcs_to_double(p.axis_B[j].v[1]);
        ADCS_ASSERT_NEAR(out.torque_Nm[j], -0.5 * d, tol);
    }
}

/* LIMIT_SCALE on the UYS-1 triad (A = I, tau0 = -u, no null space): the request is scaled by the closed-form
 * s = min over the wheels out of bounds of tmax / |tau0_j|; the body torque stays parallel to u. */
static void test_scale_triad(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-02");
    adcs_wheels_params_t p;
    adcs_wheels_state_t s;
    adcs_wheels_out_t out;
    adcs_wheels_params_default(&p, 0.01);
    p.limit_mode = ADCS_WHEELS_LIMIT_SCALE;
    assert_int_equal(adcs_wheels_params_validate(&p), ADCS_OK);
    adcs_wheels_init(&s);
    /* tau0 = (-4, -1, 0.5) mNm, tmax 2 mNm: s = 2/4 = 0.5 */
    const adcs_wheels_in_t in = adcs_test_wheels_in(4e-3, 1e-3, -0.5e-3);
    assert_int_equal(adcs_wheels_step(&p, &s, &in, &out), ADCS_OK);
    assert_int_equal(s.cache_null, 0);
    const double tol = 4e-3 * 4.0 * ADCS_TEST_EPS;
    ADCS_ASSERT_NEAR(out.torque_Nm[0], -2e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_Nm[1], -0.5e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_Nm[2], 0.25e-3, tol);
    for (int c = 0; c < 3; ++c) { ADCS_ASSERT_NEAR(out.torque_B_achieved.v[c], 0.5 * ADCS_TEST_D(in.torque_B.v[c]), tol); }
    assert_int_equal(out.clipped, 1);
    assert_int_equal(out.momentum_limited, 0);
    assert_int_equal(s.torque_clip_count, 1);
    /* the same request clipped per wheel: the direction changes (x clipped alone) */
    p.limit_mode = ADCS_WHEELS_LIMIT_CLIP;
    (void)adcs_wheels_step(&p, &s, &in, &out);
    ADCS_ASSERT_NEAR(out.torque_Nm[0], -2e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_Nm[1], -1e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_Nm[2], 0.5e-3, tol);
    /* within the limits both modes give the allocation itself */
    p.limit_mode = ADCS_WHEELS_LIMIT_SCALE;
    const adcs_wheels_in_t small = adcs_test_wheels_in(1e-3, -0.5e-3, 0.2e-3);
    (void)adcs_wheels_step(&p, &s, &small, &out);
    ADCS_ASSERT_NEAR(out.torque_Nm[0], -1e-3, 1e-3 * ADCS_TEST_EPS);
    for (int c = 0; c < 3; ++c) { assert_true(out.torque_B_achieved.v[c] == small.torque_B.v[c]); }
    assert_int_equal(out.clipped, 0);
}

/* Different limits per wheel, both modes; and the momentum room as the binding bound. */
static void test_per_wheel_limits(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-02, FSW-WHL-03");
    adcs_wheels_params_t p;
    adcs_wheels_state_t s;
    adcs_wheels_out_t out;
    adcs_wheels_params_default(&p, 0.01);
    p.torque_max_Nm[1] = adcs_r(0.5e-3);
    p.h_max_Nms[2] = adcs_r(10e-3);
    adcs_wheels_init(&s);
    adcs_wheels_in_t in = adcs_test_wheels_in(1e-3, 1e-3, 0.0);
    const double tol = 1e-3 * 4.0 * ADCS_TEST_EPS;
    (void)adcs_wheels_step(&p, &s, &in, &out); /* clip: wheel y alone at its 0.5 mNm */
    ADCS_ASSERT_NEAR(out.torque_Nm[0], -1e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_Nm[1], -0.5e-3, tol);
    assert_int_equal(out.clipped, 1);
    p.limit_mode = ADCS_WHEELS_LIMIT_SCALE; /* scale: both halved */
    (void)adcs_wheels_step(&p, &s, &in, &out);
    ADCS_ASSERT_NEAR(out.torque_Nm[0], -0.5e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_Nm[1], -0.5e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[0], 0.5e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[1], 0.5e-3, tol);
    /* wheel z at 9.995 of its own 10 mNms: 0.5 mNm of room; motor torque +1 mNm requested with x +2 mNm */
    in = adcs_test_wheels_in(-2e-3, 0.0, -1e-3);
    in.h_Nms[2] = adcs_r(9.995e-3);
    (void)adcs_wheels_step(&p, &s, &in, &out);
    /* fix: the room (h_max - h)/dt is exact to 1e-10 (test_momentum_refusal) */
    const double tol_h = ADCS_TEST_PICK(1e-14, 4e-7, 4e-10);
    ADCS_ASSERT_NEAR(out.torque_Nm[2], 0.5e-3, tol_h);
    ADCS_ASSERT_NEAR(out.torque_Nm[0], 1e-3, 2.0 * tol_h);
    assert_int_equal(out.clipped, 0);
    assert_int_equal(out.momentum_limited, 1);
    /* the same momentum on wheel x, whose limit is 30 mNms: nothing binds */
    in = adcs_test_wheels_in(-2e-3, 0.0, -1e-3);
    in.h_Nms[0] = adcs_r(9.995e-3);
    (void)adcs_wheels_step(&p, &s, &in, &out);
    ADCS_ASSERT_NEAR(out.torque_Nm[0], 2e-3, tol);
    assert_int_equal(out.momentum_limited, 0);
}

/* A 4-wheel pyramid: a_1,2 = (+-sin b, 0, cos b), a_3,4 = (0, +-sin b, cos b), cos b = 1/sqrt(3). A A^T = (4/3) I,
 * so tau0 = -(3/4) A^T u; the null space is n = (1, 1, -1, -1) / 2. */
static void pyramid_params(adcs_wheels_params_t *p)
{
    adcs_wheels_params_default(p, 0.01);
    const double c = 1.0 / sqrt(3.0);
    const double sb = sqrt(2.0 / 3.0);
    const double ax[4][3] = {{sb, 0.0, c}, {-sb, 0.0, c}, {0.0, sb, c}, {0.0, -sb, c}};
    p->n_wheels = 4;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        for (int k = 0; k < 3; ++k) { p->axis_B[j].v[k] = adcs_r(ax[j][k]); }
        p->enabled[j] = 1;
    }
    p->limit_mode = ADCS_WHEELS_LIMIT_SCALE;
}

/* The null vector: unit, A nv = 0, largest-magnitude element positive (the first of the equal ones here). */
static void test_pyramid_null_vector(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-01");
    adcs_wheels_params_t p;
    pyramid_params(&p);
    assert_int_equal(adcs_wheels_params_validate(&p), ADCS_OK);
    adcs_wheels_state_t s;
    adcs_wheels_init(&s);
    const int32_t all[ADCS_WHEELS_MAX] = {1, 1, 1, 1};
    (void)adcs_wheels_prepare(&p, &s, all);
    assert_int_equal(s.cache_null, 1);
    double n2 = 0.0;
    for (int k = 0; k < 3; ++k) {
        double acc = 0.0;
        for (int j = 0; j < 4; ++j) { acc += adcs_to_double(p.axis_B[j].v[k]) * adcs_to_double(s.nv[j]); }
        ADCS_ASSERT_NEAR(acc, 0.0, 8.0 * ADCS_TEST_EPS);
    }
    for (int j = 0; j < 4; ++j) {
        n2 += adcs_to_double(s.nv[j]) * adcs_to_double(s.nv[j]);
        ADCS_ASSERT_NEAR(fabs(adcs_to_double(s.nv[j])), 0.5, 8.0 * ADCS_TEST_EPS);
    }
    ADCS_ASSERT_NEAR(n2, 1.0, 8.0 * ADCS_TEST_EPS);
    assert_true(adcs_to_double(s.nv[0]) > 0.0);
    /* three wheels: no null space */
    const int32_t three[ADCS_WHEELS_MAX] = {1, 1, 1, 0};
    (void)adcs_wheels_prepare(&p, &s, three);
    assert_int_equal(s.cache_null, 0);
}

/* Wheel 1 is limited to 1 mNm: a pure z request of 1.4 mNm per wheel is met in full through the null space
 * (tau = -1.4 (1, 1, 1, 1) + alpha n, alpha/2 in [0.4, 0.6] mNm, the smallest: tau = (-1, -1, -1.8, -1.8)). */
static void test_pyramid_null_space_meets_request(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-02");
    adcs_wheels_params_t p;
    pyramid_params(&p);
    p.torque_max_Nm[0] = adcs_r(1e-3);
    adcs_wheels_state_t s;
    adcs_wheels_init(&s);
    const double c = 1.0 / sqrt(3.0);
    const double uz = 1.4e-3 / (0.75 * c);
    const adcs_wheels_in_t in = adcs_test_wheels_in(0.0, 0.0, uz);
    adcs_wheels_out_t out;
    assert_int_equal(adcs_wheels_step(&p, &s, &in, &out), ADCS_OK);
    const double tol = ADCS_TEST_PICK(1e-15, 2e-9, 1e-11);
    ADCS_ASSERT_NEAR(out.torque_Nm[0], -1.0e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_Nm[1], -1.0e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_Nm[2], -1.8e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_Nm[3], -1.8e-3, tol);
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[0], 0.0, tol);
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[1], 0.0, tol);
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[2], uz, 4.0 * tol);
    assert_int_equal(out.clipped, 1); /* tau0_1 = -1.4 mNm exceeded its 1 mNm */
    assert_int_equal(out.momentum_limited, 0);
}

/* A larger request is scaled: tau0 = -3 mNm on every wheel; the best is s = 1.5 / 3 = 0.5 with the shift
 * alpha / 2 = 0.5 mNm (bisection: s to 2^-24). The body gets s u. */
static void test_pyramid_scaled_parallel(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-02");
    adcs_wheels_params_t p;
    pyramid_params(&p);
    p.torque_max_Nm[0] = adcs_r(1e-3);
    adcs_wheels_state_t s;
    adcs_wheels_init(&s);
    const double c = 1.0 / sqrt(3.0);
    const double uz = 3.0e-3 / (0.75 * c);
    adcs_wheels_in_t in = adcs_test_wheels_in(0.0, 0.0, uz);
    adcs_wheels_out_t out;
    (void)adcs_wheels_step(&p, &s, &in, &out);
    const double ds = 1.0 / 16777216.0; /* bisection resolution of s */
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[2], 0.5 * uz, 2.0 * ds * uz + ADCS_TEST_PICK(1e-15, 2e-9, 1e-11));
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[0], 0.0, ADCS_TEST_PICK(1e-15, 2e-9, 1e-11));
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[1], 0.0, ADCS_TEST_PICK(1e-15, 2e-9, 1e-11));
    ADCS_ASSERT_NEAR(out.torque_Nm[0], -1e-3, 3e-3 * 2.0 * ds);
    ADCS_ASSERT_NEAR(out.torque_Nm[2], -2e-3, 3e-3 * 2.0 * ds);
    for (int j = 0; j < 4; ++j) {
        assert_true(fabs(adcs_to_double(out.torque_Nm[j])) <= adcs_to_double(p.torque_max_Nm[j]));
    }
    assert_int_equal(out.clipped, 4);
    /* any direction: the body torque stays parallel to u (|u x b| / (|u| |b|) small), its size s |u| */
    const double dirs[3][3] = {{1e-3, -2e-3, 3e-3}, {-5e-3, 1e-3, 0.5e-3}, {2e-3, 2e-3, -4e-3}};
    for (int k = 0; k < 3; ++k) {
        in = adcs_test_wheels_in(dirs[k][0], dirs[k][1], dirs[k][2]);
        (void)adcs_wheels_step(&p, &s, &in, &out);
        double b[3];
        double un = 0.0;
        double bn = 0.0;
        for (int i = 0; i < 3; ++i) {
            b[i] = adcs_to_double(out.torque_B_achieved.v[i]);
            un += dirs[k][i] * dirs[k][i];
            bn += b[i] * b[i];
        }
        const double cx = dirs[k][1] * b[2] - dirs[k][2] * b[1];
        const double cy = dirs[k][2] * b[0] - dirs[k][0] * b[2];
        const double cz = dirs[k][0] * b[1] - dirs[k][1] * b[0];
        const double sin_angle = sqrt(cx * cx + cy * cy + cz * cz) / sqrt(un * bn);
        ADCS_ASSERT_NEAR(sin_angle, 0.0, ADCS_TEST_PICK(1e-12, 1e-5, 1e-8));
        assert_true(sqrt(bn) < sqrt(un));
        for (int j = 0; j < 4; ++j) {
            assert_true(fabs(adcs_to_double(out.torque_Nm[j])) <= adcs_to_double(p.torque_max_Nm[j]));
        }
    }
    /* three of the four wheels (no null space): the closed form, also parallel */
    in = adcs_test_wheels_in(1e-3, -2e-3, 3e-3);
    in.enabled[3] = 0;
    (void)adcs_wheels_step(&p, &s, &in, &out);
    assert_true(adcs_to_double(out.torque_Nm[3]) == 0.0);
    for (int j = 0; j < 3; ++j) {
        assert_true(fabs(adcs_to_double(out.torque_Nm[j])) <= adcs_to_double(p.torque_max_Nm[j]));
    }
}

/* The momentum room binds in the pyramid: wheel 3 near its limit, the null space and the scale respect it. */
static void test_pyramid_momentum(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-WHL-03");
    adcs_wheels_params_t p;
    pyramid_params(&p);
    adcs_wheels_state_t s;
    adcs_wheels_init(&s);
    const double c = 1.0 / sqrt(3.0);
    adcs_wheels_in_t in = adcs_test_wheels_in(0.0, 0.0, -1.0e-3 / (0.75 * c)); /* tau0 = +1 mNm on every wheel */
    in.h_Nms[2] = adcs_r(29.996e-3);                              /* wheel 3: 0.4 mNm of room */
    adcs_wheels_out_t out;
    (void)adcs_wheels_step(&p, &s, &in, &out);
    const double tol_h = ADCS_TEST_PICK(1e-14, 4e-7, 4e-10);
    /* tau = 1 + alpha n: wheel 3 needs alpha/2 >= 0.6 mNm (n_3 = -1/2), the others allow it: met in full */
    ADCS_ASSERT_NEAR(out.torque_Nm[2], 0.4e-3, tol_h);
    ADCS_ASSERT_NEAR(out.torque_Nm[3], 0.4e-3, tol_h);
    ADCS_ASSERT_NEAR(out.torque_Nm[0], 1.6e-3, tol_h);
    ADCS_ASSERT_NEAR(out.torque_B_achieved.v[2], ADCS_TEST_D(in.torque_B.v[2]), 4.0 * tol_h);
    assert_int_equal(out.momentum_limited, 1);
    assert_int_equal(out.clipped, 0);
    /* beyond its limit, wheel 3 may not be pushed further out at all: its torque <= 0 */
    in.h_Nms[2] = adcs_r(30.5e-3);
    (void)adcs_wheels_step(&p, &s, &in, &out);
    assert_true(adcs_to_double(out.torque_Nm[2]) <= 0.0);
    for (int j = 0; j < 4; ++j) { assert_true(fabs(adcs_to_double(out.torque_Nm[j])) <= adcs_to_double(p.torque_max_Nm[j])); }
}

static void test_params_validation(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01");
    adcs_wheels_params_t p;
    adcs_wheels_params_default(&p, 0.01);
    assert_int_equal(adcs_wheels_params_validate(NULL), ADCS_E_NULL);
    p.n_wheels = 5;
    assert_int_equal(adcs_wheels_params_validate(&p), ADCS_E_PARAM);
    adcs_wheels_params_default(&p, 0.01);
    p.axis_B[1].v[1] = adcs_r(1.1);
    assert_int_equal(adcs_wheels_params_validate(&p), ADCS_E_PARAM);
    adcs_wheels_params_default(&p, 0.01);
    p.torque_max_Nm[3] = adcs_r(0.0); /* every slot is checked, installed or not */
    assert_int_equal(adcs_wheels_params_validate(&p), ADCS_E_PARAM);
    adcs_wheels_params_default(&p, 0.01);
    p.h_max_Nms[1] = adcs_r(INFINITY);
    assert_int_equal(adcs_wheels_params_validate(&p), ADCS_E_PARAM);
    adcs_wheels_params_default(&p, 0.01);
    p.enabled[0] = 2;
    assert_int_equal(adcs_wheels_params_validate(&p), ADCS_E_PARAM);
    adcs_wheels_params_default(&p, 0.01);
    p.limit_mode = 2;
    assert_int_equal(adcs_wheels_params_validate(&p), ADCS_E_PARAM);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_body_axes_allocation),
        cmocka_unit_test(test_four_wheel_pinv),
        cmocka_unit_test(test_torque_clip_counted),
        cmocka_unit_test(test_momentum_refusal),
        cmocka_unit_test(test_excluded_wheel_zero),
        cmocka_unit_test(test_cache_follows_enabled_set),
        cmocka_unit_test(test_prepare),
        cmocka_unit_test(test_nonfinite_request_refused),
        cmocka_unit_test(test_coplanar_wheels_damped),
        cmocka_unit_test(test_scale_triad),
        cmocka_unit_test(test_per_wheel_limits),
        cmocka_unit_test(test_pyramid_null_vector),
        cmocka_unit_test(test_pyramid_null_space_meets_request),
        cmocka_unit_test(test_pyramid_scaled_parallel),
        cmocka_unit_test(test_pyramid_momentum),
        cmocka_unit_test(test_params_validation),
    };
    return cmocka_run_group_tests_name("adcs_wheels_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
