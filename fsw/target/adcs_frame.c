/**
 * @file adcs_frame.c
 * @brief PIL link framing (see adcs_frame.h for the frame layout).
 */
#include "adcs_frame.h"

#include "adcs/adcs_table_image.h"

#include <string.h>

void adcs_frame_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v >> 8);
    p[1] = (uint8_t)(v & 0xFFU);
}

void adcs_frame_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)((v >> 16) & 0xFFU);
    p[2] = (uint8_t)((v >> 8) & 0xFFU);
    p[3] = (uint8_t)(v & 0xFFU);
}

uint16_t adcs_frame_get_u16(const uint8_t *p)
{
    return (uint16_t)(((uint16_t)p[0] << 8) | (uint16_t)p[1]);
}

uint32_t adcs_frame_get_u32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | (uint32_t)p[3];
}

size_t adcs_frame_encode(uint8_t type, uint32_t seq, const uint8_t *payload, size_t n, uint8_t *out, size_t cap)
{
    const size_t total = ADCS_FRAME_HEADER + n + ADCS_FRAME_TRAILER;
    if (n > ADCS_FRAME_MAX_PAYLOAD || cap < total || (n > 0U && payload == NULL)) { return 0U; }
    out[0] = (uint8_t)ADCS_FRAME_SYNC0;
    out[1] = (uint8_t)ADCS_FRAME_SYNC1;
    out[2] = type;
    out[3] = (uint8_t)ADCS_FRAME_VERSION;
    adcs_frame_put_u32(&out[4], seq);
    adcs_frame_put_u16(&out[8], (uint16_t)n);
    if (n > 0U) { (void)memmove(&out[ADCS_FRAME_HEADER], payload, n); }
    adcs_frame_put_u32(&out[ADCS_FRAME_HEADER + n], adcs_crc32(0U, out, ADCS_FRAME_HEADER + n));
    return total;
}

adcs_frame_status_t adcs_frame_decode(const uint8_t *buf, size_t len, adcs_frame_t *f, size_t *used)
{
    *used = 0U;
    if (len < 2U) { return ADCS_FRAME_E_TRUNCATED; }
    if (buf[0] != ADCS_FRAME_SYNC0 || buf[1] != ADCS_FRAME_SYNC1) {
        *used = 1U;
        return ADCS_FRAME_E_SYNC;
    }
    if (len < ADCS_FRAME_HEADER) { return ADCS_FRAME_E_TRUNCATED; }
    if (buf[3] != ADCS_FRAME_VERSION) {
        *used = 1U;
        return ADCS_FRAME_E_SYNC;
    }
    const size_t n = (size_t)adcs_frame_get_u16(&buf[8]);
    if (n > ADCS_FRAME_MAX_PAYLOAD) {
        *used = 1U; /* the length cannot be trusted: resynchronise on the next sync pattern */
        return ADCS_FRAME_E_OVERSIZE;
    }
    const size_t total = ADCS_FRAME_HEADER + n + ADCS_FRAME_TRAILER;
    if (len < total) { return ADCS_FRAME_E_TRUNCATED; }
    if (adcs_crc32(0U, buf, ADCS_FRAME_HEADER + n) != adcs_frame_get_u32(&buf[ADCS_FRAME_HEADER + n])) {
        *used = 1U;
        return ADCS_FRAME_E_CRC;
    }
    f->type = buf[2];
    f->seq = adcs_frame_get_u32(&buf[4]);
    f->len = (uint16_t)n;
    f->payload = &buf[ADCS_FRAME_HEADER];
    *used = total;
    return ADCS_FRAME_OK;
}

void adcs_frame_rx_init(adcs_frame_rx_t *rx)
{
    (void)memset(rx, 0, sizeof *rx);
}

static void adcs_frame_rx_drop(adcs_frame_rx_t *rx, size_t n)
{
    const size_t k = (n < rx->fill) ? n : rx->fill;
    if (k < rx->fill) { (void)memmove(rx->buf, &rx->buf[k], rx->fill - k); }
    rx->fill -= k;
}

uint8_t *adcs_frame_rx_tail(adcs_frame_rx_t *rx, size_t *space)
{
    *space = sizeof rx->buf - rx->fill;
    return &rx->buf[rx->fill];
}

void adcs_frame_rx_commit(adcs_frame_rx_t *rx, size_t n)
{
    const size_t space = sizeof rx->buf - rx->fill;
    rx->fill += (n < space) ? n : space;
}

adcs_frame_status_t adcs_frame_rx_poll(adcs_frame_rx_t *rx, adcs_frame_t *f)
{
    adcs_frame_rx_drop(rx, rx->consumed);
    rx->consumed = 0U;
    /* Bounded: every pass drops at least one byte or returns; the buffer holds at most ADCS_FRAME_MAX. */
    for (size_t guard = 0U; guard <= ADCS_FRAME_MAX; ++guard) {
        size_t used = 0U;
        const adcs_frame_status_t s = adcs_frame_decode(rx->buf, rx->fill, f, &used);
        if (s == ADCS_FRAME_OK) {
            rx->consumed = used;
            rx->frames_ok++;
            return ADCS_FRAME_OK;
        }
        if (s == ADCS_FRAME_E_TRUNCATED) {
            /* A full buffer cannot be a truncated frame (ADCS_FRAME_MAX holds the largest one). */
            return ADCS_FRAME_NEED_MORE;
        }
        adcs_frame_rx_drop(rx, used);
        if (s == ADCS_FRAME_E_CRC) {
            rx->bad_crc++;
            return s;
        }
        if (s == ADCS_FRAME_E_OVERSIZE) {
            rx->oversize++;
            return s;
        }
        rx->sync_skipped++; /* ADCS_FRAME_E_SYNC: skip one byte and look again */
    }
    return ADCS_FRAME_NEED_MORE;
}

adcs_frame_status_t adcs_frame_rx_eof(const adcs_frame_rx_t *rx)
{
    return (rx->fill > rx->consumed) ? ADCS_FRAME_E_TRUNCATED : ADCS_FRAME_OK;
}
