"""The run folder contract: one run at a time (a lock), no output of an earlier run left behind, outputs under a
temporary name until complete, and ``run.json``, the status record every reader checks first.

``run.json`` keys: ``complete`` (true only when the sim ran every planned step, exited 0 and every output was
written), ``reason`` (why not, one line; "" when complete), ``started_utc`` / ``ended_utc`` (ISO 8601),
``steps`` / ``steps_planned`` (from the sim's summary; null when it wrote none), ``sim_exit_code`` (null when
it died by a signal), ``sim_signal`` (the signal's name, e.g. "SIGKILL", or null), ``pid`` (the run's
process), ``scenario``, ``variant``, ``link``. A run writes it at its start with ``complete: false`` ("running"),
so a folder whose run was killed outright still says it is incomplete.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import fcntl
import json
import os
import signal
import threading
from pathlib import Path
from typing import Any, Iterator

from .errors import RunFailed, UsageError

RUN_JSON = "run.json"
LOCK = ".lock"
PART = ".part"  # suffix of an output being written: renamed to its name when complete

# Every file a run (execute, analyse, compare, replay, the PIL bridge) writes into its folder: a new run removes
# them all before it starts, so nothing of an earlier run can pass for this one's. Other files are left alone.
OUTPUTS = ("run.json", "run.lcmlog", "sim_summary.json", "fsw_summary.json", "compare.json", "metrics.json",
           "report.html", "telemetry.csv", "truth.csv", "attitude_error.png", "body_rate.png", "wheels.png",
           "estimate_error.png", "consistency.png", "modes.png", "provenance.json", "sim_node.log", "fsw_node.log",
           "scenario.resolved.toml", "fsw_table.toml", "pil_stats.json", "emulator.log")
OUTPUT_GLOBS = ("replay_*.json", "*" + PART)


class FolderInUse(UsageError):
    """Another run holds the output folder's lock."""


class IncompleteRun(RunFailed):
    """The folder's run did not complete (or its status record is missing): it has no verdict."""


class NotARunFolder(UsageError):
    """The folder given holds no run at all (no run.json, no sim_summary.json): bad input, not a failed run."""


_held = threading.local()  # folders this thread holds the lock of: {resolved path: [fd, depth]}


def _held_map() -> dict[Path, list[int]]:
    if not hasattr(_held, "map"):
        _held.map = {}
    return _held.map  # type: ignore[no-any-return]


@contextlib.contextmanager
def locked(out_dir: Path) -> Iterator[None]:
    """Hold an exclusive flock on out_dir/.lock for the block (re-entrant in one thread). FolderInUse at once
    when another process (or thread) holds it, naming its pid. The lock goes with the process: a killed run
    never leaves its folder locked."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    key = out_dir.resolve()
    held = _held_map()
    if key in held:
        held[key][1] += 1
        try:
            yield
        finally:
            held[key][1] -= 1
        return
    path = out_dir / LOCK
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
            raise UsageError(f"{out_dir}: cannot lock {path}: {exc.strerror}") from None
        try:
            pid = path.read_text().strip() or "unknown"
        except OSError:
            pid = "unknown"
        raise FolderInUse(f"{out_dir} is in use by another run (pid {pid}): wait for it to end or choose "
                          "another --out") from None
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    held[key] = [fd, 1]
    try:
        yield
    finally:
        del held[key]
        os.close(fd)  # releases the flock; the file stays (removing it would race with the next run's open)


def clean(out_dir: Path) -> list[str]:
    """Remove every output of an earlier run from out_dir (OUTPUTS, OUTPUT_GLOBS); returns the names removed."""
    out_dir = Path(out_dir)
    gone: list[str] = []
    names = set(OUTPUTS)
    for pattern in OUTPUT_GLOBS:
        names.update(p.name for p in out_dir.glob(pattern))
    for name in sorted(names):
        p = out_dir / name
        if p.is_file() or p.is_symlink():
            p.unlink()
            gone.append(name)
    return gone


def now_utc() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def write_atomic(path: Path, text: str) -> Path:
    """Write text to path + PART, then rename it to path: a reader sees the old file or the whole new one."""
    path = Path(path)
    part = path.with_name(path.name + PART)
    with open(part, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
    os.replace(part, path)
    return path


def exit_text(rc: int | None) -> str:
    """A child's exit as words: "killed by signal SIGKILL" for a negative returncode, else "exited N"."""
    if rc is None:
        return "did not exit"
    if rc < 0:
        return f"killed by signal {signal_name(-rc)}"
    return f"exited {rc}"


def signal_name(num: int) -> str:
    try:
        return signal.Signals(num).name
    except ValueError:
        return f"signal {num}"


def start(out_dir: Path, **info: Any) -> dict[str, Any]:
    """Write run.json of a run starting now (complete false, reason "running") and return the record."""
    rec: dict[str, Any] = {"complete": False, "reason": "running", "started_utc": now_utc(), "ended_utc": None,
                           "steps": None, "steps_planned": None, "sim_exit_code": None, "sim_signal": None,
                           "pid": os.getpid(), **info}
    write_atomic(Path(out_dir) / RUN_JSON, json.dumps(rec, indent=2) + "\n")
    return rec


def finish(out_dir: Path, rec: dict[str, Any], complete: bool, reason: str = "", rc: int | None = None,
           summary: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write the run's final run.json: complete or not (reason: why not), the sim's exit and its step counts."""
    rec = dict(rec)
    rec.update(complete=bool(complete), reason="" if complete else (reason or "incomplete"), ended_utc=now_utc())
    if rc is not None:
        rec["sim_exit_code"] = rc if rc >= 0 else None
        rec["sim_signal"] = signal_name(-rc) if rc < 0 else None
    if summary is not None:
        rec["steps"] = summary.get("steps")
        rec["steps_planned"] = summary.get("steps_planned")
    write_atomic(Path(out_dir) / RUN_JSON, json.dumps(rec, indent=2) + "\n")
    return rec


def status(out_dir: Path) -> dict[str, Any] | None:
    """run.json of a folder, or None when it has none (a folder of an older harness)."""
    p = Path(out_dir) / RUN_JSON
    if not p.is_file():
        return None
    try:
        doc = json.loads(p.read_text())
    except (OSError, ValueError):
        return {"complete": False, "reason": f"{p} unreadable"}
    return doc if isinstance(doc, dict) else {"complete": False, "reason": f"{p} is not a JSON object"}


def require_complete(out_dir: Path, what: str) -> dict[str, Any]:
    """run.json of a complete run; IncompleteRun (one line: the folder, why, that `what` needs a complete run)
    otherwise. A folder without run.json but with sim_summary.json (an older harness) is judged by the sim's own
    exit_code and step counts."""
    out_dir = Path(out_dir)
    rec = status(out_dir)
    if rec is None:
        summ = out_dir / "sim_summary.json"
        if not summ.is_file():
            raise NotARunFolder(f"{out_dir}: no run.json and no sim_summary.json: not a run folder; {what} needs "
                                "the folder of a complete `adcs run`")
        try:
            s = json.loads(summ.read_text())
        except ValueError as exc:
            raise IncompleteRun(f"{summ}: unreadable ({exc}): the run did not complete; {what} needs a complete "
                                "run") from None
        rc, steps, planned = s.get("exit_code", 0), s.get("steps"), s.get("steps_planned", s.get("steps"))
        if rc != 0 or steps != planned:
            raise IncompleteRun(f"{out_dir}: INCOMPLETE run (sim exit {rc}, {steps} of {planned} steps); {what} "
                                "needs a complete run")
        return {"complete": True, "reason": "", "steps": steps, "steps_planned": planned}
    if not rec.get("complete"):
        steps = "" if rec.get("steps") is None else f", {rec.get('steps')} of {rec.get('steps_planned')} steps"
        raise IncompleteRun(f"{out_dir}: INCOMPLETE run ({rec.get('reason', 'incomplete')}{steps}); {what} needs "
                            "a complete run: run it again")
    return rec
