/**
 * @file adcs_fdir.h
 * @brief Wheel failure detection: commanded motor torque vs the wheel momentum rate measured by the
 *        tachometer, low-pass filtered, with an up/down persistence counter. Latching: a wheel declared
 *        failed stays failed (re-enabling is a ground decision, not an on-board one).
 *
 * Per wheel j and step k (the command tau_{k-1} was held over the last period, lockstep):
 *   r_k   = (h_k - h_{k-1}) / dt - tau_{k-1}                    [N m] residual (bias, friction, failure)
 *   rf_k  = rf_{k-1} + alpha (r_k - rf_{k-1}),  alpha = dt / (tau_f + dt)   first-order low-pass
 *   c_k   = c_{k-1} + 1 if |rf_k| > r_thr, else max(c_{k-1} - 1, 0)
 *   failed when c_k >= n_persist.
 * The signed residual is filtered so that a command that alternates sign every step (bang-bang laws) with a
 * motor lag averages out, and a dead wheel is found as soon as the command it ignores is sustained.
 * Detection time for a wheel that ignores a sustained command tau (|tau| > r_thr):
 *   t_det = tau_f ln(|tau| / (|tau| - r_thr)) + n_persist dt  (0.57 s for 2 mNm with the defaults).
 * A step without a valid tach sample (or without a previous one) does not update the wheel.
 */
#ifndef ADCS_FDIR_H
#define ADCS_FDIR_H

#include <stdint.h>

#include "adcs/adcs_real.h"
#include "adcs/adcs_status.h"
#include "adcs/adcs_wheels.h"

typedef struct {
    int32_t enabled;          /**< [-] 1 = detection active */
    int32_t n_persist;        /**< [-] persistence count in steps (50 = 0.5 s at 100 Hz) */
    adcs_torque_t r_thr_Nm;   /**< [N m] threshold on |filtered residual| (1e-3: 2.5 x the 4e-4 bias) */
    adcs_real_t tau_f_s;      /**< [s] residual low-pass time constant (0.1) */
    adcs_real_t dt_s;         /**< [s] FSW period */
    adcs_real_t alpha;        /**< [-] derived (adcs_fdir_params_derive): low-pass gain dt / (tau_f + dt) */
    adcs_real_t inv_dt_s;     /**< [1/s] derived (adcs_fdir_params_derive): 1 / dt */
} adcs_fdir_params_t;

typedef struct {
    adcs_torque_t h_prev[ADCS_WHEELS_MAX];    /**< [N m s] previous tach momentum */
    adcs_torque_t tau_prev[ADCS_WHEELS_MAX];  /**< [N m] motor torque commanded at the previous step */
    int32_t have_prev[ADCS_WHEELS_MAX];       /**< [-] 1 when h_prev / tau_prev are valid */
    adcs_torque_t r_f[ADCS_WHEELS_MAX];       /**< [N m] filtered residual */
    int32_t count[ADCS_WHEELS_MAX];           /**< [-] persistence counter */
    int32_t failed[ADCS_WHEELS_MAX];          /**< [-] 1 = declared failed (latched) */
} adcs_fdir_state_t;

typedef struct {
    adcs_torque_t h_Nms[ADCS_WHEELS_MAX];    /**< [N m s] tach momentum of this step */
    int32_t h_valid[ADCS_WHEELS_MAX];        /**< [-] 1 = accepted this step */
} adcs_fdir_in_t;

typedef struct {
    int32_t failed[ADCS_WHEELS_MAX];         /**< [-] 1 = failed (latched) */
    int32_t newly_failed;                    /**< [-] wheels declared failed at this step */
    adcs_torque_t r_f[ADCS_WHEELS_MAX];      /**< [N m] filtered residuals */
} adcs_fdir_out_t;

void adcs_fdir_params_default(adcs_fdir_params_t *p, double dt_s);
/** The derived fields (alpha, inv_dt_s) from tau_f_s and dt_s: once per table, not in every step (the same
 *  operations as the step used to do, so the same bits). adcs_fdir_params_default calls it; so does the table's
 *  derivation (adcs_params_derive); a caller that changes tau_f_s or dt_s calls it again. */
void adcs_fdir_params_derive(adcs_fdir_params_t *p);
adcs_status_t adcs_fdir_params_validate(const adcs_fdir_params_t *p);
void adcs_fdir_init(adcs_fdir_state_t *s);
/** Update with this step's tach; n_wheels limits the wheels examined. */
adcs_status_t adcs_fdir_step(const adcs_fdir_params_t *p, adcs_fdir_state_t *s, int32_t n_wheels,
                             const adcs_fdir_in_t *in, adcs_fdir_out_t *out);
/** Record the motor torques commanded at this step (they act over the next period). */
void adcs_fdir_command(adcs_fdir_state_t *s, const adcs_torque_t tau_Nm[ADCS_WHEELS_MAX]);
/** Mark a wheel failed (configuration or test); index out of range is ignored. */
void adcs_fdir_set_failed(adcs_fdir_state_t *s, int32_t wheel);

#endif /* ADCS_FDIR_H */
