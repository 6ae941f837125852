/**
 * @file test_adcs_mekf.c
 * @brief Multiplicative EKF (docs/mekf.md): Jacobian against finite differences of an independent double
 *        DCM model, the quaternion residual convention with a known small rotation, torque-driven
 *        propagation against the closed form, outage propagation, Joseph update symmetry and convergence,
 *        the structured propagation / update against the full-matrix equations (both forms), innovation gate
 *        and re-initialisation, gyro-bias estimation, FSW selection. Every numeric variant.
 */
#include "adcs_test.h"
#include "adcs/adcs_fsw.h"
#include "adcs/adcs_mekf.h"
#include "adcs_cfg_uys1.h"

#if defined(ADCS_REAL_F64)
#define MEKF_TOL_J 1.0e-6   /* FD Jacobian: O(tau) + O(eps^2/tau) of the double reference, relative to max|F| */
#define MEKF_TOL_ANG 1.0e-9 /* [rad] closed-form propagation over 10 s */
#else
#define MEKF_TOL_J 1.0e-5   /* float evaluation of F: a few ulps of |J w + h| / J */
#define MEKF_TOL_ANG 2.0e-5 /* [rad] 1000 float steps of a rate ~0.05 rad/s */
#endif

/* ---- independent double model: DCMs, A maps N to B, body-frame error A_true = exp(-[d x]) A_est ---- */
typedef struct { double m[3][3]; } d3_t;

static d3_t d_rot(const double phi[3]) /* exp(-[phi x]) : frame rotation by phi */
{
    const double th = sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]);
    double k[3] = {0.0, 0.0, 0.0};
    if (th > 0.0) {
        for (int i = 0; i < 3; ++i) { k[i] = phi[i] / th; }
    }
    const double c = cos(th);
    const double s = sin(th);
    const double K[3][3] = {{0.0, -k[2], k[1]}, {k[2], 0.0, -k[0]}, {-k[1], k[0], 0.0}};
    d3_t r;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            double kk = 0.0;
            for (int m = 0; m < 3; ++m) { kk += K[i][m] * K[m][j]; }
            r.m[i][j] = ((i == j) ? 1.0 : 0.0) - s * K[i][j] + (1.0 - c) * kk;
        }
    }
    return r;
}

static d3_t d_mul(d3_t a, d3_t b)
{
    d3_t r;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            double acc = 0.0;
            for (int m = 0; m < 3; ++m) { acc += a.m[i][m] * b.m[m][j]; }
            r.m[i][j] = acc;
        }
    }
    return r;
}

static d3_t d_mul_bt(d3_t a, d3_t b)
{
    d3_t r;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            double acc = 0.0;
            for (int m = 0; m < 3; ++m) { acc += a.m[i][m] * b.m[j][m]; }
            r.m[i][j] = acc;
        }
    }
    return r;
}

static const double kJ[3][3] = {{0.16, 0.01, -0.005}, {0.01, 0.15, 0.004}, {-0.005, 0.004, 0.04}};

static void d_wdot(double ji[3][3], const double w[3], const double h[3], const double u[3], double out[3])
{
    double hw[3];
    for (int i = 0; i < 3; ++i) { hw[i] = kJ[i][0] * w[0] + kJ[i][1] * w[1] + kJ[i][2] * w[2] + h[i]; }
    const double c[3] = {w[1] * hw[2] - w[2] * hw[1], w[2] * hw[0] - w[0] * hw[2], w[0] * hw[1] - w[1] * hw[0]};
    for (int i = 0; i < 3; ++i) {
        out[i] = 0.0;
        for (int j = 0; j < 3; ++j) { out[i] += ji[i][j] * (u[j] - c[j]); }
    }
}

static void d_inv3(const double (*a)[3], double r[3][3])
{
    const double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                       a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                       a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            const int i1 = (j + 1) % 3, i2 = (j + 2) % 3, j1 = (i + 1) % 3, j2 = (i + 2) % 3;
            r[i][j] = (a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]) / det;
        }
    }
}

static adcs_mekf_params_t model_params(void)
{
    adcs_mekf_params_t p;
    adcs_mekf_params_default(&p, 0.01);
    double ji[3][3];
    d_inv3(kJ, ji);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            p.J_B[i][j] = adcs_r(kJ[i][j]);
            p.J_inv[i][j] = adcs_r(ji[i][j]);
        }
    }
    return p;
}

static adcs_vec3_t v3(double x, double y, double z)
{
    adcs_vec3_t v;
    v.v[0] = adcs_r(x);
    v.v[1] = adcs_r(y);
    v.v[2] = adcs_r(z);
    return v;
}

/* Error state after tau of the true and estimated motion, the true state perturbed by e from the estimate. */
static void d_error_after(const double w[3], const double h[3], const double u[3], const double e[6], double tau,
                          double gyro, double out[6])
{
    double ji[3][3];
    d_inv3(kJ, ji);

    const double a0[3] = {0.3, -0.2, 0.5};
    const d3_t ae0 = d_rot(a0);
    const d3_t at0 = d_mul(d_rot(e), ae0);
    double wt[3], phe[3], pht[3], fe[3], ft[3];
    for (int i = 0; i < 3; ++i) { wt[i] = (gyro != 0.0) ? w[i] - e[3 + i] : w[i] + e[3 + i]; }
    if (gyro != 0.0) {
        /* gyro form: estimated rate g - b_est = w; the true rate is g - b_true = w - db */
        for (int i = 0; i < 3; ++i) { fe[i] = 0.0; ft[i] = 0.0; }
    } else {
        d_wdot(ji, w, h, u, fe);
        d_wdot(ji, wt, h, u, ft);
    }
    for (int i = 0; i < 3; ++i) {
        phe[i] = (w[i] + 0.5 * tau * fe[i]) * tau; /* mean rate over tau times tau */
        pht[i] = (wt[i] + 0.5 * tau * ft[i]) * tau;
    }
    const d3_t ae = d_mul(d_rot(phe), ae0);
    const d3_t at = d_mul(d_rot(pht), at0);
    const d3_t ad = d_mul_bt(at, ae); /* A(d) = A_true A_est^T = exp(-[d x]) */
    out[0] = 0.5 * (ad.m[1][2] - ad.m[2][1]);
    out[1] = 0.5 * (ad.m[2][0] - ad.m[0][2]);
    out[2] = 0.5 * (ad.m[0][1] - ad.m[1][0]);
    for (int i = 0; i < 3; ++i) {
        out[3 + i] = (gyro != 0.0) ? e[3 + i] : (wt[i] + tau * ft[i]) - (w[i] + tau * fe[i]);
    }

}

static void check_jacobian(int gyro)
{
    adcs_mekf_params_t p = model_params();
    p.use_gyro = gyro;
    const double w[3] = {0.05, -0.08, 0.12};
    const double h[3] = {0.01, -0.02, 0.015};
    const double u[3] = {1e-3, -5e-4, 2e-4};
    adcs_mat6_t f;
    adcs_mekf_jacobian(&p, v3(w[0], w[1], w[2]), v3(h[0], h[1], h[2]), &f);
    const double tau = 1e-4; /* central in tau and in the perturbation: O(tau^2) + O(eps^2 / tau) */
    const double eps = 1e-6;
    double fmax = 0.0;
    double fd[6][6];
    for (int j = 0; j < 6; ++j) {
        double ep[6] = {0, 0, 0, 0, 0, 0}, em[6] = {0, 0, 0, 0, 0, 0}, gp[6], gm[6], bp[6], bm[6];
        ep[j] = eps;
        em[j] = -eps;
        d_error_after(w, h, u, ep, tau, (double)gyro, gp);
        d_error_after(w, h, u, em, tau, (double)gyro, gm);
        d_error_after(w, h, u, ep, -tau, (double)gyro, bp);
        d_error_after(w, h, u, em, -tau, (double)gyro, bm);
        for (int i = 0; i < 6; ++i) {
            const double phi_f = (gp[i] - gm[i]) / (2.0 * eps);
            const double phi_b = (bp[i] - bm[i]) / (2.0 * eps);
            fd[i][j] = (phi_f - phi_b) / (2.0 * tau);
            fmax = fmax > fabs(fd[i][j]) ? fmax : fabs(fd[i][j]);
        }
    }
    for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) {
            ADCS_ASSERT_NEAR(adcs_to_double(f.m[i][j]), fd[i][j], MEKF_TOL_J * fmax);
        }
    }
    /* the check can fail: the gyroscopic block with the printed S(w) of [001 2.29] (sign flipped) is far
     * outside the tolerance */
    if (gyro == 0) {
        assert_true(fabs(-adcs_to_double(f.m[3][5]) - fd[3][5]) > 100.0 * MEKF_TOL_J * fmax);
    }
}

static void test_jacobian_model_form_vs_fd(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MEKF-02");
    check_jacobian(0);
}

static void test_jacobian_gyro_form_vs_fd(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MEKF-02, FSW-MEKF-07");
    check_jacobian(1);
}

static void test_residual_convention_known_small_rotation(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MEKF-01");
    const adcs_quat_t q_est = adcs_quat_from_axis_angle(v3(0.6, 0.0, 0.8), adcs_r(0.7));
    const double d = 1e-3; /* 1 mrad about body x, applied after the estimate */
    const adcs_quat_t dq = adcs_quat_from_axis_angle(v3(1.0, 0.0, 0.0), adcs_r(d));
    /* A(dq) is the frame rotation [[1,0,0],[0,c,s],[0,-s,c]] */
    adcs_mat3_t ad;
    adcs_quat_to_dcm(dq, &ad);
    ADCS_ASSERT_NEAR(adcs_to_double(ad.m[1][2]), sin(d), 1e-7);
    ADCS_ASSERT_NEAR(adcs_to_double(ad.m[2][1]), -sin(d), 1e-7);
    const adcs_quat_t q_meas = adcs_quat_mul(q_est, dq); /* first q_est, then dq: A = A(dq) A(q_est) */
    adcs_mat3_t ae, am;
    adcs_quat_to_dcm(q_est, &ae);
    adcs_quat_to_dcm(q_meas, &am);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            double acc = 0.0;
            for (int m = 0; m < 3; ++m) { acc += adcs_to_double(ad.m[i][m]) * adcs_to_double(ae.m[m][j]); }
            ADCS_ASSERT_NEAR(adcs_to_double(am.m[i][j]), acc, 1e-6);
        }
    }
    const adcs_vec3_t r = adcs_mekf_residual(q_est, q_meas);
    ADCS_ASSERT_NEAR(adcs_to_double(r.v[0]), d, 1e-6 * d + 2e-7);
    ADCS_ASSERT_NEAR(adcs_to_double(r.v[1]), 0.0, 2e-7);
    ADCS_ASSERT_NEAR(adcs_to_double(r.v[2]), 0.0, 2e-7);
    /* the other product order is a rotation about the rotated axis: a different residual */
    const adcs_vec3_t wrong = adcs_mekf_residual(q_est, adcs_quat_mul(dq, q_est));
    assert_true(fabs(adcs_to_double(wrong.v[0]) - d) > 0.1 * d);
    /* -q_meas is the same attitude: same residual */
    adcs_quat_t neg = q_meas;
    for (int i = 0; i < 4; ++i) { neg.q[i] = adcs_neg(neg.q[i]); }
    const adcs_vec3_t rn = adcs_mekf_residual(q_est, neg);
    ADCS_ASSERT_NEAR(adcs_to_double(rn.v[0]), d, 1e-6 * d + 2e-7);
    /* the reset with the residual lands on the measurement */
    const adcs_quat_t back = adcs_mekf_apply(q_est, r);
    const adcs_vec3_t r2 = adcs_mekf_residual(back, q_meas);
    ADCS_ASSERT_NEAR(adcs_to_double(adcs_v3_norm(r2)), 0.0, 1e-9 + 3e-7);
}

static adcs_mekf_in_t in_meas(adcs_quat_t q, adcs_vec3_t w, int fresh)
{
    adcs_mekf_in_t in;
    in.u_B = adcs_v3_zero();
    in.h_B = adcs_v3_zero();
    in.w_gyro = adcs_v3_zero();
    in.gyro_valid = 0;
    in.q_BN_meas = q;
    in.w_BN_B_meas = w;
    in.meas_new = fresh;
    return in;
}

static void test_torque_propagation_closed_form(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MEKF-03");
    adcs_mekf_params_t p;
    adcs_mekf_params_default(&p, 0.01); /* UYS-1 principal inertia: no gyroscopic term for w along y */
    adcs_mekf_state_t s;
    adcs_mekf_out_t o;
    adcs_mekf_init(&s);
    adcs_mekf_in_t in = in_meas(adcs_quat_identity(), adcs_v3_zero(), 1);
    assert_int_equal(adcs_mekf_step(&p, &s, &in, &o), ADCS_OK);
    assert_int_equal(o.reinitialized, 1);
    in.meas_new = 0;
    in.u_B = v3(0.0, 1e-3, 0.0);
    const double jy = 0.1521;
    double p_prev = 0.0;
    for (int k = 1; k <= 1000; ++k) {
        assert_int_equal(adcs_mekf_step(&p, &s, &in, &o), ADCS_OK);
        assert_true(adcs_cov_to_double(o.P_diag[1]) > p_prev); /* outage: the attitude variance only grows */
        p_prev = adcs_cov_to_double(o.P_diag[1]);
    }
    const double t = 10.0;
    ADCS_ASSERT_NEAR(adcs_to_double(o.w_BN_B.v[1]), 1e-3 * t / jy, 1e-4 * 1e-3 * t / jy);
    /* linear rate: the mean-rate exact step integrates theta = u t^2 / (2 J) exactly */
    const double th = 0.5 * 1e-3 * t * t / jy;
    const adcs_quat_t expect = adcs_quat_from_axis_angle(v3(0.0, 1.0, 0.0), adcs_r(th));
    ADCS_ASSERT_NEAR(adcs_to_double(adcs_quat_angle(adcs_quat_error(o.q_BN, expect))), 0.0, MEKF_TOL_ANG);
}

static void test_update_converges_joseph_symmetric(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MEKF-04");
    adcs_mekf_params_t p;
    adcs_mekf_params_default(&p, 0.01);
    adcs_mekf_state_t s;
    adcs_mekf_out_t o;
    adcs_mekf_init(&s);
    /* truth: constant rate about z (principal, torque-free), samples at 2 Hz, exact; the estimate starts
     * 1e-4 rad (3 sigma of the x-axis noise) off */
    const double wz = 0.02;
    adcs_mekf_in_t in = in_meas(adcs_quat_identity(), v3(0.0, 0.0, wz), 1);
    (void)adcs_mekf_step(&p, &s, &in, &o);
    s.q_BN = adcs_quat_from_axis_angle(v3(1.0, 0.0, 0.0), adcs_r(1e-4));
    int updates = 0;
    for (int k = 1; k <= 6000; ++k) {
        const int fresh = (k % 50) == 0;
        in = in_meas(adcs_quat_from_axis_angle(v3(0.0, 0.0, 1.0), adcs_r(wz * 0.01 * (double)k)), v3(0.0, 0.0, wz), fresh);
        assert_int_equal(adcs_mekf_step(&p, &s, &in, &o), ADCS_OK);
        updates += o.updated;
        assert_int_equal(o.rejected, 0);
        for (int i = 0; i < ADCS_MEKF_N; ++i) {
            assert_true(adcs_cov_to_double(s.P.m[i][i]) > 0.0);
            for (int j = 0; j < ADCS_MEKF_N; ++j) { assert_true(s.P.m[i][j] == s.P.m[j][i]); }
        }
    }
    assert_int_equal(updates, 120);
    const adcs_quat_t truth = adcs_quat_from_axis_angle(v3(0.0, 0.0, 1.0), adcs_r(wz * 60.0));
    const double err = adcs_to_double(adcs_quat_angle(adcs_quat_error(o.q_BN, truth)));
    assert_true(err < 1e-5); /* from 1e-4 rad: removed at the information rate */
    ADCS_ASSERT_NEAR(adcs_to_double(o.w_BN_B.v[2]), wz, 1e-5);
    /* after the update the attitude variance is below the measurement variance */
    assert_true(adcs_cov_to_double(o.P_diag[0]) < adcs_cov_to_double(p.R_att[0]));
}

static void test_gate_rejects_counts_reinitialises(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MEKF-05");
    adcs_mekf_params_t p;
    adcs_mekf_params_default(&p, 0.01);
    adcs_mekf_state_t s;
    adcs_mekf_out_t o;
    adcs_mekf_init(&s);
    adcs_mekf_in_t in = in_meas(adcs_quat_identity(), adcs_v3_zero(), 1);
    (void)adcs_mekf_step(&p, &s, &in, &o);
    assert_int_equal(o.gated, 0); /* initialised from the sample: no gate, no NIS */
    assert_true(adcs_to_double(o.nis) == 0.0);
    for (int k = 1; k <= 500; ++k) {
        in.meas_new = (k % 50) == 0;
        (void)adcs_mekf_step(&p, &s, &in, &o);
        assert_int_equal(o.gated, in.meas_new); /* every later sample goes through the gate, only they do */
        if (in.meas_new == 0) {
            assert_true(adcs_to_double(o.nis) == 0.0);
        }
    }
    const adcs_quat_t before = o.q_BN;
    const adcs_quat_t outlier = adcs_quat_from_axis_angle(v3(1.0, 0.0, 0.0), adcs_r(1.0 * ADCS_TEST_PI / 180.0));
    in = in_meas(outlier, adcs_v3_zero(), 1);
    (void)adcs_mekf_step(&p, &s, &in, &o);
    assert_int_equal(o.rejected, 1);
    assert_int_equal(o.gated, 1);
    assert_true(adcs_to_double(o.nis) > adcs_to_double(p.gate_nis));
    assert_int_equal(s.reject_count, 1);
    ADCS_ASSERT_NEAR(adcs_to_double(adcs_quat_angle(adcs_quat_error(o.q_BN, before))), 0.0, 1e-6);
    for (int r = 2; r <= 10; ++r) {
        (void)adcs_mekf_step(&p, &s, &in, &o);
    }
    assert_int_equal(s.reject_count, 10);
    assert_int_equal(o.reinitialized, 1);
    assert_int_equal(s.reinit_count, 1);
    ADCS_ASSERT_NEAR(adcs_to_double(adcs_quat_angle(adcs_quat_error(o.q_BN, outlier))), 0.0, 1e-6);
}

static void test_gyro_bias_estimated(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MEKF-07");
    adcs_mekf_params_t p;
    adcs_mekf_params_default(&p, 0.01);
    p.use_gyro = 1;
    adcs_mekf_state_t s;
    adcs_mekf_out_t o;
    adcs_mekf_init(&s);
    const adcs_vec3_t b = v3(2e-4, -1e-4, 3e-4); /* ~40 deg/h */
    adcs_mekf_in_t in = in_meas(adcs_quat_identity(), adcs_v3_zero(), 1);
    in.w_gyro = b;
    in.gyro_valid = 1;
    (void)adcs_mekf_step(&p, &s, &in, &o);
    for (int k = 1; k <= 30000; ++k) {
        in.meas_new = (k % 50) == 0;
        assert_int_equal(adcs_mekf_step(&p, &s, &in, &o), ADCS_OK);
    }
    for (int i = 0; i < 3; ++i) {
        ADCS_ASSERT_NEAR(adcs_to_double(o.bias.v[i]), adcs_to_double(b.v[i]), 2e-6);
        ADCS_ASSERT_NEAR(adcs_to_double(o.w_BN_B.v[i]), 0.0, 2e-6);
    }
    ADCS_ASSERT_NEAR(adcs_to_double(adcs_quat_angle(o.q_BN)), 0.0, 2e-5);
}

/* ---- the structured products of the filter against the textbook full-matrix forms, in double ---- */
typedef struct { double m[6][6]; } d6_t;

static void d6_mul(const d6_t *a, const d6_t *b, int bt, d6_t *r) /* r = a b, or a b^T when bt */
{
    for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) {
            double acc = 0.0;
            for (int m = 0; m < 6; ++m) { acc += a->m[i][m] * ((bt != 0) ? b->m[j][m] : b->m[m][j]); }
            r->m[i][j] = acc;
        }
    }
}

static void d6_inv_spd(const d6_t *a, d6_t *r) /* Gauss-Jordan on [a | I] (a SPD: no pivoting) */
{
    double w[6][12];
    for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) {
            w[i][j] = a->m[i][j];
            w[i][j + 6] = (i == j) ? 1.0 : 0.0;
        }
    }
    for (int c = 0; c < 6; ++c) {
        const double d = w[c][c];
        for (int j = 0; j < 12; ++j) { w[c][j] /= d; }
        for (int i = 0; i < 6; ++i) {
            if (i != c) {
                const double f = w[i][c];
                for (int j = 0; j < 12; ++j) { w[i][j] -= f * w[c][j]; }
            }
        }
    }
    for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) { r->m[i][j] = w[i][j + 6]; }
    }
}

/* max |P_ij - E_ij| / sqrt(E_ii E_jj) */
static double d6_cov_err(const adcs_mat6_t *p, const d6_t *e)
{
    double worst = 0.0;
    for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) {
            const double d = fabs(adcs_cov_to_double(p->m[i][j]) - e->m[i][j]) / sqrt(e->m[i][i] * e->m[j][j]);
            worst = (d > worst) ? d : worst;
        }
    }
    return worst;
}

/* One propagation step and one propagation + update step from a correlated P, against the documented
 * equations evaluated with full 6x6 matrices in double (Phi = I + F T + (F T)^2/2, P = Phi P Phi^T + Q_d,
 * S = H P H^T + R, K = P H^T S^-1, Joseph form, dx = K nu, multiplicative reset): the filter computes them
 * with the structure of F, H and R, upper triangles, substitutions instead of S^-1 and Q_d cached at init. */
static void check_full_matrix_forms(int gyro)
{
    adcs_mekf_params_t p = model_params();
    p.use_gyro = gyro;
    const double t = adcs_to_double(p.dt_s);
    adcs_mekf_state_t s;
    adcs_mekf_out_t o;
    adcs_mekf_init(&s);
    adcs_mekf_in_t in = in_meas(adcs_quat_from_axis_angle(v3(0.6, 0.0, 0.8), adcs_r(0.7)), v3(0.05, -0.08, 0.12), 1);
    in.h_B = v3(0.01, -0.02, 0.015);
    in.w_gyro = v3(0.051, -0.079, 0.121);
    in.gyro_valid = 1;
    (void)adcs_mekf_step(&p, &s, &in, &o);
    s.bias = v3(2e-4, -1e-4, 3e-4);
    /* a correlated covariance: P = G G^T, G lower triangular with the filter's magnitudes */
    const double sc[6] = {3e-5, 3e-5, 2e-4, 4e-4, 4e-4, 3e-3};
    for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) {
            double acc = 0.0;
            for (int m = 0; m <= ((i < j) ? i : j); ++m) {
                acc += (0.3 + 0.1 * (double)((i + 2 * m) % 5)) * (0.3 + 0.1 * (double)((j + 2 * m) % 5));
            }
            s.P.m[i][j] = adcs_cov_r(acc * sc[i] * sc[j]);
        }
    }
    in.u_B = v3(1e-3, -5e-4, 2e-4);
    in.h_B = v3(0.012, -0.018, 0.014);
    in.w_gyro = v3(0.052, -0.078, 0.119);
    const double tol_p = ADCS_TEST_PICK(1e-13, 2e-6, 2e-8); /* observed 6e-16, 1.2e-7, 7.5e-10 */
    for (int pass = 0; pass < 2; ++pass) { /* propagation only, then propagation and update */
        d6_t pm;
        for (int i = 0; i < 6; ++i) {
            for (int j = 0; j < 6; ++j) { pm.m[i][j] = adcs_cov_to_double(s.P.m[i][j]); }
        }
        /* mean rate and momentum over the step (docs/mekf.md), RK4 in double */
        double w0[3], wm[3], w1[3], hm[3], u[3];
        for (int i = 0; i < 3; ++i) {
            w0[i] = adcs_to_double(s.w_BN_B.v[i]);
            hm[i] = 0.5 * (adcs_to_double(s.h_prev_B.v[i]) + adcs_to_double(in.h_B.v[i]));
            u[i] = adcs_to_double(in.u_B.v[i]);
            const double g = adcs_to_double(in.w_gyro.v[i]);
            wm[i] = 0.5 * (adcs_to_double(s.w_gyro_prev.v[i]) + g) - adcs_to_double(s.bias.v[i]);
            w1[i] = g - adcs_to_double(s.bias.v[i]);
        }
        if (gyro == 0) {
            double ji[3][3], k1[3], k2[3], k3[3], k4[3], a[3];
            d_inv3(kJ, ji);
            d_wdot(ji, w0, hm, u, k1);
            for (int i = 0; i < 3; ++i) { a[i] = w0[i] + 0.5 * t * k1[i]; }
            d_wdot(ji, a, hm, u, k2);
            for (int i = 0; i < 3; ++i) { a[i] = w0[i] + 0.5 * t * k2[i]; }
            d_wdot(ji, a, hm, u, k3);
            for (int i = 0; i < 3; ++i) { a[i] = w0[i] + t * k3[i]; }
            d_wdot(ji, a, hm, u, k4);
            for (int i = 0; i < 3; ++i) {
                w1[i] = w0[i] + t / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
                wm[i] = 0.5 * (w0[i] + w1[i]);
            }
        }
        /* Phi = I + F T + (F T)^2 / 2 and Q_d as full 6x6 matrices */
        adcs_mat6_t f;
        adcs_mekf_jacobian(&p, v3(wm[0], wm[1], wm[2]), v3(hm[0], hm[1], hm[2]), &f);
        d6_t ft, ft2, phi, q, c, pp;
        for (int i = 0; i < 6; ++i) {
            for (int j = 0; j < 6; ++j) { ft.m[i][j] = adcs_to_double(f.m[i][j]) * t; }
        }
        d6_mul(&ft, &ft, 0, &ft2);
        for (int i = 0; i < 6; ++i) {
            for (int j = 0; j < 6; ++j) {
                phi.m[i][j] = ((i == j) ? 1.0 : 0.0) + ft.m[i][j] + 0.5 * ft2.m[i][j];
                const int a = i % 3;
                const int b = j % 3;
                const double tt = (i < 3 && j < 3) ? t * t * t / 3.0 : ((i >= 3 && j >= 3) ? t : 0.5 * t * t);
                if (gyro != 0) {
                    const double sv2 = adcs_cov_to_double(p.gyro_arw_sq);
                    const double su2 = adcs_cov_to_double(p.gyro_rrw_sq);
                    const double qq = (i < 3 && j < 3) ? sv2 * t + su2 * tt
                                                       : ((i >= 3 && j >= 3) ? su2 * tt : -su2 * tt);
                    q.m[i][j] = (a == b) ? qq : 0.0;
                } else {
                    double m = 0.0;
                    for (int k = 0; k < 3; ++k) { m += adcs_to_double(p.J_inv[a][k]) * adcs_to_double(p.J_inv[b][k]); }
                    q.m[i][j] = m * adcs_cov_to_double(p.sigma_torque_sq) * tt;
                }
            }
        }
        d6_mul(&phi, &pm, 0, &c);
        d6_mul(&c, &phi, 1, &pp);
        for (int i = 0; i < 6; ++i) {
            for (int j = 0; j < 6; ++j) { pp.m[i][j] += q.m[i][j]; }
        }
        if (pass == 0) {
            in.meas_new = 0;
            assert_int_equal(adcs_mekf_step(&p, &s, &in, &o), ADCS_OK);
            const double err = d6_cov_err(&s.P, &pp);
            print_message("gyro %d propagation: max |dP| / sqrt(Pii Pjj) = %.3g\n", gyro, err);
            assert_true(err < tol_p);
            for (int i = 0; i < 3; ++i) {
                ADCS_ASSERT_NEAR(adcs_to_double(s.w_BN_B.v[i]), w1[i], ADCS_TEST_PICK(1e-15, 1e-8, 1e-11));
            }
            continue;
        }
        /* update with a sample 5e-5 rad about (1, 2, -1)/sqrt(6) off the predicted attitude and a rate offset;
         * the prediction q_prop (x) dq(wm T) (docs/mekf.md) in the variant's arithmetic */
        const double wn = sqrt(wm[0] * wm[0] + wm[1] * wm[1] + wm[2] * wm[2]);
        const adcs_vec3_t axis = v3(wm[0] / wn, wm[1] / wn, wm[2] / wn);
        const adcs_quat_t q_pred = adcs_quat_mul(s.q_BN, adcs_quat_from_axis_angle(axis, adcs_r(wn * t)));
        const double ax[3] = {0.40824829046386302, 0.81649658092772603, -0.40824829046386302};
        in.meas_new = 1;
        in.q_BN_meas = adcs_quat_mul(q_pred, adcs_quat_from_axis_angle(v3(ax[0], ax[1], ax[2]), adcs_r(5e-5)));
        in.w_BN_B_meas = v3(w1[0] + 3e-4, w1[1] - 2e-4, w1[2] + 1e-4);
        double nu[6];
        const adcs_vec3_t dth = adcs_mekf_residual(q_pred, in.q_BN_meas);
        for (int i = 0; i < 3; ++i) {
            nu[i] = adcs_to_double(dth.v[i]);
            nu[i + 3] = adcs_to_double(in.w_BN_B_meas.v[i]) - w1[i]; /* w_pred: w (model) or g - b (gyro) */
        }
        /* S, K, dx and the Joseph form in full (H = diag(I, +-I)) */
        const double hw = (gyro != 0) ? -1.0 : 1.0;
        d6_t hm6, s6, si, k6, a6, t1, t2;
        for (int i = 0; i < 6; ++i) {
            for (int j = 0; j < 6; ++j) { hm6.m[i][j] = (i == j) ? ((i < 3) ? 1.0 : hw) : 0.0; }
        }
        d6_mul(&hm6, &pp, 0, &t1);
        d6_mul(&t1, &hm6, 1, &s6);
        double r6[6];
        for (int i = 0; i < 6; ++i) {
            r6[i] = adcs_cov_to_double(s.r_diag[i]);
            s6.m[i][i] += r6[i];
        }
        d6_inv_spd(&s6, &si);
        d6_mul(&pp, &hm6, 1, &t1);
        d6_mul(&t1, &si, 0, &k6);
        d6_mul(&k6, &hm6, 0, &t1);
        for (int i = 0; i < 6; ++i) {
            for (int j = 0; j < 6; ++j) { a6.m[i][j] = ((i == j) ? 1.0 : 0.0) - t1.m[i][j]; }
        }
        d6_mul(&a6, &pp, 0, &t1);
        d6_mul(&t1, &a6, 1, &t2);
        double dx[6];
        double nis = 0.0;
        for (int i = 0; i < 6; ++i) {
            dx[i] = 0.0;
            for (int j = 0; j < 6; ++j) {
                for (int m = 0; m < 6; ++m) { t2.m[i][j] += k6.m[i][m] * r6[m] * k6.m[j][m]; }
                dx[i] += k6.m[i][j] * nu[j];
                nis += nu[i] * si.m[i][j] * nu[j];
            }
        }
        const adcs_vec3_t b0 = s.bias;
        assert_int_equal(adcs_mekf_step(&p, &s, &in, &o), ADCS_OK);
        assert_int_equal(o.updated, 1);
        assert_int_equal(o.gated, 1);
        ADCS_ASSERT_NEAR(adcs_to_double(o.nis), nis, ADCS_TEST_PICK(1e-9, 2e-3, 1e-4) * nis);
        const double err = d6_cov_err(&s.P, &t2);
        print_message("gyro %d update: max |dP| / sqrt(Pii Pjj) = %.3g, NIS %.6g\n", gyro, err, nis);
        assert_true(err < ADCS_TEST_PICK(1e-13, 3e-6, 2e-8)); /* observed 8e-16, 2.2e-7, 4.5e-10 */
        /* the correction: rate (or bias) and the multiplicative reset q_pred (x) dq(dtheta) */
        for (int i = 0; i < 3; ++i) {
            const double w_exp = (gyro != 0) ? w1[i] - dx[i + 3] : w1[i] + dx[i + 3];
            ADCS_ASSERT_NEAR(adcs_to_double(o.w_BN_B.v[i]), w_exp, ADCS_TEST_PICK(1e-14, 5e-7, 1e-10));
            if (gyro != 0) {
                ADCS_ASSERT_NEAR(adcs_to_double(o.bias.v[i]), adcs_to_double(b0.v[i]) + dx[i + 3],
                                 ADCS_TEST_PICK(1e-14, 2e-8, 1e-10));
            }
        }
        const adcs_quat_t q_exp = adcs_mekf_apply(q_pred, v3(dx[0], dx[1], dx[2]));
        ADCS_ASSERT_NEAR(adcs_to_double(adcs_quat_angle(adcs_quat_error(o.q_BN, q_exp))), 0.0,
                         ADCS_TEST_PICK(1e-12, 1e-6, 1e-9));
    }
}

static void test_structured_products_match_full_forms(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MEKF-03, FSW-MEKF-04, FSW-MEKF-07");
    check_full_matrix_forms(0);
    check_full_matrix_forms(1);
}

static void test_params_validate(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01");
    adcs_mekf_params_t p;
    adcs_mekf_params_default(&p, 0.01);
    assert_int_equal(adcs_mekf_params_validate(&p), ADCS_OK);
    p.R_att[2] = adcs_cov_r(0.0);
    assert_int_equal(adcs_mekf_params_validate(&p), ADCS_E_PARAM);
    adcs_mekf_params_default(&p, 0.01);
    p.use_gyro = 2;
    assert_int_equal(adcs_mekf_params_validate(&p), ADCS_E_PARAM);
    adcs_mekf_params_default(&p, 0.01);
    p.sigma_torque_sq = adcs_cov_r(-1.0e-3);
    assert_int_equal(adcs_mekf_params_validate(&p), ADCS_E_PARAM);
    assert_int_equal(adcs_mekf_params_validate(NULL), ADCS_E_NULL);
}

static adcs_fsw_state_t g_fsw;

static void test_fsw_selects_mekf_rate(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-MEKF-06");
    adcs_fsw_params_t p;
    adcs_cfg_uys1_fill(&p);
    p.estimator = (int32_t)ADCS_EST_MEKF;
    p.fdir.enabled = 0; /* the tach below stays at 0 whatever the command */
    assert_int_equal(adcs_fsw_init(&g_fsw, &p), ADCS_OK);
    adcs_fsw_in_t in;
    adcs_fsw_out_t out;
    in.gyro_w_B = adcs_v3_zero();
    in.gyro_status = ADCS_GYRO_STATUS_VALID;
    const adcs_quat_t q = adcs_quat_from_axis_angle(v3(0.0, 1.0, 0.0), adcs_r(0.1));
    for (int k = 0; k < 60; ++k) {
        in.utime_us = (int64_t)k * 10000;
        in.st_sample_utime_us = (int64_t)(k - (k % 50)) * 10000;
        in.st_q_BN = q;
        in.st_w_BN_B = adcs_v3_zero();
        in.st_status = ADCS_ST_STATUS_VALID;
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            in.tach_h_Nms[j] = adcs_r(0.0);
            in.tach_status[j] = ADCS_TACH_STATUS_OK;
        }
        (void)adcs_fsw_step(&g_fsw, &in, &out);
    }
    assert_int_equal(out.estimator, ADCS_EST_MEKF);
    assert_int_equal(out.n_state, 6);
    assert_int_equal(out.mode, ADCS_MODE_POINTING);
    /* the PD torque of the previous steps spun the model up: the controller's rate is the MEKF's, not the
     * held zero measurement */
    assert_true(adcs_to_double(out.w_BN_B_est.v[1]) < -1e-5);
    ADCS_ASSERT_NEAR(adcs_to_double(out.w_BN_B_est.v[1]), adcs_to_double(g_fsw.mekf.w_BN_B.v[1]), 0.0);
    /* gyro flag: the rate comes from the gyro in the gyro form */
    p.gyro = 1;
    assert_int_equal(adcs_fsw_init(&g_fsw, &p), ADCS_OK);
    in.gyro_w_B = v3(0.0, 0.0, 0.01);
    in.utime_us = 0;
    in.st_sample_utime_us = 0;
    (void)adcs_fsw_step(&g_fsw, &in, &out);
    ADCS_ASSERT_NEAR(adcs_to_double(out.w_BN_B_est.v[2]), 0.01, 1e-7);
    in.utime_us = 10000;
    in.gyro_status = 1; /* NO_DATA */
    (void)adcs_fsw_step(&g_fsw, &in, &out);
    assert_true((out.fault_flags & ADCS_FAULT_GYRO_INVALID) != 0);
    ADCS_ASSERT_NEAR(adcs_to_double(out.w_BN_B_est.v[2]), 0.01, 1e-7); /* held */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_jacobian_model_form_vs_fd),
        cmocka_unit_test(test_jacobian_gyro_form_vs_fd),
        cmocka_unit_test(test_residual_convention_known_small_rotation),
        cmocka_unit_test(test_torque_propagation_closed_form),
        cmocka_unit_test(test_update_converges_joseph_symmetric),
        cmocka_unit_test(test_gate_rejects_counts_reinitialises),
        cmocka_unit_test(test_gyro_bias_estimated),
        cmocka_unit_test(test_structured_products_match_full_forms),
        cmocka_unit_test(test_params_validate),
        cmocka_unit_test(test_fsw_selects_mekf_rate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
