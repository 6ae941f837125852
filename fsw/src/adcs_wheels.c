/**
 * @file adcs_wheels.c
 * @brief Wheel allocation by pseudo-inverse of the enabled-wheel geometry and per-wheel limits.
 *
 * Allocation: when the enabled axes span 3-D, tau = -A^T (A A^T)^-1 u (minimum-norm exact solution).
 * Otherwise (fewer than 3 independent wheels) the body torque cannot be met; the damped least-squares
 * tau = -(A^T A + lambda I)^-1 A^T u gives the best reachable torque in the span of the axes
 * (lambda = 1e-6 relative to unit axes: a 1e-6 relative shrink, bounded gain for nearly parallel axes).
 * Limits (adcs_wheels.h): LIMIT_CLIP per wheel, in order: clip |tau| <= torque_max, then refuse the part of
 * tau that would take the wheel past |h| = h_max over the step (h + tau dt stays within [-h_max, h_max]; a
 * wheel already beyond the limit may only be commanded back toward it). LIMIT_SCALE: the request is scaled
 * (after a shift along the null space of A when there is one) so that the direction of u is kept. Excluded
 * wheels get exactly 0.
 *
 * W (tau = -W u, 4x3) depends only on the axes and the enabled set, so it is built once per enabled set and
 * cached in the state (wheels_cache: on the first step or adcs_wheels_prepare, and on every change of the set,
 * e.g. a wheel excluded by FDIR). A step is then the product W u, two range tests per wheel (the full limits
 * run only for a wheel outside them) and the body torque. Both inverses are adcs_m4_spd_inverse (G padded with a
 * unit row and column has the pivots and the inverse of the 3x3 G, with the operations of adcs_m3_spd_inverse
 * the allocation called before); W = A^T G^-1 (exact) and W = M^-1 A^T (damped) regroup
 * the old per-step x = G^-1 u, tau = -A^T x (resp. tau = -M^-1 (A^T u)). For wheels along distinct body axes
 * (every scenario) W is diagonal and tau and -A tau are bit-identical to before; for skewed axes they differ
 * by rounding only (same accuracy against an exact pseudo-inverse). When the allocation is exact and no wheel
 * was limited, the body torque is u itself (A W = I) instead of -A tau recomputed.
 */
#include "adcs/adcs_wheels.h"
#include "adcs/adcs_check.h"
#include "adcs/adcs_stage.h"

#include <stddef.h>

#define ADCS_WHEELS_AXIS_TOL 1.0e-4
#define ADCS_WHEELS_GRAM_MIN_PIVOT 1.0e-6
#define ADCS_WHEELS_DAMPING 1.0e-6
#define ADCS_WHEELS_NULL_MIN 1.0e-6  /* norm of the cofactor vector below which there is no null space */
#define ADCS_WHEELS_NV_MIN 1.0e-3    /* |nv_j| below this: wheel j does not take part in the shift */
#define ADCS_WHEELS_ALPHA_MAX 1.0e6  /* [N m] bound of the shift, beyond any |limit| / ADCS_WHEELS_NV_MIN */
#define ADCS_WHEELS_BISECT 24        /* halvings of s: 6e-8 relative, beyond the f32 resolution of a torque */

void adcs_wheels_params_default(adcs_wheels_params_t *p, double dt_s)
{
    if (p != NULL) {
        p->n_wheels = 3;
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            p->axis_B[j] = adcs_v3_zero();
            if (j < 3) {
                p->axis_B[j].v[j] = adcs_r(1.0);
            }
            p->enabled[j] = (j < 3) ? (int32_t)1 : (int32_t)0;
        }
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            p->torque_max_Nm[j] = adcs_r(2.0e-3);
            p->h_max_Nms[j] = adcs_r(30.0e-3);
        }
        p->limit_mode = ADCS_WHEELS_LIMIT_CLIP;
        p->dt_s = adcs_r(dt_s);
    }
}

adcs_status_t adcs_wheels_params_validate(const adcs_wheels_params_t *p)
{
    if (p == NULL) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    if ((p->n_wheels < 1) || (p->n_wheels > ADCS_WHEELS_MAX)) {
        return ADCS_E_PARAM; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if (((p->enabled[j] != 0) && (p->enabled[j] != 1)) || (adcs_in_range(p->torque_max_Nm[j], 1.0e-9, 10.0) == 0) ||
            (adcs_in_range(p->h_max_Nms[j], 1.0e-9, 1000.0) == 0)) {
            return ADCS_E_PARAM; /* cppcheck-suppress misra-c2012-15.5 ; early return */
        }
        if (j < p->n_wheels) {
            if (adcs_v3_isfinite(p->axis_B[j]) == 0) {
                return ADCS_E_PARAM; /* cppcheck-suppress misra-c2012-15.5 ; early return */
            }
            const adcs_real_t n = adcs_v3_norm(p->axis_B[j]);
            if (adcs_abs(adcs_sub(n, adcs_r(1.0))) > adcs_r(ADCS_WHEELS_AXIS_TOL)) {
                return ADCS_E_PARAM; /* cppcheck-suppress misra-c2012-15.5 ; early return */
            }
        }
    }
    if (((p->limit_mode != ADCS_WHEELS_LIMIT_CLIP) && (p->limit_mode != ADCS_WHEELS_LIMIT_SCALE)) ||
        (adcs_in_range(p->dt_s, 1.0e-6, 10.0) == 0)) {
        return ADCS_E_PARAM; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    return ADCS_OK;
}

void adcs_wheels_init(adcs_wheels_state_t *s)
{
    if (s != NULL) {
        s->torque_clip_count = 0;
        s->momentum_limit_count = 0;
        s->rank_deficient_count = 0;
        s->cache_mask = ADCS_WHEELS_NO_CACHE; /* the first step (or adcs_wheels_prepare) builds the cache */
        s->cache_rank_deficient = 0;
        s->cache_null = 0;
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            for (int c = 0; c < 3; ++c) { s->W[j][c] = adcs_r(0.0); }
            s->h_safe_Nms[j] = adcs_r(-1.0);
            s->nv[j] = adcs_r(0.0);
            s->nv_inv[j] = adcs_r(0.0);
        }
    }
}

/* 1 when wheel j is in the enabled set mask. */
static int wheels_on(uint32_t mask, int j)
{
    return (((mask >> (uint32_t)j) & 1U) != 0U) ? (int)1 : (int)0;
}

/*
 * Largest |h| for which no torque within +-torque_max can take a wheel past h_max over dt, so that the
 * momentum limit leaves it unchanged. 2 torque_max dt below h_max, confirmed with the limit's own arithmetic
 * at that bound (the room (h_max - h)/dt only grows as |h| shrinks, since rounding is monotone); -1 (no
 * |h| qualifies) when the confirmation fails, e.g. when h_max < 2 torque_max dt.
 */
static adcs_torque_t wheels_h_safe(const adcs_wheels_params_t *p, int j)
{
    const adcs_torque_t t_max = p->torque_max_Nm[j];
    const adcs_torque_t h_max = p->h_max_Nms[j];
    const adcs_torque_t hs = adcs_sub(h_max, adcs_mul(adcs_mul(adcs_r(2.0), t_max), p->dt_s));
    const adcs_torque_t room_pos = adcs_div(adcs_sub(h_max, hs), p->dt_s);
    const adcs_torque_t room_neg = adcs_div(adcs_sub(adcs_neg(h_max), adcs_neg(hs)), p->dt_s);
    const int ok = ((hs > adcs_r(0.0)) && (room_pos >= t_max) && (room_neg <= adcs_neg(t_max))) ? (int)1 : (int)0;
    return (ok != 0) ? hs : adcs_r(-1.0);
}

/* det[a b c] = a . (b x c) */
static adcs_real_t wheels_det3(adcs_vec3_t a, adcs_vec3_t b, adcs_vec3_t c)
{
    return adcs_v3_dot(a, adcs_v3_cross(b, c));
}

/*
 * Null vector of A for 4 enabled wheels: the cofactors n_j = (-1)^j det(the other three axes) give
 * sum_j n_j a_j = 0 (a 4x4 determinant with a repeated row); normalised, its largest-magnitude element (the
 * first of equal ones) made positive. cache_null = 0 unless the exact allocation was built (ok, not damped) for
 * all 4 wheels and the cofactors do not vanish (the axes span 3-D).
 */
ADCS_STAGE static void wheels_null(const adcs_wheels_params_t *p, adcs_wheels_state_t *s, uint32_t mask, int ok, int damped)
{
    const adcs_vec3_t *a = p->axis_B;
    adcs_real_t n[ADCS_WHEELS_MAX];
    n[0] = wheels_det3(a[1], a[2], a[3]);
    n[1] = adcs_neg(wheels_det3(a[0], a[2], a[3]));
    n[2] = wheels_det3(a[0], a[1], a[3]);
    n[3] = adcs_neg(wheels_det3(a[0], a[1], a[2]));
    adcs_real_t acc = adcs_r(0.0);
    int big = 0;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        acc = adcs_mac(n[j], n[j], acc);
        if (adcs_abs(n[j]) > adcs_abs(n[big])) {
            big = j;
        }
    }
    const adcs_real_t norm = adcs_sqrt(acc);
    s->cache_null = ((ok != 0) && (damped == 0) && (mask == 15U) && (norm > adcs_r(ADCS_WHEELS_NULL_MIN)))
                        ? (int32_t)1
                        : (int32_t)0;
    const adcs_real_t k = (n[big] < adcs_r(0.0)) ? adcs_neg(norm) : norm;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        s->nv[j] = adcs_r(0.0);
        s->nv_inv[j] = adcs_r(0.0);
        if (s->cache_null != 0) {
            s->nv[j] = adcs_div(n[j], k);
            if (adcs_abs(s->nv[j]) >= adcs_r(ADCS_WHEELS_NV_MIN)) {
                s->nv_inv[j] = adcs_div(adcs_r(1.0), s->nv[j]);
            }
        }
    }
}

/*
 * The matrix whose inverse gives W: exact, G = A A^T over the enabled wheels (3x3, padded with a unit
 * fourth row and column, which leaves its pivots and its inverse as they are); damped, M = A^T A + lambda I
 * over the enabled wheels with unit rows and columns for the others (decoupled).
 */
static void wheels_fill(const adcs_wheels_params_t *p, uint32_t mask, int damped, adcs_mat4_t *a)
{
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j <= i; ++j) {
            adcs_real_t e = adcs_r(0.0);
            if (damped == 0) {
                if (i < 3) {
                    for (int k = 0; k < ADCS_WHEELS_MAX; ++k) {
                        if (wheels_on(mask, k) != 0) {
                            e = adcs_mac(p->axis_B[k].v[i], p->axis_B[k].v[j], e);
                        }
                    }
                } else if (j == 3) {
                    e = adcs_r(1.0);
                } else {
                    e = adcs_r(0.0);
                }
            } else if ((wheels_on(mask, i) != 0) && (wheels_on(mask, j) != 0)) {
                e = adcs_v3_dot(p->axis_B[i], p->axis_B[j]);
                if (i == j) {
                    e = adcs_add(e, adcs_r(ADCS_WHEELS_DAMPING));
                }
            } else {
                e = (i == j) ? adcs_r(1.0) : adcs_r(0.0);
            }
            a->m[i][j] = e;
            a->m[j][i] = e;
        }
    }
}

/* Fill the cache for the enabled set mask (bit j = wheel j): the exact allocation W = A^T G^-1 when the
 * enabled axes span 3-D, else the damped least squares W = M^-1 A^T (W = 0 if even M cannot be inverted,
 * non-finite axes); rows of excluded wheels 0. */
ADCS_STAGE static int wheels_build(const adcs_wheels_params_t *p, adcs_wheels_state_t *s, uint32_t mask)
{
    adcs_mat4_t a; /* G padded with a unit fourth row and column, or M; inverted in place */
    int damped = 0;
    int ok = 0;
    for (int pass = 0; (pass < 2) && (ok == 0); ++pass) {
        damped = pass;
        wheels_fill(p, mask, damped, &a);
        const adcs_real_t min_pivot = (damped == 0) ? adcs_r(ADCS_WHEELS_GRAM_MIN_PIVOT) : adcs_r(0.5 * ADCS_WHEELS_DAMPING);
        ok = (adcs_m4_spd_inverse(&a, min_pivot, &a) == ADCS_OK) ? (int)1 : (int)0;
    }
    /* W_ic = sum_k X_ik Y_kc: exact, X = A^T (a_i . column c of G^-1); damped, X = M^-1, Y = A^T */
    for (int i = 0; i < ADCS_WHEELS_MAX; ++i) {
        for (int c = 0; c < 3; ++c) {
            adcs_real_t acc = adcs_r(0.0);
            for (int k = 0; k < 4; ++k) {
                if (damped == 0) {
                    if (k < 3) {
                        acc = adcs_mac(p->axis_B[i].v[k], a.m[k][c], acc);
                    }
                } else if (wheels_on(mask, k) != 0) {
                    acc = adcs_mac(a.m[i][k], p->axis_B[k].v[c], acc);
                } else {
                    /* excluded wheel: M^-1 decoupled, no term */
                }
            }
            s->W[i][c] = ((ok != 0) && (wheels_on(mask, i) != 0)) ? acc : adcs_r(0.0);
        }
    }
    s->cache_rank_deficient = (int32_t)damped;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { s->h_safe_Nms[j] = wheels_h_safe(p, j); }
    return ok;
}

/* The cache of the enabled set mask: the allocation, then the null vector, each a stage of its own (the
 * inverted matrix is off the stack when the null vector is formed). */
static void wheels_cache(const adcs_wheels_params_t *p, adcs_wheels_state_t *s, uint32_t mask)
{
    const int ok = wheels_build(p, s, mask);
    wheels_null(p, s, mask, ok, (int)s->cache_rank_deficient);
    s->cache_mask = mask;
}

/* Enabled set: installed, enabled by the configuration and by en_in; bit j = wheel j. */
static uint32_t wheels_mask(const adcs_wheels_params_t *p, const int32_t en_in[ADCS_WHEELS_MAX])
{
    uint32_t mask = 0U;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if ((j < p->n_wheels) && (p->enabled[j] != 0) && (en_in[j] != 0)) {
            mask = mask | (1U << (uint32_t)j);
        }
    }
    return mask;
}

adcs_status_t adcs_wheels_prepare(const adcs_wheels_params_t *p, adcs_wheels_state_t *s,
                                  const int32_t enabled[ADCS_WHEELS_MAX])
{
    if ((p == NULL) || (s == NULL) || (enabled == NULL)) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    wheels_cache(p, s, wheels_mask(p, enabled));
    return ADCS_OK;
}

/* Limit wheel j's torque so that h + tau dt stays in [-h_max, h_max] (never pushes further out). */
static adcs_torque_t limit_momentum(adcs_torque_t tau, adcs_torque_t h, const adcs_wheels_params_t *p, int j)
{
    if (tau > adcs_r(0.0)) {
        const adcs_torque_t room = adcs_div(adcs_sub(p->h_max_Nms[j], h), p->dt_s);
        return adcs_min(tau, adcs_max(room, adcs_r(0.0))); /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    if (tau < adcs_r(0.0)) {
        const adcs_torque_t room = adcs_div(adcs_sub(adcs_neg(p->h_max_Nms[j]), h), p->dt_s);
        return adcs_max(tau, adcs_min(room, adcs_r(0.0))); /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    return tau;
}

/* c + n, saturating at INT32_MAX (n >= 0): the same as n calls of adcs_count_inc. */
static void wheels_count_add(int32_t *c, int32_t n)
{
    if (n > 0) {
        *c = (*c > (INT32_MAX - n)) ? INT32_MAX : (*c + n);
    }
}

/* What the wheels of one step share: the request, the limits and the counts. */
typedef struct {
    adcs_real_t u0;          /* [N m] requested body torque u */
    adcs_real_t u1;
    adcs_real_t u2;
    int32_t n_clip;          /* [-] wheels clipped */
    int32_t n_mom;           /* [-] wheels momentum-limited */
    int32_t non_finite;      /* [-] 1 = some tau was not finite */
    int32_t limited;         /* [-] LIMIT_SCALE: 1 = the request was scaled or shifted */
} wheels_acc_t;

/* tau0_j = -W u for wheel j, in the order of adcs_v3_dot */
static inline adcs_torque_t wheels_tau0(const adcs_wheels_state_t *s, int j, const wheels_acc_t *a)
{
    return adcs_neg(adcs_mac(s->W[j][2], a->u2, adcs_mac(s->W[j][1], a->u1, adcs_mul(s->W[j][0], a->u0))));
}

/*
 * LIMIT_CLIP, wheel j of one step: tau = -W u, the limits, tau into out. Called once per wheel
 * index with a constant j (the step unrolls the 4 wheels: constant offsets, no loop bookkeeping).
 */
static inline void wheels_one(const adcs_wheels_params_t *p, const adcs_wheels_state_t *s, const adcs_wheels_in_t *in,
                       uint32_t mask, int j, adcs_wheels_out_t *out, wheels_acc_t *a)
{
    const int32_t en = (int32_t)wheels_on(mask, j);
    adcs_torque_t tl = adcs_r(0.0);
    out->enabled[j] = en;
    if (en != 0) {
        const adcs_torque_t t_max = p->torque_max_Nm[j];
        const adcs_torque_t tau = wheels_tau0(s, j, a);
        tl = tau;
        /* Clip to torque_max, a non-finite tau to 0; every tau that fails the test (NaN included, in every
         * variant) changes, so it is counted. */
        if (!((tau >= adcs_neg(t_max)) && (tau <= t_max))) {
            if (adcs_isfinite(tau) != 0) {
                tl = adcs_clamp(tau, adcs_neg(t_max), t_max);
            } else {
                tl = adcs_r(0.0);
                a->non_finite = 1; /* from a non-finite u (the step refuses it) or an overflow */
            }
            a->n_clip = a->n_clip + 1;
        }
        /* Momentum refusal; within |h| <= h_safe it leaves any |t| <= torque_max unchanged */
        const adcs_torque_t h = in->h_Nms[j];
        const adcs_torque_t h_hi = s->h_safe_Nms[j];
        if (!((h >= adcs_neg(h_hi)) && (h <= h_hi))) {
            const adcs_torque_t t = tl;
            tl = (adcs_isfinite(h) != 0) ? limit_momentum(t, h, p, j) : adcs_r(0.0);
            if (tl != t) {
                a->n_mom = a->n_mom + 1;
            }
        }
    }
    out->torque_Nm[j] = tl;
}

/* Bounds of wheel j: the torque limit, narrowed by the momentum room over dt; both contain 0. A non-finite h
 * leaves no room (as the clip mode's 0). */
static void wheels_bounds(const adcs_wheels_params_t *p, adcs_torque_t h, int j, adcs_torque_t *lo, adcs_torque_t *hi)
{
    const adcs_torque_t t_max = p->torque_max_Nm[j];
    if (adcs_isfinite(h) == 0) {
        *lo = adcs_r(0.0);
        *hi = adcs_r(0.0);
    } else {
        const adcs_torque_t room_pos = adcs_div(adcs_sub(p->h_max_Nms[j], h), p->dt_s);
        const adcs_torque_t room_neg = adcs_div(adcs_sub(adcs_neg(p->h_max_Nms[j]), h), p->dt_s);
        *lo = adcs_min(adcs_r(0.0), adcs_max(adcs_neg(t_max), room_neg));
        *hi = adcs_max(adcs_r(0.0), adcs_min(t_max, room_pos));
    }
}

/*
 * The alpha interval [*a_lo, *a_hi] with lo_j <= s t0_j + alpha nv_j <= hi_j for every enabled wheel (a wheel
 * with nv_inv_j = 0 cannot shift: it needs lo_j <= s t0_j <= hi_j). 1 when it is not empty.
 */
static int wheels_alpha(const adcs_wheels_state_t *s, const adcs_wheels_box_t *b, uint32_t mask, adcs_real_t sc,
                        adcs_real_t *a_lo, adcs_real_t *a_hi)
{
    adcs_real_t lo = adcs_r(-ADCS_WHEELS_ALPHA_MAX);
    adcs_real_t hi = adcs_r(ADCS_WHEELS_ALPHA_MAX);
    int ok = 1;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if (wheels_on(mask, j) != 0) {
            const adcs_torque_t st = adcs_mul(sc, b->t0[j]);
            const adcs_torque_t r_lo = adcs_sub(b->lo[j], st); /* alpha nv_j >= r_lo */
            const adcs_torque_t r_hi = adcs_sub(b->hi[j], st); /* alpha nv_j <= r_hi */
            const adcs_real_t k = s->nv_inv[j];
            if (k > adcs_r(0.0)) {
                lo = adcs_max(lo, adcs_mul(r_lo, k));
                hi = adcs_min(hi, adcs_mul(r_hi, k));
            } else if (k < adcs_r(0.0)) {
                lo = adcs_max(lo, adcs_mul(r_hi, k));
                hi = adcs_min(hi, adcs_mul(r_lo, k));
            } else if ((r_lo > adcs_r(0.0)) || (r_hi < adcs_r(0.0))) {
                ok = 0;
            } else {
                /* within its bounds without a shift */
            }
        }
    }
    *a_lo = lo;
    *a_hi = hi;
    return ((ok != 0) && !(lo > hi)) ? (int)1 : (int)0;
}

/* Largest feasible s in [0, 1] with a null-space shift (1, else 24 halvings; s = 0 is always feasible) and the
 * shift closest to 0 at that s. */
static adcs_real_t wheels_scale_null(const adcs_wheels_state_t *s, const adcs_wheels_box_t *b, uint32_t mask,
                                     adcs_real_t *alpha)
{
    adcs_real_t a_lo;
    adcs_real_t a_hi;
    adcs_real_t sc = adcs_r(1.0);
    if (wheels_alpha(s, b, mask, sc, &a_lo, &a_hi) == 0) {
        adcs_real_t s_ok = adcs_r(0.0);
        adcs_real_t s_no = adcs_r(1.0);
        for (int i = 0; i < ADCS_WHEELS_BISECT; ++i) {
            const adcs_real_t mid = adcs_mul(adcs_add(s_ok, s_no), adcs_r(0.5));
            if (wheels_alpha(s, b, mask, mid, &a_lo, &a_hi) != 0) {
                s_ok = mid;
            } else {
                s_no = mid;
            }
        }
        sc = s_ok;
        (void)wheels_alpha(s, b, mask, sc, &a_lo, &a_hi);
    }
    *alpha = adcs_clamp(adcs_r(0.0), a_lo, a_hi);
    return sc;
}

/* Largest s in [0, 1] that brings every t0_j within its bounds, without a shift (closed form). */
static adcs_real_t wheels_scale_plain(const adcs_wheels_box_t *b, uint32_t mask)
{
    adcs_real_t sc = adcs_r(1.0);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if (wheels_on(mask, j) != 0) {
            if (b->t0[j] > b->hi[j]) {
                sc = adcs_min(sc, adcs_div(b->hi[j], b->t0[j]));
            } else if (b->t0[j] < b->lo[j]) {
                sc = adcs_min(sc, adcs_div(b->lo[j], b->t0[j]));
            } else {
                /* within its bounds */
            }
        }
    }
    return adcs_max(sc, adcs_r(0.0));
}

/* LIMIT_SCALE counters of wheel j: over tmax, and momentum room the binding bound. */
static void wheels_scale_count(const adcs_wheels_params_t *p, const adcs_wheels_box_t *b, int j, wheels_acc_t *a)
{
    const adcs_torque_t t_max = p->torque_max_Nm[j];
    const adcs_torque_t t0 = b->t0[j];
    if (adcs_abs(t0) > t_max) {
        a->n_clip = a->n_clip + 1;
    }
    if (((t0 > b->hi[j]) && (b->hi[j] < t_max)) || ((t0 < b->lo[j]) && (b->lo[j] > adcs_neg(t_max)))) {
        a->n_mom = a->n_mom + 1;
    }
}

/* 1 when wheel j needs no limit: |h| within h_safe and tau0 within +-tmax (then its bounds are +-tmax). */
static int wheels_quiet(const adcs_wheels_params_t *p, const adcs_wheels_state_t *s, adcs_torque_t h,
                        adcs_torque_t t0, int j)
{
    const adcs_torque_t t_max = p->torque_max_Nm[j];
    const adcs_torque_t hs = s->h_safe_Nms[j];
    return ((h >= adcs_neg(hs)) && (h <= hs) && (t0 >= adcs_neg(t_max)) && (t0 <= t_max)) ? (int)1 : (int)0;
}

/* LIMIT_SCALE: tau0 and the bounds of every enabled wheel (the bounds are computed only for a wheel that is not
 * quiet, the nominal step computes none). Returns 1 when every tau0_j is within its bounds. */
static int wheels_box(const adcs_wheels_params_t *p, const adcs_wheels_state_t *s, const adcs_wheels_in_t *in,
                      uint32_t mask, adcs_wheels_box_t *b, adcs_wheels_out_t *out, wheels_acc_t *a)
{
    int inside = 1;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        const int32_t en = (int32_t)wheels_on(mask, j);
        adcs_torque_t t0 = (en != 0) ? wheels_tau0(s, j, a) : adcs_r(0.0);
        if (adcs_isfinite(t0) == 0) {
            t0 = adcs_r(0.0); /* from a non-finite u (the step refuses it) or an overflow: counted as clipped */
            a->non_finite = 1;
            a->n_clip = a->n_clip + 1;
        }
        b->t0[j] = t0;
        b->lo[j] = adcs_neg(p->torque_max_Nm[j]);
        b->hi[j] = p->torque_max_Nm[j];
        out->enabled[j] = en;
        if ((en != 0) && (wheels_quiet(p, s, in->h_Nms[j], t0, j) == 0)) {
            wheels_bounds(p, in->h_Nms[j], j, &b->lo[j], &b->hi[j]);
            if (!((t0 >= b->lo[j]) && (t0 <= b->hi[j]))) {
                inside = 0;
            }
        }
    }
    return inside;
}

/*
 * LIMIT_SCALE (adcs_wheels.h): tau0 when every wheel is within its bounds (the nominal step: one test per
 * wheel); else s tau0 + alpha nv (null space) or s tau0, clamped into the bounds, and the counts.
 */
static void wheels_scale(const adcs_wheels_params_t *p, const adcs_wheels_state_t *s, const adcs_wheels_in_t *in,
                         uint32_t mask, adcs_wheels_out_t *out, wheels_acc_t *a)
{
    adcs_wheels_box_t *b = &out->box; /* in the output, not on the stack */
    const int inside = wheels_box(p, s, in, mask, b, out, a);
    adcs_real_t sc = adcs_r(1.0);
    adcs_real_t alpha = adcs_r(0.0);
    if (inside == 0) {
        sc = (s->cache_null != 0) ? wheels_scale_null(s, b, mask, &alpha) : wheels_scale_plain(b, mask);
    }
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        adcs_torque_t t = b->t0[j];
        if ((inside == 0) && (wheels_on(mask, j) != 0)) {
            wheels_scale_count(p, b, j, a);
            t = adcs_clamp(adcs_mac(alpha, s->nv[j], adcs_mul(sc, b->t0[j])), b->lo[j], b->hi[j]);
        }
        out->torque_Nm[j] = t;
    }
    a->limited = (inside == 0) ? (int32_t)1 : (int32_t)0;
}

/* Body torque of the limited wheel torques, u = -A tau, summed in wheel order. */
typedef struct {
    adcs_real_t u0; /* [N m] */
    adcs_real_t u1;
    adcs_real_t u2;
} wheels_sum_t;

/* sum -= a_j tau_j for an enabled wheel j (called once per constant j, like wheels_one). */
static inline void wheels_achieved(const adcs_wheels_params_t *p, const adcs_wheels_out_t *out, int j, wheels_sum_t *sum)
{
    if (out->enabled[j] != 0) {
        const adcs_torque_t t = out->torque_Nm[j];
        sum->u0 = adcs_sub(sum->u0, adcs_mul(p->axis_B[j].v[0], t));
        sum->u1 = adcs_sub(sum->u1, adcs_mul(p->axis_B[j].v[1], t));
        sum->u2 = adcs_sub(sum->u2, adcs_mul(p->axis_B[j].v[2], t));
    }
}

/* Refuse the step (non-finite body torque): every output zero, as if no wheel had been commanded. */
static void wheels_refuse(uint32_t mask, adcs_wheels_out_t *out)
{
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        out->enabled[j] = (int32_t)wheels_on(mask, j);
        out->torque_Nm[j] = adcs_r(0.0);
    }
    for (int c = 0; c < 3; ++c) { out->torque_B_achieved.v[c] = adcs_r(0.0); }
    out->clipped = 0;
    out->momentum_limited = 0;
    out->rank_deficient = 0;
}

/* The step with the cache of mask in place: a stage of adcs_wheels_step, so that the cache rebuild runs on a
 * thin frame. */
ADCS_STAGE static adcs_status_t wheels_run(const adcs_wheels_params_t *p, adcs_wheels_state_t *s,
                                           const adcs_wheels_in_t *in, uint32_t mask, adcs_wheels_out_t *out)
{
    wheels_acc_t a;
    a.u0 = in->torque_B.v[0];
    a.u1 = in->torque_B.v[1];
    a.u2 = in->torque_B.v[2];
    a.n_clip = 0;
    a.n_mom = 0;
    a.non_finite = 0;
    a.limited = 0;
    if (p->limit_mode == ADCS_WHEELS_LIMIT_SCALE) {
        wheels_scale(p, s, in, mask, out, &a);
    } else {
        wheels_one(p, s, in, mask, 0, out, &a);
        wheels_one(p, s, in, mask, 1, out, &a);
        wheels_one(p, s, in, mask, 2, out, &a);
        wheels_one(p, s, in, mask, 3, out, &a);
    }
    /* A non-finite u makes every tau non-finite (W is finite): refused here, counters untouched, as before */
    if ((a.non_finite != 0) &&
        (adcs_v3_isfinite(in->torque_B) == 0)) {
        wheels_refuse(mask, out);
        return ADCS_E_INPUT; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    if ((s->cache_rank_deficient == 0) && (a.n_clip == 0) && (a.n_mom == 0) && (a.limited == 0)) {
        /* exact allocation, nothing limited: -A tau = A A^T G^-1 u = u (bit for bit for wheels on the
         * body axes, where W = I) */
        out->torque_B_achieved = in->torque_B;
    } else {
        /* u = -A tau with the torques as limited */
        wheels_sum_t sum = {adcs_r(0.0), adcs_r(0.0), adcs_r(0.0)};
        wheels_achieved(p, out, 0, &sum);
        wheels_achieved(p, out, 1, &sum);
        wheels_achieved(p, out, 2, &sum);
        wheels_achieved(p, out, 3, &sum);
        out->torque_B_achieved.v[0] = sum.u0;
        out->torque_B_achieved.v[1] = sum.u1;
        out->torque_B_achieved.v[2] = sum.u2;
    }
    out->clipped = a.n_clip;
    out->momentum_limited = a.n_mom;
    out->rank_deficient = s->cache_rank_deficient;
    wheels_count_add(&s->torque_clip_count, a.n_clip);
    wheels_count_add(&s->momentum_limit_count, a.n_mom);
    wheels_count_add(&s->rank_deficient_count, s->cache_rank_deficient);
    return ADCS_OK;
}

adcs_status_t adcs_wheels_step(const adcs_wheels_params_t *p, adcs_wheels_state_t *s, const adcs_wheels_in_t *in,
                               adcs_wheels_out_t *out)
{
    if ((p == NULL) || (s == NULL) || (in == NULL) || (out == NULL)) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    const uint32_t mask = wheels_mask(p, in->enabled);
    if (mask == 0U) {
        wheels_refuse(mask, out);
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return ADCS_OK; /* nothing to command */
    }
    if (mask != s->cache_mask) {
        wheels_cache(p, s, mask); /* first step or the enabled set changed: the only costly step */
    }
    return wheels_run(p, s, in, mask, out);
}
