"""The review package (`adcs review`, docs/review.md): every piece of evidence, its provenance and its gates.

Evidence files live in one folder (default build/evidence). A file that is missing, or older than the commit
of the current revision, is produced again first: by its tool (tools/coverage, tools/fuzz, tools/static_check,
tools/complexity, tools/trace) or, for memory, PIL and regression figures, by this module. A producer that
does not exist, fails to write its file or writes a malformed one is recorded as such, and its gates fail:
missing evidence is never a pass. The package is DIR/review.json and a self-contained DIR/index.html.
"""

from __future__ import annotations

import base64
import io
import json
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..paths import repo_root
from . import provenance
from .mdtable import table_after

EXIT_PASS, EXIT_GATE_FAILED, EXIT_USAGE, EXIT_EVIDENCE = 0, 1, 2, 3
VARIANTS = ("f64", "f32", "fix")
STACK_BUDGET_B = 1024
STATE_BUDGET_B = 4096
PIL_INSTRUCTION_BUDGET = 3000


class EvidenceError(ValueError):
    """An evidence file does not hold what its format says; the message names the file and the key."""


@dataclass
class Producer:
    name: str
    file: str
    tool: str | None  # a script under tools/, or None: produced by this module
    args: tuple[str, ...] = ()


def producers(fuzz_seconds: float) -> list[Producer]:
    return [
        Producer("coverage", "coverage.json", "coverage"),
        Producer("fuzz", "fuzz.json", "fuzz", ("--seconds", f"{fuzz_seconds:g}")),
        Producer("misra", "misra.json", "static_check"),
        Producer("complexity", "complexity.json", "complexity"),
        Producer("requirements", "requirements.json", "trace"),
        Producer("pil", "pil.json", None),  # before memory: the target's figures come from the PIL run
        Producer("memory", "memory.json", None),
        Producer("regression", "regression.json", None),
    ]


# ----------------------------------------------------------------------------------------------------------
# reading and checking the evidence formats

def _load(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise EvidenceError(f"{path.name}: not valid JSON ({exc})") from exc


def _num(doc: Any, key: str, where: str) -> float:
    if not isinstance(doc, dict) or key not in doc:
        raise EvidenceError(f"{where}: key '{key}' missing")
    v = doc[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise EvidenceError(f"{where}: '{key}' is {v!r}, not a number")
    return float(v) if isinstance(v, float) else v


def read_coverage(doc: Any) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    if not isinstance(doc, dict) or not isinstance(doc.get("gates"), dict):
        raise EvidenceError("coverage.json: 'gates' missing (an object line/branch/mcdc)")
    th = {k: _num(doc["gates"], k, "coverage.json gates") for k in ("line", "branch", "mcdc")}
    out, gates = {}, []
    for v in VARIANTS:
        if v not in doc:
            raise EvidenceError(f"coverage.json: variant '{v}' missing")
        out[v] = {k: _num(doc[v], k, f"coverage.json {v}") for k in ("line", "branch", "mcdc")}
        gates += [_gate(f"coverage {v} {k} [%]", out[v][k], th[k], out[v][k] >= th[k], ">=") for k in th]
    return out, gates


def coverage_detail(doc: Any) -> dict[str, Any]:
    """Per variant, the functions of fsw/src below full MC/DC and every condition without an independence pair
    (file, line, function, condition, what is missing), from coverage.json's per-function records."""
    out: dict[str, Any] = {}
    for v in VARIANTS:
        funcs = doc.get(v, {}).get("functions", []) if isinstance(doc, dict) else []
        rows, conds = [], []
        for f in funcs if isinstance(funcs, list) else []:
            if not isinstance(f, dict):
                continue
            mcdc = f.get("mcdc")
            if isinstance(mcdc, (int, float)) and mcdc < 100.0:
                rows.append({k: f.get(k) for k in ("file", "function", "mcdc", "conditions")})
            for c in f.get("uncovered_conditions") or []:
                conds.append({"file": f.get("file"), "function": f.get("function"), **c})
        out[v] = {"functions_below_full_mcdc": rows, "uncovered_conditions": conds}
    return out


def read_fuzz(doc: Any) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    if not isinstance(doc, list) or not doc:
        raise EvidenceError("fuzz.json: expected a non-empty list of fuzz targets")
    out, gates = [], []
    for i, t in enumerate(doc):
        if not isinstance(t, dict) or not isinstance(t.get("target"), str):
            raise EvidenceError(f"fuzz.json[{i}]: 'target' missing")
        row = {"target": t["target"], **{k: _num(t, k, f"fuzz.json {t['target']}")
                                           for k in ("execs", "crashes", "seconds")}}
        for k in ("corpus", "regressions", "regressions_pass"):
            if k in t:
                row[k] = t[k]
        out.append(row)
        gates.append(_gate(f"fuzz {t['target']} crashes", row["crashes"], 0, row["crashes"] == 0, "=="))
        if "regressions_pass" in t:
            gates.append(_gate(f"fuzz {t['target']} regression corpus replays", bool(t["regressions_pass"]), True,
                               t["regressions_pass"] is True, "=="))
    return out, gates


def read_misra(doc: Any) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    out = {k: _num(doc, k, "misra.json") for k in ("findings_unsuppressed", "findings_covered_by_deviations")}
    devs = doc.get("deviations")
    if not isinstance(devs, list):
        raise EvidenceError("misra.json: 'deviations' missing (a list)")
    undocumented = 0
    for i, d in enumerate(devs):
        where = f"misra.json deviations[{i}]"
        n, documented = _num(d, "count", where), _num(d, "documented_count", where)
        undocumented += max(0, int(n - documented))
    out["deviations"] = devs
    if "cppcheck" in doc:
        out["cppcheck"] = doc["cppcheck"]
    gates = [_gate("MISRA findings not covered by a deviation", out["findings_unsuppressed"], 0,
                   out["findings_unsuppressed"] == 0, "=="),
             _gate("MISRA deviation findings not documented", undocumented, 0, undocumented == 0, "==")]
    return out, gates


def read_requirements(doc: Any) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    out = {k: int(_num(doc, k, "requirements.json")) for k in ("total", "traced", "passing")}
    for k in ("untraced_requirements", "failing_requirements", "tests_without_requirement", "unknown_ids"):
        if not isinstance(doc.get(k), list):
            raise EvidenceError(f"requirements.json: '{k}' missing (a list)")
        out[k] = doc[k]
    out["matrix"] = doc.get("matrix", [])
    gates = [_gate("requirements traced to a test case", out["traced"], out["total"],
                   out["traced"] == out["total"], "=="),
             _gate("requirements with a passing test", out["passing"], out["total"],
                   out["passing"] == out["total"], "=="),
             _gate("test cases naming no requirement", len(out["tests_without_requirement"]), 0,
                   not out["tests_without_requirement"], "=="),
             _gate("unknown requirement IDs in tags", len(out["unknown_ids"]), 0, not out["unknown_ids"], "==")]
    return out, gates


def read_complexity(doc: Any) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    out = {k: int(_num(doc, k, "complexity.json")) for k in ("max_ccn", "functions_over_15", "justified")}
    for k in ("tool", "threshold"):
        if k in doc:
            out[k] = doc[k]
    unjustified = out["functions_over_15"] - out["justified"]
    return out, [_gate("functions over CCN 15 without a justification", unjustified, 0, unjustified <= 0, "<=")]


def read_memory(doc: Any) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    if not isinstance(doc, dict) or not doc:
        raise EvidenceError("memory.json: expected {variant: {target: {stack, ram, flash}}}")
    gates = []
    for v, targets in doc.items():
        if v.startswith("_"):
            continue
        if not isinstance(targets, dict):
            raise EvidenceError(f"memory.json {v}: expected {{target: {{stack, ram, flash}}}}")
        for t, m in targets.items():
            where = f"memory.json {v} {t}"
            if not isinstance(m, dict) or not all(k in m for k in ("stack", "ram", "flash")):
                raise EvidenceError(f"{where}: keys stack, ram, flash required")
            if m["stack"] is None:
                gates.append(_gate(f"stack of one step, {v} {t} [B]", None, STACK_BUDGET_B, False, "<="))
            else:
                st = _num(m, "stack", where)
                gates.append(_gate(f"stack of one step, {v} {t} [B]", st, STACK_BUDGET_B, st <= STACK_BUDGET_B, "<="))
            if "state" in m:
                if m["state"] is None:
                    gates.append(_gate(f"FSW state, {v} {t} [B]", None, STATE_BUDGET_B, False, "<="))
                else:
                    s = _num(m, "state", where)
                    gates.append(_gate(f"FSW state, {v} {t} [B]", s, STATE_BUDGET_B, s <= STATE_BUDGET_B, "<="))
            if "heap" in m:
                gates.append(_gate(f"heap references, {v} {t}", m["heap"], "none", m["heap"] == "none", "=="))
    return doc, gates


def read_pil(doc: Any) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    ins = doc.get("instructions_per_step") if isinstance(doc, dict) else None
    if not isinstance(ins, dict):
        raise EvidenceError("pil.json: 'instructions_per_step' missing (min, median, max)")
    mx = _num(ins, "max", "pil.json instructions_per_step")
    gates = [_gate("PIL instructions per EKF + PD step, max (f32, Cortex-M4F)", mx, PIL_INSTRUCTION_BUDGET,
                   mx <= PIL_INSTRUCTION_BUDGET, "<=")]
    if "identical_to_host" in doc:
        gates.append(_gate("PIL outputs bit-identical to the host f32 core", doc["identical_to_host"], True,
                           doc["identical_to_host"] is True, "=="))
    gates += _pil_target_gates(doc)
    return doc, gates


def _pil_target_gates(doc: dict[str, Any]) -> list[dict[str, Any]]:
    """The per-target budgets of tools/pil_budget (docs/pil.md): the fix ratios, the M4F median, stack and state of
    every image, and the fix core on the Cortex-M3 bit-identical to the host fix core."""
    from .. import pil_budget

    targets = doc.get("targets")
    if not isinstance(targets, dict) or not targets:
        raise EvidenceError("pil.json: 'targets' missing (per-image figures of tools/pil_budget)")
    for k, t in targets.items():
        where = f"pil.json targets.{k}"
        if not isinstance(t, dict) or not isinstance(t.get("instructions_per_step"), dict):
            raise EvidenceError(f"{where}: 'instructions_per_step' missing")
        _num(t["instructions_per_step"], "median", f"{where}.instructions_per_step")
        for key in ("stack_worst_bytes", "state_bytes"):
            if t.get(key) is not None:
                _num(t, key, where)
    _, rows = pil_budget.goals(targets)  # the benchmark's own goals, one definition
    gates = [_gate(f"PIL {r['name']}", r["value"], r["threshold"], r["met"], r["op"]) for r in rows]
    fix = targets.get("fix_cortex-m3")
    if fix is not None:
        same = fix.get("identical_to_host")
        gates.append(_gate("PIL outputs bit-identical to the host fix core, fix_cortex-m3", same, True, same is True,
                           "=="))
    return gates


def read_regression(doc: Any) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    if not isinstance(doc, dict) or not isinstance(doc.get("moved"), list):
        raise EvidenceError("regression.json: 'moved' missing (the metrics beyond their golden tolerance)")
    n = len(doc["moved"])
    gates = [_gate("regression: metrics moved from tests/golden/regress.json", n, 0, n == 0, "==")]
    if isinstance(doc.get("accuracy_shortfalls"), list):
        k = len(doc["accuracy_shortfalls"])
        gates.append(_gate("regression: f32 / fix meet the requirement where f64 does, band <= 1.5 x f64", k, 0,
                           k == 0, "=="))
    return doc, gates


def read_montecarlo(doc: Any) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The headline of an `adcs mc` summary.json: its "overall" statistics (all variants' runs), with the
    campaign's variants and per-variant pass rates when present (docs/montecarlo.md)."""
    keep = ("cases", "completed", "failed_runs", "passed", "pass_rate", "pass_rate_ci95")
    raw = doc
    head = doc.get("overall", doc) if isinstance(doc, dict) else None
    if not isinstance(head, dict) or "pass_rate" not in head:
        raise EvidenceError("summary.json (Monte Carlo): 'pass_rate' missing")
    out: dict[str, Any] = {k: head.get(k) for k in keep}
    variants = doc.get("variants") if isinstance(doc.get("variants"), dict) else {}
    if variants:
        out["variants"] = {v: {k: d.get(k) for k in ("pass_rate", "pass_rate_ci95")} for v, d in variants.items()
                           if isinstance(d, dict)}
    if isinstance(doc.get("campaign"), dict):
        camp = doc["campaign"]
        out["campaign"] = {k: camp.get(k) for k in ("file", "scenario", "seed", "cases") if k in camp}
    doc = head
    failed = doc.get("failed_runs", 0)
    failed_n = len(failed) if isinstance(failed, list) else int(failed or 0)
    gates = [_gate("Monte Carlo cases that could not run", failed_n, 0, failed_n == 0, "==")]
    cmp_doc = raw.get("variant_comparison") if isinstance(raw, dict) else None
    if isinstance(cmp_doc, dict) and isinstance(cmp_doc.get("variants"), dict):
        ref = cmp_doc.get("reference", "f64")
        out["variant_comparison"] = {}
        for v, c in cmp_doc["variants"].items():
            lost = len(c.get("requirement_lost", []))
            gates.append(_gate(f"Monte Carlo: {v} meets the requirement in every case {ref} meets it", lost, 0,
                               lost == 0, "=="))
            br = c.get("band_ratio")
            if isinstance(br, dict) and br.get("max") is not None:
                mx = float(br["max"])
                gates.append(_gate(f"Monte Carlo: {v} / {ref} steady-state band, worst case", mx, br["limit"],
                                   mx <= float(br["limit"]), "<="))
            out["variant_comparison"][v] = {"requirement_lost": c.get("requirement_lost", []), "band_ratio": br}
    return out, gates


READERS: dict[str, Callable[[Any], tuple[Any, list[dict[str, Any]]]]] = {
    "coverage": read_coverage, "fuzz": read_fuzz, "misra": read_misra, "requirements": read_requirements,
    "complexity": read_complexity, "memory": read_memory, "pil": read_pil, "regression": read_regression,
}


def _gate(name: str, value: Any, threshold: Any, ok: bool, op: str) -> dict[str, Any]:
    return {"name": name, "value": value, "threshold": threshold, "op": op, "pass": bool(ok)}


# ----------------------------------------------------------------------------------------------------------
# producers run by this module

def _bench_build(root: Path, build: Path | None) -> Path:
    """The optimised tree when its benchmarks are built (stack figures of a Debug build mean little), else --build,
    else build/dev."""
    for b in (root / "build" / "release", build, root / "build" / "dev"):
        if b is not None and (b / "CTestTestfile.cmake").is_file() and (b / "fsw" / "adcs_bench_fsw_f64").is_file():
            return b
    raise EvidenceError("no build tree with the benchmarks adcs_bench_fsw_<variant> (build/release or build/dev)")


def produce_memory(root: Path, build: Path | None, work: Path) -> dict[str, Any]:
    """Host figures from the bench ctest entries (stack bound of the call graph, sizeof state, nm heap check),
    the Cortex-M4F figures from the PIL image and its run (pil.json)."""
    b = _bench_build(root, build)
    r = subprocess.run(["ctest", "--test-dir", str(b), "-R", "^adcs_bench_fsw_", "-V"], capture_output=True,
                       text=True, check=False)
    log = r.stdout + r.stderr
    (work / "memory_bench.log").write_text(log, encoding="utf-8")
    out: dict[str, Any] = {"_build": str(b)}
    for v in VARIANTS:
        stack = re.search(rf"\[stack\] {v} adcs_fsw_step deepest call path (\d+) B", log)
        state = re.search(rf"\[bench\] {v} sizeof\(adcs_fsw_state_t\) = (\d+) B", log)
        heap = re.search(rf"\[heap\] {v} (OK|FAIL)", log)
        lib = b / "fsw" / f"libadcs_fsw_{v}.a"
        if not (stack or state or heap):
            continue
        out[v] = {"host": {"stack": int(stack.group(1)) if stack else None,
                           "state": int(state.group(1)) if state else None,
                           "ram": int(state.group(1)) if state else None,
                           "flash": _text_size(lib),
                           "heap": ("none" if heap.group(1) == "OK" else "referenced") if heap else None}}
    if len([v for v in VARIANTS if v in out]) == 0:
        raise EvidenceError(f"no bench figures from ctest -R ^adcs_bench_fsw_ in {b} (see memory_bench.log)")
    pil = work / "pil.json"
    if pil.is_file():
        p = json.loads(pil.read_text(encoding="utf-8"))
        size = p.get("size") or {}
        out.setdefault("f32", {})["m4f"] = {"stack": p.get("stack_worst_bytes"), "ram": size.get("static_ram"),
                                            "flash": size.get("flash")}
    return out


def _text_size(lib: Path) -> int | None:
    """Code + initialised data of a host library (binutils size, totals)."""
    if not lib.is_file() or shutil.which("size") is None:
        return None
    r = subprocess.run(["size", "-t", str(lib)], capture_output=True, text=True, check=False)
    for line in r.stdout.splitlines():
        if "(TOTALS)" in line:
            text, data = line.split()[:2]
            return int(text) + int(data)
    return None


def produce_pil(root: Path, build: Path | None, work: Path) -> dict[str, Any]:
    """The budgets benchmark (tools/pil_budget): every PIL image (f32 on the Cortex-M4F; fix, f32 and f64 soft-float
    on the Cortex-M3) closed loop on the short EKF + PD scenario and a MEKF scenario, with the replay of each EKF
    run through the host core; the f32 Cortex-M4F figures also under the keys of a single run."""
    from .. import pil_budget

    out = work / "pil_runs"
    if out.exists():
        shutil.rmtree(out)
    return pil_budget.run(out, build)


def produce_regression(root: Path, build: Path | None, work: Path) -> dict[str, Any]:
    """`adcs regress` without --update: every golden scenario and variant in process, the metrics that moved."""
    from .. import regress, runner

    golden = json.loads(regress.golden_path().read_text(encoding="utf-8"))
    scenarios = tuple(golden["scenarios"])
    t = regress.table(scenarios, runner.VARIANTS, build, work / "regress_runs")
    moved = regress.check(t, golden)
    (work / "regress.json").write_text(json.dumps(t, indent=1) + "\n", encoding="utf-8")
    met = {s: {v: t["scenarios"][s][v].get("requirement_met") for v in t["scenarios"][s]} for s in t["scenarios"]}
    return {"golden": "tests/golden/regress.json", "scenarios": list(scenarios), "variants": list(runner.VARIANTS),
            "moved": moved, "requirement_met": met, "accuracy_shortfalls": regress.accuracy(t),
            "band_ratio_f64": {s: {v: t["scenarios"][s][v].get("band_ratio_f64") for v in t["scenarios"][s]}
                               for s in t["scenarios"]}}


INTERNAL: dict[str, Callable[[Path, Path | None, Path], dict[str, Any]]] = {
    "pil": produce_pil, "memory": produce_memory, "regression": produce_regression,
}


# ----------------------------------------------------------------------------------------------------------
# the review

def _stale(path: Path, commit_time: int | None) -> bool:
    return commit_time is not None and path.stat().st_mtime < commit_time


def _run_tool(p: Producer, root: Path, tools: Path, evidence: Path, logs: Path) -> dict[str, Any]:
    exe = tools / p.tool if p.tool else None
    rec: dict[str, Any] = {"command": None, "returncode": None, "seconds": None}
    if exe is None or not exe.is_file():
        return {**rec, "status": "missing", "message": f"producer tools/{p.tool} does not exist"}
    cmd = [str(exe), *p.args]
    if p.name == "requirements":
        cmd += ["--out", str(evidence)]
    t0 = time.monotonic()
    r = subprocess.run(cmd, cwd=root, capture_output=True, text=True, check=False)
    rec.update(command=" ".join([f"tools/{p.tool}", *cmd[1:]]), returncode=r.returncode,
               seconds=round(time.monotonic() - t0, 1))
    (logs / f"{p.name}.log").write_text(r.stdout + r.stderr, encoding="utf-8")
    default = root / "build" / "evidence" / p.file
    target = evidence / p.file
    if (default.is_file() and default.resolve() != target.resolve()
            and (not target.is_file() or default.stat().st_mtime > target.stat().st_mtime)):
        shutil.copy2(default, target)  # the tool writes build/evidence; the review reads another folder
    return {**rec, "status": "ran"}


def review(out: Path, evidence: Path, *, root: Path | None = None, tools: Path | None = None,
           build: Path | None = None, fuzz_seconds: float = 20.0, mc: Path | None = None,
           run_producers: bool = True, log: Callable[[str], None] = lambda s: None,
           requirements_doc: Path | None = None) -> dict[str, Any]:
    """Gather (and produce what is missing or stale), check the gates, write review.json and index.html. The open
    non-compliances come from requirements_doc (default: the tree's docs/requirements.md)."""
    root = root or repo_root()
    tools = tools or root / "tools"
    t_start = time.monotonic()
    out.mkdir(parents=True, exist_ok=True)
    evidence.mkdir(parents=True, exist_ok=True)
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    prov = provenance.collect(root)
    commit_time = prov.get("commit_time")
    sections: dict[str, Any] = {}
    gates: list[dict[str, Any]] = []
    records: list[dict[str, Any]] = []
    for p in producers(fuzz_seconds):
        path = evidence / p.file
        rec: dict[str, Any] = {"name": p.name, "file": p.file}
        newer_pil = (p.name == "memory" and path.is_file() and (evidence / "pil.json").is_file()
                     and (evidence / "pil.json").stat().st_mtime > path.stat().st_mtime)  # target figures
        if path.is_file() and not _stale(path, commit_time) and not (newer_pil and run_producers):
            rec["status"] = "present"
        elif not run_producers:
            rec.update(status="missing" if not path.is_file() else "stale",
                       message="not produced (--no-run)" if not path.is_file() else
                       "older than the current revision's commit (--no-run)")
        elif p.tool is not None:
            log(f"review: producing {p.file} with tools/{p.tool} ...")
            rec.update(_run_tool(p, root, tools, evidence, logs))
        else:
            log(f"review: producing {p.file} ...")
            t0 = time.monotonic()
            saved = os.environ.get("ADCS_BUILD_DIR")
            if build is not None:  # the harness finds its build tree (and LCM bindings) through this variable
                os.environ["ADCS_BUILD_DIR"] = str(build.resolve())
            try:
                doc = INTERNAL[p.name](root, build, evidence)
                path.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
                rec.update(status="ran", seconds=round(time.monotonic() - t0, 1))
            except Exception as exc:  # a producer's failure is evidence too: recorded, gate fails
                rec.update(status="failed", message=f"{type(exc).__name__}: {exc}",
                           seconds=round(time.monotonic() - t0, 1))
            finally:
                if saved is None:
                    os.environ.pop("ADCS_BUILD_DIR", None)
                else:
                    os.environ["ADCS_BUILD_DIR"] = saved
        if rec["status"] in ("present", "ran"):
            if rec["status"] == "ran" and path.is_file() and _stale(path, commit_time):
                rec.update(status="failed", message=f"the producer left {p.file} older than the revision's commit")
            elif not path.is_file():
                rec.update(status="failed", message=rec.get("message") or f"the producer wrote no {p.file}")
            else:
                try:
                    sections[p.name], g = READERS[p.name](_load(path))
                    gates += g
                except EvidenceError as exc:
                    rec.update(status="malformed", message=str(exc))
        if rec["status"] not in ("present", "ran"):
            sections[p.name] = None
            gates.append(_gate(f"evidence {p.file}", rec["status"], "present", False, "=="))
        records.append(rec)

    mc_summary = (mc / "summary.json") if mc else evidence / "montecarlo" / "summary.json"
    sections["montecarlo"] = None
    if mc_summary.is_file():
        try:
            sections["montecarlo"], g = read_montecarlo(_load(mc_summary))
            sections["montecarlo"]["summary"] = str(mc_summary)
            gates += g
            records.append({"name": "montecarlo", "file": str(mc_summary), "status": "present"})
        except EvidenceError as exc:
            records.append({"name": "montecarlo", "file": str(mc_summary), "status": "malformed",
                            "message": str(exc)})
            gates.append(_gate("evidence Monte Carlo summary.json", "malformed", "present", False, "=="))
    elif mc is not None:
        records.append({"name": "montecarlo", "file": str(mc_summary), "status": "missing",
                        "message": f"{mc_summary} not found"})
        gates.append(_gate("evidence Monte Carlo summary.json", "missing", "present", False, "=="))

    if sections.get("coverage") is not None:  # the package lists every condition MC/DC found uncovered
        sections["coverage_detail"] = coverage_detail(_load(evidence / "coverage.json"))
    ncs = read_noncompliances(requirements_doc or root / "docs" / "requirements.md")
    gates += apply_noncompliances(gates, ncs)
    req = sections.get("requirements")
    doc: dict[str, Any] = {
        "provenance": prov,
        "coverage": sections.get("coverage"),
        "coverage_detail": sections.get("coverage_detail"),
        "fuzz": sections.get("fuzz"),
        "misra": sections.get("misra"),
        "requirements": ({k: req[k] for k in ("total", "traced", "passing")} if req else None),
        "complexity": sections.get("complexity"),
        "memory": sections.get("memory"),
        "pil": sections.get("pil"),
        "regression": sections.get("regression"),
        "montecarlo": sections.get("montecarlo"),
        "gates": gates,
        "producers": records,
        "evidence_dir": str(evidence),
        "noncompliances": [{**nc, "waives": [g["name"] for g in gates if g.get("waived") == nc["id"]]} for nc in ncs],
        "pass": bool(gates) and all(g["pass"] or g.get("waived") for g in gates),
        "waived": sum(1 for g in gates if not g["pass"] and g.get("waived")),
    }
    doc["seconds"] = round(time.monotonic() - t_start, 1)
    (out / "review.json").write_text(json.dumps(doc, indent=1, default=str) + "\n", encoding="utf-8")
    (out / "index.html").write_text(render_html(doc, req), encoding="utf-8")
    return doc


NONCOMPLIANCE_HEADING = "## Open non-compliances"


def read_noncompliances(requirements_md: Path) -> list[dict[str, str]]:
    """The open non-compliances of docs/requirements.md: rows | ID | Gate | Requirement not met | Why | Closed by | of the
    table under NONCOMPLIANCE_HEADING. A failing gate named there is shown as failing and waived by that ID; the
    review then passes with waivers. Nothing else is waived."""
    text = requirements_md.read_text(encoding="utf-8") if requirements_md.is_file() else ""
    rows = []
    for cells in table_after(text, NONCOMPLIANCE_HEADING) or []:
        if len(cells) < 5 or not cells[0].startswith("NC-"):
            continue  # header or separator
        rows.append({"id": cells[0], "gate": cells[1].strip("`"), "requirement": cells[2], "why": cells[3],
                     "closed_by": cells[4]})
    return rows


def apply_noncompliances(gates: list[dict[str, Any]], ncs: list[dict[str, str]]) -> list[dict[str, Any]]:
    """Mark each failing gate an open non-compliance names as waived (it stays failing). A non-compliance whose gate
    passes, or does not exist, is itself a failing gate: the document must not keep a waiver it no longer needs."""
    by_name = {g["name"]: g for g in gates}
    extra = []
    for nc in ncs:
        g = by_name.get(nc["gate"])
        if g is not None and not g["pass"] and g["value"] is not None:
            g["waived"] = nc["id"]
        else:
            why = "its gate passes" if g is not None and g["pass"] else "no such gate (or no value)"
            extra.append(_gate(f"non-compliance {nc['id']} still open", why, "a failing gate", False, "=="))
    return extra


def exit_code(doc: dict[str, Any]) -> int:
    if any(r["status"] not in ("present", "ran") for r in doc["producers"]):
        return EXIT_EVIDENCE
    return EXIT_PASS if doc["pass"] else EXIT_GATE_FAILED


def _gates_png(gates: list[dict[str, Any]]) -> str | None:
    """Passed / failed gates per section as a small bar chart, a data: URI (no external file)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    groups: dict[str, list[int]] = {}
    for g in gates:
        key = g["name"].split(" ")[0]
        groups.setdefault(key, [0, 0])[0 if g["pass"] else 1] += 1
    if not groups:
        return None
    names = list(groups)
    fig, ax = plt.subplots(figsize=(7, 0.35 * len(names) + 1))
    ax.barh(names, [groups[n][0] for n in names], color="#3a9d3a", label="pass")
    ax.barh(names, [groups[n][1] for n in names], left=[groups[n][0] for n in names], color="#c83232",
            label="fail")
    ax.set_xlabel("gates")
    ax.legend(loc="lower right")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def render_html(doc: dict[str, Any], req: dict[str, Any] | None) -> str:
    import jinja2

    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(Path(__file__).parent / "templates")),
                             autoescape=True)
    return env.get_template("review.html.j2").render(d=doc, matrix=(req or {}).get("matrix", []),
                                                     chart=_gates_png(doc["gates"]),
                                                     pretty=lambda x: json.dumps(x, indent=1, default=str))


def main(out: Path, evidence: Path, fuzz_seconds: float, mc: Path | None, build: Path | None,
         tools: Path | None, run_producers: bool, log: Callable[[str], None] | None = None) -> int:
    doc = review(out, evidence, tools=tools, build=build, fuzz_seconds=fuzz_seconds, mc=mc,
                 run_producers=run_producers, log=log or (lambda s: print(s, file=sys.stderr)))
    failed = [g for g in doc["gates"] if not g["pass"]]
    print(f"review: {len(doc['gates']) - len(failed)}/{len(doc['gates'])} gates pass, revision "
          f"{(doc['provenance'].get('git_revision') or '?')[:12]}{' (dirty)' if doc['provenance'].get('dirty') else ''}"
          f", {doc['seconds']} s -> {out / 'index.html'}")
    for r in doc["producers"]:
        if r["status"] not in ("present", "ran"):
            print(f"  evidence {r['file']}: {r['status']}: {r.get('message', '')}")
    for g in failed:
        waived = f" - waived by the open non-compliance {g['waived']} (docs/requirements.md)" if g.get("waived") else ""
        print(f"  FAIL {g['name']}: {g['value']} (threshold {g['op']} {g['threshold']}){waived}")
    if doc["pass"] and doc["waived"]:
        print(f"review: passes with {doc['waived']} gate(s) failing under documented open non-compliances")
    return exit_code(doc)
