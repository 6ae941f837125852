/**
 * @file adcs_target_main.c
 * @brief PIL image main loop: read a frame, run adcs_fsw_step, write a frame, forever (docs/pil.md).
 *
 * The same codec as the host FSW node (fsw/app/adcs_app_codec.c) turns the LCM-encoded sensor messages
 * into the core's inputs and its outputs into LCM-encoded telemetry and wheel command, so the bytes the
 * bridge publishes are those the host node would publish. Bad frames are counted and answered with an
 * ERROR frame. Each adcs_fsw_step is timed with SysTick; under QEMU -icount the tick count is a fixed
 * multiple of the instructions executed, calibrated at start-up on a block of 1000 NOPs.
 *
 * Parameter table (docs/tables.md): the image boots on the compiled-in UYS-1 table; a RESET frame (run start)
 * restarts the core on it; the run's table arrives as an LCM fsw_table_t cut into TABLE frames, is assembled,
 * checked (fingerprint, layout, CRC-32), converted into the inactive buffer, validated and activated by the core
 * (or refused, the active table kept), and answered with an LCM fsw_table_status_t, exactly as the host FSW
 * node does. A scrub fault of the active table is recovered by re-loading the last accepted image.
 *
 * Link recovery (docs/pil.md, "Transport"): the host sends a request again, with the same seq, when its answer
 * was lost or corrupted. A STEP or TABLE request equal to the last one served (type, seq and CRC) is answered
 * with the cached reply frame, so a step is never executed twice and a table part never stored twice; RESET and
 * STATS are idempotent and simply served again.
 *
 * Memory: everything static. Nothing allocates (the arena of adcs_target_syscalls.c is locked at the first
 * STEP and any later use exits the emulator).
 */
#include <stdint.h>
#include <string.h>

#include "adcs_app_codec.h"
#include "adcs_app_table.h"
#include "adcs_frame.h"
#include "adcs_target.h"

/* ---- instruction counting ---- */
typedef struct {
    uint32_t overhead_ticks; /* two back-to-back SysTick reads */
    uint32_t ticks_1000;     /* 1000 NOPs, overhead removed */
} adcs_calib_t;

static adcs_calib_t adcs_calibrate(void)
{
    adcs_calib_t c;
    uint32_t t0 = adcs_systick_now();
    c.overhead_ticks = adcs_systick_since(t0);
    t0 = adcs_systick_now();
    __asm__ volatile(".rept 1000\n\tnop\n\t.endr" ::: "memory");
    const uint32_t t = adcs_systick_since(t0);
    c.ticks_1000 = (t > c.overhead_ticks) ? (t - c.overhead_ticks) : 1U;
    return c;
}

static uint32_t adcs_ticks_to_instr(const adcs_calib_t *c, uint32_t ticks)
{
    const uint32_t net = (ticks > c->overhead_ticks) ? (ticks - c->overhead_ticks) : 0U;
    return (uint32_t)((((uint64_t)net * 1000U) + (c->ticks_1000 / 2U)) / c->ticks_1000);
}

/* ---- state (static: no heap, nothing large on the stack) ---- */
typedef struct {
    adcs_fsw_params_t inactive; /* table load buffer */
    adcs_table_image_t good;    /* last table accepted (boot default first): re-loaded after a scrub fault */
    adcs_table_id_t good_id;
    adcs_table_image_t rx;      /* table being loaded */
    uint8_t tbl[ADCS_FRAME_TABLE_MAX]; /* LCM fsw_table_t being assembled from TABLE frames */
    size_t tbl_fill;
    int initialised;
    adcs_calib_t calib;
    uint32_t steps;
    uint32_t bad_type;
    uint32_t bad_payload;
    uint32_t instr_min, instr_max;
    uint32_t replays; /* requests answered from the reply cache */
} adcs_target_t;

/* The reply to the last STEP or TABLE request, sent again verbatim when that request is retransmitted. */
typedef struct {
    uint8_t frame[ADCS_FRAME_MAX];
    size_t len;
    uint8_t type;  /* request type */
    uint32_t seq;  /* request seq */
    uint32_t crc;  /* request CRC-32 */
    int valid;
} adcs_reply_cache_t;

static adcs_target_t adcs_t;
/* The core's state in an object of its own: its size in the image's symbol table (arm-none-eabi-nm -S) is
 * sizeof(adcs_fsw_state_t) of this build, reported by the budgets benchmark (docs/pil.md). */
static adcs_fsw_state_t adcs_fsw_state;
static adcs_frame_rx_t adcs_rx;
static uint8_t adcs_tx[ADCS_FRAME_MAX];
static size_t adcs_tx_len; /* bytes of the last frame sent */
static adcs_reply_cache_t adcs_cache;
static uint8_t adcs_pl[ADCS_FRAME_MAX_PAYLOAD];

static int adcs_send(uint8_t type, uint32_t seq, const uint8_t *payload, size_t n)
{
    const size_t len = adcs_frame_encode(type, seq, payload, n, adcs_tx, sizeof adcs_tx);
    adcs_tx_len = len;
    return (len > 0U) ? adcs_chan_write(adcs_tx, len) : -1;
}

static int adcs_send_error(uint32_t seq, adcs_frame_status_t reason)
{
    uint8_t p[5];
    p[0] = (uint8_t)reason;
    adcs_frame_put_u32(&p[1], adcs_rx.bad_crc + adcs_rx.oversize + adcs_t.bad_type + adcs_t.bad_payload);
    return adcs_send((uint8_t)ADCS_FRAME_T_ERROR, seq, p, sizeof p);
}

/* Boot and RESET: the compiled-in UYS-1 table. */
static int adcs_reset(void)
{
    adcs_table_diag_t diag;
    adcs_cfg_uys1_image(&adcs_t.good);
    adcs_t.good_id.version = 0;
    adcs_t.good_id.crc = adcs_table_image_crc(&adcs_t.good);
    adcs_fsw_state.initialized = 0; /* a clean start, not a load in flight */
    adcs_t.tbl_fill = 0U;
    const adcs_status_t st = adcs_app_table_activate(&adcs_fsw_state, &adcs_t.inactive, &adcs_t.good, &adcs_t.good_id, &diag);
    adcs_t.initialised = (st == ADCS_OK) ? 1 : 0;
    return adcs_t.initialised;
}

static uint32_t adcs_request_crc(const adcs_frame_t *f)
{
    return adcs_frame_get_u32(&f->payload[f->len]); /* the trailer follows the payload in the receive buffer */
}

static int adcs_is_retransmit(const adcs_frame_t *f)
{
    return (adcs_cache.valid != 0) && (f->type == adcs_cache.type) && (f->seq == adcs_cache.seq) &&
           (adcs_request_crc(f) == adcs_cache.crc);
}

/* Keep the frame just sent (the answer to f) for a retransmission of f. */
static void adcs_cache_reply(const adcs_frame_t *f)
{
    adcs_cache.valid = (adcs_tx_len > 0U) ? 1 : 0;
    adcs_cache.len = adcs_tx_len;
    adcs_cache.type = f->type;
    adcs_cache.seq = f->seq;
    adcs_cache.crc = adcs_request_crc(f);
    (void)memcpy(adcs_cache.frame, adcs_tx, adcs_tx_len);
}

static int adcs_on_reset(const adcs_frame_t *f)
{
    adcs_cache.valid = 0; /* a new run: nothing before it is answered again */
    const uint8_t status = (uint8_t)((adcs_reset() != 0) ? 0U : 1U);
    return adcs_send((uint8_t)ADCS_FRAME_T_RESET_ACK, f->seq, &status, 1U);
}

/* The assembled fsw_table_t: check, load, answer with fsw_table_status_t. */
static int adcs_table_done(const adcs_frame_t *f)
{
    static adcs_fsw_table_t msg;
    static adcs_fsw_table_status_t st;
    adcs_table_id_t id;
    adcs_table_diag_t diag;
    int8_t code = ADCS_FSW_TABLE_STATUS_T_STATUS_ACCEPTED;
    if (adcs_app_decode_table(adcs_t.tbl, adcs_t.tbl_fill, &msg) != ADCS_APP_DROP_NONE) { return 1; }
    if (adcs_app_table_from_msg(&msg, &adcs_t.rx, &id, &diag) != ADCS_OK) {
        code = ADCS_FSW_TABLE_STATUS_T_STATUS_CORRUPT;
        (void)adcs_fsw_table_refuse(&adcs_fsw_state, &diag);
    } else if ((id.version == adcs_fsw_state.tbl.id.version) && (id.crc == adcs_fsw_state.tbl.id.crc)) {
        /* already the active table (sent again because the answer was lost): answer, do not reload */
    } else if (adcs_app_table_activate(&adcs_fsw_state, &adcs_t.inactive, &adcs_t.rx, &id, &diag) == ADCS_OK) {
        adcs_t.good = adcs_t.rx;
        adcs_t.good_id = id;
    } else {
        code = ADCS_FSW_TABLE_STATUS_T_STATUS_REJECTED;
    }
    adcs_app_table_status(&msg, code, (code == ADCS_FSW_TABLE_STATUS_T_STATUS_ACCEPTED) ? NULL : &diag, &adcs_fsw_state, &st);
    const int n = adcs_fsw_table_status_t_encode(adcs_pl, 0, (int)sizeof adcs_pl, &st);
    if (n < 0) { return 1; }
    return adcs_send((uint8_t)ADCS_FRAME_T_TABLE_STATUS, f->seq, adcs_pl, (size_t)n);
}

/* TABLE payload: u16 offset, u16 total length, bytes. Parts must arrive in order from offset 0. */
static int adcs_on_table(const adcs_frame_t *f)
{
    if (f->len < 4U) { return 1; }
    const size_t off = adcs_frame_get_u16(&f->payload[0]);
    const size_t total = adcs_frame_get_u16(&f->payload[2]);
    const size_t n = (size_t)f->len - 4U;
    if ((total > sizeof adcs_t.tbl) || (off + n > total) || ((off != 0U) && (off != adcs_t.tbl_fill))) {
        adcs_t.tbl_fill = 0U;
        return 1;
    }
    (void)memcpy(&adcs_t.tbl[off], &f->payload[4], n);
    adcs_t.tbl_fill = off + n;
    if (adcs_t.tbl_fill < total) {
        uint8_t held[2];
        adcs_frame_put_u16(held, (uint16_t)adcs_t.tbl_fill);
        return adcs_send((uint8_t)ADCS_FRAME_T_TABLE_PART, f->seq, held, sizeof held);
    }
    const int rc = adcs_table_done(f);
    adcs_t.tbl_fill = 0U;
    return rc;
}

/* STEP payload: i32 link_drop_count[8], u16 n_st, star_tracker_t, u16 n_tach, wheel_tach_t.
 * Reply: u32 instructions of adcs_fsw_step, u32 stack bytes of this adcs_fsw_step call, u16 n_tlm, telemetry,
 * u16 n_cmd, cmd. */
static int adcs_on_step(const adcs_frame_t *f)
{
    static adcs_star_tracker_t st;
    static adcs_wheel_tach_t tach;
    static adcs_fsw_telemetry_t tlm;
    static adcs_wheel_cmd_t cmd;
    static adcs_fsw_in_t in;
    static adcs_fsw_out_t out;
    int32_t drops[ADCS_APP_DROP_SLOTS];
    const size_t head = 4U * ADCS_APP_DROP_SLOTS;
    if (!adcs_t.initialised || f->len < head + 2U) { return 1; }
    for (size_t i = 0U; i < ADCS_APP_DROP_SLOTS; ++i) { drops[i] = (int32_t)adcs_frame_get_u32(&f->payload[4U * i]); }
    const size_t n_st = adcs_frame_get_u16(&f->payload[head]);
    if (f->len < head + 2U + n_st + 2U) { return 1; }
    const uint8_t *p_tach = &f->payload[head + 2U + n_st + 2U];
    const size_t n_tach = adcs_frame_get_u16(&f->payload[head + 2U + n_st]);
    if (f->len != head + 2U + n_st + 2U + n_tach) { return 1; }
    if (adcs_app_decode_star_tracker(&f->payload[head + 2U], n_st, &st) != ADCS_APP_DROP_NONE ||
        adcs_app_decode_wheel_tach(p_tach, n_tach, &tach) != ADCS_APP_DROP_NONE || st.step != tach.step) {
        return 1;
    }
    adcs_target_arena_lock();

    adcs_app_sensors_to_in(&st, &tach, &in);
    const uint32_t sp = adcs_target_step_stack_paint(); /* outside the timed window */
    const uint32_t t0 = adcs_systick_now();
    (void)adcs_fsw_step(&adcs_fsw_state, &in, &out); /* rejected inputs are in out's flags and counters */
    const uint32_t ticks = adcs_systick_since(t0);
    if ((out.fault_flags & ADCS_FAULT_TABLE_CORRUPT) != 0) {
        adcs_table_diag_t diag; /* scrub fault: re-load the last accepted image, effective next step */
        (void)adcs_app_table_activate(&adcs_fsw_state, &adcs_t.inactive, &adcs_t.good, &adcs_t.good_id, &diag);
    }
    const uint32_t step_stack = adcs_target_step_stack_used(sp);
    const uint32_t instr = adcs_ticks_to_instr(&adcs_t.calib, ticks);
    adcs_app_out_to_tlm(&out, st.step, st.utime, st.run_id, drops, &tlm);
    adcs_app_out_to_cmd(&out, st.step, st.utime, st.run_id, &cmd);
    adcs_t.steps++;
    if (adcs_t.steps == 1U || instr < adcs_t.instr_min) { adcs_t.instr_min = instr; }
    if (instr > adcs_t.instr_max) { adcs_t.instr_max = instr; }

    adcs_frame_put_u32(&adcs_pl[0], instr);
    adcs_frame_put_u32(&adcs_pl[4], step_stack);
    const int n_tlm = adcs_fsw_telemetry_t_encode(&adcs_pl[10], 0, (int)(sizeof adcs_pl - 12U), &tlm);
    if (n_tlm < 0) { return 1; }
    adcs_frame_put_u16(&adcs_pl[8], (uint16_t)n_tlm);
    const size_t at = 10U + (size_t)n_tlm;
    const int n_cmd = adcs_wheel_cmd_t_encode(&adcs_pl[at + 2U], 0, (int)(sizeof adcs_pl - at - 2U), &cmd);
    if (n_cmd < 0) { return 1; }
    adcs_frame_put_u16(&adcs_pl[at], (uint16_t)n_cmd);
    return (adcs_send((uint8_t)ADCS_FRAME_T_STEP_REPLY, f->seq, adcs_pl, at + 2U + (size_t)n_cmd) == 0) ? 0 : -1;
}

/* STATS reply: ADCS_STATS_N u32 counters, in this order (docs/pil.md). */
#define ADCS_STATS_N 16U
static int adcs_on_stats(const adcs_frame_t *f)
{
    const uint32_t v[ADCS_STATS_N] = {adcs_rx.frames_ok, adcs_rx.bad_crc, adcs_rx.oversize, adcs_rx.sync_skipped,
                            adcs_t.bad_type, adcs_t.bad_payload, adcs_t.steps, adcs_t.instr_min, adcs_t.instr_max,
                            adcs_target_stack_used(), adcs_target_stack_size(), adcs_target_arena_used(),
                            adcs_t.calib.overhead_ticks, adcs_t.calib.ticks_1000,
                            adcs_t.replays, adcs_chan_overruns()};
    for (size_t i = 0U; i < ADCS_STATS_N; ++i) { adcs_frame_put_u32(&adcs_pl[4U * i], v[i]); }
    return adcs_send((uint8_t)ADCS_FRAME_T_STATS_REPLY, f->seq, adcs_pl, sizeof v);
}

int main(void)
{
    if (adcs_chan_open() != 0) { return ADCS_TARGET_EXIT_CHANNEL; }
    adcs_systick_start();
    adcs_t.calib = adcs_calibrate();
    adcs_frame_rx_init(&adcs_rx);
    (void)adcs_reset();
    for (;;) {
        adcs_frame_t f;
        const adcs_frame_status_t s = adcs_frame_rx_poll(&adcs_rx, &f);
        int rc = 0;
        if (s == ADCS_FRAME_NEED_MORE) {
            size_t space = 0U;
            uint8_t *tail = adcs_frame_rx_tail(&adcs_rx, &space);
            const long n = adcs_chan_read(tail, space);
            if (n == 0) { return ADCS_TARGET_EXIT_OK; } /* the bridge closed the channel */
            if (n < 0) { return ADCS_TARGET_EXIT_CHANNEL; }
            adcs_frame_rx_commit(&adcs_rx, (size_t)n);
        } else if (s != ADCS_FRAME_OK) {
            rc = adcs_send_error(0U, s); /* bad CRC or oversized: counted by the receiver */
        } else if (adcs_is_retransmit(&f) != 0) {
            adcs_t.replays++; /* the answer was lost: the same reply again, the request is not executed twice */
            rc = adcs_chan_write(adcs_cache.frame, adcs_cache.len);
        } else if (f.type == ADCS_FRAME_T_RESET) {
            rc = adcs_on_reset(&f);
        } else if (f.type == ADCS_FRAME_T_TABLE) {
            rc = adcs_on_table(&f);
            if (rc > 0) {
                adcs_t.bad_payload++;
                rc = adcs_send_error(f.seq, ADCS_FRAME_E_PAYLOAD);
            }
            adcs_cache_reply(&f);
        } else if (f.type == ADCS_FRAME_T_STEP) {
            rc = adcs_on_step(&f);
            if (rc > 0) {
                adcs_t.bad_payload++;
                rc = adcs_send_error(f.seq, ADCS_FRAME_E_PAYLOAD);
            }
            adcs_cache_reply(&f);
        } else if (f.type == ADCS_FRAME_T_STATS) {
            rc = adcs_on_stats(&f);
        } else if (f.type == ADCS_FRAME_T_HALT) {
            return ADCS_TARGET_EXIT_OK;
        } else {
            adcs_t.bad_type++;
            rc = adcs_send_error(f.seq, ADCS_FRAME_E_TYPE);
        }
        if (rc < 0) { return ADCS_TARGET_EXIT_CHANNEL; }
    }
}
