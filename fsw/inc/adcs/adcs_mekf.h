/**
 * @file adcs_mekf.h
 * @brief Multiplicative EKF (Markley; Markley & Crassidis 2014, ch. 6-7) with a model-based rate, and a gyro
 *        option. Equations, Jacobian and defaults: docs/mekf.md.
 *
 * The attitude is carried by a reference quaternion q_BN; the filter estimates a 6-element error state:
 *  - model form (no gyro):   dx = [dtheta (3, body, small-angle attitude error), dw (3, body rate error)],
 *    the rate propagated with Euler's equation [001 2.28] J w' = -w x (J w + h) + u driven by the torque u
 *    the wheels were told to put on the body over the last period (after the wheel limits) and the measured
 *    wheel momentum h; process noise from an unmodelled disturbance torque (white, level sigma_tau).
 *  - gyro form (the classic six-state MEKF): dx = [dtheta (3), db (3, gyro bias error)], the attitude
 *    propagated with the bias-corrected gyro rate w = w_gyro - b, Farrenkopf process noise from the gyro's
 *    angle random walk and bias random walk.
 * Truth and estimate are related by q_true = q_est (x) dq(dtheta), i.e. A(q_true) = A(dq) A(q_est): the error
 * is a rotation in body axes after the estimate (product order of docs/sim.md). Each star-tracker sample updates
 * attitude and rate (Joseph form, P symmetrised), then the correction is moved into q_est (multiplicatively),
 * w_est / b_est (additively) and the error state is reset to zero. The innovation is gated (NIS against
 * gate_nis, counters, re-initialisation after max_consecutive_rejects); without a sample the filter propagates.
 * No heap, bounded loops; the two 6x6 scratch matrices and the step's process noise live in the state (no
 * large stack frames, no 6x6 copies on the stack).
 */
#ifndef ADCS_MEKF_H
#define ADCS_MEKF_H

#include <stdint.h>

#include "adcs/adcs_quat.h"
#include "adcs/adcs_status.h"

#define ADCS_MEKF_N 6 /**< error-state dimension (both forms) */
#define ADCS_MEKF_NQ 21 /**< entries of a packed upper triangle of a symmetric 6x6 matrix (row by row) */

typedef struct { adcs_cov_t m[ADCS_MEKF_N][ADCS_MEKF_N]; } adcs_mat6_t; /**< 6x6, m[row][col] */

/** Parameters (validated by adcs_mekf_params_validate). dt_s, J_B and use_gyro are set by the FSW.
 * The filter derives Q_d and R from dt_s, J_inv, use_gyro and the noise entries when it (re-)initialises
 * from a sample: change them only before the first step or together with adcs_mekf_reset.
 * R, the squared noise densities and the initial bias variance are covariance class (adcs_cov_t, stored
 * scaled by 2^24 in the fix build; docs/fixed-point.md); set them with adcs_cov_r / adcs_mekf_noise_sq. */
typedef struct {
    adcs_real_t dt_s;                 /**< [s] propagation step (the FSW period) */
    adcs_real_t J_B[3][3];            /**< [kg m^2] inertia used by Euler's equation (the FSW's) */
    adcs_real_t J_inv[3][3];          /**< [1/(kg m^2)] its inverse (derived by the FSW at init) */
    int32_t use_gyro;                 /**< [-] 0 = model form, 1 = gyro form */
    adcs_cov_t sigma_torque_sq;       /**< [N^2 m^2 s] disturbance-torque noise density squared (model form) */
    adcs_cov_t R_att[3];              /**< [rad^2] star-tracker attitude noise variance per body axis */
    adcs_cov_t R_rate[3];             /**< [(rad/s)^2] star-tracker rate noise variance per body axis */
    adcs_cov_t gyro_arw_sq;           /**< [rad^2/s] gyro angle random walk squared (gyro form) */
    adcs_cov_t gyro_rrw_sq;           /**< [rad^2/s^3] gyro bias (rate) random walk squared (gyro form) */
    adcs_cov_t gyro_bias0_var;        /**< [(rad/s)^2] initial bias variance (gyro form) */
    adcs_real_t gate_nis;             /**< [-] reject a sample when nu^T S^-1 nu exceeds this */
    int32_t max_consecutive_rejects;  /**< [-] re-initialise from the sample after this many rejects */
} adcs_mekf_params_t;

/** Internal state (the scratch matrices carry nothing between steps). */
typedef struct {
    adcs_quat_t q_BN;            /**< [-] reference quaternion (the attitude estimate), unit */
    adcs_vec3_t w_BN_B;          /**< [rad/s] rate estimate (model form) / last bias-corrected gyro rate */
    adcs_vec3_t bias;            /**< [rad/s] gyro bias estimate (gyro form) */
    adcs_vec3_t h_prev_B;        /**< [N m s] wheel momentum (body) at the previous step */
    adcs_vec3_t w_gyro_prev;     /**< [rad/s] gyro sample of the previous step */
    adcs_mat6_t P;               /**< error-state covariance (exactly symmetric) */
    adcs_cov_t q_d[ADCS_MEKF_NQ];/**< process noise of one step Q_d, packed upper triangle (set at (re-)init) */
    adcs_cov_t r_diag[ADCS_MEKF_N]; /**< measurement noise R (diagonal; set at (re-)init) */
    adcs_cov_t min_pivot;        /**< Cholesky pivot floor of S, 1e-2 min(R) (set at (re-)init) */
    adcs_mat6_t work_a;          /**< scratch: F, then Phi P (propagation); Cholesky factor, then I - K H (update) */
    adcs_mat6_t work_b;          /**< scratch: RK4 stages, mean rate / momentum, then Phi (propagation); K (update) */
    int32_t initialized;         /**< [-] 1 after the first valid sample */
    int32_t consecutive_rejects; /**< [-] gate rejects since the last accepted update */
    int32_t reject_count;        /**< [-] gate rejects, cumulative (saturating) */
    int32_t reinit_count;        /**< [-] re-initialisations, cumulative */
    int32_t update_count;        /**< [-] accepted updates, cumulative */
} adcs_mekf_state_t;

/** Inputs of one step. */
typedef struct {
    adcs_vec3_t u_B;        /**< [N m] body torque applied over the last period (after the wheel limits) */
    adcs_vec3_t h_B;        /**< [N m s] measured wheel momentum, body frame, this step */
    adcs_vec3_t w_gyro;     /**< [rad/s] gyro rate this step (gyro form) */
    int32_t gyro_valid;     /**< [-] 1 = w_gyro accepted this step (else the previous sample is held) */
    adcs_quat_t q_BN_meas;  /**< [-] star-tracker attitude (used when meas_new) */
    adcs_vec3_t w_BN_B_meas;/**< [rad/s] star-tracker rate (used when meas_new) */
    int32_t meas_new;       /**< [-] 1 = a new validated star-tracker sample arrived this step */
} adcs_mekf_in_t;

/** Outputs of one step. */
typedef struct {
    adcs_quat_t q_BN;                 /**< [-] attitude estimate */
    adcs_vec3_t w_BN_B;               /**< [rad/s] rate estimate (model) or w_gyro - b (gyro form) */
    adcs_vec3_t bias;                 /**< [rad/s] gyro bias estimate (0 in the model form) */
    adcs_cov_t P_diag[ADCS_MEKF_N];   /**< covariance diagonal [rad^2, (rad/s)^2] */
    adcs_real_t nis;                  /**< [-] NIS of this step's sample, 6 dof (0 if none) */
    int32_t gated;                    /**< [-] 1 = this step's sample went through the gate: nis is its NIS */
    int32_t updated;                  /**< [-] 1 = sample fused */
    int32_t rejected;                 /**< [-] 1 = sample rejected by the gate */
    int32_t reinitialized;            /**< [-] 1 = (re-)initialised from the sample */
    int32_t diverged;                 /**< [-] 1 = numeric guard tripped: filter reset */
} adcs_mekf_out_t;

/** Defaults (docs/mekf.md): S3S noise as 1-sigma, sigma_tau = 1e-5 N m s^0.5, gate 22.46 (chi2 6 dof 99.9 %). */
void adcs_mekf_params_default(adcs_mekf_params_t *p, double dt_s);
adcs_status_t adcs_mekf_params_validate(const adcs_mekf_params_t *p);
/** Table entry for a noise density / 1-sigma given as a double: sigma * sigma in double, rounded once to the
 * covariance class (init / table time only); the same value as the table image's squared entry in every variant. */
adcs_cov_t adcs_mekf_noise_sq(double sigma);
/** Back to "not initialised"; counters kept. */
void adcs_mekf_reset(adcs_mekf_state_t *s);
/** Zero the whole state including counters. */
void adcs_mekf_init(adcs_mekf_state_t *s);
/** One FSW step: propagate over the last period, then fuse (or initialise from) a new sample. */
adcs_status_t adcs_mekf_step(const adcs_mekf_params_t *p, adcs_mekf_state_t *s, const adcs_mekf_in_t *in,
                             adcs_mekf_out_t *out);

/** Linearised error dynamics F (docs/mekf.md), exported for the finite-difference test. */
void adcs_mekf_jacobian(const adcs_mekf_params_t *p, adcs_vec3_t w_B, adcs_vec3_t h_B, adcs_mat6_t *f);
/** Right-hand side of Euler's equation w' = J^-1 (u - w x (J w + h)) [rad/s^2]. */
adcs_vec3_t adcs_mekf_wdot(const adcs_mekf_params_t *p, adcs_vec3_t w_B, adcs_vec3_t h_B, adcs_vec3_t u_B);
/** Attitude residual dtheta with A(q_meas) = A(dq(dtheta)) A(q_est): 2 sign(dq4) dq_v, dq = q_est^-1 (x) q_meas. */
adcs_vec3_t adcs_mekf_residual(adcs_quat_t q_est, adcs_quat_t q_meas);
/** The multiplicative reset q (x) dq(dtheta), dq = [dtheta/2, 1] normalised. */
adcs_quat_t adcs_mekf_apply(adcs_quat_t q, adcs_vec3_t dtheta);

#endif /* ADCS_MEKF_H */
