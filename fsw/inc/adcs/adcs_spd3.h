/**
 * @file adcs_spd3.h
 * @brief 3x3 symmetric positive-definite matrices: Cholesky test and inverse (no heap, bounded loops).
 *
 * Used by the parameter validation (inertia must be positive definite), the EKF tangent-space innovation
 * gate and the wheel pseudo-inverse (Gram matrix of the enabled spin axes).
 */
#ifndef ADCS_SPD3_H
#define ADCS_SPD3_H

#include "adcs/adcs_linalg.h"
#include "adcs/adcs_status.h"

/**
 * Inverse of a symmetric positive-definite 3x3 matrix by Cholesky factorisation (only the lower triangle
 * of a is read). out may alias a.
 * @return ADCS_E_NUMERIC (out untouched) when a pivot is not above min_pivot (also for NaN entries).
 */
adcs_status_t adcs_m3_spd_inverse(const adcs_mat3_t *a, adcs_real_t min_pivot, adcs_mat3_t *out);

/** 1 when a is finite, symmetric within sym_tol and positive definite (every Cholesky pivot > min_pivot). */
int adcs_m3_is_spd(const adcs_mat3_t *a, adcs_real_t sym_tol, adcs_real_t min_pivot);

#endif /* ADCS_SPD3_H */
