/**
 * @file adcs_ekf.h
 * @brief The quaternion EKF of [001 2.31-2.41, 3.2.1]: state x = q_BN (4), input w_BN_B from the star
 *        tracker, measurement y = q_BN with h = I4, F = Omega(w) [001 2.20], L = H = M = I4, Joseph-form
 *        covariance [001 2.40], Q and R of [001 4.1, 4.2] by default.
 *
 * Two forms (docs/ekf.md):
 *  - ADCS_EKF_FORM_TANGENT (default): after every normalisation of q the covariance is mapped through the
 *    Jacobian of the normalisation, P <- N P N^T with N = (I - q q^T)/|q| (q the normalised result), so P
 *    keeps no variance along q (the unit-norm direction the state cannot move in); the innovation gate
 *    uses the tangent part T^T nu of the innovation with T = Xi(q) (4x3, orthonormal, orthogonal to q).
 *  - ADCS_EKF_FORM_AS_PUBLISHED: the literal filter; q is normalised but P is not told, and the gate uses
 *    the full 4-element innovation.
 * Both: measurement sign aligned to the estimate (q and -q are the same attitude), covariance exactly
 * symmetric after every step (each entry computed once per pair), innovation gate with a reject counter
 * and re-initialisation after max_consecutive_rejects consecutive rejects, initialisation from the first
 * valid measurement.
 */
#ifndef ADCS_EKF_H
#define ADCS_EKF_H

#include <stdint.h>

#include "adcs/adcs_quat.h"
#include "adcs/adcs_status.h"

/* cppcheck-suppress misra-c2012-2.4 ; interface enumeration, docs/deviations.md */
typedef enum {
    ADCS_EKF_FORM_TANGENT = 0,     /**< default: covariance kept consistent with |q| = 1 */
    ADCS_EKF_FORM_AS_PUBLISHED = 1 /**< literal [001 3.2.1]: q normalised, P not adjusted */
} adcs_ekf_form_t;

/** Parameters (validated by adcs_ekf_params_validate before use). */
typedef struct {
    adcs_cov_t Q_diag[4];            /**< [-^2] process noise per step, [001 4.1] */
    adcs_cov_t R_diag[4];            /**< [-^2] measurement noise, [001 4.2] */
    adcs_cov_t P0_diag[4];           /**< [-^2] covariance at (re-)initialisation */
    adcs_real_t dt_s;                /**< [s] propagation step (the FSW period) */
    adcs_real_t gate_nis;            /**< [-] innovation gate: reject when nu^T S^-1 nu exceeds this */
    int32_t max_consecutive_rejects; /**< [-] re-initialise from the measurement after this many rejects */
    int32_t form;                    /**< [-] adcs_ekf_form_t */
} adcs_ekf_params_t;

/** Internal state. */
typedef struct {
    adcs_quat_t q_BN;            /**< [-] estimate, unit, q4 >= 0 */
    adcs_mat4_t P;               /**< [-^2] covariance of q_BN */
    int32_t initialized;         /**< [-] 1 after the first valid measurement */
    int32_t consecutive_rejects; /**< [-] gate rejects since the last accepted update */
    int32_t reject_count;        /**< [-] gate rejects, cumulative (saturating) */
    int32_t reinit_count;        /**< [-] re-initialisations (gate lock-out or divergence), cumulative */
    int32_t update_count;        /**< [-] accepted measurement updates, cumulative */
} adcs_ekf_state_t;

/** Inputs of one step. */
typedef struct {
    adcs_vec3_t w_BN_B;    /**< [rad/s] measured body rate, held since the last star-tracker sample */
    adcs_quat_t q_BN_meas; /**< [-] measured attitude (used only when meas_new is 1) */
    int32_t meas_new;      /**< [-] 1 = a new, validated star-tracker sample arrived this step */
} adcs_ekf_in_t;

/** Outputs of one step. */
typedef struct {
    adcs_quat_t q_BN;       /**< [-] estimate after this step */
    adcs_cov_t P_diag[4];   /**< [-^2] covariance diagonal */
    adcs_real_t nis;        /**< [-] normalised innovation squared of this step's sample (0 if none); 3 dof
                                 (tangent form: nu_t^T S_t^-1 nu_t), 4 dof (as published: nu^T S^-1 nu) */
    int32_t gated;          /**< [-] 1 = this step's sample went through the gate: nis is its NIS */
    int32_t updated;        /**< [-] 1 = measurement fused this step */
    int32_t rejected;       /**< [-] 1 = measurement rejected by the gate this step */
    int32_t reinitialized;  /**< [-] 1 = (re-)initialised from the measurement this step */
    int32_t diverged;       /**< [-] 1 = state or covariance became invalid: filter reset, waits for data */
} adcs_ekf_out_t;

/** Defaults of [001 4.1, 4.2] (P0 = R, gate 18.47 = chi-square 4 dof at 99.9 %, 10 rejects), form TANGENT. */
void adcs_ekf_params_default(adcs_ekf_params_t *p, double dt_s);
/** ADCS_OK when every entry is finite and in range (Q >= 0, R > 0, P0 > 0, dt > 0, gate > 0, ...). */
adcs_status_t adcs_ekf_params_validate(const adcs_ekf_params_t *p);
/** Back to "not initialised"; counters are kept. */
void adcs_ekf_reset(adcs_ekf_state_t *s);
/** Zero the whole state including counters. */
void adcs_ekf_init(adcs_ekf_state_t *s);
/**
 * One FSW step: propagate with the held rate; if a new sample arrived, gate and update (or initialise
 * from it when not yet initialised). Before initialisation it only waits (q_BN = identity in the output).
 */
adcs_status_t adcs_ekf_step(const adcs_ekf_params_t *p, adcs_ekf_state_t *s, const adcs_ekf_in_t *in,
                            adcs_ekf_out_t *out);

#endif /* ADCS_EKF_H */
