"""Fuzzing campaign over the libFuzzer targets of tests/fuzz (docs/fuzzing.md); tools/fuzz is its command line.

For each target: build the ``fuzz`` preset if needed, copy the committed seed corpus tests/fuzz/corpus/<target>/
to build/fuzz/corpus/<target>/ (the committed corpus only grows with ``--merge``), fuzz for exactly N seconds
(``-max_total_time``), crash artifacts into build/fuzz/artifacts/<target>/, then replay the committed crash
regressions tests/fuzz/regressions/<target>/ (the binary run on the files, no fuzzing). Prints per target
execs, execs/s, crashes and corpus size, and writes build/evidence/fuzz.json:
[{"target", "execs", "crashes", "seconds", "corpus", "regressions", "regressions_pass"}, ...].
Exit status 1 when a target crashed or a regression failed. ``--keep-going`` (libFuzzer fork mode) and
``--avoid-known`` (ADCS_FUZZ_AVOID_KNOWN=1) are for measuring past findings already known; the regressions are
always replayed on the real invariants.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Sequence

from ..paths import repo_root

VARIANTS = ("f64", "f32", "fix")
TARGETS: tuple[str, ...] = (
    *(f"fsw_step_{v}" for v in VARIANTS),
    *(f"lcm_decode_{v}" for v in VARIANTS),
    *(f"table_load_{v}" for v in VARIANTS),
    "frame",
    "scenario",
)
PRESET = "fuzz"
SEED_WRITER = "adcs_fuzz_seeds"
# Scenario seeds: the shipped scenarios and the sim's loader test files (valid and refused ones).
SCENARIO_SEED_GLOBS = ("scenarios/*.toml", "tests/sim/data/*.toml")

# Largest input per target [B]: libFuzzer would otherwise take the largest seed as the limit.
MAX_LEN = {"scenario": 16384}
MAX_LEN_DEFAULT = 4096
SCENARIO_DICT = "tests/fuzz/scenario.dict"
_DICT_TOKEN = re.compile(r"^\s*(\[\[?[a-z_.0-9]+\]\]?|[a-z_0-9]+(?=\s*=))", re.M)

_STAT = re.compile(r"^stat::(\w+):\s+(\d+)", re.M)
_STATUS = re.compile(r"^#(\d+):?\s.*?exec/s:?\s*(\d+)", re.M)


class FuzzError(RuntimeError):
    """The campaign cannot run (build failed, unknown target); the message says why."""


@dataclass
class TargetResult:
    """One target's figures, the keys of build/evidence/fuzz.json."""

    target: str
    execs: int
    crashes: int
    seconds: float
    corpus: int
    regressions: int
    regressions_pass: bool


def build_tree() -> Path:
    return repo_root() / "build" / PRESET


def ensure_built(targets: Sequence[str]) -> Path:
    """Configure the fuzz preset when it has no build tree, then build exactly the targets asked for."""
    root = repo_root()
    build = build_tree()
    if not (build / "CMakeCache.txt").is_file():
        _run_checked(["cmake", "--preset", PRESET], root, "configure")
    _run_checked(["cmake", "--build", str(build), "-j2", "--target", *targets], root, "build")
    return build


def _run_checked(cmd: list[str], cwd: Path, what: str) -> None:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FuzzError(f"fuzz: {what} failed ({' '.join(cmd)}):\n{proc.stdout[-4000:]}{proc.stderr[-4000:]}")


def binary(build: Path, target: str) -> Path:
    return build / "fuzz" / "bin" / target


def files_in(path: Path) -> list[Path]:
    return sorted(p for p in path.iterdir() if p.is_file()) if path.is_dir() else []


def parse_stats(log: str) -> tuple[int, int]:
    """Executions and executions per second from libFuzzer's output (final stats, else the last status line)."""
    stats = {k: int(v) for k, v in _STAT.findall(log)}
    if "number_of_executed_units" in stats:
        return stats["number_of_executed_units"], stats.get("average_exec_per_sec", 0)
    lines = _STATUS.findall(log)
    if lines:
        execs, rate = lines[-1]
        return int(execs), int(rate)
    return 0, 0


# Lines of a libFuzzer log that start the account of a crash: the target's invariant message, a sanitizer
# report, libFuzzer's own (deadly signal, timeout, out of memory, leak).
_CRASH_START = re.compile(r"FUZZ INVARIANT VIOLATED|^==\d+==\s*ERROR|runtime error:|^SUMMARY:|"
                          r"ERROR: libFuzzer|ALARM: working on the last Unit", re.M)
CRASH_EXCERPT_LINES = 60
_SEED = re.compile(r"^INFO: Seed: \d+$", re.M)


def crash_excerpt(log: str, max_lines: int = CRASH_EXCERPT_LINES) -> str:
    """What a crash left in a libFuzzer log, from its first line to at most `max_lines` lines on, keeping the
    artifact path and its Base64 (libFuzzer prints both) so that a crash on a CI machine can be reproduced from
    the CI log alone. Without a crash marker: the last `max_lines` lines."""
    seed = _SEED.search(log)
    head = [seed.group(0)] if seed else []  # with the artifact, what reproduces the run that found it
    m = _CRASH_START.search(log)
    if m is None:
        return "\n".join(head + log.splitlines()[-max_lines:])
    lines = log[m.start():].splitlines()
    tail = [ln for ln in lines[max_lines:] if ln.startswith(("Base64:", "artifact_prefix=", "Test unit written"))]
    return "\n".join(head + lines[:max_lines] + tail)


def replay(exe: Path, files: Sequence[Path]) -> bool:
    """Run the target once on each file (no fuzzing); True when none crashes."""
    if not files:
        return True
    env = dict(os.environ)
    env.pop("ADCS_FUZZ_AVOID_KNOWN", None)  # regressions always run the real invariants
    proc = subprocess.run([str(exe), *map(str, files)], capture_output=True, text=True, env=env)
    return proc.returncode == 0


def fuzz_target(build: Path, target: str, seconds: int, *, merge: bool = False, keep_going: bool = False,
                log_dir: Path | None = None, avoid_known: bool = False,
                seed: int | None = None) -> tuple[TargetResult, int]:
    """Fuzz one target for `seconds` on a copy of its corpus; returns its result and its execs/s. `seed`: libFuzzer's
    random seed (None: libFuzzer draws one and prints it in the log)."""
    root = repo_root()
    exe = binary(build, target)
    if not exe.is_file():
        raise FuzzError(f"fuzz: {exe} missing (cmake --build build/{PRESET} --target {target})")
    seeds = root / "tests" / "fuzz" / "corpus" / target
    work = build / "corpus" / target
    artifacts = build / "artifacts" / target
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    for f in files_in(seeds):
        shutil.copy2(f, work / f.name)
    artifacts.mkdir(parents=True, exist_ok=True)
    before = {p.name for p in files_in(artifacts)}
    cmd = [str(exe), f"-max_total_time={seconds}", "-print_final_stats=1", "-timeout=10", "-rss_limit_mb=2048",
           f"-max_len={MAX_LEN.get(target, MAX_LEN_DEFAULT)}", f"-artifact_prefix={artifacts}/"]
    if seed is not None:
        cmd.append(f"-seed={seed}")
    if target == "scenario":
        cmd.append(f"-dict={root / SCENARIO_DICT}")
    if keep_going:
        # measuring past known findings: crashing inputs are saved and the campaign goes on in a child process
        cmd += ["-fork=1", "-ignore_crashes=1", "-ignore_timeouts=1", "-ignore_ooms=1"]
    cmd.append(str(work))
    env = dict(os.environ)
    env.pop("ADCS_FUZZ_AVOID_KNOWN", None)
    if avoid_known:
        env["ADCS_FUZZ_AVOID_KNOWN"] = "1"
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=build, env=env)
    log = proc.stdout + proc.stderr
    if log_dir is not None:
        log_dir.mkdir(parents=True, exist_ok=True)
        (log_dir / f"{target}.log").write_text(log)
    execs, rate = parse_stats(log)
    new_artifacts = [p for p in files_in(artifacts) if p.name not in before]
    crashes = len(new_artifacts) if new_artifacts else (0 if proc.returncode == 0 else 1)
    if merge:
        # add what this run found to the committed corpus, minimised (libFuzzer -merge=1 keeps new coverage only)
        _run_checked([str(exe), "-merge=1", str(seeds), str(work)], build, f"merge of {target}")
    regressions = files_in(root / "tests" / "fuzz" / "regressions" / target)
    result = TargetResult(target=target, execs=execs, crashes=crashes, seconds=float(seconds),
                          corpus=len(files_in(work)), regressions=len(regressions),
                          regressions_pass=replay(exe, regressions))
    return result, rate


def regen_seeds(build: Path) -> None:
    """Rewrite tests/fuzz/corpus/ from the seed writer and the scenario files."""
    root = repo_root()
    corpus = root / "tests" / "fuzz" / "corpus"
    for t in TARGETS:
        (corpus / t).mkdir(parents=True, exist_ok=True)
    _run_checked([str(binary(build, SEED_WRITER)), str(corpus)], root, "seed writer")
    for pattern in SCENARIO_SEED_GLOBS:
        prefix = "" if pattern.startswith("scenarios/") else "sim_"
        for f in sorted(root.glob(pattern)):
            shutil.copy2(f, corpus / "scenario" / f"{prefix}{f.name}")
    (root / SCENARIO_DICT).write_text(scenario_dict(corpus / "scenario"))


def scenario_dict(corpus: Path) -> str:
    """libFuzzer dictionary: every section name and key of the scenario seeds."""
    tokens: set[str] = set()
    for f in files_in(corpus):
        tokens.update(_DICT_TOKEN.findall(f.read_text(errors="replace")))
    head = ("# libFuzzer dictionary of the scenario target: the section names and keys of the seed scenarios "
            "(tests/fuzz/corpus/scenario),\n# regenerated by tools/fuzz --regen-seeds.\n")
    return head + "".join(f'"{t}"\n' for t in sorted(tokens))


def write_evidence(results: Sequence[TargetResult], path: Path | None = None) -> Path:
    out = path or (repo_root() / "build" / "evidence" / "fuzz.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps([asdict(r) for r in results], indent=2) + "\n")
    return out


def parse_targets(spec: str | None) -> list[str]:
    if not spec:
        return list(TARGETS)
    names = [t.strip() for t in spec.split(",") if t.strip()]
    unknown = [t for t in names if t not in TARGETS]
    if unknown:
        raise FuzzError(f"fuzz: unknown target(s) {', '.join(unknown)}; known: {', '.join(TARGETS)}")
    return names


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="tools/fuzz", description="Run the libFuzzer targets (docs/fuzzing.md).")
    ap.add_argument("--seconds", type=int, default=600, help="fuzzing time per target [s] (default 600)")
    ap.add_argument("--targets", help=f"comma-separated subset of: {', '.join(TARGETS)}")
    ap.add_argument("--merge", action="store_true", help="add the new coverage found to tests/fuzz/corpus/")
    ap.add_argument("--keep-going", action="store_true",
                    help="fork mode: save crashing inputs and keep fuzzing (measuring past known findings)")
    ap.add_argument("--avoid-known", action="store_true",
                    help="steer the inputs away from the known findings (ADCS_FUZZ_AVOID_KNOWN=1, docs/fuzzing.md)")
    ap.add_argument("--seed", type=int,
                    help="libFuzzer's random seed (default: a new one each run, printed with a crash); "
                         "a fixed seed makes the first inputs of every run the same on every machine")
    ap.add_argument("--regen-seeds", action="store_true", help="rewrite tests/fuzz/corpus/ from the seed writer")
    args = ap.parse_args(argv)
    try:
        if args.seconds < 1:
            raise FuzzError("fuzz: --seconds must be at least 1")
        if args.seed is not None and not 1 <= args.seed < 2**31:
            raise FuzzError("fuzz: --seed must be in 1..2147483647 (libFuzzer takes 0 as 'draw one')")
        targets = parse_targets(args.targets)
        if args.regen_seeds:
            regen_seeds(ensure_built([SEED_WRITER]))
            print("fuzz: seed corpora rewritten in tests/fuzz/corpus/")
            return 0
        build = ensure_built(targets)
        results: list[TargetResult] = []
        print(f"{'target':<16} {'execs':>10} {'execs/s':>8} {'crashes':>7} {'corpus':>6} {'regressions':>11}")
        for t in targets:
            r, rate = fuzz_target(build, t, args.seconds, merge=args.merge, keep_going=args.keep_going,
                                  log_dir=build / "logs", avoid_known=args.avoid_known, seed=args.seed)
            results.append(r)
            verdict = "pass" if r.regressions_pass else "FAIL"
            print(f"{r.target:<16} {r.execs:>10} {rate:>8} {r.crashes:>7} {r.corpus:>6} {r.regressions:>6} {verdict}",
                  flush=True)
            if r.crashes > 0:
                log = (build / "logs" / f"{t}.log").read_text(errors="replace")
                print(f"fuzz: {t} crashed; from build/{PRESET}/logs/{t}.log:\n{crash_excerpt(log)}",
                      file=sys.stderr, flush=True)
        path = write_evidence(results)
        print(f"fuzz: evidence {path}; crash artifacts in {build / 'artifacts'}")
    except FuzzError as e:
        print(str(e), file=sys.stderr)
        return 2
    return 1 if any(r.crashes > 0 or not r.regressions_pass for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
