/**
 * @file test_adcs_params.c
 * @brief The parameter table (adcs_params.h): conversion from the image and what the variant can represent,
 *        one refusal per rule with its diagnosis, the walk of every field to its bounds (the registry bounds
 *        are the real ones: the modules' own validation never refuses a table the registry and the rules
 *        accept), derivation.
 */
#include "adcs_test.h"
#include "adcs_test_fsw.h"

#include <string.h>

#include "adcs/adcs_params.h"
#include "adcs_cfg_uys1.h"

#define T_OFFSET(name, member, ...) offsetof(adcs_fsw_params_t, member),
static const size_t t_offset[ADCS_TABLE_N_FIELDS] = {ADCS_TABLE_FIELDS(T_OFFSET)};

static int is_real(uint8_t kind)
{
    return (kind == ADCS_TK_REAL) || (kind == ADCS_TK_COV) || (kind == ADCS_TK_HGAIN);
}

static int kind_fits(uint8_t kind, double v)
{
    if (kind == ADCS_TK_COV) {
        return adcs_cov_fits(v);
    }
    if (kind == ADCS_TK_HGAIN) {
        return adcs_hgain_fits(v);
    }
    if (is_real(kind)) {
        return adcs_r_fits(v);
    }
    return 1;
}

/* Element e of field i of an image (stored unit). */
static void img_set(adcs_table_image_t *img, int i, int e, double v)
{
    const adcs_table_field_info_t *f = &adcs_table_field_info[i];
    unsigned char *b = (unsigned char *)img + f->offset;
    if (is_real(f->kind)) {
        memcpy(b + (size_t)e * sizeof(double), &v, sizeof v);
    } else if (f->kind == ADCS_TK_TIME) {
        const int64_t t = (int64_t)v;
        memcpy(b + (size_t)e * sizeof t, &t, sizeof t);
    } else {
        const int32_t k = (int32_t)v;
        memcpy(b + (size_t)e * sizeof k, &k, sizeof k);
    }
}

/* Element e of field i of a variant table, converted with the kind's conversion (no range check). */
static void p_set(adcs_fsw_params_t *p, int i, int e, double v)
{
    const uint8_t kind = adcs_table_field_info[i].kind;
    unsigned char *b = (unsigned char *)p + t_offset[i];
    if (is_real(kind)) {
        const adcs_real_t x = (kind == ADCS_TK_COV) ? adcs_cov_r(v) : (kind == ADCS_TK_HGAIN) ? adcs_hgain_r(v) : adcs_r(v);
        memcpy(b + (size_t)e * sizeof x, &x, sizeof x);
    } else if (kind == ADCS_TK_TIME) {
        const int64_t t = (int64_t)v;
        memcpy(b + (size_t)e * sizeof t, &t, sizeof t);
    } else {
        const int32_t k = (int32_t)v;
        memcpy(b + (size_t)e * sizeof k, &k, sizeof k);
    }
}

/* The modules' own validation of the derived tables (what adcs_fsw_init validated before the registry). */
static int modules_accept(const adcs_fsw_params_t *p)
{
    adcs_fsw_params_t d = *p;
    adcs_ctrl_pd_params_t pd;
    adcs_params_derive(&d);
    adcs_params_pd(&d, &pd);
    return (adcs_ekf_params_validate(&d.ekf) == ADCS_OK) && (adcs_mekf_params_validate(&d.mekf) == ADCS_OK) &&
           (adcs_wheels_params_validate(&d.wheels) == ADCS_OK) && (adcs_ctrl_pd_params_validate(&pd) == ADCS_OK) &&
           (adcs_ctrl_robust_params_validate(&d.robust_pd) == ADCS_OK) &&
           (adcs_ctrl_robust_params_validate(&d.robust_pid) == ADCS_OK) &&
           (adcs_ctrl_ua_params_validate(&d.ua) == ADCS_OK) && (adcs_fdir_params_validate(&d.fdir) == ADCS_OK);
}

static void expect_rule(const adcs_fsw_params_t *p, int32_t rule, int32_t field, int32_t element)
{
    adcs_table_diag_t d;
    assert_int_equal(adcs_params_check(p, &d), ADCS_E_PARAM);
    if ((d.rule != rule) || (d.field != field) || (d.element != element)) {
        fail_msg("diag rule %d field %d element %d, expected %d %d %d", d.rule, d.field, d.element, rule, field,
                 element);
    }
    assert_int_equal(adcs_fsw_params_validate(p), ADCS_E_PARAM);
}

static void test_uys1_accepted(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01, FSW-PARAM-02");
    adcs_fsw_params_t p = adcs_test_uys1();
    adcs_table_diag_t d;
    assert_int_equal(adcs_params_check(&p, &d), ADCS_OK);
    assert_int_equal(d.rule, ADCS_TABLE_RULE_NONE);
    assert_int_equal(d.field, -1);
    assert_int_equal(adcs_fsw_params_validate(&p), ADCS_OK);
    assert_int_equal(adcs_params_check(NULL, &d), ADCS_E_NULL);
    adcs_table_image_t img;
    adcs_cfg_uys1_image(&img);
    assert_int_equal(adcs_params_from_image(NULL, &p, &d), ADCS_E_NULL);
    assert_int_equal(adcs_params_from_image(&img, NULL, &d), ADCS_E_NULL);
    assert_int_equal(adcs_params_from_image(&img, &p, NULL), ADCS_OK);
    /* the bytes of a converted table depend only on the image (padding zeroed) */
    adcs_fsw_params_t q;
    memset(&q, 0xA5, sizeof q);
    assert_int_equal(adcs_params_from_image(&img, &q, &d), ADCS_OK);
    assert_memory_equal(&p, &q, sizeof p);
}

/* Per-field rules: finite, bounds, integer values. */
static void test_field_rules(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.kd = adcs_r(NAN);
    expect_rule(&p, ADCS_TABLE_RULE_NONFINITE, ADCS_TF_ID_kd, 0);
    p = adcs_test_uys1();
    p.ekf.P0_diag[2] = adcs_cov_r(INFINITY);
    expect_rule(&p, ADCS_TABLE_RULE_NONFINITE, ADCS_TF_ID_ekf_P0_diag, 2);
    p = adcs_test_uys1();
    p.kp = adcs_r(-1.0);
    expect_rule(&p, ADCS_TABLE_RULE_BOUND, ADCS_TF_ID_kp, 0);
    p = adcs_test_uys1();
    p.wheels.torque_max_Nm[3] = adcs_r(0.0); /* every slot, installed or not */
    expect_rule(&p, ADCS_TABLE_RULE_BOUND, ADCS_TF_ID_wheel_torque_max_Nm, 3);
    p = adcs_test_uys1();
    p.robust_pd.kp2 = adcs_hgain_r(0.0); /* open lower bound */
    expect_rule(&p, ADCS_TABLE_RULE_BOUND, ADCS_TF_ID_robust_pd_kp2, 0);
    p = adcs_test_uys1();
    p.st_outage_us = 0;
    expect_rule(&p, ADCS_TABLE_RULE_BOUND, ADCS_TF_ID_st_outage_us, 0);
    p = adcs_test_uys1();
    p.estimator = 7;
    expect_rule(&p, ADCS_TABLE_RULE_NOT_INTEGER, ADCS_TF_ID_estimator, 0);
    p = adcs_test_uys1();
    p.wheels.enabled[1] = 2;
    expect_rule(&p, ADCS_TABLE_RULE_NOT_INTEGER, ADCS_TF_ID_wheel_enabled, 1);
    p = adcs_test_uys1();
    p.controller = ADCS_CTRL_RATE_DAMPING; /* a mode law, not selectable */
    expect_rule(&p, ADCS_TABLE_RULE_NOT_INTEGER, ADCS_TF_ID_controller, 0);
    p = adcs_test_uys1();
    p.wheels.limit_mode = 2;
    expect_rule(&p, ADCS_TABLE_RULE_NOT_INTEGER, ADCS_TF_ID_wheel_limit, 0);
}

static void test_rule_inertia(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.J_B[0][2] = adcs_r(0.01); /* not symmetric */
    expect_rule(&p, ADCS_TABLE_RULE_INERTIA, ADCS_TF_ID_J_B, 2);
    p = adcs_test_uys1();
    p.J_B[1][1] = adcs_r(-0.1); /* not positive definite */
    expect_rule(&p, ADCS_TABLE_RULE_INERTIA, ADCS_TF_ID_J_B, -1);
    p = adcs_test_uys1();
    p.J_B[0][1] = adcs_r(0.2); /* indefinite: 0.2 > 0.1521 */
    p.J_B[1][0] = adcs_r(0.2);
    expect_rule(&p, ADCS_TABLE_RULE_INERTIA, ADCS_TF_ID_J_B, -1);
}

static void test_rule_q_unit_w_ref(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.q_BN_ref.q[3] = adcs_r(0.9);
    expect_rule(&p, ADCS_TABLE_RULE_Q_UNIT, ADCS_TF_ID_q_ref, -1);
    p = adcs_test_uys1();
    p.w_BN_B_ref.v[1] = adcs_r(1.0); /* within the field's bounds, beyond w_meas_max 0.5 */
    expect_rule(&p, ADCS_TABLE_RULE_W_REF, ADCS_TF_ID_w_ref_rad_s, 1);
}

static void test_rule_axes(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01, FSW-WHL-01");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.wheels.axis_B[1].v[1] = adcs_r(0.5);
    expect_rule(&p, ADCS_TABLE_RULE_AXIS_UNIT, ADCS_TF_ID_wheel_axis_B, 3);
    p = adcs_test_uys1();
    p.wheels.axis_B[2] = p.wheels.axis_B[1]; /* wheel 2 on y as well */
    expect_rule(&p, ADCS_TABLE_RULE_AXIS_PARALLEL, ADCS_TF_ID_wheel_axis_B, 6);
    p = adcs_test_uys1();
    p.wheels.axis_B[2].v[1] = adcs_r(-1.0); /* anti-parallel */
    p.wheels.axis_B[2].v[2] = adcs_r(0.0);
    expect_rule(&p, ADCS_TABLE_RULE_AXIS_PARALLEL, ADCS_TF_ID_wheel_axis_B, 6);
    /* a wheel that is not installed may sit anywhere within the bounds */
    p = adcs_test_uys1();
    p.wheels.axis_B[3] = p.wheels.axis_B[0];
    assert_int_equal(adcs_params_check(&p, NULL), ADCS_OK);
}

static void test_rule_no_wheel_span(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01, FSW-WHL-05");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.wheels.enabled[3] = 1; /* beyond n_wheels = 3 */
    expect_rule(&p, ADCS_TABLE_RULE_NO_WHEEL, ADCS_TF_ID_wheel_enabled, 3);
    p = adcs_test_uys1();
    p.wheels.enabled[0] = 0;
    p.wheels.enabled[1] = 0;
    p.wheels.enabled[2] = 0;
    expect_rule(&p, ADCS_TABLE_RULE_NO_WHEEL, ADCS_TF_ID_wheel_enabled, -1);
    /* a 3-axis law on two wheels */
    const int32_t three_axis[3] = {ADCS_CTRL_PD_EMPIRICAL, ADCS_CTRL_ROBUST_PD, ADCS_CTRL_ROBUST_PID};
    for (int c = 0; c < 3; ++c) {
        p = adcs_test_uys1();
        p.controller = three_axis[c];
        p.wheels.enabled[2] = 0;
        expect_rule(&p, ADCS_TABLE_RULE_SPAN, ADCS_TF_ID_wheel_enabled, -1);
    }
    /* the underactuated law on two wheels is fine, on one it is not */
    p = adcs_test_uys1();
    p.controller = ADCS_CTRL_UNDERACTUATED;
    p.wheels.enabled[2] = 0;
    assert_int_equal(adcs_params_check(&p, NULL), ADCS_OK);
    p.wheels.enabled[1] = 0;
    expect_rule(&p, ADCS_TABLE_RULE_SPAN, ADCS_TF_ID_wheel_enabled, -1);
}

static void test_rule_limits_gains_modes(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.h_meas_max_Nms = adcs_r(10e-3); /* below h_max */
    expect_rule(&p, ADCS_TABLE_RULE_H_MEAS, ADCS_TF_ID_h_meas_max_Nms, 0);
    p = adcs_test_uys1();
    p.wheels.h_max_Nms[1] = adcs_r(40e-3); /* one wheel beyond the 36 mNms plausibility limit */
    expect_rule(&p, ADCS_TABLE_RULE_H_MEAS, ADCS_TF_ID_h_meas_max_Nms, 0);
    p.wheels.h_max_Nms[1] = adcs_r(30e-3);
    p.wheels.h_max_Nms[3] = adcs_r(40e-3); /* not installed: not a tach the check sees */
    assert_int_equal(adcs_params_check(&p, NULL), ADCS_OK);
    p = adcs_test_uys1();
    p.robust_pd.Kp1[0][1] = adcs_hgain_r(5.0e6);
    p.robust_pd.Kp1[1][0] = adcs_hgain_r(5.0e6);
    expect_rule(&p, ADCS_TABLE_RULE_GAIN_SPD, ADCS_TF_ID_robust_pd_Kp1, -1);
    p = adcs_test_uys1();
    p.robust_pid.Kd1[2][2] = adcs_hgain_r(-1.0e9);
    expect_rule(&p, ADCS_TABLE_RULE_GAIN_SPD, ADCS_TF_ID_robust_pid_Kd1, -1);
    p = adcs_test_uys1();
    p.robust_pid.ki = adcs_r(0.0); /* (3.21) */
    expect_rule(&p, ADCS_TABLE_RULE_PID_KI, ADCS_TF_ID_robust_pid_ki, 0);
    p = adcs_test_uys1();
    p.rd_exit_rad_s = p.rd_enter_rad_s;
    expect_rule(&p, ADCS_TABLE_RULE_RD_HYST, ADCS_TF_ID_rd_enter_rad_s, 0);
    p = adcs_test_uys1();
    p.st_fallback_us = p.st_outage_us - 1;
    expect_rule(&p, ADCS_TABLE_RULE_FALLBACK, ADCS_TF_ID_st_fallback_us, 0);
}

/* What the variant cannot hold is refused by the conversion, naming the field and element. */
static void test_represent(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01");
    adcs_table_image_t img;
    adcs_fsw_params_t p;
    adcs_table_diag_t d;
    /* 1e12 N m/s: within the registry, beyond Q23.40 (|x| < 2^23) */
    adcs_cfg_uys1_image(&img);
    img.robust_pid_ki[0] = 1.0e12;
    const adcs_status_t st = adcs_params_from_image(&img, &p, &d);
#if defined(ADCS_REAL_FIX)
    assert_int_equal(st, ADCS_E_PARAM);
    assert_int_equal(d.rule, ADCS_TABLE_RULE_REPRESENT);
    assert_int_equal(d.field, ADCS_TF_ID_robust_pid_ki);
    assert_int_equal(d.element, 0);
    assert_true(d.value == 1.0e12);
#else
    assert_int_equal(st, ADCS_OK);
    ADCS_ASSERT_NEAR(p.robust_pid.ki, 1.0e12, 1.0e12 * ADCS_TEST_EPS);
#endif
    /* a tiny non-zero variance: below the covariance class's resolution in fix (2^-64 = 5.4e-20) */
    adcs_cfg_uys1_image(&img);
    img.ekf_R_diag[1] = 1.0e-25;
    const adcs_status_t st2 = adcs_params_from_image(&img, &p, &d);
#if defined(ADCS_REAL_FIX)
    assert_int_equal(st2, ADCS_E_PARAM);
    assert_int_equal(d.rule, ADCS_TABLE_RULE_REPRESENT);
    assert_int_equal(d.field, ADCS_TF_ID_ekf_R_diag);
    assert_int_equal(d.element, 1);
#else
    assert_int_equal(st2, ADCS_OK);
    assert_true(adcs_cov_to_double(p.ekf.R_diag[1]) > 0.0);
#endif
    /* the image's own range check comes first */
    adcs_cfg_uys1_image(&img);
    img.ekf_R_diag[1] = 0.0;
    assert_int_equal(adcs_params_from_image(&img, &p, &d), ADCS_E_PARAM);
    assert_int_equal(d.rule, ADCS_TABLE_RULE_BOUND);
    assert_int_equal(d.field, ADCS_TF_ID_ekf_R_diag);
    /* the predicates themselves: f64 holds every finite double; f32 overflows past FLT_MAX and loses what is
     * below its smallest subnormal; fix saturates from 2^23 and loses what is below 2^-41 */
    assert_int_equal(adcs_r_fits(0.0), 1);
    assert_int_equal(adcs_r_fits(1.0e-3), 1);
    assert_int_equal(adcs_r_fits(1.0e39), ADCS_TEST_PICK(1, 0, 0));
    assert_int_equal(adcs_r_fits(1.0e-46), ADCS_TEST_PICK(1, 0, 0));
    assert_int_equal(adcs_r_fits(8.0e6), 1);
    assert_int_equal(adcs_r_fits(1.0e7), ADCS_TEST_PICK(1, 1, 0));
    assert_int_equal(adcs_r_fits(1.0e-12), ADCS_TEST_PICK(1, 1, 1));
    assert_int_equal(adcs_r_fits(1.0e-13), ADCS_TEST_PICK(1, 1, 0));
    assert_int_equal(adcs_r_fits(9.0e6), ADCS_TEST_PICK(1, 1, 0));
    assert_int_equal(adcs_cov_fits(0.6), ADCS_TEST_PICK(1, 1, 0));
    assert_int_equal(adcs_hgain_fits(8.0e9), 1);
    assert_int_equal(adcs_hgain_fits(9.0e9), ADCS_TEST_PICK(1, 1, 0));
}

/* A point just beyond a bound, or the bound itself when it is open: one relative step, at least a few units
 * of the variant's resolution of the kind. */
static double beyond(uint8_t kind, double b, double dir)
{
    double floor_ = 1.0e-30;
#if defined(ADCS_REAL_FIX)
    floor_ = (kind == ADCS_TK_COV) ? 4.0 / 16777216.0 / 1099511627776.0
                                   : (kind == ADCS_TK_HGAIN) ? 4.0 * 1024.0 / 1099511627776.0 : 4.0 / 1099511627776.0;
#else
    (void)kind;
#endif
    const double step = fmax(fabs(b) * 1.0e-3, floor_);
    return b + dir * step;
}

/*
 * Every element of every field at its lo and hi (valid) and just outside (refused). Valid points: never a
 * per-field rule nor a module refusal (a rule across fields may apply: a J_B element at 1e6 is not an
 * inertia); the modules' validators accept the table whenever adcs_params_check does. Outside points:
 * adcs_params_check refuses with that field and element. Where a module bounds the member itself, its bound
 * is the registry's (it refuses the outside point too); the fields bounded by the registry alone are listed.
 */
static void test_bounds_walk(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-01");
    int table_only[ADCS_TABLE_N_FIELDS] = {0};
    int n_points = 0;
    int n_skipped = 0;
    for (int i = 0; i < ADCS_TABLE_N_FIELDS; ++i) {
        const adcs_table_field_info_t *f = &adcs_table_field_info[i];
        const int open = (f->flags & ADCS_TF_LO_OPEN) != 0U;
        const int real = is_real(f->kind);
        for (int e = 0; e < f->count; ++e) {
            const double valid[2] = {open ? beyond(f->kind, f->lo, 1.0) : f->lo, f->hi};
            const double out[2] = {open ? f->lo : (real ? beyond(f->kind, f->lo, -1.0) : f->lo - 1.0),
                                   real ? beyond(f->kind, f->hi, 1.0) : f->hi + 1.0};
            for (int side = 0; side < 2; ++side) {
                adcs_table_image_t img;
                adcs_fsw_params_t p;
                adcs_table_diag_t d;
                adcs_cfg_uys1_image(&img);
                img_set(&img, i, e, valid[side]);
                const adcs_status_t st = adcs_params_from_image(&img, &p, &d);
                if (kind_fits(f->kind, valid[side]) == 0) {
                    /* the variant cannot hold the bound itself: refused as such */
                    assert_int_equal(st, ADCS_E_PARAM);
                    assert_int_equal(d.rule, ADCS_TABLE_RULE_REPRESENT);
                    n_skipped++;
                } else {
                    assert_int_equal(st, ADCS_OK);
                    const adcs_status_t cs = adcs_params_check(&p, &d);
                    if ((d.rule == ADCS_TABLE_RULE_NONFINITE) || (d.rule == ADCS_TABLE_RULE_BOUND) ||
                        (d.rule == ADCS_TABLE_RULE_NOT_INTEGER) || (d.rule == ADCS_TABLE_RULE_MODULE)) {
                        fail_msg("field %d element %d at %.17g: rule %d (field %d)", i, e, valid[side], d.rule,
                                 d.field);
                    }
                    if (cs == ADCS_OK) {
                        assert_true(modules_accept(&p));
                    }
                }
                if (kind_fits(f->kind, out[side]) == 0) {
                    n_skipped++; /* nothing beyond this bound in the variant */
                    continue;
                }
                p = adcs_test_uys1();
                p_set(&p, i, e, out[side]);
                assert_int_equal(adcs_params_check(&p, &d), ADCS_E_PARAM);
                if ((d.field != i) || (d.element != e) ||
                    ((d.rule != ADCS_TABLE_RULE_BOUND) && (d.rule != ADCS_TABLE_RULE_NOT_INTEGER))) {
                    fail_msg("field %d element %d at %.17g: diag field %d element %d rule %d", i, e, out[side],
                             d.field, d.element, d.rule);
                }
                if (modules_accept(&p)) {
                    table_only[i] |= (1 << side);
                }
                n_points++;
            }
        }
    }
    /* Fields (and sides) no module bounds itself at the registry's bound: the FSW-level entries, the fields
     * whose module range is wider (dt_s: modules take 1e-6..10 s), the structural ones (axes: unit vectors,
     * checked by norm; J_B off-diagonal: checked as a matrix) and the unused gains of the PD-type law. */
    print_message("[record] %s bounds walk: %d outside points refused, %d not representable\n", ADCS_VARIANT_NAME,
                  n_points, n_skipped);
    for (int i = 0; i < ADCS_TABLE_N_FIELDS; ++i) {
        if (table_only[i] != 0) {
            print_message("[record] %s   bounded by the registry alone: field %d (%s%s)\n", ADCS_VARIANT_NAME, i,
                          (table_only[i] & 1) ? "lo" : "", (table_only[i] & 2) ? " hi" : "");
        }
    }
    /* Exactly these: every member a module bounds has the registry's bounds (the wheels, estimators, laws and
     * FDIR; J_B through the MEKF's +-1e6; the PD-type law's unused b1, k_i through the law's own ranges). */
    int expected[ADCS_TABLE_N_FIELDS] = {0};
    expected[ADCS_TF_ID_dt_s] = 1; /* the modules take periods down to 1e-6 s; the FSW 1e-4 s */
    const int both[] = {ADCS_TF_ID_estimator, ADCS_TF_ID_controller, ADCS_TF_ID_q_ref, ADCS_TF_ID_w_ref_rad_s,
                        ADCS_TF_ID_wheel_axis_B, ADCS_TF_ID_q_unit_tol, ADCS_TF_ID_w_meas_max_rad_s,
                        ADCS_TF_ID_h_meas_max_Nms, ADCS_TF_ID_st_outage_us, ADCS_TF_ID_ua_axis,
                        ADCS_TF_ID_rd_enter_rad_s, ADCS_TF_ID_rd_exit_rad_s, ADCS_TF_ID_rd_dwell_us,
                        ADCS_TF_ID_rd_gain, ADCS_TF_ID_st_fallback_us, ADCS_TF_ID_mode_min_dwell_us,
                        ADCS_TF_ID_table_scrub_bytes};
    for (size_t k = 0; k < sizeof both / sizeof both[0]; ++k) { expected[both[k]] = 3; }
    for (int i = 0; i < ADCS_TABLE_N_FIELDS; ++i) {
        if (table_only[i] != expected[i]) {
            fail_msg("field %d: bounded by the registry alone on sides %d, expected %d", i, table_only[i], expected[i]);
        }
    }
}

/* Derived entries: periods, EKF form, MEKF inertia, the laws' torque limit and integral flags. */
static void test_derive(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-02");
    adcs_fsw_params_t p = adcs_test_uys1();
    p.estimator = ADCS_EST_EKF_AS_PUBLISHED;
    p.gyro = 1;
    p.wheels.torque_max_Nm[1] = adcs_r(1.5e-3);
    p.wheels.torque_max_Nm[3] = adcs_r(1.0e-3); /* not installed: not a limit of the laws */
    assert_int_equal(adcs_params_check(&p, NULL), ADCS_OK);
    adcs_params_derive(&p);
    assert_int_equal(p.ekf.form, ADCS_EKF_FORM_AS_PUBLISHED);
    assert_int_equal(p.mekf.use_gyro, 1);
    assert_int_equal(p.robust_pd.integral, 0);
    assert_int_equal(p.robust_pid.integral, 1);
    ADCS_ASSERT_NEAR(p.robust_pd.u_max_Nm, 1.5e-3, 1.5e-3 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(p.robust_pid.u_max_Nm, 1.5e-3, 1.5e-3 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(p.ua.u_max_Nm, 1.5e-3, 1.5e-3 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(adcs_params_u_max(&p.wheels), 1.5e-3, 1.5e-3 * ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(p.ua.J_B[2], 0.0375, ADCS_TEST_EPS);
    ADCS_ASSERT_NEAR(p.mekf.J_inv[2][2], 1.0 / 0.0375, 30.0 * ADCS_TEST_EPS);
    assert_memory_equal(&p.ekf.dt_s, &p.dt_s, sizeof p.dt_s);
    assert_memory_equal(&p.mekf.dt_s, &p.dt_s, sizeof p.dt_s);
    assert_memory_equal(&p.wheels.dt_s, &p.dt_s, sizeof p.dt_s);
    assert_memory_equal(&p.fdir.dt_s, &p.dt_s, sizeof p.dt_s);
    assert_memory_equal(&p.robust_pid.dt_s, &p.dt_s, sizeof p.dt_s);
    assert_memory_equal(&p.ua.dt_s, &p.dt_s, sizeof p.dt_s);
    adcs_ctrl_pd_params_t pd;
    adcs_params_pd(&p, &pd);
    assert_memory_equal(&pd.J_B[0], &p.J_B[0][0], sizeof pd.J_B[0]);
    ADCS_ASSERT_NEAR(pd.kd, 2.5, 0.0);
    /* a derived table still passes the check (derived entries are not read) */
    assert_int_equal(adcs_params_check(&p, NULL), ADCS_OK);
}

/* The estimator entries: those that make a table load reset the estimate. */
static void test_same_estimation(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-02");
    const adcs_fsw_params_t a = adcs_test_uys1();
    adcs_fsw_params_t b = adcs_test_uys1();
    assert_true(adcs_params_same_estimation(&a, &b));
    b.kp = adcs_r(2.0);
    b.rd_gain = adcs_r(0.3);
    b.wheels.limit_mode = ADCS_WHEELS_LIMIT_SCALE;
    b.mekf.dt_s = adcs_r(0.5); /* derived, not a table entry */
    assert_true(adcs_params_same_estimation(&a, &b));
    b = adcs_test_uys1();
    b.ekf.gate_nis = adcs_r(20.0);
    assert_false(adcs_params_same_estimation(&a, &b));
    b = adcs_test_uys1();
    b.mekf.R_att[1] = adcs_cov_r(1.0e-8);
    assert_false(adcs_params_same_estimation(&a, &b));
    b = adcs_test_uys1();
    b.J_B[2][2] = adcs_r(0.04);
    assert_false(adcs_params_same_estimation(&a, &b));
    b = adcs_test_uys1();
    b.estimator = ADCS_EST_MEKF;
    assert_false(adcs_params_same_estimation(&a, &b));
    b = adcs_test_uys1();
    b.dt_s = adcs_r(0.02);
    assert_false(adcs_params_same_estimation(&a, &b));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_uys1_accepted),
        cmocka_unit_test(test_field_rules),
        cmocka_unit_test(test_rule_inertia),
        cmocka_unit_test(test_rule_q_unit_w_ref),
        cmocka_unit_test(test_rule_axes),
        cmocka_unit_test(test_rule_no_wheel_span),
        cmocka_unit_test(test_rule_limits_gains_modes),
        cmocka_unit_test(test_represent),
        cmocka_unit_test(test_bounds_walk),
        cmocka_unit_test(test_derive),
        cmocka_unit_test(test_same_estimation),
    };
    return cmocka_run_group_tests_name("adcs_params_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
