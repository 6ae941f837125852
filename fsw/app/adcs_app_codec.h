/**
 * @file adcs_app_codec.h
 * @brief The boundary between LCM messages and the flight core: validation of decoded messages, conversion
 *        to adcs_fsw_in_t and from adcs_fsw_out_t, and the FSW configuration keys. Shared by the LCM node
 *        (adcs_fsw_node) and the sim's in-process link so both paths produce bit-identical telemetry.
 */
#ifndef ADCS_APP_CODEC_H
#define ADCS_APP_CODEC_H

#include <stddef.h>
#include <stdint.h>

#include "adcs/adcs_fsw.h"
#include "adcs_fsw_telemetry_t.h"
#include "adcs_gyro_t.h"
#include "adcs_star_tracker_t.h"
#include "adcs_wheel_cmd_t.h"
#include "adcs_wheel_tach_t.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Reasons a message is dropped (index of fsw_telemetry_t.link_drop_count, DROP_* constants). */
typedef enum {
    ADCS_APP_DROP_NONE = -1,
    ADCS_APP_DROP_FINGERPRINT = ADCS_FSW_TELEMETRY_T_DROP_FINGERPRINT,
    ADCS_APP_DROP_NONFINITE = ADCS_FSW_TELEMETRY_T_DROP_NONFINITE,
    ADCS_APP_DROP_SIZE = ADCS_FSW_TELEMETRY_T_DROP_SIZE,
    ADCS_APP_DROP_STALE_STEP = ADCS_FSW_TELEMETRY_T_DROP_STALE_STEP,
    ADCS_APP_DROP_TRUNCATED = ADCS_FSW_TELEMETRY_T_DROP_TRUNCATED
} adcs_app_drop_t;

#define ADCS_APP_DROP_SLOTS 8 /**< size of fsw_telemetry_t.link_drop_count */

/** Decode + validate a star-tracker payload. ADCS_APP_DROP_NONE when msg is usable. */
adcs_app_drop_t adcs_app_decode_star_tracker(const void *data, size_t size, adcs_star_tracker_t *msg);
/** Decode + validate a tachometer payload (n_wheels in 1..4, finite values). */
adcs_app_drop_t adcs_app_decode_wheel_tach(const void *data, size_t size, adcs_wheel_tach_t *msg);
/** Decode + validate a gyro payload (finite rate). */
adcs_app_drop_t adcs_app_decode_gyro(const void *data, size_t size, adcs_gyro_t *msg);
/** Decode + validate a wheel command payload (used by the sim side). */
adcs_app_drop_t adcs_app_decode_wheel_cmd(const void *data, size_t size, adcs_wheel_cmd_t *msg);

/** Sensor messages of one step -> core inputs (doubles converted with adcs_r); gyro fields = NO_DATA. */
void adcs_app_sensors_to_in(const adcs_star_tracker_t *st, const adcs_wheel_tach_t *tach, adcs_fsw_in_t *in);
/** Gyro message of the step -> core inputs (call after adcs_app_sensors_to_in; NULL = no data). */
void adcs_app_gyro_to_in(const adcs_gyro_t *gyro, adcs_fsw_in_t *in);
/** Core outputs -> wheel command message tagged with the step answered. */
void adcs_app_out_to_cmd(const adcs_fsw_out_t *out, int64_t step, int64_t utime, adcs_wheel_cmd_t *cmd);
/** Core outputs + link drop counters -> telemetry message tagged with the step answered. */
void adcs_app_out_to_tlm(const adcs_fsw_out_t *out, int64_t step, int64_t utime,
                         const int32_t drops[ADCS_APP_DROP_SLOTS], adcs_fsw_telemetry_t *tlm);

/**
 * Apply one configuration entry "key=value" to a parameter table (after adcs_cfg_uys1_fill).
 * Keys (docs/icd.md, "FSW configuration"; laws and values: docs/controllers.md):
 *   estimator raw|ekf|ekf_as_published|mekf; gyro 0|1 (a gyro is installed: each step needs ADCS_GYRO);
 *   mekf_torque_noise_Nm [N m s^0.5], mekf_att_noise_deg "x,y,z", mekf_rate_noise_deg_s "x,y,z" (1-sigma),
 *   mekf_gate_nis, mekf_max_rejects, mekf_gyro_arw_deg_rt_h, mekf_gyro_rrw_deg_h_rt_h,
 *   mekf_gyro_bias_sigma_deg_h (docs/mekf.md); controller pd|robust_pd|robust_pid|underactuated|horri_palmer|
 *   proposed|cnbq|hybrid (the last four: underactuated with that law); kp, kd (PD-empirical);
 *   J_diag "Jx,Jy,Jz", q_ref "x,y,z,w", w_ref "x,y,z" [rad/s] or w_ref_deg_s [deg/s], ekf_gate_nis, ekf_max_rejects, st_outage_s,
 *   torque_max_Nm, h_max_Nms (every wheel's limit), dt_s;
 *   robust_pd_Kp1 / robust_pd_Kd1 / robust_pid_Kp1 / robust_pid_Kd1 "diagonal,off_diagonal",
 *   robust_pd_kp2, robust_pd_b2, robust_pid_kp2, robust_pid_b1, robust_pid_b2, robust_pid_ki (alias ki);
 *   ua_law horri_palmer|cnbq|proposed|hybrid, ua_axis x|y|z, ua_k, ua_g, ua_kD (k'_D), ua_K (rate-loop
 *   gain of both actuated axes), ua_a "a1,a2,a3,a4", ua_hybrid_eps, ua_saturate 0|1;
 *   fdir_enabled 0|1, fdir_threshold_Nm, fdir_filter_s, fdir_persist_s, wheel_disabled <index>;
 *   rd_enter_deg_s, rd_exit_deg_s, rd_dwell_s, rd_gain, st_fallback_s, mode_min_dwell_s.
 * @return ADCS_OK or ADCS_E_PARAM with a message in err (size err_size).
 */
adcs_status_t adcs_app_config_set(adcs_fsw_params_t *p, const char *entry, char *err, size_t err_size);

/**
 * The whole FSW configuration: the UYS-1 table, then each entry, then adcs_fsw_params_validate. When the
 * final table is rejected, the entries are re-applied one by one to name the first one after which the
 * table is out of range (the message says so; ranges are in docs/controllers.md and the headers).
 * @return ADCS_OK or ADCS_E_PARAM with a message in err.
 */
adcs_status_t adcs_app_config_build(adcs_fsw_params_t *p, const char *const *entries, size_t n, char *err,
                                    size_t err_size);

#ifdef __cplusplus
}
#endif

#endif /* ADCS_APP_CODEC_H */
