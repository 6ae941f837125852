/**
 * @file adcs_table_meta.h
 * @brief Host-side description of the FSW parameter table fields (names, units, scenario keys, value names,
 *        documentation) and of the validation rules, from the registry adcs_table_fields.h. Used by the apps,
 *        the sim's scenario loader and adcs_table_tool; never linked into a flight image.
 */
#ifndef ADCS_TABLE_META_H
#define ADCS_TABLE_META_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "adcs/adcs_table_image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    const char *name;   /**< table field name (image, LCM, fsw_table.toml) */
    const char *member; /**< place in adcs_fsw_params_t */
    const char *unit;   /**< stored unit */
    const char *key;    /**< [fsw] scenario key, "" when the field is not set there */
    int xform;          /**< ADCS_TX_* */
    double scale;       /**< factor of the transform */
    const char *enums;  /**< value names, see adcs_table_fields.h */
    const char *doc;    /**< one line */
} adcs_table_meta_t;

/** Registry order, ADCS_TABLE_N_FIELDS entries (info: adcs_table_field_info). */
extern const adcs_table_meta_t adcs_table_meta[ADCS_TABLE_N_FIELDS];

/** Field id of a table field name, or -1. */
int adcs_table_find_name(const char *name);
/** Field id of a scenario [fsw] key, or -1. */
int adcs_table_find_key(const char *key);
/** Short name of a rule (ADCS_TABLE_RULE_*), e.g. "bound". */
const char *adcs_table_rule_name(int32_t rule);
/** What a rule means, one sentence. */
const char *adcs_table_rule_text(int32_t rule);
/** Value of an enum or bool field from its name ("mekf", "true"); 0 on success, -1 when unknown. */
int adcs_table_enum_value(int field, const char *name, int32_t *value);
/** Name of value v of an enum field (the first alias) into buf; "" when the field has no names. */
const char *adcs_table_enum_name(int field, int32_t v, char *buf, size_t n);
/** The names an enum field accepts, ", "-separated, into buf. */
const char *adcs_table_enum_list(int field, char *buf, size_t n);
/**
 * One-line message for a refused table: the field (table name and scenario key), the element, the value, the
 * bound or rule and the unit, e.g. "kd (fsw.kd) = 2000 1/s: out of bound [0, 1000] 1/s". Returns buf.
 */
const char *adcs_table_diag_format(const adcs_table_diag_t *d, char *buf, size_t n);
/** Element e of field f of img as a double (integers converted exactly up to 2^53). */
double adcs_table_get(const adcs_table_image_t *img, int f, int e);
/** Set element e of field f (integer kinds: v must be integral; no range check here). */
void adcs_table_set(adcs_table_image_t *img, int f, int e, double v);

/**
 * The image as TOML, human readable: every field under its table name in its stored unit, a comment with the
 * unit and the scenario key, enums by name, matrices as arrays of rows; an [id] table with version and CRC.
 * @return 0, or -1 on a write error.
 */
int adcs_table_write_toml(FILE *f, const adcs_table_image_t *img, const adcs_table_id_t *id);

#ifdef __cplusplus
}
#endif

#endif /* ADCS_TABLE_META_H */
