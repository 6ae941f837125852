/**
 * @file adcs_app_codec.h
 * @brief The boundary between LCM messages and the flight core: validation of decoded messages, conversion
 *        to adcs_fsw_in_t and from adcs_fsw_out_t. Shared by the LCM node (adcs_fsw_node), the sim's in-process
 *        link, the replay tool and the PIL image so every path produces bit-identical telemetry. The parameter
 *        table's message is adcs_app_table.h.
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

/** Shared checks of a decoded payload: size >= 8, lcm-gen fingerprint, decode result, no trailing bytes. */
adcs_app_drop_t adcs_app_check_decode(const void *data, size_t size, int64_t hash, int decoded);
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

#ifdef __cplusplus
}
#endif

#endif /* ADCS_APP_CODEC_H */
