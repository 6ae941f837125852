/**
 * @file adcs_params.h
 * @brief The FSW parameter table in the numeric variant: conversion from the table image, validation with a
 *        diagnosis (per-field bounds of the registry, rules across fields, the modules' own checks) and the
 *        derived module tables (docs/tables.md).
 */
#ifndef ADCS_PARAMS_H
#define ADCS_PARAMS_H

#include "adcs/adcs_fsw.h"
#include "adcs/adcs_table_image.h"

/**
 * Convert an image into a parameter table of this numeric variant: adcs_table_image_check (bounds of every
 * element, in the image's doubles), then every element with its kind's conversion (adcs_r, adcs_cov_r,
 * adcs_hgain_r, integers as they are), refusing a value the variant cannot represent (overflow, or a non-zero
 * value that becomes 0: ADCS_TABLE_RULE_REPRESENT). p is zeroed first, so the bytes of a converted table
 * (padding included) depend only on the image. Derived entries are left for adcs_fsw_table_load.
 * @return ADCS_OK, ADCS_E_NULL, or ADCS_E_PARAM with diag (may be NULL) saying which field, element and rule.
 */
adcs_status_t adcs_params_from_image(const adcs_table_image_t *img, adcs_fsw_params_t *p, adcs_table_diag_t *diag);

/**
 * Everything a table must satisfy before activation: every field within its registry bounds (in the
 * variant), the rules across fields (ADCS_TABLE_RULE_INERTIA .. _FALLBACK) and the modules' own validation of
 * the derived tables (ADCS_TABLE_RULE_MODULE). Stops at the first violation.
 * @return ADCS_OK, ADCS_E_NULL, or ADCS_E_PARAM with diag (may be NULL).
 */
adcs_status_t adcs_params_check(const adcs_fsw_params_t *p, adcs_table_diag_t *diag);

/** Fill the derived entries of p from its table entries (module periods, limits, inertia copies, gain forms). */
void adcs_params_derive(adcs_fsw_params_t *p);

#endif /* ADCS_PARAMS_H */
