/**
 * @file adcs_fsw_table.h
 * @brief Table services of the flight core (cFE Table Services are the model, docs/tables.md): a candidate
 *        table, converted by the caller into its own inactive buffer (adcs_params_from_image), is validated
 *        completely and becomes the active table between two steps, or is refused and the active table stays;
 *        the active table's bytes are re-checked against their CRC-32 a few bytes per step (memory scrub).
 */
#ifndef ADCS_FSW_TABLE_H
#define ADCS_FSW_TABLE_H

#include "adcs/adcs_fsw.h"
#include "adcs/adcs_table_image.h"

/**
 * Validate *candidate (adcs_params_check) and activate it, or refuse it.
 *  - state not initialised: a full adcs_fsw_init with the candidate, the table identified by *id.
 *  - state running (a load in flight): the table takes effect at the next step. The mode, the counters and the
 *    wheels FDIR declared failed are kept; derived tables and caches are rebuilt (inverse inertia, wheel
 *    allocation, unactuated axis); the estimator is reset (re-initialised from its next sample) only when an
 *    entry it uses changed; the control laws restart their memory. A scrub fault is cleared.
 *  - refused: the active table stays; tbl.reject_count + 1, tbl.last_diag, FAULT_TABLE_REJECTED in the next
 *    step's fault flags.
 * Costs nothing per step: everything here runs at load time only.
 * @return ADCS_OK, ADCS_E_NULL, or ADCS_E_PARAM with diag (may be NULL).
 */
adcs_status_t adcs_fsw_table_load(adcs_fsw_state_t *state, const adcs_fsw_params_t *candidate,
                                  const adcs_table_id_t *id, adcs_table_diag_t *diag);

#endif /* ADCS_FSW_TABLE_H */
