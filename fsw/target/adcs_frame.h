/**
 * @file adcs_frame.h
 * @brief PIL link framing shared by the Cortex-M4F target and the host bridge (docs/pil.md).
 *
 * Pure C99, no I/O, no heap: the caller moves bytes over whatever channel it has (semihosting stdin/stdout
 * under QEMU, a UART on hardware) and this module cuts the byte stream into checked frames.
 *
 * Frame (all multi-byte fields big endian, like LCM):
 *   off  size  field
 *   0    2     sync 0xAD 0xC5
 *   2    1     type (ADCS_FRAME_T_*)
 *   3    1     version (ADCS_FRAME_VERSION)
 *   4    4     seq: request sequence number; a reply carries the seq of the request it answers
 *   8    2     n: payload length, 0..ADCS_FRAME_MAX_PAYLOAD
 *   10   n     payload
 *   10+n 4     CRC-32 (IEEE 802.3, reflected, as zlib's crc32: adcs_crc32) over bytes 0 .. 10+n-1
 */
#ifndef ADCS_FRAME_H
#define ADCS_FRAME_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ADCS_FRAME_SYNC0 0xADU
#define ADCS_FRAME_SYNC1 0xC5U
#define ADCS_FRAME_VERSION 2U
#define ADCS_FRAME_HEADER 10U                /**< bytes before the payload */
#define ADCS_FRAME_TRAILER 4U                /**< CRC-32 */
#define ADCS_FRAME_MAX_PAYLOAD 1024U         /**< larger length fields are rejected as oversized */
#define ADCS_FRAME_MAX (ADCS_FRAME_HEADER + ADCS_FRAME_MAX_PAYLOAD + ADCS_FRAME_TRAILER)

/* Frame types: host -> target below 0x80, target -> host from 0x80. */
#define ADCS_FRAME_T_RESET 0x01U      /**< restart the core on the compiled-in default table (run start) */
#define ADCS_FRAME_T_STEP 0x02U       /**< link drops + LCM star_tracker_t + LCM wheel_tach_t */
#define ADCS_FRAME_T_STATS 0x03U      /**< request the target counters */
#define ADCS_FRAME_T_HALT 0x04U       /**< stop the emulator cleanly (semihosting exit) */
#define ADCS_FRAME_T_TABLE 0x05U      /**< one part of an LCM fsw_table_t: u16 offset, u16 total length, bytes */
#define ADCS_FRAME_T_RESET_ACK 0x81U  /**< u8 status (0 ok) */
#define ADCS_FRAME_T_STEP_REPLY 0x82U /**< u32 instructions, u32 stack, LCM fsw_telemetry_t + LCM wheel_cmd_t */
#define ADCS_FRAME_T_STATS_REPLY 0x83U
#define ADCS_FRAME_T_TABLE_STATUS 0x85U /**< the last part arrived: LCM fsw_table_status_t (accepted or why not) */
#define ADCS_FRAME_T_TABLE_PART 0x86U   /**< a part before the last was stored: u16 bytes held so far */
#define ADCS_FRAME_T_ERROR 0xFFU      /**< u8 reason (ADCS_FRAME_E_*), u32 bad-frame count */
#define ADCS_FRAME_TABLE_MAX 2048U    /**< [B] largest LCM fsw_table_t the target assembles */

/** Result of decoding / receiving a frame. */
typedef enum {
    ADCS_FRAME_OK = 0,
    ADCS_FRAME_NEED_MORE = 1,  /**< stream: not a whole frame yet */
    ADCS_FRAME_E_TRUNCATED = 2, /**< buffer (or stream at its end) shorter than the frame it starts */
    ADCS_FRAME_E_CRC = 3,       /**< CRC mismatch */
    ADCS_FRAME_E_OVERSIZE = 4,  /**< length field above ADCS_FRAME_MAX_PAYLOAD */
    ADCS_FRAME_E_SYNC = 5,      /**< does not start with the sync bytes / unknown version */
    ADCS_FRAME_E_TYPE = 6,      /**< well-formed frame of a type the receiver does not handle */
    ADCS_FRAME_E_PAYLOAD = 7    /**< well-formed frame whose payload does not decode */
} adcs_frame_status_t;

/** A decoded frame; payload points into the buffer it was decoded from. */
typedef struct {
    uint8_t type;
    uint32_t seq;
    uint16_t len;
    const uint8_t *payload;
} adcs_frame_t;


/**
 * Encode one frame into out (capacity cap).
 * @return total frame size, or 0 when n > ADCS_FRAME_MAX_PAYLOAD or cap is too small.
 */
size_t adcs_frame_encode(uint8_t type, uint32_t seq, const uint8_t *payload, size_t n, uint8_t *out, size_t cap);

/**
 * Decode the frame at the start of buf (datagram view). On ADCS_FRAME_OK, *f is filled and *used is the
 * frame's size; on an error *used is the number of bytes to skip before trying again (1 after a bad sync or
 * CRC, so a stream resynchronises on the next sync pattern).
 */
adcs_frame_status_t adcs_frame_decode(const uint8_t *buf, size_t len, adcs_frame_t *f, size_t *used);

/** Receiver for a byte stream: accumulate bytes, cut frames, count errors. */
typedef struct {
    uint8_t buf[ADCS_FRAME_MAX];
    size_t fill;      /**< bytes held */
    size_t consumed;  /**< bytes of the frame returned by the last poll, dropped at the next poll */
    uint32_t frames_ok;
    uint32_t bad_crc;
    uint32_t oversize;
    uint32_t sync_skipped; /**< bytes skipped while looking for a sync pattern */
} adcs_frame_rx_t;

void adcs_frame_rx_init(adcs_frame_rx_t *rx);
/** Where the next received bytes go and how many fit (always > 0 after a poll). */
uint8_t *adcs_frame_rx_tail(adcs_frame_rx_t *rx, size_t *space);
/** n bytes were written at the tail. */
void adcs_frame_rx_commit(adcs_frame_rx_t *rx, size_t n);
/**
 * Next event of the stream: ADCS_FRAME_OK (*f valid until the next call), ADCS_FRAME_NEED_MORE,
 * ADCS_FRAME_E_CRC or ADCS_FRAME_E_OVERSIZE (counted; the receiver has resynchronised: call again).
 * Bytes before a sync pattern are skipped and counted silently.
 */
adcs_frame_status_t adcs_frame_rx_poll(adcs_frame_rx_t *rx, adcs_frame_t *f);
/** At the end of the stream: ADCS_FRAME_E_TRUNCATED when a partial frame is left, else ADCS_FRAME_OK. */
adcs_frame_status_t adcs_frame_rx_eof(const adcs_frame_rx_t *rx);

/* Big-endian field helpers for payloads. */
void adcs_frame_put_u16(uint8_t *p, uint16_t v);
void adcs_frame_put_u32(uint8_t *p, uint32_t v);
uint16_t adcs_frame_get_u16(const uint8_t *p);
uint32_t adcs_frame_get_u32(const uint8_t *p);

#ifdef __cplusplus
}
#endif

#endif /* ADCS_FRAME_H */
