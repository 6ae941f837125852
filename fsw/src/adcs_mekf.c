/**
 * @file adcs_mekf.c
 * @brief Multiplicative EKF with a model-based rate (and the classic gyro form); docs/mekf.md.
 *
 * Step k (period T):
 *  propagate  model form: h_m = (h_{k-1} + h_k)/2, w_k = RK4 of w' = J^-1 (u - w x (J w + h_m)) with u the
 *             torque applied over [t_{k-1}, t_k]; gyro form: w = (g_{k-1} + g_k)/2 - b. Then with the mean
 *             rate w_m over the step q_k = Omega(w_m) q_{k-1} [001 2.19-2.21] (exact for a constant rate),
 *             Phi = I + F T + F^2 T^2 / 2 with F evaluated at w_m, P = Phi P Phi^T + Q_d.
 *  update     nu = [dtheta(q_est, q_meas); w_meas - w_pred], H = diag(I, +-I), S = H P H^T + R,
 *             gate on nu^T S^-1 nu, K = P H^T S^-1, dx = K nu, Joseph P = (I - K H) P (I - K H)^T + K R K^T,
 *             reset: q <- q (x) dq(dx_theta), w (or b) += dx_2, dx <- 0.
 * Numeric classes (docs/fixed-point.md): P, Q_d, R, S, K R K^T, the squared noise densities and the pivot
 * floor are covariance class (adcs_cov_t); F, Phi, I - K H, K = P S^-1, nu, dx and the states are unit /
 * rate class; S^-1 carries the inverse scale, so the NIS goes through adcs_icov_form.
 */
#include "adcs/adcs_mekf.h"

#include <stddef.h>

#include "adcs/adcs_check.h"

#define MEKF_N ADCS_MEKF_N
/* Cholesky pivots of S must exceed this fraction of min(R) (S >= R in exact arithmetic). */
#define MEKF_PIVOT_FRACTION 1.0e-2
#define MEKF_MIN_NORM 0.5


adcs_cov_t adcs_mekf_noise_sq(double sigma)
{
    /* square of the value adcs_r(sigma) holds (exact in double for f32), then one rounding to the class */
    const double s = adcs_to_double(adcs_r(sigma));
    return adcs_cov_r(s * s);
}

void adcs_mekf_params_default(adcs_mekf_params_t *p, double dt_s)
{
    if (p == NULL) {
        return;
    }
    /* Sinclair S3S [001 Table 3.1], datasheet values used as 1-sigma (as the sim's shipped scenarios). */
    const double deg = 0.017453292519943295;
    const double att_deg[3] = {0.002, 0.002, 0.02};
    const double rate_deg_s[3] = {0.03, 0.03, 0.3};
    p->dt_s = adcs_r(dt_s);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            p->J_B[r][c] = adcs_r(0.0);
            p->J_inv[r][c] = adcs_r(0.0);
        }
        p->R_att[r] = adcs_cov_r((att_deg[r] * deg) * (att_deg[r] * deg));
        p->R_rate[r] = adcs_cov_r((rate_deg_s[r] * deg) * (rate_deg_s[r] * deg));
    }
    p->J_B[0][0] = adcs_r(0.1521); /* replaced by the FSW's inertia at init */
    p->J_B[1][1] = adcs_r(0.1521);
    p->J_B[2][2] = adcs_r(0.0375);
    p->J_inv[0][0] = adcs_r(1.0 / 0.1521);
    p->J_inv[1][1] = adcs_r(1.0 / 0.1521);
    p->J_inv[2][2] = adcs_r(1.0 / 0.0375);
    p->use_gyro = 0;
    /* 1e-5 N m over a 0.5 s star-tracker interval: 1e-5 * sqrt(0.5) = 7e-6 N m s^0.5 (docs/mekf.md) */
    p->sigma_torque_sq = adcs_mekf_noise_sq(7.0e-6);
    p->gyro_arw_sq = adcs_mekf_noise_sq(0.15 * deg / 60.0);           /* 0.15 deg/sqrt(h) */
    p->gyro_rrw_sq = adcs_mekf_noise_sq(0.5 * deg / 3600.0 / 60.0);   /* 0.5 deg/h/sqrt(h) */
    p->gyro_bias0_var = adcs_mekf_noise_sq(20.0 * deg / 3600.0);      /* 20 deg/h */
    p->gate_nis = adcs_r(22.46); /* chi-square, 6 degrees of freedom, 99.9 % */
    p->max_consecutive_rejects = 10;
}

adcs_status_t adcs_mekf_params_validate(const adcs_mekf_params_t *p)
{
    if (p == NULL) {
        return ADCS_E_NULL;
    }
    if (!adcs_in_range(p->dt_s, 1.0e-6, 10.0) || !adcs_in_range(p->gate_nis, 1.0e-3, 1.0e12)) {
        return ADCS_E_PARAM;
    }
    for (int i = 0; i < 3; ++i) {
        if (!adcs_cov_in_range(p->R_att[i], 1.0e-30, 1.0) || !adcs_cov_in_range(p->R_rate[i], 1.0e-30, 1.0) ||
            !(p->R_att[i] > adcs_cov_r(0.0)) || !(p->R_rate[i] > adcs_cov_r(0.0))) {
            return ADCS_E_PARAM;
        }
        for (int j = 0; j < 3; ++j) {
            if (!adcs_in_range(p->J_B[i][j], -1.0e6, 1.0e6) || !adcs_in_range(p->J_inv[i][j], -1.0e9, 1.0e9)) {
                return ADCS_E_PARAM;
            }
        }
    }
    /* squares of the former 1-sigma ranges [0, 1] and [1e-12, 1]; the bias variance must be > 0 */
    if (!adcs_cov_in_range(p->sigma_torque_sq, 0.0, 1.0) || !adcs_cov_in_range(p->gyro_arw_sq, 0.0, 1.0) ||
        !adcs_cov_in_range(p->gyro_rrw_sq, 0.0, 1.0) || !adcs_cov_in_range(p->gyro_bias0_var, 1.0e-24, 1.0) ||
        !(p->gyro_bias0_var > adcs_cov_r(0.0))) {
        return ADCS_E_PARAM;
    }
    if ((p->use_gyro != 0) && (p->use_gyro != 1)) {
        return ADCS_E_PARAM;
    }
    if ((p->max_consecutive_rejects < 1) || (p->max_consecutive_rejects > 100000)) {
        return ADCS_E_PARAM;
    }
    return ADCS_OK;
}

static void m6_zero(adcs_mat6_t *a)
{
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) { a->m[i][j] = adcs_cov_r(0.0); }
    }
}

void adcs_mekf_reset(adcs_mekf_state_t *s)
{
    if (s == NULL) {
        return;
    }
    s->q_BN = adcs_quat_identity();
    s->w_BN_B = adcs_v3_zero();
    s->bias = adcs_v3_zero();
    s->h_prev_B = adcs_v3_zero();
    s->w_gyro_prev = adcs_v3_zero();
    m6_zero(&s->P);
    s->initialized = 0;
    s->consecutive_rejects = 0;
}

void adcs_mekf_init(adcs_mekf_state_t *s)
{
    if (s == NULL) {
        return;
    }
    adcs_mekf_reset(s);
    m6_zero(&s->work_a);
    m6_zero(&s->work_b);
    m6_zero(&s->work_c);
    s->reject_count = 0;
    s->reinit_count = 0;
    s->update_count = 0;
}

static adcs_vec3_t m3a_mul(const adcs_real_t a[3][3], adcs_vec3_t x)
{
    adcs_vec3_t y;
    for (int i = 0; i < 3; ++i) {
        adcs_real_t acc = adcs_mul(a[i][0], x.v[0]);
        acc = adcs_mac(a[i][1], x.v[1], acc);
        y.v[i] = adcs_mac(a[i][2], x.v[2], acc);
    }
    return y;
}

adcs_vec3_t adcs_mekf_wdot(const adcs_mekf_params_t *p, adcs_vec3_t w_B, adcs_vec3_t h_B, adcs_vec3_t u_B)
{
    const adcs_vec3_t htot = adcs_v3_add(m3a_mul(p->J_B, w_B), h_B);
    const adcs_vec3_t rhs = adcs_v3_sub(u_B, adcs_v3_cross(w_B, htot));
    return m3a_mul(p->J_inv, rhs);
}

void adcs_mekf_jacobian(const adcs_mekf_params_t *p, adcs_vec3_t w_B, adcs_vec3_t h_B, adcs_mat6_t *f)
{
    adcs_mat3_t sw;
    adcs_m3_skew(w_B, &sw);
    m6_zero(f);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) { f->m[i][j] = adcs_neg(sw.m[i][j]); } /* -[w x] */
    }
    if (p->use_gyro != 0) {
        for (int i = 0; i < 3; ++i) { f->m[i][i + 3] = adcs_r(-1.0); } /* d(dtheta')/d(db) = -I */
        return;
    }
    for (int i = 0; i < 3; ++i) { f->m[i][i + 3] = adcs_r(1.0); } /* d(dtheta')/d(dw) = I */
    /* d(w')/d(w) = J^-1 ([(J w + h) x] - [w x] J) */
    adcs_mat3_t sh;
    adcs_m3_skew(adcs_v3_add(m3a_mul(p->J_B, w_B), h_B), &sh);
    adcs_mat3_t g;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            adcs_real_t acc = sh.m[i][j];
            for (int m = 0; m < 3; ++m) { acc = adcs_sub(acc, adcs_mul(sw.m[i][m], p->J_B[m][j])); }
            g.m[i][j] = acc;
        }
    }
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            adcs_real_t acc = adcs_r(0.0);
            for (int m = 0; m < 3; ++m) { acc = adcs_mac(p->J_inv[i][m], g.m[m][j], acc); }
            f->m[i + 3][j + 3] = acc;
        }
    }
}

adcs_vec3_t adcs_mekf_residual(adcs_quat_t q_est, adcs_quat_t q_meas)
{
    const adcs_quat_t dq = adcs_quat_mul(adcs_quat_conj(q_est), q_meas);
    const adcs_real_t two = (dq.q[3] < adcs_r(0.0)) ? adcs_r(-2.0) : adcs_r(2.0);
    adcs_vec3_t d;
    for (int i = 0; i < 3; ++i) { d.v[i] = adcs_mul(two, dq.q[i]); }
    return d;
}

adcs_quat_t adcs_mekf_apply(adcs_quat_t q, adcs_vec3_t dtheta)
{
    adcs_quat_t dq;
    for (int i = 0; i < 3; ++i) { dq.q[i] = adcs_mul(adcs_r(0.5), dtheta.v[i]); }
    dq.q[3] = adcs_r(1.0);
    (void)adcs_quat_normalize(&dq, adcs_r(MEKF_MIN_NORM)); /* norm >= 1 */
    adcs_quat_t r = adcs_quat_mul(q, dq);
    (void)adcs_quat_normalize(&r, adcs_r(MEKF_MIN_NORM));
    return r;
}

/* out = a b (no aliasing); the class of the result is the product of the operands' (unit x cov = cov) */
static void m6_mul(const adcs_mat6_t *a, const adcs_mat6_t *b, adcs_mat6_t *out)
{
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) {
            adcs_real_t acc = adcs_r(0.0);
            for (int m = 0; m < MEKF_N; ++m) { acc = adcs_mac(a->m[i][m], b->m[m][j], acc); }
            out->m[i][j] = acc;
        }
    }
}

/* out = a b^T (no aliasing) */
static void m6_mul_bt(const adcs_mat6_t *a, const adcs_mat6_t *b, adcs_mat6_t *out)
{
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) {
            adcs_real_t acc = adcs_r(0.0);
            for (int m = 0; m < MEKF_N; ++m) { acc = adcs_mac(a->m[i][m], b->m[j][m], acc); }
            out->m[i][j] = acc;
        }
    }
}

static void m6_symmetrize(adcs_mat6_t *a)
{
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = i + 1; j < MEKF_N; ++j) {
            const adcs_cov_t v = adcs_mul(adcs_add(a->m[i][j], a->m[j][i]), adcs_r(0.5));
            a->m[i][j] = v;
            a->m[j][i] = v;
        }
    }
}

/* Inverse of the SPD matrix a (destroyed: its lower triangle receives the Cholesky factor) into out.
 * a covariance class: the factor carries 2^12, the inverse 2^-24 (fix); min_pivot covariance class. */
static adcs_status_t m6_spd_inverse(adcs_mat6_t *a, adcs_cov_t min_pivot, adcs_mat6_t *out)
{
    for (int j = 0; j < MEKF_N; ++j) {
        adcs_cov_t d = a->m[j][j];
        for (int k = 0; k < j; ++k) { d = adcs_sub(d, adcs_mul(a->m[j][k], a->m[j][k])); }
        if (!(d > min_pivot) || (adcs_isfinite(d) == 0)) {
            return ADCS_E_NUMERIC;
        }
        const adcs_real_t ljj = adcs_sqrt(d);
        a->m[j][j] = ljj;
        for (int i = j + 1; i < MEKF_N; ++i) {
            adcs_cov_t e = a->m[i][j];
            for (int k = 0; k < j; ++k) { e = adcs_sub(e, adcs_mul(a->m[i][k], a->m[j][k])); }
            a->m[i][j] = adcs_div(e, ljj);
        }
    }
    /* column c of the inverse: L y = e_c, then L^T x = y */
    for (int c = 0; c < MEKF_N; ++c) {
        adcs_real_t y[MEKF_N];
        for (int i = 0; i < MEKF_N; ++i) {
            adcs_real_t e = (i == c) ? adcs_r(1.0) : adcs_r(0.0);
            for (int k = 0; k < i; ++k) { e = adcs_sub(e, adcs_mul(a->m[i][k], y[k])); }
            y[i] = adcs_div(e, a->m[i][i]);
        }
        for (int i = MEKF_N - 1; i >= 0; --i) {
            adcs_real_t e = y[i];
            for (int k = i + 1; k < MEKF_N; ++k) { e = adcs_sub(e, adcs_mul(a->m[k][i], out->m[k][c])); }
            out->m[i][c] = adcs_div(e, a->m[i][i]);
        }
    }
    m6_symmetrize(out);
    return ADCS_OK;
}

/* Measurement noise per element: attitude, rate (+ the gyro sample's white noise in the gyro form). */
static void mekf_r(const adcs_mekf_params_t *p, adcs_cov_t r[MEKF_N])
{
    const adcs_cov_t rg = (p->use_gyro != 0) ? adcs_div(p->gyro_arw_sq, p->dt_s) : adcs_cov_r(0.0);
    for (int i = 0; i < 3; ++i) {
        r[i] = p->R_att[i];
        r[i + 3] = adcs_add(p->R_rate[i], rg);
    }
}

static void mekf_init_from(const adcs_mekf_params_t *p, adcs_mekf_state_t *s, const adcs_mekf_in_t *in)
{
    adcs_quat_t q = in->q_BN_meas;
    s->consecutive_rejects = 0;
    if (adcs_quat_normalize(&q, adcs_r(MEKF_MIN_NORM)) != ADCS_OK) {
        adcs_mekf_reset(s);
        return;
    }
    s->q_BN = q;
    s->h_prev_B = in->h_B;
    m6_zero(&s->P);
    adcs_cov_t r[MEKF_N];
    mekf_r(p, r);
    for (int i = 0; i < 3; ++i) { s->P.m[i][i] = r[i]; }
    if (p->use_gyro != 0) {
        s->bias = adcs_v3_zero();
        s->w_gyro_prev = (in->gyro_valid != 0) ? in->w_gyro : in->w_BN_B_meas;
        s->w_BN_B = s->w_gyro_prev;
        for (int i = 3; i < MEKF_N; ++i) { s->P.m[i][i] = p->gyro_bias0_var; }
    } else {
        s->w_BN_B = in->w_BN_B_meas;
        for (int i = 3; i < MEKF_N; ++i) { s->P.m[i][i] = r[i]; }
    }
    s->initialized = 1;
}

/* Process noise Q_d over one step (docs/mekf.md). */
static void mekf_q(const adcs_mekf_params_t *p, adcs_mat6_t *q)
{
    const adcs_real_t t = p->dt_s;
    const adcs_real_t t2 = adcs_mul(t, t);
    const adcs_real_t t3 = adcs_mul(t2, t);
    m6_zero(q);
    if (p->use_gyro != 0) {
        /* Farrenkopf: attitude sv^2 T + su^2 T^3/3, cross -su^2 T^2/2, bias su^2 T */
        const adcs_cov_t sv2 = p->gyro_arw_sq;
        const adcs_cov_t su2 = p->gyro_rrw_sq;
        for (int i = 0; i < 3; ++i) {
            q->m[i][i] = adcs_add(adcs_mul(sv2, t), adcs_div(adcs_mul(su2, t3), adcs_r(3.0)));
            q->m[i][i + 3] = adcs_neg(adcs_div(adcs_mul(su2, t2), adcs_r(2.0)));
            q->m[i + 3][i] = q->m[i][i + 3];
            q->m[i + 3][i + 3] = adcs_mul(su2, t);
        }
        return;
    }
    /* white disturbance torque: M = s^2 J^-1 J^-T; [M T^3/3, M T^2/2; M T^2/2, M T] */
    const adcs_cov_t s2 = p->sigma_torque_sq;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            adcs_real_t m = adcs_r(0.0);
            for (int k = 0; k < 3; ++k) { m = adcs_mac(p->J_inv[i][k], p->J_inv[j][k], m); }
            m = adcs_mul(m, s2); /* unit x cov: from here covariance class */
            q->m[i][j] = adcs_div(adcs_mul(m, t3), adcs_r(3.0));
            q->m[i][j + 3] = adcs_div(adcs_mul(m, t2), adcs_r(2.0));
            q->m[i + 3][j] = q->m[i][j + 3];
            q->m[i + 3][j + 3] = adcs_mul(m, t);
        }
    }
}

static adcs_status_t mekf_propagate(const adcs_mekf_params_t *p, adcs_mekf_state_t *s, const adcs_mekf_in_t *in)
{
    const adcs_real_t t = p->dt_s;
    adcs_vec3_t wm;
    if (p->use_gyro != 0) {
        const adcs_vec3_t g = (in->gyro_valid != 0) ? in->w_gyro : s->w_gyro_prev;
        wm = adcs_v3_sub(adcs_v3_scale(adcs_v3_add(s->w_gyro_prev, g), adcs_r(0.5)), s->bias);
        s->w_gyro_prev = g;
        s->w_BN_B = adcs_v3_sub(g, s->bias);
    } else {
        const adcs_vec3_t hm = adcs_v3_scale(adcs_v3_add(s->h_prev_B, in->h_B), adcs_r(0.5));
        const adcs_vec3_t w0 = s->w_BN_B;
        const adcs_real_t th = adcs_mul(t, adcs_r(0.5));
        const adcs_vec3_t k1 = adcs_mekf_wdot(p, w0, hm, in->u_B);
        const adcs_vec3_t k2 = adcs_mekf_wdot(p, adcs_v3_add(w0, adcs_v3_scale(k1, th)), hm, in->u_B);
        const adcs_vec3_t k3 = adcs_mekf_wdot(p, adcs_v3_add(w0, adcs_v3_scale(k2, th)), hm, in->u_B);
        const adcs_vec3_t k4 = adcs_mekf_wdot(p, adcs_v3_add(w0, adcs_v3_scale(k3, t)), hm, in->u_B);
        adcs_vec3_t sum = adcs_v3_add(k1, k4);
        sum = adcs_v3_add(sum, adcs_v3_scale(adcs_v3_add(k2, k3), adcs_r(2.0)));
        s->w_BN_B = adcs_v3_add(w0, adcs_v3_scale(sum, adcs_div(t, adcs_r(6.0))));
        wm = adcs_v3_scale(adcs_v3_add(w0, s->w_BN_B), adcs_r(0.5));
        s->h_prev_B = hm; /* overwritten below with h_k; hm kept for the Jacobian */
    }
    const adcs_quat_t q = adcs_quat_propagate(s->q_BN, wm, t); /* exact step, normalised */
    if (adcs_quat_isfinite(q) == 0) {
        return ADCS_E_NUMERIC;
    }
    s->q_BN = q;
    /* Phi = I + F T + F^2 T^2/2 into work_a (work_b holds F, work_c F^2) */
    adcs_mekf_jacobian(p, wm, s->h_prev_B, &s->work_b);
    s->h_prev_B = in->h_B;
    m6_mul(&s->work_b, &s->work_b, &s->work_c);
    const adcs_real_t t2h = adcs_mul(adcs_mul(t, t), adcs_r(0.5));
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) {
            const adcs_real_t id = (i == j) ? adcs_r(1.0) : adcs_r(0.0);
            s->work_a.m[i][j] = adcs_add(adcs_add(id, adcs_mul(s->work_b.m[i][j], t)),
                                         adcs_mul(s->work_c.m[i][j], t2h));
        }
    }
    m6_mul(&s->work_a, &s->P, &s->work_c);     /* Phi P */
    m6_mul_bt(&s->work_c, &s->work_a, &s->P);  /* Phi P Phi^T */
    mekf_q(p, &s->work_b);
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) { s->P.m[i][j] = adcs_add(s->P.m[i][j], s->work_b.m[i][j]); }
    }
    m6_symmetrize(&s->P);
    return ADCS_OK;
}

typedef enum { MEKF_FUSED = 0, MEKF_GATED = 1, MEKF_NUMERIC = 2 } mekf_fuse_t;

static mekf_fuse_t mekf_fuse(const adcs_mekf_params_t *p, adcs_mekf_state_t *s, const adcs_mekf_in_t *in,
                             adcs_real_t *nis)
{
    adcs_cov_t r[MEKF_N];
    adcs_real_t h[MEKF_N];
    adcs_real_t nu[MEKF_N];
    adcs_real_t dx[MEKF_N];
    mekf_r(p, r);
    adcs_cov_t rmin = r[0];
    for (int i = 1; i < MEKF_N; ++i) { rmin = adcs_min(rmin, r[i]); }
    const adcs_real_t hw = (p->use_gyro != 0) ? adcs_r(-1.0) : adcs_r(1.0);
    const adcs_vec3_t dth = adcs_mekf_residual(s->q_BN, in->q_BN_meas);
    for (int i = 0; i < 3; ++i) {
        h[i] = adcs_r(1.0);
        h[i + 3] = hw;
        nu[i] = dth.v[i];
        nu[i + 3] = adcs_sub(in->w_BN_B_meas.v[i], s->w_BN_B.v[i]); /* w_pred: w (model) or g - b (gyro) */
    }
    /* S = H P H^T + R into work_c, S^-1 into work_a */
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) { s->work_c.m[i][j] = adcs_mul(adcs_mul(h[i], h[j]), s->P.m[i][j]); }
        s->work_c.m[i][i] = adcs_add(s->work_c.m[i][i], r[i]);
    }
    const adcs_cov_t min_pivot = adcs_mul(rmin, adcs_r(MEKF_PIVOT_FRACTION));
    if (m6_spd_inverse(&s->work_c, min_pivot, &s->work_a) != ADCS_OK) {
        return MEKF_NUMERIC;
    }
    adcs_real_t acc = adcs_r(0.0);
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) { acc = adcs_mac(adcs_mul(nu[i], s->work_a.m[i][j]), nu[j], acc); }
    }
    acc = adcs_icov_form(acc); /* S is covariance class: its inverse carries the inverse scale */
    *nis = acc;
    if (!adcs_isfinite(acc) || (acc > p->gate_nis)) {
        return MEKF_GATED;
    }
    /* K = P H^T S^-1 into work_b (cov x inverse cov: unit class) */
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) {
            adcs_real_t k = adcs_r(0.0);
            for (int m = 0; m < MEKF_N; ++m) { k = adcs_mac(adcs_mul(s->P.m[i][m], h[m]), s->work_a.m[m][j], k); }
            s->work_b.m[i][j] = k;
        }
    }
    for (int i = 0; i < MEKF_N; ++i) {
        adcs_real_t d = adcs_r(0.0);
        for (int j = 0; j < MEKF_N; ++j) { d = adcs_mac(s->work_b.m[i][j], nu[j], d); }
        dx[i] = d;
    }
    /* Joseph form: A = I - K H (work_a), C = A P (work_c), P = C A^T + K R K^T */
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) {
            const adcs_real_t id = (i == j) ? adcs_r(1.0) : adcs_r(0.0);
            s->work_a.m[i][j] = adcs_sub(id, adcs_mul(s->work_b.m[i][j], h[j]));
        }
    }
    m6_mul(&s->work_a, &s->P, &s->work_c);
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) {
            adcs_cov_t e = adcs_cov_r(0.0);
            for (int m = 0; m < MEKF_N; ++m) {
                e = adcs_mac(s->work_c.m[i][m], s->work_a.m[j][m], e);
                e = adcs_mac(adcs_mul(s->work_b.m[i][m], r[m]), s->work_b.m[j][m], e);
            }
            s->P.m[i][j] = e;
        }
    }
    m6_symmetrize(&s->P);
    /* reset: the correction moves into the reference quaternion and the rate (bias); dx back to zero */
    adcs_vec3_t dtheta;
    adcs_vec3_t d2;
    for (int i = 0; i < 3; ++i) {
        dtheta.v[i] = dx[i];
        d2.v[i] = dx[i + 3];
    }
    s->q_BN = adcs_mekf_apply(s->q_BN, dtheta);
    if (p->use_gyro != 0) {
        s->bias = adcs_v3_add(s->bias, d2);
        s->w_BN_B = adcs_v3_sub(s->w_BN_B, d2); /* g - (b + db) */
    } else {
        s->w_BN_B = adcs_v3_add(s->w_BN_B, d2);
    }
    return MEKF_FUSED;
}

static int mekf_state_valid(const adcs_mekf_state_t *s)
{
    int ok = adcs_quat_isfinite(s->q_BN) & adcs_v3_isfinite(s->w_BN_B) & adcs_v3_isfinite(s->bias);
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) { ok = ok & adcs_isfinite(s->P.m[i][j]); }
        if (s->P.m[i][i] < adcs_cov_r(0.0)) {
            ok = 0;
        }
    }
    return ok;
}

static void mekf_fill_out(const adcs_mekf_state_t *s, adcs_mekf_out_t *out)
{
    out->q_BN = s->q_BN;
    out->w_BN_B = s->w_BN_B;
    out->bias = s->bias;
    for (int i = 0; i < MEKF_N; ++i) { out->P_diag[i] = s->P.m[i][i]; }
}

adcs_status_t adcs_mekf_step(const adcs_mekf_params_t *p, adcs_mekf_state_t *s, const adcs_mekf_in_t *in,
                             adcs_mekf_out_t *out)
{
    if ((p == NULL) || (s == NULL) || (in == NULL) || (out == NULL)) {
        return ADCS_E_NULL;
    }
    out->nis = adcs_r(0.0);
    out->updated = 0;
    out->rejected = 0;
    out->reinitialized = 0;
    out->diverged = 0;
    if (s->initialized == 0) {
        if (in->meas_new != 0) {
            mekf_init_from(p, s, in);
            out->reinitialized = s->initialized;
        }
        mekf_fill_out(s, out);
        return ADCS_OK;
    }
    int bad = 0;
    if (mekf_propagate(p, s, in) != ADCS_OK) {
        bad = 1;
    } else if (in->meas_new != 0) {
        const mekf_fuse_t r = mekf_fuse(p, s, in, &out->nis);
        if (r == MEKF_FUSED) {
            s->consecutive_rejects = 0;
            adcs_count_inc(&s->update_count);
            out->updated = 1;
        } else if (r == MEKF_GATED) {
            out->rejected = 1;
            adcs_count_inc(&s->reject_count);
            adcs_count_inc(&s->consecutive_rejects);
            if (s->consecutive_rejects >= p->max_consecutive_rejects) {
                mekf_init_from(p, s, in); /* a wrong estimate must not lock out good data */
                adcs_count_inc(&s->reinit_count);
                out->reinitialized = 1;
            }
        } else {
            mekf_init_from(p, s, in); /* numeric guard: the sample is valid, restart on it */
            adcs_count_inc(&s->reinit_count);
            out->reinitialized = 1;
            out->diverged = 1;
        }
    } else {
        /* propagation only (between samples, outages) */
    }
    if ((bad != 0) || (mekf_state_valid(s) == 0)) {
        out->diverged = 1;
        adcs_mekf_reset(s);
        adcs_count_inc(&s->reinit_count);
    }
    mekf_fill_out(s, out);
    return (out->diverged != 0) ? ADCS_E_NUMERIC : ADCS_OK;
}
