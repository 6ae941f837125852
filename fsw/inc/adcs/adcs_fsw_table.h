/**
 * @file adcs_fsw_table.h
 * @brief Table services of the flight core (cFE Table Services are the model, docs/tables.md): a candidate
 *        table, converted by the caller into its own inactive buffer (adcs_params_from_image), is validated
 *        completely and becomes the active table between two steps, or is refused and the active table stays;
 *        the active table's bytes are re-checked against their CRC-32 a few bytes per step (memory scrub).
 *
 * Scrub: each step (adcs_fsw_step, before the mode manager) continues a CRC-32 over the next table_scrub_bytes
 * bytes of state->params (the active table after derivation, padding included; the count is clamped to
 * [1, sizeof params] where it is used, as it may itself be the corrupted byte). At the end of a pass the CRC is
 * compared with mem_crc, computed at activation: a mismatch latches tbl.corrupt (FAULT_TABLE_CORRUPT every
 * step, the mode manager's safe mode RATE_DAMPING / REASON_TABLE_CORRUPT) until a table is activated. A pass
 * takes P = ceil(sizeof params / table_scrub_bytes) steps: a change is found at the end of the first pass that
 * reads the changed byte after the change, i.e. within P steps of a pass start and 2 P - 1 steps at worst.
 * A step refused for its time (REJECT_STALE) does not scrub.
 */
#ifndef ADCS_FSW_TABLE_H
#define ADCS_FSW_TABLE_H

#include "adcs/adcs_fsw.h"
#include "adcs/adcs_table_image.h"

/**
 * Validate *candidate (adcs_params_check) and activate it, or refuse it.
 *  - state not initialised (initialized == 0: a zeroed state, or one whose init failed): a full adcs_fsw_init
 *    with the candidate, the table identified by *id, tbl.load_count = 1.
 *  - state running (a load in flight): the table takes effect at the next step. The mode, the counters and the
 *    wheels FDIR declared failed are kept; derived tables and caches are rebuilt (derived entries, inverse
 *    inertia, wheel allocation for the current failed set, unactuated axis; a changed unactuated axis in
 *    POINTING or UNDERACTUATED is logged as a transition to the new base mode, REASON_WHEEL_FAILED); the
 *    estimator is reset (re-initialised from its next sample) only when an entry it uses changed
 *    (adcs_params_same_estimation); the control laws restart their memory. A scrub fault is cleared and the
 *    scrub restarts. tbl.load_count + 1.
 *  - refused: the active table stays; tbl.reject_count + 1, tbl.last_diag, FAULT_TABLE_REJECTED in the next
 *    step's fault flags (nothing is recorded in a state that is not initialised).
 * Costs nothing per step: everything here runs at load time only.
 * @return ADCS_OK, ADCS_E_NULL, or ADCS_E_PARAM with diag (may be NULL).
 */
adcs_status_t adcs_fsw_table_load(adcs_fsw_state_t *state, const adcs_fsw_params_t *candidate,
                                  const adcs_table_id_t *id, adcs_table_diag_t *diag);

/**
 * Record a table refused before it reached adcs_fsw_table_load (on reception: layout or CRC; or by
 * adcs_params_from_image): as a refusal by the load, reject_count + 1, last_diag, FAULT_TABLE_REJECTED once;
 * nothing when the state is not initialised. @return ADCS_E_PARAM.
 */
adcs_status_t adcs_fsw_table_refuse(adcs_fsw_state_t *state, const adcs_table_diag_t *diag);

/** Table services of a freshly initialised state (adcs_fsw_init): identity {0, 0}, counters 0, mem_crc of the
 *  derived state->params, the scrub at its start. */
void adcs_fsw_table_init(adcs_fsw_state_t *state);

/** One step of the memory scrub (adcs_fsw_step). */
void adcs_fsw_table_scrub(adcs_fsw_state_t *state);

/** The FAULT_TABLE_* bits of this step; reports a refused load once (clears tbl.rejected). */
int32_t adcs_fsw_table_faults(adcs_fsw_state_t *state);

/** The table fields of the step's output (version, CRC, load, reject and scrub counts). */
void adcs_fsw_table_out(const adcs_fsw_state_t *state, adcs_fsw_out_t *out);

#endif /* ADCS_FSW_TABLE_H */
