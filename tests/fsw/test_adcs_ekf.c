/**
 * @file test_adcs_ekf.c
 * @brief Quaternion EKF [001 2.31-2.41, 3.2.1]: steady-state covariance against the closed-form scalar
 *        Riccati fixed point, outage growth by Q, innovation gate, initialisation, re-initialisation, the
 *        two forms on noise-free data from a rotation toward the reference. Every numeric variant.
 */
#include "adcs_test.h"
#include "adcs/adcs_ekf.h"

#if defined(ADCS_REAL_F64)
/* Covariances of 1e-10..1e-5 through a few thousand Joseph updates: relative rounding ~1e-13 per step. */
#define EKF_REL_TOL 1.0e-6
#else
/* fix (same bound): covariances are stored to 2^-64 = 5.4e-20 absolute, i.e. 24..42 significant bits here.
 * float: each Joseph update of P ~ 7e-10 adds Q ~ 1.4e-12, i.e. 2e-3 of P, at 6e-8 relative rounding;
 * the fixed point is then reproduced to ~1e-3 relative (measured 1e-4..1e-3, bound 1e-2). */
#define EKF_REL_TOL 1.0e-2
#endif

static adcs_quat_t quat_axis(double x, double y, double z, double angle_rad)
{
    const double n = sqrt(x * x + y * y + z * z);
    adcs_quat_t q;
    q.q[0] = adcs_r(x / n * sin(0.5 * angle_rad));
    q.q[1] = adcs_r(y / n * sin(0.5 * angle_rad));
    q.q[2] = adcs_r(z / n * sin(0.5 * angle_rad));
    q.q[3] = adcs_r(cos(0.5 * angle_rad));
    return q;
}

static double err_angle_deg(adcs_quat_t est, adcs_quat_t truth)
{
    return adcs_to_double(adcs_quat_angle(adcs_quat_error(est, truth))) * 180.0 / ADCS_TEST_PI;
}

static adcs_ekf_params_t params_of(adcs_ekf_form_t form)
{
    adcs_ekf_params_t p;
    adcs_ekf_params_default(&p, 0.01);
    p.form = (int32_t)form;
    return p;
}

static adcs_ekf_in_t input_of(adcs_quat_t q, int32_t meas_new)
{
    adcs_ekf_in_t in;
    in.w_BN_B = adcs_v3_zero();
    in.q_BN_meas = q;
    in.meas_new = meas_new;
    return in;
}

/* Scalar Riccati, F = H = 1: a-posteriori fixed point p = (-q + sqrt(q^2 + 4 q r)) / 2. */
static double riccati_post(double q, double r)
{
    return 0.5 * (-q + sqrt(q * q + 4.0 * q * r));
}

/* H = I, w = 0, a measurement every step: P_ii converges to the scalar fixed point (i = 1..3). Q4 = 0, so
 * the 4th component follows p_k = r p0 / (p0 + k r)... with p0 = r: p_k = r4 / (1 + k) in the literal
 * form; the tangent form projects it to exactly 0 (at q = identity the radial direction is e4). */
static void run_steady_state(adcs_ekf_form_t form)
{
    const adcs_ekf_params_t p = params_of(form);
    adcs_ekf_state_t s;
    adcs_ekf_out_t out;
    adcs_ekf_init(&s);
    const adcs_ekf_in_t in = input_of(adcs_quat_identity(), 1);
    const int n = 20000; /* time constant sqrt(r/q) <= 700 steps: 20000 steps converge to rounding */
    for (int k = 0; k < n; ++k) { assert_int_equal(adcs_ekf_step(&p, &s, &in, &out), ADCS_OK); }
    for (int i = 0; i < 3; ++i) {
        const double expected = riccati_post(adcs_cov_to_double(p.Q_diag[i]), adcs_cov_to_double(p.R_diag[i]));
        ADCS_ASSERT_NEAR(adcs_cov_to_double(out.P_diag[i]), expected, EKF_REL_TOL * expected);
    }
    if (form == ADCS_EKF_FORM_TANGENT) {
        assert_true(adcs_cov_to_double(out.P_diag[3]) == 0.0);
    } else {
        /* k = n - 1 updates after the initialisation step */
        const double expected = adcs_cov_to_double(p.R_diag[3]) / (double)n;
        /* fix: R4 / n = 5.7e-16 is only ~1e4 LSB of the covariance format (5.4e-20): 5 % */
        ADCS_ASSERT_NEAR(adcs_cov_to_double(out.P_diag[3]), expected, ADCS_TEST_PICK(EKF_REL_TOL, EKF_REL_TOL, 5e-2) * expected);
    }
    /* symmetric */
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { assert_true(adcs_cov_to_double(s.P.m[i][j]) == adcs_cov_to_double(s.P.m[j][i])); }
    }
}

static void test_steady_state_tangent(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EKF-01, FSW-EKF-02");
    run_steady_state(ADCS_EKF_FORM_TANGENT);
}

static void test_steady_state_as_published(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EKF-01, FSW-EKF-08");
    run_steady_state(ADCS_EKF_FORM_AS_PUBLISHED);
}

/* Outage: with w = 0 (F = I) and no measurement, P grows by exactly Q per step. */
static void run_outage(adcs_ekf_form_t form)
{
    const adcs_ekf_params_t p = params_of(form);
    adcs_ekf_state_t s;
    adcs_ekf_out_t out;
    adcs_ekf_init(&s);
    adcs_ekf_in_t in = input_of(adcs_quat_identity(), 1);
    (void)adcs_ekf_step(&p, &s, &in, &out); /* initialise: P = P0 (projected: P0_44 -> 0) */
    double p_start[4];
    for (int i = 0; i < 4; ++i) { p_start[i] = adcs_cov_to_double(out.P_diag[i]); }
    in.meas_new = 0;
    const int n = 1000;
    for (int k = 1; k <= n; ++k) {
        assert_int_equal(adcs_ekf_step(&p, &s, &in, &out), ADCS_OK);
        assert_int_equal(out.updated, 0);
    }
    for (int i = 0; i < 4; ++i) {
        const double expected = p_start[i] + (double)n * adcs_cov_to_double(p.Q_diag[i]);
        ADCS_ASSERT_NEAR(adcs_cov_to_double(out.P_diag[i]), expected, EKF_REL_TOL * expected + 1e-30);
    }
    assert_true(adcs_cov_to_double(out.P_diag[2]) > p_start[2]);
}

static void test_outage_grows_by_q(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EKF-03");
    run_outage(ADCS_EKF_FORM_TANGENT);
    run_outage(ADCS_EKF_FORM_AS_PUBLISHED);
}

/* Initialisation from the first valid measurement; nothing happens before it. */
static void test_init_from_first_sample(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EKF-04");
    const adcs_ekf_params_t p = params_of(ADCS_EKF_FORM_AS_PUBLISHED);
    adcs_ekf_state_t s;
    adcs_ekf_out_t out;
    adcs_ekf_init(&s);
    const adcs_quat_t q0 = quat_axis(0.3, -0.2, 0.9, 0.7);
    adcs_ekf_in_t in = input_of(q0, 0);
    in.w_BN_B.v[0] = adcs_r(0.1);
    for (int k = 0; k < 5; ++k) {
        (void)adcs_ekf_step(&p, &s, &in, &out);
        assert_int_equal(s.initialized, 0);
        ADCS_ASSERT_NEAR(out.q_BN.q[3], 1.0, 0.0);
        assert_int_equal(out.gated, 0);
    }
    in.meas_new = 1;
    (void)adcs_ekf_step(&p, &s, &in, &out);
    assert_int_equal(s.initialized, 1);
    assert_int_equal(out.reinitialized, 1);
    assert_int_equal(out.gated, 0); /* initialised from the sample: no gate, no NIS */
    assert_true(adcs_to_double(out.nis) == 0.0);
    for (int i = 0; i < 4; ++i) {
        ADCS_ASSERT_NEAR(out.q_BN.q[i], q0.q[i], 2.0 * ADCS_TEST_EPS);
        ADCS_ASSERT_NEAR(adcs_cov_to_double(out.P_diag[i]), adcs_cov_to_double(p.P0_diag[i]), 0.0); /* literal form: P = diag(P0) */
    }
    in.meas_new = 0;
    (void)adcs_ekf_step(&p, &s, &in, &out); /* propagation only */
    assert_int_equal(out.gated, 0);
    assert_true(adcs_to_double(out.nis) == 0.0);
}

/* The measurement -q is the same attitude: it must be fused as q (no innovation, no reject). */
static void test_sign_alignment(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EKF-05");
    const adcs_ekf_params_t p = params_of(ADCS_EKF_FORM_TANGENT);
    adcs_ekf_state_t s;
    adcs_ekf_out_t out;
    adcs_ekf_init(&s);
    const adcs_quat_t q0 = quat_axis(1.0, 2.0, -0.5, 0.4);
    adcs_ekf_in_t in = input_of(q0, 1);
    (void)adcs_ekf_step(&p, &s, &in, &out);
    for (int i = 0; i < 4; ++i) { in.q_BN_meas.q[i] = adcs_neg(q0.q[i]); }
    (void)adcs_ekf_step(&p, &s, &in, &out);
    assert_int_equal(out.updated, 1);
    assert_int_equal(out.rejected, 0);
    ADCS_ASSERT_NEAR(out.nis, 0.0, 1e-3);
    for (int i = 0; i < 4; ++i) { ADCS_ASSERT_NEAR(out.q_BN.q[i], q0.q[i], 10.0 * ADCS_TEST_EPS); }
}

/* Rotation through 180 deg with exact samples whose q4 changes sign: the sample is aligned with the
 * *predicted* estimate, so crossing q4 = 0 (where the prediction's normalisation flips q) is seamless.
 * Found by the reference model: aligning before the prediction jumped 0.05 deg at the crossing.
 * Bound: f64 exact-data error stays at rounding level (1e-9 deg); f32 a few float ulps of 1 rad. */
static void test_crossing_180_deg_is_seamless(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EKF-05");
    const adcs_ekf_params_t p = params_of(ADCS_EKF_FORM_TANGENT);
    adcs_ekf_state_t s;
    adcs_ekf_out_t out;
    adcs_ekf_init(&s);
    const double w = 0.1;            /* [rad/s] about y */
    const double th0 = 3.14159265358979323846 - 0.0005; /* [rad] crosses 180 deg after 5 ms */
    double worst = 0.0;
    for (int k = 0; k < 20; ++k) {
        const adcs_quat_t truth = quat_axis(0.0, 1.0, 0.0, th0 + w * 0.01 * k);
        adcs_ekf_in_t in = input_of(truth, 1);
        in.w_BN_B.v[1] = adcs_r(w);
        (void)adcs_ekf_step(&p, &s, &in, &out);
        assert_int_equal(out.rejected, 0);
        const double e = err_angle_deg(out.q_BN, truth);
        if (e > worst) { worst = e; }
    }
    print_message("180 deg crossing: worst estimate error %.3g deg\n", worst);
    assert_true(worst < ((ADCS_TEST_EPS > 1e-9) ? 1e-3 : 1e-9));
}

/* An outlier (5 deg about x, tangent NIS ~ 2e2 against the 18.47 gate) is rejected and counted, the
 * estimate is untouched; the next good sample is fused; N consecutive outliers re-initialise. */
static void run_outlier(adcs_ekf_form_t form)
{
    const adcs_ekf_params_t p = params_of(form);
    adcs_ekf_state_t s;
    adcs_ekf_out_t out;
    adcs_ekf_init(&s);
    const adcs_quat_t good = adcs_quat_identity();
    const adcs_quat_t bad = quat_axis(1.0, 0.0, 0.0, 5.0 * ADCS_TEST_PI / 180.0);
    adcs_ekf_in_t in = input_of(good, 1);
    for (int k = 0; k < 2000; ++k) { (void)adcs_ekf_step(&p, &s, &in, &out); }
    const adcs_quat_t before = out.q_BN;
    in.q_BN_meas = bad;
    (void)adcs_ekf_step(&p, &s, &in, &out);
    print_message("form %d: outlier NIS %.4g\n", (int)form, adcs_to_double(out.nis));
    assert_int_equal(out.rejected, 1);
    assert_int_equal(out.gated, 1); /* a rejected sample went through the gate: its NIS is reported */
    assert_int_equal(out.updated, 0);
    assert_int_equal(s.reject_count, 1);
    assert_true(adcs_to_double(out.nis) > adcs_to_double(p.gate_nis));
    for (int i = 0; i < 4; ++i) { ADCS_ASSERT_NEAR(out.q_BN.q[i], before.q[i], 0.0); }
    in.q_BN_meas = good;
    (void)adcs_ekf_step(&p, &s, &in, &out);
    assert_int_equal(out.updated, 1);
    assert_int_equal(s.consecutive_rejects, 0);
    /* the attitude really changed to "bad": after N rejects the filter restarts on it */
    in.q_BN_meas = bad;
    for (int k = 0; k < p.max_consecutive_rejects; ++k) {
        (void)adcs_ekf_step(&p, &s, &in, &out);
        assert_int_equal(out.rejected, 1);
        assert_int_equal(out.reinitialized, (k == p.max_consecutive_rejects - 1) ? 1 : 0);
    }
    assert_int_equal(s.reject_count, 1 + p.max_consecutive_rejects);
    assert_int_equal(s.reinit_count, 1);
    ADCS_ASSERT_NEAR(err_angle_deg(out.q_BN, bad), 0.0, 1e-3);
    (void)adcs_ekf_step(&p, &s, &in, &out);
    assert_int_equal(out.updated, 1);
}

static void test_outlier_rejected_and_counted(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EKF-06, FSW-EKF-07");
    run_outlier(ADCS_EKF_FORM_TANGENT);
    run_outlier(ADCS_EKF_FORM_AS_PUBLISHED);
}

/* x^T A^-1 x for a symmetric positive-definite n x n A (n <= 4), in double: Gaussian elimination. */
static double quad_inv(int n, double a[4][4], const double x[4])
{
    double m[4][5];
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) { m[i][j] = a[i][j]; }
        m[i][n] = x[i];
    }
    for (int c = 0; c < n; ++c) {
        for (int r = c + 1; r < n; ++r) {
            const double f = m[r][c] / m[c][c];
            for (int j = c; j <= n; ++j) { m[r][j] -= f * m[c][j]; }
        }
    }
    double z[4];
    for (int i = n - 1; i >= 0; --i) {
        double acc = m[i][n];
        for (int j = i + 1; j < n; ++j) { acc -= m[i][j] * z[j]; }
        z[i] = acc / m[i][i];
    }
    double q = 0.0;
    for (int i = 0; i < n; ++i) { q += x[i] * z[i]; }
    return q;
}

/* The gate's NIS against its definition, computed here in double from the filter's own P: tangent form
 * nu_t^T (T^T S T)^-1 nu_t with T = Xi(q), nu_t = T^T nu (the filter forms it from the Cholesky factor of S
 * as a minimum over the radial offset, docs/ekf.md); literal form nu^T S^-1 nu. q = (1/2, 1/2, 1/2, 1/2) is
 * exactly unit in every variant and far from identity (the radial direction is not e4), Q = 0 and w = 0
 * make the prediction exact (F = I), so the filter's P- is the P read here. Bound: the NIS is a few
 * roundings of its inputs (relative eps) times the conditioning of S_t: f64 1e-9, f32/fix 1e-4. */
static void run_nis_definition(adcs_ekf_form_t form)
{
    adcs_ekf_params_t p = params_of(form);
    for (int i = 0; i < 4; ++i) { p.Q_diag[i] = adcs_cov_r(0.0); }
    p.gate_nis = adcs_r(1.0e12);
    adcs_ekf_state_t s;
    adcs_ekf_out_t out;
    adcs_ekf_init(&s);
    adcs_quat_t q0;
    for (int i = 0; i < 4; ++i) { q0.q[i] = adcs_r(0.5); }
    adcs_ekf_in_t in = input_of(q0, 1);
    (void)adcs_ekf_step(&p, &s, &in, &out); /* initialise: P = P0, projected in the tangent form */
    const double dq[4] = {1.0e-3, -5.0e-4, 2.0e-3, 3.0e-4};
    double nu[4];
    for (int i = 0; i < 4; ++i) {
        in.q_BN_meas.q[i] = adcs_r(0.5 + dq[i]);
        nu[i] = adcs_to_double(in.q_BN_meas.q[i]) - adcs_to_double(s.q_BN.q[i]);
    }
    double sm[4][4];
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { sm[i][j] = adcs_cov_to_double(s.P.m[i][j]); }
        sm[i][i] += adcs_cov_to_double(p.R_diag[i]);
    }
    double expected;
    if (form == ADCS_EKF_FORM_TANGENT) {
        const double q[4] = {0.5, 0.5, 0.5, 0.5};
        const double t[4][3] = {{q[3], -q[2], q[1]}, {q[2], q[3], -q[0]}, {-q[1], q[0], q[3]},
                                {-q[0], -q[1], -q[2]}}; /* Xi(q) */
        double st[4][4] = {{0.0}};
        double nut[4] = {0.0};
        for (int a = 0; a < 3; ++a) {
            for (int i = 0; i < 4; ++i) { nut[a] += t[i][a] * nu[i]; }
            for (int b = 0; b < 3; ++b) {
                for (int i = 0; i < 4; ++i) {
                    for (int j = 0; j < 4; ++j) { st[a][b] += t[i][a] * sm[i][j] * t[j][b]; }
                }
            }
        }
        expected = quad_inv(3, st, nut);
    } else {
        expected = quad_inv(4, sm, nu);
    }
    (void)adcs_ekf_step(&p, &s, &in, &out);
    print_message("form %d: NIS %.9g, definition %.9g\n", (int)form, adcs_to_double(out.nis), expected);
    assert_int_equal(out.gated, 1);
    assert_int_equal(out.updated, 1);
    assert_true(expected > 1.0); /* a NIS well above the fix variant's resolution (1.5e-5) */
    ADCS_ASSERT_NEAR(adcs_to_double(out.nis), expected, ADCS_TEST_PICK(1e-9, 1e-4, 1e-4) * expected);
}

static void test_nis_matches_definition(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EKF-06");
    run_nis_definition(ADCS_EKF_FORM_TANGENT);
    run_nis_definition(ADCS_EKF_FORM_AS_PUBLISHED);
}

/* Noise-free rotation toward the reference (identity): truth q(t) = rotation of (30 deg - 1 deg/s t) about
 * a fixed axis e, body rate -1 deg/s e (exact), measured exactly every `period` steps for 30 s; the
 * first sample (the initialisation) is init_err_deg off about y. Gate opened (1e12) so the filter dynamics,
 * not the gate, are tested. Returns the final error [deg]; writes the largest error over the run and the
 * time it first exceeded 1 deg (-1 if never). */
typedef struct {
    double final_deg;
    double max_deg;
    double t_over_1deg_s;
    double p_trace;
    int updates;
    int diverged;      /* steps that reported a numeric fault */
    double null_rel;   /* largest |P q| / max |P_ij| over the run (the tangent form keeps P q = 0) */
} rotation_result_t;

/* max_i |(P q)_i| / max_ij |P_ij| of the state (0 for an all-zero P). */
static double null_residual(const adcs_ekf_state_t *s)
{
    double pmax = 0.0;
    double pq = 0.0;
    for (int i = 0; i < 4; ++i) {
        double acc = 0.0;
        for (int j = 0; j < 4; ++j) {
            const double pij = adcs_cov_to_double(s->P.m[i][j]);
            acc += pij * adcs_to_double(s->q_BN.q[j]);
            pmax = (fabs(pij) > pmax) ? fabs(pij) : pmax;
        }
        pq = (fabs(acc) > pq) ? fabs(acc) : pq;
    }
    return (pmax > 0.0) ? (pq / pmax) : 0.0;
}

static rotation_result_t run_rotation(adcs_ekf_form_t form, int period, double init_err_deg)
{
    adcs_ekf_params_t p = params_of(form);
    p.gate_nis = adcs_r(1.0e12);
    adcs_ekf_state_t s;
    adcs_ekf_out_t out;
    adcs_ekf_init(&s);
    const double e[3] = {0.48, -0.6, 0.64};
    const double rate = -1.0 * ADCS_TEST_PI / 180.0; /* [rad/s] */
    const double th0 = 30.0 * ADCS_TEST_PI / 180.0;
    const double dt = 0.01;
    const int n = 3000; /* 30 s: ends at the reference */
    adcs_ekf_in_t in;
    in.w_BN_B.v[0] = adcs_r(rate * e[0]);
    in.w_BN_B.v[1] = adcs_r(rate * e[1]);
    in.w_BN_B.v[2] = adcs_r(rate * e[2]);
    rotation_result_t r = {0.0, 0.0, -1.0, 0.0, 0, 0, 0.0};
    for (int k = 0; k <= n; ++k) {
        const adcs_quat_t truth = quat_axis(e[0], e[1], e[2], th0 + rate * dt * (double)k);
        in.meas_new = ((k % period) == 0) ? 1 : 0;
        in.q_BN_meas = truth;
        if (k == 0) {
            in.q_BN_meas = adcs_quat_mul(truth, quat_axis(0.0, 1.0, 0.0, init_err_deg * ADCS_TEST_PI / 180.0));
        }
        (void)adcs_ekf_step(&p, &s, &in, &out);
        r.diverged += out.diverged;
        const double nr = null_residual(&s);
        r.null_rel = (nr > r.null_rel) ? nr : r.null_rel;
        r.final_deg = err_angle_deg(out.q_BN, truth);
        r.max_deg = (r.final_deg > r.max_deg) ? r.final_deg : r.max_deg;
        if ((r.final_deg > 1.0) && (r.t_over_1deg_s < 0.0)) {
            r.t_over_1deg_s = dt * (double)k;
        }
    }
    for (int i = 0; i < 4; ++i) { r.p_trace += adcs_cov_to_double(out.P_diag[i]); }
    r.updates = s.update_count;

    print_message("[record] %s %s, sample every %2d steps, init error %.1f deg: final error %.3e deg, max %.3e "
                  "deg, first > 1 deg at %.2f s, trace P %.3e, %d updates, |P q|/|P| %.1e\n",
                  ADCS_VARIANT_NAME, (form == ADCS_EKF_FORM_TANGENT) ? "tangent     " : "as_published",
                  period, init_err_deg, r.final_deg, r.max_deg, r.t_over_1deg_s, r.p_trace, r.updates, r.null_rel);
    return r;
}

#if defined(ADCS_REAL_F64)
#define EKF_ANGLE_FLOOR_DEG 1.0e-6 /* double quaternion rounding: ~1e-14 rad per step */
#else
/* float: an update K nu smaller than half an ulp of q (6e-8) is lost; with K ~ P/R ~ 2e-3 the error can
 * stall near 3e-8/2e-3 rad ~ 1e-3 deg. */
#define EKF_ANGLE_FLOOR_DEG 2.0e-3
#endif

/* |P q| / max |P_ij| of the tangent form: the rounding of P and q, a few units of the variant's resolution
 * relative to the largest entry (f64 eps 2.2e-16, f32 6e-8; fix: P to 2^-64 absolute against P ~ 1e-9, q to
 * 2^-40). Measured over the rotation runs (printed in the records) 1e-15 / 1e-6 / 2e-10; bounds ~100x that. */
#define EKF_NULL_REL_TOL ADCS_TEST_PICK(1.0e-13, 1.0e-4, 2.0e-8)

static void test_rotation_default_converges_literal_recorded(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-EKF-02, FSW-EKF-08");
    const int periods[2] = {1, 50}; /* 100 Hz and the 2 Hz datasheet rate */
    for (int i = 0; i < 2; ++i) {
        /* Exact first sample: the default form stays on the truth to rounding. */
        const rotation_result_t t0 = run_rotation(ADCS_EKF_FORM_TANGENT, periods[i], 0.0);
        ADCS_ASSERT_NEAR(t0.max_deg, 0.0, EKF_ANGLE_FLOOR_DEG);
        assert_int_equal(t0.diverged, 0);
        /* The tangent form keeps P q = 0 (P is projected after the update; the prediction projects only Q,
         * F P F^T keeping the null space by itself): rounding only, over 50 propagations between samples. */
        assert_true(t0.null_rel < EKF_NULL_REL_TOL);
        /* 1 deg initial error: with P0 = R and Q << R the error after m updates is at most about
         * e0 / (1 + m) (information form, Q = 0); Q > 0 only makes it faster. Bound: 2 e0/(1+m) + floor. */
        const rotation_result_t t1 = run_rotation(ADCS_EKF_FORM_TANGENT, periods[i], 1.0);
        ADCS_ASSERT_NEAR(t1.final_deg, 0.0, 2.0 / (1.0 + (double)t1.updates) + EKF_ANGLE_FLOOR_DEG);
        assert_int_equal(t1.diverged, 0);
        assert_true(t1.null_rel < EKF_NULL_REL_TOL);
        assert_true(t1.max_deg <= 1.0 + 1e-3);
        assert_true(isfinite(t1.p_trace));
        /* Literal form: recorded, not asserted beyond finiteness (docs/ekf.md). */
        const rotation_result_t l0 = run_rotation(ADCS_EKF_FORM_AS_PUBLISHED, periods[i], 0.0);
        const rotation_result_t l1 = run_rotation(ADCS_EKF_FORM_AS_PUBLISHED, periods[i], 1.0);
        assert_true(isfinite(l0.final_deg) && isfinite(l1.final_deg));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_steady_state_tangent),
        cmocka_unit_test(test_steady_state_as_published),
        cmocka_unit_test(test_outage_grows_by_q),
        cmocka_unit_test(test_init_from_first_sample),
        cmocka_unit_test(test_sign_alignment),
        cmocka_unit_test(test_crossing_180_deg_is_seamless),
        cmocka_unit_test(test_outlier_rejected_and_counted),
        cmocka_unit_test(test_nis_matches_definition),
        cmocka_unit_test(test_rotation_default_converges_literal_recorded),
    };
    return cmocka_run_group_tests_name("adcs_ekf_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
