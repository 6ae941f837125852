/**
 * @file test_app_codec.c
 * @brief The FSW app codec, per numeric variant: the run check of the link (run nonce and step sequence,
 *        docs/security.md) and the checked double -> flight-scalar conversions of every decoded input field.
 *
 * The conversion cases are hand-set per variant: f64 holds every finite double; f32 a double up to FLT_MAX
 * (3.4028234663852886e38, above it (float)x would be undefined); fix (Q23.40) a magnitude below 2^23 = 8388608.
 * Each out-of-range value must be dropped at decode (DROP_NONFINITE) and, handed to the conversion directly,
 * become the core's NaN, which the core refuses (REJECT_NONFINITE) with a finite output. Built with the
 * sanitize preset (UBSan incl. float-cast-overflow) this runs every conversion with the checks armed.
 */
#include <float.h>
#include <limits.h>
#include <math.h>
#include <string.h>

#include "adcs_test.h"

#include "adcs_app_codec.h"
#include "adcs_app_table.h"

/* ---- run check ---------------------------------------------------------------------------------------- */

static void test_run_check_sequence(void **state)
{
    ADCS_REQUIREMENT("LINK-SEC-01, LINK-SEC-02");
    (void)state;
    adcs_app_run_t run;
    int repeat = 7;
    adcs_app_run_reset(&run);
    /* no run yet: nothing belongs to it */
    assert_int_equal(adcs_app_run_check(&run, 42, 0, &repeat), ADCS_APP_DROP_NO_RUN);
    assert_int_equal(repeat, 0);
    assert_int_equal(adcs_app_run_accepts(&run, 42), ADCS_APP_DROP_NO_RUN);
    adcs_app_run_begin(&run, 42, 0);
    assert_int_equal(adcs_app_run_accepts(&run, 42), ADCS_APP_DROP_NONE);
    assert_int_equal(adcs_app_run_accepts(&run, 43), ADCS_APP_DROP_RUN_ID);
    /* the first step is the CMD_START's; another nonce, or a later step, is foreign */
    assert_int_equal(adcs_app_run_check(&run, 42, 0, &repeat), ADCS_APP_DROP_NONE);
    assert_int_equal(repeat, 0);
    assert_int_equal(adcs_app_run_check(&run, 41, 0, &repeat), ADCS_APP_DROP_RUN_ID);
    assert_int_equal(adcs_app_run_check(&run, 42, 1, &repeat), ADCS_APP_DROP_SEQUENCE);
    assert_int_equal(adcs_app_run_check(&run, 42, INT64_MAX, &repeat), ADCS_APP_DROP_SEQUENCE);
    assert_int_equal(adcs_app_run_check(&run, 42, -1, &repeat), ADCS_APP_DROP_STALE_STEP); /* no answer yet */
    adcs_app_run_answered(&run, 0);
    /* step 0 again: a repeat (answer from the cache); 1 next; 2 and later past the next */
    assert_int_equal(adcs_app_run_check(&run, 42, 0, &repeat), ADCS_APP_DROP_NONE);
    assert_int_equal(repeat, 1);
    assert_int_equal(adcs_app_run_check(&run, 42, 1, &repeat), ADCS_APP_DROP_NONE);
    assert_int_equal(repeat, 0);
    assert_int_equal(adcs_app_run_check(&run, 42, 2, &repeat), ADCS_APP_DROP_SEQUENCE);
    assert_int_equal(adcs_app_run_check(&run, 42, 52, &repeat), ADCS_APP_DROP_SEQUENCE);
    /* the nonce is checked before the step: another run's future step is RUN_ID, not SEQUENCE */
    assert_int_equal(adcs_app_run_check(&run, 7, 52, &repeat), ADCS_APP_DROP_RUN_ID);
    adcs_app_run_answered(&run, 1);
    adcs_app_run_answered(&run, 2);
    assert_int_equal(adcs_app_run_check(&run, 42, 1, &repeat), ADCS_APP_DROP_STALE_STEP);
    assert_int_equal(adcs_app_run_check(&run, 42, INT64_MIN, &repeat), ADCS_APP_DROP_STALE_STEP);
    /* a run taken mid-way (a restarted node and the sim's re-sent CMD_START at step 1200) */
    adcs_app_run_reset(&run);
    adcs_app_run_begin(&run, 42, 1200);
    assert_int_equal(adcs_app_run_check(&run, 42, 1199, &repeat), ADCS_APP_DROP_STALE_STEP);
    assert_int_equal(adcs_app_run_check(&run, 42, 1201, &repeat), ADCS_APP_DROP_SEQUENCE);
    assert_int_equal(adcs_app_run_check(&run, 42, 1200, &repeat), ADCS_APP_DROP_NONE);
    assert_int_equal(repeat, 0);
    /* the reasons that are foreign traffic */
    assert_int_equal(adcs_app_drop_is_foreign(ADCS_APP_DROP_RUN_ID), 1);
    assert_int_equal(adcs_app_drop_is_foreign(ADCS_APP_DROP_SEQUENCE), 1);
    assert_int_equal(adcs_app_drop_is_foreign(ADCS_APP_DROP_NO_RUN), 0);
    assert_int_equal(adcs_app_drop_is_foreign(ADCS_APP_DROP_STALE_STEP), 0);
    assert_int_equal(adcs_app_drop_is_foreign(ADCS_APP_DROP_NONE), 0);
}

static adcs_run_control_t ctl(int8_t command, int64_t run_id, int64_t step)
{
    adcs_run_control_t m;
    memset(&m, 0, sizeof m);
    m.command = command;
    m.run_id = run_id;
    m.step = step;
    m.icd_version = ADCS_RUN_CONTROL_T_ICD_VERSION;
    return m;
}

static void test_run_control_decisions(void **state)
{
    ADCS_REQUIREMENT("LINK-SEC-01, LINK-SEC-02");
    (void)state;
    adcs_app_run_t run;
    adcs_app_drop_t why = ADCS_APP_DROP_NONE;
    adcs_app_run_reset(&run);
    adcs_run_control_t m = ctl(ADCS_RUN_CONTROL_T_CMD_STOP, 42, 0);
    assert_int_equal(adcs_app_run_control(&run, &m, &why), ADCS_APP_CTL_DROP);
    assert_int_equal(why, ADCS_APP_DROP_NO_RUN); /* nothing to stop */
    m = ctl(ADCS_RUN_CONTROL_T_CMD_START, 0, 0);
    assert_int_equal(adcs_app_run_control(&run, &m, &why), ADCS_APP_CTL_DROP);
    assert_int_equal(why, ADCS_APP_DROP_RUN_ID); /* 0 is never a nonce */
    m = ctl(ADCS_RUN_CONTROL_T_CMD_START, 42, -1);
    assert_int_equal(adcs_app_run_control(&run, &m, &why), ADCS_APP_CTL_DROP);
    assert_int_equal(why, ADCS_APP_DROP_SIZE);
    m = ctl(ADCS_RUN_CONTROL_T_CMD_START, 42, 0);
    m.icd_version = 1; /* a peer of the previous interface version */
    assert_int_equal(adcs_app_run_control(&run, &m, &why), ADCS_APP_CTL_DROP);
    assert_int_equal(why, ADCS_APP_DROP_FINGERPRINT);
    m = ctl(ADCS_RUN_CONTROL_T_CMD_START, 42, 0);
    assert_int_equal(adcs_app_run_control(&run, &m, &why), ADCS_APP_CTL_START);
    assert_int_equal(why, ADCS_APP_DROP_NONE);
    adcs_app_run_begin(&run, m.run_id, m.step);
    /* in the run: its own CMD_START again is a repeat; another run's CMD_START and CMD_STOP are refused */
    m = ctl(ADCS_RUN_CONTROL_T_CMD_START, 42, 17);
    assert_int_equal(adcs_app_run_control(&run, &m, &why), ADCS_APP_CTL_REPEAT);
    for (int64_t forged = 1; forged <= 7; ++forged) {
        m = ctl(ADCS_RUN_CONTROL_T_CMD_START, 42 + forged, 0);
        assert_int_equal(adcs_app_run_control(&run, &m, &why), ADCS_APP_CTL_DROP);
        assert_int_equal(why, ADCS_APP_DROP_RUN_ID);
    }
    m = ctl(ADCS_RUN_CONTROL_T_CMD_STOP, -42, 0);
    assert_int_equal(adcs_app_run_control(&run, &m, &why), ADCS_APP_CTL_DROP);
    assert_int_equal(why, ADCS_APP_DROP_RUN_ID);
    m = ctl(5, 42, 0);
    assert_int_equal(adcs_app_run_control(&run, &m, &why), ADCS_APP_CTL_DROP);
    assert_int_equal(why, ADCS_APP_DROP_SIZE);
    m = ctl(ADCS_RUN_CONTROL_T_CMD_STOP, 42, 500);
    assert_int_equal(adcs_app_run_control(&run, &m, &why), ADCS_APP_CTL_STOP);
    assert_int_equal(run.run_id, 42); /* deciding never changes the run */
}

static void test_reply_check_of_the_sim(void **state)
{
    ADCS_REQUIREMENT("LINK-SEC-02");
    (void)state;
    assert_int_equal(adcs_app_reply_check(42, 10, 42, 10), ADCS_APP_DROP_NONE);
    assert_int_equal(adcs_app_reply_check(42, 10, 42, 9), ADCS_APP_DROP_STALE_STEP);  /* late answer */
    assert_int_equal(adcs_app_reply_check(42, 10, 42, 11), ADCS_APP_DROP_SEQUENCE);   /* never asked */
    assert_int_equal(adcs_app_reply_check(42, 10, 43, 10), ADCS_APP_DROP_RUN_ID);
    assert_int_equal(adcs_app_reply_check(0, 10, 0, 10), ADCS_APP_DROP_RUN_ID);       /* no run: nothing fits */
}

static void test_run_control_decode(void **state)
{
    ADCS_REQUIREMENT("LINK-SEC-02");
    (void)state;
    adcs_run_control_t in = ctl(ADCS_RUN_CONTROL_T_CMD_START, 0x123456789abcdefLL, 3);
    uint8_t buf[128];
    const int n = adcs_run_control_t_encode(buf, 0, (int)sizeof buf, &in);
    assert_true(n > 8);
    adcs_run_control_t out;
    assert_int_equal(adcs_app_decode_run_control(buf, (size_t)n, &out), ADCS_APP_DROP_NONE);
    assert_int_equal(out.run_id, in.run_id);
    assert_int_equal(out.step, 3);
    assert_int_equal(adcs_app_decode_run_control(buf, (size_t)n - 1U, &out), ADCS_APP_DROP_TRUNCATED);
    assert_int_equal(adcs_app_decode_run_control(buf, 4U, &out), ADCS_APP_DROP_TRUNCATED);
    buf[0] ^= 0x01U;
    assert_int_equal(adcs_app_decode_run_control(buf, (size_t)n, &out), ADCS_APP_DROP_FINGERPRINT);
    buf[0] ^= 0x01U;
    /* a size no decoder's int can hold is refused before any decoding (only the fingerprint is read) */
    assert_int_equal(adcs_app_decode_run_control(buf, (size_t)INT_MAX + 1U, &out), ADCS_APP_DROP_SIZE);
}

/* ---- conversions ------------------------------------------------------------------------------------------ */

/* 1 when this variant's scalar holds x (hand-set limits, see the file comment). */
static int holds(double x)
{
    if (!isfinite(x)) { return 0; }
#if defined(ADCS_REAL_F64)
    return 1;
#elif defined(ADCS_REAL_F32)
    return (fabs(x) <= 3.4028234663852886e38) ? 1 : 0;
#else
    return (fabs(x) < 8388608.0) ? 1 : 0;
#endif
}

/* Values every variant must handle without undefined behaviour: the non-finite ones, the doubles' extremes, and
 * both sides of the f32 and fix limits. */
static const double k_values[] = {NAN, INFINITY, -INFINITY, DBL_MAX, -DBL_MAX, 1e300, -1e300,
                                  3.4028234663852886e38, 3.5e38, -3.5e38, 8388608.0, -8388608.0,
                                  8388607.5, -8388607.5, 9.2233720368547758e18, 1e-310, 0.25};
#define N_VALUES (sizeof k_values / sizeof k_values[0])

static int is_core_nan(adcs_real_t x) { return adcs_isfinite(x) ? 0 : 1; }

static void test_real_conversion_is_checked(void **state)
{
    ADCS_REQUIREMENT("LINK-CONV-01");
    (void)state;
    for (size_t i = 0; i < N_VALUES; ++i) {
        const double x = k_values[i];
        const adcs_real_t r = adcs_app_real(x);
        if (holds(x)) {
            assert_false(is_core_nan(r));
            assert_true(r == adcs_r(x)); /* the plain conversion, bit for bit, when in range */
        } else {
            assert_true(is_core_nan(r));
        }
    }
    /* 8388607.5 is representable in fix exactly (2^40 LSB per unit): the value comes back */
    assert_true(fabs(ADCS_TEST_D(adcs_app_real(8388607.5)) - 8388607.5) <= ADCS_TEST_PICK(0.0, 0.5, 0.0));
}

static int encode_st(const adcs_star_tracker_t *m, uint8_t *buf, int cap)
{
    return adcs_star_tracker_t_encode(buf, 0, cap, m);
}

static adcs_star_tracker_t good_st(void)
{
    adcs_star_tracker_t st;
    memset(&st, 0, sizeof st);
    st.utime = 10000;
    st.step = 1;
    st.run_id = 42;
    st.sample_utime = 10000;
    st.q_BN[3] = 1.0;
    st.status = ADCS_STAR_TRACKER_T_STATUS_VALID;
    return st;
}

static adcs_wheel_tach_t good_tach(void)
{
    adcs_wheel_tach_t t;
    memset(&t, 0, sizeof t);
    t.utime = 10000;
    t.step = 1;
    t.run_id = 42;
    t.n_wheels = 3;
    return t;
}

/* Each of the 14 converted fields (q_BN[4], w_BN_B[3] of the star tracker, h_Nms[4] of the tachometer, w_BN_B[3]
 * of the gyro), each value: decode drops exactly the ones this variant cannot hold. */
static void test_decode_drops_unrepresentable_fields(void **state)
{
    ADCS_REQUIREMENT("LINK-CONV-01");
    (void)state;
    uint8_t buf[512];
    for (size_t v = 0; v < N_VALUES; ++v) {
        const double x = k_values[v];
        const adcs_app_drop_t want = holds(x) ? ADCS_APP_DROP_NONE : ADCS_APP_DROP_NONFINITE;
        for (int f = 0; f < 7; ++f) {
            adcs_star_tracker_t st = good_st();
            if (f < 4) { st.q_BN[f] = x; } else { st.w_BN_B[f - 4] = x; }
            const int n = encode_st(&st, buf, (int)sizeof buf);
            adcs_star_tracker_t out;
            assert_int_equal(adcs_app_decode_star_tracker(buf, (size_t)n, &out), want);
        }
        for (int f = 0; f < 4; ++f) {
            adcs_wheel_tach_t t = good_tach();
            t.h_Nms[f] = x;
            const int n = adcs_wheel_tach_t_encode(buf, 0, (int)sizeof buf, &t);
            adcs_wheel_tach_t out;
            assert_int_equal(adcs_app_decode_wheel_tach(buf, (size_t)n, &out), want);
        }
        for (int f = 0; f < 3; ++f) {
            adcs_gyro_t g;
            memset(&g, 0, sizeof g);
            g.run_id = 42;
            g.w_BN_B[f] = x;
            const int n = adcs_gyro_t_encode(buf, 0, (int)sizeof buf, &g);
            adcs_gyro_t out;
            assert_int_equal(adcs_app_decode_gyro(buf, (size_t)n, &out), want);
        }
        /* the tachometer speed stays a double (not an FSW input): only a non-finite one is dropped */
        adcs_wheel_tach_t t = good_tach();
        t.speed_rad_s[0] = x;
        const int n = adcs_wheel_tach_t_encode(buf, 0, (int)sizeof buf, &t);
        adcs_wheel_tach_t out;
        assert_int_equal(adcs_app_decode_wheel_tach(buf, (size_t)n, &out),
                         isfinite(x) ? ADCS_APP_DROP_NONE : ADCS_APP_DROP_NONFINITE);
    }
}

/* ---- one message per step each way (ICD 3) -------------------------------------------------------------- */

static adcs_fsw_sensors_t good_sensors(int has_gyro)
{
    adcs_fsw_sensors_t b;
    memset(&b, 0, sizeof b);
    b.st = good_st();
    b.tach = good_tach();
    b.has_gyro = (int8_t)has_gyro;
    b.gyro.utime = 10000;
    b.gyro.step = 1;
    b.gyro.run_id = 42;
    b.gyro.w_BN_B[1] = 0.01;
    return b;
}

static adcs_app_drop_t decode_sensors(const adcs_fsw_sensors_t *m, int trim, adcs_fsw_sensors_t *out)
{
    static uint8_t buf[1024];
    const int n = adcs_fsw_sensors_t_encode(buf, 0, (int)sizeof buf, m);
    assert_true(n > trim);
    return adcs_app_decode_sensors(buf, (size_t)(n - trim), out);
}

/* The sensor bundle is accepted exactly when its parts would be on their own channels and all of them belong to
 * one step of one run; the gyro part counts only with has_gyro = 1. */
static void test_sensor_bundle_decode(void **state)
{
    ADCS_REQUIREMENT("LINK-08, FSW-LINK-01, LINK-CONV-01");
    (void)state;
    adcs_fsw_sensors_t out;
    adcs_fsw_sensors_t b = good_sensors(1);
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_NONE);
    assert_true(out.st.step == 1 && out.st.run_id == 42 && out.tach.n_wheels == 3 && out.has_gyro == 1);
    assert_true(out.gyro.w_BN_B[1] == 0.01);
    assert_int_equal(decode_sensors(&b, 3, &out), ADCS_APP_DROP_TRUNCATED);
    b = good_sensors(0);
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_NONE);
    /* each part's own checks */
    b.st.q_BN[0] = NAN;
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_NONFINITE);
    b = good_sensors(0);
    b.tach.n_wheels = 5;
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_SIZE);
    b = good_sensors(0);
    b.tach.h_Nms[2] = INFINITY;
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_NONFINITE);
    /* the gyro part only with has_gyro = 1 */
    b = good_sensors(0);
    b.gyro.w_BN_B[0] = NAN;
    b.gyro.step = 99;
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_NONE);
    b.has_gyro = 1;
    b.gyro.step = 1;
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_NONFINITE);
    b = good_sensors(0);
    b.has_gyro = 2;
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_SIZE);
    /* parts of another step or run */
    b = good_sensors(1);
    b.tach.step = 2;
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_SIZE);
    b = good_sensors(1);
    b.tach.run_id = 43;
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_SIZE);
    b = good_sensors(1);
    b.gyro.step = 0;
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_SIZE);
    b = good_sensors(1);
    b.gyro.run_id = 7;
    assert_int_equal(decode_sensors(&b, 0, &out), ADCS_APP_DROP_SIZE);
    /* a per-channel message on the bundle's channel is another type */
    uint8_t buf[512];
    const adcs_star_tracker_t st = good_st();
    const int n = encode_st(&st, buf, (int)sizeof buf);
    assert_int_equal(adcs_app_decode_sensors(buf, (size_t)n, &out), ADCS_APP_DROP_FINGERPRINT);
}

/* The answer bundle: the command as its own decoder checks it, telemetry and command of one step and run. */
static void test_answer_bundle_decode(void **state)
{
    ADCS_REQUIREMENT("LINK-08, FSW-LINK-01");
    (void)state;
    static adcs_fsw_answer_t a;
    static adcs_fsw_answer_t out;
    static uint8_t buf[2048];
    memset(&a, 0, sizeof a);
    a.tlm.step = a.cmd.step = 5;
    a.tlm.run_id = a.cmd.run_id = 42;
    a.cmd.n_wheels = 3;
    a.cmd.torque_Nm[0] = 1e-3;
    int n = adcs_fsw_answer_t_encode(buf, 0, (int)sizeof buf, &a);
    assert_int_equal(adcs_app_decode_answer(buf, (size_t)n, &out), ADCS_APP_DROP_NONE);
    assert_true(out.cmd.step == 5 && out.tlm.run_id == 42 && out.cmd.torque_Nm[0] == 1e-3);
    assert_int_equal(adcs_app_decode_answer(buf, (size_t)n - 1U, &out), ADCS_APP_DROP_TRUNCATED);
    a.cmd.torque_Nm[1] = NAN;
    n = adcs_fsw_answer_t_encode(buf, 0, (int)sizeof buf, &a);
    assert_int_equal(adcs_app_decode_answer(buf, (size_t)n, &out), ADCS_APP_DROP_NONFINITE);
    a.cmd.torque_Nm[1] = 0.0;
    a.cmd.n_wheels = 0;
    n = adcs_fsw_answer_t_encode(buf, 0, (int)sizeof buf, &a);
    assert_int_equal(adcs_app_decode_answer(buf, (size_t)n, &out), ADCS_APP_DROP_SIZE);
    a.cmd.n_wheels = 3;
    a.tlm.step = 4;
    n = adcs_fsw_answer_t_encode(buf, 0, (int)sizeof buf, &a);
    assert_int_equal(adcs_app_decode_answer(buf, (size_t)n, &out), ADCS_APP_DROP_SIZE);
    a.tlm.step = 5;
    a.tlm.run_id = 41;
    n = adcs_fsw_answer_t_encode(buf, 0, (int)sizeof buf, &a);
    assert_int_equal(adcs_app_decode_answer(buf, (size_t)n, &out), ADCS_APP_DROP_SIZE);
}

/* A core on the boot table, as the FSW node's reinit loads it. */
static void boot_core(adcs_fsw_state_t *fsw, adcs_fsw_params_t *inactive)
{
    static adcs_table_image_t img;
    adcs_table_id_t id;
    adcs_table_diag_t diag;
    adcs_cfg_uys1_image(&img);
    id.version = 0;
    id.crc = adcs_table_image_crc(&img);
    memset(fsw, 0, sizeof *fsw);
    assert_int_equal(adcs_app_table_activate(fsw, inactive, &img, &id, &diag), ADCS_OK);
}

static int out_finite(const adcs_fsw_out_t *o)
{
    int ok = 1;
    for (int i = 0; i < 4; ++i) { ok &= isfinite(adcs_to_double(o->torque_wheel_Nm[i])) ? 1 : 0; }
    for (int i = 0; i < 3; ++i) { ok &= isfinite(adcs_to_double(o->torque_body_Nm.v[i])) ? 1 : 0; }
    for (int i = 0; i < 4; ++i) { ok &= isfinite(adcs_to_double(o->q_BN_est.q[i])) ? 1 : 0; }
    return ok;
}

/* A caller that skips the decode (in-process link, PIL image with a bad frame) still never converts out of range:
 * each field becomes the core's NaN, the core refuses the sample and its output stays finite. */
static void test_unrepresentable_input_is_a_core_reject_not_ub(void **state)
{
    ADCS_REQUIREMENT("LINK-CONV-01");
    (void)state;
    static adcs_fsw_state_t fsw;
    static adcs_fsw_params_t inactive;
    for (size_t v = 0; v < N_VALUES; ++v) {
        const double x = k_values[v];
        if (holds(x)) { continue; }
        for (int f = 0; f < 11; ++f) { /* q 0..3, w 4..6, h 7..10 (wheel 4 is absent: n_wheels = 3) */
            adcs_star_tracker_t st = good_st();
            adcs_wheel_tach_t t = good_tach();
            if (f < 4) { st.q_BN[f] = x; } else if (f < 7) { st.w_BN_B[f - 4] = x; } else { t.h_Nms[f - 7] = x; }
            adcs_fsw_in_t in;
            adcs_fsw_out_t out;
            adcs_app_sensors_to_in(&st, &t, &in);
            const adcs_real_t got = (f < 4) ? in.st_q_BN.q[f] : (f < 7) ? in.st_w_BN_B.v[f - 4] : in.tach_h_Nms[f - 7];
            if (f == 10) { /* past n_wheels: not converted at all, zero and NO_DATA */
                assert_true(got == adcs_r(0.0));
                assert_int_equal(in.tach_status[3], ADCS_WHEEL_TACH_T_STATUS_NO_DATA);
                continue;
            }
            assert_true(is_core_nan(got));
            boot_core(&fsw, &inactive);
            (void)adcs_fsw_step(&fsw, &in, &out);
            assert_true(out_finite(&out));
            assert_int_equal(out.input_reject_count[ADCS_REJECT_NONFINITE], 1);
            assert_true((out.fault_flags & ((f < 7) ? ADCS_FAULT_ST_INVALID : ADCS_FAULT_TACH_INVALID)) != 0);
        }
        adcs_gyro_t g;
        memset(&g, 0, sizeof g);
        adcs_fsw_in_t in;
        for (int f = 0; f < 3; ++f) {
            g.w_BN_B[0] = g.w_BN_B[1] = g.w_BN_B[2] = 0.0;
            g.w_BN_B[f] = x;
            adcs_app_gyro_to_in(&g, &in);
            assert_true(is_core_nan(in.gyro_w_B.v[f]));
            assert_false(is_core_nan(in.gyro_w_B.v[(f + 1) % 3]));
        }
    }
}

static void test_crc_bits_and_run_id_tags(void **state)
{
    ADCS_REQUIREMENT("LINK-CONV-01, LINK-SEC-01");
    (void)state;
    assert_int_equal(adcs_app_u32_bits(0U), 0);
    assert_int_equal(adcs_app_u32_bits(2147483647U), INT32_MAX);
    assert_int_equal(adcs_app_u32_bits(2147483648U), INT32_MIN);
    assert_int_equal(adcs_app_u32_bits(4294967295U), -1);
    assert_int_equal(adcs_app_u32_bits(0x2184a185U), 0x2184a185);
    assert_int_equal(adcs_app_u32_bits(0xdeadbeefU), (int32_t)(0xdeadbeefLL - 4294967296LL));
    /* the answers carry the nonce and step they are given */
    static adcs_fsw_out_t out;
    static adcs_fsw_telemetry_t tlm;
    adcs_wheel_cmd_t cmd;
    const int32_t drops[ADCS_APP_DROP_SLOTS] = {0, 0, 0, 0, 0, 11, 2, 0};
    memset(&out, 0, sizeof out);
    out.n_wheels = 3;
    out.table_crc = 0xdeadbeefU;
    adcs_app_out_to_tlm(&out, 9, 90000, 0x7edcba9876543210LL, drops, &tlm);
    adcs_app_out_to_cmd(&out, 9, 90000, 0x7edcba9876543210LL, &cmd);
    assert_int_equal(tlm.run_id, 0x7edcba9876543210LL);
    assert_int_equal(cmd.run_id, 0x7edcba9876543210LL);
    assert_int_equal(tlm.step, 9);
    assert_int_equal(tlm.table_crc32, adcs_app_u32_bits(0xdeadbeefU));
    assert_int_equal(tlm.link_drop_count[ADCS_FSW_TELEMETRY_T_DROP_RUN_ID], 11);
    assert_int_equal(tlm.link_drop_count[ADCS_FSW_TELEMETRY_T_DROP_SEQUENCE], 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_run_check_sequence),
        cmocka_unit_test(test_run_control_decisions),
        cmocka_unit_test(test_reply_check_of_the_sim),
        cmocka_unit_test(test_run_control_decode),
        cmocka_unit_test(test_real_conversion_is_checked),
        cmocka_unit_test(test_decode_drops_unrepresentable_fields),
        cmocka_unit_test(test_unrepresentable_input_is_a_core_reject_not_ub),
        cmocka_unit_test(test_crc_bits_and_run_id_tags),
        cmocka_unit_test(test_sensor_bundle_decode),
        cmocka_unit_test(test_answer_bundle_decode),
    };
    return cmocka_run_group_tests_name("app_codec_" ADCS_VARIANT_NAME, tests, NULL, NULL);
}
