/**
 * @file adcs_spd3.c
 * @brief 3x3 SPD Cholesky test and inverse. Every loop has a constant bound.
 */
#include "adcs/adcs_spd3.h"

#include <stddef.h>

/* Lower Cholesky factor l of a (a = l l^T). Returns ADCS_E_NUMERIC when a pivot is not above min_pivot. */
static adcs_status_t spd3_cholesky(const adcs_mat3_t *a, adcs_real_t min_pivot, adcs_mat3_t *l)
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) { l->m[i][j] = adcs_r(0.0); }
    }
    for (int j = 0; j < 3; ++j) {
        adcs_real_t d = a->m[j][j];
        for (int k = 0; k < j; ++k) { d = adcs_sub(d, adcs_mul(l->m[j][k], l->m[j][k])); }
        if (!(d > min_pivot)) {
            /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
            return ADCS_E_NUMERIC; /* also catches NaN */
        }
        l->m[j][j] = adcs_sqrt(d);
        for (int i = j + 1; i < 3; ++i) {
            adcs_real_t s = a->m[i][j];
            for (int k = 0; k < j; ++k) { s = adcs_sub(s, adcs_mul(l->m[i][k], l->m[j][k])); }
            l->m[i][j] = adcs_div(s, l->m[j][j]);
        }
    }
    return ADCS_OK;
}

adcs_status_t adcs_m3_spd_inverse(const adcs_mat3_t *a, adcs_real_t min_pivot, adcs_mat3_t *out)
{
    if ((a == NULL) || (out == NULL)) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    adcs_mat3_t l;
    adcs_mat3_t linv;
    const adcs_status_t st = spd3_cholesky(a, min_pivot, &l);
    if (st != ADCS_OK) {
        return st; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) { linv.m[i][j] = adcs_r(0.0); }
    }
    /* Forward substitution, one column of l^-1 at a time. */
    for (int c = 0; c < 3; ++c) {
        for (int i = c; i < 3; ++i) {
            adcs_real_t s = (i == c) ? adcs_r(1.0) : adcs_r(0.0);
            for (int k = c; k < i; ++k) { s = adcs_sub(s, adcs_mul(l.m[i][k], linv.m[k][c])); }
            linv.m[i][c] = adcs_div(s, l.m[i][i]);
        }
    }
    /* a^-1 = l^-T l^-1 */
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            adcs_real_t s = adcs_r(0.0);
            for (int k = 0; k < 3; ++k) { s = adcs_mac(linv.m[k][i], linv.m[k][j], s); }
            out->m[i][j] = s;
        }
    }
    return ADCS_OK;
}

int adcs_m3_is_spd(const adcs_mat3_t *a, adcs_real_t sym_tol, adcs_real_t min_pivot)
{
    if (a == NULL) {
        return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            if (adcs_isfinite(a->m[i][j]) == 0) {
                return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return */
            }
            if (adcs_abs(adcs_sub(a->m[i][j], a->m[j][i])) > sym_tol) {
                return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return */
            }
        }
    }
    adcs_mat3_t l;
    return (spd3_cholesky(a, min_pivot, &l) == ADCS_OK) ? 1 : 0;
}
