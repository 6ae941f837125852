"""One Monte Carlo case on a worker: the case's scenario run closed loop, checked against what was asked, reduced
to one row of cases.parquet and a downsampled error trace.

A case runs exactly as `adcs run` runs a scenario (runner.execute on the case's scenario file: its resolved copy,
the FSW table the sim resolves it to, the sim node in process or the two nodes over LCM in a private network
namespace of their own), with the event log restricted to the channels the metrics need; the metrics are
analysis.compute's, so `adcs mc rerun` (a full single run of the case) gives the same numbers bit for bit.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from .. import analysis, quat, runner, telemetry
from .cases import Case, check_echo

# Metrics of analysis.compute that are not numbers of the run (criteria, windows, the requirement itself).
_NOT_A_COLUMN = ("settling_criterion", "consistency_band", "steady_state_window_s", "requirement_deg",
                 "requirement_met")
TRACE_POINTS = 300  # points of the downsampled error trace of a case (each the max over its window)
ATTEMPTS = 2        # a crashed or hung case is run once more before it is recorded as failed


@dataclass(frozen=True)
class Job:
    """What a worker needs to run one (case, variant): everything travels with it (no shared state)."""

    case: Case
    variant: str
    link: str
    build: str
    document: str               # the case's scenario, TOML
    nominal_table: dict[str, Any]
    timeout_s: float | None


def metric_columns(m: dict[str, Any]) -> dict[str, Any]:
    """The numbers of a metrics dict as flat columns: lists become name[i]."""
    out: dict[str, Any] = {}
    for k, v in m.items():
        if k in _NOT_A_COLUMN or isinstance(v, str):
            continue
        if isinstance(v, (list, tuple)):
            for i, x in enumerate(v):
                out[f"{k}[{i}]"] = float(x)
        elif isinstance(v, bool):
            out[k] = v
        elif isinstance(v, int):
            out[k] = int(v)
        else:
            out[k] = float(v)
    return out


def _scratch() -> Path:
    base = "/dev/shm" if os.access("/dev/shm", os.W_OK) else None  # a case's log is written once, read once
    return Path(tempfile.mkdtemp(prefix="adcs_mc_", dir=base))


def _trace(s: analysis.RunSeries) -> tuple[list[float], list[float]]:
    """(t, max error angle) over TRACE_POINTS windows of the run: the error trace plotted for the worst cases."""
    ang = quat.angle_deg(s.err_true)
    edges = np.linspace(0, ang.size, min(TRACE_POINTS, ang.size) + 1).astype(int)
    t = [float(s.t_s[b - 1]) for b in edges[1:]]
    e = [float(np.max(ang[a:b])) for a, b in zip(edges[:-1], edges[1:])]
    return t, e


def _tail(path: Path, n: int = 6) -> str:
    try:
        return " | ".join(path.read_text(errors="replace").strip().splitlines()[-n:])
    except OSError:
        return ""


def run_once(job: Job, work: Path) -> tuple[dict[str, Any], tuple[list[float], list[float]]]:
    """One attempt: run, check the echo and the FSW table, compute the metrics. Raises on any failure."""
    scen = work / "case.toml"
    scen.write_text(job.document)
    echo = work / "echo.json"
    out = work / "run"
    sim_args = ["--log-channels", ",".join(analysis.METRIC_CHANNELS), "--echo", str(echo)]
    runner.execute(scen, out, job.variant, job.link, Path(job.build), None, sim_args, timeout_s=job.timeout_s)
    summary = json.loads((out / "sim_summary.json").read_text())
    if summary.get("exit_code", 0) != 0 or summary["steps"] != summary["steps_planned"]:
        raise runner.RunError(f"run incomplete: {summary['steps']} of {summary['steps_planned']} steps")
    with open(out / runner.FSW_TABLE, "rb") as f:
        case_table = tomllib.load(f)["table"]
    mismatches = check_echo(job.case, json.loads(echo.read_text()), case_table, job.nominal_table)
    if mismatches:
        raise EchoMismatch("; ".join(mismatches))
    s = analysis.series(telemetry.read_log(out / "run.lcmlog"), analysis.q_ref_from_table(case_table))
    m = analysis.compute(s)
    row = metric_columns(m)
    row["requirement_met"] = bool(m["requirement_met"])
    row["steps_off_table"] = int(summary.get("steps_off_table", 0))
    fsw_summary = out / "fsw_summary.json"
    link = analysis.link_metrics(summary, json.loads(fsw_summary.read_text()) if fsw_summary.is_file() else None)
    row["link_foreign_messages"] = int(link["link_foreign_messages"])  # a case with foreign traffic is no evidence
    return row, _trace(s)


class EchoMismatch(RuntimeError):
    """The sim did not apply what the case asked (a dispersion lost on the way): never retried."""


def run_job(job: Job) -> dict[str, Any]:
    """Run one (case, variant) with one retry; always returns a row (status 'failed' with the error and the sim's
    stderr when it could not run, never an exception: the campaign goes on)."""
    base: dict[str, Any] = {"case": job.case.index, "variant": job.variant, "seed": job.case.seed}
    base.update(job.case.columns)
    errors: list[str] = []
    t0 = time.monotonic()
    for attempt in range(1, ATTEMPTS + 1):
        work = _scratch()
        try:
            row, trace = run_once(job, work)
        except EchoMismatch as exc:
            errors.append(f"attempt {attempt}: the sim did not apply the case: {exc}")
            break  # deterministic: running it again gives the same mismatch
        except Exception as exc:  # noqa: BLE001 - a crashed or hung case is recorded, the campaign goes on
            errors.append(f"attempt {attempt}: {type(exc).__name__}: {exc}; stderr: {_tail(work / 'run' / 'sim_node.log')}")
        else:
            base.update(row)
            base.update({"status": "ok", "attempts": attempt, "error": "", "wall_s": time.monotonic() - t0,
                         "passed": bool(row["requirement_met"] and row["steps_off_table"] == 0
                                        and row["link_foreign_messages"] == 0),
                         "trace_t_s": trace[0], "trace_err_deg": trace[1]})
            return base
        finally:
            shutil.rmtree(work, ignore_errors=True)
    base.update({"status": "failed", "attempts": len(errors), "error": " || ".join(errors),
                 "wall_s": time.monotonic() - t0, "requirement_met": False, "passed": False,
                 "trace_t_s": [], "trace_err_deg": []})
    return base


def document_text(doc: dict[str, Any]) -> str:
    """A case's scenario document as TOML (tomli-w)."""
    return tomli_w.dumps(doc)


def finite_or_none(v: Any) -> Any:
    """JSON has no NaN / inf: None for NaN, the strings 'inf' / '-inf' for infinities (as summary.json)."""
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return v
