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
 * floor are covariance class (adcs_cov_t); F, Phi, I - K H, K = P H^T S^-1, nu, dx and the states are unit /
 * rate class; the Cholesky factor of S carries 2^12 and its inverted diagonal 2^-12, so L^-1 nu carries 2^-12
 * and the NIS |L^-1 nu|^2 goes through adcs_icov_form.
 * Work and stack (docs/mekf.md): the step's vectors and matrices live in the state (work_a, work_b, Q_d and R
 * cached at (re-)initialisation); the products use the structure of F, H and R and form symmetric results
 * once per pair.
 */
#include "adcs/adcs_mekf.h"

#include <stddef.h>

#include "adcs/adcs_check.h"
#include "adcs/adcs_range_probe.h"
#include "adcs/adcs_stage.h"

#define MEKF_N ADCS_MEKF_N
/* Cholesky pivots of S must exceed this fraction of min(R) (S >= R in exact arithmetic). */
#define MEKF_PIVOT_FRACTION 1.0e-2
#define MEKF_MIN_NORM 0.5


adcs_cov_t adcs_mekf_noise_sq(double sigma)
{
    /* the square in double, then one rounding to the class: what the table image stores for this sigma */
    return adcs_cov_r(sigma * sigma);
}

void adcs_mekf_params_default(adcs_mekf_params_t *p, double dt_s)
{
    if (p != NULL) {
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
}

adcs_status_t adcs_mekf_params_validate(const adcs_mekf_params_t *p)
{
    adcs_status_t st = ADCS_E_NULL;
    if (p != NULL) {
        int32_t bad = 0;
        adcs_req_range(&bad, p->dt_s, 1.0e-6, 10.0);
        adcs_req_range(&bad, p->gate_nis, 1.0e-3, 1.0e12);
        for (int i = 0; i < 3; ++i) {
            adcs_req_cov_range(&bad, p->R_att[i], 1.0e-30, 1.0);
            adcs_req_cov_range(&bad, p->R_rate[i], 1.0e-30, 1.0);
            adcs_req_pos(&bad, p->R_att[i]);
            adcs_req_pos(&bad, p->R_rate[i]);
            for (int j = 0; j < 3; ++j) {
                adcs_req_range(&bad, p->J_B[i][j], -1.0e6, 1.0e6);
                adcs_req_range(&bad, p->J_inv[i][j], -1.0e9, 1.0e9);
            }
        }
        /* squares of the former 1-sigma ranges [0, 1] and [1e-12, 1]; the bias variance must be > 0 */
        adcs_req_cov_range(&bad, p->sigma_torque_sq, 0.0, 1.0);
        adcs_req_cov_range(&bad, p->gyro_arw_sq, 0.0, 1.0);
        adcs_req_cov_range(&bad, p->gyro_rrw_sq, 0.0, 1.0);
        adcs_req_cov_range(&bad, p->gyro_bias0_var, 1.0e-24, 1.0);
        adcs_req_pos(&bad, p->gyro_bias0_var);
        adcs_req_int(&bad, p->use_gyro, 0, 1);
        adcs_req_int(&bad, p->max_consecutive_rejects, 1, 100000);
        st = (bad == 0) ? ADCS_OK : ADCS_E_PARAM;
    }
    return st;
}

/* ---- small private helpers -------------------------------------------------------------------------------
 * The step works on arrays and pointers only: in the f64 and fix builds a 3-vector or quaternion passed or
 * returned by value goes through memory (24 / 32 B per argument on x86-64), which is what made the frames of
 * the former step large. The quaternion product, normalisation and exact step are adcs_quat's pointer
 * forms (adcs_quat_mul_to, adcs_quat_normalize, adcs_quat_propagate_to). */

static void m6_zero(adcs_mat6_t *a)
{
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) { a->m[i][j] = adcs_cov_r(0.0); }
    }
}

/* Index of (i, j), i <= j, in a packed upper triangle (row by row). */
static int ut_index(int i, int j)
{
    return ((MEKF_N * i) - ((i * (i - 1)) / 2)) + (j - i);
}

/* Lower triangle from the upper one: symmetric results are computed once per pair. */
static void m6_mirror_upper(adcs_mat6_t *a)
{
    for (int i = 1; i < MEKF_N; ++i) {
        for (int j = 0; j < (MEKF_N - 1); ++j) {
            if (j < i) {
                a->m[i][j] = a->m[j][i];
            }
        }
    }
}

/* [a x] (the cross-product matrix of [001 2.22], adcs_m3_skew) into the 3x3 block of f at (r, c) */
static void put_skew(const adcs_real_t a[3], int r, int c, adcs_mat6_t *f)
{
    f->m[r][c] = adcs_r(0.0);
    f->m[r][c + 1] = adcs_neg(a[2]);
    f->m[r][c + 2] = a[1];
    f->m[r + 1][c] = a[2];
    f->m[r + 1][c + 1] = adcs_r(0.0);
    f->m[r + 1][c + 2] = adcs_neg(a[0]);
    f->m[r + 2][c] = adcs_neg(a[1]);
    f->m[r + 2][c + 1] = a[0];
    f->m[r + 2][c + 2] = adcs_r(0.0);
}

/* dtheta = 2 sign(dq4) dq_v, dq = q_est^-1 (x) q_meas */
static void residual(const adcs_quat_t *q_est, const adcs_quat_t *q_meas, adcs_real_t d[3])
{
    adcs_quat_t dq;
    adcs_quat_error_to(q_est, q_meas, &dq);
    const adcs_real_t two = (dq.q[3] < adcs_r(0.0)) ? adcs_r(-2.0) : adcs_r(2.0);
    for (int i = 0; i < 3; ++i) { d[i] = adcs_mul(two, dq.q[i]); }
}

/* q <- q (x) dq(dtheta), dq = [dtheta/2, 1] normalised */
static void apply_dtheta(adcs_quat_t *q, const adcs_real_t dtheta[3])
{
    adcs_quat_t dq;
    for (int i = 0; i < 3; ++i) { dq.q[i] = adcs_mul(adcs_r(0.5), dtheta[i]); }
    dq.q[3] = adcs_r(1.0);
    (void)adcs_quat_normalize(&dq, adcs_r(MEKF_MIN_NORM)); /* norm >= 1 */
    /* cppcheck-suppress misra-c2012-9.3 ; struct copy, no partial initialiser, docs/deviations.md */
    const adcs_quat_t q0 = *q;
    adcs_quat_mul_to(q0.q, dq.q, q->q);
    (void)adcs_quat_normalize(q, adcs_r(MEKF_MIN_NORM));
}

/* ---- model -------------------------------------------------------------------------------------------- */

/* w' = J^-1 (u - w x (J w + h)) [rad/s^2] */
static void wdot(const adcs_mekf_params_t *p, const adcs_real_t w[3], const adcs_real_t h[3],
                 const adcs_real_t u[3], adcs_real_t out[3])
{
    adcs_real_t hw[3];
    adcs_m3a_mul_to(p->J_B, w, hw);
    for (int i = 0; i < 3; ++i) { hw[i] = adcs_add(hw[i], h[i]); }
    adcs_real_t rhs[3];
    rhs[0] = adcs_sub(u[0], adcs_sub(adcs_mul(w[1], hw[2]), adcs_mul(w[2], hw[1])));
    rhs[1] = adcs_sub(u[1], adcs_sub(adcs_mul(w[2], hw[0]), adcs_mul(w[0], hw[2])));
    rhs[2] = adcs_sub(u[2], adcs_sub(adcs_mul(w[0], hw[1]), adcs_mul(w[1], hw[0])));
    adcs_m3a_mul_to(p->J_inv, rhs, out);
}

/* F (docs/mekf.md). Structure used by the propagation: F21 = 0, F12 = +-I. */
/* The model form's d(w')/d(w) = J^-1 G, G = [(J w + h) x] - [w x] J = [(J w + h) x] + F11 J: [(J w + h) x] is
 * written into the F22 block, G into the F21 block, then J^-1 G into the F22 block ([w x]_ii = 0: that term is
 * left out of F11 J). */
static void jacobian_model(const adcs_mekf_params_t *p, const adcs_real_t w[3], const adcs_real_t h[3], adcs_mat6_t *f)
{
    adcs_real_t hw[3];
    adcs_m3a_mul_to(p->J_B, w, hw);
    for (int i = 0; i < 3; ++i) { hw[i] = adcs_add(hw[i], h[i]); }
    put_skew(hw, 3, 3, f);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            adcs_real_t acc = f->m[i + 3][j + 3];
            for (int m = 0; m < 3; ++m) {
                if (m != i) {
                    acc = adcs_add(acc, adcs_mul(f->m[i][m], p->J_B[m][j]));
                }
            }
            f->m[i + 3][j] = acc;
        }
    }
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            adcs_real_t acc = adcs_mul(p->J_inv[i][0], f->m[3][j]);
            for (int m = 1; m < 3; ++m) { acc = adcs_mac(p->J_inv[i][m], f->m[m + 3][j], acc); }
            f->m[i + 3][j + 3] = acc;
        }
    }
}

static void jacobian(const adcs_mekf_params_t *p, const adcs_real_t w[3], const adcs_real_t h[3], adcs_mat6_t *f)
{
    const adcs_real_t mw[3] = {adcs_neg(w[0]), adcs_neg(w[1]), adcs_neg(w[2])};
    put_skew(mw, 0, 0, f); /* -[w x] = [(-w) x] */
    const adcs_real_t f12 = (p->use_gyro != 0) ? adcs_r(-1.0) : adcs_r(1.0); /* d(dtheta')/d(dw or db) */
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) { f->m[i][j + 3] = (i == j) ? f12 : adcs_r(0.0); }
    }
    if (p->use_gyro == 0) {
        jacobian_model(p, w, h, f);
    } else {
        for (int i = 3; i < MEKF_N; ++i) {
            for (int j = 3; j < MEKF_N; ++j) { f->m[i][j] = adcs_r(0.0); }
        }
    }
    for (int i = 3; i < MEKF_N; ++i) {
        for (int j = 0; j < 3; ++j) { f->m[i][j] = adcs_r(0.0); }
    }
}

/* Q_d (docs/mekf.md) into its packed upper triangle; (re-)initialisation only. */
static void mekf_qd(const adcs_mekf_params_t *p, adcs_cov_t q[ADCS_MEKF_NQ])
{
    const adcs_real_t t = p->dt_s;
    const adcs_real_t t2 = adcs_mul(t, t);
    const adcs_real_t t3 = adcs_mul(t2, t);
    for (int k = 0; k < ADCS_MEKF_NQ; ++k) { q[k] = adcs_cov_r(0.0); }
    if (p->use_gyro != 0) {
        /* Farrenkopf: attitude sv^2 T + su^2 T^3/3, cross -su^2 T^2/2, bias su^2 T */
        const adcs_cov_t sv2 = p->gyro_arw_sq;
        const adcs_cov_t su2 = p->gyro_rrw_sq;
        for (int i = 0; i < 3; ++i) {
            q[ut_index(i, i)] = adcs_add(adcs_mul(sv2, t), adcs_div(adcs_mul(su2, t3), adcs_r(3.0)));
            q[ut_index(i, i + 3)] = adcs_neg(adcs_div(adcs_mul(su2, t2), adcs_r(2.0)));
            q[ut_index(i + 3, i + 3)] = adcs_mul(su2, t);
        }
        return; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    /* white disturbance torque: M = s^2 J^-1 J^-T; [M T^3/3, M T^2/2; M T^2/2, M T] */
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            adcs_real_t m = adcs_r(0.0);
            for (int k = 0; k < 3; ++k) { m = adcs_mac(p->J_inv[i][k], p->J_inv[j][k], m); }
            m = adcs_mul(m, p->sigma_torque_sq); /* unit x cov: from here covariance class */
            q[ut_index(i, j + 3)] = adcs_div(adcs_mul(m, t2), adcs_r(2.0));
            if (j >= i) {
                q[ut_index(i, j)] = adcs_div(adcs_mul(m, t3), adcs_r(3.0));
                q[ut_index(i + 3, j + 3)] = adcs_mul(m, t);
            }
        }
    }
}

/* Measurement noise of element i: attitude, rate (+ the gyro sample's white noise in the gyro form). */
static adcs_cov_t r_el(const adcs_mekf_params_t *p, int i)
{
    adcs_cov_t r;
    if (i < 3) {
        r = p->R_att[i];
    } else {
        const adcs_cov_t rg = (p->use_gyro != 0) ? adcs_div(p->gyro_arw_sq, p->dt_s) : adcs_cov_r(0.0);
        r = adcs_add(p->R_rate[i - 3], rg);
    }
    return r;
}

/* +-x for the sign s (+-1) of an element of H: an exact negation, no product */
static adcs_real_t hsign(adcs_real_t s, adcs_real_t x)
{
    return (s < adcs_r(0.0)) ? adcs_neg(x) : x;
}

/* ---- public helpers ----------------------------------------------------------------------------------- */

void adcs_mekf_reset(adcs_mekf_state_t *s)
{
    if (s != NULL) {
        for (int i = 0; i < 3; ++i) {
            s->q_BN.q[i] = adcs_r(0.0);
            s->w_BN_B.v[i] = adcs_r(0.0);
            s->bias.v[i] = adcs_r(0.0);
            s->h_prev_B.v[i] = adcs_r(0.0);
            s->w_gyro_prev.v[i] = adcs_r(0.0);
        }
        s->q_BN.q[3] = adcs_r(1.0);
        m6_zero(&s->P);
        s->initialized = 0;
        s->consecutive_rejects = 0;
    }
}

void adcs_mekf_init(adcs_mekf_state_t *s)
{
    if (s != NULL) {
        adcs_mekf_reset(s);
        for (int k = 0; k < ADCS_MEKF_NQ; ++k) { s->q_d[k] = adcs_cov_r(0.0); }
        for (int i = 0; i < MEKF_N; ++i) { s->r_diag[i] = adcs_cov_r(0.0); }
        s->min_pivot = adcs_cov_r(0.0);
        m6_zero(&s->work_a);
        m6_zero(&s->work_b);
        s->reject_count = 0;
        s->reinit_count = 0;
        s->update_count = 0;
    }
}

adcs_vec3_t adcs_mekf_wdot(const adcs_mekf_params_t *p, adcs_vec3_t w_B, adcs_vec3_t h_B, adcs_vec3_t u_B)
{
    adcs_vec3_t r = {{adcs_r(0.0), adcs_r(0.0), adcs_r(0.0)}};
    wdot(p, w_B.v, h_B.v, u_B.v, r.v);
    return r;
}

void adcs_mekf_jacobian(const adcs_mekf_params_t *p, adcs_vec3_t w_B, adcs_vec3_t h_B, adcs_mat6_t *f)
{
    jacobian(p, w_B.v, h_B.v, f);
}

adcs_vec3_t adcs_mekf_residual(adcs_quat_t q_est, adcs_quat_t q_meas)
{
    adcs_vec3_t d = {{adcs_r(0.0), adcs_r(0.0), adcs_r(0.0)}};
    residual(&q_est, &q_meas, d.v);
    return d;
}

adcs_quat_t adcs_mekf_apply(adcs_quat_t q, adcs_vec3_t dtheta)
{
    adcs_quat_t r = q;
    apply_dtheta(&r, dtheta.v);
    return r;
}

/* ---- filter ------------------------------------------------------------------------------------------- */

ADCS_STAGE static void mekf_init_from(const adcs_mekf_params_t *p, adcs_mekf_state_t *s, const adcs_mekf_in_t *in)
{
    s->consecutive_rejects = 0;
    s->q_BN = in->q_BN_meas;
    if (adcs_quat_normalize(&s->q_BN, adcs_r(MEKF_MIN_NORM)) != ADCS_OK) {
        adcs_mekf_reset(s);
        return; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    s->h_prev_B = in->h_B;
    m6_zero(&s->P);
    for (int i = 0; i < MEKF_N; ++i) {
        s->r_diag[i] = r_el(p, i); /* R and the pivot floor depend on the table only, like Q_d */
        s->P.m[i][i] = s->r_diag[i];
    }
    adcs_cov_t rmin = s->r_diag[0];
    for (int i = 1; i < MEKF_N; ++i) { rmin = adcs_min(rmin, s->r_diag[i]); }
    s->min_pivot = adcs_mul(rmin, adcs_r(MEKF_PIVOT_FRACTION)); /* S >= R in exact arithmetic */
    if (p->use_gyro != 0) {
        s->w_gyro_prev = (in->gyro_valid != 0) ? in->w_gyro : in->w_BN_B_meas;
        s->w_BN_B = s->w_gyro_prev;
        for (int i = 0; i < 3; ++i) {
            s->bias.v[i] = adcs_r(0.0);
            s->P.m[i + 3][i + 3] = p->gyro_bias0_var;
        }
    } else {
        s->w_BN_B = in->w_BN_B_meas;
    }
    mekf_qd(p, s->q_d); /* Q_d depends on the table only: once per (re-)initialisation, not every step */
    s->initialized = 1;
}

/* Phi = I + F T + F^2 T^2/2 with the structure of F (F21 = 0, F12 diagonal, A = F11, D = F22):
 * Phi11 = I + A T + A^2 T^2/2, Phi12 = F12 T + (A F12 + F12 D) T^2/2, Phi21 = 0, Phi22 = I + D T + D^2 T^2/2 */
ADCS_STAGE static void mekf_phi(const adcs_mat6_t *f, adcs_real_t t, adcs_mat6_t *phi)
{
    const adcs_real_t t2h = adcs_mul(adcs_mul(t, t), adcs_r(0.5));
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            const adcs_real_t id = (i == j) ? adcs_r(1.0) : adcs_r(0.0);
            adcs_real_t a2 = adcs_mul(f->m[i][0], f->m[0][j]);
            adcs_real_t d2 = adcs_mul(f->m[i + 3][3], f->m[3][j + 3]);
            for (int m = 1; m < 3; ++m) {
                a2 = adcs_mac(f->m[i][m], f->m[m][j], a2);
                d2 = adcs_mac(f->m[i + 3][m + 3], f->m[m + 3][j + 3], d2);
            }
            const adcs_real_t b2 = adcs_mac(f->m[i][i + 3], f->m[i + 3][j + 3], adcs_mul(f->m[i][j], f->m[j][j + 3]));
            phi->m[i][j] = adcs_add(adcs_add(id, adcs_mul(f->m[i][j], t)), adcs_mul(a2, t2h));
            phi->m[i][j + 3] = adcs_add(adcs_mul(f->m[i][j + 3], t), adcs_mul(b2, t2h));
            phi->m[i + 3][j] = adcs_r(0.0);
            phi->m[i + 3][j + 3] = adcs_add(adcs_add(id, adcs_mul(f->m[i + 3][j + 3], t)), adcs_mul(d2, t2h));
        }
    }
}

/* P <- Phi P Phi^T + Q_d with Phi21 = 0: C = Phi P into c, then the upper triangle of C Phi^T + Q_d.
 * Row-major loops with constant bounds: one row of Phi (or C) is reused across the inner loops. */
ADCS_STAGE static void mekf_cov_propagate(const adcs_mat6_t *phi, const adcs_cov_t q_d[ADCS_MEKF_NQ], adcs_mat6_t *c,
                               adcs_mat6_t *pm)
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < MEKF_N; ++j) {
            adcs_cov_t acc = adcs_mul(phi->m[i][0], pm->m[0][j]);
            for (int m = 1; m < MEKF_N; ++m) { acc = adcs_mac(phi->m[i][m], pm->m[m][j], acc); }
            c->m[i][j] = acc;
        }
    }
    for (int i = 3; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) {
            adcs_cov_t acc = adcs_mul(phi->m[i][3], pm->m[3][j]);
            for (int m = 4; m < MEKF_N; ++m) { acc = adcs_mac(phi->m[i][m], pm->m[m][j], acc); }
            c->m[i][j] = acc;
        }
    }
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < 3; ++j) {
            if (j >= i) {
                adcs_cov_t acc = adcs_mul(c->m[i][0], phi->m[j][0]);
                for (int m = 1; m < MEKF_N; ++m) { acc = adcs_mac(c->m[i][m], phi->m[j][m], acc); }
                pm->m[i][j] = adcs_add(acc, q_d[ut_index(i, j)]);
            }
        }
        for (int j = 3; j < MEKF_N; ++j) {
            if (j >= i) {
                adcs_cov_t acc = adcs_mul(c->m[i][3], phi->m[j][3]);
                for (int m = 4; m < MEKF_N; ++m) { acc = adcs_mac(c->m[i][m], phi->m[j][m], acc); }
                pm->m[i][j] = adcs_add(acc, q_d[ut_index(i, j)]);
            }
        }
    }
    m6_mirror_upper(pm);
}

/* Propagation over one step. Cannot fail: a non-finite rate or covariance is caught by mekf_state_valid (the
 * quaternion comes out of adcs_quat_normalize finite, the identity for a non-finite input). */
ADCS_STAGE static void mekf_propagate(const adcs_mekf_params_t *p, adcs_mekf_state_t *s, const adcs_mekf_in_t *in)
{
    const adcs_real_t t = p->dt_s;
    /* The step's vectors live in rows of work_b (free until Phi is formed): nothing of this on the stack. */
    adcs_real_t *wm = s->work_b.m[0]; /* [rad/s] mean rate over the step */
    adcs_real_t *hm = s->work_b.m[1]; /* [N m s] mean wheel momentum over the step (model form) */
    if (p->use_gyro != 0) {
        const adcs_vec3_t *g = (in->gyro_valid != 0) ? &in->w_gyro : &s->w_gyro_prev;
        for (int i = 0; i < 3; ++i) {
            const adcs_real_t gi = g->v[i];
            wm[i] = adcs_sub(adcs_mul(adcs_add(s->w_gyro_prev.v[i], gi), adcs_r(0.5)), s->bias.v[i]);
            s->w_gyro_prev.v[i] = gi;
            s->w_BN_B.v[i] = adcs_sub(gi, s->bias.v[i]);
            hm[i] = adcs_r(0.0); /* unused by the gyro-form Jacobian */
        }
    } else {
        /* RK4 of Euler's equation with u and h_m held */
        adcs_real_t *w0 = s->w_BN_B.v;
        adcs_real_t *k1 = s->work_b.m[2];
        adcs_real_t *k23 = s->work_b.m[3];
        adcs_real_t *k = s->work_b.m[4];
        adcs_real_t *arg = s->work_b.m[5];
        const adcs_real_t th = adcs_mul(t, adcs_r(0.5));
        for (int i = 0; i < 3; ++i) { hm[i] = adcs_mul(adcs_add(s->h_prev_B.v[i], in->h_B.v[i]), adcs_r(0.5)); }
        wdot(p, w0, hm, in->u_B.v, k1);
        for (int i = 0; i < 3; ++i) { arg[i] = adcs_add(w0[i], adcs_mul(k1[i], th)); }
        wdot(p, arg, hm, in->u_B.v, k23); /* k2 */
        for (int i = 0; i < 3; ++i) { arg[i] = adcs_add(w0[i], adcs_mul(k23[i], th)); }
        wdot(p, arg, hm, in->u_B.v, k); /* k3 */
        for (int i = 0; i < 3; ++i) {
            arg[i] = adcs_add(w0[i], adcs_mul(k[i], t));
            k23[i] = adcs_add(k23[i], k[i]);
        }
        wdot(p, arg, hm, in->u_B.v, k); /* k4 */
        const adcs_real_t t6 = adcs_div(t, adcs_r(6.0));
        for (int i = 0; i < 3; ++i) {
            const adcs_real_t sum = adcs_add(adcs_add(k1[i], k[i]), adcs_mul(k23[i], adcs_r(2.0)));
            const adcs_real_t w1 = adcs_add(w0[i], adcs_mul(sum, t6));
            wm[i] = adcs_mul(adcs_add(w0[i], w1), adcs_r(0.5));
            w0[i] = w1;
        }
    }
    s->h_prev_B = in->h_B;
    adcs_quat_propagate_to(&s->q_BN, wm, t); /* exact step, normalised */
    /* F into work_a, Phi into work_b, Phi P into work_a */
    jacobian(p, wm, hm, &s->work_a);
    mekf_phi(&s->work_a, t, &s->work_b);
    ADCS_RANGE_PROBE_NOTE("mekf.Phi", &s->work_b.m[0][0], 36);
    mekf_cov_propagate(&s->work_b, s->q_d, &s->work_a, &s->P);
}

typedef enum { MEKF_FUSED = 0, MEKF_GATED = 1, MEKF_NUMERIC = 2 } mekf_fuse_t;

/* Cholesky factor of S = H P H^T + R into the lower triangle of l, its diagonal stored inverted (only 1/l_jj
 * is used: divisions become products). H = diag(I, h I): S is P with the off-diagonal blocks times h.
 * Covariance class: l carries 2^12, 1/l_jj 2^-12 (fix). */
static adcs_status_t mekf_chol_s(const adcs_mekf_state_t *s, adcs_real_t h, adcs_mat6_t *l)
{
    const adcs_mat6_t *pm = &s->P;
    const adcs_cov_t *r = s->r_diag;
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < i; ++j) { l->m[i][j] = ((i < 3) == (j < 3)) ? pm->m[i][j] : hsign(h, pm->m[i][j]); }
        l->m[i][i] = adcs_add(pm->m[i][i], r[i]);
    }
    for (int j = 0; j < MEKF_N; ++j) {
        adcs_cov_t d = l->m[j][j];
        for (int k = 0; k < j; ++k) { d = adcs_sub(d, adcs_mul(l->m[j][k], l->m[j][k])); }
        if (!(d > s->min_pivot) || (adcs_isfinite(d) == 0)) {
            return ADCS_E_NUMERIC; /* cppcheck-suppress misra-c2012-15.5 ; early return */
        }
        const adcs_real_t inv = adcs_rsqrt(d);
        l->m[j][j] = inv;
        for (int i = j + 1; i < MEKF_N; ++i) {
            adcs_cov_t e = l->m[i][j];
            for (int k = 0; k < j; ++k) { e = adcs_sub(e, adcs_mul(l->m[i][k], l->m[j][k])); }
            l->m[i][j] = adcs_mul(e, inv);
        }
    }
    return ADCS_OK;
}

/* Forward substitution x <- L^-1 x with the factor of mekf_chol_s (in place). */
static void chol_fwd(const adcs_mat6_t *l, adcs_real_t x[MEKF_N])
{
    for (int i = 0; i < MEKF_N; ++i) {
        adcs_real_t e = x[i];
        for (int k = 0; k < i; ++k) { e = adcs_sub(e, adcs_mul(l->m[i][k], x[k])); }
        x[i] = adcs_mul(e, l->m[i][i]);
    }
}

/* Back substitution x <- L^-T x (in place). */
static void chol_bwd(const adcs_mat6_t *l, adcs_real_t x[MEKF_N])
{
    for (int i = MEKF_N - 1; i >= 0; --i) {
        adcs_real_t e = x[i];
        for (int k = i + 1; k < MEKF_N; ++k) { e = adcs_sub(e, adcs_mul(l->m[k][i], x[k])); }
        x[i] = adcs_mul(e, l->m[i][i]);
    }
}

/* Joseph form P = A P A^T + K R K^T, A = I - K H (into a), in place in P, in passes that each keep one
 * 6-vector: C = P A^T row by row (row i of C needs row i of P only), the upper triangle of A C column by
 * column (column j needs column j of C only; only the rows up to the diagonal are written), then + K R K^T
 * (R diagonal: K R is a column scaling) and mirrored. */
/* Step 1 of mekf_joseph: A = I - K H (H = [I 0; 0 h I]). */
static void mekf_i_minus_kh(const adcs_mat6_t *k, adcs_real_t h, adcs_mat6_t *a)
{
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = 0; j < MEKF_N; ++j) {
            const adcs_real_t id = (i == j) ? adcs_r(1.0) : adcs_r(0.0);
            a->m[i][j] = (j < 3) ? adcs_sub(id, k->m[i][j]) : adcs_sub(id, hsign(h, k->m[i][j]));
        }
    }
}

/* Step 2: P <- P A^T, row by row (each row of P is read before it is overwritten). */
static void mekf_p_at(const adcs_mat6_t *a, adcs_mat6_t *pm)
{
    adcs_cov_t v[MEKF_N];
    for (int i = 0; i < MEKF_N; ++i) {
        for (int m = 0; m < MEKF_N; ++m) { v[m] = pm->m[i][m]; }
        for (int j = 0; j < MEKF_N; ++j) {
            adcs_cov_t acc = adcs_mul(v[0], a->m[j][0]);
            for (int m = 1; m < MEKF_N; ++m) { acc = adcs_mac(v[m], a->m[j][m], acc); }
            pm->m[i][j] = acc;
        }
    }
}

/* Step 3: P <- A P, upper triangle, column by column. */
static void mekf_a_p(const adcs_mat6_t *a, adcs_mat6_t *pm)
{
    adcs_cov_t v[MEKF_N];
    for (int j = 0; j < MEKF_N; ++j) {
        for (int m = 0; m < MEKF_N; ++m) { v[m] = pm->m[m][j]; }
        for (int i = 0; i < MEKF_N; ++i) {
            if (i <= j) {
                adcs_cov_t acc = adcs_mul(a->m[i][0], v[0]);
                for (int m = 1; m < MEKF_N; ++m) { acc = adcs_mac(a->m[i][m], v[m], acc); }
                pm->m[i][j] = acc;
            }
        }
    }
}

/* Step 4: P <- P + K R K^T, upper triangle. */
static void mekf_add_krk(const adcs_cov_t r[MEKF_N], const adcs_mat6_t *k, adcs_mat6_t *pm)
{
    adcs_cov_t v[MEKF_N];
    for (int i = 0; i < MEKF_N; ++i) {
        for (int m = 0; m < MEKF_N; ++m) { v[m] = adcs_mul(k->m[i][m], r[m]); }
        for (int j = 0; j < MEKF_N; ++j) {
            if (j >= i) {
                adcs_cov_t acc = pm->m[i][j];
                for (int m = 0; m < MEKF_N; ++m) { acc = adcs_mac(v[m], k->m[j][m], acc); }
                pm->m[i][j] = acc;
            }
        }
    }
}

ADCS_STAGE static void mekf_joseph(const adcs_cov_t r[MEKF_N], const adcs_mat6_t *k, adcs_real_t h, adcs_mat6_t *a,
                        adcs_mat6_t *pm)
{
    mekf_i_minus_kh(k, h, a);
    mekf_p_at(a, pm);
    mekf_a_p(a, pm);
    mekf_add_krk(r, k, pm);
    m6_mirror_upper(pm);
}

static mekf_fuse_t mekf_fuse(const adcs_mekf_params_t *p, adcs_mekf_state_t *s, const adcs_mekf_in_t *in,
                             adcs_real_t *nis)
{
    const adcs_real_t h = (p->use_gyro != 0) ? adcs_r(-1.0) : adcs_r(1.0); /* H = diag(I, h I) */
    adcs_real_t nu[MEKF_N];
    residual(&s->q_BN, &in->q_BN_meas, nu);
    for (int i = 0; i < 3; ++i) {
        nu[i + 3] = adcs_sub(in->w_BN_B_meas.v[i], s->w_BN_B.v[i]); /* w_pred: w (model) or g - b (gyro) */
    }
    adcs_mat6_t *l = &s->work_a;
    ADCS_RANGE_PROBE_NOTE("mekf.P_prior", &s->P.m[0][0], 36); /* S = H P- H^T + R */
    ADCS_RANGE_PROBE_NOTE("mekf.nu", nu, 6);
    if (mekf_chol_s(s, h, l) != ADCS_OK) {
        return MEKF_NUMERIC; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    /* NIS = |L^-1 nu|^2 (nu overwritten by L^-1 nu); S is covariance class: L^-1 nu carries 2^-12, its
     * square the inverse scale */
    ADCS_RANGE_PROBE_NOTE("mekf.L", &l->m[0][0], 36); /* lower triangle, 1/l_jj on the diagonal */
    chol_fwd(l, nu);
    ADCS_RANGE_PROBE_NOTE("mekf.L_inv_nu", nu, 6);
    adcs_real_t acc = adcs_mul(nu[0], nu[0]);
    for (int i = 1; i < MEKF_N; ++i) { acc = adcs_mac(nu[i], nu[i], acc); }
    acc = adcs_icov_form(acc);
    *nis = acc;
    if ((adcs_isfinite(acc) == 0) || (acc > p->gate_nis)) {
        return MEKF_GATED; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    /* dx = P H^T S^-1 nu = P H^T L^-T (L^-1 nu), moved at once into the reference quaternion and the rate
     * (bias); dx back to zero */
    chol_bwd(l, nu);
    ADCS_RANGE_PROBE_NOTE("mekf.S_inv_nu", nu, 6);
    adcs_real_t dtheta[3];
    for (int i = 0; i < MEKF_N; ++i) {
        adcs_real_t d = adcs_mul(s->P.m[i][0], nu[0]);
        for (int j = 1; j < MEKF_N; ++j) { d = adcs_mac((j < 3) ? s->P.m[i][j] : hsign(h, s->P.m[i][j]), nu[j], d); }
        if (i < 3) {
            dtheta[i] = d;
        } else if (p->use_gyro != 0) {
            s->bias.v[i - 3] = adcs_add(s->bias.v[i - 3], d);
            s->w_BN_B.v[i - 3] = adcs_sub(s->w_BN_B.v[i - 3], d); /* g - (b + db) */
        } else {
            s->w_BN_B.v[i - 3] = adcs_add(s->w_BN_B.v[i - 3], d);
        }
    }
    ADCS_RANGE_PROBE_NOTE("mekf.dtheta", dtheta, 3);
    apply_dtheta(&s->q_BN, dtheta);
    /* K = P H^T S^-1: row c of K is S^-1 (H P) e_c (S symmetric), two substitutions per row, into work_b
     * (cov x inverse cov: unit class) */
    adcs_mat6_t *k = &s->work_b;
    for (int c = 0; c < MEKF_N; ++c) {
        for (int i = 0; i < MEKF_N; ++i) { k->m[c][i] = (i < 3) ? s->P.m[i][c] : hsign(h, s->P.m[i][c]); }
        chol_fwd(l, k->m[c]);
        chol_bwd(l, k->m[c]);
    }
    ADCS_RANGE_PROBE_NOTE("mekf.K", &k->m[0][0], 36);
    mekf_joseph(s->r_diag, k, h, &s->work_a, &s->P); /* the factor is no longer needed: I - K H into work_a */
    return MEKF_FUSED;
}

/* 1 when the state is finite and the variances are >= 0. A sum is non-finite when one of its terms is (the
 * magnitudes here are far from overflowing it): one check per class instead of one per entry; P is symmetric,
 * its upper triangle is summed. */
ADCS_STAGE static int mekf_state_valid(const adcs_mekf_state_t *s)
{
    adcs_real_t x = s->q_BN.q[3];
    for (int i = 0; i < 3; ++i) { x = adcs_add(adcs_add(adcs_add(x, s->q_BN.q[i]), s->w_BN_B.v[i]), s->bias.v[i]); }
    adcs_cov_t c = adcs_cov_r(0.0);
    int ok = 1;
    for (int i = 0; i < MEKF_N; ++i) {
        for (int j = i; j < MEKF_N; ++j) { c = adcs_add(c, s->P.m[i][j]); }
        if (s->P.m[i][i] < adcs_cov_r(0.0)) {
            ok = 0;
        }
    }
    return ok & adcs_isfinite(x) & adcs_isfinite(c);
}

static void mekf_fill_out(const adcs_mekf_state_t *s, adcs_mekf_out_t *out)
{
    out->q_BN = s->q_BN;
    out->w_BN_B = s->w_BN_B;
    out->bias = s->bias;
    for (int i = 0; i < MEKF_N; ++i) { out->P_diag[i] = s->P.m[i][i]; }
}

/* A new sample on an initialised filter: gate and update; 1 when the filter must restart from the sample (too
 * many consecutive rejects, or the numeric guard). */
ADCS_STAGE static int32_t mekf_measure(const adcs_mekf_params_t *p, adcs_mekf_state_t *s, const adcs_mekf_in_t *in,
                            adcs_mekf_out_t *out)
{
    int32_t reinit = 0;
    const mekf_fuse_t r = mekf_fuse(p, s, in, &out->nis);
    out->gated = (r != MEKF_NUMERIC) ? (int32_t)1 : (int32_t)0; /* NUMERIC: S not positive definite */
    if (r == MEKF_FUSED) {
        s->consecutive_rejects = 0;
        adcs_count_inc(&s->update_count);
        out->updated = 1;
    } else if (r == MEKF_GATED) {
        out->rejected = 1;
        adcs_count_inc(&s->reject_count);
        adcs_count_inc(&s->consecutive_rejects);
        /* a wrong estimate must not lock out good data */
        reinit = (s->consecutive_rejects >= p->max_consecutive_rejects) ? (int32_t)1 : (int32_t)0;
    } else {
        reinit = 1; /* numeric guard: the sample is valid, restart on it */
        out->diverged = 1;
    }
    return reinit;
}

adcs_status_t adcs_mekf_step(const adcs_mekf_params_t *p, adcs_mekf_state_t *s, const adcs_mekf_in_t *in,
                             adcs_mekf_out_t *out)
{
    if ((p == NULL) || (s == NULL) || (in == NULL) || (out == NULL)) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    out->nis = adcs_r(0.0);
    out->gated = 0;
    out->updated = 0;
    out->rejected = 0;
    out->reinitialized = 0;
    out->diverged = 0;
    const int32_t was_initialized = s->initialized;
    int32_t reinit = 0; /* (re-)initialise from this sample (one call site: one inlined copy) */
    if (was_initialized == 0) {
        reinit = (in->meas_new != 0) ? (int32_t)1 : (int32_t)0;
    } else {
        mekf_propagate(p, s, in);
        if (in->meas_new != 0) {
            reinit = mekf_measure(p, s, in, out);
        } else {
            /* propagation only (between samples, outages) */
        }
    }
    if (reinit != 0) {
        mekf_init_from(p, s, in);
        if (was_initialized == 0) {
            out->reinitialized = s->initialized;
        } else {
            adcs_count_inc(&s->reinit_count);
            out->reinitialized = 1;
        }
    }
    int invalid = 0;
    if (was_initialized != 0) {
        invalid = (mekf_state_valid(s) == 0) ? (int)1 : (int)0; /* not in an && operand (13.5) */
    }
    if (invalid != 0) {
        out->diverged = 1;
        adcs_mekf_reset(s);
        adcs_count_inc(&s->reinit_count);
    }
    mekf_fill_out(s, out);
    return (out->diverged != 0) ? ADCS_E_NUMERIC : ADCS_OK;
}
