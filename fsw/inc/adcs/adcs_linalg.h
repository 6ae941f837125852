/**
 * @file adcs_linalg.h
 * @brief Fixed-size 3-vector, 3x3 and 4x4 matrix helpers (row-major, no heap, bounded loops).
 */
#ifndef ADCS_LINALG_H
#define ADCS_LINALG_H

#include "adcs/adcs_real.h"
#include "adcs/adcs_status.h"

typedef struct { adcs_real_t v[3]; } adcs_vec3_t;      /**< 3-vector, frame given by the variable name */
typedef struct { adcs_real_t m[3][3]; } adcs_mat3_t;   /**< 3x3 matrix, m[row][col] */
typedef struct { adcs_real_t m[4][4]; } adcs_mat4_t;   /**< 4x4 matrix, m[row][col] */

/* The 3-vector helpers are static inline: they are a few instructions each and called everywhere, so a call
 * (with its by-value argument passing) would cost more than the work (measured on the Cortex-M4F). */
static inline adcs_vec3_t adcs_v3_zero(void)
{
    adcs_vec3_t z = {{adcs_r(0.0), adcs_r(0.0), adcs_r(0.0)}};
    return z;
}

static inline adcs_vec3_t adcs_v3_add(adcs_vec3_t a, adcs_vec3_t b)
{
    adcs_vec3_t r;
    for (int i = 0; i < 3; ++i) { r.v[i] = adcs_add(a.v[i], b.v[i]); }
    return r;
}

static inline adcs_vec3_t adcs_v3_sub(adcs_vec3_t a, adcs_vec3_t b)
{
    adcs_vec3_t r;
    for (int i = 0; i < 3; ++i) { r.v[i] = adcs_sub(a.v[i], b.v[i]); }
    return r;
}

static inline adcs_vec3_t adcs_v3_scale(adcs_vec3_t a, adcs_real_t s)
{
    adcs_vec3_t r;
    for (int i = 0; i < 3; ++i) { r.v[i] = adcs_mul(a.v[i], s); }
    return r;
}

static inline adcs_real_t adcs_v3_dot(adcs_vec3_t a, adcs_vec3_t b)
{
    return adcs_mac(a.v[2], b.v[2], adcs_mac(a.v[1], b.v[1], adcs_mul(a.v[0], b.v[0])));
}

static inline adcs_vec3_t adcs_v3_cross(adcs_vec3_t a, adcs_vec3_t b)
{
    adcs_vec3_t r;
    r.v[0] = adcs_sub(adcs_mul(a.v[1], b.v[2]), adcs_mul(a.v[2], b.v[1]));
    r.v[1] = adcs_sub(adcs_mul(a.v[2], b.v[0]), adcs_mul(a.v[0], b.v[2]));
    r.v[2] = adcs_sub(adcs_mul(a.v[0], b.v[1]), adcs_mul(a.v[1], b.v[0]));
    return r;
}

static inline adcs_real_t adcs_v3_norm(adcs_vec3_t a) { return adcs_sqrt(adcs_v3_dot(a, a)); }

/** 1 when every component is finite. */
static inline int adcs_v3_isfinite(adcs_vec3_t a)
{
    return adcs_fin_ok(adcs_fin_add(adcs_fin_add(adcs_fin_add(adcs_fin_start(), a.v[0]), a.v[1]), a.v[2]));
}

/** S(a): the cross-product matrix of [001 2.22], S(a) b = a x b. */
void adcs_m3_skew(adcs_vec3_t a, adcs_mat3_t *out);
/** y = a x for a 3x3 table a[row][col] and arrays (by pointer: parameter tables such as J_B, no copies). */
static inline void adcs_m3a_mul_to(const adcs_real_t a[3][3], const adcs_real_t x[3], adcs_real_t y[3])
{
    for (int i = 0; i < 3; ++i) { y[i] = adcs_mac(a[i][2], x[2], adcs_mac(a[i][1], x[1], adcs_mul(a[i][0], x[0]))); }
}

static inline adcs_vec3_t adcs_m3_mul_v3(const adcs_mat3_t *a, adcs_vec3_t x)
{
    adcs_vec3_t r = {{adcs_r(0.0), adcs_r(0.0), adcs_r(0.0)}}; /* every element written below */
    adcs_m3a_mul_to(a->m, x.v, r.v);
    return r;
}

void adcs_m3_mul(const adcs_mat3_t *a, const adcs_mat3_t *b, adcs_mat3_t *out);

void adcs_m4_identity(adcs_mat4_t *out);
void adcs_m4_zero(adcs_mat4_t *out);
/** out = a b (out may not alias a or b) */
void adcs_m4_mul(const adcs_mat4_t *a, const adcs_mat4_t *b, adcs_mat4_t *out);
/**
 * Inverse of a symmetric positive-definite 4x4 matrix by Cholesky factorisation. Only the lower triangle
 * of a is read; a and out may be the same matrix (inverse in place).
 * @return ADCS_E_NUMERIC (out zero) when a pivot is not above min_pivot.
 */
adcs_status_t adcs_m4_spd_inverse(const adcs_mat4_t *a, adcs_real_t min_pivot, adcs_mat4_t *out);

#endif /* ADCS_LINALG_H */
