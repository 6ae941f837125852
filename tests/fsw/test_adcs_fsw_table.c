/**
 * @file test_adcs_fsw_table.c
 * @brief Table services through the public API: a load accepted in flight (takes effect at the next step,
 *        mode and counters kept, identity in the output), refused (the previous table keeps controlling), a
 *        full init by a load; the memory scrub (a flipped byte is found, safe mode until a table is activated,
 *        a clean run never raises it).
 */
#include "adcs_test.h"
#include "adcs_test_fsw.h"

#include <string.h>

#include "adcs/adcs_fsw_table.h"
#include "adcs/adcs_params.h"
#include "adcs_cfg_uys1.h"

static adcs_fsw_state_t g_s; /* the state is large: static, as in flight */

/* Steps k0 .. k1 - 1 at a fixed attitude (0.2 deg: 0.5 mNm, below the FDIR threshold of the tach-less
 * inputs); returns the last output. */
static adcs_fsw_out_t run(int k0, int k1, double deg)
{
    adcs_fsw_out_t o;
    memset(&o, 0, sizeof o);
    for (int k = k0; k < k1; ++k) {
        const adcs_fsw_in_t in = adcs_test_good_in(k, adcs_test_rot_x(deg));
        (void)adcs_fsw_step(&g_s, &in, &o);
    }
    return o;
}

/* Steps of one scrub pass. */
static int pass_steps(int32_t bytes)
{
    return (int)((sizeof g_s.params + (size_t)bytes - 1U) / (size_t)bytes);
}

static void test_load_in_flight(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-03");
    adcs_fsw_params_t p = adcs_test_uys1();
    assert_int_equal(adcs_fsw_init(&g_s, &p), ADCS_OK);
    adcs_fsw_out_t o = run(50, 60, 0.5);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(o.table_version, 0);
    assert_true(o.table_crc == 0U);
    assert_int_equal(o.table_load_count, 0);
    const double u_before = adcs_to_double(o.torque_body_Nm.v[0]);
    const int32_t transitions = o.mode_transition_count;
    /* kp doubled: not an estimator entry, the estimate stays */
    p.kp = adcs_r(2.0);
    const adcs_table_id_t id = {7, 0xC0FFEE01U};
    adcs_table_diag_t d;
    assert_int_equal(adcs_fsw_table_load(&g_s, &p, &id, &d), ADCS_OK);
    assert_int_equal(d.rule, ADCS_TABLE_RULE_NONE);
    o = run(60, 61, 0.5);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(o.est_initialized, 1);
    assert_int_equal(o.mode_transition_count, transitions);
    assert_int_equal(o.table_version, 7);
    assert_true(o.table_crc == 0xC0FFEE01U);
    assert_int_equal(o.table_load_count, 1);
    assert_int_equal(o.table_reject_count, 0);
    assert_int_equal(o.fault_flags & (ADCS_FAULT_TABLE_CORRUPT | ADCS_FAULT_TABLE_REJECTED), 0);
    ADCS_ASSERT_NEAR(o.torque_body_Nm.v[0], 2.0 * u_before, 1e-6 * fabs(u_before));
    /* a changed estimator entry resets the estimate: STANDBY until the next sample, then POINTING again */
    p.ekf.gate_nis = adcs_r(20.0);
    assert_int_equal(adcs_fsw_table_load(&g_s, &p, &id, NULL), ADCS_OK);
    o = run(61, 62, 0.5);
    assert_int_equal(o.est_initialized, 0);
    assert_int_equal(o.mode, ADCS_MODE_STANDBY);
    assert_int_equal(o.mode_reason, ADCS_REASON_EST_LOST);
    o = run(62, 101, 0.5);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(o.table_load_count, 2);
    /* the derived entries follow the new table */
    assert_int_equal(g_s.params.robust_pid.integral, 1);
    ADCS_ASSERT_NEAR(g_s.pd.kp, 2.0, 0.0);
}

static void test_load_refused(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-03");
    adcs_fsw_params_t p = adcs_test_uys1();
    assert_int_equal(adcs_fsw_init(&g_s, &p), ADCS_OK);
    adcs_fsw_out_t o = run(50, 60, 0.5);
    const double u_before = adcs_to_double(o.torque_body_Nm.v[0]);
    adcs_fsw_params_t bad = adcs_test_uys1();
    bad.kp = adcs_r(5.0);
    bad.robust_pid.ki = adcs_r(0.0);
    const adcs_table_id_t id = {9, 1234U};
    adcs_table_diag_t d;
    assert_int_equal(adcs_fsw_table_load(&g_s, &bad, &id, &d), ADCS_E_PARAM);
    assert_int_equal(d.rule, ADCS_TABLE_RULE_PID_KI);
    assert_int_equal(d.field, ADCS_TF_ID_robust_pid_ki);
    assert_int_equal(g_s.tbl.last_diag.rule, ADCS_TABLE_RULE_PID_KI);
    o = run(60, 61, 0.5);
    assert_true((o.fault_flags & ADCS_FAULT_TABLE_REJECTED) != 0);
    assert_int_equal(o.table_reject_count, 1);
    assert_int_equal(o.table_load_count, 0);
    assert_int_equal(o.table_version, 0);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    ADCS_ASSERT_NEAR(o.torque_body_Nm.v[0], u_before, 1e-3 * fabs(u_before)); /* the old kp still controls */
    o = run(61, 62, 0.5);
    assert_int_equal(o.fault_flags & ADCS_FAULT_TABLE_REJECTED, 0); /* reported once */
    assert_int_equal(o.table_reject_count, 1);
    /* NULL arguments */
    assert_int_equal(adcs_fsw_table_load(NULL, &p, &id, &d), ADCS_E_NULL);
    assert_int_equal(adcs_fsw_table_load(&g_s, NULL, &id, &d), ADCS_E_NULL);
    assert_int_equal(adcs_fsw_table_load(&g_s, &p, NULL, &d), ADCS_E_NULL);
}

static void test_load_full_init(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-03, FSW-MODE-01");
    memset(&g_s, 0, sizeof g_s);
    adcs_fsw_params_t p = adcs_test_uys1();
    const adcs_table_id_t id = {3, 0xABCD0123U};
    /* refused: nothing active, the state stays not initialised */
    adcs_fsw_params_t bad = adcs_test_uys1();
    bad.dt_s = adcs_r(2.0);
    adcs_table_diag_t d;
    assert_int_equal(adcs_fsw_table_load(&g_s, &bad, &id, &d), ADCS_E_PARAM);
    assert_int_equal(d.field, ADCS_TF_ID_dt_s);
    assert_int_equal(g_s.initialized, 0);
    adcs_fsw_out_t o;
    adcs_fsw_in_t in = adcs_test_good_in(50, adcs_test_rot_x(0.2));
    assert_int_equal(adcs_fsw_step(&g_s, &in, &o), ADCS_E_STATE);
    /* accepted: a full init, identified by the image */
    assert_int_equal(adcs_fsw_table_load(&g_s, &p, &id, &d), ADCS_OK);
    assert_int_equal(g_s.initialized, 1);
    o = run(50, 51, 0.5);
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
    assert_int_equal(o.table_version, 3);
    assert_true(o.table_crc == 0xABCD0123U);
    assert_int_equal(o.table_load_count, 1);
    assert_int_equal(o.table_reject_count, 0);
    /* a stale step still reports the table */
    in = adcs_test_good_in(40, adcs_test_rot_x(0.2));
    assert_int_equal(adcs_fsw_step(&g_s, &in, &o), ADCS_E_INPUT);
    assert_int_equal(o.table_version, 3);
    assert_int_equal(o.table_load_count, 1);
}

/* The image path as the ground uses it: image -> table -> load; the image CRC identifies it. */
static void test_load_from_image(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-03");
    adcs_fsw_params_t p = adcs_test_uys1();
    assert_int_equal(adcs_fsw_init(&g_s, &p), ADCS_OK);
    (void)run(50, 55, 0.5);
    static adcs_table_image_t img;
    static adcs_fsw_params_t cand;
    adcs_cfg_uys1_image(&img);
    img.wheel_limit[0] = ADCS_WHEELS_LIMIT_SCALE;
    const adcs_table_id_t id = {2, adcs_table_image_crc(&img)};
    assert_int_equal(adcs_params_from_image(&img, &cand, NULL), ADCS_OK);
    assert_int_equal(adcs_fsw_table_load(&g_s, &cand, &id, NULL), ADCS_OK);
    const adcs_fsw_out_t o = run(55, 56, 0.5);
    assert_true(o.table_crc == id.crc);
    assert_int_equal(g_s.params.wheels.limit_mode, ADCS_WHEELS_LIMIT_SCALE);
    assert_int_equal(o.est_initialized, 1);
}

/* Flip one byte at the start of a pass: found within one pass (+1 step), safe mode, no POINTING while
 * corrupt, a reload clears it and the normal exit of RATE_DAMPING follows. */
static void test_scrub_detects(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-04, FSW-MODE-01");
    adcs_fsw_params_t p = adcs_test_uys1();
    assert_int_equal(adcs_fsw_init(&g_s, &p), ADCS_OK);
    const int n = pass_steps(p.table_scrub_bytes);
    unsigned char *b = (unsigned char *)&g_s.params;
    b[offsetof(adcs_fsw_params_t, kd)] ^= 0x01U; /* before the first step: the first pass reads it */
    int found = -1;
    adcs_fsw_out_t o;
    for (int k = 0; (k < n + 2) && (found < 0); ++k) {
        const adcs_fsw_in_t in = adcs_test_good_in(50 + k, adcs_test_rot_x(0.2));
        (void)adcs_fsw_step(&g_s, &in, &o);
        if ((o.fault_flags & ADCS_FAULT_TABLE_CORRUPT) != 0) {
            found = k + 1;
        }
    }
    print_message("[record] %s scrub: %zu B table, %d B/step, pass %d steps, found after %d steps\n",
                  ADCS_VARIANT_NAME, sizeof g_s.params, p.table_scrub_bytes, n, found);
    assert_true((found > 0) && (found <= n + 1));
    assert_int_equal(o.mode, ADCS_MODE_RATE_DAMPING);
    assert_int_equal(o.mode_reason, ADCS_REASON_TABLE_CORRUPT);
    assert_int_equal(o.table_scrub_count, 1);
    /* still corrupt: every step flags it, the rate is low for far longer than rd_dwell, never POINTING */
    const int k_end = 50 + found + 1000;
    for (int k = 50 + found; k < k_end; ++k) {
        const adcs_fsw_in_t in = adcs_test_good_in(k, adcs_test_rot_x(0.2));
        (void)adcs_fsw_step(&g_s, &in, &o);
        assert_true((o.fault_flags & ADCS_FAULT_TABLE_CORRUPT) != 0);
        assert_int_equal(o.mode, ADCS_MODE_RATE_DAMPING);
        assert_int_equal(o.mode_reason, ADCS_REASON_TABLE_CORRUPT);
    }
    /* the reload: fault gone at once, POINTING again after rd_dwell (5 s) at a low rate */
    const adcs_table_id_t id = {1, 1U};
    assert_int_equal(adcs_fsw_table_load(&g_s, &p, &id, NULL), ADCS_OK);
    int pointing_at = -1;
    for (int k = k_end; k < k_end + 700; ++k) {
        const adcs_fsw_in_t in = adcs_test_good_in(k, adcs_test_rot_x(0.2));
        (void)adcs_fsw_step(&g_s, &in, &o);
        assert_int_equal(o.fault_flags & ADCS_FAULT_TABLE_CORRUPT, 0);
        if ((pointing_at < 0) && (o.mode == ADCS_MODE_POINTING)) {
            pointing_at = k - k_end;
            assert_int_equal(o.mode_reason, ADCS_REASON_RATE_LOW);
        }
    }
    print_message("[record] %s scrub: POINTING again %d steps after the reload\n", ADCS_VARIANT_NAME, pointing_at);
    assert_true((pointing_at >= 500) && (pointing_at < 600));
}

/* A flip in the middle of a pass, behind the scrub position: the next pass finds it (< 2 passes). The count
 * being corrupt itself is clamped where it is used. */
static void test_scrub_mid_pass_and_clamp(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-04");
    adcs_fsw_params_t p = adcs_test_uys1();
    assert_int_equal(adcs_fsw_init(&g_s, &p), ADCS_OK);
    const int n = pass_steps(p.table_scrub_bytes);
    (void)run(50, 50 + (n / 2), 0.5);
    unsigned char *b = (unsigned char *)&g_s.params;
    b[0] ^= 0x80U; /* already scrubbed in this pass */
    int found = -1;
    adcs_fsw_out_t o;
    for (int k = 50 + (n / 2); (k < 50 + (3 * n)) && (found < 0); ++k) {
        const adcs_fsw_in_t in = adcs_test_good_in(k, adcs_test_rot_x(0.2));
        (void)adcs_fsw_step(&g_s, &in, &o);
        if ((o.fault_flags & ADCS_FAULT_TABLE_CORRUPT) != 0) {
            found = k + 1 - (50 + (n / 2));
        }
    }
    assert_true((found > 0) && (found <= 2 * n));
    /* table_scrub_bytes hit (0, or beyond the table): at least 1 byte, at most the whole table per step */
    assert_int_equal(adcs_fsw_init(&g_s, &p), ADCS_OK);
    g_s.params.table_scrub_bytes = 0;
    (void)run(50, 52, 0.5);
    assert_int_equal(g_s.tbl.scrub_pos, 2U);
    p.table_scrub_bytes = 4096;
    assert_int_equal(adcs_fsw_init(&g_s, &p), ADCS_OK);
    o = run(50, 53, 0.5);
    assert_int_equal(o.table_scrub_count, 3);
    assert_int_equal(o.fault_flags & ADCS_FAULT_TABLE_CORRUPT, 0);
}

/* 10,000 clean steps: no scrub fault, the passes are counted. */
static void test_scrub_clean_run(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-PARAM-04");
    adcs_fsw_params_t p = adcs_test_uys1();
    assert_int_equal(adcs_fsw_init(&g_s, &p), ADCS_OK);
    adcs_fsw_out_t o;
    for (int k = 0; k < 10000; ++k) {
        const adcs_fsw_in_t in = adcs_test_good_in(50 + k, adcs_test_rot_x(0.2 * cos(1e-3 * (double)k)));
        (void)adcs_fsw_step(&g_s, &in, &o);
        assert_int_equal(o.fault_flags & (ADCS_FAULT_TABLE_CORRUPT | ADCS_FAULT_TABLE_REJECTED), 0);
    }
    assert_int_equal(o.table_scrub_count, 10000 / pass_steps(p.table_scrub_bytes));
    assert_int_equal(o.mode, ADCS_MODE_POINTING);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_load_in_flight),
        cmocka_unit_test(test_load_refused),
        cmocka_unit_test(test_load_full_init),
        cmocka_unit_test(test_load_from_image),
        cmocka_unit_test(test_scrub_detects),
        cmocka_unit_test(test_scrub_mid_pass_and_clamp),
        cmocka_unit_test(test_scrub_clean_run),
    };
    return cmocka_run_group_tests_name("adcs_fsw_table_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
