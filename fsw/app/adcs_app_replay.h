/**
 * @file adcs_app_replay.h
 * @brief Reading a recorded run back into the in-process flight core: the log's ADCS_FSW_TABLE messages are
 *        loaded as the FSW node loads them, each step's sensor messages (star tracker, tach, and gyro when the
 *        table has one) are converted by the node's codec and run through adcs_fsw_step, and the recorded
 *        telemetry and command that follow a step are handed over with the replayed ones. Used by the replay
 *        diff (adcs_replay.c) and the signal-range probe (adcs_range_probe.c).
 */
#ifndef ADCS_APP_REPLAY_H
#define ADCS_APP_REPLAY_H

#include "adcs_app_codec.h"

/** What the reader saw in the log. */
typedef struct {
    long steps;          /**< [-] steps run through the core */
    long bad_events;     /**< [-] table, telemetry or command messages that did not decode */
    long tables_loaded;  /**< [-] ADCS_FSW_TABLE messages activated */
    long tables_refused; /**< [-] ADCS_FSW_TABLE messages the core refused */
} adcs_app_replay_stats_t;

/** Callbacks (any may be NULL), called in log order. */
typedef struct {
    /** After each step: the core's state after it, the step's inputs and outputs. */
    void (*step)(void *ctx, const adcs_fsw_state_t *fsw, const adcs_fsw_in_t *in, const adcs_fsw_out_t *out);
    /** The recorded telemetry of the last step and the replayed one (its link_drop_count may be overwritten:
     *  a property of the link, not of the core); fsw is the state after that step. */
    void (*tlm)(void *ctx, const adcs_fsw_state_t *fsw, const adcs_fsw_telemetry_t *rec,
                adcs_fsw_telemetry_t *replayed);
    /** The recorded wheel command of the last step and the replayed one. */
    void (*cmd)(void *ctx, const adcs_wheel_cmd_t *rec, const adcs_wheel_cmd_t *replayed);
    void *ctx;
} adcs_app_replay_hooks_t;

/**
 * Replay the log at path through the core in *fsw (caller-owned, static: it is large), which starts on the
 * compiled-in default table as the node boots. who prefixes the error messages on stderr.
 * @return 0 when the log was read to its end, 2 when it cannot be opened or the default table does not validate.
 */
int adcs_app_replay_log(const char *path, const char *who, adcs_fsw_state_t *fsw, const adcs_app_replay_hooks_t *h,
                        adcs_app_replay_stats_t *stats);

#endif /* ADCS_APP_REPLAY_H */
