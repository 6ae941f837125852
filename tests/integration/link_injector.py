#!/usr/bin/env python3
"""Forger on a run's own LCM group, for test_link_security: waits until the run's sensor messages
(ADCS_FSW_SENSORS) reach a step, reads the run nonce off the bus (as anyone inside the network namespace can), then
publishes in one burst

  to the FSW (sensor URL): 7 CMD_START of other runs, a CMD_STOP of another run, a star-tracker / tachometer pair of
  another run for a step 50 ahead (an attitude 180 deg off, a sample time far in the future: the pair that blinded
  the star tracker before the nonce) on the per-channel sensor channels and the same as one sensor message, a
  parameter table of another run, and, with the nonce it read, a pair and a sensor message for a step 60 ahead
  (past the next one: out of sequence);
  to the sim (reply URL): a wheel command, a telemetry message and an answer message of another run.

Prints "ready" once subscribed; writes what it sent, and the counts each side must report, as JSON to --out.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from pathlib import Path

import lcm

from adcs_harness import lcmtypes


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", required=True)
    ap.add_argument("--reply-url", required=True)
    ap.add_argument("--after-step", type=int, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--wait-s", type=float, default=120.0)
    args = ap.parse_args()
    adcs = lcmtypes.load()
    lc, lr = lcm.LCM(args.url), lcm.LCM(args.reply_url)
    seen: list = []
    lc.subscribe("ADCS_FSW_SENSORS", lambda ch, data: seen.append(adcs.fsw_sensors_t.decode(data).st))
    print("ready", flush=True)
    deadline = time.monotonic() + args.wait_s
    while not (seen and seen[-1].step >= args.after_step):
        if time.monotonic() > deadline:
            print("link_injector: no sensor traffic at the step awaited", file=sys.stderr)
            return 1
        lc.handle_timeout(20)
    k, nonce = int(seen[-1].step), int(seen[-1].run_id)
    rng = random.SystemRandom()

    def other() -> int:
        while True:
            v = rng.getrandbits(63)
            if v not in (0, nonce):
                return v

    def control(command: int, run_id: int, step: int) -> bytes:
        rc = adcs.run_control_t()
        rc.command, rc.run_id, rc.step, rc.icd_version = command, run_id, step, rc.ICD_VERSION
        return rc.encode()

    def pair(step: int, run_id: int) -> tuple[bytes, bytes]:
        st = adcs.star_tracker_t()
        st.utime, st.step, st.run_id = 10_000 * step, step, run_id
        st.sample_utime = 10_000 * step + 3_600_000_000  # an hour ahead: every genuine sample after it looks stale
        st.q_BN, st.w_BN_B, st.status = [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0], st.STATUS_VALID
        tach = adcs.wheel_tach_t()
        tach.utime, tach.step, tach.run_id, tach.n_wheels = 10_000 * step, step, run_id, 3
        tach.speed_rad_s, tach.h_Nms, tach.status = [0.0] * 4, [0.0] * 4, [0] * 4
        return st.encode(), tach.encode()

    def bundle(step: int, run_id: int) -> bytes:  # the same pair as one ADCS_FSW_SENSORS message
        b = adcs.fsw_sensors_t()
        b.st, b.tach = (t.decode(d) for t, d in zip((adcs.star_tracker_t, adcs.wheel_tach_t), pair(step, run_id)))
        b.has_gyro = 0
        return b.encode()

    fsw = {"run_id": 0, "sequence": 0}
    sim = {"run_id": 0, "sequence": 0}
    by_channel = {ch: 0 for ch in ("ADCS_STAR_TRACKER", "ADCS_WHEEL_TACH", "ADCS_GYRO", "ADCS_RUN_CONTROL",
                                   "ADCS_FSW_TABLE", "ADCS_FSW_SENSORS")}

    def to_fsw(channel: str, data: bytes, reason: str) -> None:  # the reason the FSW must count it under
        lc.publish(channel, data)
        fsw[reason] += 1
        by_channel[channel] += 1

    def to_sim(channel: str, data: bytes, reason: str) -> None:
        lr.publish(channel, data)
        sim[reason] += 1

    CMD_START, CMD_STOP = adcs.run_control_t.CMD_START, adcs.run_control_t.CMD_STOP
    for _ in range(7):
        to_fsw("ADCS_RUN_CONTROL", control(CMD_START, other(), 0), "run_id")
    to_fsw("ADCS_RUN_CONTROL", control(CMD_STOP, other(), k), "run_id")
    st, tach = pair(k + 50, other())
    to_fsw("ADCS_STAR_TRACKER", st, "run_id")
    to_fsw("ADCS_WHEEL_TACH", tach, "run_id")
    to_fsw("ADCS_FSW_SENSORS", bundle(k + 50, other()), "run_id")
    table = adcs.fsw_table_t()
    table.run_id, table.layout_version = other(), table.LAYOUT_VERSION
    to_fsw("ADCS_FSW_TABLE", table.encode(), "run_id")
    st, tach = pair(k + 60, nonce)  # the right nonce, a step the run has not reached
    to_fsw("ADCS_STAR_TRACKER", st, "sequence")
    to_fsw("ADCS_WHEEL_TACH", tach, "sequence")
    to_fsw("ADCS_FSW_SENSORS", bundle(k + 60, nonce), "sequence")
    cmd = adcs.wheel_cmd_t()
    cmd.step, cmd.run_id, cmd.n_wheels = k + 1, other(), 3
    cmd.torque_Nm, cmd.enabled = [2e-3] * 4, [1] * 4
    to_sim("ADCS_WHEEL_CMD", cmd.encode(), "run_id")
    tlm = adcs.fsw_telemetry_t()
    tlm.step, tlm.run_id = k + 1, other()
    to_sim("ADCS_FSW_TLM", tlm.encode(), "run_id")
    ans = adcs.fsw_answer_t()  # telemetry and command of one other run (parts of two runs would be malformed)
    ans.tlm, ans.cmd = adcs.fsw_telemetry_t.decode(tlm.encode()), adcs.wheel_cmd_t.decode(cmd.encode())
    ans.tlm.run_id = ans.cmd.run_id = other()
    to_sim("ADCS_FSW_ANSWER", ans.encode(), "run_id")
    sent = {"at_step": k, "nonce_read": nonce, "fsw": fsw, "fsw_by_channel": by_channel, "sim": sim}
    args.out.write_text(json.dumps(sent, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
