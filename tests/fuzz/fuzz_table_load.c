/**
 * @file fuzz_table_load.c
 * @brief libFuzzer target table_load_<variant>: decode, validation and activation of a parameter table
 *        (adcs_app_table_from_msg, adcs_params_from_image, adcs_fsw_table_load through adcs_app_table_activate)
 *        on arbitrary images, into a running FSW or at boot (docs/fuzzing.md).
 *
 * Input: byte 0: bits 0-1 the form of the candidate (0 and 3: edits of the UYS-1 default image, 1: raw image
 * bytes laid over the default image, 2: an LCM fsw_table_t payload handled as the FSW node does), bit 2 boot
 * (a state that is not initialised) instead of a load in flight; byte 1: the candidate's version. Edits are
 * (field, element, selector[, value]) triples: special doubles (NaN, +-Inf, bounds and their neighbours,
 * scaled values, raw bits) and integers (bounds +-1, raw).
 * Invariants:
 *   refused: status E_PARAM with a rule; the active table's bytes, its identification and its memory CRC are
 *     exactly those before the load, the scrub's reference CRC still matches the bytes, tbl.load_count is
 *     unchanged and tbl.reject_count + 1; the next step reports FAULT_TABLE_REJECTED (once) and not
 *     FAULT_TABLE_CORRUPT; an image outside its ranges is refused for the field adcs_table_image_check names. At boot nothing is
 *     initialised and the step refuses to run.
 *   accepted: the image passes adcs_table_image_check and the active table adcs_params_check; the table is
 *     identified by the candidate's id, load_count + 1, the memory CRC is that of the active bytes, and the
 *     following steps give finite commands within the new table's torque limits.
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "adcs_fuzz.h"
#include "adcs_app_table.h"
#include "adcs_cfg_uys1.h"
#include "adcs/adcs_fsw_table.h"
#include "adcs/adcs_params.h"

#define ENC_MAX 4096

static double fuzz_double(adcs_fuzz_rd_t *r, const adcs_table_field_info_t *f, double cur)
{
    const uint8_t s = adcs_fuzz_u8(r);
    switch (s % 14U) {
    case 0: return (double)NAN;
    case 1: return (double)INFINITY;
    case 2: return -(double)INFINITY;
    case 3: return f->lo;
    case 4: return f->hi;
    case 5: return nextafter(f->lo, -(double)INFINITY);
    case 6: return nextafter(f->hi, (double)INFINITY);
    case 7: return 0.0;
    case 8: return -cur;
    case 9: return cur * (1.0 + ((double)(int8_t)adcs_fuzz_u8(r) / 64.0));
    case 10: return 4.9406564584124654e-324;
    case 11: return (double)FLT_MAX * 2.0;
    case 12: return ldexp(1.0, (int)(int8_t)adcs_fuzz_u8(r));
    default: return adcs_fuzz_f64_bits(r);
    }
}

static int64_t fuzz_int(adcs_fuzz_rd_t *r, const adcs_table_field_info_t *f, int64_t cur)
{
    const uint8_t s = adcs_fuzz_u8(r);
    switch (s % 8U) {
    case 0: return (int64_t)f->lo;
    case 1: return (int64_t)f->hi;
    case 2: return (int64_t)f->lo - 1;
    case 3: return (int64_t)f->hi + 1;
    case 4: {
        const int64_t d = (int64_t)(int8_t)adcs_fuzz_u8(r);
        return ((d > 0) && (cur > (INT64_MAX - d))) ? INT64_MAX : (((d < 0) && (cur < (INT64_MIN - d))) ? INT64_MIN : (cur + d));
    }
    case 5: return INT64_MIN;
    case 6: return INT64_MAX;
    default: return adcs_fuzz_i64(r);
    }
}

/* Apply (field, element, selector) edits to the image. */
static void edit_image(adcs_table_image_t *img, adcs_fuzz_rd_t *r)
{
    for (int k = 0; (k < 32) && (adcs_fuzz_more(r) != 0); ++k) {
        const adcs_table_field_info_t *f = &adcs_table_field_info[adcs_fuzz_u8(r) % (uint8_t)ADCS_TABLE_N_FIELDS];
        const uint32_t e = (uint32_t)adcs_fuzz_u8(r) % (uint32_t)f->count;
        uint8_t *p = (uint8_t *)img + f->offset;
        if ((f->kind == ADCS_TK_REAL) || (f->kind == ADCS_TK_COV) || (f->kind == ADCS_TK_HGAIN)) {
            double v;
            (void)memcpy(&v, p + (e * sizeof v), sizeof v);
            v = fuzz_double(r, f, v);
            (void)memcpy(p + (e * sizeof v), &v, sizeof v);
        } else if (f->kind == ADCS_TK_TIME) {
            int64_t v;
            (void)memcpy(&v, p + (e * sizeof v), sizeof v);
            v = fuzz_int(r, f, v);
            (void)memcpy(p + (e * sizeof v), &v, sizeof v);
        } else {
            int32_t v;
            (void)memcpy(&v, p + (e * sizeof v), sizeof v);
            const int64_t w = fuzz_int(r, f, (int64_t)v);
            v = (int32_t)(uint32_t)(uint64_t)w; /* keep the low 32 bits */
            (void)memcpy(p + (e * sizeof v), &v, sizeof v);
        }
    }
}

static adcs_fsw_in_t good_in(int64_t t_us)
{
    adcs_fsw_in_t in;
    (void)memset(&in, 0, sizeof in);
    in.utime_us = t_us;
    in.st_sample_utime_us = t_us;
    in.st_q_BN.q[3] = adcs_r(1.0);
    in.st_status = ADCS_ST_STATUS_VALID;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { in.tach_status[j] = ADCS_TACH_STATUS_OK; }
    in.gyro_status = ADCS_GYRO_STATUS_VALID;
    return in;
}

static void check_out(const adcs_fsw_state_t *s, const adcs_fsw_out_t *out)
{
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        const adcs_torque_t u = out->torque_wheel_Nm[j];
        ADCS_FUZZ_CHECK(adcs_isfinite(u) != 0, "non-finite wheel torque %d", j);
        ADCS_FUZZ_CHECK(adcs_abs(u) <= s->params.wheels.torque_max_Nm[j], "|torque_wheel_Nm[%d]| = %.17g above %.17g",
                        j, adcs_to_double(adcs_abs(u)), adcs_to_double(s->params.wheels.torque_max_Nm[j]));
    }
    for (int i = 0; i < 3; ++i) {
        ADCS_FUZZ_CHECK(adcs_isfinite(out->torque_body_Nm.v[i]) != 0, "non-finite body torque %d", i);
    }
}

static uint32_t params_crc(const adcs_fsw_state_t *s)
{
    return adcs_crc32(0U, (const uint8_t *)&s->params, sizeof s->params);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static adcs_fsw_state_t fsw;
    static adcs_fsw_params_t inactive;
    static adcs_fsw_params_t before;
    static adcs_fsw_params_t boot;
    static adcs_table_image_t img;
    static adcs_fsw_table_t msg;
    if (size > (size_t)ENC_MAX) { return 0; }
    adcs_fuzz_rd_t r = adcs_fuzz_rd(data, size);
    const uint8_t mode = adcs_fuzz_u8(&r);
    const int at_boot = ((mode & 4U) != 0U) ? 1 : 0;
    adcs_table_id_t id = {(int32_t)(int8_t)adcs_fuzz_u8(&r), 0U};

    /* The FSW: booted on the default table and run a few steps, or not initialised at all. */
    int64_t t = 0;
    (void)memset(&fsw, 0, sizeof fsw);
    if (at_boot == 0) {
        adcs_cfg_uys1_fill(&boot);
        ADCS_FUZZ_CHECK(adcs_fsw_init(&fsw, &boot) == ADCS_OK, "default table refused");
        for (int k = 0; k < 3; ++k, t += 10000) {
            adcs_fsw_out_t out;
            const adcs_fsw_in_t in = good_in(t);
            (void)adcs_fsw_step(&fsw, &in, &out);
        }
    }
    before = fsw.params;
    const adcs_fsw_table_state_t tbl0 = fsw.tbl;
    const int32_t mode0 = fsw.mode;

    /* The candidate. */
    adcs_status_t st;
    adcs_table_diag_t diag = {-1, -1, ADCS_TABLE_RULE_NONE, 0.0};
    int reached_core = 1; /* 0: dropped before any table service (LCM decode failed, or already the active table) */
    adcs_cfg_uys1_image(&img);
    if ((mode & 3U) == 2U) {
        const size_t n = size - r.at;
        if (adcs_app_decode_table(data + r.at, n, &msg) != ADCS_APP_DROP_NONE) {
            reached_core = 0;
            st = ADCS_E_PARAM;
        } else if (adcs_app_table_from_msg(&msg, &img, &id, &diag) != ADCS_OK) {
            ADCS_FUZZ_CHECK((diag.rule == ADCS_TABLE_RULE_LAYOUT) || (diag.rule == ADCS_TABLE_RULE_CRC),
                            "reception rule %d", (int)diag.rule);
            st = adcs_fsw_table_refuse(&fsw, &diag);
        } else if ((fsw.initialized != 0) && (id.version == fsw.tbl.id.version) && (id.crc == fsw.tbl.id.crc)) {
            reached_core = 0; /* the node answers without reloading */
            st = ADCS_E_PARAM;
        } else {
            st = adcs_app_table_activate(&fsw, &inactive, &img, &id, &diag);
        }
    } else {
        if ((mode & 3U) == 1U) {
            const size_t n = ((size - r.at) < sizeof img) ? (size - r.at) : sizeof img;
            (void)memcpy(&img, data + r.at, n);
        } else {
            edit_image(&img, &r);
        }
        id.crc = adcs_table_image_crc(&img);
        st = adcs_app_table_activate(&fsw, &inactive, &img, &id, &diag);
    }

    if (reached_core == 0) {
        ADCS_FUZZ_CHECK((memcmp(&before, &fsw.params, sizeof before) == 0) &&
                        (memcmp(&tbl0, &fsw.tbl, sizeof tbl0) == 0), "a dropped table changed the FSW");
        return 0;
    }
    if (st != ADCS_OK) {
        ADCS_FUZZ_CHECK(st == ADCS_E_PARAM, "load status %d", (int)st);
        ADCS_FUZZ_CHECK((diag.rule > ADCS_TABLE_RULE_NONE) && (diag.rule < ADCS_TABLE_N_RULES), "refusal rule %d",
                        (int)diag.rule);
        adcs_table_diag_t d2;
        if ((reached_core != 0) && (diag.rule != ADCS_TABLE_RULE_LAYOUT) && (diag.rule != ADCS_TABLE_RULE_CRC) &&
            (adcs_table_image_check(&img, &d2) != ADCS_OK)) {
            /* the image's own range check runs first: the refusal names its field */
            ADCS_FUZZ_CHECK((d2.field == diag.field) && (d2.element == diag.element) && (d2.rule == diag.rule),
                            "refusal of field %d[%d] rule %d, the image check says %d[%d] rule %d", (int)diag.field,
                            (int)diag.element, (int)diag.rule, (int)d2.field, (int)d2.element, (int)d2.rule);
        }
        ADCS_FUZZ_CHECK(memcmp(&before, &fsw.params, sizeof before) == 0, "refused table (rule %d field %d) changed the "
                        "active table", (int)diag.rule, (int)diag.field);
        ADCS_FUZZ_CHECK((fsw.tbl.id.version == tbl0.id.version) && (fsw.tbl.id.crc == tbl0.id.crc) &&
                        (fsw.tbl.mem_crc == tbl0.mem_crc) && (fsw.tbl.load_count == tbl0.load_count) &&
                        (fsw.tbl.corrupt == tbl0.corrupt), "refused table changed the table identification / CRC");
        ADCS_FUZZ_CHECK(fsw.mode == mode0, "refused table changed the mode");
        if (at_boot != 0) {
            ADCS_FUZZ_CHECK((fsw.initialized == 0) && (fsw.tbl.reject_count == 0), "refused boot table recorded");
            adcs_fsw_out_t out;
            const adcs_fsw_in_t in = good_in(t);
            ADCS_FUZZ_CHECK(adcs_fsw_step(&fsw, &in, &out) == ADCS_E_STATE, "step ran without a table");
            check_out(&fsw, &out);
            return 0;
        }
        ADCS_FUZZ_CHECK(fsw.tbl.reject_count == (tbl0.reject_count + 1), "reject_count %d -> %d",
                        (int)tbl0.reject_count, (int)fsw.tbl.reject_count);
        ADCS_FUZZ_CHECK(params_crc(&fsw) == fsw.tbl.mem_crc, "active bytes no longer match their CRC");
        for (int k = 0; k < 2; ++k, t += 10000) {
            adcs_fsw_out_t out;
            const adcs_fsw_in_t in = good_in(t);
            (void)adcs_fsw_step(&fsw, &in, &out);
            const int32_t want = (k == 0) ? (int32_t)ADCS_FAULT_TABLE_REJECTED : 0;
            ADCS_FUZZ_CHECK((out.fault_flags & ((int32_t)ADCS_FAULT_TABLE_REJECTED | (int32_t)ADCS_FAULT_TABLE_CORRUPT)) ==
                            want, "step %d after the refusal: flags 0x%x", k, (unsigned)out.fault_flags);
            check_out(&fsw, &out);
        }
        return 0;
    }

    /* accepted */
    adcs_table_diag_t d2;
    ADCS_FUZZ_CHECK(adcs_table_image_check(&img, &d2) == ADCS_OK, "accepted image fails its range check: field %d "
                    "rule %d", (int)d2.field, (int)d2.rule);
    ADCS_FUZZ_CHECK(adcs_params_check(&fsw.params, &d2) == ADCS_OK, "active table fails validation: field %d rule %d",
                    (int)d2.field, (int)d2.rule);
    ADCS_FUZZ_CHECK((fsw.initialized == 1) && (fsw.tbl.id.version == id.version) && (fsw.tbl.id.crc == id.crc),
                    "accepted table not identified");
    ADCS_FUZZ_CHECK(fsw.tbl.load_count == (tbl0.load_count + 1), "load_count %d -> %d", (int)tbl0.load_count,
                    (int)fsw.tbl.load_count);
    ADCS_FUZZ_CHECK((params_crc(&fsw) == fsw.tbl.mem_crc) && (fsw.tbl.corrupt == 0), "memory CRC not restarted");
    for (int k = 0; k < 4; ++k, t += 10000) {
        adcs_fsw_out_t out;
        const adcs_fsw_in_t in = good_in(t);
        (void)adcs_fsw_step(&fsw, &in, &out);
        check_out(&fsw, &out);
        ADCS_FUZZ_CHECK((out.fault_flags & (int32_t)ADCS_FAULT_TABLE_CORRUPT) == 0, "accepted table reads corrupt");
    }
    return 0;
}
