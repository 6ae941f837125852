/**
 * @file adcs_ctrl_robust.h
 * @brief Robust H-infinity PD-type [001 3.11-3.12] and PID-type [001 3.20] state-feedback attitude laws
 *        (Ikeda, Kida and Nagashio, as used in [001 3.3.2]), with explicit per-axis torque saturation and an
 *        anti-windup integrator.
 *
 *   PD-type  (3.11): u = -(1/b2) (K(q_e) q_e + K_d1 w_e)
 *            (3.12): K(q_e) = (q_4e I - S(q_e)) K_p1 + k_p2 (1 - q_4e) I
 *   PID-type (3.20): u = -(1/b2) (K(q_e) q_e + K_d1 w_e) - k_i eta,
 *                    eta' = q_e + (b2 / (2 b1)) [(2 - q_4e) I - S(q_e)] w_e
 *
 * Here q_e is the attitude of the body relative to the reference, q_BR = conj(q_est^-1 (x) q_ref) (the
 * conjugate of the error quaternion of [001 3.9] that the PD-empirical law uses), w_e = w_est - w_ref, and
 * S is the cross-product matrix of [001 2.22]. With this choice (q_4e I - S(q_e)) is the transpose of the
 * kinematic matrix of q' = 1/2 Omega(w) q, which is what the Lyapunov design of the law requires, and
 * u = -(K_p1/b2) q_e - ... is restoring. No hemisphere choice is made: (3.12) with 2 k_p2 I > K_p1 stays
 * positive for q_4e < 0 [001 3.15].
 *
 * Saturation: every axis of u is clamped to [-u_max, u_max] (the wheel torque limit); the steps with at
 * least one axis clamped are counted. Anti-windup (PID only): the integrator of an axis is frozen while that
 * axis is clamped and integrating would push further into the clamp (conditional integration), and
 * |k_i eta_i| <= u_max always (the integral term alone can never ask more than the wheels give).
 * Discretisation: u_k uses eta_k; then eta_{k+1} = eta_k + dt eta'_k (forward Euler).
 */
#ifndef ADCS_CTRL_ROBUST_H
#define ADCS_CTRL_ROBUST_H

#include <stdint.h>

#include "adcs/adcs_ctrl_pd.h"
#include "adcs/adcs_quat.h"
#include "adcs/adcs_status.h"

typedef struct {
    int32_t integral;          /**< [-] 0 = PD-type (3.11), 1 = PID-type (3.20) (the FSW derives it from the law) */
    adcs_real_t Kp1[3][3];     /**< [N m] proportional gain matrix K_p1 (before the 1/b2 factor), symmetric */
    adcs_real_t kp2;           /**< [N m] scalar gain k_p2 of (3.12) */
    adcs_real_t Kd1[3][3];     /**< [N m s] derivative gain matrix K_d1 (before 1/b2), symmetric */
    adcs_real_t b1;            /**< [s] design parameter b1 (PID integrand weight b2/(2 b1)) */
    adcs_real_t b2;            /**< [-] design parameter b2 (the 1/b2 factor of u) */
    adcs_real_t ki;            /**< [N m/s] integral gain k_i (per unit eta, eta in [s]) */
    adcs_torque_t u_max_Nm;    /**< [N m] per-axis torque saturation (wheel limit, 2e-3) */
    adcs_real_t dt_s;          /**< [s] controller period (integrator step) */
} adcs_ctrl_robust_params_t;

typedef struct {
    adcs_vec3_t eta;           /**< [s] integrator state of (3.20), |k_i eta_i| <= u_max */
    int32_t sat_count;         /**< [-] steps with at least one torque axis clamped, cumulative (saturating) */
    int32_t aw_hold_count;     /**< [-] axis-steps the integrator was frozen by anti-windup, cumulative */
} adcs_ctrl_robust_state_t;

typedef struct {
    adcs_vec3_t torque_B;        /**< [N m] commanded torque after the per-axis clamp */
    adcs_vec3_t torque_unsat_B;  /**< [N m] the law's torque before the clamp */
    adcs_quat_t q_BR;            /**< [-] body attitude relative to the reference (q_e of (3.11)) */
    adcs_vec3_t w_e_B;           /**< [rad/s] w_est - w_ref */
    int32_t saturated;           /**< [-] axes clamped this step (0..3) */
} adcs_ctrl_robust_out_t;

/** Gains of [001 4.3] (PD-type) with b1 = 1 (unused by the PD law), k_i = 0, u_max = 2 mNm. */
void adcs_ctrl_robust_params_default_pd(adcs_ctrl_robust_params_t *p, double dt_s);
/** Gains of [001 4.4] (PID-type): K_p1, k_p2, K_d, k_i = 13324, b1 = 19.2771, b2 = 265.8488. */
void adcs_ctrl_robust_params_default_pid(adcs_ctrl_robust_params_t *p, double dt_s);
/** ADCS_OK when the gains are finite, K_p1 and K_d1 symmetric positive definite, k_p2, b1, b2 > 0,
 *  k_i >= 0 (> 0 for PID, (3.21)), u_max in (0, 10] N m, dt in (0, 1] s, integral 0 or 1. */
adcs_status_t adcs_ctrl_robust_params_validate(const adcs_ctrl_robust_params_t *p);
/** 1 when a gain matrix (K_p1 or K_d1) is finite, within +-1e12 and, divided by its largest entry, symmetric
 *  within 1e-6 and positive definite (Cholesky pivots > 1e-9): the test adcs_ctrl_robust_params_validate applies. */
int adcs_ctrl_robust_gain_spd(const adcs_real_t m[3][3]);
/** Zero the integrator and the counters. */
void adcs_ctrl_robust_init(adcs_ctrl_robust_state_t *s);
/** Zero the integrator only (on (re)selection of the law); the counters are kept. */
void adcs_ctrl_robust_reset(adcs_ctrl_robust_state_t *s);
/** One step; in uses the PD input layout (estimate and reference attitude and rate). */
adcs_status_t adcs_ctrl_robust_step(const adcs_ctrl_robust_params_t *p, adcs_ctrl_robust_state_t *s,
                                    const adcs_ctrl_pd_in_t *in, adcs_ctrl_robust_out_t *out);

#endif /* ADCS_CTRL_ROBUST_H */
