/**
 * @file fuzz_lcm_decode.c
 * @brief libFuzzer target lcm_decode_<variant>: the LCM payload decoders of the FSW node, the PIL image and the
 *        sim node on arbitrary bytes, and the codec's conversions around them (docs/fuzzing.md).
 *
 * Input: byte 0 selects the message, the rest is the payload as received on its channel:
 *   0 star_tracker_t + 1 wheel_tach_t (adcs_app_decode_*, then adcs_app_sensors_to_in, one adcs_fsw_step,
 *     adcs_app_out_to_tlm / _to_cmd, encoded and decoded again as the sim does), 2 gyro_t (+ adcs_app_gyro_to_in),
 *   3 wheel_cmd_t (the sim's adcs_app_decode_wheel_cmd), 4 fsw_table_t (adcs_app_decode_table,
 *   adcs_app_table_from_msg), 5 run_control_t (adcs_app_decode_run_control and the run decision
 *   adcs_app_run_control), 6 fsw_telemetry_t (the sim's adcs_app_decode_telemetry), 7 fsw_table_status_t,
 *   8 fsw_sensors_t (the FSW node's adcs_app_decode_sensors: one message per step) and 9 fsw_answer_t (the sim's
 *   adcs_app_decode_answer). For 0 and 1 the payload is split: u16 length of the star-tracker payload, that
 *   payload, the tachometer payload.
 * Invariants: a payload a decoder accepts re-encodes to exactly the bytes received (same size, fingerprint,
 * every field) and has the properties the decoder promises (finite values, 1..4 wheels); the conversion to the
 * core's inputs copies times and statuses and maps every value the variant holds to the nearest scalar (fix:
 * within 2^-41) and every other to the core's NaN; a CMD_START is taken only without a run (valid nonce, step,
 * interface version) and no message of another run is acted on mid-run; the command and telemetry the FSW
 * answers with always pass the sim's decoders; a bundle (8, 9) is accepted only when each of its parts, sent on
 * its own channel, would be, and all parts carry one step and one run.
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "adcs_fuzz.h"
#include "adcs_app_codec.h"
#include "adcs_app_table.h"
#include "adcs_cfg_uys1.h"
#include "adcs_fsw_table_status_t.h"
#include "adcs_run_control_t.h"

#define ENC_MAX 4096

/* Re-encode a decoded message and compare with the received payload. */
#define ROUNDTRIP(type, msg, data, size)                                                                 \
    do {                                                                                                 \
        static uint8_t enc_[ENC_MAX];                                                                     \
        const int n_ = type##_encoded_size(msg);                                                          \
        ADCS_FUZZ_CHECK((n_ > 0) && ((size_t)n_ == (size)), #type ": accepted %zu bytes, encodes to %d",   \
                        (size_t)(size), n_);                                                             \
        ADCS_FUZZ_CHECK(type##_encode(enc_, 0, ENC_MAX, msg) == n_, #type ": re-encode failed");          \
        ADCS_FUZZ_CHECK(memcmp(enc_, data, (size_t)n_) == 0, #type ": re-encoded bytes differ");         \
    } while (0)

/* The conversion of one message value to the core's scalar: adcs_r(x) when the variant holds x, else the NaN
 * the core rejects (adcs_app_real); never a conversion out of range. */
static void check_conv(double x, adcs_real_t r, const char *what)
{
    if (adcs_r_no_overflow(x) == 0) {
        ADCS_FUZZ_CHECK(adcs_isfinite(r) == 0, "%s: %.17g beyond the variant's range became a finite value", what, x);
        return;
    }
    ADCS_FUZZ_CHECK(adcs_isfinite(r) != 0, "%s: representable %.17g became non-finite", what, x);
#if defined(ADCS_REAL_FIX)
    if ((adcs_fuzz_avoid_known() != 0) && (fabs(x) >= 4096.0) && (fabs(x) < 8192.0)) {
        /* known: there x * 2^40 + 0.5 is a tie in double and rounds to even, up to 1 LSB off (docs/fuzzing.md) */
    } else {
        ADCS_FUZZ_CHECK(fabs(adcs_to_double(r) - x) <= ldexp(1.0, -41), "%s: %.17g -> %.17g", what, x,
                        adcs_to_double(r));
    }
#elif defined(ADCS_REAL_F32)
    /* round to nearest: half an ulp, or half the smallest subnormal */
    ADCS_FUZZ_CHECK(fabs((double)r - x) <= fmax(fabs(x) * (double)FLT_EPSILON, 1.5e-45), "%s: %.17g -> %.9g", what,
                    x, (double)r);
#else
    ADCS_FUZZ_CHECK(r == x, "%s: %.17g -> %.17g", what, x, r);
#endif
}

/* Star tracker + tach of one step, through the core, and the answer through the sim's decoders. */
static void sensors_step(const uint8_t *data, size_t size)
{
    static adcs_fsw_state_t fsw;
    adcs_fuzz_rd_t r = adcs_fuzz_rd(data, size);
    size_t n_st = adcs_fuzz_u16(&r);
    const size_t off = (size < 2U) ? size : 2U;
    if (n_st > (size - off)) { n_st = size - off; }
    const uint8_t *p_st = data + off;
    const uint8_t *p_tach = p_st + n_st;
    const size_t n_tach = size - off - n_st;
    adcs_star_tracker_t st;
    adcs_wheel_tach_t tach;
    const adcs_app_drop_t d_st = adcs_app_decode_star_tracker(p_st, n_st, &st);
    const adcs_app_drop_t d_tach = adcs_app_decode_wheel_tach(p_tach, n_tach, &tach);
    ADCS_FUZZ_CHECK((d_st >= ADCS_APP_DROP_NONE) && (d_st < ADCS_APP_DROP_SLOTS), "drop code %d", (int)d_st);
    ADCS_FUZZ_CHECK((d_tach >= ADCS_APP_DROP_NONE) && (d_tach < ADCS_APP_DROP_SLOTS), "drop code %d", (int)d_tach);
    if (d_st == ADCS_APP_DROP_NONE) {
        ROUNDTRIP(adcs_star_tracker_t, &st, p_st, n_st);
        for (int i = 0; i < 4; ++i) { ADCS_FUZZ_CHECK(isfinite(st.q_BN[i]), "accepted non-finite q"); }
        for (int i = 0; i < 3; ++i) { ADCS_FUZZ_CHECK(isfinite(st.w_BN_B[i]), "accepted non-finite w"); }
    }
    if (d_tach == ADCS_APP_DROP_NONE) {
        ROUNDTRIP(adcs_wheel_tach_t, &tach, p_tach, n_tach);
        ADCS_FUZZ_CHECK((tach.n_wheels >= 1) && (tach.n_wheels <= 4), "accepted n_wheels %d", (int)tach.n_wheels);
        for (int j = 0; j < 4; ++j) {
            ADCS_FUZZ_CHECK(isfinite(tach.h_Nms[j]) && isfinite(tach.speed_rad_s[j]), "accepted non-finite tach");
        }
    }
    if ((d_st != ADCS_APP_DROP_NONE) || (d_tach != ADCS_APP_DROP_NONE)) { return; }

    adcs_fsw_in_t in;
    adcs_app_sensors_to_in(&st, &tach, &in);
    ADCS_FUZZ_CHECK((in.utime_us == st.utime) && (in.st_sample_utime_us == st.sample_utime) &&
                    (in.st_status == st.status), "times / status not copied");
    for (int i = 0; i < 4; ++i) { check_conv(st.q_BN[i], in.st_q_BN.q[i], "q_BN"); }
    for (int i = 0; i < 3; ++i) { check_conv(st.w_BN_B[i], in.st_w_BN_B.v[i], "w_BN_B"); }
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        if (j < tach.n_wheels) {
            check_conv(tach.h_Nms[j], in.tach_h_Nms[j], "h_Nms");
            ADCS_FUZZ_CHECK(in.tach_status[j] == tach.status[j], "tach status not copied");
        } else {
            ADCS_FUZZ_CHECK((in.tach_h_Nms[j] == adcs_r(0.0)) && (in.tach_status[j] == ADCS_WHEEL_TACH_T_STATUS_NO_DATA),
                            "wheel %d beyond n_wheels not NO_DATA", j);
        }
    }
    ADCS_FUZZ_CHECK(in.gyro_status == ADCS_GYRO_T_STATUS_NO_DATA, "gyro not NO_DATA");

    if ((adcs_fuzz_avoid_known() != 0) && ((st.sample_utime > st.utime) || (st.utime != adcs_fuzz_clamp_time(st.utime)) ||
                                           (st.sample_utime != adcs_fuzz_clamp_time(st.sample_utime)))) {
        return;
    }
    /* One step from a fresh boot on the default table, and the answer as the sim receives it. */
    static adcs_fsw_params_t p;
    adcs_cfg_uys1_fill(&p);
    ADCS_FUZZ_CHECK(adcs_fsw_init(&fsw, &p) == ADCS_OK, "default table refused");
    adcs_fsw_out_t out;
    (void)adcs_fsw_step(&fsw, &in, &out);
    static const int32_t drops[ADCS_APP_DROP_SLOTS] = {0};
    adcs_wheel_cmd_t cmd;
    adcs_fsw_telemetry_t tlm;
    adcs_app_out_to_cmd(&out, st.step, st.utime, st.run_id, &cmd);
    adcs_app_out_to_tlm(&out, st.step, st.utime, st.run_id, drops, &tlm);
    static uint8_t buf[ENC_MAX];
    const int n_cmd = adcs_wheel_cmd_t_encode(buf, 0, ENC_MAX, &cmd);
    ADCS_FUZZ_CHECK(n_cmd > 0, "wheel_cmd_t does not encode");
    adcs_wheel_cmd_t cmd2;
    const adcs_app_drop_t d_cmd = adcs_app_decode_wheel_cmd(buf, (size_t)n_cmd, &cmd2);
    ADCS_FUZZ_CHECK(d_cmd == ADCS_APP_DROP_NONE, "the sim drops the FSW's command (reason %d, n_wheels %d)",
                    (int)d_cmd, (int)cmd.n_wheels);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        ADCS_FUZZ_CHECK(fabs(cmd2.torque_Nm[j]) <= adcs_to_double(fsw.params.wheels.torque_max_Nm[j]),
                        "command %.17g above the torque limit", cmd2.torque_Nm[j]);
    }
    const int n_tlm = adcs_fsw_telemetry_t_encode(buf, 0, ENC_MAX, &tlm);
    ADCS_FUZZ_CHECK(n_tlm > 0, "fsw_telemetry_t does not encode");
    adcs_fsw_telemetry_t tlm2;
    ADCS_FUZZ_CHECK(adcs_app_decode_telemetry(buf, (size_t)n_tlm, &tlm2) == ADCS_APP_DROP_NONE, "the sim drops the telemetry");
    ADCS_FUZZ_CHECK(isfinite(tlm2.nis) && isfinite(tlm2.err_angle_deg), "non-finite telemetry");
}

static void gyro(const uint8_t *data, size_t size)
{
    adcs_gyro_t g;
    if (adcs_app_decode_gyro(data, size, &g) != ADCS_APP_DROP_NONE) { return; }
    ROUNDTRIP(adcs_gyro_t, &g, data, size);
    adcs_fsw_in_t in;
    (void)memset(&in, 0, sizeof in);
    adcs_app_gyro_to_in(&g, &in);
    for (int i = 0; i < 3; ++i) { check_conv(g.w_BN_B[i], in.gyro_w_B.v[i], "gyro w_BN_B"); }
    ADCS_FUZZ_CHECK(in.gyro_status == g.status, "gyro status not copied");
}

static void wheel_cmd(const uint8_t *data, size_t size)
{
    adcs_wheel_cmd_t c;
    if (adcs_app_decode_wheel_cmd(data, size, &c) != ADCS_APP_DROP_NONE) { return; }
    ROUNDTRIP(adcs_wheel_cmd_t, &c, data, size);
    ADCS_FUZZ_CHECK((c.n_wheels >= 1) && (c.n_wheels <= 4), "accepted n_wheels %d", (int)c.n_wheels);
    for (int j = 0; j < 4; ++j) { ADCS_FUZZ_CHECK(isfinite(c.torque_Nm[j]), "accepted non-finite torque"); }
}

static void table(const uint8_t *data, size_t size)
{
    static adcs_fsw_table_t msg;
    static adcs_fsw_table_t back;
    static adcs_table_image_t img;
    if (adcs_app_decode_table(data, size, &msg) != ADCS_APP_DROP_NONE) { return; }
    ROUNDTRIP(adcs_fsw_table_t, &msg, data, size);
    adcs_table_id_t id;
    adcs_table_diag_t diag;
    const adcs_status_t st = adcs_app_table_from_msg(&msg, &img, &id, &diag);
    ADCS_FUZZ_CHECK(id.version == msg.version, "version not copied");
    if (st != ADCS_OK) {
        ADCS_FUZZ_CHECK((diag.rule == ADCS_TABLE_RULE_LAYOUT) || (diag.rule == ADCS_TABLE_RULE_CRC),
                        "refused on reception for rule %d", (int)diag.rule);
        return;
    }
    ADCS_FUZZ_CHECK((msg.layout_version == ADCS_TABLE_LAYOUT_VERSION) && (id.crc == (uint32_t)msg.crc32),
                    "accepted layout %d crc 0x%08x (content 0x%08x)", (int)msg.layout_version,
                    (unsigned)msg.crc32, (unsigned)id.crc);
    /* image -> message gives the message back */
    adcs_app_table_to_msg(&img, msg.version, msg.utime, msg.run_id, &back);
    static uint8_t enc[ENC_MAX];
    const int n = adcs_fsw_table_t_encode(enc, 0, ENC_MAX, &back);
    ADCS_FUZZ_CHECK((n > 0) && ((size_t)n == size) && (memcmp(enc, data, size) == 0),
                    "image -> message differs from the message received");
}

/* The node's run-control decode and its decision (docs/security.md), from no run and from a run. */
static void run_control(const uint8_t *data, size_t size)
{
    adcs_run_control_t m;
    if (adcs_app_decode_run_control(data, size, &m) != ADCS_APP_DROP_NONE) { return; }
    ROUNDTRIP(adcs_run_control_t, &m, data, size);
    adcs_app_run_t run;
    adcs_app_run_reset(&run);
    adcs_app_drop_t drop;
    const adcs_app_ctl_t boot = adcs_app_run_control(&run, &m, &drop);
    const int start_ok = (m.command == ADCS_RUN_CONTROL_T_CMD_START) && (m.icd_version == ADCS_RUN_CONTROL_T_ICD_VERSION) &&
                         (m.step >= 0) && (m.run_id != 0);
    ADCS_FUZZ_CHECK((boot == ADCS_APP_CTL_START) == start_ok, "no run: decision %d for command %d run_id %lld",
                    (int)boot, (int)m.command, (long long)m.run_id);
    ADCS_FUZZ_CHECK((boot != ADCS_APP_CTL_DROP) || (drop != ADCS_APP_DROP_NONE), "dropped without a reason");
    adcs_app_run_begin(&run, 42, 0);
    const adcs_app_ctl_t mid = adcs_app_run_control(&run, &m, &drop);
    ADCS_FUZZ_CHECK(mid != ADCS_APP_CTL_START, "a second CMD_START taken mid-run (run_id %lld)", (long long)m.run_id);
    if ((mid == ADCS_APP_CTL_STOP) || (mid == ADCS_APP_CTL_REPEAT)) {
        ADCS_FUZZ_CHECK(m.run_id == 42, "run 42 acted on a message of run %lld", (long long)m.run_id);
    }
}

static void telemetry(const uint8_t *data, size_t size)
{
    static adcs_fsw_telemetry_t m;
    if (adcs_app_decode_telemetry(data, size, &m) != ADCS_APP_DROP_NONE) { return; }
    ROUNDTRIP(adcs_fsw_telemetry_t, &m, data, size);
}

/* A part of an accepted bundle, encoded on its own, passes that part's own decoder. */
#define PART_ACCEPTED(type, decode, part)                                                                \
    do {                                                                                                 \
        static uint8_t enc_[ENC_MAX];                                                                     \
        static type back_;                                                                                \
        const int n_ = type##_encode(enc_, 0, ENC_MAX, part);                                             \
        ADCS_FUZZ_CHECK(n_ > 0, #type ": part does not encode");                                          \
        ADCS_FUZZ_CHECK(decode(enc_, (size_t)n_, &back_) == ADCS_APP_DROP_NONE,                            \
                        #type ": accepted in a bundle, refused on its own channel");                      \
    } while (0)

static void sensors_bundle(const uint8_t *data, size_t size)
{
    static adcs_fsw_sensors_t m;
    const adcs_app_drop_t d = adcs_app_decode_sensors(data, size, &m);
    ADCS_FUZZ_CHECK((d >= ADCS_APP_DROP_NONE) && (d < ADCS_APP_DROP_SLOTS), "drop code %d", (int)d);
    if (d != ADCS_APP_DROP_NONE) { return; }
    ROUNDTRIP(adcs_fsw_sensors_t, &m, data, size);
    ADCS_FUZZ_CHECK((m.has_gyro == 0) || (m.has_gyro == 1), "accepted has_gyro %d", (int)m.has_gyro);
    ADCS_FUZZ_CHECK((m.tach.step == m.st.step) && (m.tach.run_id == m.st.run_id), "tach of another step or run");
    PART_ACCEPTED(adcs_star_tracker_t, adcs_app_decode_star_tracker, &m.st);
    PART_ACCEPTED(adcs_wheel_tach_t, adcs_app_decode_wheel_tach, &m.tach);
    if (m.has_gyro != 0) {
        ADCS_FUZZ_CHECK((m.gyro.step == m.st.step) && (m.gyro.run_id == m.st.run_id), "gyro of another step or run");
        PART_ACCEPTED(adcs_gyro_t, adcs_app_decode_gyro, &m.gyro);
    }
}

static void answer(const uint8_t *data, size_t size)
{
    static adcs_fsw_answer_t m;
    const adcs_app_drop_t d = adcs_app_decode_answer(data, size, &m);
    ADCS_FUZZ_CHECK((d >= ADCS_APP_DROP_NONE) && (d < ADCS_APP_DROP_SLOTS), "drop code %d", (int)d);
    if (d != ADCS_APP_DROP_NONE) { return; }
    ROUNDTRIP(adcs_fsw_answer_t, &m, data, size);
    ADCS_FUZZ_CHECK((m.tlm.step == m.cmd.step) && (m.tlm.run_id == m.cmd.run_id), "command of another step or run");
    PART_ACCEPTED(adcs_wheel_cmd_t, adcs_app_decode_wheel_cmd, &m.cmd);
    PART_ACCEPTED(adcs_fsw_telemetry_t, adcs_app_decode_telemetry, &m.tlm);
}

static void table_status(const uint8_t *data, size_t size)
{
    adcs_fsw_table_status_t m;
    const int n = adcs_fsw_table_status_t_decode(data, 0, (int)size, &m);
    if ((n < 0) || ((size_t)n != size)) { return; }
    ROUNDTRIP(adcs_fsw_table_status_t, &m, data, size);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if ((size < 1U) || (size > (size_t)ENC_MAX)) { return 0; }
    const uint8_t *p = data + 1;
    const size_t n = size - 1U;
    switch (data[0] % 10U) {
    case 0:
    case 1: sensors_step(p, n); break;
    case 2: gyro(p, n); break;
    case 3: wheel_cmd(p, n); break;
    case 4: table(p, n); break;
    case 5: run_control(p, n); break;
    case 6: telemetry(p, n); break;
    case 7: table_status(p, n); break;
    case 8: sensors_bundle(p, n); break;
    default: answer(p, n); break;
    }
    return 0;
}
