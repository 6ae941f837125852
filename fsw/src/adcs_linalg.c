/**
 * @file adcs_linalg.c
 * @brief Fixed-size linear algebra for the flight core. Every loop has a constant bound.
 */
#include "adcs/adcs_linalg.h"

void adcs_m3_skew(adcs_vec3_t a, adcs_mat3_t *out)
{
    const adcs_real_t z = adcs_r(0.0);
    out->m[0][0] = z;                out->m[0][1] = adcs_neg(a.v[2]); out->m[0][2] = a.v[1];
    out->m[1][0] = a.v[2];           out->m[1][1] = z;                out->m[1][2] = adcs_neg(a.v[0]);
    out->m[2][0] = adcs_neg(a.v[1]); out->m[2][1] = a.v[0];           out->m[2][2] = z;
}

void adcs_m3_mul(const adcs_mat3_t *a, const adcs_mat3_t *b, adcs_mat3_t *out)
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            adcs_real_t s = adcs_mul(a->m[i][0], b->m[0][j]);
            s = adcs_mac(a->m[i][1], b->m[1][j], s);
            out->m[i][j] = adcs_mac(a->m[i][2], b->m[2][j], s);
        }
    }
}

void adcs_m4_zero(adcs_mat4_t *out)
{
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { out->m[i][j] = adcs_r(0.0); }
    }
}

void adcs_m4_identity(adcs_mat4_t *out)
{
    adcs_m4_zero(out);
    for (int i = 0; i < 4; ++i) { out->m[i][i] = adcs_r(1.0); }
}

void adcs_m4_mul(const adcs_mat4_t *a, const adcs_mat4_t *b, adcs_mat4_t *out)
{
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            adcs_real_t s = adcs_mul(a->m[i][0], b->m[0][j]);
            for (int k = 1; k < 4; ++k) { s = adcs_mac(a->m[i][k], b->m[k][j], s); }
            out->m[i][j] = s;
        }
    }
}

adcs_status_t adcs_m4_spd_inverse(const adcs_mat4_t *a, adcs_real_t min_pivot, adcs_mat4_t *out)
{
    /* The lower Cholesky factor l (a = l l^T) lives in out, transposed in its strict upper triangle, and its
     * diagonal in d: no 4x4 factor on the stack. Only the lower triangle of a is read, and it is read before
     * out's lower triangle is written: a and out may be the same matrix. */
    adcs_real_t d[4];
    for (int j = 0; j < 4; ++j) {
        adcs_real_t p = a->m[j][j];
        for (int k = 0; k < j; ++k) { p = adcs_sub(p, adcs_mul(out->m[k][j], out->m[k][j])); }
        if (!(p > min_pivot)) {
            adcs_m4_zero(out); /* no partial factor is left behind */
            /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
            return ADCS_E_NUMERIC; /* also catches NaN */
        }
        d[j] = adcs_sqrt(p);
        for (int i = j + 1; i < 4; ++i) {
            adcs_real_t s = a->m[i][j];
            for (int k = 0; k < j; ++k) { s = adcs_sub(s, adcs_mul(out->m[k][i], out->m[k][j])); }
            out->m[j][i] = adcs_div(s, d[j]);
        }
    }
    /* Lower triangle of out <- l^-1, column by column by forward substitution (l^T stays above it). */
    for (int c = 0; c < 4; ++c) {
        for (int i = c; i < 4; ++i) {
            adcs_real_t s = (i == c) ? adcs_r(1.0) : adcs_r(0.0);
            for (int k = c; k < i; ++k) { s = adcs_sub(s, adcs_mul(out->m[k][i], out->m[k][c])); }
            out->m[i][c] = adcs_div(s, d[i]);
        }
    }
    /* a^-1 = l^-T l^-1, in place: entry (i, j), i <= j, needs l^-1 at rows >= j of columns i and j, which
     * later entries of this order never overwrite (they go to the upper triangle or to a finished diagonal). */
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i <= j; ++i) {
            adcs_real_t s = adcs_r(0.0);
            for (int k = j; k < 4; ++k) { s = adcs_mac(out->m[k][i], out->m[k][j], s); }
            out->m[i][j] = s;
        }
    }
    for (int i = 1; i < 4; ++i) {
        for (int j = 0; j < i; ++j) { out->m[i][j] = out->m[j][i]; }
    }
    return ADCS_OK;
}
