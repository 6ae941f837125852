/**
 * @file adcs_fsw.h
 * @brief The fixed-step flight software: adcs_fsw_init(state, params) validates the parameter table,
 *        adcs_fsw_step(state, in, out) runs one cycle (10 ms for UYS-1):
 *        table scrub -> validate inputs -> estimate -> mode manager -> control -> wheel limits -> outputs and
 *        telemetry. The concepts live in their own units: adcs_params (the table: conversion, validation,
 *        derivation), adcs_input (sensor checks), adcs_mode (mode manager, rate damping, actuated axes),
 *        adcs_fsw_table (table load and memory scrub); adcs_fsw.c runs the step.
 *
 * Numeric enums mirror the constants of lcmtypes/fsw_telemetry_t.lcm, star_tracker_t.lcm and
 * wheel_tach_t.lcm so the app copies them without translation.
 */
#ifndef ADCS_FSW_H
#define ADCS_FSW_H

#include <stdint.h>

#include "adcs/adcs_ctrl_pd.h"
#include "adcs/adcs_ctrl_robust.h"
#include "adcs/adcs_ctrl_ua.h"
#include "adcs/adcs_ekf.h"
#include "adcs/adcs_fdir.h"
#include "adcs/adcs_mekf.h"
#include "adcs/adcs_quat.h"
#include "adcs/adcs_status.h"
#include "adcs/adcs_table_image.h"
#include "adcs/adcs_wheels.h"

/* fsw_telemetry_t MODE_* */
/* cppcheck-suppress misra-c2012-2.4 ; interface enumeration, docs/deviations.md */
typedef enum {
    ADCS_MODE_STANDBY = 0,
    ADCS_MODE_RATE_DAMPING = 1,
    ADCS_MODE_POINTING = 2,
    ADCS_MODE_UNDERACTUATED = 3
} adcs_mode_t;

/* fsw_telemetry_t CTRL_* */
/* cppcheck-suppress misra-c2012-2.4 ; interface enumeration, docs/deviations.md */
typedef enum {
    ADCS_CTRL_NONE = 0,
    ADCS_CTRL_PD_EMPIRICAL = 1,
    ADCS_CTRL_ROBUST_PD = 2,
    ADCS_CTRL_ROBUST_PID = 3,
    ADCS_CTRL_UNDERACTUATED = 4,
    ADCS_CTRL_RATE_DAMPING = 5
} adcs_ctrl_id_t;

/* fsw_telemetry_t REASON_*: why the FSW is in its current mode (set at each transition) */
typedef enum {
    ADCS_REASON_INIT = 0,         /**< initial STANDBY */
    ADCS_REASON_EST_READY = 1,    /**< estimator initialised */
    ADCS_REASON_EST_LOST = 2,     /**< estimator not initialised any more (reset) */
    ADCS_REASON_RATE_HIGH = 3,    /**< rate above rd_enter */
    ADCS_REASON_RATE_LOW = 4,     /**< rate below rd_exit for rd_dwell */
    ADCS_REASON_WHEEL_FAILED = 5, /**< a wheel was declared failed (FDIR or configuration) */
    ADCS_REASON_ST_OUTAGE = 6,    /**< no accepted star-tracker sample for st_fallback */
    ADCS_REASON_ST_RECOVERED = 7, /**< samples accepted again after an outage fallback */
    ADCS_REASON_NUMERIC = 8,      /**< non-finite output caught, estimator reset */
    ADCS_REASON_TABLE_CORRUPT = 9, /**< the active table's bytes no longer match their CRC (scrub) */
    ADCS_REASON_NUM_SAT = 10      /**< fixed-point saturation in the step: commands zeroed, estimator reset */
} adcs_reason_t;

/* fsw_telemetry_t EST_* */
/* cppcheck-suppress misra-c2012-2.4 ; interface enumeration, docs/deviations.md */
typedef enum {
    ADCS_EST_RAW = 0,
    ADCS_EST_EKF = 1,
    ADCS_EST_EKF_AS_PUBLISHED = 2,
    ADCS_EST_MEKF = 3
} adcs_est_id_t;

/* fsw_telemetry_t FAULT_* (bit set) */
typedef enum {
    ADCS_FAULT_ST_INVALID = 1,
    ADCS_FAULT_ST_OUTAGE = 2,
    ADCS_FAULT_TACH_INVALID = 4,
    ADCS_FAULT_WHEEL_FAILED = 8,
    ADCS_FAULT_TORQUE_SAT = 16,
    ADCS_FAULT_MOMENTUM_SAT = 32,
    ADCS_FAULT_EST_DIVERGED = 64,
    ADCS_FAULT_GYRO_INVALID = 128,
    ADCS_FAULT_TABLE_CORRUPT = 256,  /**< every step while the scrub's CRC mismatch is latched */
    ADCS_FAULT_TABLE_REJECTED = 512, /**< the first step after a refused table load */
    ADCS_FAULT_NUM_SAT = 1024        /**< an arithmetic saturation in this step (fix variant only): the step's
                                          commands are zeroed and the estimator is reset (REASON_NUM_SAT) */
} adcs_fault_t;

/* fsw_telemetry_t REJECT_* (index into input_reject_count; the time rules in adcs_input.h) */
typedef enum {
    ADCS_REJECT_NONFINITE = 0,
    ADCS_REJECT_NOT_UNIT = 1,
    ADCS_REJECT_STALE = 2,        /**< sample older than st_outage_us at the step time; step time not after
                                       the last one */
    ADCS_REJECT_STATUS = 3,
    ADCS_REJECT_RANGE = 4,
    ADCS_REJECT_FUTURE = 5,       /**< sample tag later than the step time; step time more than st_outage_us
                                       after the last one */
    ADCS_REJECT_NONMONOTONIC = 6  /**< sample tag not after the last accepted sample's */
} adcs_reject_t;
#define ADCS_REJECT_SLOTS 8 /**< size of input_reject_count (fsw_telemetry_t.input_reject_count[8]) */

/* star_tracker_t STATUS_* and wheel_tach_t STATUS_* */
#define ADCS_ST_STATUS_VALID 0
#define ADCS_TACH_STATUS_OK 0
/* gyro_t STATUS_* */
#define ADCS_GYRO_STATUS_VALID 0

/** Step times in a row that the step-time rule refuses but that follow each other like steps (each 1 us ..
 *  st_outage_us after the one before): the last of them is adopted as the new time base (a clock set
 *  backwards or forwards), the ones before it are refused; a single absurd step time is refused and the next
 *  normal one runs (adcs_input.h, step time). */
#define ADCS_FSW_RESYNC_STEPS 3

#define ADCS_FSW_P_DIAG_MAX 9 /**< size of P_diag (fsw_telemetry_t.P_diag[9]) */

/**
 * Parameter table (filled by a configuration such as adcs_cfg_uys1_fill, checked by adcs_fsw_init). Its
 * table entries are the fields of the registry (adcs_table_fields.h, converted by adcs_params_from_image);
 * the entries marked "derived" are filled from them by adcs_params_derive at activation.
 */
typedef struct {
    adcs_real_t dt_s;               /**< [s] FSW period, (0, 1] */
    adcs_real_t J_B[3][3];          /**< [kg m^2] inertia in body axes, symmetric positive definite */
    int32_t estimator;              /**< [-] adcs_est_id_t: RAW, EKF, EKF_AS_PUBLISHED or MEKF */
    int32_t gyro;                   /**< [-] 1 = a rate gyro is installed: every step needs its sample; the
                                         estimators take their rate from it (MEKF: gyro form) */
    int32_t controller;             /**< [-] adcs_ctrl_id_t used in POINTING: PD_EMPIRICAL, ROBUST_PD,
                                         ROBUST_PID or UNDERACTUATED (then about ua_axis) */
    adcs_real_t kp;                 /**< [1/s^2] PD proportional gain per unit inertia */
    adcs_real_t kd;                 /**< [1/s] PD derivative gain per unit inertia */
    adcs_quat_t q_BN_ref;           /**< [-] reference attitude, unit */
    adcs_vec3_t w_BN_B_ref;         /**< [rad/s] reference rate */
    adcs_ekf_params_t ekf;          /**< EKF table (derived: dt_s and form from dt_s, estimator) */
    adcs_mekf_params_t mekf;        /**< MEKF table (derived: dt_s, J_B, J_inv, use_gyro from dt_s, J_B, gyro) */
    adcs_wheels_params_t wheels;    /**< wheel geometry and limits (derived: dt_s) */
    adcs_real_t q_unit_tol;         /**< [-] accept a measured q when ||q| - 1| <= this, (0, 0.1] */
    adcs_rate_t w_meas_max_rad_s;   /**< [rad/s] plausibility limit per measured rate component */
    adcs_torque_t h_meas_max_Nms;   /**< [N m s] plausibility limit of a tach momentum (>= h_max) */
    int64_t st_outage_us;           /**< [us] no accepted sample for longer than this = FAULT_ST_OUTAGE */
    adcs_ctrl_robust_params_t robust_pd;  /**< PD-type gains [001 4.3] (derived: integral 0, u_max, dt) */
    adcs_ctrl_robust_params_t robust_pid; /**< PID-type gains [001 4.4] (derived: integral 1, u_max, dt) */
    adcs_ctrl_ua_params_t ua;       /**< underactuated law [001 4.4] (derived: J, u_max, dt) */
    int32_t ua_axis;                /**< [-] axis without torque when controller = UNDERACTUATED is selected
                                         with every wheel healthy, 0..2 */
    adcs_fdir_params_t fdir;        /**< wheel failure detection (derived: dt) */
    adcs_rate_t rd_enter_rad_s;     /**< [rad/s] enter RATE_DAMPING when |w| (actuated axes) exceeds this */
    adcs_rate_t rd_exit_rad_s;      /**< [rad/s] leave RATE_DAMPING once |w| stays below this ... */
    int64_t rd_dwell_us;            /**< [us] ... for this long (hysteresis + dwell) */
    adcs_real_t rd_gain;            /**< [1/s] rate damping u = -rd_gain J w, clamped to the smallest wheel
                                         torque limit */
    int64_t st_fallback_us;         /**< [us] outage longer than this: RATE_DAMPING on the dead-reckoned rate */
    int64_t mode_min_dwell_us;      /**< [us] minimum time in RATE_DAMPING(ST_OUTAGE) before recovery */
    int32_t table_scrub_bytes;      /**< [B/step] bytes of the active table re-checked against its CRC per step */
} adcs_fsw_params_t;

/** Inputs of one step (converted to adcs_real_t by the app at the boundary). */
typedef struct {
    int64_t utime_us;                           /**< [us] time of this step */
    int64_t st_sample_utime_us;                 /**< [us] time the star-tracker sample was taken */
    adcs_quat_t st_q_BN;                        /**< [-] measured attitude, vector part first */
    adcs_vec3_t st_w_BN_B;                      /**< [rad/s] measured body rate */
    int32_t st_status;                          /**< [-] star_tracker_t STATUS_* */
    adcs_torque_t tach_h_Nms[ADCS_WHEELS_MAX];  /**< [N m s] wheel momentum along each axis */
    int32_t tach_status[ADCS_WHEELS_MAX];       /**< [-] wheel_tach_t STATUS_* */
    adcs_vec3_t gyro_w_B;                       /**< [rad/s] gyro rate (read only when params.gyro = 1) */
    int32_t gyro_status;                        /**< [-] gyro_t STATUS_* */
} adcs_fsw_in_t;

/** Outputs and telemetry of one step (fields of fsw_telemetry_t and wheel_cmd_t). */
typedef struct {
    int64_t utime_us;                            /**< [us] time tag of the step (copied from the input) */
    int64_t step;                                /**< [-] step counter k (0 for the first step) */
    int32_t mode;                                /**< [-] adcs_mode_t */
    int32_t controller;                          /**< [-] adcs_ctrl_id_t */
    int32_t estimator;                           /**< [-] adcs_est_id_t */
    int32_t est_initialized;                     /**< [-] 1 once the estimator took a valid sample */
    adcs_quat_t q_BN_est;                        /**< [-] estimated attitude */
    adcs_vec3_t w_BN_B_est;                      /**< [rad/s] rate used by the controller */
    int32_t n_state;                             /**< [-] meaningful entries of P_diag (4 EKF, 6 MEKF, 0 raw) */
    adcs_cov_t P_diag[ADCS_FSW_P_DIAG_MAX];      /**< [-^2] estimator covariance diagonal */
    adcs_quat_t q_err;                           /**< [-] q_est^-1 (x) q_ref */
    adcs_vec3_t err_B_deg;                       /**< [deg] 2 q_e,i q_e,4 in degrees */
    adcs_real_t err_angle_deg;                   /**< [deg] 2 acos|q_e,4| */
    adcs_vec3_t torque_body_Nm;                  /**< [N m] commanded body torque before wheel limits */
    adcs_torque_t torque_wheel_Nm[ADCS_WHEELS_MAX]; /**< [N m] motor torque per wheel after limits */
    int32_t wheel_enabled[ADCS_WHEELS_MAX];      /**< [-] 1 = commanded, 0 = excluded (torque 0) */
    int32_t n_wheels;                            /**< [-] wheels installed */
    int32_t fault_flags;                         /**< [-] adcs_fault_t bits of this step */
    int32_t torque_clip_count;                   /**< [-] cumulative */
    int32_t momentum_limit_count;                /**< [-] cumulative */
    int32_t innov_reject_count;                  /**< [-] cumulative */
    int32_t est_reinit_count;                    /**< [-] cumulative estimator re-initialisations */
    int32_t input_reject_count[ADCS_REJECT_SLOTS]; /**< [-] cumulative, per adcs_reject_t */
    int32_t mode_reason;                         /**< [-] adcs_reason_t of the last transition */
    int64_t mode_since_utime_us;                 /**< [us] step time of the last transition */
    int32_t mode_transition_count;               /**< [-] transitions since init, cumulative */
    int32_t ctrl_sat_count;                      /**< [-] steps the control law clamped its torque, cumulative */
    int32_t wheel_failed[ADCS_WHEELS_MAX];       /**< [-] 1 = declared failed (never commanded) */
    int32_t ua_axis;                             /**< [-] axis without torque in UNDERACTUATED, -1 otherwise */
    adcs_real_t ua_kD;                           /**< [-] k_D of the underactuated law this step */
    int32_t num_sat_count;                       /**< [-] arithmetic saturations since init (fix variant;
                                                      always 0 in f64 / f32), cumulative */
    int32_t table_version;                       /**< [-] version of the active table (0: adcs_fsw_init) */
    uint32_t table_crc;                          /**< [-] image CRC-32 of the active table (0: adcs_fsw_init) */
    int32_t table_load_count;                    /**< [-] tables activated by adcs_fsw_table_load, cumulative */
    int32_t table_reject_count;                  /**< [-] tables refused by adcs_fsw_table_load, cumulative */
    int32_t table_scrub_count;                   /**< [-] completed scrub passes over the active table */
    adcs_real_t nis;                             /**< [-] normalised innovation squared nu^T S^-1 nu of this
                                                      step's star-tracker sample, the estimator's own (0: no
                                                      sample went through the innovation gate this step) */
    int32_t nis_dof;                             /**< [-] degrees of freedom of nis: 3 EKF (tangent innovation),
                                                      4 EKF as published, 6 MEKF; 0 when nis is 0 (no sample
                                                      gated this step, or the raw estimator) */
    int32_t nis_rejected;                        /**< [-] 1 = the gate rejected that sample (nis > gate) */
} adcs_fsw_out_t;

/**
 * Work area of one step: the inputs and outputs of the module each phase calls. It lives in the state, not
 * on the stack, so that the step's own frame holds only scalars (stack budget: docs/architecture.md); it
 * carries nothing from one step to the next. A union because the phases run one after the other (a
 * deviation from advisory MISRA rule 19.2, docs/deviations.md: no member is ever read through another).
 */
/* cppcheck-suppress misra-c2012-19.2 ; scratch union, docs/deviations.md */
typedef union {
    struct {
        adcs_fdir_in_t in;
        adcs_fdir_out_t out;
    } fdir;                                  /**< wheel failure detection */
    struct {
        adcs_ekf_in_t in;
        adcs_ekf_out_t out;
    } ekf;                                   /**< EKF (both forms) */
    struct {
        adcs_mekf_in_t in;
        adcs_mekf_out_t out;
    } mekf;                                  /**< MEKF */
    struct {
        adcs_ctrl_pd_in_t in;                /**< estimate and reference, for every law */
        /* cppcheck-suppress misra-c2012-19.2 ; scratch union, docs/deviations.md */
        union {
            adcs_ctrl_pd_out_t pd;           /**< PD torque and the attitude error: copied to the telemetry and
                                                  (PD law) to the torque before another law runs */
            adcs_ctrl_robust_out_t robust;
            struct {
                adcs_ctrl_ua_in_t in;
                adcs_ctrl_ua_out_t out;
            } ua;
            struct {
                adcs_wheels_in_t in;
                adcs_wheels_out_t out;
            } wheels;                        /**< after the law: its torque is copied out first */
        /* cppcheck-suppress misra-c2012-19.2 ; scratch union, docs/deviations.md */
        } law;
    } ctl;                                   /**< control laws and wheel limits */
    adcs_mat3_t gram;                        /**< Gram matrix of the usable wheel axes (after a failure) */
} adcs_fsw_work_t;

/** Table services (adcs_fsw_table.h): the active table's identity, its CRC in memory, the scrub and the loads. */
typedef struct {
    adcs_table_id_t id;          /**< version and image CRC of the active table ({0, 0}: adcs_fsw_init) */
    uint32_t mem_crc;            /**< [-] CRC-32 of the bytes of state->params after derivation (activation) */
    uint32_t scrub_crc;          /**< [-] CRC-32 of the bytes scrubbed so far in this pass */
    uint32_t scrub_pos;          /**< [B] next byte of state->params to scrub */
    int32_t load_count;          /**< [-] tables activated by adcs_fsw_table_load, cumulative */
    int32_t reject_count;        /**< [-] tables refused, cumulative */
    int32_t scrub_count;         /**< [-] completed scrub passes, cumulative */
    int32_t corrupt;             /**< [-] 1 = a pass found the table changed (latched until an activation) */
    int32_t rejected;            /**< [-] 1 = a load was refused since the last step (FAULT_TABLE_REJECTED) */
    adcs_table_diag_t last_diag; /**< why the last refused table was refused */
} adcs_fsw_table_state_t;

/** Everything the FSW keeps between steps (statically allocated by the caller). */
typedef struct {
    adcs_fsw_params_t params;           /**< validated copy of the table */
    adcs_ctrl_pd_params_t pd;           /**< derived: kp, kd, diag(J) */
    int32_t initialized;                /**< [-] 1 after a successful adcs_fsw_init */
    int32_t mode;                       /**< [-] adcs_mode_t */
    int64_t step;                       /**< [-] steps run */
    int64_t last_utime_us;              /**< [us] time of the last accepted step */
    int64_t resync_utime_us;            /**< [us] the last refused step time (re-synchronisation candidate) */
    int32_t have_step;                  /**< [-] 1 after the first accepted step */
    int32_t resync_count;               /**< [-] refused step times in a row, each 1 us .. st_outage_us after
                                             the one before (reaching ADCS_FSW_RESYNC_STEPS: adopted) */
    int64_t last_seen_sample_us;        /**< [us] tag of the last star-tracker sample judged (any verdict but a
                                             future tag): a re-sent copy is not counted again. Never decides
                                             freshness: that is last_accepted_sample_us and the step time */
    int64_t last_accepted_sample_us;    /**< [us] tag of the newest accepted sample */
    int64_t since_sample_us;            /**< [us] this step's time minus last_accepted_sample_us (saturated),
                                             formed once per step for the outage checks; 0 before any sample */
    int32_t have_sample;                /**< [-] 1 after the first sample judged */
    int32_t have_accepted;              /**< [-] 1 after the first sample accepted */
    int32_t have_order;                 /**< [-] 1 when a new tag must be after last_accepted_sample_us: set by
                                             an accepted sample, cleared by a step-time re-synchronisation
                                             (the next sample is judged in the new time base) */
    adcs_quat_t q_BN_meas;              /**< [-] last accepted measured attitude (raw estimator) */
    adcs_vec3_t w_BN_B_meas;            /**< [rad/s] last accepted measured rate (held) */
    adcs_torque_t h_Nms[ADCS_WHEELS_MAX]; /**< [N m s] last accepted tach momentum per wheel */
    adcs_ekf_state_t ekf;               /**< EKF state */
    adcs_mekf_state_t mekf;             /**< MEKF state */
    adcs_vec3_t w_gyro;                 /**< [rad/s] last accepted gyro rate */
    int32_t gyro_ok;                    /**< [-] 1 when this step's gyro sample was accepted */
    adcs_wheels_state_t wheels;         /**< wheel limit counters */
    int32_t input_reject_count[ADCS_REJECT_SLOTS]; /**< [-] cumulative, per adcs_reject_t */
    adcs_ctrl_robust_state_t robust;    /**< robust PD/PID integrator and counters */
    adcs_ctrl_ua_state_t ua;            /**< underactuated law memory and counters */
    adcs_fdir_state_t fdir;             /**< wheel failure detection */
    int32_t active_ctrl;                /**< [-] adcs_ctrl_id_t that ran at the last step */
    int32_t mode_reason;                /**< [-] adcs_reason_t of the last transition */
    int64_t mode_since_us;              /**< [us] time of the last transition */
    int32_t mode_transitions;           /**< [-] transitions since init */
    int32_t rd_sat_count;               /**< [-] rate-damping steps with the torque clamped */
    int32_t rd_low;                     /**< [-] 1 while |w| < rd_exit in RATE_DAMPING */
    int64_t rd_low_since_us;            /**< [us] start of the current |w| < rd_exit stretch */
    int32_t ua_axis;                    /**< [-] axis the remaining wheels cannot torque, -1 = full, -2 = none
                                             usable (fewer than 2 independent or skewed wheels) */
    adcs_vec3_t w_dr;                   /**< [rad/s] rate dead-reckoned from the last sample and the torques */
    adcs_vec3_t u_prev_B;               /**< [N m] body torque achieved by the last command */
    adcs_fsw_table_state_t tbl;         /**< table services: identity, CRC, scrub, load counters */
    /* cppcheck-suppress misra-c2012-19.2 ; scratch union, docs/deviations.md */
    adcs_fsw_work_t work;               /**< per-step work area (no meaning between steps) */
} adcs_fsw_state_t;

/**
 * Validate params and initialise state (STANDBY, estimator waiting for its first sample); the table is
 * identified as {0, 0} (adcs_fsw_table_load identifies it by its image).
 * @return ADCS_OK, ADCS_E_NULL or ADCS_E_PARAM (state then marked not initialised: step refuses to run).
 */
adcs_status_t adcs_fsw_init(adcs_fsw_state_t *state, const adcs_fsw_params_t *params);
/** Validate the table alone (the checks adcs_fsw_init applies): adcs_params_check(params, NULL). */
adcs_status_t adcs_fsw_params_validate(const adcs_fsw_params_t *params);
/**
 * One FSW cycle. Always writes a finite, safe out (zero torque when not initialised or in STANDBY).
 * @return ADCS_OK; ADCS_E_INPUT when an input was rejected this step (out still valid);
 *         ADCS_E_STATE when init did not succeed; ADCS_E_NULL for NULL pointers.
 */
adcs_status_t adcs_fsw_step(adcs_fsw_state_t *state, const adcs_fsw_in_t *in, adcs_fsw_out_t *out);

#endif /* ADCS_FSW_H */
