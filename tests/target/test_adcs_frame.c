/**
 * @file test_adcs_frame.c
 * @brief PIL framing (fsw/target/adcs_frame.h): round trip, CRC-32 check value, bad CRC, truncated and
 *        oversized frames, resynchronisation of the stream receiver after garbage and errors.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <string.h>
#include <cmocka.h>

#include "adcs_req.h"
#include "adcs_frame.h"
#include "adcs/adcs_table_image.h"

static const uint8_t payload[5] = {1, 2, 3, 0xAD, 0xC5}; /* contains the sync pattern on purpose */

/* The standard CRC-32 check value: crc32("123456789") = 0xCBF43926 (zlib, IEEE 802.3). */
static void test_crc32_check_value(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("PIL-01");
    const uint8_t s[9] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    assert_int_equal(adcs_crc32(0U, s, 9U), 0xCBF43926U);
    /* Continuation: crc of a whole = crc of the second part continued from the first. */
    assert_int_equal(adcs_crc32(adcs_crc32(0U, s, 4U), &s[4], 5U), 0xCBF43926U);
}

static void test_round_trip_and_layout(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("PIL-01");
    uint8_t buf[64];
    const size_t n = adcs_frame_encode(ADCS_FRAME_T_STEP, 0x01020304U, payload, sizeof payload, buf, sizeof buf);
    assert_int_equal(n, ADCS_FRAME_HEADER + sizeof payload + ADCS_FRAME_TRAILER);
    const uint8_t head[10] = {0xAD, 0xC5, ADCS_FRAME_T_STEP, ADCS_FRAME_VERSION, 1, 2, 3, 4, 0, 5};
    assert_memory_equal(buf, head, sizeof head);
    adcs_frame_t f;
    size_t used = 0U;
    assert_int_equal(adcs_frame_decode(buf, n, &f, &used), ADCS_FRAME_OK);
    assert_int_equal(used, n);
    assert_int_equal(f.type, ADCS_FRAME_T_STEP);
    assert_int_equal(f.seq, 0x01020304U);
    assert_int_equal(f.len, sizeof payload);
    assert_memory_equal(f.payload, payload, sizeof payload);
    /* Empty payload. */
    assert_int_equal(adcs_frame_encode(ADCS_FRAME_T_STATS, 7U, NULL, 0U, buf, sizeof buf), 14U);
    assert_int_equal(adcs_frame_decode(buf, 14U, &f, &used), ADCS_FRAME_OK);
    assert_int_equal(f.len, 0U);
}

/* Every single-bit error anywhere in the frame is caught (CRC, sync or version check). */
static void test_bad_crc_every_bit(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("PIL-01");
    uint8_t good[64], bad[64];
    const size_t n = adcs_frame_encode(ADCS_FRAME_T_STEP, 9U, payload, sizeof payload, good, sizeof good);
    for (size_t bit = 0U; bit < 8U * n; ++bit) {
        memcpy(bad, good, n);
        bad[bit / 8U] ^= (uint8_t)(1U << (bit % 8U));
        adcs_frame_t f;
        size_t used = 0U;
        const adcs_frame_status_t s = adcs_frame_decode(bad, n, &f, &used);
        assert_int_not_equal(s, ADCS_FRAME_OK);
        if (bit >= 32U && bit < 64U) { assert_int_equal(s, ADCS_FRAME_E_CRC); } /* a seq bit: only the CRC sees it */
    }
}

static void test_truncated(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("PIL-01");
    uint8_t buf[64];
    const size_t n = adcs_frame_encode(ADCS_FRAME_T_STEP, 1U, payload, sizeof payload, buf, sizeof buf);
    for (size_t len = 0U; len < n; ++len) {
        adcs_frame_t f;
        size_t used = 99U;
        assert_int_equal(adcs_frame_decode(buf, len, &f, &used), ADCS_FRAME_E_TRUNCATED);
        assert_int_equal(used, 0U);
    }
    /* Stream: a partial frame waits for more; at the end of the stream it is reported as truncated. */
    static adcs_frame_rx_t rx;
    adcs_frame_rx_init(&rx);
    size_t space = 0U;
    memcpy(adcs_frame_rx_tail(&rx, &space), buf, n - 1U);
    adcs_frame_rx_commit(&rx, n - 1U);
    adcs_frame_t f;
    assert_int_equal(adcs_frame_rx_poll(&rx, &f), ADCS_FRAME_NEED_MORE);
    assert_int_equal(adcs_frame_rx_eof(&rx), ADCS_FRAME_E_TRUNCATED);
    memcpy(adcs_frame_rx_tail(&rx, &space), &buf[n - 1U], 1U);
    adcs_frame_rx_commit(&rx, 1U);
    assert_int_equal(adcs_frame_rx_poll(&rx, &f), ADCS_FRAME_OK);
    assert_int_equal(adcs_frame_rx_poll(&rx, &f), ADCS_FRAME_NEED_MORE);
    assert_int_equal(adcs_frame_rx_eof(&rx), ADCS_FRAME_OK);
}

static void test_oversized(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("PIL-01");
    static uint8_t big[ADCS_FRAME_MAX + 8U];
    static uint8_t data[ADCS_FRAME_MAX_PAYLOAD + 1U];
    /* The encoder refuses a payload above the maximum and a too small output buffer. */
    assert_int_equal(adcs_frame_encode(ADCS_FRAME_T_STEP, 1U, data, sizeof data, big, sizeof big), 0U);
    assert_int_equal(adcs_frame_encode(ADCS_FRAME_T_STEP, 1U, data, 10U, big, 23U), 0U);
    /* The largest frame is accepted. */
    const size_t n = adcs_frame_encode(ADCS_FRAME_T_STEP, 1U, data, ADCS_FRAME_MAX_PAYLOAD, big, sizeof big);
    assert_int_equal(n, ADCS_FRAME_MAX);
    adcs_frame_t f;
    size_t used = 0U;
    assert_int_equal(adcs_frame_decode(big, n, &f, &used), ADCS_FRAME_OK);
    /* A length field one above the maximum is rejected from the header alone (no wait for the bytes). */
    adcs_frame_put_u16(&big[8], (uint16_t)(ADCS_FRAME_MAX_PAYLOAD + 1U));
    assert_int_equal(adcs_frame_decode(big, ADCS_FRAME_HEADER, &f, &used), ADCS_FRAME_E_OVERSIZE);
    assert_int_equal(used, 1U);
    adcs_frame_put_u16(&big[8], 0xFFFFU);
    assert_int_equal(adcs_frame_decode(big, ADCS_FRAME_HEADER, &f, &used), ADCS_FRAME_E_OVERSIZE);
}

/* Garbage, a bad-CRC frame and an oversized header in the stream: each error is reported once and
 * counted, and the good frames around them are still delivered. */
static void test_stream_resync(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("PIL-01");
    static adcs_frame_rx_t rx;
    static uint8_t stream[256];
    size_t at = 0U;
    const uint8_t garbage[3] = {0x00, 0xAD, 0x17};
    memcpy(stream, garbage, sizeof garbage);
    at += sizeof garbage;
    at += adcs_frame_encode(ADCS_FRAME_T_STEP, 1U, payload, sizeof payload, &stream[at], sizeof stream - at);
    const size_t bad_at = at;
    at += adcs_frame_encode(ADCS_FRAME_T_STEP, 2U, payload, sizeof payload, &stream[at], sizeof stream - at);
    stream[bad_at + 12U] ^= 0x40U; /* payload byte of frame 2 */
    const uint8_t over[10] = {0xAD, 0xC5, ADCS_FRAME_T_STEP, ADCS_FRAME_VERSION, 0, 0, 0, 3, 0xFF, 0xFF};
    memcpy(&stream[at], over, sizeof over);
    at += sizeof over;
    at += adcs_frame_encode(ADCS_FRAME_T_STATS, 4U, NULL, 0U, &stream[at], sizeof stream - at);

    adcs_frame_rx_init(&rx);
    uint32_t seen[8];
    int events[8];
    size_t n_seen = 0U;
    /* Feed 7 bytes at a time, as a slow channel would. */
    size_t fed = 0U;
    for (int guard = 0; guard < 1000 && n_seen < 8U; ++guard) {
        adcs_frame_t f;
        const adcs_frame_status_t s = adcs_frame_rx_poll(&rx, &f);
        if (s == ADCS_FRAME_NEED_MORE) {
            if (fed == at) { break; }
            size_t space = 0U;
            uint8_t *tail = adcs_frame_rx_tail(&rx, &space);
            const size_t k = (at - fed < 7U) ? (at - fed) : 7U;
            memcpy(tail, &stream[fed], k);
            adcs_frame_rx_commit(&rx, k);
            fed += k;
            continue;
        }
        events[n_seen] = (int)s;
        seen[n_seen++] = (s == ADCS_FRAME_OK) ? f.seq : 0U;
    }
    assert_int_equal(n_seen, 4U);
    assert_int_equal(events[0], ADCS_FRAME_OK);
    assert_int_equal(seen[0], 1U);
    assert_int_equal(events[1], ADCS_FRAME_E_CRC);
    assert_int_equal(events[2], ADCS_FRAME_E_OVERSIZE);
    assert_int_equal(events[3], ADCS_FRAME_OK);
    assert_int_equal(seen[3], 4U);
    assert_int_equal(rx.frames_ok, 2U);
    assert_int_equal(rx.bad_crc, 1U);
    assert_int_equal(rx.oversize, 1U);
    assert_true(rx.sync_skipped >= 3U);
    assert_int_equal(adcs_frame_rx_eof(&rx), ADCS_FRAME_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc32_check_value), cmocka_unit_test(test_round_trip_and_layout),
        cmocka_unit_test(test_bad_crc_every_bit), cmocka_unit_test(test_truncated),
        cmocka_unit_test(test_oversized),         cmocka_unit_test(test_stream_resync),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
