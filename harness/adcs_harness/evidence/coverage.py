"""Coverage evidence of the flight core (fsw/src), per numeric variant.

Two instrumented builds of the CMocka unit-test runners (tests/fsw, one runner per module and variant):

- ``coverage`` preset (GCC + gcov, read by gcovr): line and branch coverage;
- ``mcdc`` preset (clang-19 ``-fprofile-instr-generate -fcoverage-mapping -fcoverage-mcdc``, read by
  llvm-profdata-19 / llvm-cov-19): MC/DC, i.e. for every condition of every decision a pair of executed test
  vectors that differ in that condition alone and change the decision's outcome.

Figures are per variant over every function of fsw/src; the gates (line, branch, MC/DC in %) apply to the
variant's totals. Every condition without an independence pair is listed with its file, line, function and
source text. Lines excluded from gcov (``GCOVR_EXCL_LINE``, each with its reason in the source) are counted.

Output: ``build/evidence/coverage.json`` (keys below) and ``build/evidence/mcdc_uncovered.txt``.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from adcs_harness.paths import repo_root

GATES: dict[str, float] = {"line": 98.0, "branch": 95.0, "mcdc": 90.0}
VARIANTS: tuple[str, ...] = ("f64", "f32", "fix")
SRC_DIR = "fsw/src"
EXCL_MARKERS = ("GCOVR_EXCL_LINE", "LCOV_EXCL_LINE")


class CoverageError(RuntimeError):
    """A build, a test runner or a coverage tool failed (the message says which)."""


def _run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None, quiet: bool = True) -> str:
    res = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    if res.returncode != 0:
        raise CoverageError(f"{' '.join(cmd)} failed ({res.returncode}):\n{res.stdout[-4000:]}{res.stderr[-4000:]}")
    if not quiet:
        print(res.stdout, end="")
    return res.stdout


# ---- builds and runs -------------------------------------------------------------------------------------

def fsw_runners(root: Path, build_dir: Path, variant: str) -> list[tuple[str, Path | None]]:
    """CMocka runners of one variant as registered with ctest (labels fsw and the variant): (target name, its
    executable once built, else None). adcs_add_fsw_test names the test after its executable target."""
    out = _run(["ctest", "--test-dir", str(build_dir), "-N", "-L", "fsw", "--show-only=json-v1"], root)
    res: list[tuple[str, Path | None]] = []
    for t in json.loads(out).get("tests", []):
        labels: list[str] = []
        for prop in t.get("properties", []):
            if prop.get("name") == "LABELS":
                labels = list(prop.get("value", []))
        cmd = t.get("command") or []
        if variant in labels:
            res.append((t["name"], Path(cmd[0]) if cmd else None))
    if not res:
        raise CoverageError(f"no fsw test runner registered for {variant} in {build_dir}")
    return sorted(res, key=lambda r: r[0])


def configure_and_build(root: Path, preset: str, variants: tuple[str, ...], jobs: int) -> dict[str, list[Path]]:
    """cmake --preset <preset>, then build only the fsw unit-test runners of the variants; their executables."""
    _run(["cmake", "--preset", preset], root)
    build_dir = root / "build" / preset
    targets = [name for v in variants for name, _ in fsw_runners(root, build_dir, v)]
    _run(["cmake", "--build", str(build_dir), f"-j{jobs}", "--target", *targets], root)
    runners: dict[str, list[Path]] = {}
    for v in variants:
        exes = [exe for _, exe in fsw_runners(root, build_dir, v)]
        if any(e is None for e in exes):
            raise CoverageError(f"a {v} runner was not built in {build_dir}")
        runners[v] = [e for e in exes if e is not None]
    return runners


def run_runners(root: Path, exes: list[Path], env_extra: dict[str, str] | None = None) -> list[str]:
    """Run each runner; returns the names of those that failed (a failing test is reported, not hidden)."""
    failed: list[str] = []
    for exe in exes:
        env = dict(os.environ, CMOCKA_MESSAGE_OUTPUT="stdout")
        if env_extra:
            env.update({k: v.replace("%n", exe.name) for k, v in env_extra.items()})
        res = subprocess.run([str(exe)], cwd=root, env=env, capture_output=True, text=True)
        if res.returncode != 0:
            failed.append(exe.name)
            sys.stderr.write(res.stdout[-3000:] + res.stderr[-1000:])
    return failed


# ---- gcov: line and branch ---------------------------------------------------------------------------------

@dataclass
class FuncCov:
    file: str
    function: str
    first_line: int
    lines_total: int = 0
    lines_covered: int = 0
    branches_total: int = 0
    branches_covered: int = 0
    conditions_total: int = 0
    conditions_covered: int = 0
    uncovered_conditions: list[dict[str, Any]] = field(default_factory=list)
    uncovered_lines: list[int] = field(default_factory=list)


def _pct(covered: int, total: int) -> float:
    return 100.0 if total == 0 else 100.0 * covered / total


def _row_pct(covered: int, total: int) -> float | None:
    """A function's percentage; None when it has nothing of that kind (no branch, no decision)."""
    return None if total == 0 else round(100.0 * covered / total, 2)


def gcov_functions(root: Path, build_dir: Path, variant: str) -> dict[tuple[str, str], FuncCov]:
    """Per-function line and branch counts of fsw/src for one variant (gcovr JSON of the library's objects)."""
    obj_dir = build_dir / "fsw" / "CMakeFiles" / f"adcs_fsw_{variant}.dir"
    out_json = build_dir / f"gcovr_{variant}.json"
    _run(["gcovr", "--root", str(root), "--filter", str(root / SRC_DIR) + "/", "--json", str(out_json),
          "--exclude-unreachable-branches", str(obj_dir)], root)
    data = json.loads(out_json.read_text())
    funcs: dict[tuple[str, str], FuncCov] = {}
    for f in data.get("files", []):
        fname = f["file"]
        starts = sorted((int(fn["lineno"]), fn["name"]) for fn in f.get("functions", []))
        for fn_line, fn_name in starts:
            funcs[(fname, fn_name)] = FuncCov(fname, fn_name, fn_line)

        def owner(line: int, name: str | None) -> FuncCov | None:
            if name and (fname, name) in funcs:
                return funcs[(fname, name)]
            best = None
            for fl, fnm in starts:
                if fl <= line:
                    best = funcs[(fname, fnm)]
            return best

        for ln in f.get("lines", []):
            if ln.get("gcovr/noncode"):
                continue
            fc = owner(int(ln["line_number"]), ln.get("function_name"))
            if fc is None:
                continue
            fc.lines_total += 1
            if int(ln["count"]) > 0:
                fc.lines_covered += 1
            else:
                fc.uncovered_lines.append(int(ln["line_number"]))
            for br in ln.get("branches", []):
                if br.get("throw"):
                    continue
                fc.branches_total += 1
                if int(br["count"]) > 0:
                    fc.branches_covered += 1
    return funcs


def excluded_lines(root: Path) -> list[dict[str, Any]]:
    """Lines of fsw/src marked excluded from coverage, with the reason written next to the marker."""
    res: list[dict[str, Any]] = []
    for src in sorted((root / SRC_DIR).glob("*.c")):
        for i, text in enumerate(src.read_text().splitlines(), start=1):
            for m in EXCL_MARKERS:
                if m in text:
                    reason = text.split(m, 1)[1].strip(" :;*/-")
                    res.append({"file": f"{SRC_DIR}/{src.name}", "line": i, "reason": reason})
    return res


# ---- llvm-cov: MC/DC ---------------------------------------------------------------------------------------

@dataclass
class Decision:
    file: str
    line: int
    conditions: list[tuple[int, int]]  # (line, column) of each condition, C1..Cn
    covered: list[bool]                # independence pair found, per condition
    folded: list[bool]                 # constant-folded condition (not counted)


_DEC_RE = re.compile(r"MC/DC Decision Region \((\d+):(\d+)\) to \((\d+):(\d+)\)")
_COND_RE = re.compile(r"Condition C(\d+) --> \((\d+):(\d+)\)")
_PAIR_RE = re.compile(r"C(\d+)-Pair: (.*)$")


def parse_mcdc_show(text: str, root: Path) -> list[Decision]:
    """Decisions of `llvm-cov show --show-mcdc` (source files introduced by a line 'path:')."""
    decisions: list[Decision] = []
    cur_file = ""
    cur: Decision | None = None
    src_root = str(root) + "/"
    for raw in text.splitlines():
        line = raw.strip()
        if raw.startswith(src_root) and raw.endswith(":"):
            cur_file = raw[len(src_root):-1]
            continue
        # the report prefixes its own lines with "|" gutters
        body = line.lstrip("|").strip()
        m = _DEC_RE.search(body)
        if m:
            cur = Decision(cur_file, int(m.group(1)), [], [], [])
            decisions.append(cur)
            continue
        if cur is None:
            continue
        m = _COND_RE.search(body)
        if m:
            cur.conditions.append((int(m.group(2)), int(m.group(3))))
            cur.covered.append(False)
            cur.folded.append(False)
            continue
        m = _PAIR_RE.search(body)
        if m:
            k = int(m.group(1)) - 1
            state = m.group(2)
            if 0 <= k < len(cur.covered):
                cur.covered[k] = state.startswith("covered")
                cur.folded[k] = "constant folded" in state
    return decisions


def _branch_regions(export: dict[str, Any], root: Path) -> dict[tuple[str, int, int], dict[str, int]]:
    """Branch regions of the export JSON by (file, line, column): end and true / false counts."""
    res: dict[tuple[str, int, int], dict[str, int]] = {}
    src_root = str(root) + "/"
    for f in export["data"][0]["files"]:
        fname = f["filename"][len(src_root):] if f["filename"].startswith(src_root) else f["filename"]
        for b in f.get("branches", []):
            res[(fname, int(b[0]), int(b[1]))] = {"line_end": int(b[2]), "col_end": int(b[3]),
                                                  "true": int(b[4]), "false": int(b[5])}
    return res


def _function_spans(export: dict[str, Any], root: Path) -> dict[str, list[tuple[int, int, str]]]:
    """(first line, last line, name) of every function, per file (from its first mapping region)."""
    spans: dict[str, list[tuple[int, int, str]]] = {}
    src_root = str(root) + "/"
    seen: set[tuple[str, str]] = set()
    for fn in export["data"][0]["functions"]:
        if not fn.get("regions") or not fn.get("filenames"):
            continue
        fname = fn["filenames"][0]
        fname = fname[len(src_root):] if fname.startswith(src_root) else fname
        if not fname.startswith(SRC_DIR + "/"):
            continue  # inline functions of the headers, the configuration: outside the measured set
        name = fn["name"].split(":")[-1]  # static functions are "file.c:name"
        if (fname, name) in seen:
            continue
        seen.add((fname, name))
        r = fn["regions"][0]
        spans.setdefault(fname, []).append((int(r[0]), int(r[2]), name))
    return spans


def _cond_text(root: Path, file: str, line: int, col: int, br: dict[str, int] | None) -> str:
    lines = (root / file).read_text().splitlines()
    if br is None or br["line_end"] != line:
        return lines[line - 1][col - 1:].strip()[:120]
    return lines[line - 1][col - 1:br["col_end"] - 1].strip()


def mcdc_functions(root: Path, build_dir: Path, variant: str, exes: list[Path]) -> tuple[
        dict[tuple[str, str], FuncCov], list[Decision]]:
    """Per-function MC/DC of fsw/src for one variant: merged profiles of its runners, llvm-cov show + export."""
    prof_dir = build_dir / "profiles" / variant
    raws = sorted(prof_dir.glob("*.profraw"))
    if not raws:
        raise CoverageError(f"no profile written by the {variant} runners in {prof_dir}")
    merged = prof_dir / "merged.profdata"
    _run(["llvm-profdata-19", "merge", "-sparse", "-o", str(merged), *map(str, raws)], root)
    objs: list[str] = [str(exes[0])]
    for e in exes[1:]:
        objs += ["-object", str(e)]
    sources = [str(p) for p in sorted((root / SRC_DIR).glob("*.c"))]
    show = _run(["llvm-cov-19", "show", "--show-mcdc", "--show-line-counts=false", "--show-regions=false",
                 f"-instr-profile={merged}", *objs, *sources], root)
    export = json.loads(_run(["llvm-cov-19", "export", "-format=text", "-skip-expansions",
                              f"-instr-profile={merged}", *objs, *sources], root))
    decisions = [d for d in parse_mcdc_show(show, root) if d.file.startswith(SRC_DIR + "/")]
    branches = _branch_regions(export, root)
    spans = _function_spans(export, root)
    funcs: dict[tuple[str, str], FuncCov] = {}
    for fname, lst in spans.items():
        for first, _last, name in lst:
            funcs[(fname, name)] = FuncCov(fname, name, first)
    for d in decisions:
        owner = None
        for first, last, name in spans.get(d.file, []):
            if first <= d.line <= last:
                owner = funcs[(d.file, name)]
        if owner is None:
            continue
        for (ln, col), cov, folded in zip(d.conditions, d.covered, d.folded):
            if folded:
                continue
            owner.conditions_total += 1
            if cov:
                owner.conditions_covered += 1
                continue
            br = branches.get((d.file, ln, col))
            if br is None:
                missing = "no independence pair"
            elif br["true"] == 0:
                missing = "never true: no independence pair"
            elif br["false"] == 0:
                missing = "never false: no independence pair"
            else:
                missing = "true and false seen, but never alone changing the decision"
            owner.uncovered_conditions.append({"line": ln, "condition": _cond_text(root, d.file, ln, col, br),
                                               "missing": missing})
    return funcs, decisions


# ---- report ----------------------------------------------------------------------------------------------

def variant_report(gcov: dict[tuple[str, str], FuncCov], mcdc: dict[tuple[str, str], FuncCov],
                   gates: dict[str, float]) -> dict[str, Any]:
    """Totals, gate verdict and the per-function rows of one variant (functions of both builds)."""
    keys = sorted(set(gcov) | set(mcdc), key=lambda k: (k[0], (gcov.get(k) or mcdc[k]).first_line))
    rows: list[dict[str, Any]] = []
    lt = lc = bt = bc = ct = cc = 0
    for k in keys:
        g = gcov.get(k)
        m = mcdc.get(k)
        first = g.first_line if g else m.first_line  # type: ignore[union-attr]
        row: dict[str, Any] = {"file": k[0], "function": k[1], "first_line": first, "line": None, "branch": None,
                               "mcdc": None, "uncovered_conditions": []}
        if g:
            lt += g.lines_total; lc += g.lines_covered; bt += g.branches_total; bc += g.branches_covered
            row["line"] = _row_pct(g.lines_covered, g.lines_total)
            row["branch"] = _row_pct(g.branches_covered, g.branches_total)
            row["lines"] = [g.lines_covered, g.lines_total]
            row["branches"] = [g.branches_covered, g.branches_total]
            row["uncovered_lines"] = g.uncovered_lines
        if m:
            ct += m.conditions_total; cc += m.conditions_covered
            row["mcdc"] = _row_pct(m.conditions_covered, m.conditions_total)
            row["conditions"] = [m.conditions_covered, m.conditions_total]
            row["uncovered_conditions"] = m.uncovered_conditions
        rows.append(row)
    rep: dict[str, Any] = {
        "line": round(_pct(lc, lt), 2), "branch": round(_pct(bc, bt), 2), "mcdc": round(_pct(cc, ct), 2),
        "lines": [lc, lt], "branches": [bc, bt], "conditions": [cc, ct],
    }
    rep["pass"] = bool(rep["line"] >= gates["line"] and rep["branch"] >= gates["branch"]
                       and rep["mcdc"] >= gates["mcdc"])
    rep["functions"] = rows
    return rep


def uncovered_listing(report: dict[str, Any], variants: tuple[str, ...]) -> str:
    out: list[str] = ["MC/DC: conditions of fsw/src without an independence pair, per variant",
                      "(file:line function: condition -- what is missing)", ""]
    for v in variants:
        rep = report[v]
        cc, ct = rep["conditions"]
        out.append(f"[{v}] MC/DC {rep['mcdc']:.2f} % ({cc}/{ct} conditions)")
        n = 0
        for row in rep["functions"]:
            for c in row.get("uncovered_conditions", []):
                out.append(f"  {row['file']}:{c['line']} {row['function']}: {c['condition']} -- {c['missing']}")
                n += 1
        if n == 0:
            out.append("  (none)")
        out.append("")
    return "\n".join(out)


def collect(root: Path, variants: tuple[str, ...] = VARIANTS, jobs: int = 2,
            gates: dict[str, float] | None = None) -> dict[str, Any]:
    """Build both instrumented sets of runners, run them, and compute the report (not written)."""
    gates = dict(gates or GATES)
    t0 = time.monotonic()
    report: dict[str, Any] = {"gates": gates}
    # gcov: counters start from zero (stale .gcda of an earlier run would add up)
    gcov_runners = configure_and_build(root, "coverage", variants, jobs)
    gcov_dir = root / "build" / "coverage"
    for gcda in gcov_dir.rglob("*.gcda"):
        gcda.unlink()
    mcdc_runners = configure_and_build(root, "mcdc", variants, jobs)
    mcdc_dir = root / "build" / "mcdc"
    failed: dict[str, list[str]] = {}
    for v in variants:
        failed[v] = run_runners(root, gcov_runners[v])
        prof_dir = mcdc_dir / "profiles" / v
        shutil.rmtree(prof_dir, ignore_errors=True)
        prof_dir.mkdir(parents=True)
        failed[v] += run_runners(root, mcdc_runners[v], {"LLVM_PROFILE_FILE": str(prof_dir / "%n-%p.profraw")})
    excl = excluded_lines(root)
    for v in variants:
        g = gcov_functions(root, gcov_dir, v)
        m, _ = mcdc_functions(root, mcdc_dir, v, mcdc_runners[v])
        rep = variant_report(g, m, gates)
        rep["failed_runners"] = sorted(set(failed[v]))
        rep["pass"] = bool(rep["pass"] and not failed[v])
        rep["excluded_lines"] = len(excl)
        report[v] = rep
    report["excluded"] = excl
    report["seconds"] = round(time.monotonic() - t0, 1)
    return report


def summary_lines(report: dict[str, Any], variants: tuple[str, ...]) -> list[str]:
    g = report["gates"]
    lines = [f"coverage of fsw/src (gates: line >= {g['line']} %, branch >= {g['branch']} %, MC/DC >= {g['mcdc']} %)"]
    for v in variants:
        r = report[v]
        fails = f", failed runners: {' '.join(r['failed_runners'])}" if r["failed_runners"] else ""
        lines.append(f"  {v}: line {r['line']:.2f} % ({r['lines'][0]}/{r['lines'][1]}), branch {r['branch']:.2f} % "
                     f"({r['branches'][0]}/{r['branches'][1]}), MC/DC {r['mcdc']:.2f} % "
                     f"({r['conditions'][0]}/{r['conditions'][1]}), excluded lines {r['excluded_lines']}: "
                     f"{'pass' if r['pass'] else 'FAIL'}{fails}")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="tools/coverage", description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, help="repository root (default: the checkout found as adcs finds it: "
                    "$ADCS_ROOT, the one holding this package, or a parent of the working folder)")
    ap.add_argument("--variant", action="append", choices=VARIANTS,
                    help="variant to measure (repeatable; default: all three)")
    ap.add_argument("--jobs", type=int, default=2, help="parallel build jobs (default 2)")
    ap.add_argument("--out", type=Path, help="evidence directory (default: ROOT/build/evidence)")
    args = ap.parse_args(argv)
    root = (args.root or repo_root()).resolve()
    variants = tuple(args.variant) if args.variant else VARIANTS
    out_dir = args.out or (root / "build" / "evidence")
    try:
        report = collect(root, variants, args.jobs)
    except CoverageError as e:
        print(f"coverage: {e}", file=sys.stderr)
        return 2
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "coverage.json").write_text(json.dumps(report, indent=1) + "\n")
    (out_dir / "mcdc_uncovered.txt").write_text(uncovered_listing(report, variants) + "\n")
    for line in summary_lines(report, variants):
        print(line)
    print(f"  {report['seconds']:.0f} s; {out_dir / 'coverage.json'}, {out_dir / 'mcdc_uncovered.txt'}")
    return 0 if all(report[v]["pass"] for v in variants) else 1


if __name__ == "__main__":
    sys.exit(main())
