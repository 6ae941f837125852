/**
 * @file adcs_wheels.c
 * @brief Wheel allocation by pseudo-inverse of the enabled-wheel geometry and per-wheel limits.
 *
 * Allocation: when the enabled axes span 3-D, tau = -A^T (A A^T)^-1 u (minimum-norm exact solution).
 * Otherwise (fewer than 3 independent wheels) the body torque cannot be met; the damped least-squares
 * tau = -(A^T A + lambda I)^-1 A^T u gives the best reachable torque in the span of the axes
 * (lambda = 1e-6 relative to unit axes: a 1e-6 relative shrink, bounded gain for nearly parallel axes).
 * Limits per wheel, in order: clip |tau| <= torque_max, then refuse the part of tau that would take the
 * wheel past |h| = h_max over the step (h + tau dt stays within [-h_max, h_max]; a wheel already beyond
 * the limit may only be commanded back toward it). Excluded wheels get exactly 0.
 */
#include "adcs/adcs_wheels.h"
#include "adcs/adcs_check.h"

#include <stddef.h>

#include "adcs/adcs_spd3.h"

#define ADCS_WHEELS_AXIS_TOL 1.0e-4
#define ADCS_WHEELS_GRAM_MIN_PIVOT 1.0e-6
#define ADCS_WHEELS_DAMPING 1.0e-6

void adcs_wheels_params_default(adcs_wheels_params_t *p, double dt_s)
{
    if (p == NULL) {
        return;
    }
    p->n_wheels = 3;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        p->axis_B[j] = adcs_v3_zero();
        if (j < 3) {
            p->axis_B[j].v[j] = adcs_r(1.0);
        }
        p->enabled[j] = (j < 3) ? (int32_t)1 : (int32_t)0;
    }
    p->torque_max_Nm = adcs_r(2.0e-3);
    p->h_max_Nms = adcs_r(30.0e-3);
    p->dt_s = adcs_r(dt_s);
}

adcs_status_t adcs_wheels_params_validate(const adcs_wheels_params_t *p)
{
    if (p == NULL) {
        return ADCS_E_NULL;
    }
    if ((p->n_wheels < 1) || (p->n_wheels > ADCS_WHEELS_MAX)) {
        return ADCS_E_PARAM;
    }
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if ((p->enabled[j] != 0) && (p->enabled[j] != 1)) {
            return ADCS_E_PARAM;
        }
        if (j < p->n_wheels) {
            if (adcs_v3_isfinite(p->axis_B[j]) == 0) {
                return ADCS_E_PARAM;
            }
            const adcs_real_t n = adcs_v3_norm(p->axis_B[j]);
            if (adcs_abs(adcs_sub(n, adcs_r(1.0))) > adcs_r(ADCS_WHEELS_AXIS_TOL)) {
                return ADCS_E_PARAM;
            }
        }
    }
    if (!adcs_in_range(p->torque_max_Nm, 1.0e-9, 10.0) || !adcs_in_range(p->h_max_Nms, 1.0e-9, 1000.0) ||
        !adcs_in_range(p->dt_s, 1.0e-6, 10.0)) {
        return ADCS_E_PARAM;
    }
    return ADCS_OK;
}

void adcs_wheels_init(adcs_wheels_state_t *s)
{
    if (s == NULL) {
        return;
    }
    s->torque_clip_count = 0;
    s->momentum_limit_count = 0;
    s->rank_deficient_count = 0;
}

/* tau = -A^T (A A^T)^-1 u; ADCS_E_NUMERIC when the enabled axes do not span 3-D. */
static adcs_status_t alloc_exact(const adcs_wheels_params_t *p, const int32_t en[ADCS_WHEELS_MAX],
                                 adcs_vec3_t u, adcs_torque_t tau[ADCS_WHEELS_MAX])
{
    adcs_mat3_t g;
    adcs_mat3_t gi;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            adcs_real_t acc = adcs_r(0.0);
            for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
                if (en[j] != 0) {
                    acc = adcs_mac(p->axis_B[j].v[r], p->axis_B[j].v[c], acc);
                }
            }
            g.m[r][c] = acc;
        }
    }
    if (adcs_m3_spd_inverse(&g, adcs_r(ADCS_WHEELS_GRAM_MIN_PIVOT), &gi) != ADCS_OK) {
        return ADCS_E_NUMERIC;
    }
    const adcs_vec3_t x = adcs_m3_mul_v3(&gi, u);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        tau[j] = (en[j] != 0) ? adcs_neg(adcs_v3_dot(p->axis_B[j], x)) : adcs_r(0.0);
    }
    return ADCS_OK;
}

/* tau = -(A^T A + lambda I)^-1 A^T u over the enabled wheels (disabled rows decoupled, result 0). */
static void alloc_damped(const adcs_wheels_params_t *p, const int32_t en[ADCS_WHEELS_MAX], adcs_vec3_t u,
                         adcs_torque_t tau[ADCS_WHEELS_MAX])
{
    adcs_mat4_t m;
    adcs_mat4_t mi;
    adcs_real_t b[ADCS_WHEELS_MAX];
    for (int i = 0; i < ADCS_WHEELS_MAX; ++i) {
        b[i] = (en[i] != 0) ? adcs_v3_dot(p->axis_B[i], u) : adcs_r(0.0);
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            adcs_real_t e = adcs_r(0.0);
            if ((en[i] != 0) && (en[j] != 0)) {
                e = adcs_v3_dot(p->axis_B[i], p->axis_B[j]);
            }
            if (i == j) {
                e = (en[i] != 0) ? adcs_add(e, adcs_r(ADCS_WHEELS_DAMPING)) : adcs_r(1.0);
            }
            m.m[i][j] = e;
        }
    }
    if (adcs_m4_spd_inverse(&m, adcs_r(0.5 * ADCS_WHEELS_DAMPING), &mi) != ADCS_OK) {
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { tau[j] = adcs_r(0.0); }
        return;
    }
    for (int i = 0; i < ADCS_WHEELS_MAX; ++i) {
        adcs_real_t acc = adcs_r(0.0);
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { acc = adcs_mac(mi.m[i][j], b[j], acc); }
        tau[i] = (en[i] != 0) ? adcs_neg(acc) : adcs_r(0.0);
    }
}

/* Limit one wheel's torque so that h + tau dt stays in [-h_max, h_max] (never pushes further out). */
static adcs_torque_t limit_momentum(adcs_torque_t tau, adcs_torque_t h, const adcs_wheels_params_t *p)
{
    if (tau > adcs_r(0.0)) {
        const adcs_torque_t room = adcs_div(adcs_sub(p->h_max_Nms, h), p->dt_s);
        return adcs_min(tau, adcs_max(room, adcs_r(0.0)));
    }
    if (tau < adcs_r(0.0)) {
        const adcs_torque_t room = adcs_div(adcs_sub(adcs_neg(p->h_max_Nms), h), p->dt_s);
        return adcs_max(tau, adcs_min(room, adcs_r(0.0)));
    }
    return tau;
}

adcs_status_t adcs_wheels_step(const adcs_wheels_params_t *p, adcs_wheels_state_t *s, const adcs_wheels_in_t *in,
                               adcs_wheels_out_t *out)
{
    if ((p == NULL) || (s == NULL) || (in == NULL) || (out == NULL)) {
        return ADCS_E_NULL;
    }
    int32_t n_en = 0;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        const int32_t en = ((j < p->n_wheels) && (p->enabled[j] != 0) && (in->enabled[j] != 0)) ? (int32_t)1 : (int32_t)0;
        out->enabled[j] = en;
        out->torque_Nm[j] = adcs_r(0.0);
        n_en = n_en + en;
    }
    out->clipped = 0;
    out->momentum_limited = 0;
    out->rank_deficient = 0;
    out->torque_B_achieved = adcs_v3_zero();
    if ((n_en == 0) || (adcs_v3_isfinite(in->torque_B) == 0)) {
        return (n_en == 0) ? ADCS_OK : ADCS_E_INPUT;
    }
    adcs_torque_t tau[ADCS_WHEELS_MAX];
    if (alloc_exact(p, out->enabled, in->torque_B, tau) != ADCS_OK) {
        out->rank_deficient = 1;
        adcs_count_inc(&s->rank_deficient_count);
        alloc_damped(p, out->enabled, in->torque_B, tau);
    }
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if (out->enabled[j] == 0) {
            continue;
        }
        adcs_torque_t t = adcs_clamp(tau[j], adcs_neg(p->torque_max_Nm), p->torque_max_Nm);
        if (!adcs_isfinite(tau[j])) {
            t = adcs_r(0.0);
        }
        if (t != tau[j]) {
            out->clipped = out->clipped + 1;
            adcs_count_inc(&s->torque_clip_count);
        }
        const adcs_torque_t tl = adcs_isfinite(in->h_Nms[j]) ? limit_momentum(t, in->h_Nms[j], p) : adcs_r(0.0);
        if (tl != t) {
            out->momentum_limited = out->momentum_limited + 1;
            adcs_count_inc(&s->momentum_limit_count);
        }
        out->torque_Nm[j] = tl;
        /* u = -A tau */
        out->torque_B_achieved = adcs_v3_sub(out->torque_B_achieved, adcs_v3_scale(p->axis_B[j], tl));
    }
    return ADCS_OK;
}
