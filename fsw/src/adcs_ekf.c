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
#include "adcs/adcs_range_probe.h"
#include "adcs/adcs_stage.h"

#include <stddef.h>

/* Quaternion norm below which normalisation is a numeric fault (Omega is orthogonal, the update small). */
#define ADCS_EKF_MIN_NORM 0.5
/* Cholesky pivots of S = P + R must exceed this fraction of min(R): S >= R in exact arithmetic. */
#define ADCS_EKF_PIVOT_FRACTION 1.0e-2
/* Below this (|w| T / 2)^2 [rad^2] cos and sinc of the transition are evaluated as series (ekf_transition). */
#define ADCS_EKF_TAYLOR_X2 1.0e-4

void adcs_ekf_params_default(adcs_ekf_params_t *p, double dt_s)
{
    if (p != NULL) {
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
}

/* The same for a covariance-class entry (bounds in [state unit^2]). */
adcs_status_t adcs_ekf_params_validate(const adcs_ekf_params_t *p)
{
    adcs_status_t st = ADCS_E_NULL;
    if (p != NULL) {
        int32_t bad = 0;
        for (int i = 0; i < 4; ++i) {
            adcs_req_cov_range(&bad, p->Q_diag[i], 0.0, 1.0);
            adcs_req_cov_range(&bad, p->R_diag[i], 1.0e-30, 1.0);
            adcs_req_cov_range(&bad, p->P0_diag[i], 1.0e-30, 1.0);
            adcs_req_pos(&bad, p->R_diag[i]);
            adcs_req_pos(&bad, p->P0_diag[i]);
        }
        adcs_req_range(&bad, p->dt_s, 1.0e-6, 10.0);
        adcs_req_range(&bad, p->gate_nis, 1.0e-3, 1.0e12);
        adcs_req_int(&bad, p->max_consecutive_rejects, 1, 100000);
        adcs_req_int(&bad, p->form, (int32_t)ADCS_EKF_FORM_TANGENT, (int32_t)ADCS_EKF_FORM_AS_PUBLISHED);
        st = (bad == 0) ? ADCS_OK : ADCS_E_PARAM;
    }
    return st;
}

/* Back to "not initialised" (q = identity, P = 0), counters kept. */
static void ekf_clear(adcs_ekf_state_t *s)
{
    for (int i = 0; i < 4; ++i) {
        s->q_BN.q[i] = (i == 3) ? adcs_r(1.0) : adcs_r(0.0);
        for (int j = 0; j < 4; ++j) { s->P.m[i][j] = adcs_r(0.0); }
    }
    s->initialized = 0;
    s->consecutive_rejects = 0;
}

void adcs_ekf_reset(adcs_ekf_state_t *s)
{
    if (s != NULL) {
        ekf_clear(s);
    }
}

void adcs_ekf_init(adcs_ekf_state_t *s)
{
    if (s != NULL) {
        adcs_ekf_reset(s);
        s->reject_count = 0;
        s->reinit_count = 0;
        s->update_count = 0;
    }
}

/* A symmetric 4x4 matrix by its upper triangle, row by row: (0,0) (0,1) (0,2) (0,3) (1,1) ... (3,3); a
 * lower-triangular one uses the same places. Each stage computes its covariance result once per pair
 * (i, j) into one of these and writes both triangles of P at its end: P stays exactly symmetric without a
 * symmetrisation pass, and a symmetric product costs 10 entries instead of 16. */
typedef struct { adcs_real_t e[10]; } ekf_sym_t;

/* Place of entry (i, j) = (j, i): with a = min(i, j), b = max(i, j), row a starts at 4a - a(a - 1)/2 - a
 * (0, 4, 7, 9 for a = 0..3). The matrix products below are written as one call per row (or column) with
 * constant indices: the compiler then unrolls every inner loop and this arithmetic folds to constants. It is
 * arithmetic, not a table: a table lookup only folds when the loop is unrolled early, which the large inline
 * products of the fixed-point variant prevent (there it cost a load and an address computation per operand). */
static int ekf_si(int i, int j)
{
    const int a = (i < j) ? i : j;
    const int b = (i < j) ? j : i;
    return ((3 * a) - ((a * (a - 1)) / 2)) + b;
}

static adcs_real_t ekf_sg(const ekf_sym_t *a, int i, int j)
{
    return a->e[ekf_si(i, j)];
}

static void ekf_ss(ekf_sym_t *a, int i, int j, adcs_real_t v)
{
    a->e[ekf_si(i, j)] = v;
}

static void ekf_sym_to(const ekf_sym_t *a, adcs_mat4_t *m)
{
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { m->m[i][j] = ekf_sg(a, i, j); }
    }
}

/* q <- q/|q| with q4 >= 0 (q and -q are the same attitude, this picks one; the norm floor and sign rule
 * of adcs_quat_normalize), and, when inv_n2 is not NULL, *inv_n2 = 1/|q|^2 (adcs_inv_sq: the fixed-point variant
 * squares 1/|q| instead of dividing). ADCS_E_NUMERIC (q untouched) on a degenerate or non-finite norm. */
static adcs_status_t ekf_normalize(adcs_quat_t *q, adcs_real_t *inv_n2)
{
    adcs_real_t ss = adcs_mul(q->q[0], q->q[0]);
    for (int k = 1; k < 4; ++k) { ss = adcs_mac(q->q[k], q->q[k], ss); }
    /* |q| > min norm as |q|^2 > min norm^2 (sqrt is monotonic), then 1/|q| in one operation */
    if (!(ss > adcs_r(ADCS_EKF_MIN_NORM * ADCS_EKF_MIN_NORM)) || (adcs_isfinite(ss) == 0)) {
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return ADCS_E_NUMERIC; /* also catches NaN */
    }
    const adcs_real_t inv = adcs_rsqrt(ss);
    const adcs_real_t sgn = (q->q[3] < adcs_r(0.0)) ? adcs_neg(inv) : inv;
    for (int i = 0; i < 4; ++i) { q->q[i] = adcs_mul(q->q[i], sgn); }
    if (inv_n2 != NULL) {
        *inv_n2 = adcs_inv_sq(ss, inv);
    }
    return ADCS_OK;
}

/* v = c q and u = v - (q^T v) q for the projection N c N^T = (c - q u^T - v q^T)/|q|^2 (N = (I - q q^T)/|q|
 * with q the normalised quaternion): the expansion (c - q v^T - v q^T + (q^T c q) q q^T) with the last
 * term folded into u, two products per entry and no halving (so at q = e4 the radial row and column come
 * out exactly 0 in every variant: u4 = v4 - s = 0, c_i4 - v_i = 0). */
static void ekf_proj_vectors(const adcs_real_t v_in[4], const adcs_quat_t *q, adcs_real_t v[4], adcs_real_t u[4])
{
    adcs_real_t sq = adcs_mul(q->q[0], v_in[0]);
    for (int k = 1; k < 4; ++k) { sq = adcs_mac(q->q[k], v_in[k], sq); }
    for (int i = 0; i < 4; ++i) {
        v[i] = v_in[i];
        u[i] = adcs_sub(v_in[i], adcs_mul(sq, q->q[i]));
    }
}

/* Entry (i, j) of the projection: c_ij - q_i u_j - v_i q_j. */
static inline adcs_real_t ekf_proj_entry(adcs_real_t cij, const adcs_quat_t *q, const adcs_real_t v[4],
                                  const adcs_real_t u[4], int i, int j)
{
    return adcs_sub(adcs_sub(cij, adcs_mul(q->q[i], u[j])), adcs_mul(v[i], q->q[j]));
}

/* P <- N c N^T (see ekf_proj_vectors), written to both triangles. */
ADCS_STAGE static void ekf_project(const ekf_sym_t *c, const adcs_quat_t *q, adcs_real_t inv_n2, adcs_mat4_t *pm)
{
    adcs_real_t v[4];
    adcs_real_t u[4];
    for (int i = 0; i < 4; ++i) {
        adcs_real_t acc = adcs_mul(ekf_sg(c, i, 0), q->q[0]);
        for (int k = 1; k < 4; ++k) { acc = adcs_mac(ekf_sg(c, i, k), q->q[k], acc); }
        v[i] = acc;
    }
    adcs_real_t sq = adcs_mul(q->q[0], v[0]);
    for (int k = 1; k < 4; ++k) { sq = adcs_mac(q->q[k], v[k], sq); }
    for (int i = 0; i < 4; ++i) { u[i] = adcs_sub(v[i], adcs_mul(sq, q->q[i])); }
    for (int i = 0; i < 4; ++i) {
        for (int j = i; j < 4; ++j) {
            const adcs_real_t e = adcs_mul(ekf_proj_entry(ekf_sg(c, i, j), q, v, u, i, j), inv_n2);
            pm->m[i][j] = e;
            pm->m[j][i] = e;
        }
    }
}

/* (Re-)initialise from a validated measurement: q = y/|y|, P = diag(P0), projected in the tangent form
 * (the expansion of ekf_project with c = diag(P0), so v = P0 q), written straight into P. */
static void ekf_init_from(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, const adcs_quat_t *y)
{
    /* cppcheck-suppress misra-c2012-9.3 ; struct copy, no partial initialiser, docs/deviations.md */
    adcs_quat_t q = *y;
    adcs_real_t inv_n2;
    s->consecutive_rejects = 0;
    if (ekf_normalize(&q, &inv_n2) != ADCS_OK) {
        ekf_clear(s);
        return; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    s->q_BN = q;
    adcs_real_t v[4];
    adcs_real_t u[4];
    for (int i = 0; i < 4; ++i) { v[i] = adcs_mul(p->P0_diag[i], q.q[i]); }
    ekf_proj_vectors(v, &q, v, u);
    for (int i = 0; i < 4; ++i) {
        for (int j = i; j < 4; ++j) {
            adcs_real_t e = (i == j) ? p->P0_diag[i] : adcs_r(0.0);
            if (p->form == (int32_t)ADCS_EKF_FORM_TANGENT) {
                e = adcs_mul(ekf_proj_entry(e, &q, v, u, i, j), inv_n2);
            }
            s->P.m[i][j] = e;
            s->P.m[j][i] = e;
        }
    }
    s->initialized = 1;
}

/* F = Omega(w) of [001 2.19-2.21] = [[c I - S(psi), psi], [-psi^T, c]]: four numbers, o = (c, psi1, psi2,
 * psi3), rows (c, psi3, -psi2, psi1), (-psi3, c, psi1, psi2), (psi2, -psi1, c, psi3), (-psi1, -psi2, -psi3, c);
 * n = (-psi1, -psi2, -psi3), negated once per step (negation is exact: the same values as negating each use). */
typedef struct {
    adcs_real_t o[4];
    adcs_real_t n[3];
} ekf_omega_t;

/* Row i of F times (x0, x1, x2, x3), summed left to right as F_i0 x0, then + F_ik x_k (a negative entry as the
 * product of its negation: the same value as a subtraction). Written out per row, not read from index and sign
 * tables: called with a constant row, each case folds to its four products whether or not the caller's loops
 * are unrolled early (a table read only folds then; the large inline products of the fixed-point variant prevent
 * it, and each read there cost a load and each sign a branch per product). */
static inline adcs_real_t ekf_fdot(const ekf_omega_t *f, int i, adcs_real_t x0, adcs_real_t x1, adcs_real_t x2,
                            adcs_real_t x3)
{
    const adcs_real_t c = f->o[0];
    const adcs_real_t p1 = f->o[1];
    const adcs_real_t p2 = f->o[2];
    const adcs_real_t p3 = f->o[3];
    const adcs_real_t n1 = f->n[0];
    const adcs_real_t n2 = f->n[1];
    const adcs_real_t n3 = f->n[2];
    adcs_real_t e;
    if (i == 0) {
        e = adcs_mac(p1, x3, adcs_mac(n2, x2, adcs_mac(p3, x1, adcs_mul(c, x0))));
    } else if (i == 1) {
        e = adcs_mac(p2, x3, adcs_mac(p1, x2, adcs_mac(c, x1, adcs_mul(n3, x0))));
    } else if (i == 2) {
        e = adcs_mac(p3, x3, adcs_mac(c, x2, adcs_mac(n1, x1, adcs_mul(p2, x0))));
    } else {
        e = adcs_mac(c, x3, adcs_mac(n3, x2, adcs_mac(n2, x1, adcs_mul(n1, x0))));
    }
    return e;
}

/* c = cos(x), psi = (T/2) sinc(x) w with x = |w| T/2 (the half-angle of the rotation over the step). Both
 * are even in x: below ADCS_EKF_TAYLOR_X2 (x < 0.01, |w| < 2 rad/s at 100 Hz) they are their Taylor series
 * in x^2 up to x^6, whose first omitted terms (x^8/8!, x^8/9! < 3e-21) are far below the rounding of
 * double: no square root and no sin/cos call. Above, cos and sin. */
static void ekf_transition(const adcs_vec3_t *w, adcs_real_t dt_s, ekf_omega_t *f)
{
    adcs_real_t w2 = adcs_mul(w->v[0], w->v[0]);
    w2 = adcs_mac(w->v[1], w->v[1], w2);
    w2 = adcs_mac(w->v[2], w->v[2], w2);
    const adcs_real_t half_dt = adcs_mul(dt_s, adcs_r(0.5));
    const adcs_real_t x2 = adcs_mul(w2, adcs_mul(half_dt, half_dt)); /* [rad^2] */
    adcs_real_t sinc; /* sin(x)/x */
    if (x2 < adcs_r(ADCS_EKF_TAYLOR_X2)) {
        f->o[0] = adcs_mac(x2, adcs_mac(x2, adcs_mac(x2, adcs_r(-1.0 / 720.0), adcs_r(1.0 / 24.0)), adcs_r(-0.5)),
                           adcs_r(1.0));
        sinc = adcs_mac(x2, adcs_mac(x2, adcs_mac(x2, adcs_r(-1.0 / 5040.0), adcs_r(1.0 / 120.0)),
                                     adcs_r(-1.0 / 6.0)),
                        adcs_r(1.0));
    } else {
        const adcs_real_t x = adcs_mul(adcs_sqrt(w2), half_dt);
        f->o[0] = adcs_cos(x);
        sinc = adcs_div(adcs_sin(x), x);
    }
    const adcs_real_t k = adcs_mul(half_dt, sinc);
    for (int i = 0; i < 3; ++i) {
        f->o[i + 1] = adcs_mul(w->v[i], k);
        f->n[i] = adcs_neg(f->o[i + 1]);
    }
}

/* Column j of G = F P (it needs column j of P only). The rows of F are written out, each with its constant
 * row index (ekf_fdot). */
static inline void ekf_fp_col(const ekf_omega_t *f, const adcs_mat4_t *pm, int j, adcs_mat4_t *g)
{
    const adcs_real_t x0 = pm->m[0][j];
    const adcs_real_t x1 = pm->m[1][j];
    const adcs_real_t x2 = pm->m[2][j];
    const adcs_real_t x3 = pm->m[3][j];
    g->m[0][j] = ekf_fdot(f, 0, x0, x1, x2, x3);
    g->m[1][j] = ekf_fdot(f, 1, x0, x1, x2, x3);
    g->m[2][j] = ekf_fdot(f, 2, x0, x1, x2, x3);
    g->m[3][j] = ekf_fdot(f, 3, x0, x1, x2, x3);
}

/* Entries (i, j >= i) of G F^T = F P F^T into c (each row of F written out, as in ekf_fp_col). */
static inline void ekf_gft_row(const ekf_omega_t *f, const adcs_mat4_t *g, int i, ekf_sym_t *c)
{
    const adcs_real_t x0 = g->m[i][0];
    const adcs_real_t x1 = g->m[i][1];
    const adcs_real_t x2 = g->m[i][2];
    const adcs_real_t x3 = g->m[i][3];
    if (i == 0) {
        ekf_ss(c, i, 0, ekf_fdot(f, 0, x0, x1, x2, x3));
    }
    if (i <= 1) {
        ekf_ss(c, i, 1, ekf_fdot(f, 1, x0, x1, x2, x3));
    }
    if (i <= 2) {
        ekf_ss(c, i, 2, ekf_fdot(f, 2, x0, x1, x2, x3));
    }
    ekf_ss(c, i, 3, ekf_fdot(f, 3, x0, x1, x2, x3));
}

/* Prediction [001 2.35, 2.36]: q- = Omega(w) q+, P- = F P+ F^T + Q (L = I4), then normalise q-.
 * Tangent form, P- <- N P- N^T at the normalised q-: P+ q+ = 0 (P+ came out of a projection at q+), F is
 * orthogonal with F q+ = q-, so F P+ F^T q- = F P+ q+ = 0 and |q-| = 1: the projection leaves F P+ F^T as it
 * is and only Q needs it: N (F P+ F^T + Q) N^T = F P+ F^T + N Q N^T, and for the diagonal Q
 * (N Q N^T)_ij = Q_i delta_ij - q_i q_j (Q_i + Q_j - q^T Q q) (|q-|^2 = 1 up to rounding: no 1/|q-|^2 factor).
 * F P F^T is formed as G = F P column by column, then G F^T row by row (each pair once). */
ADCS_STAGE static adcs_status_t ekf_predict(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, const adcs_vec3_t *w_BN_B)
{
    ekf_omega_t f;
    ekf_sym_t c; /* P- */
    adcs_quat_t q;
    ekf_transition(w_BN_B, p->dt_s, &f);
    {
        adcs_mat4_t g; /* F P */
        ekf_fp_col(&f, &s->P, 0, &g);
        ekf_fp_col(&f, &s->P, 1, &g);
        ekf_fp_col(&f, &s->P, 2, &g);
        ekf_fp_col(&f, &s->P, 3, &g);
        ekf_gft_row(&f, &g, 0, &c);
        ekf_gft_row(&f, &g, 1, &c);
        ekf_gft_row(&f, &g, 2, &c);
        ekf_gft_row(&f, &g, 3, &c);
    }
    {
        const adcs_real_t *qp = s->q_BN.q;
        q.q[0] = ekf_fdot(&f, 0, qp[0], qp[1], qp[2], qp[3]);
        q.q[1] = ekf_fdot(&f, 1, qp[0], qp[1], qp[2], qp[3]);
        q.q[2] = ekf_fdot(&f, 2, qp[0], qp[1], qp[2], qp[3]);
        q.q[3] = ekf_fdot(&f, 3, qp[0], qp[1], qp[2], qp[3]);
    }
    if (ekf_normalize(&q, NULL) != ADCS_OK) { /* |q-| = 1 up to rounding: no 1/|q-|^2 (above) */
        return ADCS_E_NUMERIC; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    if (p->form == (int32_t)ADCS_EKF_FORM_TANGENT) {
        adcs_real_t sq = adcs_mul(adcs_mul(q.q[0], q.q[0]), p->Q_diag[0]);
        for (int k = 1; k < 4; ++k) { sq = adcs_mac(adcs_mul(q.q[k], q.q[k]), p->Q_diag[k], sq); }
        for (int i = 0; i < 4; ++i) {
            for (int j = i; j < 4; ++j) {
                /* (N Q N^T)_ij = Q_i delta_ij - q_i q_j (Q_i + Q_j - q^T Q q) */
                const adcs_real_t w = adcs_mul(adcs_mul(q.q[i], q.q[j]),
                                               adcs_sub(adcs_add(p->Q_diag[i], p->Q_diag[j]), sq));
                const adcs_real_t e = (i == j) ? adcs_add(ekf_sg(&c, i, j), p->Q_diag[i]) : ekf_sg(&c, i, j);
                ekf_ss(&c, i, j, adcs_sub(e, w));
            }
        }
    } else {
        for (int i = 0; i < 4; ++i) { ekf_ss(&c, i, i, adcs_add(ekf_sg(&c, i, i), p->Q_diag[i])); }
    }
    s->q_BN = q;
    ekf_sym_to(&c, &s->P);
    return ADCS_OK;
}

/* Column j of the Cholesky factor S = L L^T of S = P + R, its pivot checked against min_pivot; x keeps
 * 1/l_jj on the diagonal. */
static adcs_status_t ekf_chol_col(const adcs_mat4_t *pm, const adcs_cov_t r[4], adcs_real_t min_pivot, int j,
                                  ekf_sym_t *x)
{
    adcs_real_t d = adcs_add(pm->m[j][j], r[j]);
    for (int k = 0; k < j; ++k) { d = adcs_sub(d, adcs_mul(ekf_sg(x, j, k), ekf_sg(x, j, k))); }
    if (!(d > min_pivot)) {
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return ADCS_E_NUMERIC; /* also catches NaN */
    }
    const adcs_real_t inv = adcs_rsqrt(d);
    ekf_ss(x, j, j, inv);
    for (int i = j + 1; i < 4; ++i) {
        adcs_real_t e = pm->m[j][i]; /* upper triangle: i > j */
        for (int k = 0; k < j; ++k) { e = adcs_sub(e, adcs_mul(ekf_sg(x, i, k), ekf_sg(x, j, k))); }
        ekf_ss(x, i, j, adcs_mul(e, inv));
    }
    return ADCS_OK;
}

/* Row i of L^-1 in place: it needs row i of L (read left to right before it is overwritten), 1/l_ii and the
 * rows above of L^-1. */
static void ekf_inv_row(int i, ekf_sym_t *x)
{
    for (int j = 0; j < i; ++j) {
        adcs_real_t e = adcs_mul(ekf_sg(x, i, j), ekf_sg(x, j, j));
        for (int k = j + 1; k < i; ++k) { e = adcs_mac(ekf_sg(x, i, k), ekf_sg(x, k, j), e); }
        ekf_ss(x, i, j, adcs_neg(adcs_mul(e, ekf_sg(x, i, i))));
    }
}

/* x <- L^-1 of the Cholesky factor of S = P + R (lower triangle: entry (i, j), i >= j, at ekf_si(i, j);
 * the diagonal holds 1/l_ii); ADCS_E_NUMERIC when a pivot is not above min_pivot. */
static adcs_status_t ekf_factor(const adcs_mat4_t *pm, const adcs_cov_t r[4], adcs_real_t min_pivot,
                                ekf_sym_t *x)
{
    /* one column after the other, each only when the previous pivots passed (no side effect in an || operand) */
    adcs_status_t st = ekf_chol_col(pm, r, min_pivot, 0, x);
    if (st == ADCS_OK) {
        st = ekf_chol_col(pm, r, min_pivot, 1, x);
    }
    if (st == ADCS_OK) {
        st = ekf_chol_col(pm, r, min_pivot, 2, x);
    }
    if (st == ADCS_OK) {
        st = ekf_chol_col(pm, r, min_pivot, 3, x);
    }
    if (st == ADCS_OK) {
        ekf_inv_row(1, x);
        ekf_inv_row(2, x);
        ekf_inv_row(3, x);
    }
    return st;
}

/* u = X v for the lower-triangular X of ekf_factor. */
static void ekf_lower_mul(const ekf_sym_t *x, const adcs_real_t v[4], adcs_real_t u[4])
{
    /* row i sums k = 0 .. i left to right; written out (places of ekf_si): the row lengths differ, so the
     * compiler does not unroll the loop, and the places were computed at run time */
    const adcs_real_t *e = x->e;
    u[0] = adcs_mul(e[0], v[0]);
    u[1] = adcs_mac(e[4], v[1], adcs_mul(e[1], v[0]));
    u[2] = adcs_mac(e[7], v[2], adcs_mac(e[5], v[1], adcs_mul(e[2], v[0])));
    u[3] = adcs_mac(e[9], v[3], adcs_mac(e[8], v[2], adcs_mac(e[6], v[1], adcs_mul(e[3], v[0]))));
}

/* NIS from X = L^-1 (S = L L^T). Literal form: nu^T S^-1 nu = |a|^2, a = X nu. Tangent form: the NIS of
 * nu_t = T^T nu with S_t = T^T S T (T = Xi(q), [T q] orthogonal) is the smallest value of the full NIS over
 * the unobservable radial offset, nu_t^T S_t^-1 nu_t = min_beta (nu - beta q)^T S^-1 (nu - beta q)
 * (marginalising a Gaussian over one coordinate), = |a - beta b|^2 with b = X q, beta = a.b / b.b. Formed
 * as the residual a - beta b, not as |a|^2 - (a.b)^2/|b|^2: no cancellation of squares. */
static adcs_real_t ekf_nis(const adcs_ekf_params_t *p, const ekf_sym_t *x, const adcs_real_t nu[4],
                           const adcs_quat_t *q)
{
    adcs_real_t a[4];
    ekf_lower_mul(x, nu, a);
    if (p->form == (int32_t)ADCS_EKF_FORM_TANGENT) {
        adcs_real_t b[4];
        ekf_lower_mul(x, q->q, b);
        adcs_real_t ab = adcs_mul(a[0], b[0]);
        adcs_real_t bb = adcs_mul(b[0], b[0]);
        for (int k = 1; k < 4; ++k) {
            ab = adcs_mac(a[k], b[k], ab);
            bb = adcs_mac(b[k], b[k], bb);
        }
        const adcs_real_t beta = adcs_div(ab, bb); /* |b|^2 >= 1/max eig(S) > 0 */
        for (int k = 0; k < 4; ++k) { a[k] = adcs_sub(a[k], adcs_mul(beta, b[k])); }
    }
    adcs_real_t acc = adcs_mul(a[0], a[0]);
    for (int k = 1; k < 4; ++k) { acc = adcs_mac(a[k], a[k], acc); }
    return adcs_icov_form(acc); /* X carries the inverse scale of the covariance class */
}

/* Column j of A = R S^-1 = I - K, S^-1 = X^T X: entries (i, j) and (j, i) for i <= j (S^-1 is symmetric;
 * entry (i, j) sums k >= max(i, j)). */
static void ekf_gain_col(const ekf_sym_t *x, const adcs_cov_t r[4], int j, adcs_mat4_t *am)
{
    for (int i = 0; i <= j; ++i) {
        adcs_real_t e = adcs_mul(ekf_sg(x, j, i), ekf_sg(x, j, j));
        for (int k = j + 1; k < 4; ++k) { e = adcs_mac(ekf_sg(x, k, i), ekf_sg(x, k, j), e); }
        am->m[i][j] = adcs_mul(r[i], e);
        am->m[j][i] = adcs_mul(r[j], e);
    }
}

/* Row i of the Joseph form: u = row i of A P - K R, then entries (i, j >= i) of U A^T + K R into c (row i of
 * U is all that entry (i, j) needs of U, so U is never stored). */
static void ekf_joseph_row(const adcs_mat4_t *am, const adcs_cov_t r[4], const adcs_mat4_t *pm, int i,
                           ekf_sym_t *c)
{
    adcs_real_t u[4];
    adcs_real_t kr[4];
    for (int j = 0; j < 4; ++j) {
        const adcs_real_t k = (i == j) ? adcs_sub(adcs_r(1.0), am->m[i][j]) : adcs_neg(am->m[i][j]);
        kr[j] = adcs_mul(k, r[j]); /* K_ij R_j, K = I - A */
        adcs_real_t e = adcs_mul(am->m[i][0], pm->m[0][j]);
        for (int m = 1; m < 4; ++m) { e = adcs_mac(am->m[i][m], pm->m[m][j], e); }
        u[j] = adcs_sub(e, kr[j]);
    }
    for (int j = i; j < 4; ++j) {
        adcs_real_t e = adcs_mul(u[0], am->m[j][0]);
        for (int m = 1; m < 4; ++m) { e = adcs_mac(u[m], am->m[j][m], e); }
        ekf_ss(c, i, j, adcs_add(e, kr[j]));
    }
}

/* EKF_NUMERIC: no NIS (S not positive definite); EKF_NUMERIC_UPDATE: the sample passed the gate but the update
 * failed (degenerate norm). */
typedef enum { EKF_FUSED = 0, EKF_GATED = 1, EKF_NUMERIC = 2, EKF_NUMERIC_UPDATE = 3 } ekf_fuse_t;

/* Cholesky factor of S = P- + R, the NIS and the gate; when the sample passes, A = R S^-1 (see ekf_fuse). */
ADCS_STAGE static ekf_fuse_t ekf_gate(const adcs_ekf_params_t *p, const adcs_ekf_state_t *s, const adcs_real_t nu[4],
                           adcs_real_t *nis, adcs_mat4_t *am)
{
    ekf_sym_t x; /* L^-1 */
    adcs_real_t rmin = p->R_diag[0];
    for (int i = 1; i < 4; ++i) { rmin = adcs_min(rmin, p->R_diag[i]); }
    ADCS_RANGE_PROBE_NOTE("ekf.P_prior", &s->P.m[0][0], 16); /* S = P- + R */
    ADCS_RANGE_PROBE_NOTE("ekf.nu", nu, 4);
    if (ekf_factor(&s->P, p->R_diag, adcs_mul(rmin, adcs_r(ADCS_EKF_PIVOT_FRACTION)), &x) != ADCS_OK) {
        return EKF_NUMERIC; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    ADCS_RANGE_PROBE_NOTE("ekf.L_inv", x.e, 10);
    *nis = ekf_nis(p, &x, nu, &s->q_BN);
    if ((adcs_isfinite(*nis) == 0) || (*nis > p->gate_nis)) {
        return EKF_GATED; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    ekf_gain_col(&x, p->R_diag, 0, am);
    ekf_gain_col(&x, p->R_diag, 1, am);
    ekf_gain_col(&x, p->R_diag, 2, am);
    ekf_gain_col(&x, p->R_diag, 3, am);
    ADCS_RANGE_PROBE_NOTE("ekf.A", &am->m[0][0], 16);
    return EKF_FUSED;
}

/* q+ = q- + K nu [2.39] (K nu = nu - A nu, each row from K_ii = 1 - A_ii) into q and the Joseph form [2.40]
 * into c: a stage of ekf_update, so that its row vectors are off the stack while q+ is normalised. */
ADCS_STAGE static void ekf_update_terms(const adcs_ekf_params_t *p, const adcs_ekf_state_t *s, const adcs_real_t nu[4],
                                        const adcs_mat4_t *am, adcs_quat_t *q, ekf_sym_t *c)
{
    *q = s->q_BN;
    for (int i = 0; i < 4; ++i) {
        adcs_real_t acc = adcs_mul(adcs_sub(adcs_r(1.0), am->m[i][i]), nu[i]);
        for (int j = 0; j < 4; ++j) {
            if (j != i) {
                acc = adcs_sub(acc, adcs_mul(am->m[i][j], nu[j]));
            }
        }
        q->q[i] = adcs_add(q->q[i], acc);
    }
    ekf_joseph_row(am, p->R_diag, &s->P, 0, c);
    ekf_joseph_row(am, p->R_diag, &s->P, 1, c);
    ekf_joseph_row(am, p->R_diag, &s->P, 2, c);
    ekf_joseph_row(am, p->R_diag, &s->P, 3, c);
}

/* The update terms (ekf_update_terms), then normalise q+ and (tangent form) project P+ with the norm of this
 * normalisation. */
ADCS_STAGE static ekf_fuse_t ekf_update(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, const adcs_real_t nu[4],
                                        const adcs_mat4_t *am)
{
    ekf_sym_t c; /* P+ */
    adcs_quat_t q;
    adcs_real_t inv_n2 = adcs_r(1.0);
    const int tangent = (p->form == (int32_t)ADCS_EKF_FORM_TANGENT) ? (int)1 : (int)0;
    ekf_update_terms(p, s, nu, am, &q, &c);
    if (ekf_normalize(&q, (tangent != 0) ? &inv_n2 : NULL) != ADCS_OK) {
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return EKF_NUMERIC_UPDATE; /* the caller restarts from the sample */
    }
    s->q_BN = q;
    if (tangent != 0) {
        ekf_project(&c, &q, inv_n2, &s->P); /* 1/|q|^2 of the sum of squares */
    } else {
        ekf_sym_to(&c, &s->P);
    }
    return EKF_FUSED;
}

/* Gate and update [001 2.39-2.41] with H = M = I4, Joseph form, then normalise.
 * With H = I, S = P + R: K = P S^-1 [2.41] and A = I - K = R S^-1 (S - P = R): A is R times S^-1, 16
 * products instead of the product P S^-1, and K = I - A (the diagonal 1 - A_ii is exact for A_ii >= 1/2,
 * Sterbenz, the usual case; off the diagonal K = -A exactly). The Joseph form [2.40]
 * (I - K) P (I - K)^T + K R K^T = A P A^T + K R K^T is evaluated as (A P - K R) A^T + K R: the same
 * expression for any K with A = I - K (K R K^T = K R (I - A)^T), so it keeps the Joseph form's
 * first-order insensitivity to errors in K, with one symmetric product fewer. */
static ekf_fuse_t ekf_fuse(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, const adcs_quat_t *y,
                           adcs_real_t *nis)
{
    adcs_mat4_t am; /* A = I - K */
    adcs_real_t nu[4];
    for (int i = 0; i < 4; ++i) { nu[i] = adcs_sub(y->q[i], s->q_BN.q[i]); }
    const ekf_fuse_t r = ekf_gate(p, s, nu, nis, &am);
    return (r == EKF_FUSED) ? ekf_update(p, s, nu, &am) : r;
}

/* P finite and diag(P) >= 0. (q is finite by construction: every stored q passed the norm check of
 * ekf_normalize.) One sum: NaN and infinities propagate through additions, also the fix variant's NaN code,
 * and P is exactly symmetric, so its upper triangle suffices. */
static int ekf_state_valid(const adcs_ekf_state_t *s)
{
    adcs_real_t acc = s->P.m[0][0];
    for (int i = 0; i < 4; ++i) {
        for (int j = i; j < 4; ++j) {
            if ((i != 0) || (j != 0)) {
                acc = adcs_add(acc, s->P.m[i][j]);
            }
        }
    }
    if (adcs_isfinite(acc) == 0) {
        return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    for (int i = 0; i < 4; ++i) {
        if (s->P.m[i][i] < adcs_r(0.0)) {
            return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return */
        }
    }
    return 1;
}

static void ekf_fill_out(const adcs_ekf_state_t *s, adcs_ekf_out_t *out)
{
    out->q_BN = s->q_BN;
    for (int i = 0; i < 4; ++i) { out->P_diag[i] = s->P.m[i][i]; }
}

/* y <- y or -y, whichever is closer to q (the same attitude either way). */
ADCS_STAGE static void ekf_align(adcs_quat_t *y, const adcs_quat_t *q)
{
    adcs_real_t d = adcs_mul(y->q[0], q->q[0]);
    for (int i = 1; i < 4; ++i) { d = adcs_mac(y->q[i], q->q[i], d); }
    if (d < adcs_r(0.0)) {
        for (int i = 0; i < 4; ++i) { y->q[i] = adcs_neg(y->q[i]); }
    }
}

/* A new sample on an initialised filter: gate, update, or re-initialise after too many rejects. */
ADCS_STAGE static void ekf_measure(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, const adcs_quat_t *y,
                        adcs_ekf_out_t *out)
{
    const ekf_fuse_t r = ekf_fuse(p, s, y, &out->nis);
    out->gated = (r != EKF_NUMERIC) ? (int32_t)1 : (int32_t)0; /* the NIS was formed and gated */
    int restart = 0;
    if (r == EKF_FUSED) {
        s->consecutive_rejects = 0;
        adcs_count_inc(&s->update_count);
        out->updated = 1;
    } else if (r == EKF_GATED) {
        out->rejected = 1;
        adcs_count_inc(&s->reject_count);
        adcs_count_inc(&s->consecutive_rejects);
        /* A wrong estimate must not lock out good data forever: restart from the measurement. */
        if (s->consecutive_rejects >= p->max_consecutive_rejects) {
            restart = 1;
        }
    } else {
        /* Numeric guard (S not positive definite or degenerate norm): the sample is valid, restart on it. */
        restart = 1;
        out->diverged = 1;
    }
    if (restart != 0) {
        ekf_init_from(p, s, y);
        adcs_count_inc(&s->reinit_count);
        out->reinitialized = 1;
    }
}

adcs_status_t adcs_ekf_step(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, const adcs_ekf_in_t *in,
                            adcs_ekf_out_t *out)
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
    if (s->initialized == 0) {
        if (in->meas_new != 0) {
            ekf_init_from(p, s, &in->q_BN_meas);
            out->reinitialized = s->initialized;
        }
        ekf_fill_out(s, out);
        return ADCS_OK; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    int bad = 0;
    if (ekf_predict(p, s, &in->w_BN_B) != ADCS_OK) {
        bad = 1;
    } else if (in->meas_new != 0) {
        /* Align the sample with the *predicted* estimate (q and -q are the same attitude). Aligning before
         * the prediction is wrong near 180 deg: the prediction's normalisation (q4 >= 0) may flip q. */
        /* cppcheck-suppress misra-c2012-9.3 ; struct copy, no partial initialiser, docs/deviations.md */
        adcs_quat_t y = in->q_BN_meas;
        ekf_align(&y, &s->q_BN);
        ekf_measure(p, s, &y, out);
    } else {
        /* propagation only */
    }
    if (bad == 0) {
        bad = (ekf_state_valid(s) == 0) ? (int)1 : (int)0; /* not in an || operand: fix counts saturations (13.5) */
    }
    if (bad != 0) {
        out->diverged = 1;
        ekf_clear(s);
        adcs_count_inc(&s->reinit_count);
    }
    ekf_fill_out(s, out);
    return (out->diverged != 0) ? ADCS_E_NUMERIC : ADCS_OK;
}
