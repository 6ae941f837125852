/**
 * @file adcs_params.h
 * @brief The FSW parameter table in the numeric variant: conversion from the table image, validation with a
 *        diagnosis (per-field bounds of the registry, rules across fields, the modules' own checks) and the
 *        derived module tables (docs/tables.md).
 *
 * Every field of the registry (adcs_table_fields.h) is a member of adcs_fsw_params_t of exactly its count of
 * elements (checked at compile time in adcs_params.c); the other members are derived from them
 * (adcs_params_derive). The registry bounds are the real bounds: a table within them that passes the rules
 * across fields also passes every module's own validation (tests/fsw/test_adcs_params.c walks every field).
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
 * the derived tables (ADCS_TABLE_RULE_MODULE). Stops at the first violation. Derived entries of p are not
 * read (they are derived on copies), so p may or may not have been through adcs_params_derive.
 * @return ADCS_OK, ADCS_E_NULL, or ADCS_E_PARAM with diag (may be NULL).
 */
adcs_status_t adcs_params_check(const adcs_fsw_params_t *p, adcs_table_diag_t *diag);

/**
 * Fill the derived entries of p from its table entries: the module periods (dt_s), the EKF form (estimator),
 * the MEKF inertia, inverse inertia and gyro flag, the laws' torque limit (the smallest torque_max_Nm of the
 * installed wheels), the robust laws' integral flag (0 PD-type, 1 PID-type) and the laws' principal inertia.
 */
void adcs_params_derive(adcs_fsw_params_t *p);

/** The PD-empirical law's table: kp, kd and the principal inertia diag(J_B). */
void adcs_params_pd(const adcs_fsw_params_t *p, adcs_ctrl_pd_params_t *pd);

/** [N m] The smallest torque_max_Nm of the installed wheels: the per-axis clamp of every control law. */
adcs_torque_t adcs_params_u_max(const adcs_wheels_params_t *w);

/**
 * 1 when every table entry the estimators use (estimator, gyro, dt_s, J_B and the ekf and mekf fields of the
 * registry) has the same bytes in a and b: a table load then keeps the estimate.
 */
int adcs_params_same_estimation(const adcs_fsw_params_t *a, const adcs_fsw_params_t *b);

#endif /* ADCS_PARAMS_H */
