/**
 * @file adcs_table_image.h
 * @brief The FSW parameter table as it travels and is stored: a numeric-variant-independent image (doubles,
 *        int32, int64 in the stored units of adcs_table_fields.h), its identification, the range check of
 *        every field and its CRC-32. The model is cFE Table Services: a default image, validation before
 *        activation, a CRC reported in telemetry (docs/tables.md).
 *
 * Pure C99, no heap, no I/O, no strings: linked by the flight core of every variant and by the PIL image.
 * Names, units and scenario keys of the fields are in adcs_table_meta.h (host side only).
 */
#ifndef ADCS_TABLE_IMAGE_H
#define ADCS_TABLE_IMAGE_H

#include <stddef.h>
#include <stdint.h>

#include "adcs/adcs_status.h"
#include "adcs/adcs_table_fields.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Layout version: the field set and order of ADCS_TABLE_FIELDS (also the fsw_table_t LCM fingerprint). */
/* cppcheck-suppress misra-c2012-2.5 ; interface macro, docs/deviations.md */
#define ADCS_TABLE_LAYOUT_VERSION 1

/* Storage type of one element per kind (token-pasted from the kind name). */
/* cppcheck-suppress misra-c2012-2.5 ; used through ##, docs/deviations.md */
#define ADCS_TI_TYPE_ADCS_TK_REAL double
/* cppcheck-suppress misra-c2012-2.5 ; used through ##, docs/deviations.md */
#define ADCS_TI_TYPE_ADCS_TK_COV double
/* cppcheck-suppress misra-c2012-2.5 ; used through ##, docs/deviations.md */
#define ADCS_TI_TYPE_ADCS_TK_HGAIN double
/* cppcheck-suppress misra-c2012-2.5 ; used through ##, docs/deviations.md */
#define ADCS_TI_TYPE_ADCS_TK_INT int32_t
/* cppcheck-suppress misra-c2012-2.5 ; used through ##, docs/deviations.md */
#define ADCS_TI_TYPE_ADCS_TK_BOOL int32_t
/* cppcheck-suppress misra-c2012-2.5 ; used through ##, docs/deviations.md */
#define ADCS_TI_TYPE_ADCS_TK_ENUM int32_t
/* cppcheck-suppress misra-c2012-2.5 ; used through ##, docs/deviations.md */
#define ADCS_TI_TYPE_ADCS_TK_TIME int64_t

#define ADCS_TI_MEMBER(name, member, kind, count, ...) ADCS_TI_TYPE_##kind name[count];
#define ADCS_TI_ID(name, ...) ADCS_TF_ID_##name,

/** The table image: one array per field, in registry order, stored units. */
typedef struct {
    ADCS_TABLE_FIELDS(ADCS_TI_MEMBER)
} adcs_table_image_t;

/** Field identifiers, in registry order. */
typedef enum {
    ADCS_TABLE_FIELDS(ADCS_TI_ID)
    ADCS_TABLE_N_FIELDS
} adcs_table_field_id_t;

/** What the core needs of a field (no strings): where it is in the image, its kind, size and bounds. */
typedef struct {
    uint16_t offset;  /**< [B] offsetof(adcs_table_image_t, name) */
    uint8_t kind;     /**< ADCS_TK_* */
    uint8_t count;    /**< elements */
    uint8_t flags;    /**< ADCS_TF_* */
    double lo;        /**< bound, stored unit (open when ADCS_TF_LO_OPEN) */
    double hi;        /**< bound, stored unit (closed) */
} adcs_table_field_info_t;

/** Registry order, ADCS_TABLE_N_FIELDS entries. */
extern const adcs_table_field_info_t adcs_table_field_info[ADCS_TABLE_N_FIELDS];

/**
 * Why a table was refused: the field and element (for a bound) or the rule across fields (adcs_params.c),
 * with the offending value. field = -1 when the rule concerns no single field.
 */
typedef struct {
    int32_t field;    /**< adcs_table_field_id_t, or -1 */
    int32_t element;  /**< element index within the field, or -1 */
    int32_t rule;     /**< ADCS_TABLE_RULE_* */
    double value;     /**< the offending value (stored unit), 0 when not applicable */
} adcs_table_diag_t;

/* Rules (adcs_table_diag_t.rule). Names and messages: adcs_table_meta.h. */
#define ADCS_TABLE_RULE_NONE 0          /**< accepted */
#define ADCS_TABLE_RULE_NONFINITE 1     /**< NaN or infinite element */
#define ADCS_TABLE_RULE_BOUND 2         /**< element outside [lo, hi] (or (lo, hi]) */
#define ADCS_TABLE_RULE_NOT_INTEGER 3   /**< bool / enum outside its values */
#define ADCS_TABLE_RULE_REPRESENT 4     /**< value not representable in this numeric variant */
#define ADCS_TABLE_RULE_INERTIA 5       /**< J_B not symmetric positive definite */
#define ADCS_TABLE_RULE_Q_UNIT 6        /**< q_ref not unit within 1e-6 */
#define ADCS_TABLE_RULE_W_REF 7         /**< |w_ref_i| above w_meas_max_rad_s */
#define ADCS_TABLE_RULE_AXIS_UNIT 8     /**< a wheel axis not unit within 1e-4 */
#define ADCS_TABLE_RULE_AXIS_PARALLEL 9 /**< two wheel axes parallel (or anti-parallel) */
#define ADCS_TABLE_RULE_SPAN 10         /**< enabled wheels do not span 3 axes for a 3-axis controller */
#define ADCS_TABLE_RULE_NO_WHEEL 11     /**< no wheel enabled, or wheel_enabled set beyond n_wheels */
#define ADCS_TABLE_RULE_H_MEAS 12       /**< h_meas_max_Nms below a wheel's h_max */
#define ADCS_TABLE_RULE_GAIN_SPD 13     /**< a robust gain matrix not symmetric positive definite */
#define ADCS_TABLE_RULE_PID_KI 14       /**< robust PID k_i must be > 0 [001 3.21] */
#define ADCS_TABLE_RULE_RD_HYST 15      /**< rd_enter_rad_s must exceed rd_exit_rad_s */
#define ADCS_TABLE_RULE_FALLBACK 16     /**< st_fallback_us below st_outage_us */
#define ADCS_TABLE_RULE_MODULE 17       /**< a module's own validation refused the derived table */
/* cppcheck-suppress misra-c2012-2.5 ; interface macro, docs/deviations.md */
#define ADCS_TABLE_RULE_LAYOUT 18       /**< image of another layout version */
/* cppcheck-suppress misra-c2012-2.5 ; interface macro, docs/deviations.md */
#define ADCS_TABLE_RULE_CRC 19          /**< image CRC does not match its content */
/* cppcheck-suppress misra-c2012-2.5 ; interface macro, docs/deviations.md */
#define ADCS_TABLE_N_RULES 20

/** Identification of a table image: issuer's content version and the image CRC. */
typedef struct {
    int32_t version;  /**< [-] content revision chosen by the issuer (echoed in telemetry) */
    uint32_t crc;     /**< [-] adcs_table_image_crc of the image */
} adcs_table_id_t;

/**
 * Range check of every element of every field, in registry order: finite, within its bounds, integer kinds
 * within their values. Stops at the first violation (diag says which). Rules across fields are checked by
 * adcs_params_check on the converted table.
 * @return ADCS_OK, ADCS_E_NULL, or ADCS_E_PARAM with diag filled (diag may be NULL).
 */
adcs_status_t adcs_table_image_check(const adcs_table_image_t *img, adcs_table_diag_t *diag);

/**
 * CRC-32 (IEEE 802.3, reflected, as zlib's crc32) of the canonical encoding of the image: every element of
 * every field in registry order, big endian, doubles as their IEEE 754 bit pattern, int32 in 4 bytes, int64 in
 * 8. Independent of struct padding and of the host: the sender and every receiver compute the same value.
 */
uint32_t adcs_table_image_crc(const adcs_table_image_t *img);

/** CRC-32 (IEEE, reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF) continued from crc (0 to
 *  start), table-driven (1 KiB of constants). */
uint32_t adcs_crc32(uint32_t crc, const uint8_t *data, size_t n);

/** The UYS-1 default image [001] (fsw/table/adcs_cfg_uys1_image.c): what a flight image boots with. */
void adcs_cfg_uys1_image(adcs_table_image_t *img);

#ifdef __cplusplus
}
#endif

#endif /* ADCS_TABLE_IMAGE_H */
