/**
 * @file adcs_ekf.c
 * @brief Quaternion EKF of [001 2.31-2.41, 3.2.1], literal and unit-norm-consistent forms (docs/ekf.md).
 *
 * Why the default form projects P (ADCS_EKF_FORM_TANGENT): the state q lives on the unit sphere, but the
 * literal filter treats its four elements as free and then normalises q after prediction and update
 * without telling P. P therefore keeps (and, through F = Omega(w), rotates into the other elements) a
 * variance along q, the one direction the normalised state can never move in, while R4 = 1.1e-11 is
 * orders of magnitude below R1..R3 (3.4e-7, 1.0e-5): the gain then trusts the q4 innovation, which for a
 * unit quaternion is second order in the attitude error, and couples it into q1..q3 through the spurious
 * radial covariance. Normalisation q' = q/|q| has Jacobian N = (I - q' q'^T)/|q|; a first-order EKF
 * must map its covariance through every nonlinear function it applies, so the default form applies
 * P <- N P N^T after each normalisation. P is then rank 3 with null space q (the covariance of a unit
 * quaternion), the gain K = P S^-1 has its range in the tangent space, and the gate measures the
 * tangent part T^T nu of the innovation, T = Xi(q), with its covariance T^T S T. This keeps the thesis'
 * structure (4-element state, H = I4, Q, R, Joseph form) and only adds the missing Jacobian.
 */
#include "adcs/adcs_ekf.h"
#include "adcs/adcs_check.h"

#include <stddef.h>

#include "adcs/adcs_spd3.h"

/* Quaternion norm below which normalisation is a numeric fault (Omega is orthogonal, the update small). */
#define ADCS_EKF_MIN_NORM 0.5
/* Cholesky pivots of S = P + R must exceed this fraction of min(R): S >= R in exact arithmetic. */
#define ADCS_EKF_PIVOT_FRACTION 1.0e-2

void adcs_ekf_params_default(adcs_ekf_params_t *p, double dt_s)
{
    if (p == NULL) {
        return;
    }
    /* [001 4.1] */
    const double q_diag[4] = {1.3538e-12, 1.3538e-12, 2.1662e-11, 0.0};
    /* [001 4.2] */
    const double r_diag[4] = {3.3847e-7, 3.3847e-7, 1.0154e-5, 1.1458e-11};
    for (int i = 0; i < 4; ++i) {
        p->Q_diag[i] = adcs_cov_r(q_diag[i]);
        p->R_diag[i] = adcs_cov_r(r_diag[i]);
        p->P0_diag[i] = adcs_cov_r(r_diag[i]); /* initialised from one measurement: its covariance */
    }
    p->dt_s = adcs_r(dt_s);
    p->gate_nis = adcs_r(18.47); /* chi-square, 4 degrees of freedom, 99.9 % */
    p->max_consecutive_rejects = 10;
    p->form = (int32_t)ADCS_EKF_FORM_TANGENT;
}

/* The same for a covariance-class entry (bounds in [state unit^2]). */
adcs_status_t adcs_ekf_params_validate(const adcs_ekf_params_t *p)
{
    if (p == NULL) {
        return ADCS_E_NULL;
    }
    for (int i = 0; i < 4; ++i) {
        if (!adcs_cov_in_range(p->Q_diag[i], 0.0, 1.0) || !adcs_cov_in_range(p->R_diag[i], 1.0e-30, 1.0) ||
            !adcs_cov_in_range(p->P0_diag[i], 1.0e-30, 1.0) || !(p->R_diag[i] > adcs_cov_r(0.0)) ||
            !(p->P0_diag[i] > adcs_cov_r(0.0))) {
            return ADCS_E_PARAM;
        }
    }
    if (!adcs_in_range(p->dt_s, 1.0e-6, 10.0) || !adcs_in_range(p->gate_nis, 1.0e-3, 1.0e12)) {
        return ADCS_E_PARAM;
    }
    if ((p->max_consecutive_rejects < 1) || (p->max_consecutive_rejects > 100000)) {
        return ADCS_E_PARAM;
    }
    if ((p->form != (int32_t)ADCS_EKF_FORM_TANGENT) && (p->form != (int32_t)ADCS_EKF_FORM_AS_PUBLISHED)) {
        return ADCS_E_PARAM;
    }
    return ADCS_OK;
}

void adcs_ekf_reset(adcs_ekf_state_t *s)
{
    if (s == NULL) {
        return;
    }
    s->q_BN = adcs_quat_identity();
    adcs_m4_zero(&s->P);
    s->initialized = 0;
    s->consecutive_rejects = 0;
}

void adcs_ekf_init(adcs_ekf_state_t *s)
{
    if (s == NULL) {
        return;
    }
    adcs_ekf_reset(s);
    s->reject_count = 0;
    s->reinit_count = 0;
    s->update_count = 0;
}

/* P <- N P N^T, N = (I - q q^T)/n, q unit (the normalised quaternion), n the norm before normalising.
 * Expanded without forming N: (P - q v^T - v q^T + (q^T P q) q q^T)/n^2 with v = P q. */
static void ekf_project(adcs_mat4_t *p, adcs_quat_t q, adcs_real_t n)
{
    adcs_real_t v[4];
    for (int i = 0; i < 4; ++i) {
        adcs_real_t acc = adcs_mul(p->m[i][0], q.q[0]);
        for (int k = 1; k < 4; ++k) { acc = adcs_mac(p->m[i][k], q.q[k], acc); }
        v[i] = acc;
    }
    adcs_real_t s = adcs_mul(q.q[0], v[0]);
    for (int k = 1; k < 4; ++k) { s = adcs_mac(q.q[k], v[k], s); }
    const adcs_real_t inv_n2 = adcs_div(adcs_r(1.0), adcs_mul(n, n));
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            adcs_real_t e = adcs_sub(p->m[i][j], adcs_mul(q.q[i], v[j]));
            e = adcs_sub(e, adcs_mul(v[i], q.q[j]));
            e = adcs_add(e, adcs_mul(adcs_mul(q.q[i], q.q[j]), s));
            p->m[i][j] = adcs_mul(e, inv_n2);
        }
    }
}

/* Normalise q (recording the norm for the Jacobian), then, in the tangent form, project P; symmetrise. */
static adcs_status_t ekf_normalize(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, adcs_quat_t q)
{
    const adcs_real_t n = adcs_quat_norm(q);
    adcs_quat_t qn = q;
    if (adcs_quat_normalize(&qn, adcs_r(ADCS_EKF_MIN_NORM)) != ADCS_OK) {
        return ADCS_E_NUMERIC;
    }
    s->q_BN = qn;
    if (p->form == (int32_t)ADCS_EKF_FORM_TANGENT) {
        ekf_project(&s->P, qn, n);
    }
    adcs_m4_symmetrize(&s->P);
    return ADCS_OK;
}

/* (Re-)initialise from a validated measurement: q = y, P = diag(P0) (projected in the tangent form). */
static void ekf_init_from(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, adcs_quat_t y)
{
    adcs_m4_zero(&s->P);
    for (int i = 0; i < 4; ++i) { s->P.m[i][i] = p->P0_diag[i]; }
    s->consecutive_rejects = 0;
    if (ekf_normalize(p, s, y) == ADCS_OK) {
        s->initialized = 1;
    } else {
        adcs_ekf_reset(s);
    }
}

/* Prediction [001 2.35, 2.36]: q- = Omega(w) q+, P- = F P+ F^T + Q (L = I4), then normalise. */
static adcs_status_t ekf_predict(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, adcs_vec3_t w_BN_B)
{
    adcs_mat4_t f;
    adcs_mat4_t fp;
    adcs_quat_transition(w_BN_B, p->dt_s, &f);
    const adcs_quat_t q = adcs_m4_mul_quat(&f, s->q_BN);
    adcs_m4_mul(&f, &s->P, &fp);
    adcs_m4_mul_bt(&fp, &f, &s->P);
    for (int i = 0; i < 4; ++i) { s->P.m[i][i] = adcs_add(s->P.m[i][i], p->Q_diag[i]); }
    return ekf_normalize(p, s, q);
}

/* Xi(q) (4x3): columns orthonormal and orthogonal to the unit q; spans the tangent space at q. */
static void ekf_xi(adcs_quat_t q, adcs_real_t t[4][3])
{
    t[0][0] = q.q[3];
    t[0][1] = adcs_neg(q.q[2]);
    t[0][2] = q.q[1];
    t[1][0] = q.q[2];
    t[1][1] = q.q[3];
    t[1][2] = adcs_neg(q.q[0]);
    t[2][0] = adcs_neg(q.q[1]);
    t[2][1] = q.q[0];
    t[2][2] = q.q[3];
    t[3][0] = adcs_neg(q.q[0]);
    t[3][1] = adcs_neg(q.q[1]);
    t[3][2] = adcs_neg(q.q[2]);
}

/* Tangent NIS: nu_t = T^T nu, S_t = T^T S T, nis = nu_t^T S_t^-1 nu_t. */
static adcs_status_t ekf_nis_tangent(adcs_quat_t q, const adcs_real_t nu[4], const adcs_mat4_t *sm,
                                     adcs_real_t min_pivot, adcs_real_t *nis)
{
    adcs_real_t t[4][3];
    adcs_real_t nut[3];
    adcs_mat3_t st;
    adcs_mat3_t sti;
    ekf_xi(q, t);
    for (int a = 0; a < 3; ++a) {
        adcs_real_t acc = adcs_r(0.0);
        for (int i = 0; i < 4; ++i) { acc = adcs_mac(t[i][a], nu[i], acc); }
        nut[a] = acc;
        for (int b = 0; b < 3; ++b) {
            adcs_real_t sab = adcs_r(0.0);
            for (int i = 0; i < 4; ++i) {
                adcs_real_t row = adcs_r(0.0);
                for (int j = 0; j < 4; ++j) { row = adcs_mac(sm->m[i][j], t[j][b], row); }
                sab = adcs_mac(t[i][a], row, sab);
            }
            st.m[a][b] = sab;
        }
    }
    if (adcs_m3_spd_inverse(&st, min_pivot, &sti) != ADCS_OK) {
        return ADCS_E_NUMERIC;
    }
    adcs_real_t acc = adcs_r(0.0);
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) { acc = adcs_mac(adcs_mul(nut[a], sti.m[a][b]), nut[b], acc); }
    }
    *nis = adcs_icov_form(acc); /* S_t is covariance-class: its inverse carries the inverse scale */
    return ADCS_OK;
}

static adcs_real_t ekf_nis_full(const adcs_real_t nu[4], const adcs_mat4_t *si)
{
    adcs_real_t acc = adcs_r(0.0);
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { acc = adcs_mac(adcs_mul(nu[i], si->m[i][j]), nu[j], acc); }
    }
    return adcs_icov_form(acc);
}

typedef enum { EKF_FUSED = 0, EKF_GATED = 1, EKF_NUMERIC = 2 } ekf_fuse_t;

/* Gate and update [001 2.39-2.41] with H = M = I4, Joseph form, then normalise. */
static ekf_fuse_t ekf_fuse(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, adcs_quat_t y, adcs_real_t *nis)
{
    adcs_mat4_t sm;   /* S = P + R, later K R K^T */
    adcs_mat4_t si;   /* S^-1, later (I - K) P */
    adcs_mat4_t k;    /* K, later I - K */
    adcs_real_t nu[4];
    adcs_real_t rmin = p->R_diag[0];
    for (int i = 1; i < 4; ++i) { rmin = adcs_min(rmin, p->R_diag[i]); }
    const adcs_real_t min_pivot = adcs_mul(rmin, adcs_r(ADCS_EKF_PIVOT_FRACTION));
    for (int i = 0; i < 4; ++i) { nu[i] = adcs_sub(y.q[i], s->q_BN.q[i]); }
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { sm.m[i][j] = s->P.m[i][j]; }
        sm.m[i][i] = adcs_add(sm.m[i][i], p->R_diag[i]);
    }
    if (adcs_m4_spd_inverse(&sm, min_pivot, &si) != ADCS_OK) {
        return EKF_NUMERIC;
    }
    if (p->form == (int32_t)ADCS_EKF_FORM_TANGENT) {
        if (ekf_nis_tangent(s->q_BN, nu, &sm, min_pivot, nis) != ADCS_OK) {
            return EKF_NUMERIC;
        }
    } else {
        *nis = ekf_nis_full(nu, &si);
    }
    if (!adcs_isfinite(*nis) || (*nis > p->gate_nis)) {
        return EKF_GATED;
    }
    adcs_m4_mul(&s->P, &si, &k); /* K = P- H^T (H P- H^T + M R M^T)^-1 [2.41] */
    adcs_quat_t q = s->q_BN;
    for (int i = 0; i < 4; ++i) {
        adcs_real_t acc = q.q[i];
        for (int j = 0; j < 4; ++j) { acc = adcs_mac(k.m[i][j], nu[j], acc); }
        q.q[i] = acc; /* [2.39] */
    }
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            adcs_real_t acc = adcs_r(0.0);
            for (int m = 0; m < 4; ++m) { acc = adcs_mac(adcs_mul(k.m[i][m], p->R_diag[m]), k.m[j][m], acc); }
            sm.m[i][j] = acc; /* K R K^T */
        }
    }
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            const adcs_real_t id = (i == j) ? adcs_r(1.0) : adcs_r(0.0);
            k.m[i][j] = adcs_sub(id, k.m[i][j]); /* I - K H */
        }
    }
    adcs_m4_mul(&k, &s->P, &si);
    adcs_m4_mul_bt(&si, &k, &s->P);
    adcs_m4_add(&s->P, &sm, &s->P); /* Joseph form [2.40] */
    return (ekf_normalize(p, s, q) == ADCS_OK) ? EKF_FUSED : EKF_NUMERIC;
}

static int ekf_state_valid(const adcs_ekf_state_t *s)
{
    if (!adcs_quat_isfinite(s->q_BN) || !adcs_m4_isfinite(&s->P)) {
        return 0;
    }
    for (int i = 0; i < 4; ++i) {
        if (s->P.m[i][i] < adcs_r(0.0)) {
            return 0;
        }
    }
    return 1;
}

static void ekf_fill_out(const adcs_ekf_state_t *s, adcs_ekf_out_t *out)
{
    out->q_BN = s->q_BN;
    for (int i = 0; i < 4; ++i) { out->P_diag[i] = s->P.m[i][i]; }
}

/* y or -y, whichever is closer to q (the same attitude either way). */
static adcs_quat_t ekf_align(adcs_quat_t y, adcs_quat_t q)
{
    adcs_real_t d = adcs_mul(y.q[0], q.q[0]);
    for (int i = 1; i < 4; ++i) { d = adcs_mac(y.q[i], q.q[i], d); }
    adcs_quat_t r = y;
    if (d < adcs_r(0.0)) {
        for (int i = 0; i < 4; ++i) { r.q[i] = adcs_neg(y.q[i]); }
    }
    return r;
}

/* A new sample on an initialised filter: gate, update, or re-initialise after too many rejects. */
static void ekf_measure(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, adcs_quat_t y, adcs_ekf_out_t *out)
{
    const ekf_fuse_t r = ekf_fuse(p, s, y, &out->nis);
    if (r == EKF_FUSED) {
        s->consecutive_rejects = 0;
        adcs_count_inc(&s->update_count);
        out->updated = 1;
    } else if (r == EKF_GATED) {
        out->rejected = 1;
        adcs_count_inc(&s->reject_count);
        adcs_count_inc(&s->consecutive_rejects);
        if (s->consecutive_rejects >= p->max_consecutive_rejects) {
            /* A wrong estimate must not lock out good data forever: restart from the measurement. */
            ekf_init_from(p, s, y);
            adcs_count_inc(&s->reinit_count);
            out->reinitialized = 1;
        }
    } else {
        /* Numeric guard (S not positive definite or degenerate norm): the sample is valid, restart on it. */
        ekf_init_from(p, s, y);
        adcs_count_inc(&s->reinit_count);
        out->reinitialized = 1;
        out->diverged = 1;
    }
}

adcs_status_t adcs_ekf_step(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, const adcs_ekf_in_t *in,
                            adcs_ekf_out_t *out)
{
    if ((p == NULL) || (s == NULL) || (in == NULL) || (out == NULL)) {
        return ADCS_E_NULL;
    }
    out->nis = adcs_r(0.0);
    out->updated = 0;
    out->rejected = 0;
    out->reinitialized = 0;
    out->diverged = 0;
    const adcs_quat_t y = in->q_BN_meas;
    if (s->initialized == 0) {
        if (in->meas_new != 0) {
            ekf_init_from(p, s, y);
            out->reinitialized = s->initialized;
        }
        ekf_fill_out(s, out);
        return ADCS_OK;
    }
    int bad = 0;
    if (ekf_predict(p, s, in->w_BN_B) != ADCS_OK) {
        bad = 1;
    } else if (in->meas_new != 0) {
        /* Align the sample with the *predicted* estimate (q and -q are the same attitude). Aligning before
         * the prediction is wrong near 180 deg: the prediction's normalisation (q4 >= 0) may flip q. */
        ekf_measure(p, s, ekf_align(y, s->q_BN), out);
    } else {
        /* propagation only */
    }
    if ((bad != 0) || (ekf_state_valid(s) == 0)) {
        out->diverged = 1;
        adcs_ekf_reset(s);
        adcs_count_inc(&s->reinit_count);
    }
    ekf_fill_out(s, out);
    return (out->diverged != 0) ? ADCS_E_NUMERIC : ADCS_OK;
}
