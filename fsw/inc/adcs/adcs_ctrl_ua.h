/**
 * @file adcs_ctrl_ua.h
 * @brief Underactuated attitude control with one body axis without torque [001 3.3.3]: desired rates on the
 *        two actuated axes from Horri-Palmer (3.40/3.41), the proposed CNBQ law (3.43-3.49) with
 *        k_D = k'_D sign(q3) sign(q4) (3.44), or the hybrid switch of [001 4.6]; then the rate loop (3.50)
 *        u = J (-K (w - w_d) + w_d') with K = diag(K_a, K_b, 0).
 *
 * Axes: the thesis takes the failed axis as 3. For a failed axis f the law runs on the cyclic relabelling
 * (1, 2, 3) -> (f+1, f+2, f) mod 3, an even permutation, so the kinematics (3.38) keep their form.
 * Attitude: q is the body attitude relative to the reference, q_BR = conj(q_est^-1 (x) q_ref), taken in the
 * hemisphere q4 >= 0 (shortest rotation; then sign(q4) = +1 except at q4 = 0). The reference rate must be
 * zero (the laws regulate to a fixed attitude); the rate loop uses w_est - w_ref.
 *
 * Laws implemented (n = q1^2 + q2^2, guarded below by den_min; sat(x, a) of (3.42)):
 *   HORRI_PALMER (3.41): w_d1 = -k q1 + g sat(q2 q3/n, a1),  w_d2 = -k q2 - g sat(q1 q3/n, a2)
 *   CNBQ (3.49 as printed): w_d1 = HP_1 + (g k_D/2) sat(q1 q3/n, a3),  w_d2 = HP_2 + (g k_D/2) sat(q2 q3/n, a4)
 *        with a3 = a2, a4 = a1 by default: the printed (3.49) bounds the k_D term of w_d1 by a2 and that of
 *        w_d2 by a1 (swapped against the g terms) and puts g/2 outside the saturation, whereas substituting
 *        q3' = -(g/2) q3 into the saturated (3.45) gives -k_D sat(-(g/2) q1 q3/n, a3). With a1 = a2 = 0.04
 *        [001 4.4] the swap has no numerical effect; a3, a4 are parameters.
 *   HYBRID [001 4.6]: CNBQ with k'_D until the first step with |1 - q4| <= hybrid_eps, then k_D = 0
 *        (latched until the law is reset).
 *   saturate = 0 gives the unsaturated (3.40) / (3.48) instead.
 * w_d' is the backward difference of w_d over one period (zero on the first step after a reset).
 */
#ifndef ADCS_CTRL_UA_H
#define ADCS_CTRL_UA_H

#include <stdint.h>

#include "adcs/adcs_quat.h"
#include "adcs/adcs_status.h"

/* cppcheck-suppress misra-c2012-2.4 ; interface enumeration, docs/deviations.md */
typedef enum {
    ADCS_UA_LAW_HORRI_PALMER = 0, /**< (3.41), k_D = 0 */
    ADCS_UA_LAW_CNBQ = 1,         /**< proposed law (3.49) */
    ADCS_UA_LAW_HYBRID = 2        /**< (3.49) with k_D switched to 0 per [001 4.6] */
} adcs_ua_law_t;

typedef struct {
    int32_t law;            /**< [-] adcs_ua_law_t */
    int32_t saturate;       /**< [-] 1 = saturated forms (3.41)/(3.49), 0 = (3.40)/(3.48) */
    adcs_real_t k;          /**< [1/s] gain k (0.4) */
    adcs_real_t g;          /**< [1/s] gain g (1.2) */
    adcs_real_t a[4];       /**< [-] saturation bounds a1..a4 (0.04; a3 = a2, a4 = a1 as printed in 3.49) */
    adcs_real_t kD_prime;   /**< [-] k'_D of (3.44) (0.5) */
    adcs_real_t hybrid_eps; /**< [-] switch threshold on |1 - q4| of [001 4.6] (1e-4) */
    adcs_real_t K_rate[2];  /**< [1/s] rate-loop gains of the two actuated axes (10, 10); failed axis 0 */
    adcs_real_t den_min;    /**< [-] lower bound of q1^2 + q2^2 in the ratios (1e-12) */
    adcs_real_t J_B[3];     /**< [kg m^2] principal inertia */
    adcs_torque_t u_max_Nm; /**< [N m] per-axis torque saturation (2e-3) */
    adcs_real_t dt_s;       /**< [s] controller period (0.01) */
} adcs_ctrl_ua_params_t;

typedef struct {
    adcs_vec3_t w_d_prev;   /**< [rad/s] desired rate of the previous step (body axes) */
    int32_t have_prev;      /**< [-] 1 when w_d_prev is valid */
    int32_t switched;       /**< [-] hybrid: 1 once |1 - q4| <= hybrid_eps was reached */
    int32_t sat_count;      /**< [-] steps with a torque axis clamped, cumulative (saturating) */
} adcs_ctrl_ua_state_t;

typedef struct {
    adcs_quat_t q_BN_est;   /**< [-] estimated attitude */
    adcs_vec3_t w_BN_B_est; /**< [rad/s] estimated rate */
    adcs_quat_t q_BN_ref;   /**< [-] reference attitude */
    adcs_vec3_t w_BN_B_ref; /**< [rad/s] reference rate (expected zero) */
    int32_t failed_axis;    /**< [-] body axis without torque, 0..2 */
} adcs_ctrl_ua_in_t;

typedef struct {
    adcs_vec3_t torque_B;       /**< [N m] commanded torque (failed axis exactly 0), after the clamp */
    adcs_vec3_t torque_unsat_B; /**< [N m] (3.50) before the clamp */
    adcs_vec3_t w_d_B;          /**< [rad/s] desired rates (failed axis 0) */
    adcs_quat_t q_BR;           /**< [-] relative attitude used (hemisphere q4 >= 0), body axis order */
    adcs_real_t kD;             /**< [-] k_D used this step */
    int32_t saturated;          /**< [-] axes clamped this step */
} adcs_ctrl_ua_out_t;

/** [001 4.4]: CNBQ, saturated, a = 0.04, k = 0.4, g = 1.2, k'_D = 0.5, K = (10, 10), u_max = 2 mNm. */
void adcs_ctrl_ua_params_default(adcs_ctrl_ua_params_t *p, const double J_B[3], double dt_s);
adcs_status_t adcs_ctrl_ua_params_validate(const adcs_ctrl_ua_params_t *p);
/** Clear the derivative memory, the hybrid latch and the counters. */
void adcs_ctrl_ua_init(adcs_ctrl_ua_state_t *s);
/** Clear the derivative memory and the hybrid latch (on (re)selection); keep the counters. */
void adcs_ctrl_ua_reset(adcs_ctrl_ua_state_t *s);
/**
 * Desired rates of the law alone, in the thesis labelling: q = (q1, q2, q3, q4) with 3 the failed axis;
 * writes w_d1, w_d2. kD is the k_D to use (0 for Horri-Palmer).
 */
void adcs_ctrl_ua_desired_rates(const adcs_ctrl_ua_params_t *p, const adcs_real_t q[4], adcs_real_t kD,
                                adcs_real_t *w_d1, adcs_real_t *w_d2);
adcs_status_t adcs_ctrl_ua_step(const adcs_ctrl_ua_params_t *p, adcs_ctrl_ua_state_t *s, const adcs_ctrl_ua_in_t *in,
                                adcs_ctrl_ua_out_t *out);

#endif /* ADCS_CTRL_UA_H */
