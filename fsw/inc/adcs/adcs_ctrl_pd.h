/**
 * @file adcs_ctrl_pd.h
 * @brief PD-empirical attitude controller [001 3.7-3.10]:
 *        tau_c,i = 2 k_p J_i q_e,i q_e,4 + k_d J_i w_e,i,  q_e = q_est^-1 (x) q_ref,  w_e = w_ref - w_est,
 *        i.e. K_p = k_p J, K_d = k_d J with J the diagonal of the inertia [001 3.8 with the choice of 3.3.1].
 *        Stateless: the output depends only on this step's inputs.
 */
#ifndef ADCS_CTRL_PD_H
#define ADCS_CTRL_PD_H

#include "adcs/adcs_quat.h"
#include "adcs/adcs_status.h"

typedef struct {
    adcs_real_t kp;        /**< [1/s^2] proportional gain per unit inertia (thesis: 1) */
    adcs_real_t kd;        /**< [1/s] derivative gain per unit inertia (thesis: 2.5) */
    adcs_real_t J_B[3];    /**< [kg m^2] principal inertia J1, J2, J3 (diagonal of J_B) */
} adcs_ctrl_pd_params_t;

typedef struct {
    adcs_quat_t q_BN_est;  /**< [-] estimated attitude */
    adcs_vec3_t w_BN_B_est;/**< [rad/s] estimated (measured) rate */
    adcs_quat_t q_BN_ref;  /**< [-] reference attitude */
    adcs_vec3_t w_BN_B_ref;/**< [rad/s] reference rate */
} adcs_ctrl_pd_in_t;

typedef struct {
    adcs_vec3_t torque_B;  /**< [N m] commanded body torque u (before wheel limits) */
    adcs_quat_t q_err;     /**< [-] q_e = q_est^-1 (x) q_ref [001 3.9] */
    adcs_vec3_t err_B;     /**< [rad] small-angle error Phi_e,i = 2 q_e,i q_e,4 [001 3.10] */
    adcs_vec3_t w_err_B;   /**< [rad/s] w_e = w_ref - w_est */
    adcs_real_t err_angle; /**< [rad] total error angle 2 acos|q_e,4| */
} adcs_ctrl_pd_out_t;

/** Thesis defaults k_p = 1, k_d = 2.5 [001 4.1] with the given principal inertia. */
void adcs_ctrl_pd_params_default(adcs_ctrl_pd_params_t *p, const double J_B[3]);
/** ADCS_OK when kp, kd are finite in [0, 1e3] and every J_i is finite and in (0, 1e6]. */
adcs_status_t adcs_ctrl_pd_params_validate(const adcs_ctrl_pd_params_t *p);
adcs_status_t adcs_ctrl_pd_step(const adcs_ctrl_pd_params_t *p, const adcs_ctrl_pd_in_t *in,
                                adcs_ctrl_pd_out_t *out);

#endif /* ADCS_CTRL_PD_H */
