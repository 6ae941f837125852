/**
 * @file adcs_quat.h
 * @brief Quaternions in the convention of docs/sim.md / [001 2.6-2.22]: q = [q1 q2 q3 q4], vector part first,
 *        scalar last; A(q) maps reference (N) components to body (B) components, v_B = A(q_BN) v_N.
 */
#ifndef ADCS_QUAT_H
#define ADCS_QUAT_H

#include "adcs/adcs_linalg.h"
#include "adcs/adcs_status.h"

typedef struct { adcs_unit_t q[4]; } adcs_quat_t; /**< [-] vector part q[0..2], scalar q[3] */

static inline adcs_quat_t adcs_quat_identity(void)
{
    adcs_quat_t q = {{adcs_r(0.0), adcs_r(0.0), adcs_r(0.0), adcs_r(1.0)}};
    return q;
}
/**
 * r = b (x) a on element arrays (the product of adcs_quat_mul): r may not alias a or b. Inline and by pointer
 * so that the estimators and laws can use it without a by-value copy on the stack.
 */
static inline void adcs_quat_mul_to(const adcs_real_t b[4], const adcs_real_t a[4], adcs_real_t r[4])
{
    /* [001 2.12]: q'' = M(q') q with M(q') = [[q4' q3' -q2' q1'], [-q3' q4' q1' q2'],
     *                                         [q2' -q1' q4' q3'], [-q1' -q2' -q3' q4']] */
    r[0] = adcs_add(adcs_add(adcs_mul(a[3], b[0]), adcs_mul(a[2], b[1])),
                    adcs_sub(adcs_mul(a[0], b[3]), adcs_mul(a[1], b[2])));
    r[1] = adcs_add(adcs_sub(adcs_mul(a[3], b[1]), adcs_mul(a[2], b[0])),
                    adcs_add(adcs_mul(a[0], b[2]), adcs_mul(a[1], b[3])));
    r[2] = adcs_add(adcs_sub(adcs_mul(a[1], b[0]), adcs_mul(a[0], b[1])),
                    adcs_add(adcs_mul(a[3], b[2]), adcs_mul(a[2], b[3])));
    r[3] = adcs_sub(adcs_mul(a[3], b[3]),
                    adcs_add(adcs_add(adcs_mul(a[0], b[0]), adcs_mul(a[1], b[1])), adcs_mul(a[2], b[2])));
}

/**
 * Composition q'' = q (x) q' [001 2.10, 2.12]: first rotate by q, then by q'; A(q'') = A(q') A(q).
 */
static inline adcs_quat_t adcs_quat_mul(adcs_quat_t q, adcs_quat_t qp)
{
    adcs_quat_t r = {{adcs_r(0.0), adcs_r(0.0), adcs_r(0.0), adcs_r(0.0)}}; /* every element written below */
    adcs_quat_mul_to(q.q, qp.q, r.q);
    return r;
}
/** Conjugate = inverse of a unit quaternion [001 2.13]. */
static inline adcs_quat_t adcs_quat_conj(adcs_quat_t q)
{
    adcs_quat_t r = {{adcs_neg(q.q[0]), adcs_neg(q.q[1]), adcs_neg(q.q[2]), q.q[3]}};
    return r;
}

static inline adcs_real_t adcs_quat_norm(adcs_quat_t q)
{
    return adcs_sqrt(adcs_mac(q.q[3], q.q[3], adcs_mac(q.q[2], q.q[2], adcs_mac(q.q[1], q.q[1],
                                                                               adcs_mul(q.q[0], q.q[0])))));
}

/** 1 when every element is finite. */
static inline int adcs_quat_isfinite(adcs_quat_t q)
{
    adcs_fin_t f = adcs_fin_start();
    for (int i = 0; i < 4; ++i) { f = adcs_fin_add(f, q.q[i]); }
    return adcs_fin_ok(f);
}
/**
 * Normalise q in place. When the norm is below min_norm (or not finite) q is set to identity and
 * ADCS_E_NUMERIC is returned so the caller can raise a fault instead of dividing by ~0.
 */
adcs_status_t adcs_quat_normalize(adcs_quat_t *q, adcs_real_t min_norm);
/** q * inv with the scalar part made non-negative, inv = 1/|q| computed by the caller (finite; adcs_rsqrt of |q|^2,
 *  no division in the fixed-point variant). */
adcs_quat_t adcs_quat_unit_inv(adcs_quat_t q, adcs_real_t inv);
/** Attitude matrix A(q) of [001 2.9] (q assumed unit). */
void adcs_quat_to_dcm(adcs_quat_t q, adcs_mat3_t *a);
/** Rotation of angle_rad about a unit axis, [001 2.8]. */
adcs_quat_t adcs_quat_from_axis_angle(adcs_vec3_t axis, adcs_real_t angle_rad);
/**
 * Transition matrix Omega(w) of the exact discrete kinematics [001 2.19-2.21] for a rate w_BN_B [rad/s]
 * held over dt_s [s]: q_{k+1} = Omega q_k. Uses sin(x)/x with a series below a small threshold.
 */
void adcs_quat_transition(adcs_vec3_t w_BN_B, adcs_real_t dt_s, adcs_mat4_t *omega);
/** q_{k+1} = Omega(w) q_k, then normalised (the product rounds off the unit norm). */
adcs_quat_t adcs_quat_propagate(adcs_quat_t q, adcs_vec3_t w_BN_B, adcs_real_t dt_s);
/** The same step in place, for a rate given as an array w_BN_B[3] [rad/s]. */
void adcs_quat_propagate_to(adcs_quat_t *q, const adcs_real_t w_BN_B[3], adcs_real_t dt_s);
/** adcs_quat_error by pointer: q_e = q_est^-1 (x) q_ref; q_e may not alias the inputs. */
static inline void adcs_quat_error_to(const adcs_quat_t *q_est, const adcs_quat_t *q_ref, adcs_quat_t *q_e)
{
    const adcs_real_t c[4] = {adcs_neg(q_est->q[0]), adcs_neg(q_est->q[1]), adcs_neg(q_est->q[2]), q_est->q[3]};
    adcs_quat_mul_to(c, q_ref->q, q_e->q);
}

/** Error quaternion q_e = q_est^-1 (x) q_ref [001 3.9]. */
static inline adcs_quat_t adcs_quat_error(adcs_quat_t q_est, adcs_quat_t q_ref)
{
    adcs_quat_t r = {{adcs_r(0.0), adcs_r(0.0), adcs_r(0.0), adcs_r(0.0)}}; /* every element written below */
    adcs_quat_error_to(&q_est, &q_ref, &r);
    return r;
}
/** Small-angle error vector Phi_e,i = 2 q_e,i q_e,4 [001 3.10] [rad]. */
adcs_vec3_t adcs_quat_small_angle(adcs_quat_t q_e);
/** Total rotation angle of q_e in [0, pi] [rad], 2 atan2(|q_v|, |q4|) (= 2 acos|q4|, accurate near 0). */
adcs_real_t adcs_quat_angle(adcs_quat_t q_e);

#endif /* ADCS_QUAT_H */
