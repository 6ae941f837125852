/**
 * @file adcs_mode.h
 * @brief The mode manager of the FSW step (docs/controllers.md, "Mode transitions"), rate damping, and the
 *        body axis the usable wheels cannot torque (which decides POINTING, UNDERACTUATED or RATE_DAMPING).
 *
 * While the table scrub has latched a corrupt table (state->tbl.corrupt), the mode is RATE_DAMPING with
 * REASON_TABLE_CORRUPT (the safe mode: only J, rd_gain and the wheel limits are used) and never POINTING; once
 * a table is activated the normal exit of RATE_DAMPING applies.
 */
#ifndef ADCS_MODE_H
#define ADCS_MODE_H

#include <stdint.h>

#include "adcs/adcs_fsw.h"

/** Log a transition (a mode change, or forced: an event inside a mode such as a wheel lost with 3-D actuation
 *  left); resets the rate-damping dwell timer. */
void adcs_mode_set(adcs_fsw_state_t *s, int32_t mode, adcs_reason_t why, int64_t t_us, int force);
/** Mode the actuation allows: POINTING (3-D), UNDERACTUATED (one body axis lost), RATE_DAMPING (else). */
int32_t adcs_mode_base(const adcs_fsw_state_t *s);
/** One step of the mode manager at step time t [us]: est_ok = estimate initialised, newly_failed = wheels
 *  FDIR declared failed this step, *w [rad/s] the rate the controller uses. */
void adcs_mode_update(adcs_fsw_state_t *s, int64_t t, int32_t est_ok, int32_t newly_failed, const adcs_vec3_t *w);
/** 1 when the control law must use the dead-reckoned rate (after this step's inputs): RATE_DAMPING for an
 *  outage beyond st_fallback (the ST_OUTAGE fallback, or the table-corrupt safe mode during such an outage). */
int32_t adcs_mode_dead_reckoned(const adcs_fsw_state_t *s);
/** Rate damping u = -rd_gain J w [N m], clamped per axis to the smallest wheel torque limit, zero on the axis
 *  without torque; counts the clamped steps. */
void adcs_mode_rate_damping(adcs_fsw_state_t *s, const adcs_vec3_t *w, adcs_vec3_t *u);
/**
 * Axis the usable wheels (installed, configured enabled and not failed) cannot torque: -1 when they span 3-D,
 * 0..2 when they span a plane whose normal is within 8 deg of that body axis (|n_f| >= 0.99), -2 otherwise
 * (fewer than two independent axes, or a plane the underactuated law of [001 3.3.3] does not cover).
 * g receives their Gram matrix (work area).
 */
int32_t adcs_mode_unactuated_axis(const adcs_wheels_params_t *wp, const int32_t failed[ADCS_WHEELS_MAX],
                                  adcs_mat3_t *g);

#endif /* ADCS_MODE_H */
