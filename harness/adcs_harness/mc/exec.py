"""Run a Monte Carlo campaign: generate the cases, run them on Dask (an embedded LocalCluster, or an existing
cluster given by its scheduler address) or a plain process pool, record each row as it finishes, and write the
statistics and the report (docs/montecarlo.md).

Results survive faults: every finished (case, variant) is appended to DIR/cases.jsonl (one JSON row per line,
flushed and fsynced) before the next is counted, so a campaign that is killed loses nothing it had finished; a
restart with the same DIR skips what is there (the stored campaign must be the same one). DIR/cases.parquet,
DIR/traces.parquet, DIR/summary.json and DIR/report.html are written from the journal at the end, each under a
temporary name and renamed when complete. DIR is locked by the campaign using it.
"""

from __future__ import annotations

import fcntl
import json
import os
import platform
import subprocess
import sys
import time
import tomllib
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from .. import __version__
from ..errors import UsageError
from ..paths import build_dir, repo_root
from . import campaign as cmp
from . import cases as cs
from .run import Job, document_text, finite_or_none, run_job

JOURNAL = "cases.jsonl"
EXECUTORS = ("dask", "pool")


class McError(UsageError, RuntimeError):
    """The campaign cannot start or continue (the message says why and what to do): a folder in use or holding
    another campaign, a scenario the sim refuses, a rerun of a case that is not there; adcs exits 2."""


@dataclass
class Options:
    out: Path
    variants: tuple[str, ...] = ("f64",)
    link: str = "inproc"
    workers: int | None = None          # local workers (default: the cores)
    scheduler: str | None = None        # tcp://HOST:PORT of an existing Dask cluster
    executor: str = "dask"              # "pool": a plain ProcessPoolExecutor (the benchmark's baseline)
    timeout_s: float | None = None      # per case; a case over it is killed, retried once, then failed
    build: Path | None = None
    progress: bool = True
    requirement: tuple[float, float] = (0.99, 0.95)  # (reliability, confidence) the summary speaks to
    extra_provenance: dict[str, Any] = field(default_factory=dict)


def provenance(build: Path) -> dict[str, Any]:
    """Where the numbers come from: revision (and whether the tree had changes), build (type, C compiler), host,
    date; git and the build tree read by adcs_harness.evidence.provenance (the one provenance of the harness)."""
    from ..evidence import provenance as prov

    g = prov.git_state(repo_root())
    b = prov.build_tree(build)
    return {"git_revision": g.get("git_revision") or "unknown", "dirty": bool(g.get("dirty")),
            "build": str(build), "build_type": b["build_type"],
            "c_compiler": " ".join(x for x in (b["c_compiler_id"], b["c_compiler_version"]) if x) or None,
            "host": platform.node(), "python": platform.python_version(),
            "harness": __version__, "date": datetime.now(timezone.utc).isoformat(timespec="seconds")}


@contextmanager
def locked(out: Path) -> Iterator[None]:
    """Hold DIR/.lock for the campaign's lifetime: a second campaign on the same folder is refused at once."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / ".lock", "w") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise McError(f"{out} is in use by another campaign (its .lock is held): wait for it or use another --out") from None
        yield


def nominal_table(sim_exe: Path, scenario: Path) -> dict[str, Any]:
    """The FSW table the nominal scenario resolves to (what every case's FSW keeps unless an fsw.* key is
    dispersed)."""
    p = subprocess.run([str(sim_exe), str(scenario), "--print-fsw-table"], capture_output=True, text=True)
    if p.returncode != 0:
        raise McError(p.stderr.strip().splitlines()[0] if p.stderr.strip() else f"{scenario}: sim exit {p.returncode}")
    return tomllib.loads(p.stdout)["table"]


def _identity(c: cmp.Campaign, opts: Options) -> dict[str, Any]:
    return {"campaign_file": str(c.path), "campaign_text": c.path.read_text(), "scenario": str(c.scenario),
            "scenario_text": c.scenario.read_text(), "cases": c.cases, "seed": c.seed,
            "variants": list(opts.variants), "link": opts.link}


def _check_same_campaign(out: Path, ident: dict[str, Any]) -> None:
    path = out / "campaign.json"
    if not path.is_file():
        return
    old = json.loads(path.read_text())
    diff = [k for k in ident if old.get("identity", {}).get(k) != ident[k]]
    if diff:
        raise McError(f"{out} holds another campaign (it differs in {', '.join(diff)}): use another --out, or delete "
                      f"{out / JOURNAL} to start over")


def read_journal(out: Path) -> list[dict[str, Any]]:
    """Rows recorded so far; a torn last line (a kill in the middle of a write) is dropped, not mixed in."""
    path = out / JOURNAL
    if not path.is_file():
        return []
    rows = []
    for line in path.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return rows


class Journal:
    """Append-only rows, one JSON object per line. A torn last line (a kill in the middle of a write) is cut off
    before anything is appended, so it can never glue itself to the next row."""

    def __init__(self, out: Path) -> None:
        path = out / JOURNAL
        if path.is_file():
            data = path.read_bytes()
            if data and not data.endswith(b"\n"):
                with open(path, "r+b") as f:
                    f.truncate(data.rfind(b"\n") + 1)
        self.f = open(path, "a")

    def append(self, row: dict[str, Any]) -> None:
        self.f.write(json.dumps({k: finite_or_none(v) for k, v in row.items()}) + "\n")
        self.f.flush()
        os.fsync(self.f.fileno())

    def close(self) -> None:
        self.f.close()


def jobs_for(c: cmp.Campaign, opts: Options, nominal: dict[str, Any], done: set[tuple[int, str]],
             build: Path) -> list[Job]:
    jobs = []
    for k in range(c.cases):
        todo = [v for v in opts.variants if (k, v) not in done]
        if not todo:
            continue
        case = cs.make_case(c, k, nominal)
        doc = document_text(cs.case_document(c, case, nominal))
        for v in todo:
            jobs.append(Job(case, v, opts.link, str(build), doc, nominal, opts.timeout_s))
    return jobs


def _executor(opts: Options) -> tuple[Callable[[list[Job]], Iterable[dict[str, Any]]], Callable[[], None]]:
    """(submit all jobs and yield rows as they finish, shut down)."""
    workers = opts.workers or os.cpu_count() or 1
    if opts.executor == "pool":
        from concurrent.futures import ProcessPoolExecutor, as_completed

        pool = ProcessPoolExecutor(workers)

        def run_pool(jobs: list[Job]) -> Iterable[dict[str, Any]]:
            for fut in as_completed([pool.submit(run_job, j) for j in jobs]):
                yield fut.result()
        return run_pool, lambda: pool.shutdown(cancel_futures=True)
    from distributed import Client, LocalCluster, as_completed as dask_completed

    cluster = None
    if opts.scheduler:
        client = Client(opts.scheduler, timeout="20s")
    else:
        import dask

        # The nanny starts each worker with MALLOC_TRIM_THRESHOLD_=65536, which also turns off glibc's dynamic mmap
        # threshold: every large array a case decodes is then mmap'ed and unmapped again (8x the page faults,
        # +35 % CPU per case, measured). The campaign's workers are short-lived; keep the other variables.
        environ = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ").items()
                   if k != "MALLOC_TRIM_THRESHOLD_"}
        with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)

    def run_dask(jobs: list[Job]) -> Iterable[dict[str, Any]]:
        # retries=1: a worker lost in the middle of a case (killed, out of memory) gets its case run again elsewhere;
        # a case that crashes or hangs is retried by run_job itself.
        futures = client.map(run_job, jobs, pure=False, retries=1)
        done = dask_completed(futures)
        del futures  # only as_completed holds them: a result is released from its worker once taken
        for fut in done:
            row = fut.result()
            fut.release()
            yield row

    def close() -> None:
        client.close()
        if cluster is not None:
            cluster.close()
    return run_dask, close


def run_campaign(campaign_path: Path, opts: Options, *, cases: int | None = None,
                 seed: int | None = None) -> dict[str, Any]:
    """Run (or resume) a campaign into opts.out; returns the summary (also in DIR/summary.json)."""
    if opts.executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}")
    c = cmp.load(campaign_path, cases=cases, seed=seed)
    build = opts.build or build_dir()
    from .. import runner

    for v in opts.variants:
        runner.binaries(v, build)  # BuildNotFoundError names a missing executable before anything runs
    sim_exe, _ = runner.binaries(opts.variants[0], build)
    with locked(opts.out):
        ident = _identity(c, opts)
        _check_same_campaign(opts.out, ident)
        nominal = nominal_table(sim_exe, c.scenario)
        # Case 0 is generated and validated by the sim before anything runs: a dispersion the loader refuses
        # (a key it does not know, a value out of range) is reported with the file and key, not 500 times.
        probe = cs.make_case(c, 0, nominal)
        _validate_document(sim_exe, opts.out, document_text(cs.case_document(c, probe, nominal)))
        prov = {**provenance(build), **opts.extra_provenance}
        (opts.out / "campaign.json").write_text(json.dumps({"identity": ident, "provenance": prov,
                                                            "nominal_table": nominal}, indent=2) + "\n")
        rows = read_journal(opts.out)
        done = {(int(r["case"]), str(r["variant"])) for r in rows}
        jobs = jobs_for(c, opts, nominal, done, build)
        total = c.cases * len(opts.variants)
        t0 = time.monotonic()
        if jobs:
            _run_jobs(jobs, opts, rows, total)
        wall = time.monotonic() - t0
        from .results import finish

        return finish(opts.out, c, opts, rows, nominal, prov, wall)


def _validate_document(sim_exe: Path, out: Path, text: str) -> None:
    probe = out / ".case0.toml"
    probe.write_text(text)
    try:
        p = subprocess.run([str(sim_exe), str(probe), "--print-fsw-table"], capture_output=True, text=True)
        if p.returncode != 0:
            first = p.stderr.strip().splitlines()[0] if p.stderr.strip() else f"sim exit {p.returncode}"
            raise McError(f"case 0 of the campaign is refused by the sim: {first}")
    finally:
        probe.unlink(missing_ok=True)


def _run_jobs(jobs: list[Job], opts: Options, rows: list[dict[str, Any]], total: int) -> None:
    from tqdm import tqdm

    journal = Journal(opts.out)
    submit, close = _executor(opts)
    passed = sum(1 for r in rows if r.get("passed"))
    bar = tqdm(total=total, initial=total - len(jobs), unit="case", desc="campaign", disable=not opts.progress,
               file=sys.stderr, dynamic_ncols=True)
    bar.set_postfix(passed=passed)
    try:
        for row in submit(jobs):
            journal.append(row)
            rows.append(row)
            passed += 1 if row.get("passed") else 0
            bar.update(1)
            bar.set_postfix(passed=passed, failed_runs=sum(1 for r in rows if r.get("status") != "ok"))
    finally:
        bar.close()
        journal.close()
        close()
