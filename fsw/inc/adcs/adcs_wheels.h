/**
 * @file adcs_wheels.h
 * @brief Reaction-wheel allocation and limits: body torque -> motor torques of up to ADCS_WHEELS_MAX
 *        wheels, per-wheel torque clip, momentum-limit refusal, saturation counters, wheel exclusion.
 *
 * Sign: a motor torque tau_j along spin axis a_j changes the wheel momentum by hdot_j = tau_j and puts
 * -tau_j a_j on the body (u = -hdot, SPEC §3). With A = [a_1 .. a_N] (enabled wheels only), the body
 * torque is u = -A tau, so the allocation is tau = -pinv(A) u.
 *
 * The allocation matrix W (tau = -W u, 4x3, W = pinv(A) or its damped least-squares form) depends only on the
 * geometry and on the set of enabled wheels: it is computed once per enabled set and cached in the state
 * (rebuilt by the first step whose enabled set differs, e.g. after FDIR excluded a wheel). The cache belongs to
 * the axes and limits of the params it was built with: after changing axis_B, torque_max_Nm, h_max_Nms or
 * dt_s of a running state, call adcs_wheels_init or adcs_wheels_prepare again.
 */
#ifndef ADCS_WHEELS_H
#define ADCS_WHEELS_H

#include <stdint.h>

#include "adcs/adcs_linalg.h"
#include "adcs/adcs_status.h"

#define ADCS_WHEELS_MAX 4
#define ADCS_WHEELS_NO_CACHE 0xFFFFFFFFU /**< cache_mask of a state whose allocation cache is empty */

typedef struct {
    int32_t n_wheels;                       /**< [-] wheels installed, 1..ADCS_WHEELS_MAX */
    adcs_vec3_t axis_B[ADCS_WHEELS_MAX];    /**< [-] unit spin axis of each wheel, body frame */
    int32_t enabled[ADCS_WHEELS_MAX];       /**< [-] 1 = wheel usable (configuration), 0 = excluded */
    adcs_torque_t torque_max_Nm;            /**< [N m] per-wheel motor torque limit (RW-0.03: 2e-3) */
    adcs_torque_t h_max_Nms;                /**< [N m s] per-wheel momentum limit (RW-0.03: 30e-3) */
    adcs_real_t dt_s;                       /**< [s] command hold time (the FSW period) */
} adcs_wheels_params_t;

typedef struct {
    int32_t torque_clip_count;    /**< [-] wheel-steps clipped to torque_max, cumulative (saturating) */
    int32_t momentum_limit_count; /**< [-] wheel-steps limited by h_max, cumulative (saturating) */
    int32_t rank_deficient_count; /**< [-] steps where the enabled axes did not span 3-D, cumulative */
    /* Allocation cache (adcs_wheels_prepare; read by adcs_wheels_step). */
    uint32_t cache_mask;          /**< [-] enabled set the cache holds, bit j = wheel j; ADCS_WHEELS_NO_CACHE */
    int32_t cache_rank_deficient; /**< [-] 1 = W is the damped least-squares allocation */
    adcs_real_t W[ADCS_WHEELS_MAX][3]; /**< [-] tau = -W u: pinv(A) (damped if rank deficient), 0 rows excluded */
    adcs_torque_t h_safe_Nms;     /**< [N m s] |h| <= this: no in-range torque can reach h_max within dt */
} adcs_wheels_state_t;

typedef struct {
    adcs_vec3_t torque_B;                   /**< [N m] desired body torque u */
    adcs_torque_t h_Nms[ADCS_WHEELS_MAX];   /**< [N m s] measured wheel momentum along each axis */
    int32_t enabled[ADCS_WHEELS_MAX];       /**< [-] 1 = usable this step (ANDed with the configuration) */
} adcs_wheels_in_t;

typedef struct {
    adcs_torque_t torque_Nm[ADCS_WHEELS_MAX]; /**< [N m] motor torque per wheel after limits (0 excluded) */
    int32_t enabled[ADCS_WHEELS_MAX];         /**< [-] 1 = commanded, 0 = excluded (torque exactly 0) */
    adcs_vec3_t torque_B_achieved;            /**< [N m] body torque -A tau after limits */
    int32_t clipped;                          /**< [-] wheels clipped to torque_max this step */
    int32_t momentum_limited;                 /**< [-] wheels limited by h_max this step */
    int32_t rank_deficient;                   /**< [-] 1 = enabled axes did not span 3-D (least squares) */
} adcs_wheels_out_t;

/** n wheels on the first n body axes (n <= 3), all enabled, the RW-0.03 limits. */
void adcs_wheels_params_default(adcs_wheels_params_t *p, double dt_s);
/** ADCS_OK when n is 1..4, the axes of installed wheels are finite and unit within 1e-4, the limits are
 *  finite and positive, dt > 0 and every enabled flag is 0 or 1. */
adcs_status_t adcs_wheels_params_validate(const adcs_wheels_params_t *p);
/** Zero the counters and empty the allocation cache (the next step builds it). */
void adcs_wheels_init(adcs_wheels_state_t *s);
/**
 * Build the allocation cache for the wheels enabled by p and by enabled[] (the in->enabled flags the next
 * steps will pass), so that the first step costs no more than the others. Optional: a step whose enabled set
 * differs from the cached one rebuilds it. Counters are not touched.
 * @return ADCS_E_NULL for a NULL argument, else ADCS_OK.
 */
adcs_status_t adcs_wheels_prepare(const adcs_wheels_params_t *p, adcs_wheels_state_t *s,
                                  const int32_t enabled[ADCS_WHEELS_MAX]);
adcs_status_t adcs_wheels_step(const adcs_wheels_params_t *p, adcs_wheels_state_t *s, const adcs_wheels_in_t *in,
                               adcs_wheels_out_t *out);

#endif /* ADCS_WHEELS_H */
