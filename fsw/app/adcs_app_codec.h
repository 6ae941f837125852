/**
 * @file adcs_app_codec.h
 * @brief The boundary between LCM messages and the flight core: validation of decoded messages, the run check
 *        (run nonce and step sequence, docs/security.md), conversion to adcs_fsw_in_t and from adcs_fsw_out_t.
 *        Shared by the LCM node (adcs_fsw_node), the sim (its in-process link and its LCM receive side), the
 *        replay tool, the PIL bridge and the PIL image so every path produces bit-identical telemetry. The
 *        parameter table's message is adcs_app_table.h.
 */
#ifndef ADCS_APP_CODEC_H
#define ADCS_APP_CODEC_H

#include <stddef.h>
#include <stdint.h>

#include "adcs/adcs_fsw.h"
#include "adcs_fsw_answer_t.h"
#include "adcs_fsw_sensors_t.h"
#include "adcs_fsw_telemetry_t.h"
#include "adcs_gyro_t.h"
#include "adcs_run_control_t.h"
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
    ADCS_APP_DROP_TRUNCATED = ADCS_FSW_TELEMETRY_T_DROP_TRUNCATED,
    ADCS_APP_DROP_RUN_ID = ADCS_FSW_TELEMETRY_T_DROP_RUN_ID,
    ADCS_APP_DROP_SEQUENCE = ADCS_FSW_TELEMETRY_T_DROP_SEQUENCE,
    ADCS_APP_DROP_NO_RUN = ADCS_FSW_TELEMETRY_T_DROP_NO_RUN
} adcs_app_drop_t;

#define ADCS_APP_DROP_SLOTS 8 /**< size of fsw_telemetry_t.link_drop_count */

/** 1 for the drop reasons that mean foreign traffic (another run's nonce, a step the run never sent). */
int adcs_app_drop_is_foreign(adcs_app_drop_t r);

/**
 * The run a node belongs to (docs/security.md): the nonce of the CMD_START it took and where the step sequence
 * stands. A node boots without a run (run_id 0) and takes the first valid CMD_START; from then on only messages
 * with that run_id and the expected step are acted on.
 */
typedef struct {
    int64_t run_id;    /**< [-] the run's nonce; 0 = no run yet */
    int64_t last_step; /**< [-] last step answered; the CMD_START's step - 1 before the first */
    int answered;      /**< [-] 1 once a step of the run has been answered (a repeat of last_step has an answer) */
} adcs_app_run_t;

/** No run (boot state). */
void adcs_app_run_reset(adcs_app_run_t *run);
/** Take a run: its nonce and the first step expected. */
void adcs_app_run_begin(adcs_app_run_t *run, int64_t run_id, int64_t first_step);
/** Record that step was answered (it becomes last_step). */
void adcs_app_run_answered(adcs_app_run_t *run, int64_t step);
/** A message without a step (table): NONE when it carries the run's nonce, else NO_RUN (no run yet) or RUN_ID. */
adcs_app_drop_t adcs_app_run_accepts(const adcs_app_run_t *run, int64_t run_id);
/**
 * A per-step input (sensors) against the run. NONE with *repeat = 0: a step to take (the next one: last_step + 1);
 * NONE with *repeat = 1: the last step answered, sent again (answer from the cache); else the drop reason:
 * NO_RUN, RUN_ID, STALE_STEP (older than the last step answered, or a repeat before any answer), SEQUENCE (past
 * the next step: the sim never sends one, lockstep).
 */
adcs_app_drop_t adcs_app_run_check(const adcs_app_run_t *run, int64_t run_id, int64_t step, int *repeat);

/** What a run-control message asks of a node. */
typedef enum {
    ADCS_APP_CTL_DROP = 0,  /**< refused: *drop says why */
    ADCS_APP_CTL_START = 1, /**< take the run (adcs_app_run_begin with msg run_id and step) and re-initialise */
    ADCS_APP_CTL_REPEAT = 2,/**< the run's own CMD_START again (re-sent after a timeout): nothing to do */
    ADCS_APP_CTL_STOP = 3   /**< the run's CMD_STOP: exit */
} adcs_app_ctl_t;
/**
 * Decide on a decoded run_control_t: CMD_START is taken only by a node without a run (run_id != 0, step >= 0,
 * icd_version = ICD_VERSION, else FINGERPRINT);
 * with the run's run_id it is a REPEAT, with another it is refused (RUN_ID). CMD_STOP needs the run's run_id
 * (RUN_ID otherwise, NO_RUN before any run). An unknown command or a negative start step is SIZE.
 */
adcs_app_ctl_t adcs_app_run_control(const adcs_app_run_t *run, const adcs_run_control_t *msg, adcs_app_drop_t *drop);
/**
 * The sim's side: an answer (command, telemetry) for the step it waits for. NONE when it carries the run's nonce
 * and want_step; RUN_ID for another nonce, STALE_STEP for an older step (a late answer to a re-sent step),
 * SEQUENCE for a later one (never sent: foreign).
 */
adcs_app_drop_t adcs_app_reply_check(int64_t run_id, int64_t want_step, int64_t msg_run_id, int64_t msg_step);

/** Shared checks of a decoded payload: size >= 8 and <= INT_MAX, lcm-gen fingerprint, decode result, no trailing
 *  bytes. */
adcs_app_drop_t adcs_app_check_decode(const void *data, size_t size, int64_t hash, int decoded);
/** Decode + validate a star-tracker payload (q and w representable in this build's numbers). NONE = usable. */
adcs_app_drop_t adcs_app_decode_star_tracker(const void *data, size_t size, adcs_star_tracker_t *msg);
/** Decode + validate a tachometer payload (n_wheels in 1..4, finite speeds, representable momenta). */
adcs_app_drop_t adcs_app_decode_wheel_tach(const void *data, size_t size, adcs_wheel_tach_t *msg);
/** Decode + validate a gyro payload (representable rate). */
adcs_app_drop_t adcs_app_decode_gyro(const void *data, size_t size, adcs_gyro_t *msg);
/** Decode + validate a wheel command payload (used by the sim side: finite torques, n_wheels in 1..4). */
adcs_app_drop_t adcs_app_decode_wheel_cmd(const void *data, size_t size, adcs_wheel_cmd_t *msg);
/**
 * Decode + validate a sensor bundle (ADCS_FSW_SENSORS, one per step): each part as its own decoder checks it (the
 * gyro only with has_gyro = 1), has_gyro 0 or 1, and every part of one step and one run (SIZE otherwise).
 */
adcs_app_drop_t adcs_app_decode_sensors(const void *data, size_t size, adcs_fsw_sensors_t *msg);
/** Decode + validate an answer bundle (ADCS_FSW_ANSWER, sim side): the command as adcs_app_decode_wheel_cmd checks
 *  it, telemetry and command of one step and one run (SIZE otherwise). */
adcs_app_drop_t adcs_app_decode_answer(const void *data, size_t size, adcs_fsw_answer_t *msg);
/** Decode + check a telemetry payload (used by the sim side). */
adcs_app_drop_t adcs_app_decode_telemetry(const void *data, size_t size, adcs_fsw_telemetry_t *msg);
/** Decode + check a run-control payload. */
adcs_app_drop_t adcs_app_decode_run_control(const void *data, size_t size, adcs_run_control_t *msg);

/**
 * Checked double -> flight scalar: adcs_r(x) when this build's numbers hold x (adcs_r_no_overflow: f64 finite,
 * f32 |x| <= FLT_MAX, fix |x| < 2^23), else the variant's NaN (the core rejects it as non-finite and keeps its
 * last good value). Never a conversion out of range.
 */
adcs_real_t adcs_app_real(double x);

/** Sensor messages of one step -> core inputs (adcs_app_real); gyro fields = NO_DATA. */
void adcs_app_sensors_to_in(const adcs_star_tracker_t *st, const adcs_wheel_tach_t *tach, adcs_fsw_in_t *in);
/** Gyro message of the step -> core inputs (call after adcs_app_sensors_to_in; NULL = no data). */
void adcs_app_gyro_to_in(const adcs_gyro_t *gyro, adcs_fsw_in_t *in);
/** Core outputs -> wheel command message tagged with the step answered and the run nonce of its sensors. */
void adcs_app_out_to_cmd(const adcs_fsw_out_t *out, int64_t step, int64_t utime, int64_t run_id, adcs_wheel_cmd_t *cmd);
/** Core outputs + link drop counters -> telemetry message tagged with the step answered and the run nonce. */
void adcs_app_out_to_tlm(const adcs_fsw_out_t *out, int64_t step, int64_t utime, int64_t run_id,
                         const int32_t drops[ADCS_APP_DROP_SLOTS], adcs_fsw_telemetry_t *tlm);
/** uint32 -> int32 with the same 32 bits (two's complement), without an out-of-range conversion. */
int32_t adcs_app_u32_bits(uint32_t x);

#ifdef __cplusplus
}
#endif

#endif /* ADCS_APP_CODEC_H */
