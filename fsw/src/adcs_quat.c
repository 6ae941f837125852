/**
 * @file adcs_quat.c
 * @brief Quaternion algebra, attitude matrix and exact discrete kinematics [001 2.9-2.22, 3.9-3.10].
 */
#include "adcs/adcs_quat.h"
#include "adcs/adcs_stage.h"

#include <stddef.h>

/* Below this |w| T / 2 the sinc series 1 - x^2/6 is exact to rounding in double and float. */
#define ADCS_QUAT_SINC_SERIES_X 1.0e-4

adcs_quat_t adcs_quat_unit_inv(adcs_quat_t q, adcs_real_t inv)
{
    /* Keep the scalar part non-negative: q and -q are the same attitude, this picks one. */
    const adcs_real_t sgn = (q.q[3] < adcs_r(0.0)) ? adcs_neg(inv) : inv;
    adcs_quat_t r;
    for (int i = 0; i < 4; ++i) { r.q[i] = adcs_mul(q.q[i], sgn); }
    return r;
}

adcs_status_t adcs_quat_normalize(adcs_quat_t *q, adcs_real_t min_norm)
{
    if (q == NULL) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    const adcs_real_t n = adcs_quat_norm(*q);
    if (!(n > min_norm) || (adcs_isfinite(n) == 0)) {
        *q = adcs_quat_identity();
        return ADCS_E_NUMERIC; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    *q = adcs_quat_unit_inv(*q, adcs_div(adcs_r(1.0), n));
    return ADCS_OK;
}

void adcs_quat_to_dcm(adcs_quat_t q, adcs_mat3_t *a)
{
    const adcs_real_t q1 = q.q[0];
    const adcs_real_t q2 = q.q[1];
    const adcs_real_t q3 = q.q[2];
    const adcs_real_t q4 = q.q[3];
    const adcs_real_t two = adcs_r(2.0);
    const adcs_real_t s11 = adcs_mul(q1, q1);
    const adcs_real_t s22 = adcs_mul(q2, q2);
    const adcs_real_t s33 = adcs_mul(q3, q3);
    const adcs_real_t s44 = adcs_mul(q4, q4);
    a->m[0][0] = adcs_add(adcs_sub(adcs_sub(s11, s22), s33), s44);
    a->m[0][1] = adcs_mul(two, adcs_add(adcs_mul(q1, q2), adcs_mul(q3, q4)));
    a->m[0][2] = adcs_mul(two, adcs_sub(adcs_mul(q1, q3), adcs_mul(q2, q4)));
    a->m[1][0] = adcs_mul(two, adcs_sub(adcs_mul(q1, q2), adcs_mul(q3, q4)));
    a->m[1][1] = adcs_add(adcs_sub(adcs_sub(s22, s11), s33), s44);
    a->m[1][2] = adcs_mul(two, adcs_add(adcs_mul(q2, q3), adcs_mul(q1, q4)));
    a->m[2][0] = adcs_mul(two, adcs_add(adcs_mul(q1, q3), adcs_mul(q2, q4)));
    a->m[2][1] = adcs_mul(two, adcs_sub(adcs_mul(q2, q3), adcs_mul(q1, q4)));
    a->m[2][2] = adcs_add(adcs_sub(adcs_sub(s33, s11), s22), s44);
}

adcs_quat_t adcs_quat_from_axis_angle(adcs_vec3_t axis, adcs_real_t angle_rad)
{
    const adcs_real_t h = adcs_mul(angle_rad, adcs_r(0.5));
    const adcs_real_t s = adcs_sin(h);
    adcs_quat_t q;
    q.q[0] = adcs_mul(axis.v[0], s);
    q.q[1] = adcs_mul(axis.v[1], s);
    q.q[2] = adcs_mul(axis.v[2], s);
    q.q[3] = adcs_cos(h);
    return q;
}

/* Half-angle terms of the exact step: c = cos(|w| T/2) and Psi = sin(|w| T/2) w/|w| [001 2.21]. */
static adcs_unit_t quat_step_terms(adcs_vec3_t w_BN_B, adcs_real_t dt_s, adcs_vec3_t *psi)
{
    const adcs_real_t wn = adcs_v3_norm(w_BN_B);
    const adcs_real_t half_dt = adcs_mul(dt_s, adcs_r(0.5));
    const adcs_real_t x = adcs_mul(wn, half_dt); /* rotation half-angle over the step [rad] */
    adcs_real_t sinc; /* sin(x)/x */
    if (x < adcs_r(ADCS_QUAT_SINC_SERIES_X)) {
        sinc = adcs_sub(adcs_r(1.0), adcs_div(adcs_mul(x, x), adcs_r(6.0)));
    } else {
        sinc = adcs_div(adcs_sin(x), x);
    }
    /* Psi = (T/2) sinc(x) w */
    *psi = adcs_v3_scale(w_BN_B, adcs_mul(half_dt, sinc));
    return adcs_cos(x);
}

void adcs_quat_transition(adcs_vec3_t w_BN_B, adcs_real_t dt_s, adcs_mat4_t *omega)
{
    adcs_vec3_t p;
    const adcs_unit_t c = quat_step_terms(w_BN_B, dt_s, &p);
    /* Omega = [[c I - S(Psi), Psi], [-Psi^T, c]] with S(Psi) the cross-product matrix */
    omega->m[0][0] = c;
    omega->m[0][1] = p.v[2];
    omega->m[0][2] = adcs_neg(p.v[1]);
    omega->m[1][0] = adcs_neg(p.v[2]);
    omega->m[1][1] = c;
    omega->m[1][2] = p.v[0];
    omega->m[2][0] = p.v[1];
    omega->m[2][1] = adcs_neg(p.v[0]);
    omega->m[2][2] = c;
    for (int i = 0; i < 3; ++i) {
        omega->m[i][3] = p.v[i];
        omega->m[3][i] = adcs_neg(p.v[i]);
    }
    omega->m[3][3] = c;
}

/* r = Omega(w) q, not normalised: a stage of adcs_quat_propagate_to, so that its vectors are off the stack
 * while the normalisation runs. */
ADCS_STAGE static void quat_rotate(const adcs_quat_t *q, const adcs_real_t w_BN_B[3], adcs_real_t dt_s, adcs_quat_t *r)
{
    /* Omega(w) q without forming Omega: the rows of adcs_quat_transition, the same products in the same
     * order (the matrix form adds exact zeros), so both give the same rounding. */
    const adcs_vec3_t w = {{w_BN_B[0], w_BN_B[1], w_BN_B[2]}};
    adcs_vec3_t p;
    const adcs_unit_t c = quat_step_terms(w, dt_s, &p);
    const adcs_real_t *a = q->q;
    r->q[0] = adcs_mac(p.v[0], a[3], adcs_mac(adcs_neg(p.v[1]), a[2], adcs_mac(p.v[2], a[1], adcs_mul(c, a[0]))));
    r->q[1] = adcs_mac(p.v[1], a[3], adcs_mac(p.v[0], a[2], adcs_mac(c, a[1], adcs_mul(adcs_neg(p.v[2]), a[0]))));
    r->q[2] = adcs_mac(p.v[2], a[3], adcs_mac(c, a[2], adcs_mac(adcs_neg(p.v[0]), a[1], adcs_mul(p.v[1], a[0]))));
    r->q[3] = adcs_mac(c, a[3], adcs_mac(adcs_neg(p.v[2]), a[2],
                                          adcs_mac(adcs_neg(p.v[1]), a[1], adcs_mul(adcs_neg(p.v[0]), a[0]))));
}

/* The normalisation after the step, the other stage (Omega is orthogonal: the norm only rounds). */
ADCS_STAGE static void quat_renormalize(adcs_quat_t *q)
{
    (void)adcs_quat_normalize(q, adcs_r(1.0e-3));
}

void adcs_quat_propagate_to(adcs_quat_t *q, const adcs_real_t w_BN_B[3], adcs_real_t dt_s)
{
    adcs_quat_t r;
    quat_rotate(q, w_BN_B, dt_s, &r);
    quat_renormalize(&r);
    *q = r;
}

adcs_quat_t adcs_quat_propagate(adcs_quat_t q, adcs_vec3_t w_BN_B, adcs_real_t dt_s)
{
    adcs_quat_t r = q;
    adcs_quat_propagate_to(&r, w_BN_B.v, dt_s);
    return r;
}

adcs_vec3_t adcs_quat_small_angle(adcs_quat_t q_e)
{
    const adcs_real_t two_q4 = adcs_mul(adcs_r(2.0), q_e.q[3]);
    adcs_vec3_t r;
    r.v[0] = adcs_mul(two_q4, q_e.q[0]);
    r.v[1] = adcs_mul(two_q4, q_e.q[1]);
    r.v[2] = adcs_mul(two_q4, q_e.q[2]);
    return r;
}

adcs_real_t adcs_quat_angle(adcs_quat_t q_e)
{
    adcs_vec3_t v;
    v.v[0] = q_e.q[0];
    v.v[1] = q_e.q[1];
    v.v[2] = q_e.q[2];
    return adcs_mul(adcs_r(2.0), adcs_atan2(adcs_v3_norm(v), adcs_abs(q_e.q[3])));
}
