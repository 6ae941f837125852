/**
 * @file adcs_params.c
 * @brief The parameter table of the numeric variant (adcs_params.h): conversion from the image, the bounds of
 *        the registry, the rules across fields, the modules' validation of the derived tables, derivation.
 *
 * Everything here runs at table time (init, load), never in the step. The registry (adcs_table_fields.h)
 * generates the place of every field in adcs_fsw_params_t and a compile-time check that the member holds
 * exactly count elements of the kind's type; the loops over fields use adcs_table_field_info (kind, count,
 * bounds, flags) with those places. Elements are copied byte by byte through unsigned char pointers only.
 */
#include "adcs/adcs_params.h"

#include <stddef.h>
#include <string.h>

#include "adcs/adcs_check.h"
#include "adcs/adcs_spd3.h"

#define ADCS_PARAMS_Q_REF_TOL 1.0e-6     /* the reference attitude must be unit to this */
#define ADCS_PARAMS_J_SYM_TOL 1.0e-9     /* [kg m^2] inertia symmetry */
#define ADCS_PARAMS_J_MIN_PIVOT 1.0e-9   /* [kg m^2] inertia Cholesky pivots */
#define ADCS_PARAMS_J_INV_MAX 1.0e9      /* [1/(kg m^2)] the MEKF's range of the inverse inertia */
#define ADCS_PARAMS_AXIS_TOL 1.0e-4      /* wheel axes unit to this (the wheel module's tolerance) */
#define ADCS_PARAMS_PARALLEL 0.01        /* |a_i x a_j| below this: parallel axes (0.57 deg) */
#define ADCS_PARAMS_SPAN_PIVOT 1.0e-3    /* Gram matrix pivots of the enabled axes for a 3-axis law */

/* Element size of a kind in adcs_fsw_params_t (an integer constant expression). */
#define ADCS_PE_SIZE(kind)                                                                                     \
    (((kind) == ADCS_TK_TIME)                                                                                  \
         ? sizeof(int64_t)                                                                                     \
         : ((((kind) == ADCS_TK_REAL) || ((kind) == ADCS_TK_HGAIN))                                            \
                ? sizeof(adcs_real_t)                                                                          \
                : (((kind) == ADCS_TK_COV) ? sizeof(adcs_cov_t) : sizeof(int32_t))))

/* Every registry field maps onto its member exactly: count elements of the kind's type (C99: a negative
 * array size stops the build). */
#define ADCS_PE_SIZE_CHECK(name, member, kind, count, ...)                                                   \
    typedef char adcs_params_size_##name[(sizeof(((const adcs_fsw_params_t *)NULL)->member) ==                \
                                          ((size_t)(count) * ADCS_PE_SIZE(kind))) ? 1 : -1];
/* cppcheck-suppress misra-c2012-2.3 ; compile-time check, docs/deviations.md */
ADCS_TABLE_FIELDS(ADCS_PE_SIZE_CHECK)

/* Place of every field in adcs_fsw_params_t, registry order. */
#define ADCS_PE_OFFSET(name, member, ...) (uint16_t)offsetof(adcs_fsw_params_t, member),
static const uint16_t params_offset[ADCS_TABLE_N_FIELDS] = {ADCS_TABLE_FIELDS(ADCS_PE_OFFSET)};
/* cppcheck-suppress misra-c2012-2.3 ; compile-time check, docs/deviations.md */
typedef char adcs_params_offsets_fit[(sizeof(adcs_fsw_params_t) < 65536U) ? 1 : -1];

/* ---- elements ------------------------------------------------------------------------------------------ */

static int kind_is_real(uint8_t kind)
{
    return ((kind == (uint8_t)ADCS_TK_REAL) || (kind == (uint8_t)ADCS_TK_COV) || (kind == (uint8_t)ADCS_TK_HGAIN))
               ? 1
               : 0;
}

/* n bytes from one object representation to another (elements of the image and of the table). */
static void copy_bytes(unsigned char *to, const unsigned char *from, size_t n)
{
    for (size_t k = 0U; k < n; ++k) { to[k] = from[k]; }
}

/* Element size in adcs_fsw_params_t. */
static size_t param_elem_size(uint8_t kind)
{
    size_t n = sizeof(int32_t);
    if (kind_is_real(kind) != 0) {
        n = sizeof(adcs_real_t);
    } else if (kind == (uint8_t)ADCS_TK_TIME) {
        n = sizeof(int64_t);
    } else {
        /* int32 kinds */
    }
    return n;
}

/* Element size in the image (doubles for the real kinds). */
static size_t img_elem_size(uint8_t kind)
{
    return (kind_is_real(kind) != 0) ? sizeof(double) : param_elem_size(kind);
}

/* A double of a real kind in the variant (the kind's conversion). */
static adcs_real_t conv_real(uint8_t kind, double x)
{
    adcs_real_t v;
    if (kind == (uint8_t)ADCS_TK_COV) {
        v = adcs_cov_r(x);
    } else if (kind == (uint8_t)ADCS_TK_HGAIN) {
        v = adcs_hgain_r(x);
    } else {
        v = adcs_r(x);
    }
    return v;
}

/* The variant's value of a real kind back to the stored unit (diagnosis). */
static double real_to_double(uint8_t kind, adcs_real_t v)
{
    double x;
    if (kind == (uint8_t)ADCS_TK_COV) {
        x = adcs_cov_to_double(v);
    } else if (kind == (uint8_t)ADCS_TK_HGAIN) {
        x = adcs_hgain_to_double(v);
    } else {
        x = adcs_to_double(v);
    }
    return x;
}

/* 1 when x of a real kind converts without saturating. */
static int real_no_overflow(uint8_t kind, double x)
{
    int ok;
    if (kind == (uint8_t)ADCS_TK_COV) {
        ok = adcs_cov_no_overflow(x);
    } else if (kind == (uint8_t)ADCS_TK_HGAIN) {
        ok = adcs_hgain_no_overflow(x);
    } else {
        ok = adcs_r_no_overflow(x);
    }
    return ok;
}

/* 1 when x of a real kind converts without saturating and, non-zero, stays non-zero. */
static int real_fits(uint8_t kind, double x)
{
    int ok;
    if (kind == (uint8_t)ADCS_TK_COV) {
        ok = adcs_cov_fits(x);
    } else if (kind == (uint8_t)ADCS_TK_HGAIN) {
        ok = adcs_hgain_fits(x);
    } else {
        ok = adcs_r_fits(x);
    }
    return ok;
}

/* ---- conversion from the image ------------------------------------------------------------------------- */

/* Element e of field i from the image into p; ADCS_TABLE_RULE_REPRESENT when the variant cannot hold it. */
static int32_t convert_elem(const adcs_table_image_t *img, adcs_fsw_params_t *p, uint32_t i, uint32_t e,
                            double *value)
{
    const adcs_table_field_info_t *f = &adcs_table_field_info[i];
    const unsigned char *src = (const unsigned char *)img;
    unsigned char *dst = (unsigned char *)p;
    const size_t s_at = (size_t)f->offset + ((size_t)e * img_elem_size(f->kind));
    const size_t d_at = (size_t)params_offset[i] + ((size_t)e * param_elem_size(f->kind));
    int32_t rule = ADCS_TABLE_RULE_NONE;
    if (kind_is_real(f->kind) != 0) {
        double x;
        copy_bytes((unsigned char *)&x, &src[s_at], sizeof x);
        *value = x;
        if (real_fits(f->kind, x) == 0) {
            rule = ADCS_TABLE_RULE_REPRESENT;
        } else {
            const adcs_real_t v = conv_real(f->kind, x);
            copy_bytes(&dst[d_at], (const unsigned char *)&v, sizeof v);
        }
    } else {
        /* integers are stored as they travel (int32, or int64 for times) */
        copy_bytes(&dst[d_at], &src[s_at], param_elem_size(f->kind));
    }
    return rule;
}

adcs_status_t adcs_params_from_image(const adcs_table_image_t *img, adcs_fsw_params_t *p, adcs_table_diag_t *diag)
{
    adcs_table_diag_t d = {-1, -1, ADCS_TABLE_RULE_NONE, 0.0};
    adcs_status_t st = ADCS_OK;
    if ((img == NULL) || (p == NULL)) {
        st = ADCS_E_NULL;
    } else {
        st = adcs_table_image_check(img, &d);
    }
    if (st == ADCS_OK) {
        (void)memset(p, 0, sizeof *p);
        for (uint32_t i = 0U; (st == ADCS_OK) && (i < (uint32_t)ADCS_TABLE_N_FIELDS); ++i) {
            for (uint32_t e = 0U; (st == ADCS_OK) && (e < (uint32_t)adcs_table_field_info[i].count); ++e) {
                double v = 0.0;
                const int32_t rule = convert_elem(img, p, i, e, &v);
                if (rule != ADCS_TABLE_RULE_NONE) {
                    d.field = (int32_t)i;
                    d.element = (int32_t)e;
                    d.rule = rule;
                    d.value = v;
                    st = ADCS_E_PARAM;
                }
            }
        }
    }
    if (diag != NULL) {
        *diag = d;
    }
    return st;
}

/* ---- (a) bounds of every field in the variant ---------------------------------------------------------- */

/* x >= lo (x > lo when open) in the variant. A bound beyond the class's range bounds nothing below it (or
 * everything above it); a non-zero bound below the resolution means x > 0 (lo > 0) or x >= 0 (lo < 0). */
static int real_lo_ok(uint8_t kind, double lo, int open, adcs_real_t x)
{
    int ok;
    if (real_no_overflow(kind, lo) == 0) {
        ok = (lo < 0.0) ? (int)1 : (int)0;
    } else if (real_fits(kind, lo) == 0) {
        if (lo > 0.0) {
            ok = (x > adcs_r(0.0)) ? (int)1 : (int)0;
        } else {
            ok = (x >= adcs_r(0.0)) ? (int)1 : (int)0;
        }
    } else if (open != 0) {
        ok = (x > conv_real(kind, lo)) ? (int)1 : (int)0;
    } else {
        ok = (x >= conv_real(kind, lo)) ? (int)1 : (int)0;
    }
    return ok;
}

static int real_hi_ok(uint8_t kind, double hi, adcs_real_t x)
{
    int ok;
    if (real_no_overflow(kind, hi) == 0) {
        ok = (hi > 0.0) ? (int)1 : (int)0;
    } else {
        ok = (x <= conv_real(kind, hi)) ? (int)1 : (int)0;
    }
    return ok;
}

/* Rule broken by element e of field f at place off of p (ADCS_TABLE_RULE_NONE if none); *value its value. */
static int32_t param_elem_rule(const adcs_fsw_params_t *p, const adcs_table_field_info_t *f, uint16_t off, uint32_t e,
                         double *value)
{
    const unsigned char *b = (const unsigned char *)p;
    const size_t at = (size_t)off + ((size_t)e * param_elem_size(f->kind));
    const int open = ((f->flags & (uint8_t)ADCS_TF_LO_OPEN) != 0U) ? (int)1 : (int)0;
    int32_t rule = ADCS_TABLE_RULE_NONE;
    if (kind_is_real(f->kind) != 0) {
        adcs_real_t x;
        copy_bytes((unsigned char *)&x, &b[at], sizeof x);
        *value = real_to_double(f->kind, x);
        if (adcs_isfinite(x) == 0) {
            rule = ADCS_TABLE_RULE_NONFINITE;
        } else if (real_lo_ok(f->kind, f->lo, open, x) == 0) {
            rule = ADCS_TABLE_RULE_BOUND;
        } else if (real_hi_ok(f->kind, f->hi, x) == 0) {
            rule = ADCS_TABLE_RULE_BOUND;
        } else {
            /* within its bounds */
        }
    } else {
        double v;
        if (f->kind == (uint8_t)ADCS_TK_TIME) {
            int64_t t;
            copy_bytes((unsigned char *)&t, &b[at], sizeof t);
            v = (double)t; /* exact: the bounds of the time fields are below 2^53 */
        } else {
            int32_t k;
            copy_bytes((unsigned char *)&k, &b[at], sizeof k);
            v = (double)k;
        }
        *value = v;
        const int lo_bad = (open != 0) ? ((v > f->lo) ? (int)0 : (int)1) : ((v >= f->lo) ? (int)0 : (int)1);
        if ((lo_bad != 0) || (v > f->hi)) {
            const int named = ((f->kind == (uint8_t)ADCS_TK_BOOL) || (f->kind == (uint8_t)ADCS_TK_ENUM)) ? (int)1
                                                                                                        : (int)0;
            rule = (named != 0) ? (int32_t)ADCS_TABLE_RULE_NOT_INTEGER : (int32_t)ADCS_TABLE_RULE_BOUND;
        }
    }
    return rule;
}

static int32_t check_bounds(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    int32_t rule = ADCS_TABLE_RULE_NONE;
    for (uint32_t i = 0U; (rule == ADCS_TABLE_RULE_NONE) && (i < (uint32_t)ADCS_TABLE_N_FIELDS); ++i) {
        const adcs_table_field_info_t *f = &adcs_table_field_info[i];
        for (uint32_t e = 0U; (rule == ADCS_TABLE_RULE_NONE) && (e < (uint32_t)f->count); ++e) {
            double v = 0.0;
            rule = param_elem_rule(p, f, params_offset[i], e, &v);
            if (rule != ADCS_TABLE_RULE_NONE) {
                d->field = (int32_t)i;
                d->element = (int32_t)e;
                d->value = v;
            }
        }
    }
    return rule;
}

/* ---- (b) rules across fields --------------------------------------------------------------------------- */

/* Record a refusal: which field and element, the value; returns rule. */
static int32_t refuse(adcs_table_diag_t *d, adcs_table_field_id_t field, int32_t element, int32_t rule, double value)
{
    d->field = (int32_t)field;
    d->element = element;
    d->value = value;
    return rule;
}

static int wheel_installed(const adcs_wheels_params_t *w, int j)
{
    return (j < w->n_wheels) ? 1 : 0;
}

static int wheel_used(const adcs_wheels_params_t *w, int j)
{
    return ((j < w->n_wheels) && (w->enabled[j] != 0)) ? 1 : 0;
}

/* J_B symmetric within 1e-9, Cholesky pivots > 1e-9, and its inverse within the MEKF's range. */
static int32_t rule_inertia(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    adcs_mat3_t j;
    adcs_mat3_t ji;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            j.m[r][c] = p->J_B[r][c];
            if (adcs_abs(adcs_sub(p->J_B[r][c], p->J_B[c][r])) > adcs_r(ADCS_PARAMS_J_SYM_TOL)) {
                /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
                return refuse(d, ADCS_TF_ID_J_B, (int32_t)((3 * r) + c), ADCS_TABLE_RULE_INERTIA,
                              adcs_to_double(p->J_B[r][c]));
            }
        }
    }
    if (adcs_m3_spd_inverse(&j, adcs_r(ADCS_PARAMS_J_MIN_PIVOT), &ji) != ADCS_OK) {
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return refuse(d, ADCS_TF_ID_J_B, -1, ADCS_TABLE_RULE_INERTIA, 0.0);
    }
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            if (adcs_in_range(ji.m[r][c], -ADCS_PARAMS_J_INV_MAX, ADCS_PARAMS_J_INV_MAX) == 0) {
                /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
                return refuse(d, ADCS_TF_ID_J_B, -1, ADCS_TABLE_RULE_INERTIA, adcs_to_double(ji.m[r][c]));
            }
        }
    }
    return ADCS_TABLE_RULE_NONE;
}

static int32_t rule_q_unit(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    const adcs_real_t n = adcs_quat_norm(p->q_BN_ref);
    if (adcs_abs(adcs_sub(n, adcs_r(1.0))) > adcs_r(ADCS_PARAMS_Q_REF_TOL)) {
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return refuse(d, ADCS_TF_ID_q_ref, -1, ADCS_TABLE_RULE_Q_UNIT, adcs_to_double(n));
    }
    return ADCS_TABLE_RULE_NONE;
}

/* The reference rate must be one the rate checks would accept as a measurement. */
static int32_t rule_w_ref(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    for (int i = 0; i < 3; ++i) {
        if (adcs_abs(p->w_BN_B_ref.v[i]) > p->w_meas_max_rad_s) {
            /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
            return refuse(d, ADCS_TF_ID_w_ref_rad_s, (int32_t)i, ADCS_TABLE_RULE_W_REF,
                          adcs_to_double(p->w_BN_B_ref.v[i]));
        }
    }
    return ADCS_TABLE_RULE_NONE;
}

static int32_t rule_axis_unit(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    const adcs_wheels_params_t *w = &p->wheels;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if (wheel_installed(w, j) != 0) {
            const adcs_real_t n = adcs_v3_norm(w->axis_B[j]);
            if (adcs_abs(adcs_sub(n, adcs_r(1.0))) > adcs_r(ADCS_PARAMS_AXIS_TOL)) {
                /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
                return refuse(d, ADCS_TF_ID_wheel_axis_B, (int32_t)(3 * j), ADCS_TABLE_RULE_AXIS_UNIT,
                              adcs_to_double(n));
            }
        }
    }
    return ADCS_TABLE_RULE_NONE;
}

/* Two installed wheels on (anti-)parallel axes: element = the first element of the later wheel's axis. */
static int32_t rule_axis_parallel(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    const adcs_wheels_params_t *w = &p->wheels;
    for (int a = 0; a < ADCS_WHEELS_MAX; ++a) {
        for (int b = a + 1; b < ADCS_WHEELS_MAX; ++b) {
            if (wheel_installed(w, b) != 0) { /* then a < b is installed too */
                const adcs_real_t c = adcs_v3_norm(adcs_v3_cross(w->axis_B[a], w->axis_B[b]));
                if (c < adcs_r(ADCS_PARAMS_PARALLEL)) {
                    /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
                    return refuse(d, ADCS_TF_ID_wheel_axis_B, (int32_t)(3 * b), ADCS_TABLE_RULE_AXIS_PARALLEL,
                                  adcs_to_double(c));
                }
            }
        }
    }
    return ADCS_TABLE_RULE_NONE;
}

static int32_t rule_no_wheel(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    const adcs_wheels_params_t *w = &p->wheels;
    int32_t n_used = 0;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if ((wheel_installed(w, j) == 0) && (w->enabled[j] != 0)) {
            /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
            return refuse(d, ADCS_TF_ID_wheel_enabled, (int32_t)j, ADCS_TABLE_RULE_NO_WHEEL, 1.0);
        }
        n_used = n_used + (int32_t)wheel_used(w, j);
    }
    if (n_used == 0) {
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return refuse(d, ADCS_TF_ID_wheel_enabled, -1, ADCS_TABLE_RULE_NO_WHEEL, 0.0);
    }
    return ADCS_TABLE_RULE_NONE;
}

/* 1 when two enabled wheels are not parallel (the underactuated laws torque two axes). */
static int two_axes(const adcs_wheels_params_t *w)
{
    int ok = 0;
    for (int a = 0; a < ADCS_WHEELS_MAX; ++a) {
        for (int b = a + 1; b < ADCS_WHEELS_MAX; ++b) {
            if ((wheel_used(w, a) != 0) && (wheel_used(w, b) != 0) &&
                !(adcs_v3_norm(adcs_v3_cross(w->axis_B[a], w->axis_B[b])) < adcs_r(ADCS_PARAMS_PARALLEL))) {
                ok = 1;
            }
        }
    }
    return ok;
}

/* The pointing law needs the enabled wheels to span what it torques: 3 axes, or 2 for the underactuated law. */
static int32_t rule_span(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    const adcs_wheels_params_t *w = &p->wheels;
    int ok = 1;
    if (p->controller == (int32_t)ADCS_CTRL_UNDERACTUATED) {
        ok = two_axes(w);
    } else {
        adcs_mat3_t g;
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) {
                adcs_real_t acc = adcs_r(0.0);
                for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
                    if (wheel_used(w, j) != 0) {
                        acc = adcs_mac(w->axis_B[j].v[r], w->axis_B[j].v[c], acc);
                    }
                }
                g.m[r][c] = acc;
            }
        }
        ok = adcs_m3_is_spd(&g, adcs_r(ADCS_PARAMS_J_SYM_TOL), adcs_r(ADCS_PARAMS_SPAN_PIVOT));
    }
    return (ok != 0) ? ADCS_TABLE_RULE_NONE : refuse(d, ADCS_TF_ID_wheel_enabled, -1, ADCS_TABLE_RULE_SPAN, 0.0);
}

/* A wheel running at its own limit must pass the tach plausibility check. */
static int32_t rule_h_meas(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if ((wheel_installed(&p->wheels, j) != 0) && (p->h_meas_max_Nms < p->wheels.h_max_Nms[j])) {
            /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
            return refuse(d, ADCS_TF_ID_h_meas_max_Nms, 0, ADCS_TABLE_RULE_H_MEAS, adcs_to_double(p->h_meas_max_Nms));
        }
    }
    return ADCS_TABLE_RULE_NONE;
}

static int32_t rule_gain_spd(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    int32_t rule = ADCS_TABLE_RULE_NONE;
    if (adcs_ctrl_robust_gain_spd(p->robust_pd.Kp1) == 0) {
        rule = refuse(d, ADCS_TF_ID_robust_pd_Kp1, -1, ADCS_TABLE_RULE_GAIN_SPD, 0.0);
    } else if (adcs_ctrl_robust_gain_spd(p->robust_pd.Kd1) == 0) {
        rule = refuse(d, ADCS_TF_ID_robust_pd_Kd1, -1, ADCS_TABLE_RULE_GAIN_SPD, 0.0);
    } else if (adcs_ctrl_robust_gain_spd(p->robust_pid.Kp1) == 0) {
        rule = refuse(d, ADCS_TF_ID_robust_pid_Kp1, -1, ADCS_TABLE_RULE_GAIN_SPD, 0.0);
    } else if (adcs_ctrl_robust_gain_spd(p->robust_pid.Kd1) == 0) {
        rule = refuse(d, ADCS_TF_ID_robust_pid_Kd1, -1, ADCS_TABLE_RULE_GAIN_SPD, 0.0);
    } else {
        /* all four symmetric positive definite */
    }
    return rule;
}

/* (3.21): the PID-type law needs k_i > 0 (checked whatever the controller, as its table is always valid). */
static int32_t rule_pid_ki(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    if (!(p->robust_pid.ki > adcs_r(0.0))) {
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return refuse(d, ADCS_TF_ID_robust_pid_ki, 0, ADCS_TABLE_RULE_PID_KI, adcs_to_double(p->robust_pid.ki));
    }
    return ADCS_TABLE_RULE_NONE;
}

static int32_t rule_rd_hyst(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    if (!(p->rd_enter_rad_s > p->rd_exit_rad_s)) {
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return refuse(d, ADCS_TF_ID_rd_enter_rad_s, 0, ADCS_TABLE_RULE_RD_HYST, adcs_to_double(p->rd_enter_rad_s));
    }
    return ADCS_TABLE_RULE_NONE;
}

static int32_t rule_fallback(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    if (p->st_fallback_us < p->st_outage_us) {
        /* cppcheck-suppress misra-c2012-15.5 ; early return, docs/deviations.md */
        return refuse(d, ADCS_TF_ID_st_fallback_us, 0, ADCS_TABLE_RULE_FALLBACK, (double)p->st_fallback_us);
    }
    return ADCS_TABLE_RULE_NONE;
}

/* The rules in order; the first one broken. */
static int32_t check_rules(const adcs_fsw_params_t *p, adcs_table_diag_t *d)
{
    int32_t rule = rule_inertia(p, d);
    if (rule == ADCS_TABLE_RULE_NONE) { rule = rule_q_unit(p, d); }
    if (rule == ADCS_TABLE_RULE_NONE) { rule = rule_w_ref(p, d); }
    if (rule == ADCS_TABLE_RULE_NONE) { rule = rule_axis_unit(p, d); }
    if (rule == ADCS_TABLE_RULE_NONE) { rule = rule_axis_parallel(p, d); }
    if (rule == ADCS_TABLE_RULE_NONE) { rule = rule_no_wheel(p, d); }
    if (rule == ADCS_TABLE_RULE_NONE) { rule = rule_span(p, d); }
    if (rule == ADCS_TABLE_RULE_NONE) { rule = rule_h_meas(p, d); }
    if (rule == ADCS_TABLE_RULE_NONE) { rule = rule_gain_spd(p, d); }
    if (rule == ADCS_TABLE_RULE_NONE) { rule = rule_pid_ki(p, d); }
    if (rule == ADCS_TABLE_RULE_NONE) { rule = rule_rd_hyst(p, d); }
    if (rule == ADCS_TABLE_RULE_NONE) { rule = rule_fallback(p, d); }
    return rule;
}

/* ---- derivation ---------------------------------------------------------------------------------------- */

adcs_torque_t adcs_params_u_max(const adcs_wheels_params_t *w)
{
    adcs_torque_t u = w->torque_max_Nm[0];
    for (int j = 1; j < ADCS_WHEELS_MAX; ++j) {
        if (j < w->n_wheels) {
            u = adcs_min(u, w->torque_max_Nm[j]);
        }
    }
    return u;
}

void adcs_params_pd(const adcs_fsw_params_t *p, adcs_ctrl_pd_params_t *pd)
{
    if ((p != NULL) && (pd != NULL)) {
        pd->kp = p->kp;
        pd->kd = p->kd;
        for (int i = 0; i < 3; ++i) { pd->J_B[i] = p->J_B[i][i]; }
    }
}

/* The derived entries of each module table, from the table entries of p only (m may be p's own member). */
static void derive_ekf(const adcs_fsw_params_t *p, adcs_ekf_params_t *m)
{
    m->dt_s = p->dt_s;
    m->form = (p->estimator == (int32_t)ADCS_EST_EKF_AS_PUBLISHED) ? (int32_t)ADCS_EKF_FORM_AS_PUBLISHED
                                                                    : (int32_t)ADCS_EKF_FORM_TANGENT;
}

/* ADCS_E_PARAM (J_inv untouched) when J_B cannot be inverted. */
static adcs_status_t derive_mekf(const adcs_fsw_params_t *p, adcs_mekf_params_t *m)
{
    adcs_mat3_t j;
    adcs_mat3_t ji;
    m->dt_s = p->dt_s;
    m->use_gyro = p->gyro;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            j.m[r][c] = p->J_B[r][c];
            m->J_B[r][c] = p->J_B[r][c];
        }
    }
    if (adcs_m3_spd_inverse(&j, adcs_r(ADCS_PARAMS_J_MIN_PIVOT), &ji) != ADCS_OK) {
        return ADCS_E_PARAM; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) { m->J_inv[r][c] = ji.m[r][c]; }
    }
    return ADCS_OK;
}

static void derive_robust(const adcs_fsw_params_t *p, adcs_ctrl_robust_params_t *m, int32_t integral)
{
    m->integral = integral;
    m->u_max_Nm = adcs_params_u_max(&p->wheels);
    m->dt_s = p->dt_s;
}

static void derive_ua(const adcs_fsw_params_t *p, adcs_ctrl_ua_params_t *m)
{
    for (int i = 0; i < 3; ++i) { m->J_B[i] = p->J_B[i][i]; }
    m->u_max_Nm = adcs_params_u_max(&p->wheels);
    m->dt_s = p->dt_s;
}

void adcs_params_derive(adcs_fsw_params_t *p)
{
    if (p != NULL) {
        derive_ekf(p, &p->ekf);
        (void)derive_mekf(p, &p->mekf); /* a table that passed adcs_params_check has an invertible J_B */
        p->wheels.dt_s = p->dt_s;
        derive_robust(p, &p->robust_pd, 0);
        derive_robust(p, &p->robust_pid, 1);
        derive_ua(p, &p->ua);
        p->fdir.dt_s = p->dt_s;
        adcs_fdir_params_derive(&p->fdir);
    }
}

/* ---- (c) the modules' own validation of the derived tables --------------------------------------------- */

static adcs_status_t check_estimators(const adcs_fsw_params_t *p)
{
    /* cppcheck-suppress misra-c2012-9.3 ; struct copy, no partial initialiser, docs/deviations.md */
    adcs_ekf_params_t e = p->ekf;
    adcs_mekf_params_t m = p->mekf;
    derive_ekf(p, &e);
    adcs_status_t st = derive_mekf(p, &m);
    /* one check after the other (no call in an && operand: MISRA 13.5) */
    if (st == ADCS_OK) {
        st = adcs_ekf_params_validate(&e);
    }
    if (st == ADCS_OK) {
        st = adcs_mekf_params_validate(&m);
    }
    return (st == ADCS_OK) ? ADCS_OK : ADCS_E_PARAM;
}

static adcs_status_t check_laws(const adcs_fsw_params_t *p)
{
    adcs_ctrl_pd_params_t pd;
    adcs_ctrl_robust_params_t rpd = p->robust_pd;
    adcs_ctrl_robust_params_t rpid = p->robust_pid;
    adcs_ctrl_ua_params_t ua = p->ua;
    adcs_params_pd(p, &pd);
    derive_robust(p, &rpd, 0);
    derive_robust(p, &rpid, 1);
    derive_ua(p, &ua);
    adcs_status_t st = adcs_ctrl_pd_params_validate(&pd);
    if (st == ADCS_OK) {
        st = adcs_ctrl_robust_params_validate(&rpd);
    }
    if (st == ADCS_OK) {
        st = adcs_ctrl_robust_params_validate(&rpid);
    }
    if (st == ADCS_OK) {
        st = adcs_ctrl_ua_params_validate(&ua);
    }
    return (st == ADCS_OK) ? ADCS_OK : ADCS_E_PARAM;
}

static adcs_status_t check_actuators(const adcs_fsw_params_t *p)
{
    adcs_wheels_params_t w = p->wheels;
    adcs_fdir_params_t f = p->fdir;
    w.dt_s = p->dt_s;
    f.dt_s = p->dt_s;
    adcs_status_t st = adcs_wheels_params_validate(&w);
    if (st == ADCS_OK) {
        st = adcs_fdir_params_validate(&f);
    }
    return (st == ADCS_OK) ? ADCS_OK : ADCS_E_PARAM;
}

/* ADCS_TABLE_RULE_MODULE when a module refuses its derived table, the modules in order. */
static int32_t check_modules(const adcs_fsw_params_t *p)
{
    adcs_status_t st = check_estimators(p);
    if (st == ADCS_OK) {
        st = check_laws(p);
    }
    if (st == ADCS_OK) {
        st = check_actuators(p);
    }
    return (st == ADCS_OK) ? ADCS_TABLE_RULE_NONE : ADCS_TABLE_RULE_MODULE;
}

/* ---- table load ---------------------------------------------------------------------------------------- */

/* 1 when field i is an entry of the estimators: a member of ekf or mekf, or one they are derived from. */
static int estimation_field(uint32_t i)
{
    const size_t at = (size_t)params_offset[i];
    const size_t ekf = offsetof(adcs_fsw_params_t, ekf);
    const size_t mekf = offsetof(adcs_fsw_params_t, mekf);
    const int in_ekf = ((at >= ekf) && (at < (ekf + sizeof(adcs_ekf_params_t)))) ? (int)1 : (int)0;
    const int in_mekf = ((at >= mekf) && (at < (mekf + sizeof(adcs_mekf_params_t)))) ? (int)1 : (int)0;
    return ((in_ekf != 0) || (in_mekf != 0) || (i == (uint32_t)ADCS_TF_ID_estimator) ||
            (i == (uint32_t)ADCS_TF_ID_gyro) || (i == (uint32_t)ADCS_TF_ID_dt_s) || (i == (uint32_t)ADCS_TF_ID_J_B))
               ? 1
               : 0;
}

int adcs_params_same_estimation(const adcs_fsw_params_t *a, const adcs_fsw_params_t *b)
{
    const unsigned char *pa = (const unsigned char *)a;
    const unsigned char *pb = (const unsigned char *)b;
    int same = 1;
    for (uint32_t i = 0U; i < (uint32_t)ADCS_TABLE_N_FIELDS; ++i) {
        if (estimation_field(i) != 0) {
            const size_t at = (size_t)params_offset[i];
            const size_t n = (size_t)adcs_table_field_info[i].count * param_elem_size(adcs_table_field_info[i].kind);
            for (size_t k = 0U; k < n; ++k) {
                if (pa[at + k] != pb[at + k]) {
                    same = 0;
                }
            }
        }
    }
    return same;
}

/* ---- the whole check ----------------------------------------------------------------------------------- */

adcs_status_t adcs_params_check(const adcs_fsw_params_t *p, adcs_table_diag_t *diag)
{
    adcs_table_diag_t d = {-1, -1, ADCS_TABLE_RULE_NONE, 0.0};
    adcs_status_t st = ADCS_OK;
    if (p == NULL) {
        st = ADCS_E_NULL;
    } else {
        int32_t rule = check_bounds(p, &d);
        if (rule == ADCS_TABLE_RULE_NONE) {
            rule = check_rules(p, &d);
        }
        if (rule == ADCS_TABLE_RULE_NONE) {
            rule = check_modules(p);
            if (rule != ADCS_TABLE_RULE_NONE) {
                /* no single field: a module refused the derived table */
                d.field = -1;
                d.element = -1;
                d.value = 0.0;
            }
        }
        if (rule != ADCS_TABLE_RULE_NONE) {
            d.rule = rule;
            st = ADCS_E_PARAM;
        }
    }
    if (diag != NULL) {
        *diag = d;
    }
    return st;
}

adcs_status_t adcs_fsw_params_validate(const adcs_fsw_params_t *params)
{
    return adcs_params_check(params, NULL);
}
