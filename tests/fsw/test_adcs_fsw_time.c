/**
 * @file test_adcs_fsw_time.c
 * @brief Time tags of the FSW step through its public API (adcs_fsw_init / adcs_fsw_step): every int64 step
 *        time and sample tag without undefined behaviour (run under UBSan in the sanitize preset), no
 *        latch-up by a rejected sample or an absurd step time, stale / future / non-monotonic tags counted
 *        each in its own slot, and the sample carried from its tag to the step time with its measured rate.
 *        Uses the UYS-1 table (st_outage 2 s, 10 ms step, samples every 50 steps).
 */
#include "adcs_test.h"
#include "adcs_test_fsw.h"
#include "adcs/adcs_fsw.h"
#include "adcs_cfg_uys1.h"

#define STEP_US 10000 /* UYS-1 FSW period [us] */
#define OUTAGE_US 2000000 /* UYS-1 st_outage_us */

/* ---- double-precision reference of the quaternion algebra ([001 2.10-2.12], vector part first) ---- */

/* r = a (x) b: first rotate by a, then by b; r = M(b) a with M of [001 2.12]. */
static void ref_qmul(const double a[4], const double b[4], double r[4])
{
    r[0] = b[3] * a[0] + b[2] * a[1] - b[1] * a[2] + b[0] * a[3];
    r[1] = -b[2] * a[0] + b[3] * a[1] + b[0] * a[2] + b[1] * a[3];
    r[2] = b[1] * a[0] - b[0] * a[1] + b[3] * a[2] + b[2] * a[3];
    r[3] = -b[0] * a[0] - b[1] * a[1] - b[2] * a[2] + b[3] * a[3];
}

/* q (x) exp(w tau / 2): the attitude after a body rate w [rad/s] held for tau [s]. */
static void ref_propagate(const double q[4], const double w[3], double tau, double r[4])
{
    const double n = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    double e[4] = {0.0, 0.0, 0.0, 1.0};
    if (n > 0.0) {
        const double s = sin(0.5 * n * tau) / n;
        e[0] = w[0] * s;
        e[1] = w[1] * s;
        e[2] = w[2] * s;
        e[3] = cos(0.5 * n * tau);
    }
    ref_qmul(q, e, r);
}

/* Angle between an estimate and a reference attitude [deg] (sign of q ignored). */
static double ref_angle_deg(const adcs_quat_t *est, const double ref[4])
{
    const double c[4] = {-ADCS_TEST_D(est->q[0]), -ADCS_TEST_D(est->q[1]), -ADCS_TEST_D(est->q[2]),
                         ADCS_TEST_D(est->q[3])};
    double e[4];
    ref_qmul(c, ref, e);
    const double v = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    return 2.0 * atan2(v, fabs(e[3])) * 180.0 / ADCS_TEST_PI;
}

static adcs_quat_t to_quat(const double q[4])
{
    adcs_quat_t r;
    for (int i = 0; i < 4; ++i) { r.q[i] = adcs_r(q[i]); }
    return r;
}

/* ---- arrange helpers ---- */

static void init_with(adcs_fsw_state_t *s, int32_t estimator)
{
    adcs_fsw_params_t p = adcs_test_uys1();
    p.estimator = estimator;
    p.fdir.enabled = 0; /* no wheel is simulated here: the tach momentum stays 0 whatever the command */
    assert_int_equal(adcs_fsw_init(s, &p), ADCS_OK);
}

static int32_t reject_total(const adcs_fsw_out_t *o)
{
    int32_t n = 0;
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) { n += o->input_reject_count[i]; }
    return n;
}

static void assert_out_finite(const adcs_fsw_out_t *o)
{
    for (int i = 0; i < 4; ++i) {
        assert_true(isfinite(ADCS_TEST_D(o->q_BN_est.q[i])));
        assert_true(isfinite(ADCS_TEST_D(o->torque_wheel_Nm[i])));
    }
    for (int i = 0; i < 3; ++i) {
        assert_true(isfinite(ADCS_TEST_D(o->w_BN_B_est.v[i])));
        assert_true(isfinite(ADCS_TEST_D(o->torque_body_Nm.v[i])));
    }
    assert_true(isfinite(ADCS_TEST_D(o->err_angle_deg)));
}

/* A normal input at step time t with a sample tagged tag. */
static adcs_fsw_in_t in_at(int64_t t, int64_t tag, adcs_quat_t q)
{
    adcs_fsw_in_t in = adcs_test_good_in(0, q);
    in.utime_us = t;
    in.st_sample_utime_us = tag;
    return in;
}

/* ---- the tests ---- */

/* The reproducer: a sample tagged INT64_MIN (first sample, and after an accepted one), then normal samples.
 * Every tag difference saturates (UBSan aborts on a signed overflow); the sample is counted once, nothing of it
 * is kept, and the FSW goes on tracking. */
static void test_int64_min_tag(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-13, FSW-IN-12");
    for (int first = 1; first >= 0; --first) { /* the first sample first: the original overflow */
        adcs_fsw_state_t s;
        adcs_fsw_out_t o;
        init_with(&s, ADCS_EST_EKF);
        int k0 = 0;
        if (first == 0) {
            adcs_fsw_in_t in = adcs_test_good_in(0, adcs_test_rot_x(1.0));
            assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
            k0 = 1;
        }
        adcs_fsw_in_t bad = adcs_test_good_in(k0, adcs_test_rot_x(20.0));
        bad.st_sample_utime_us = INT64_MIN;
        assert_int_equal(adcs_fsw_step(&s, &bad, &o), ADCS_E_INPUT);
        /* first sample: older than st_outage (the age saturates at INT64_MAX); else older than the accepted one */
        const adcs_reject_t why = (first != 0) ? ADCS_REJECT_STALE : ADCS_REJECT_NONMONOTONIC;
        assert_int_equal(o.input_reject_count[why], 1);
        assert_int_equal(reject_total(&o), 1);
        assert_int_equal(o.est_initialized, (first != 0) ? 0 : 1);
        assert_out_finite(&o);
        for (int k = k0 + 1; k <= 3500; ++k) { /* 35 s: past st_fallback (30 s) */
            adcs_fsw_in_t in = adcs_test_good_in(k, adcs_test_rot_x(1.0));
            (void)adcs_fsw_step(&s, &in, &o);
            assert_int_equal(o.fault_flags & (ADCS_FAULT_ST_INVALID | ADCS_FAULT_ST_OUTAGE), 0);
            assert_out_finite(&o);
        }
        assert_int_equal(reject_total(&o), 1);
        assert_int_equal(o.mode, ADCS_MODE_POINTING);
        ADCS_ASSERT_NEAR(o.err_angle_deg, 1.0, 1e-3);
    }
}

/* Every pair of extreme step time and tag, twice, then a normal run from t = 0: no UB, finite outputs, and the
 * FSW runs again within ADCS_FSW_RESYNC_STEPS normal steps and tracks at the end. */
static void test_extreme_times(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-10, FSW-IN-12");
    static const int64_t ext[] = {INT64_MIN, INT64_MIN + 1, -OUTAGE_US - 1, -1, 0, 1, OUTAGE_US + 1, INT64_MAX - 1,
                                  INT64_MAX};
    const int n = (int)(sizeof ext / sizeof ext[0]);
    int worst_first_run = 0;
    for (int a = 0; a < n; ++a) {
        for (int b = 0; b < n; ++b) {
            adcs_fsw_state_t s;
            adcs_fsw_out_t o;
            init_with(&s, ADCS_EST_EKF);
            for (int r = 0; r < 2; ++r) {
                adcs_fsw_in_t in = in_at(ext[a], ext[b], adcs_test_rot_x(0.5));
                const adcs_status_t st = adcs_fsw_step(&s, &in, &o);
                assert_true((st == ADCS_OK) || (st == ADCS_E_INPUT));
                assert_out_finite(&o);
            }
            int first_run = -1;
            for (int k = 1; k <= 400; ++k) {
                adcs_fsw_in_t in = adcs_test_good_in(k, adcs_test_rot_x(0.5));
                const int64_t before = s.step;
                (void)adcs_fsw_step(&s, &in, &o);
                assert_out_finite(&o);
                if ((first_run < 0) && (s.step != before)) {
                    first_run = k;
                }
                if (first_run > 0) {
                    assert_true(s.step != before); /* once running, every normal step runs */
                }
            }
            if (first_run > worst_first_run) {
                worst_first_run = first_run;
            }
            if ((first_run < 1) || (first_run > ADCS_FSW_RESYNC_STEPS)) {
                fail_msg("step time %lld, tag %lld: first normal step run %d", (long long)ext[a], (long long)ext[b],
                         first_run);
            }
            assert_int_equal(o.fault_flags & (ADCS_FAULT_ST_INVALID | ADCS_FAULT_ST_OUTAGE), 0);
            assert_int_equal(o.est_initialized, 1);
            assert_int_equal(o.mode, ADCS_MODE_POINTING);
            ADCS_ASSERT_NEAR(o.err_angle_deg, 0.5, 1e-3);
        }
    }
    print_message("[record] %s extreme times: the FSW runs from normal step %d at worst\n", ADCS_VARIANT_NAME,
                  worst_first_run);
    assert_int_equal(worst_first_run, ADCS_FSW_RESYNC_STEPS);
}

/* The latch-up: one future-tagged sample (INT64_MAX, then t + 1 s) between genuine samples of a slow rotation.
 * It is counted once (REJECT_FUTURE), and every genuine sample after it is accepted: the estimate keeps
 * tracking the rotation, no outage, POINTING to the end. */
static void test_future_tag_no_latch(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-05, FSW-IN-13");
    const int32_t est[2] = {ADCS_EST_RAW, ADCS_EST_EKF};
    const int64_t future[2] = {INT64_MAX, 1000000};
    const double w[3] = {0.01, 0.0, 0.0}; /* [rad/s] truth rate about x */
    const double q0[4] = {0.0, 0.0, 0.0, 1.0};
    for (int e = 0; e < 2; ++e) {
        for (int f = 0; f < 2; ++f) {
            adcs_fsw_state_t s;
            adcs_fsw_out_t o;
            init_with(&s, est[e]);
            double err_max = 0.0;
            for (int k = 0; k <= 3500; ++k) {
                const int ks = k - (k % 50); /* the sample of this step: taken at step ks */
                double q[4];
                ref_propagate(q0, w, (double)ks * 0.01, q);
                adcs_fsw_in_t in = adcs_test_good_in(k, to_quat(q));
                in.st_w_BN_B.v[0] = adcs_r(w[0]);
                if (k == 120) {
                    const double qb[4] = {0.0, 0.0, 0.38268343236508978, 0.92387953251128674}; /* 45 deg about z */
                    in.st_q_BN = to_quat(qb);
                    in.st_sample_utime_us = (f == 0) ? future[0] : (in.utime_us + future[1]);
                }
                (void)adcs_fsw_step(&s, &in, &o);
                assert_int_equal(o.fault_flags & ADCS_FAULT_ST_OUTAGE, 0);
                if (k != 120) {
                    assert_int_equal(o.fault_flags & ADCS_FAULT_ST_INVALID, 0);
                }
                if (k >= 100) {
                    /* the estimate against the truth of the step: a rate of 0.01 rad/s held 0.49 s at most */
                    double qt[4];
                    ref_propagate(q0, w, (double)k * 0.01, qt);
                    const double err = ref_angle_deg(&o.q_BN_est, qt);
                    err_max = (err > err_max) ? err : err_max;
                    assert_int_equal(o.mode, ADCS_MODE_POINTING);
                }
            }
            assert_int_equal(o.input_reject_count[ADCS_REJECT_FUTURE], 1);
            assert_int_equal(reject_total(&o), 1);
            /* raw: the last sample held, up to 49 steps x 0.01 rad/s x 10 ms = 0.28 deg behind; EKF: propagated */
            const double tol =
                (est[e] == ADCS_EST_RAW) ? 0.01 * 0.49 * 180.0 / ADCS_TEST_PI + 1e-3 : ADCS_TEST_PICK(1e-10, 1e-3, 1e-7);
            print_message("[record] %s future tag (%s, est %d): max error %.3e deg after it\n", ADCS_VARIANT_NAME,
                          (f == 0) ? "INT64_MAX" : "t + 1 s", (int)est[e], err_max);
            ADCS_ASSERT_NEAR(err_max, 0.0, tol);
        }
    }
}

/* A future tag re-sent unchanged until the step time reaches it: rejected while it is in the future (each
 * time), accepted once it is not (age 0 then). */
static void test_future_tag_becomes_valid(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-05");
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    init_with(&s, ADCS_EST_RAW);
    adcs_fsw_in_t in = adcs_test_good_in(0, adcs_quat_identity());
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
    const adcs_quat_t q1 = adcs_test_rot_x(2.0);
    for (int k = 1; k <= 3; ++k) { /* tag 30000 us (step 3) sent from step 1 on */
        in = in_at((int64_t)k * STEP_US, 3 * STEP_US, q1);
        assert_int_equal(adcs_fsw_step(&s, &in, &o), (k < 3) ? ADCS_E_INPUT : ADCS_OK);
        assert_int_equal(o.input_reject_count[ADCS_REJECT_FUTURE], (k < 3) ? k : 2);
    }
    ADCS_ASSERT_NEAR(o.q_BN_est.q[0], sin(ADCS_TEST_PI / 180.0), ADCS_TEST_EPS);
    assert_int_equal(reject_total(&o), 2);
}

/* Non-monotonic and stale tags, each in its slot, counted once when re-sent; the last accepted sample stays
 * the estimate (raw estimator: q_est is the sample). The age bound st_outage_us itself is accepted. */
static void test_nonmonotonic_and_stale(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-03, FSW-IN-13");
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    init_with(&s, ADCS_EST_RAW);
    const adcs_quat_t qa = adcs_test_rot_x(1.0);
    const adcs_quat_t qbad = adcs_test_rot_x(7.0);
    adcs_fsw_in_t in = in_at(500000, 500000, qa);
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
    const double qa0 = ADCS_TEST_D(o.q_BN_est.q[0]);
    ADCS_ASSERT_NEAR(qa0, sin(0.5 * ADCS_TEST_PI / 180.0), ADCS_TEST_EPS);
    /* older than the accepted sample, sent twice: one NONMONOTONIC */
    for (int r = 0; r < 2; ++r) {
        in = in_at(510000 + r * STEP_US, 400000, qbad);
        assert_int_equal(adcs_fsw_step(&s, &in, &o), (r == 0) ? ADCS_E_INPUT : ADCS_OK);
    }
    assert_int_equal(o.input_reject_count[ADCS_REJECT_NONMONOTONIC], 1);
    /* the accepted tag again after another tag was judged: a copy of the accepted sample, not a new one */
    in = in_at(530000, 500000, qbad);
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
    assert_int_equal(o.fault_flags & ADCS_FAULT_ST_INVALID, 0);
    for (int64_t t = 540000; t < 3000000; t += STEP_US) { /* no new sample up to 3 s (outage from 2.5 s) */
        in = in_at(t, 500000, qbad);
        (void)adcs_fsw_step(&s, &in, &o);
        assert_int_equal((o.fault_flags & ADCS_FAULT_ST_OUTAGE) != 0, (t > 500000 + OUTAGE_US) ? 1 : 0);
    }
    /* newer than the accepted sample but older than st_outage at the step time, sent twice: one STALE */
    for (int r = 0; r < 2; ++r) {
        in = in_at(3000000 + r * STEP_US, 3000000 - OUTAGE_US - 1, qbad);
        assert_int_equal(adcs_fsw_step(&s, &in, &o), (r == 0) ? ADCS_E_INPUT : ADCS_OK);
    }
    assert_int_equal(o.input_reject_count[ADCS_REJECT_STALE], 1);
    assert_int_equal(reject_total(&o), 2);
    ADCS_ASSERT_NEAR(o.q_BN_est.q[0], qa0, 0.0); /* nothing of the rejected samples was kept */
    /* exactly st_outage old: accepted (propagated with w = 0: the sample itself) */
    in = in_at(3020000, 3020000 - OUTAGE_US, adcs_test_rot_x(3.0));
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
    ADCS_ASSERT_NEAR(o.q_BN_est.q[0], sin(1.5 * ADCS_TEST_PI / 180.0), ADCS_TEST_EPS);
    assert_int_equal(o.fault_flags & (ADCS_FAULT_ST_INVALID | ADCS_FAULT_ST_OUTAGE), 0);
    assert_int_equal(reject_total(&o), 2);
}

/* A step time of INT64_MAX in a run is refused (REJECT_FUTURE, zero torque, state unchanged) and the next
 * normal step runs; INT64_MAX as the very first step time is adopted, then the normal time base after
 * ADCS_FSW_RESYNC_STEPS steps (the first ADCS_FSW_RESYNC_STEPS - 1 refused as STALE). */
static void test_step_time_int64_max(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-10");
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    init_with(&s, ADCS_EST_EKF);
    adcs_fsw_in_t in;
    for (int k = 0; k <= 100; ++k) {
        in = adcs_test_good_in(k, adcs_test_rot_x(2.0));
        assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
    }
    const int64_t steps = s.step;
    in = adcs_test_good_in(101, adcs_test_rot_x(2.0));
    in.utime_us = INT64_MAX;
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_E_INPUT);
    assert_int_equal(o.input_reject_count[ADCS_REJECT_FUTURE], 1);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    for (int j = 0; j < 4; ++j) { ADCS_ASSERT_NEAR(o.torque_wheel_Nm[j], 0.0, 0.0); }
    assert_int_equal(s.step, steps); /* not run */
    for (int k = 102; k <= 3500; ++k) {
        in = adcs_test_good_in(k, adcs_test_rot_x(2.0));
        assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
    }
    assert_int_equal(reject_total(&o), 1);
    ADCS_ASSERT_NEAR(o.err_angle_deg, 2.0, 1e-3);

    /* INT64_MAX first: adopted (nothing to compare with), then the normal clock is refused twice, adopted */
    init_with(&s, ADCS_EST_EKF);
    in = adcs_test_good_in(0, adcs_test_rot_x(2.0));
    in.utime_us = INT64_MAX;
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_E_INPUT); /* its sample (tag 0) is STALE */
    for (int k = 1; k <= 3500; ++k) {
        in = adcs_test_good_in(k, adcs_test_rot_x(2.0));
        const adcs_status_t st = adcs_fsw_step(&s, &in, &o);
        if (k < ADCS_FSW_RESYNC_STEPS) {
            assert_int_equal(st, ADCS_E_INPUT);
            assert_int_equal(o.input_reject_count[ADCS_REJECT_STALE], 1 + k);
        }
        if (k >= 50) {
            assert_int_equal(st, ADCS_OK);
        }
    }
    /* the first sample (tag 0 at INT64_MAX) and the ADCS_FSW_RESYNC_STEPS - 1 refused step times */
    assert_int_equal(o.input_reject_count[ADCS_REJECT_STALE], ADCS_FSW_RESYNC_STEPS);
    assert_int_equal(reject_total(&o), ADCS_FSW_RESYNC_STEPS);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(o.fault_flags & (ADCS_FAULT_ST_INVALID | ADCS_FAULT_ST_OUTAGE), 0);
    ADCS_ASSERT_NEAR(o.err_angle_deg, 2.0, 1e-3);
}

/* The clock set forwards by an hour and backwards by 1000 s mid-run (step times and sample tags alike): the
 * first ADCS_FSW_RESYNC_STEPS - 1 steps are refused (FUTURE, STALE), then the new time base is adopted with the
 * time marks carried over: no outage, no lost mode dwell, samples accepted. A repeated step time never
 * re-synchronises. */
static void test_clock_set(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-10");
    const int64_t jump[2] = {3600000000LL, -1000000000LL};
    for (int c = 0; c < 2; ++c) {
        adcs_fsw_state_t s;
        adcs_fsw_out_t o;
        init_with(&s, ADCS_EST_EKF);
        int64_t off = 0;
        for (int k = 0; k <= 1000; ++k) {
            if (k == 520) {
                off = jump[c];
            }
            adcs_fsw_in_t in = adcs_test_good_in(k, adcs_test_rot_x(1.0));
            in.utime_us += off;
            in.st_sample_utime_us += off;
            const adcs_status_t st = adcs_fsw_step(&s, &in, &o);
            const int refused = (k >= 520) && (k < 520 + ADCS_FSW_RESYNC_STEPS - 1);
            assert_int_equal(st, refused ? ADCS_E_INPUT : ADCS_OK);
            assert_int_equal(o.fault_flags & ADCS_FAULT_ST_OUTAGE, 0);
            assert_int_equal(o.mode, ADCS_MODE_POINTING);
        }
        const adcs_reject_t why = (jump[c] > 0) ? ADCS_REJECT_FUTURE : ADCS_REJECT_STALE;
        assert_int_equal(o.input_reject_count[why], ADCS_FSW_RESYNC_STEPS - 1);
        assert_int_equal(reject_total(&o), ADCS_FSW_RESYNC_STEPS - 1);
        /* STANDBY -> POINTING at t = 0, 5.19 s before the last step run before the jump: the same distance
         * before the step that adopted the new time base, 5.22 s + jump */
        assert_int_equal(o.mode_since_utime_us, jump[c] + (int64_t)(520 + ADCS_FSW_RESYNC_STEPS - 1 - 519) * STEP_US);
        ADCS_ASSERT_NEAR(o.err_angle_deg, 1.0, 1e-3);
    }
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    init_with(&s, ADCS_EST_EKF);
    adcs_fsw_in_t in = adcs_test_good_in(10, adcs_quat_identity());
    for (int r = 0; r < 20; ++r) {
        assert_int_equal(adcs_fsw_step(&s, &in, &o), (r == 0) ? ADCS_OK : ADCS_E_INPUT);
    }
    assert_int_equal(o.input_reject_count[ADCS_REJECT_STALE], 19);
    assert_int_equal(o.step, 1);
}

/* The sample carried from its tag to the step time, q (x) exp(w age / 2), hand-derived: q0 = 30 deg about x,
 * w = 0.2 rad/s about y, age 0.25 s -> b = w age / 2 = 0.025 rad, q = [s_a c_b, c_a s_b, s_a s_b, c_a c_b] with
 * a = 15 deg; and a general rate against the double reference. Age 0 keeps the sample as it is. */
static void test_sample_age_propagation(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-11");
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    init_with(&s, ADCS_EST_RAW);
    const double ha = 15.0 * ADCS_TEST_PI / 180.0;
    const double b = 0.5 * 0.2 * 0.25;
    adcs_fsw_in_t in = in_at(1000000, 750000, adcs_test_rot_x(30.0));
    in.st_w_BN_B.v[1] = adcs_r(0.2);
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
    const double expect[4] = {sin(ha) * cos(b), cos(ha) * sin(b), sin(ha) * sin(b), cos(ha) * cos(b)};
    for (int i = 0; i < 4; ++i) { ADCS_ASSERT_NEAR(o.q_BN_est.q[i], expect[i], 4.0 * ADCS_TEST_EPS); }
    ADCS_ASSERT_NEAR(o.w_BN_B_est.v[1], 0.2, ADCS_TEST_EPS); /* the rate is held as measured */

    /* general axis, age 1.5 s (below st_outage) */
    const double w[3] = {0.1, -0.2, 0.3};
    const double q0[4] = {0.1, -0.3, 0.2, 0.92736184954957};
    double q0n[4];
    const double n0 = sqrt(q0[0] * q0[0] + q0[1] * q0[1] + q0[2] * q0[2] + q0[3] * q0[3]);
    for (int i = 0; i < 4; ++i) { q0n[i] = q0[i] / n0; }
    double qe[4];
    ref_propagate(q0n, w, 1.5, qe);
    in = in_at(3000000, 1500000, to_quat(q0n));
    for (int i = 0; i < 3; ++i) { in.st_w_BN_B.v[i] = adcs_r(w[i]); }
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
    for (int i = 0; i < 4; ++i) { ADCS_ASSERT_NEAR(o.q_BN_est.q[i], qe[i], 4.0 * ADCS_TEST_EPS); }

    /* age 0: the sample itself (same rate, nothing propagated) */
    in = in_at(3010000, 3010000, to_quat(q0n));
    for (int i = 0; i < 3; ++i) { in.st_w_BN_B.v[i] = adcs_r(w[i]); }
    assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
    for (int i = 0; i < 4; ++i) { ADCS_ASSERT_NEAR(o.q_BN_est.q[i], q0n[i], 2.0 * ADCS_TEST_EPS); }
    assert_int_equal(reject_total(&o), 0);
}

/* A star tracker with 250 ms latency (tag = exposure time) watching a constant rotation: with the sample
 * carried to the step time the EKF estimate matches the truth of the step; a held sample would lag by
 * w x latency = 0.29 deg. */
static void test_latency_tracked_by_ekf(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-IN-11");
    adcs_fsw_state_t s;
    adcs_fsw_out_t o;
    init_with(&s, ADCS_EST_EKF);
    const double w[3] = {0.0, 0.02, 0.0};
    const double q0[4] = {0.0, 0.0, 0.0, 1.0};
    double err_max = 0.0;
    for (int k = 0; k <= 1000; ++k) {
        const int kx = k - (k % 50) - 25; /* exposure step of the sample delivered at step k */
        double q[4];
        ref_propagate(q0, w, (double)kx * 0.01, q);
        adcs_fsw_in_t in = in_at((int64_t)k * STEP_US, (int64_t)kx * STEP_US, to_quat(q));
        in.st_w_BN_B.v[1] = adcs_r(w[1]);
        assert_int_equal(adcs_fsw_step(&s, &in, &o), ADCS_OK);
        double qt[4];
        ref_propagate(q0, w, (double)k * 0.01, qt);
        const double err = ref_angle_deg(&o.q_BN_est, qt);
        err_max = (err > err_max) ? err : err_max;
    }
    print_message("[record] %s 250 ms latency, 0.02 rad/s: max EKF error %.3e deg (0.29 deg held)\n",
                  ADCS_VARIANT_NAME, err_max);
    ADCS_ASSERT_NEAR(err_max, 0.0, ADCS_TEST_PICK(1e-10, 1e-3, 1e-7)); /* rounding only (f32: 3.7e-4 measured) */
    assert_int_equal(o.innov_reject_count, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_int64_min_tag),
        cmocka_unit_test(test_extreme_times),
        cmocka_unit_test(test_future_tag_no_latch),
        cmocka_unit_test(test_future_tag_becomes_valid),
        cmocka_unit_test(test_nonmonotonic_and_stale),
        cmocka_unit_test(test_step_time_int64_max),
        cmocka_unit_test(test_clock_set),
        cmocka_unit_test(test_sample_age_propagation),
        cmocka_unit_test(test_latency_tracked_by_ekf),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
