/**
 * @file adcs_app_table.h
 * @brief The FSW parameter table on the link: fsw_table_t (lcmtypes/fsw_table_t.lcm, generated from the
 *        registry) <-> the table image, its checks on reception (fingerprint, size, layout version, CRC-32), its
 *        activation in the flight core through an inactive buffer, and the fsw_table_status_t answer.
 *        Shared by the FSW node, the sim's in-process link, the replay tool and the PIL image (docs/tables.md).
 */
#ifndef ADCS_APP_TABLE_H
#define ADCS_APP_TABLE_H

#include <stddef.h>
#include <stdint.h>

#include "adcs/adcs_fsw.h"
#include "adcs/adcs_fsw_table.h"
#include "adcs/adcs_table_image.h"
#include "adcs_app_codec.h"
#include "adcs_fsw_table_status_t.h"
#include "adcs_fsw_table_t.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Image -> message: every field, layout version, the given version, utime and run_id, and the image CRC. */
void adcs_app_table_to_msg(const adcs_table_image_t *img, int32_t version, int64_t utime, int64_t run_id,
                           adcs_fsw_table_t *msg);

/**
 * Message -> image and identification. Refuses (diag rule ADCS_TABLE_RULE_LAYOUT or _CRC, field -1) a table
 * of another layout version or whose crc32 does not match its content; bounds are not checked here.
 * @return ADCS_OK or ADCS_E_PARAM.
 */
adcs_status_t adcs_app_table_from_msg(const adcs_fsw_table_t *msg, adcs_table_image_t *img, adcs_table_id_t *id,
                                      adcs_table_diag_t *diag);

/** Decode + check a received fsw_table_t payload (fingerprint, size); ADCS_APP_DROP_NONE when usable. */
adcs_app_drop_t adcs_app_decode_table(const void *data, size_t size, adcs_fsw_table_t *msg);
/** Decode + check a received fsw_table_status_t payload (the sim side). */
adcs_app_drop_t adcs_app_decode_table_status(const void *data, size_t size, adcs_fsw_table_status_t *msg);

/**
 * Load an image into the flight core: convert it into the caller's inactive buffer (adcs_params_from_image)
 * and hand that to adcs_fsw_table_load (validation, then activation between steps, or refusal with the active
 * table kept). inactive must not be the active table; it is the caller's static buffer (no large stack frame).
 * @return ADCS_OK, or ADCS_E_PARAM with diag filled.
 */
adcs_status_t adcs_app_table_activate(adcs_fsw_state_t *fsw, adcs_fsw_params_t *inactive,
                                      const adcs_table_image_t *img, const adcs_table_id_t *id,
                                      adcs_table_diag_t *diag);

/** The answer to a received table: its identification, the verdict (status_code: fsw_table_status_t STATUS_*),
 *  the diagnosis, and the active table's identification and counters from the core state. */
void adcs_app_table_status(const adcs_fsw_table_t *msg, int8_t status_code, const adcs_table_diag_t *diag,
                           const adcs_fsw_state_t *fsw, adcs_fsw_table_status_t *st);

#ifdef __cplusplus
}
#endif

#endif /* ADCS_APP_TABLE_H */
