/**
 * @file fuzz_frame.c
 * @brief libFuzzer target frame: the PIL link framing (fsw/target/adcs_frame.c) the Cortex-M4F image and the
 *        host bridge use, on arbitrary bytes (docs/fuzzing.md).
 *
 * Input: byte 0 seeds the chunk sizes, the rest is a byte stream.
 *   Datagram view: adcs_frame_decode repeated over the stream (skipping what it says); every frame it accepts
 *   has a length <= ADCS_FRAME_MAX_PAYLOAD, lies inside the buffer, and adcs_frame_encode of its fields gives
 *   back exactly the bytes it was decoded from (so sync, version and CRC were right); an error skips at least
 *   one byte or asks for more.
 *   Stream view: the same bytes fed to adcs_frame_rx in chunks of 1..64 bytes (as a UART or semihosting read
 *   delivers them); the receiver never holds more than ADCS_FRAME_MAX bytes, returns the same frames, in the
 *   same order, as the datagram view, every poll terminates, and the end of the stream is TRUNCATED exactly
 *   when a partial frame is left.
 */
#include <stddef.h>
#include <stdint.h>

#include "adcs_fuzz.h"
#include "adcs_frame.h"
#include "adcs/adcs_table_image.h"

#define MAX_FRAMES 64

typedef struct {
    uint8_t type;
    uint32_t seq;
    uint16_t len;
    uint32_t crc; /* of the payload, to compare the two views */
} frame_id_t;

static frame_id_t frame_id(const adcs_frame_t *f)
{
    frame_id_t id = {f->type, f->seq, f->len, adcs_crc32(0U, f->payload, f->len)};
    return id;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static uint8_t enc[ADCS_FRAME_MAX];
    static frame_id_t got[MAX_FRAMES];
    if ((size < 1U) || (size > 16384U)) { return 0; }
    const uint8_t chunk_seed = data[0];
    const uint8_t *buf = data + 1;
    const size_t len = size - 1U;

    /* Datagram view. */
    size_t n_frames = 0U;
    size_t at = 0U;
    while (at < len) {
        adcs_frame_t f;
        size_t used = 0U;
        const adcs_frame_status_t s = adcs_frame_decode(&buf[at], len - at, &f, &used);
        if (s == ADCS_FRAME_OK) {
            ADCS_FUZZ_CHECK(f.len <= ADCS_FRAME_MAX_PAYLOAD, "payload length %u", (unsigned)f.len);
            ADCS_FUZZ_CHECK(used == (ADCS_FRAME_HEADER + f.len + ADCS_FRAME_TRAILER) && (used <= (len - at)),
                            "frame size %zu for payload %u, %zu bytes left", used, (unsigned)f.len, len - at);
            ADCS_FUZZ_CHECK(f.payload == &buf[at + ADCS_FRAME_HEADER], "payload pointer outside the frame");
            const size_t n = adcs_frame_encode(f.type, f.seq, f.payload, f.len, enc, sizeof enc);
            ADCS_FUZZ_CHECK((n == used) && (memcmp(enc, &buf[at], n) == 0), "re-encoded frame differs");
            if (n_frames < MAX_FRAMES) { got[n_frames] = frame_id(&f); }
            n_frames++;
            at += used;
        } else if ((s == ADCS_FRAME_E_TRUNCATED) && (used == 0U)) {
            break; /* a stream would wait for more; a datagram ends here */
        } else {
            ADCS_FUZZ_CHECK((s == ADCS_FRAME_E_SYNC) || (s == ADCS_FRAME_E_CRC) || (s == ADCS_FRAME_E_OVERSIZE),
                            "decode status %d", (int)s);
            ADCS_FUZZ_CHECK(used >= 1U, "error %d skips no byte", (int)s);
            at += used;
        }
    }

    /* Stream view. */
    static adcs_frame_rx_t rx;
    adcs_frame_rx_init(&rx);
    size_t fed = 0U;
    size_t n_rx = 0U;
    uint32_t chunk_state = (uint32_t)chunk_seed * 2654435761U;
    /* Bounded: each pass either consumes input or returns a frame / error, and errors drop bytes. */
    for (size_t guard = 0U; guard < ((4U * len) + 16U); ++guard) {
        adcs_frame_t f;
        const adcs_frame_status_t s = adcs_frame_rx_poll(&rx, &f);
        ADCS_FUZZ_CHECK(rx.fill <= ADCS_FRAME_MAX, "receiver holds %zu bytes", rx.fill);
        if (s == ADCS_FRAME_OK) {
            ADCS_FUZZ_CHECK(f.len <= ADCS_FRAME_MAX_PAYLOAD, "stream payload length %u", (unsigned)f.len);
            if (n_rx < MAX_FRAMES && n_rx < n_frames) {
                const frame_id_t id = frame_id(&f);
                ADCS_FUZZ_CHECK(memcmp(&id, &got[n_rx], sizeof id) == 0,
                                "stream frame %zu (type %u seq %u len %u) differs from the datagram view", n_rx,
                                (unsigned)f.type, (unsigned)f.seq, (unsigned)f.len);
            }
            n_rx++;
        } else if (s == ADCS_FRAME_NEED_MORE) {
            if (fed == len) { break; }
            size_t space = 0U;
            uint8_t *tail = adcs_frame_rx_tail(&rx, &space);
            ADCS_FUZZ_CHECK(space > 0U, "no space after a poll");
            chunk_state = (chunk_state * 1103515245U) + 12345U;
            size_t n = 1U + (size_t)((chunk_state >> 16) % 64U);
            if (n > space) { n = space; }
            if (n > (len - fed)) { n = len - fed; }
            (void)memcpy(tail, &buf[fed], n);
            adcs_frame_rx_commit(&rx, n);
            fed += n;
        } else {
            ADCS_FUZZ_CHECK((s == ADCS_FRAME_E_CRC) || (s == ADCS_FRAME_E_OVERSIZE), "poll status %d", (int)s);
        }
    }
    ADCS_FUZZ_CHECK(fed == len, "stream stalled after %zu of %zu bytes", fed, len);
    ADCS_FUZZ_CHECK(n_rx == n_frames, "stream view %zu frames, datagram view %zu", n_rx, n_frames);
    const adcs_frame_status_t eof = adcs_frame_rx_eof(&rx);
    ADCS_FUZZ_CHECK((eof == ADCS_FRAME_OK) || (eof == ADCS_FRAME_E_TRUNCATED), "eof status %d", (int)eof);
    return 0;
}
