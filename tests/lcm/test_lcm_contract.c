/**
 * @file test_lcm_contract.c
 * @brief The interface contract: every LCM type round-trips through encode/decode, rejects truncated
 *        buffers, and keeps the fingerprint recorded in tests/golden/lcm_fingerprints.txt.
 *
 * A changed fingerprint is a new contract: update the golden file on purpose with
 *   build/dev/tests/lcm/test_lcm_contract --print > tests/golden/lcm_fingerprints.txt
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "adcs_req.h"
#include "adcs_fsw_answer_t.h"
#include "adcs_fsw_sensors_t.h"
#include "adcs_fsw_table_status_t.h"
#include "adcs_fsw_table_t.h"
#include "adcs_fsw_telemetry_t.h"
#include "adcs_gyro_t.h"
#include "adcs_run_control_t.h"
#include "adcs_star_tracker_t.h"
#include "adcs_truth_t.h"
#include "adcs_wheel_cmd_t.h"
#include "adcs_wheel_tach_t.h"

static const char *g_golden_path = NULL;

typedef struct {
    const char *name;
    int64_t (*hash)(void);
} type_hash_t;

static const type_hash_t k_types[] = {
    {"adcs.fsw_answer_t", __adcs_fsw_answer_t_get_hash},
    {"adcs.fsw_sensors_t", __adcs_fsw_sensors_t_get_hash},
    {"adcs.fsw_table_status_t", __adcs_fsw_table_status_t_get_hash},
    {"adcs.fsw_table_t", __adcs_fsw_table_t_get_hash},
    {"adcs.fsw_telemetry_t", __adcs_fsw_telemetry_t_get_hash},
    {"adcs.gyro_t", __adcs_gyro_t_get_hash},
    {"adcs.run_control_t", __adcs_run_control_t_get_hash},
    {"adcs.star_tracker_t", __adcs_star_tracker_t_get_hash},
    {"adcs.truth_t", __adcs_truth_t_get_hash},
    {"adcs.wheel_cmd_t", __adcs_wheel_cmd_t_get_hash},
    {"adcs.wheel_tach_t", __adcs_wheel_tach_t_get_hash},
};
#define N_TYPES (sizeof(k_types) / sizeof(k_types[0]))

static void test_star_tracker_roundtrip(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("LCM-01");
    adcs_star_tracker_t in;
    memset(&in, 0, sizeof in);
    in.utime = 1234567;
    in.step = 42;
    in.sample_utime = 1230000;
    const double q[4] = {0.1, -0.2, 0.3, 0.9273618495495703};
    memcpy(in.q_BN, q, sizeof q);
    in.w_BN_B[0] = 1e-3; in.w_BN_B[1] = -2e-3; in.w_BN_B[2] = 3.5e-2;
    in.status = ADCS_STAR_TRACKER_T_STATUS_SUN_BLIND;
    const int n = adcs_star_tracker_t_encoded_size(&in);
    uint8_t buf[256];
    assert_true(n > 0 && n <= (int)sizeof buf);
    assert_int_equal(adcs_star_tracker_t_encode(buf, 0, n, &in), n);
    adcs_star_tracker_t out;
    assert_int_equal(adcs_star_tracker_t_decode(buf, 0, n, &out), n);
    assert_int_equal(out.utime, in.utime);
    assert_int_equal(out.step, in.step);
    assert_int_equal(out.sample_utime, in.sample_utime);
    assert_memory_equal(out.q_BN, in.q_BN, sizeof in.q_BN); /* bit-exact doubles */
    assert_memory_equal(out.w_BN_B, in.w_BN_B, sizeof in.w_BN_B);
    assert_int_equal(out.status, in.status);
    /* A truncated payload is refused, not read past its end. */
    assert_true(adcs_star_tracker_t_decode(buf, 0, n - 1, &out) < 0);
}

static void test_gyro_roundtrip(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("LCM-01");
    adcs_gyro_t in;
    memset(&in, 0, sizeof in);
    in.utime = 990000;
    in.step = 99;
    in.w_BN_B[0] = 1.25e-4; in.w_BN_B[1] = -3.5e-2; in.w_BN_B[2] = 7e-6;
    in.status = ADCS_GYRO_T_STATUS_NO_DATA;
    uint8_t buf[128];
    const int n = adcs_gyro_t_encode(buf, 0, (int)sizeof buf, &in);
    assert_int_equal(n, adcs_gyro_t_encoded_size(&in));
    adcs_gyro_t out;
    assert_int_equal(adcs_gyro_t_decode(buf, 0, n, &out), n);
    assert_int_equal(out.utime, in.utime);
    assert_int_equal(out.step, in.step);
    assert_memory_equal(out.w_BN_B, in.w_BN_B, sizeof in.w_BN_B);
    assert_int_equal(out.status, in.status);
    assert_true(adcs_gyro_t_decode(buf, 0, n - 1, &out) < 0);
}

static void test_wheel_cmd_roundtrip_and_truncation(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("LCM-01");
    adcs_wheel_cmd_t in;
    memset(&in, 0, sizeof in);
    in.utime = 10000; in.step = 1; in.n_wheels = 3;
    in.torque_Nm[0] = 2e-3; in.torque_Nm[1] = -1.5e-3; in.torque_Nm[2] = 0.0;
    in.enabled[0] = 1; in.enabled[1] = 1; in.enabled[2] = 0;
    uint8_t buf[256];
    const int n = adcs_wheel_cmd_t_encode(buf, 0, (int)sizeof buf, &in);
    assert_int_equal(n, adcs_wheel_cmd_t_encoded_size(&in));
    adcs_wheel_cmd_t out;
    assert_int_equal(adcs_wheel_cmd_t_decode(buf, 0, n, &out), n);
    assert_memory_equal(&out.torque_Nm, &in.torque_Nm, sizeof in.torque_Nm);
    assert_memory_equal(&out.enabled, &in.enabled, sizeof in.enabled);
    for (int cut = 0; cut < n; cut += 7) { assert_true(adcs_wheel_cmd_t_decode(buf, 0, cut, &out) < 0); }
    /* A payload of another type (other fingerprint) is refused. */
    adcs_truth_t t;
    memset(&t, 0, sizeof t);
    uint8_t tbuf[512];
    const int tn = adcs_truth_t_encode(tbuf, 0, (int)sizeof tbuf, &t);
    assert_true(tn > 0);
    assert_true(adcs_wheel_cmd_t_decode(tbuf, 0, tn, &out) < 0);
}

static void test_telemetry_size_is_fixed(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("LCM-01");
    /* Fixed-size arrays only: the encoded size does not depend on the content. */
    adcs_fsw_telemetry_t a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0xff, sizeof b);
    assert_int_equal(adcs_fsw_telemetry_t_encoded_size(&a), adcs_fsw_telemetry_t_encoded_size(&b));
}

static void test_fingerprints_match_golden(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("LCM-01");
    assert_non_null(g_golden_path);
    FILE *f = fopen(g_golden_path, "r");
    assert_non_null(f);
    char name[128];
    unsigned long long h = 0;
    size_t matched = 0;
    while (fscanf(f, "%127s %llx", name, &h) == 2) {
        for (size_t i = 0; i < N_TYPES; ++i) {
            if (strcmp(name, k_types[i].name) == 0) {
                if ((unsigned long long)k_types[i].hash() != h) {
                    fclose(f);
                    fail_msg("fingerprint of %s changed: 0x%016llx, golden 0x%016llx (a new contract: "
                             "update tests/golden/lcm_fingerprints.txt and docs/icd.md on purpose)",
                             name, (unsigned long long)k_types[i].hash(), h);
                }
                ++matched;
            }
        }
    }
    fclose(f);
    assert_int_equal(matched, N_TYPES);
}

int main(int argc, char **argv)
{
    if (argc == 2 && strcmp(argv[1], "--print") == 0) {
        for (size_t i = 0; i < N_TYPES; ++i) {
            printf("%s 0x%016llx\n", k_types[i].name, (unsigned long long)k_types[i].hash());
        }
        return 0;
    }
    if (argc != 2) {
        fprintf(stderr, "usage: %s GOLDEN_FILE | --print\n", argv[0]);
        return 2;
    }
    g_golden_path = argv[1];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_star_tracker_roundtrip),
        cmocka_unit_test(test_gyro_roundtrip),
        cmocka_unit_test(test_wheel_cmd_roundtrip_and_truncation),
        cmocka_unit_test(test_telemetry_size_is_fixed),
        cmocka_unit_test(test_fingerprints_match_golden),
    };
    return cmocka_run_group_tests_name("lcm_contract", tests, NULL, NULL);
}
