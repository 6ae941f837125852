/**
 * @file test_adcs_guards.c
 * @brief The argument guards of every public flight-core function: each pointer argument NULL on its own gives
 *        ADCS_E_NULL (a void function does nothing) and leaves the other arguments' contents as they were;
 *        module tables refuse a bad dt and a value the module itself checks; defensive numeric branches of the
 *        modules (non-finite input, degenerate quaternion, non-positive-definite matrix) give their fault status
 *        and a safe output.
 */
#include <string.h>

#include "adcs_test.h"
#include "adcs_test_fsw.h"
#include "adcs/adcs_ctrl_pd.h"
#include "adcs/adcs_ctrl_robust.h"
#include "adcs/adcs_ctrl_ua.h"
#include "adcs/adcs_ekf.h"
#include "adcs/adcs_fdir.h"
#include "adcs/adcs_fsw_table.h"
#include "adcs/adcs_mekf.h"
#include "adcs/adcs_params.h"
#include "adcs/adcs_quat.h"
#include "adcs/adcs_spd3.h"
#include "adcs/adcs_wheels.h"

static const double J_UYS1[3] = {0.1521, 0.1521, 0.0375};

/* Byte image of an object, to show that a refused call did not write it. */
#define SNAP(obj, copy) memcpy(&(copy), &(obj), sizeof(obj))
#define UNCHANGED(obj, copy) assert_memory_equal(&(obj), &(copy), sizeof(obj))

static void test_ctrl_guards(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-API-01");
    adcs_ctrl_pd_params_t pd;
    adcs_ctrl_pd_params_default(NULL, J_UYS1); /* nothing to fill: no crash */
    adcs_ctrl_pd_params_t pd0;
    memset(&pd, 0x5a, sizeof pd);
    SNAP(pd, pd0);
    adcs_ctrl_pd_params_default(&pd, NULL);
    UNCHANGED(pd, pd0);
    adcs_ctrl_pd_params_default(&pd, J_UYS1);
    assert_int_equal(adcs_ctrl_pd_params_validate(&pd), ADCS_OK);
    assert_int_equal(adcs_ctrl_pd_params_validate(NULL), ADCS_E_NULL);
    pd.J_B[2] = adcs_r(-1.0); /* inertia entries in [0, 1e6] */
    assert_int_equal(adcs_ctrl_pd_params_validate(&pd), ADCS_E_PARAM);
    adcs_ctrl_pd_params_default(&pd, J_UYS1);
    adcs_ctrl_pd_in_t in;
    in.q_BN_est = adcs_quat_identity();
    in.q_BN_ref = adcs_quat_identity();
    in.w_BN_B_est = adcs_v3_zero();
    in.w_BN_B_ref = adcs_v3_zero();
    adcs_ctrl_pd_out_t o;
    adcs_ctrl_pd_out_t o0;
    memset(&o, 0x3c, sizeof o);
    SNAP(o, o0);
    assert_int_equal(adcs_ctrl_pd_step(NULL, &in, &o), ADCS_E_NULL);
    assert_int_equal(adcs_ctrl_pd_step(&pd, NULL, &o), ADCS_E_NULL);
    UNCHANGED(o, o0);
    assert_int_equal(adcs_ctrl_pd_step(&pd, &in, NULL), ADCS_E_NULL);

    adcs_ctrl_robust_params_t rp;
    adcs_ctrl_robust_params_default_pd(NULL, 0.01);
    adcs_ctrl_robust_params_default_pid(NULL, 0.01);
    adcs_ctrl_robust_init(NULL);
    adcs_ctrl_robust_reset(NULL);
    adcs_ctrl_robust_params_default_pid(&rp, 0.01);
    adcs_ctrl_robust_state_t rs;
    adcs_ctrl_robust_init(&rs);
    adcs_ctrl_robust_out_t ro;
    adcs_ctrl_robust_out_t ro0;
    memset(&ro, 0x3c, sizeof ro);
    SNAP(ro, ro0);
    assert_int_equal(adcs_ctrl_robust_step(NULL, &rs, &in, &ro), ADCS_E_NULL);
    assert_int_equal(adcs_ctrl_robust_step(&rp, NULL, &in, &ro), ADCS_E_NULL);
    assert_int_equal(adcs_ctrl_robust_step(&rp, &rs, NULL, &ro), ADCS_E_NULL);
    UNCHANGED(ro, ro0);
    assert_int_equal(adcs_ctrl_robust_step(&rp, &rs, &in, NULL), ADCS_E_NULL);
    /* a gain matrix with a non-finite entry is not positive definite */
    adcs_real_t m[3][3] = {{adcs_r(1.0), adcs_r(0.0), adcs_r(0.0)},
                           {adcs_r(0.0), adcs_r(1.0), adcs_r(0.0)},
                           {adcs_r(0.0), adcs_r(0.0), adcs_r(1.0)}};
    assert_int_equal(adcs_ctrl_robust_gain_spd((const adcs_real_t(*)[3])m), 1);
    m[1][1] = adcs_r(NAN);
    assert_int_equal(adcs_ctrl_robust_gain_spd((const adcs_real_t(*)[3])m), 0);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) { m[r][c] = adcs_r(0.0); } /* zero: no scale, not definite */
    }
    assert_int_equal(adcs_ctrl_robust_gain_spd((const adcs_real_t(*)[3])m), 0);

    adcs_ctrl_ua_params_t up;
    adcs_ctrl_ua_params_default(NULL, J_UYS1, 0.01);
    adcs_ctrl_ua_params_t up0;
    memset(&up, 0x5a, sizeof up);
    SNAP(up, up0);
    adcs_ctrl_ua_params_default(&up, NULL, 0.01);
    UNCHANGED(up, up0);
    adcs_ctrl_ua_init(NULL);
    adcs_ctrl_ua_reset(NULL);
    adcs_ctrl_ua_params_default(&up, J_UYS1, 0.01);
    assert_int_equal(adcs_ctrl_ua_params_validate(&up), ADCS_OK);
    assert_int_equal(adcs_ctrl_ua_params_validate(NULL), ADCS_E_NULL);
    for (int c = 0; c < 5; ++c) {
        adcs_ctrl_ua_params_default(&up, J_UYS1, 0.01);
        switch (c) {
        case 0: up.u_max_Nm = adcs_r(0.0); break;
        case 1: up.dt_s = adcs_r(2.0); break;          /* > 1 s */
        case 2: up.K_rate[1] = adcs_r(0.0); break;
        case 3: up.J_B[1] = adcs_r(-0.1); break;
        default: up.saturate = 2; break;
        }
        if (adcs_ctrl_ua_params_validate(&up) != ADCS_E_PARAM) {
            fail_msg("ua table case %d accepted", c);
        }
    }
    adcs_ctrl_ua_params_default(&up, J_UYS1, 0.01);
    const adcs_real_t q[4] = {adcs_r(0.1), adcs_r(0.0), adcs_r(0.0), adcs_r(0.995)};
    adcs_real_t w1 = adcs_r(7.0);
    adcs_real_t w2 = adcs_r(7.0);
    adcs_ctrl_ua_desired_rates(NULL, q, adcs_r(0.5), &w1, &w2);
    adcs_ctrl_ua_desired_rates(&up, NULL, adcs_r(0.5), &w1, &w2);
    adcs_ctrl_ua_desired_rates(&up, q, adcs_r(0.5), NULL, &w2);
    adcs_ctrl_ua_desired_rates(&up, q, adcs_r(0.5), &w1, NULL);
    ADCS_ASSERT_NEAR(w1, 7.0, 0.0);
    ADCS_ASSERT_NEAR(w2, 7.0, 0.0);
    adcs_ctrl_ua_state_t us;
    adcs_ctrl_ua_init(&us);
    adcs_ctrl_ua_in_t ui;
    ui.q_BN_est = adcs_quat_identity();
    ui.q_BN_ref = adcs_quat_identity();
    ui.w_BN_B_est = adcs_v3_zero();
    ui.w_BN_B_ref = adcs_v3_zero();
    ui.failed_axis = 2;
    adcs_ctrl_ua_out_t uo;
    assert_int_equal(adcs_ctrl_ua_step(NULL, &us, &ui, &uo), ADCS_E_NULL);
    assert_int_equal(adcs_ctrl_ua_step(&up, NULL, &ui, &uo), ADCS_E_NULL);
    assert_int_equal(adcs_ctrl_ua_step(&up, &us, NULL, &uo), ADCS_E_NULL);
    assert_int_equal(adcs_ctrl_ua_step(&up, &us, &ui, NULL), ADCS_E_NULL);
    ui.failed_axis = -1; /* only 0..2 name an axis */
    assert_int_equal(adcs_ctrl_ua_step(&up, &us, &ui, &uo), ADCS_E_INPUT);
    ui.failed_axis = 3;
    assert_int_equal(adcs_ctrl_ua_step(&up, &us, &ui, &uo), ADCS_E_INPUT);
    assert_int_equal(us.have_prev, 0); /* refused: the law's memory untouched */
}

static void test_estimator_guards(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-API-01");
    adcs_ekf_params_default(NULL, 0.01);
    adcs_ekf_init(NULL);
    adcs_ekf_reset(NULL);
    adcs_ekf_params_t ep;
    adcs_ekf_params_default(&ep, 0.01);
    assert_int_equal(adcs_ekf_params_validate(NULL), ADCS_E_NULL);
    for (int c = 0; c < 3; ++c) {
        adcs_ekf_params_default(&ep, 0.01);
        switch (c) {
        case 0: ep.dt_s = adcs_r(0.0); break;
        case 1: ep.form = 2; break; /* neither tangent nor as published */
        default: ep.form = -1; break;
        }
        if (adcs_ekf_params_validate(&ep) != ADCS_E_PARAM) {
            fail_msg("ekf table case %d accepted", c);
        }
    }
    adcs_ekf_params_default(&ep, 0.01);
    ep.form = ADCS_EKF_FORM_AS_PUBLISHED;
    assert_int_equal(adcs_ekf_params_validate(&ep), ADCS_OK);
    adcs_ekf_state_t es;
    adcs_ekf_init(&es);
    adcs_ekf_in_t ei;
    ei.w_BN_B = adcs_v3_zero();
    ei.q_BN_meas = adcs_quat_identity();
    ei.meas_new = 1;
    adcs_ekf_out_t eo;
    assert_int_equal(adcs_ekf_step(NULL, &es, &ei, &eo), ADCS_E_NULL);
    assert_int_equal(adcs_ekf_step(&ep, NULL, &ei, &eo), ADCS_E_NULL);
    assert_int_equal(adcs_ekf_step(&ep, &es, NULL, &eo), ADCS_E_NULL);
    assert_int_equal(adcs_ekf_step(&ep, &es, &ei, NULL), ADCS_E_NULL);
    assert_int_equal(es.initialized, 0);
    /* a first sample with an infinite element (the FSW's input check refuses it; here straight to the filter):
     * its norm is not finite, the filter stays uninitialised with the identity */
    ei.q_BN_meas.q[0] = adcs_r(INFINITY);
    assert_int_equal(adcs_ekf_step(&ep, &es, &ei, &eo), ADCS_OK);
    assert_int_equal(es.initialized, 0);
    assert_int_equal(eo.reinitialized, 0);
    ADCS_ASSERT_NEAR(eo.q_BN.q[3], 1.0, 0.0);
    ADCS_ASSERT_NEAR(eo.q_BN.q[0], 0.0, 0.0);

    adcs_mekf_params_default(NULL, 0.01);
    adcs_mekf_init(NULL);
    adcs_mekf_reset(NULL);
    adcs_mekf_params_t mp;
    assert_int_equal(adcs_mekf_params_validate(NULL), ADCS_E_NULL);
    for (int c = 0; c < 3; ++c) {
        adcs_mekf_params_default(&mp, 0.01);
        switch (c) {
        case 0: mp.dt_s = adcs_r(20.0); break; /* > 10 s */
        case 1: mp.J_inv[0][1] = adcs_r(NAN); break;
        default: mp.use_gyro = 2; break;
        }
        if (adcs_mekf_params_validate(&mp) != ADCS_E_PARAM) {
            fail_msg("mekf table case %d accepted", c);
        }
    }
    adcs_mekf_params_default(&mp, 0.01);
    adcs_mekf_state_t ms;
    adcs_mekf_init(&ms);
    adcs_mekf_in_t mi;
    memset(&mi, 0, sizeof mi);
    mi.q_BN_meas = adcs_quat_identity();
    mi.meas_new = 1;
    adcs_mekf_out_t mo;
    assert_int_equal(adcs_mekf_step(NULL, &ms, &mi, &mo), ADCS_E_NULL);
    assert_int_equal(adcs_mekf_step(&mp, NULL, &mi, &mo), ADCS_E_NULL);
    assert_int_equal(adcs_mekf_step(&mp, &ms, NULL, &mo), ADCS_E_NULL);
    assert_int_equal(adcs_mekf_step(&mp, &ms, &mi, NULL), ADCS_E_NULL);
    assert_int_equal(ms.initialized, 0);
    mi.q_BN_meas.q[0] = adcs_r(INFINITY); /* the same for the MEKF: reset, not initialised */
    assert_int_equal(adcs_mekf_step(&mp, &ms, &mi, &mo), ADCS_OK);
    assert_int_equal(ms.initialized, 0);
    assert_int_equal(mo.reinitialized, 0);
    ADCS_ASSERT_NEAR(mo.q_BN.q[3], 1.0, 0.0);
    /* Euler's equation of the public helper: w = 0, h = 0 -> w' = J^-1 u */
    adcs_vec3_t u = adcs_v3_zero();
    u.v[2] = adcs_r(1.0e-3);
    const adcs_vec3_t wd = adcs_mekf_wdot(&mp, adcs_v3_zero(), adcs_v3_zero(), u);
    ADCS_ASSERT_NEAR(wd.v[0], 0.0, 0.0);
    ADCS_ASSERT_NEAR(wd.v[2], 1.0e-3 / 0.0375, 1e-3 / 0.0375 * 10.0 * ADCS_TEST_EPS);
}

static void test_wheel_fdir_guards(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-API-01");
    adcs_fdir_params_default(NULL, 0.01);
    adcs_fdir_init(NULL);
    adcs_fdir_params_t fp;
    adcs_fdir_params_default(&fp, 0.01);
    assert_int_equal(adcs_fdir_params_validate(NULL), ADCS_E_NULL);
    fp.dt_s = adcs_r(2.0); /* > 1 s */
    assert_int_equal(adcs_fdir_params_validate(&fp), ADCS_E_PARAM);
    adcs_fdir_params_default(&fp, 0.01);
    adcs_fdir_state_t fs;
    adcs_fdir_init(&fs);
    adcs_fdir_set_failed(NULL, 1);
    adcs_fdir_set_failed(&fs, -1);
    adcs_fdir_set_failed(&fs, ADCS_WHEELS_MAX);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { assert_int_equal(fs.failed[j], 0); }
    adcs_fdir_set_failed(&fs, 3);
    assert_int_equal(fs.failed[3], 1);
    adcs_fdir_init(&fs);
    adcs_torque_t tau[ADCS_WHEELS_MAX] = {adcs_r(1e-3), adcs_r(NAN), adcs_r(-1e-3), adcs_r(0.0)};
    adcs_fdir_command(NULL, tau);
    adcs_fdir_command(&fs, NULL);
    ADCS_ASSERT_NEAR(fs.tau_prev[0], 0.0, 0.0);
    adcs_fdir_command(&fs, tau);
    ADCS_ASSERT_NEAR(fs.tau_prev[0], tau[0], 0.0);
    ADCS_ASSERT_NEAR(fs.tau_prev[1], 0.0, 0.0); /* a non-finite command is remembered as 0 */
    adcs_fdir_in_t fi;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        fi.h_Nms[j] = adcs_r(0.0);
        fi.h_valid[j] = 1;
    }
    adcs_fdir_out_t fo;
    assert_int_equal(adcs_fdir_step(NULL, &fs, 3, &fi, &fo), ADCS_E_NULL);
    assert_int_equal(adcs_fdir_step(&fp, NULL, 3, &fi, &fo), ADCS_E_NULL);
    assert_int_equal(adcs_fdir_step(&fp, &fs, 3, NULL, &fo), ADCS_E_NULL);
    assert_int_equal(adcs_fdir_step(&fp, &fs, 3, &fi, NULL), ADCS_E_NULL);
    /* a sample flagged valid but not finite is not used: no history, no residual */
    fi.h_Nms[0] = adcs_r(INFINITY);
    assert_int_equal(adcs_fdir_step(&fp, &fs, 3, &fi, &fo), ADCS_OK);
    assert_int_equal(fs.have_prev[0], 0);
    assert_int_equal(fs.have_prev[1], 1);
    assert_int_equal(fo.newly_failed, 0);

    adcs_wheels_params_default(NULL, 0.01);
    adcs_wheels_init(NULL);
    adcs_wheels_params_t wp;
    adcs_wheels_params_default(&wp, 0.01);
    assert_int_equal(adcs_wheels_params_validate(NULL), ADCS_E_NULL);
    wp.dt_s = adcs_r(0.0);
    assert_int_equal(adcs_wheels_params_validate(&wp), ADCS_E_PARAM);
    adcs_wheels_params_default(&wp, 0.01);
    adcs_wheels_state_t ws;
    adcs_wheels_init(&ws);
    const int32_t en[ADCS_WHEELS_MAX] = {1, 1, 1, 1};
    assert_int_equal(adcs_wheels_prepare(NULL, &ws, en), ADCS_E_NULL);
    assert_int_equal(adcs_wheels_prepare(&wp, NULL, en), ADCS_E_NULL);
    assert_int_equal(adcs_wheels_prepare(&wp, &ws, NULL), ADCS_E_NULL);
    adcs_wheels_in_t wi;
    memset(&wi, 0, sizeof wi);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { wi.enabled[j] = 1; }
    adcs_wheels_out_t wo;
    assert_int_equal(adcs_wheels_step(NULL, &ws, &wi, &wo), ADCS_E_NULL);
    assert_int_equal(adcs_wheels_step(&wp, NULL, &wi, &wo), ADCS_E_NULL);
    assert_int_equal(adcs_wheels_step(&wp, &ws, NULL, &wo), ADCS_E_NULL);
    assert_int_equal(adcs_wheels_step(&wp, &ws, &wi, NULL), ADCS_E_NULL);
    assert_int_equal(ws.torque_clip_count, 0);
}

static void test_algebra_and_table_guards(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-API-01, FSW-MATH-04, FSW-MATH-05");
    adcs_mat3_t a;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) { a.m[r][c] = (r == c) ? adcs_r(2.0) : adcs_r(0.0); }
    }
    adcs_mat3_t ai;
    assert_int_equal(adcs_m3_spd_inverse(NULL, adcs_r(1e-9), &ai), ADCS_E_NULL);
    assert_int_equal(adcs_m3_spd_inverse(&a, adcs_r(1e-9), NULL), ADCS_E_NULL);
    assert_int_equal(adcs_m3_spd_inverse(&a, adcs_r(1e-9), &ai), ADCS_OK);
    ADCS_ASSERT_NEAR(ai.m[1][1], 0.5, ADCS_TEST_EPS);
    assert_int_equal(adcs_m3_is_spd(NULL, adcs_r(1e-9), adcs_r(1e-9)), 0);
    a.m[0][2] = adcs_r(INFINITY);
    assert_int_equal(adcs_m3_is_spd(&a, adcs_r(1e-9), adcs_r(1e-9)), 0);
    a.m[0][2] = adcs_r(0.5);  /* not symmetric */
    assert_int_equal(adcs_m3_is_spd(&a, adcs_r(1e-9), adcs_r(1e-9)), 0);
    a.m[2][0] = adcs_r(0.5);
    assert_int_equal(adcs_m3_is_spd(&a, adcs_r(1e-9), adcs_r(1e-9)), 1);

    adcs_quat_t q = adcs_quat_identity();
    assert_int_equal(adcs_quat_normalize(NULL, adcs_r(0.5)), ADCS_E_NULL);
    q.q[0] = adcs_r(INFINITY); /* non-finite norm: identity and a numeric fault */
    assert_int_equal(adcs_quat_normalize(&q, adcs_r(0.5)), ADCS_E_NUMERIC);
    ADCS_ASSERT_NEAR(q.q[3], 1.0, 0.0);
    ADCS_ASSERT_NEAR(q.q[0], 0.0, 0.0);

    adcs_fsw_params_t p = adcs_test_uys1();
    adcs_ctrl_pd_params_t pd;
    memset(&pd, 0x5a, sizeof pd);
    adcs_ctrl_pd_params_t pd0;
    SNAP(pd, pd0);
    adcs_params_pd(NULL, &pd);
    UNCHANGED(pd, pd0);
    adcs_params_pd(&p, NULL);
    adcs_params_derive(NULL);
    adcs_params_pd(&p, &pd);
    ADCS_ASSERT_NEAR(pd.J_B[2], 0.0375, 0.0375 * ADCS_TEST_EPS);
    adcs_table_diag_t d;
    assert_int_equal(adcs_params_check(NULL, &d), ADCS_E_NULL);
    assert_int_equal(adcs_params_from_image(NULL, &p, &d), ADCS_E_NULL);

    /* table services without a state, and a refused load into a state never initialised: nothing recorded */
    adcs_fsw_table_init(NULL);
    assert_int_equal(adcs_fsw_table_refuse(NULL, &d), ADCS_E_PARAM);
    static adcs_fsw_state_t s;
    memset(&s, 0, sizeof s);
    const adcs_table_id_t id = {7, 0x1234U};
    assert_int_equal(adcs_fsw_table_load(NULL, &p, &id, &d), ADCS_E_NULL);
    assert_int_equal(adcs_fsw_table_load(&s, NULL, &id, &d), ADCS_E_NULL);
    assert_int_equal(adcs_fsw_table_load(&s, &p, NULL, NULL), ADCS_E_NULL);
    assert_int_equal(adcs_fsw_table_refuse(&s, &d), ADCS_E_PARAM);
    assert_int_equal(s.tbl.reject_count, 0);
    /* initialised, a refusal without a diagnosis is counted and keeps the last one */
    assert_int_equal(adcs_fsw_init(&s, &p), ADCS_OK);
    assert_int_equal(adcs_fsw_table_refuse(&s, NULL), ADCS_E_PARAM);
    assert_int_equal(s.tbl.reject_count, 1);
    assert_int_equal(s.tbl.last_diag.field, -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ctrl_guards),
        cmocka_unit_test(test_estimator_guards),
        cmocka_unit_test(test_wheel_fdir_guards),
        cmocka_unit_test(test_algebra_and_table_guards),
    };
    return cmocka_run_group_tests_name("adcs_guards_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
