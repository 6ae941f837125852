/**
 * @file adcs_linalg.c
 * @brief Fixed-size linear algebra for the flight core. Every loop has a constant bound.
 */
#include "adcs/adcs_linalg.h"

adcs_vec3_t adcs_v3_zero(void)
{
    adcs_vec3_t z = {{adcs_r(0.0), adcs_r(0.0), adcs_r(0.0)}};
    return z;
}

adcs_vec3_t adcs_v3_add(adcs_vec3_t a, adcs_vec3_t b)
{
    adcs_vec3_t r;
    for (int i = 0; i < 3; ++i) { r.v[i] = adcs_add(a.v[i], b.v[i]); }
    return r;
}

adcs_vec3_t adcs_v3_sub(adcs_vec3_t a, adcs_vec3_t b)
{
    adcs_vec3_t r;
    for (int i = 0; i < 3; ++i) { r.v[i] = adcs_sub(a.v[i], b.v[i]); }
    return r;
}

adcs_vec3_t adcs_v3_scale(adcs_vec3_t a, adcs_real_t s)
{
    adcs_vec3_t r;
    for (int i = 0; i < 3; ++i) { r.v[i] = adcs_mul(a.v[i], s); }
    return r;
}

adcs_real_t adcs_v3_dot(adcs_vec3_t a, adcs_vec3_t b)
{
    adcs_real_t s = adcs_mul(a.v[0], b.v[0]);
    s = adcs_mac(a.v[1], b.v[1], s);
    return adcs_mac(a.v[2], b.v[2], s);
}

adcs_vec3_t adcs_v3_cross(adcs_vec3_t a, adcs_vec3_t b)
{
    adcs_vec3_t r;
    r.v[0] = adcs_sub(adcs_mul(a.v[1], b.v[2]), adcs_mul(a.v[2], b.v[1]));
    r.v[1] = adcs_sub(adcs_mul(a.v[2], b.v[0]), adcs_mul(a.v[0], b.v[2]));
    r.v[2] = adcs_sub(adcs_mul(a.v[0], b.v[1]), adcs_mul(a.v[1], b.v[0]));
    return r;
}

adcs_real_t adcs_v3_norm(adcs_vec3_t a)
{
    return adcs_sqrt(adcs_v3_dot(a, a));
}

int adcs_v3_isfinite(adcs_vec3_t a)
{
    return adcs_isfinite(a.v[0]) & adcs_isfinite(a.v[1]) & adcs_isfinite(a.v[2]);
}

void adcs_m3_skew(adcs_vec3_t a, adcs_mat3_t *out)
{
    const adcs_real_t z = adcs_r(0.0);
    out->m[0][0] = z;                out->m[0][1] = adcs_neg(a.v[2]); out->m[0][2] = a.v[1];
    out->m[1][0] = a.v[2];           out->m[1][1] = z;                out->m[1][2] = adcs_neg(a.v[0]);
    out->m[2][0] = adcs_neg(a.v[1]); out->m[2][1] = a.v[0];           out->m[2][2] = z;
}

adcs_vec3_t adcs_m3_mul_v3(const adcs_mat3_t *a, adcs_vec3_t x)
{
    adcs_vec3_t r;
    for (int i = 0; i < 3; ++i) {
        adcs_real_t s = adcs_mul(a->m[i][0], x.v[0]);
        s = adcs_mac(a->m[i][1], x.v[1], s);
        r.v[i] = adcs_mac(a->m[i][2], x.v[2], s);
    }
    return r;
}

adcs_vec3_t adcs_m3t_mul_v3(const adcs_mat3_t *a, adcs_vec3_t x)
{
    adcs_vec3_t r;
    for (int i = 0; i < 3; ++i) {
        adcs_real_t s = adcs_mul(a->m[0][i], x.v[0]);
        s = adcs_mac(a->m[1][i], x.v[1], s);
        r.v[i] = adcs_mac(a->m[2][i], x.v[2], s);
    }
    return r;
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

void adcs_m4_mul_bt(const adcs_mat4_t *a, const adcs_mat4_t *b, adcs_mat4_t *out)
{
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            adcs_real_t s = adcs_mul(a->m[i][0], b->m[j][0]);
            for (int k = 1; k < 4; ++k) { s = adcs_mac(a->m[i][k], b->m[j][k], s); }
            out->m[i][j] = s;
        }
    }
}

void adcs_m4_add(const adcs_mat4_t *a, const adcs_mat4_t *b, adcs_mat4_t *out)
{
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { out->m[i][j] = adcs_add(a->m[i][j], b->m[i][j]); }
    }
}

void adcs_m4_sub(const adcs_mat4_t *a, const adcs_mat4_t *b, adcs_mat4_t *out)
{
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { out->m[i][j] = adcs_sub(a->m[i][j], b->m[i][j]); }
    }
}

void adcs_m4_symmetrize(adcs_mat4_t *a)
{
    const adcs_real_t half = adcs_r(0.5);
    for (int i = 0; i < 4; ++i) {
        for (int j = i + 1; j < 4; ++j) {
            const adcs_real_t s = adcs_mul(adcs_add(a->m[i][j], a->m[j][i]), half);
            a->m[i][j] = s;
            a->m[j][i] = s;
        }
    }
}

int adcs_m4_isfinite(const adcs_mat4_t *a)
{
    int ok = 1;
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) { ok &= adcs_isfinite(a->m[i][j]); }
    }
    return ok;
}

adcs_status_t adcs_m4_spd_inverse(const adcs_mat4_t *a, adcs_real_t min_pivot, adcs_mat4_t *out)
{
    adcs_mat4_t l; /* lower Cholesky factor, a = l l^T */
    adcs_m4_zero(&l);
    for (int j = 0; j < 4; ++j) {
        adcs_real_t d = a->m[j][j];
        for (int k = 0; k < j; ++k) { d = adcs_sub(d, adcs_mul(l.m[j][k], l.m[j][k])); }
        if (!(d > min_pivot)) {
            return ADCS_E_NUMERIC; /* also catches NaN; out untouched */
        }
        l.m[j][j] = adcs_sqrt(d);
        for (int i = j + 1; i < 4; ++i) {
            adcs_real_t s = a->m[i][j];
            for (int k = 0; k < j; ++k) { s = adcs_sub(s, adcs_mul(l.m[i][k], l.m[j][k])); }
            l.m[i][j] = adcs_div(s, l.m[j][j]);
        }
    }
    /* out <- l^-1 (lower triangular), column by column by forward substitution. */
    adcs_m4_zero(out);
    for (int c = 0; c < 4; ++c) {
        for (int i = c; i < 4; ++i) {
            adcs_real_t s = (i == c) ? adcs_r(1.0) : adcs_r(0.0);
            for (int k = c; k < i; ++k) { s = adcs_sub(s, adcs_mul(l.m[i][k], out->m[k][c])); }
            out->m[i][c] = adcs_div(s, l.m[i][i]);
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
