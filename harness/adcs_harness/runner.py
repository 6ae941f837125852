"""Run a scenario closed loop (over LCM or in-process), record it, compute metrics, write the report.

A run folder follows the contract of rundir (docs/harness.md, "Run folders"): locked for the run's life, cleared
of every earlier output, outputs under a temporary name until complete, and run.json saying whether the run is
complete; an incomplete run has no verdict, and analyse, compare and replay say so."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from . import analysis, errors, fswtable, pil, report, rundir, telemetry
from . import scenario as scn
from .paths import BuildNotFoundError, build_dir, repo_root

VARIANTS = ("f64", "f32", "fix")
LINKS = ("lcm", "inproc", "pil")  # pil: the bridge to a target image (Cortex-M4F or M3) takes the FSW node's place

# Exit codes of adcs_sim_node (sim/app/sim_node.cpp).
SIM_EXIT = {2: "usage or scenario error", 3: "LCM error",
            4: "FSW table refused (by the flight core of this variant or by the FSW node)",
            5: "FSW peer dead (no answer after the configured retries)", 6: "interrupted",
            7: "the FSW ran another table than the run's (a restarted FSW node, or a table from another issuer)",
            8: "write error: disk full, a file size limit, or the disk nearly full",
            9: "not enough free disk for the run's log"}
SIM_EXIT_USAGE = (2, 9)  # the sim refused its input: bad input, not a failed run


class RunError(errors.RunFailed):
    """A run could not complete; the message says why and what to do."""


class RunInterrupted(RunError):
    """The run was stopped by Ctrl-C or SIGTERM; its folder is marked incomplete."""

    exit_code = errors.EXIT_INTERRUPTED


class ScenarioRefused(errors.UsageError, RunError):
    """The sim refused the scenario or the run's bounds (length, disk): bad input, nothing ran."""


@dataclass
class RunResult:
    out_dir: Path
    metrics: dict[str, Any]
    report: Path


def binaries(variant: str, build: Path | None = None) -> tuple[Path, Path]:
    """(sim node, FSW node) executables of a variant; BuildNotFoundError names the missing target."""
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}: expected one of {', '.join(VARIANTS)}")
    b = build or build_dir()
    sim = b / "sim" / f"adcs_sim_node_{variant}"
    fsw = b / "fsw" / "app" / f"adcs_fsw_node_{variant}"
    for exe in (sim, fsw):
        if not os.access(exe, os.X_OK):
            raise BuildNotFoundError(f"{exe} missing: build it with 'cmake --build {b} --target {exe.name}'")
    return sim, fsw


FSW_TABLE = fswtable.FILE_NAME  # the resolved FSW table (sim --print-fsw-table): what the flight core runs


def lcm_urls(pid: int | None = None) -> tuple[str, str]:
    """The private LCM URLs of a run launched by process pid (default: this one): sensors and run control, and the
    FSW's answers. Own ports, ttl=0; execute() runs them inside the private network namespace of tools/netns-run
    (a test that injects traffic into a run computes them with this function)."""
    port = 7800 + 2 * ((os.getpid() if pid is None else pid) % 500)
    return f"udpm://239.255.76.67:{port}?ttl=0", f"udpm://239.255.76.67:{port + 1}?ttl=0"


def _first_line(p: subprocess.CompletedProcess[str], scenario: Path) -> str:
    err = p.stderr.strip()
    return err.splitlines()[0] if err else f"{scenario}: invalid scenario (sim exit {p.returncode})"


def prepare_scenario(sim_exe: Path, scenario: Path, out_dir: Path,
                     overrides: list[str] | tuple[str, ...] = (), allow_long_run: bool = False) -> Path:
    """Write out_dir/scenario.resolved.toml (the scenario with the overrides, absolute paths, [meta] source and
    overrides), validate it with the sim (`--print-fsw-table`: the whole scenario, and the FSW table it resolves
    to) and write that table to out_dir/fsw_table.toml; returns the resolved scenario's path. ScenarioRefused (a
    RunError and a UsageError) with the sim loader's message when the sim refuses it (an override is validated
    exactly like the file, and named), also for a run longer than the sim's maximum without allow_long_run."""
    scenario = Path(scenario).resolve()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = (out_dir / scn.RESOLVED_NAME).resolve()
    table = out_dir / FSW_TABLE
    table.unlink(missing_ok=True)
    scn.write(scn.resolve(scenario, overrides), path)
    long_run = ["--allow-long-run"] if allow_long_run else []
    p = subprocess.run([str(sim_exe), str(path), "--print-fsw-table", *long_run], capture_output=True, text=True)
    if p.returncode != 0:
        msg = _first_line(p, path)
        named = [o for o in overrides if f"'{scn.parse_override(o).key}'" in msg]
        raise ScenarioRefused(msg + (f" (set by --set {named[-1]})" if named else ""))
    try:
        doc = tomllib.loads(p.stdout)
    except tomllib.TOMLDecodeError as exc:
        raise RunError(f"{sim_exe.name} {path} --print-fsw-table: not TOML: {exc}") from None
    if not isinstance(doc.get("table"), dict):
        raise RunError(f"{sim_exe.name} {path} --print-fsw-table: no [table] in its output")
    table.write_text(p.stdout)
    return path


def _follow(proc: subprocess.Popen[str], on_progress: Callable[[int, int], None] | None) -> None:
    assert proc.stdout is not None
    for line in proc.stdout:
        parts = line.split()
        if len(parts) == 3 and parts[0] == "progress" and on_progress is not None:
            on_progress(int(parts[1]), int(parts[2]))


class RunTimeout(RunError):
    """The run did not finish within its time limit; its processes were killed."""


def _kill_group(proc: subprocess.Popen[str]) -> None:
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    except ProcessLookupError:
        proc.wait()


def _run_processes(cmd: list[str], out_dir: Path, on_progress: Callable[[int, int], None] | None,
                   timeout_s: float | None = None) -> int:
    """Run cmd in its own session; Ctrl-C, an error or the time limit kills the whole group (no orphan
    processes). RunTimeout when timeout_s passed before the run ended."""
    import threading

    with open(out_dir / "sim_node.log", "w") as err:
        # No preexec_fn (unsafe beside threads: mc runs cases in threads): each node, and launch.py, asks for
        # SIGKILL at its parent's death itself (PR_SET_PDEATHSIG), first thing.
        with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err, text=True, start_new_session=True) as proc:
            timed_out = threading.Event()

            def expire() -> None:
                if proc.poll() is None:
                    timed_out.set()
                    _kill_group(proc)

            timer = threading.Timer(timeout_s, expire) if timeout_s else None
            if timer is not None:
                timer.daemon = True
                timer.start()
            try:
                _follow(proc, on_progress)
                rc = proc.wait()
            except BaseException:
                _kill_group(proc)
                raise
            finally:
                if timer is not None:
                    timer.cancel()
            if timed_out.is_set():
                raise RunTimeout(f"run did not finish within {timeout_s:g} s: killed")
            return rc


LOG_NAMES = ("run.lcmlog", "sim_summary.json", "fsw_summary.json")  # written by the nodes under NAME + rundir.PART


def _sim_failure(rc: int, out_dir: Path, link: str) -> RunError:
    """The error of a sim node that exited rc != 0 (negative: killed by that signal), with its log's last lines."""
    log = out_dir / "sim_node.log"
    tail = log.read_text(errors="replace").strip().splitlines()[-3:] if log.is_file() else []
    why = pil.bridge_error(out_dir) if link == "pil" else None  # e.g. the link to the target was lost
    what = (f"sim node {rundir.exit_text(rc)}" if rc < 0 else
            f"sim node exited {rc} ({SIM_EXIT.get(rc, 'unexpected')})")
    msg = what + (f": {' | '.join(tail)}" if tail else "") + (f" | {why}" if why else "")
    return ScenarioRefused(msg) if rc in SIM_EXIT_USAGE else RunError(msg)


def _read_summary(out_dir: Path) -> dict[str, Any] | None:
    p = out_dir / ("sim_summary.json" + rundir.PART)
    try:
        doc = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def _write_incomplete_report(out_dir: Path, rec: dict[str, Any]) -> None:
    """report.html of a run that did not complete: INCOMPLETE in its title, the status record, no verdict."""
    rows = [(k, "" if rec.get(k) is None else rec[k]) for k in
            ("reason", "steps", "steps_planned", "sim_exit_code", "sim_signal", "started_utc", "ended_utc",
             "scenario", "variant", "link")]
    try:
        report.write_html(out_dir / "report.html",
                          f"ADCS run INCOMPLETE: {rec.get('scenario', out_dir.name)} ({rec.get('variant')}, "
                          f"{rec.get('link')})",
                          [report.Section("INCOMPLETE: no verdict",
                                          text="The run did not complete (run.json): its log and summary, if any, "
                                               "keep their temporary names and no metrics were computed.",
                                          rows=rows)])
    except OSError:
        pass  # the disk that failed the run may refuse the report too; run.json says it all


def execute(scenario: Path, out_dir: Path, variant: str = "f64", link: str = "lcm",
            build: Path | None = None, on_progress: Callable[[int, int], None] | None = None,
            sim_args: list[str] | None = None, overrides: list[str] | tuple[str, ...] = (),
            timeout_s: float | None = None, target: str = pil.DEFAULT_TARGET, pil_port: str | None = None,
            pil_baud: int | None = None, allow_long_run: bool = False) -> Path:
    """Run the closed loop on the resolved scenario (the scenario with `overrides`, "KEY=VALUE" of --set) and
    leave scenario.resolved.toml, fsw_table.toml, run.lcmlog (which starts with the table sent to the FSW and
    its answer), sim_summary.json, (over LCM) the FSW node's fsw_summary.json and run.json in out_dir. target: the
    PIL processor (pil.TARGETS); pil_port, pil_baud: the PIL bridge's --port (a serial device, or "qemu": QEMU's
    UART) and --baud; link "pil" only. allow_long_run: accept more steps than the sim's maximum (1e6).

    The folder is locked for the run (rundir.FolderInUse when another run holds it) and cleared of every earlier
    output first. The nodes write under temporary names, renamed when the run completed; a run that fails, is
    interrupted (RunInterrupted) or times out (RunTimeout) leaves run.json with complete false and its reason,
    an INCOMPLETE report.html and no metrics."""
    if link not in LINKS:
        raise ValueError(f"unknown link {link!r}: expected one of {', '.join(LINKS)}")
    if (pil_port is not None or pil_baud is not None) and link != "pil":
        raise ValueError("a serial port (--port, --baud) is a setting of the pil link only")
    scenario = Path(scenario).resolve()
    if not scenario.is_file():
        raise ScenarioRefused(f"scenario {scenario} does not exist or is not a regular file")
    if link == "pil":
        pil.check_pair(variant, target)  # before anything runs: a one-line error for a pair not built
    elif target != pil.DEFAULT_TARGET:
        raise ValueError(f"--target {target} applies to --link pil only (got --link {link})")
    sim_exe, fsw_exe = binaries(variant, build)
    out_dir = Path(out_dir)
    with rundir.locked(out_dir), errors.sigterm_raises(
            lambda: RunInterrupted("interrupted by SIGTERM: the run is incomplete")):
        rundir.clean(out_dir)
        rec = rundir.start(out_dir, scenario=str(scenario), variant=variant, link=link, overrides=list(overrides))
        rc: int | None = None
        try:
            fsw_extra: list[str] = []
            if link == "pil":  # processor in the loop (docs/pil.md): same LCM launch, the bridge as the FSW node
                fsw_exe, fsw_extra = pil.bridge_command(variant, build or build_dir(), out_dir, target, pil_port,
                                                        pil_baud)
            scenario = prepare_scenario(sim_exe, scenario, out_dir, overrides, allow_long_run)
            extra = list(sim_args or []) + (["--allow-long-run"] if allow_long_run else [])
            if link == "pil":  # the PIL bridge takes the sensors on their own channels (docs/icd.md)
                extra.append("--per-channel")
            part = {n: out_dir / (n + rundir.PART) for n in LOG_NAMES}
            if link == "inproc":
                cmd = [str(sim_exe), str(scenario), "--link", "inproc", "--log", str(part["run.lcmlog"]),
                       "--summary", str(part["sim_summary.json"]), "--progress", *extra]
            else:
                # Private URLs: own ports, ttl=0, inside a private network namespace (tools/netns-run). The FSW
                # answers on a second URL so neither process receives its own multicast echoes (docs/icd.md).
                url, reply_url = lcm_urls()
                cmd = [str(repo_root() / "tools" / "netns-run"), sys.executable, "-m", "adcs_harness.launch",
                       "--url", url, "--reply-url", reply_url, "--fsw", str(fsw_exe), "--sim", str(sim_exe),
                       "--scenario", str(scenario), "--out", str(out_dir)]
                cmd += [f"--sim-arg={a}" for a in extra]  # "=": a value that starts with "--" is not an option
                cmd += [f"--fsw-arg={a}" for a in fsw_extra]
            rc = _run_processes(cmd, out_dir, on_progress, timeout_s)
            if link == "pil":
                pil.add_size(out_dir, build or build_dir(), variant, target)
            summary = _read_summary(out_dir)
            if rc != 0:
                raise _sim_failure(rc, out_dir, link)
            if summary is None:
                raise RunError(f"{out_dir / ('sim_summary.json' + rundir.PART)}: missing or not JSON although the "
                               "sim exited 0: the run is incomplete")
            if summary.get("exit_code", 0) != 0 or summary.get("steps") != summary.get("steps_planned"):
                raise RunError(f"run incomplete: {summary.get('steps')} of {summary.get('steps_planned')} steps "
                               f"(sim exit_code {summary.get('exit_code')})")
            for n, p in part.items():
                if p.exists():
                    os.replace(p, out_dir / n)
        except BaseException as exc:
            if isinstance(exc, KeyboardInterrupt):
                reason = "interrupted (Ctrl-C)"
            elif isinstance(exc, (errors.AdcsError, OSError, ValueError)):
                reason = str(exc)
            else:
                reason = f"{type(exc).__name__}: {exc}"
            summary = _read_summary(out_dir)
            rec = rundir.finish(out_dir, rec, False, " ".join(reason.split()), rc, summary)
            _write_incomplete_report(out_dir, rec)
            if isinstance(exc, KeyboardInterrupt):
                raise RunInterrupted("interrupted (Ctrl-C): the run is incomplete") from None
            raise
        rundir.finish(out_dir, rec, True, rc=rc, summary=summary)
    return out_dir / "run.lcmlog"


def analyse(out_dir: Path, build: Path | None = None) -> RunResult:
    """Decode a run directory's log, write telemetry tables, metrics.json, plots and report.html (each under a
    temporary name, renamed when written). rundir.IncompleteRun (exit 3) for a folder whose run did not complete:
    an incomplete run has no verdict. build: the build tree the run used, named in the report's provenance
    (default: the one `adcs run` finds)."""
    out_dir = Path(out_dir)
    with rundir.locked(out_dir):
        rundir.require_complete(out_dir, "a report")
        return _analyse(out_dir, build)


def _analyse(out_dir: Path, build: Path | None = None) -> RunResult:
    summary = json.loads((out_dir / "sim_summary.json").read_text())
    fsw_path = out_dir / "fsw_summary.json"
    fsw_summary = json.loads(fsw_path.read_text()) if fsw_path.is_file() else None
    tables = telemetry.read_log(out_dir / "run.lcmlog")
    for ch, name in (("ADCS_FSW_TLM", "telemetry.csv"), ("ADCS_TRUTH", "truth.csv")):
        part = out_dir / (name + rundir.PART)
        telemetry.write_csv(tables[ch].last_per_step(), part)
        os.replace(part, out_dir / name)
    s = analysis.series(tables, analysis.run_q_ref(out_dir))
    source, overrides = scn.run_record(out_dir)
    m: dict[str, Any] = {
        "scenario": summary["scenario"],
        "scenario_file": summary["scenario_file"],
        "scenario_source": source if source is not None else summary["scenario_file"],
        "overrides": overrides,
        "variant": summary["variant"],
        "link": summary["link"],
        "steps": summary["steps"],
        "wall_s": summary["wall_s"],
        "steps_per_s": summary["steps_per_s"],
        "retries": summary["retries"],
        "link_drops": summary["link_drops"],
        # steps the FSW answered on another table than the run's (a restarted FSW node) and table re-loads
        "steps_off_table": summary.get("steps_off_table", 0),
        "table_reloads": summary.get("table_reloads", 0),
    }
    m.update(analysis.link_metrics(summary, fsw_summary))  # foreign traffic refused by either side
    m.update(analysis.compute(s))
    m["verdict"] = analysis.verdict(m)
    m.update(pil.metrics(out_dir))  # PIL runs only: instructions per step, stack (pil_stats.json)
    rundir.write_atomic(out_dir / "metrics.json", json.dumps(m, indent=2) + "\n")
    figs = analysis.plot(s, out_dir)
    rep = report.write_report(out_dir, m, figs, analysis.events(s), build=build)
    return RunResult(out_dir, m, rep)


def run_scenario(scenario: Path, out_dir: Path, variant: str = "f64", link: str = "lcm",
                 build: Path | None = None, on_progress: Callable[[int, int], None] | None = None,
                 sim_args: list[str] | None = None, overrides: list[str] | tuple[str, ...] = (),
                 target: str = pil.DEFAULT_TARGET, pil_port: str | None = None,
                 pil_baud: int | None = None, allow_long_run: bool = False) -> RunResult:
    """execute() then analyse(): the whole `adcs run` (overrides: the "KEY=VALUE" of --set, in order; target: the
    PIL processor of --link pil; pil_port, pil_baud: its serial transport; allow_long_run: more steps than the
    sim's maximum), the folder locked throughout."""
    t0 = time.monotonic()
    out_dir = Path(out_dir)
    if sim_args and "--allow-long-run" in sim_args:
        allow_long_run = True
    with rundir.locked(out_dir):
        execute(scenario, out_dir, variant, link, build, on_progress,
                [a for a in (sim_args or []) if a != "--allow-long-run"] or None, overrides, target=target,
                pil_port=pil_port, pil_baud=pil_baud, allow_long_run=allow_long_run)
        res = analyse(out_dir, build)
    res.metrics["harness_wall_s"] = time.monotonic() - t0
    return res


def replay(out_dir: Path, variant: str | None = None, build: Path | None = None) -> dict[str, Any]:
    """Feed a run's recorded table and sensor channels into the in-process core of a variant (default: the
    run's) and diff its outputs against the recorded ones; writes out_dir/replay_<variant>.json (with
    tables_loaded / tables_refused: the ADCS_FSW_TABLE messages of the log the core activated or refused). Of an
    incomplete run (run.json) it replays the partial log (run.lcmlog.part) and says so: a line on stderr and
    run_complete false, incomplete_reason in the result."""
    out_dir = Path(out_dir)
    rec = rundir.status(out_dir)
    complete = rec is None or bool(rec.get("complete"))
    suffix = "" if complete else rundir.PART
    if not complete and not (out_dir / ("run.lcmlog" + suffix)).is_file():
        suffix = ""  # a partial log renamed by hand
    spath = out_dir / ("sim_summary.json" + suffix)
    if not spath.is_file() or not (out_dir / ("run.lcmlog" + suffix)).is_file():
        if rec is None:  # nothing of a run here: the folder named is wrong
            raise rundir.NotARunFolder(f"{out_dir}: no log to replay (run.lcmlog, sim_summary.json): not a run "
                                       "folder")
        why = "" if complete else f"; the run is INCOMPLETE: {rec.get('reason')}"
        raise rundir.IncompleteRun(f"{out_dir}: no log to replay (run.lcmlog, sim_summary.json){why}")
    try:
        summary = json.loads(spath.read_text())
    except ValueError as exc:
        raise rundir.IncompleteRun(f"{spath}: not JSON ({exc}): the run is incomplete, nothing to replay") from None
    if not complete:
        print(f"adcs replay: {out_dir}: INCOMPLETE run ({(rec or {}).get('reason')}): replaying its partial log "
              f"run.lcmlog{suffix} ({summary.get('steps')} of {summary.get('steps_planned')} steps)", file=sys.stderr)
    v = variant or summary["variant"]
    if v not in VARIANTS:
        raise ValueError(f"unknown variant {v!r}: expected one of {', '.join(VARIANTS)}")
    b = build or build_dir()
    exe = b / "fsw" / "app" / f"adcs_replay_{v}"
    if not os.access(exe, os.X_OK):
        raise BuildNotFoundError(f"{exe} missing: build it with 'cmake --build {b} --target {exe.name}'")
    p = subprocess.run([str(exe), str(out_dir / ("run.lcmlog" + suffix))], capture_output=True, text=True)
    if p.returncode not in (0, 1):
        raise RunError(f"replay failed ({rundir.exit_text(p.returncode)}): {' '.join(p.stderr.split())}")
    res: dict[str, Any] = json.loads(p.stdout)
    res["recorded_variant"] = summary["variant"]
    res["run_complete"] = complete
    if not complete:
        res["incomplete_reason"] = (rec or {}).get("reason")
    rundir.write_atomic(out_dir / f"replay_{v}.json", json.dumps(res, indent=2) + "\n")
    return res
