"""Start the FSW node and the sim node on one LCM URL, wait for the sim, stop the FSW cleanly.

Run inside the private network namespace of tools/netns-run (the runner does that), as
``python -m adcs_harness.launch --url URL --fsw FSW_BIN --sim SIM_BIN --scenario S --out DIR``.
Exit status: the sim node's; a sim killed by a signal kills this process with the same signal, so the runner
sees "killed by signal SIGKILL", not an exit status. SIGINT/SIGTERM stop both children; no process outlives this
one: each child (and this process) is SIGKILLed when its parent dies (Linux PR_SET_PDEATHSIG). The nodes write
run.lcmlog, sim_summary.json and fsw_summary.json under their temporary names (+ ".part"); the runner renames
them when the run completed.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import FrameType


PART = ".part"  # rundir.PART (not imported: this module runs in the namespace without the package's imports)
PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """Ask for SIGKILL when the parent dies (Linux; kept across exec, so also a preexec_fn). A no-op elsewhere."""
    if sys.platform.startswith("linux"):
        import ctypes

        ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)


def main(argv: list[str] | None = None) -> int:
    die_with_parent()  # the runner's process died already: nothing to launch for
    ap = argparse.ArgumentParser(prog="adcs_harness.launch")
    ap.add_argument("--url", required=True, help="sensors and run control (sim -> FSW)")
    ap.add_argument("--reply-url", help="telemetry and commands (FSW -> sim); default: --url")
    ap.add_argument("--fsw", required=True, type=Path)
    ap.add_argument("--sim", required=True, type=Path)
    ap.add_argument("--scenario", required=True, type=Path)
    ap.add_argument("--out", required=True, type=Path)
    # "--sim-arg=--realtime": the value is glued to the option with "=", so a value starting with "-" is taken
    ap.add_argument("--sim-arg", action="append", default=[], help="extra argument for the sim node (--sim-arg=A)")
    ap.add_argument("--fsw-arg", action="append", default=[],
                    help="extra argument for the FSW node (PIL bridge) (--fsw-arg=A)")
    args = ap.parse_args(argv)

    reply = ["--reply-url", args.reply_url] if args.reply_url else []
    # The FSW boots with its compiled-in table; the sim sends the run's table (ADCS_FSW_TABLE) before step 0.
    fsw_cmd = [str(args.fsw), "--url", args.url, *reply, "--idle-timeout-s", "20",
               "--summary", str(args.out / ("fsw_summary.json" + PART)), *args.fsw_arg]
    sim_cmd = [str(args.sim), str(args.scenario), "--link", "lcm", "--url", args.url, *reply,
               "--log", str(args.out / ("run.lcmlog" + PART)), "--summary", str(args.out / ("sim_summary.json" + PART)),
               "--progress", *args.sim_arg]

    # Lockstep: the two nodes never run at the same time (each waits for the other's answer), so they share
    # one CPU; across two idle cores every hand-over pays a cross-core wake-up (measured: 11.7k vs 28k
    # steps/s, tools/bench_loop). Children inherit the affinity.
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

    children: list[subprocess.Popen[bytes]] = []

    def stop(signum: int, frame: FrameType | None) -> None:
        for c in children:
            if c.poll() is None:
                c.terminate()

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    with open(args.out / "fsw_node.log", "wb") as fsw_log:
        fsw = subprocess.Popen(fsw_cmd, stdout=fsw_log, stderr=subprocess.STDOUT, preexec_fn=die_with_parent)
        children.append(fsw)
        time.sleep(0.05)  # let it subscribe; the sim re-publishes anyway if the first step is missed
        sim = subprocess.Popen(sim_cmd, stdout=sys.stdout, stderr=sys.stderr, preexec_fn=die_with_parent)
        children.append(sim)
        rc = sim.wait()
        try:
            fsw.wait(timeout=5)  # it exits on the sim's CMD_STOP
        except subprocess.TimeoutExpired:
            fsw.terminate()
            fsw.wait(timeout=5)
    if rc < 0:  # pass the sim's death on as it happened (sys.exit(-9) would read as "exited 247")
        print(f"adcs_harness.launch: the sim node was killed by signal {signal.Signals(-rc).name}", file=sys.stderr)
        sys.stdout.flush()
        if -rc not in (signal.SIGKILL, signal.SIGSTOP):  # those two cannot be caught: nothing to reset
            signal.signal(-rc, signal.SIG_DFL)
        os.kill(os.getpid(), -rc)
    return rc


if __name__ == "__main__":
    sys.exit(main())
