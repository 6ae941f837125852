/**
 * @file adcs_fsw_table.c
 * @brief Table services: load (validation, activation in flight or full init), memory scrub, table faults and
 *        telemetry (adcs_fsw_table.h).
 */
#include "adcs/adcs_fsw_table.h"

#include <stddef.h>

#include "adcs/adcs_check.h"
#include "adcs/adcs_mode.h"
#include "adcs/adcs_params.h"

/* CRC-32 of the bytes of the active table (after derivation). */
static uint32_t params_crc(const adcs_fsw_state_t *s)
{
    const uint8_t *b = (const uint8_t *)&s->params;
    return adcs_crc32(0U, b, sizeof s->params);
}

/* The active table changed: CRC of its bytes, the scrub from the start, no scrub fault. */
static void table_restart(adcs_fsw_state_t *s)
{
    s->tbl.mem_crc = params_crc(s);
    s->tbl.scrub_crc = 0U;
    s->tbl.scrub_pos = 0U;
    s->tbl.corrupt = 0;
}

void adcs_fsw_table_init(adcs_fsw_state_t *state)
{
    if (state != NULL) {
        adcs_fsw_table_state_t *t = &state->tbl;
        t->id.version = 0;
        t->id.crc = 0U;
        t->load_count = 0;
        t->reject_count = 0;
        t->scrub_count = 0;
        t->rejected = 0;
        t->last_diag.field = -1;
        t->last_diag.element = -1;
        t->last_diag.rule = ADCS_TABLE_RULE_NONE;
        t->last_diag.value = 0.0;
        table_restart(state);
    }
}

/* In flight: candidate (validated) becomes the active table; what depends on it is rebuilt. */
static void table_activate(adcs_fsw_state_t *s, const adcs_fsw_params_t *candidate)
{
    const int same_est = adcs_params_same_estimation(&s->params, candidate);
    const int32_t ua_axis_old = s->ua_axis;
    s->params = *candidate;
    adcs_params_derive(&s->params);
    adcs_params_pd(&s->params, &s->pd);
    {
        /* allocation of the wheels the next step will use: the configured ones FDIR has not excluded */
        int32_t usable[ADCS_WHEELS_MAX];
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            usable[j] = (s->fdir.failed[j] == 0) ? (int32_t)1 : (int32_t)0;
        }
        (void)adcs_wheels_prepare(&s->params.wheels, &s->wheels, usable);
    }
    s->ua_axis = adcs_mode_unactuated_axis(&s->params.wheels, s->fdir.failed, &s->work.gram);
    if (same_est == 0) {
        adcs_ekf_reset(&s->ekf);
        adcs_mekf_reset(&s->mekf);
    }
    adcs_ctrl_robust_reset(&s->robust);
    adcs_ctrl_ua_reset(&s->ua);
    if ((s->ua_axis != ua_axis_old) &&
        ((s->mode == (int32_t)ADCS_MODE_POINTING) || (s->mode == (int32_t)ADCS_MODE_UNDERACTUATED))) {
        /* the usable wheels changed by configuration: the mode the new actuation allows */
        adcs_mode_set(s, adcs_mode_base(s), ADCS_REASON_WHEEL_FAILED, s->last_utime_us, 1);
    }
    table_restart(s);
}

/* cppcheck-suppress misra-c2012-8.7 ; library API, docs/deviations.md */
adcs_status_t adcs_fsw_table_refuse(adcs_fsw_state_t *state, const adcs_table_diag_t *diag)
{
    if ((state != NULL) && (state->initialized != 0)) {
        adcs_count_inc(&state->tbl.reject_count);
        if (diag != NULL) {
            state->tbl.last_diag = *diag;
        }
        state->tbl.rejected = 1;
    }
    return ADCS_E_PARAM;
}

adcs_status_t adcs_fsw_table_load(adcs_fsw_state_t *state, const adcs_fsw_params_t *candidate,
                                  const adcs_table_id_t *id, adcs_table_diag_t *diag)
{
    adcs_table_diag_t d = {-1, -1, ADCS_TABLE_RULE_NONE, 0.0};
    adcs_status_t st = ADCS_E_NULL;
    if ((state != NULL) && (candidate != NULL) && (id != NULL)) {
        st = adcs_params_check(candidate, &d);
        if (st != ADCS_OK) {
            (void)adcs_fsw_table_refuse(state, &d); /* nothing is recorded in a state not initialised */
        } else if (state->initialized == 0) {
            st = adcs_fsw_init(state, candidate);
            if (st == ADCS_OK) {
                state->tbl.id = *id;
                state->tbl.load_count = 1;
            }
        } else {
            table_activate(state, candidate);
            state->tbl.id = *id;
            adcs_count_inc(&state->tbl.load_count);
        }
    }
    if (diag != NULL) {
        *diag = d;
    }
    return st;
}

void adcs_fsw_table_scrub(adcs_fsw_state_t *state)
{
    adcs_fsw_table_state_t *t = &state->tbl;
    const uint32_t size = (uint32_t)sizeof state->params;
    const int32_t want = state->params.table_scrub_bytes;
    uint32_t n = size;
    if (want < 1) {
        n = 1U;
    } else if ((uint32_t)want < size) {
        n = (uint32_t)want;
    } else {
        /* the whole table in one step */
    }
    if (t->scrub_pos >= size) {
        t->scrub_pos = 0U; /* never the case unless the scrub state itself was hit: restart the pass */
        t->scrub_crc = 0U;
    }
    if (n > (size - t->scrub_pos)) {
        n = size - t->scrub_pos;
    }
    const uint8_t *b = (const uint8_t *)&state->params;
    t->scrub_crc = adcs_crc32(t->scrub_crc, &b[t->scrub_pos], (size_t)n);
    t->scrub_pos = t->scrub_pos + n;
    if (t->scrub_pos == size) {
        if (t->scrub_crc != t->mem_crc) {
            t->corrupt = 1;
        }
        adcs_count_inc(&t->scrub_count);
        t->scrub_pos = 0U;
        t->scrub_crc = 0U;
    }
}

int32_t adcs_fsw_table_faults(adcs_fsw_state_t *state)
{
    int32_t f = (state->tbl.corrupt != 0) ? (int32_t)ADCS_FAULT_TABLE_CORRUPT : (int32_t)0;
    if (state->tbl.rejected != 0) {
        f = adcs_flag_set(f, (int32_t)ADCS_FAULT_TABLE_REJECTED);
        state->tbl.rejected = 0;
    }
    return f;
}

void adcs_fsw_table_out(const adcs_fsw_state_t *state, adcs_fsw_out_t *out)
{
    out->table_version = state->tbl.id.version;
    out->table_crc = state->tbl.id.crc;
    out->table_load_count = state->tbl.load_count;
    out->table_reject_count = state->tbl.reject_count;
    out->table_scrub_count = state->tbl.scrub_count;
}
