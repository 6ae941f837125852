/**
 * @file adcs_wheels.h
 * @brief Reaction-wheel allocation and limits: body torque -> motor torques of up to ADCS_WHEELS_MAX
 *        wheels, per-wheel torque and momentum limits (two modes), saturation counters, wheel exclusion.
 *
 * Sign: a motor torque tau_j along spin axis a_j changes the wheel momentum by hdot_j = tau_j and puts
 * -tau_j a_j on the body (u = -hdot, docs/sim.md). With A = [a_1 .. a_N] (enabled wheels only), the body
 * torque is u = -A tau, so the allocation is tau = -pinv(A) u.
 *
 * The allocation matrix W (tau = -W u, 4x3, W = pinv(A) or its damped least-squares form) depends only on the
 * geometry and on the set of enabled wheels: it is computed once per enabled set and cached in the state
 * (rebuilt by the first step whose enabled set differs, e.g. after FDIR excluded a wheel). The cache belongs to
 * the axes and limits of the params it was built with: after changing axis_B, torque_max_Nm, h_max_Nms or
 * dt_s of a running state, call adcs_wheels_init or adcs_wheels_prepare again.
 *
 * Limits, per wheel j (tmax_j, hmax_j its own), on tau0 = -W u (the minimum-norm allocation):
 *  - ADCS_WHEELS_LIMIT_CLIP (the thesis): each wheel alone, tau_j = clip(tau0_j, +-tmax_j), then the part that
 *    would take |h_j + tau_j dt| past hmax_j is refused (a wheel beyond it may only be commanded back). The
 *    body torque -A tau generally leaves the direction of u.
 *  - ADCS_WHEELS_LIMIT_SCALE: the direction of u is kept. Bounds lo_j = min(0, max(-tmax_j, (-hmax_j - h_j)/dt)),
 *    hi_j = max(0, min(tmax_j, (hmax_j - h_j)/dt)) always contain 0. If every tau0_j is within them, tau = tau0.
 *    Else, when the enabled set has a one-dimensional null space (4 enabled wheels spanning 3-D; the unit
 *    vector nv with A nv = 0, built with the cache, its largest-magnitude element positive), the largest
 *    s in [0, 1] for which some alpha keeps lo_j <= s tau0_j + alpha nv_j <= hi_j for every enabled j
 *    (s = 1 when feasible, else bisection on s, exactly 24 halvings; feasible = the per-wheel alpha intervals
 *    intersect), alpha = the feasible value closest to 0, tau = s tau0 + alpha nv: the body gets s u (A nv = 0),
 *    u itself whenever the null space can absorb the excess. Otherwise s = min over the wheels out of bounds
 *    of hi_j / tau0_j or lo_j / tau0_j (closed form), tau = s tau0: the body gets s u. Each tau_j is finally
 *    clamped into [lo_j, hi_j] (rounding of s tau0_j + alpha nv_j never exceeds a limit).
 *    Counters: torque_clip_count + the wheels with |tau0_j| > tmax_j; momentum_limit_count + the wheels whose
 *    momentum room was the bound tau0_j crossed (that bound tighter than tmax_j).
 *  In both modes a wheel with |h_j| <= h_safe_j = hmax_j - 2 tmax_j dt and |tau0_j| <= tmax_j is not limited,
 *  which is the only test a nominal step runs.
 *
 * ADCS_WHEELS_MAX stays 4: 6 wheels would change the LCM messages (wheel_cmd_t, wheel_tach_t,
 * fsw_telemetry_t carry 4 per wheel) and grow the FSW state (W, per-wheel limits, FDIR) past its 4 KiB budget.
 */
#ifndef ADCS_WHEELS_H
#define ADCS_WHEELS_H

#include <stdint.h>

#include "adcs/adcs_linalg.h"
#include "adcs/adcs_status.h"

#define ADCS_WHEELS_MAX 4
#define ADCS_WHEELS_NO_CACHE 0xFFFFFFFFU /**< cache_mask of a state whose allocation cache is empty */
#define ADCS_WHEELS_LIMIT_CLIP 0  /**< limit_mode: per-wheel clip, then momentum refusal (the thesis) */
#define ADCS_WHEELS_LIMIT_SCALE 1 /**< limit_mode: scale the request (null-space shift first), direction kept */

typedef struct {
    int32_t n_wheels;                       /**< [-] wheels installed, 1..ADCS_WHEELS_MAX */
    adcs_vec3_t axis_B[ADCS_WHEELS_MAX];    /**< [-] unit spin axis of each wheel, body frame */
    int32_t enabled[ADCS_WHEELS_MAX];       /**< [-] 1 = wheel usable (configuration), 0 = excluded */
    adcs_torque_t torque_max_Nm[ADCS_WHEELS_MAX]; /**< [N m] motor torque limit of each wheel (RW-0.03: 2e-3) */
    adcs_torque_t h_max_Nms[ADCS_WHEELS_MAX];     /**< [N m s] momentum limit of each wheel (RW-0.03: 30e-3) */
    int32_t limit_mode;                     /**< [-] ADCS_WHEELS_LIMIT_CLIP or ADCS_WHEELS_LIMIT_SCALE */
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
    adcs_torque_t h_safe_Nms[ADCS_WHEELS_MAX]; /**< [N m s] |h_j| <= this: no torque within +-tmax_j reaches
                                                    hmax_j within dt (-1: no |h| qualifies) */
    int32_t cache_null;           /**< [-] 1 = the enabled set has a one-dimensional null space (nv valid) */
    adcs_unit_t nv[ADCS_WHEELS_MAX];     /**< [-] unit null vector of A (A nv = 0), 0 for excluded wheels */
    adcs_real_t nv_inv[ADCS_WHEELS_MAX]; /**< [-] 1 / nv_j, 0 where |nv_j| < 1e-3 (that wheel cannot shift) */
} adcs_wheels_state_t;

typedef struct {
    adcs_vec3_t torque_B;                   /**< [N m] desired body torque u */
    adcs_torque_t h_Nms[ADCS_WHEELS_MAX];   /**< [N m s] measured wheel momentum along each axis */
    int32_t enabled[ADCS_WHEELS_MAX];       /**< [-] 1 = usable this step (ANDed with the configuration) */
} adcs_wheels_in_t;

/** LIMIT_SCALE's request and bounds per wheel (adcs_wheels_out_t.box: a work area in the output, which the FSW
 *  keeps in its state, rather than on the stack of the step). */
typedef struct {
    adcs_torque_t t0[ADCS_WHEELS_MAX]; /**< [N m] tau0 = -W u (0 for excluded wheels) */
    adcs_torque_t lo[ADCS_WHEELS_MAX]; /**< [N m] lower bound, <= 0 */
    adcs_torque_t hi[ADCS_WHEELS_MAX]; /**< [N m] upper bound, >= 0 */
} adcs_wheels_box_t;

typedef struct {
    adcs_torque_t torque_Nm[ADCS_WHEELS_MAX]; /**< [N m] motor torque per wheel after limits (0 excluded) */
    int32_t enabled[ADCS_WHEELS_MAX];         /**< [-] 1 = commanded, 0 = excluded (torque exactly 0) */
    adcs_vec3_t torque_B_achieved;            /**< [N m] body torque -A tau after limits */
    int32_t clipped;                          /**< [-] wheels whose torque exceeded torque_max this step */
    int32_t momentum_limited;                 /**< [-] wheels limited by h_max this step */
    int32_t rank_deficient;                   /**< [-] 1 = enabled axes did not span 3-D (least squares) */
    adcs_wheels_box_t box;                    /**< LIMIT_SCALE: tau0 and the bounds of this step (written in that
                                                   mode only; bounds of a wheel that needed none: +-tmax) */
} adcs_wheels_out_t;

/** 3 wheels on the body axes, the RW-0.03 limits on every slot, LIMIT_CLIP. */
void adcs_wheels_params_default(adcs_wheels_params_t *p, double dt_s);
/** ADCS_OK when n is 1..4, the axes of installed wheels are finite and unit within 1e-4, every limit is finite
 *  (torque_max in [1e-9, 10] N m, h_max in [1e-9, 1000] N m s), dt in [1e-6, 10] s, every enabled flag is 0 or
 *  1 and limit_mode is CLIP or SCALE. */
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
