#!/usr/bin/env python3
"""Benchmark report for one flight-core variant (ctest label `bench`).

Runs the bench binary (ns per adcs_fsw_step, sizeof state) and reports the stack:
 - the largest function frames, from the -fstack-usage .su files of the core library;
 - the step's stack bound: the deepest call path from adcs_fsw_step in GCC's own call graph
   (-fcallgraph-info=su .ci files: every call the compiler emitted, after inlining, with each frame), so every
   configuration's path is covered (EKF, MEKF, each control law, FDIR reconfiguration). A cycle in the graph
   (recursion, forbidden in the core) fails the report. Calls that leave the core (libm, libc) are listed;
   their frames are not in the graph and not counted;
 - that the core library references no heap function (nm).
Prints everything; exits non-zero only for recursion, a heap reference or a failed bench run (the stack and
time targets are printed, not asserted). `--ci-dir DIR` alone prints the call-graph bound for another build
(a PIL image: fsw/target/image/<variant>_<target>).
"""
from __future__ import annotations

import argparse
import pathlib
import re
import subprocess
import sys

HEAP = ("malloc", "calloc", "realloc", "free", "aligned_alloc", "posix_memalign")
STACK_TARGET_B = 1024  # stack <= 1 KiB per step (docs/requirements.md MIS-MEM-01)
NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
FRAME = re.compile(r"\\n(\d+) bytes \(([^)]*)\)")


class Recursion(Exception):
    pass


def parse_ci(ci_dir: pathlib.Path) -> tuple[dict[str, int], dict[str, set[str]]]:
    """Frames (title -> bytes, only functions compiled here) and call edges over every .ci file under ci_dir."""
    frames: dict[str, int] = {}
    calls: dict[str, set[str]] = {}
    for ci in sorted(ci_dir.rglob("*.ci")):
        for line in ci.read_text().splitlines():
            m = NODE.search(line)
            if m:
                f = FRAME.search(m.group(2))
                if f:
                    frames[m.group(1)] = max(frames.get(m.group(1), 0), int(f.group(1)))
                continue
            m = EDGE.search(line)
            if m:
                calls.setdefault(m.group(1), set()).add(m.group(2))
    return frames, calls


def deepest(root: str, frames: dict[str, int], calls: dict[str, set[str]]) -> tuple[int, list[str], set[str]]:
    """(bytes, path, outside callees) of the deepest path from root. Raises Recursion on a cycle."""
    memo: dict[str, tuple[int, list[str]]] = {}
    outside: set[str] = set()

    def walk(f: str, onpath: tuple[str, ...]) -> tuple[int, list[str]]:
        if f in onpath:
            raise Recursion(" -> ".join((*onpath, f)))
        if f in memo:
            return memo[f]
        best: tuple[int, list[str]] = (0, [])
        for g in sorted(calls.get(f, ())):
            if g not in frames:
                outside.add(g)
                continue
            sub = walk(g, (*onpath, f))
            if sub[0] > best[0]:
                best = sub
        memo[f] = (frames[f] + best[0], [f, *best[1]])
        return memo[f]

    if root not in frames:
        raise KeyError(f"{root} not in the call graph")
    size, path = walk(root, ())
    return size, path, outside


def short(title: str) -> str:
    return title.rsplit(":", 1)[-1]


def print_bound(tag: str, ci_dir: pathlib.Path, assert_budget: bool = False) -> int:
    """Print the step's call-graph bound (and init's, for information); 1 on recursion or no graph, and with
    assert_budget when the step's bound is over STACK_TARGET_B."""
    frames, calls = parse_ci(ci_dir)
    if not frames:
        print(f"[stack] {tag}: no .ci files under {ci_dir} (compiler without -fcallgraph-info)")
        return 0
    over = False
    try:
        for root in ("adcs_fsw_step", "adcs_fsw_init"):
            size, path, outside = deepest(root, frames, calls)
            verdict = ""
            if root == "adcs_fsw_step":
                verdict = f" (target <= {STACK_TARGET_B} B: {'met' if size <= STACK_TARGET_B else 'NOT MET'})"
                over = size > STACK_TARGET_B
            print(f"[stack] {tag} {root} deepest call path {size} B{verdict} = "
                  + " + ".join(f"{short(f)} {frames[f]}" for f in path))
            if outside:
                print(f"[stack] {tag}   {root} also calls outside the core (frames not counted): "
                      + ", ".join(sorted(outside)))
    except Recursion as e:
        print(f"[stack] {tag} FAIL: recursion in the call graph: {e}")
        return 1
    except KeyError as e:
        print(f"[stack] {tag}: {e}")
        return 1
    if assert_budget and over:
        print(f"[stack] {tag} FAIL: adcs_fsw_step over its {STACK_TARGET_B} B budget")
        return 1
    return 0


def parse_su(su_dir: pathlib.Path) -> dict[str, tuple[int, str]]:
    """Function name -> (bytes, qualifier) over every .su file under su_dir (largest if repeated)."""
    out: dict[str, tuple[int, str]] = {}
    for su in sorted(su_dir.rglob("*.su")):
        for line in su.read_text().splitlines():
            parts = line.split("\t")
            if len(parts) < 3:
                continue
            func = parts[0].rsplit(":", 1)[-1]
            size = int(parts[1])
            if func not in out or out[func][0] < size:
                out[func] = (size, parts[2])
    return out


def heap_symbols(lib: pathlib.Path) -> list[str]:
    res = subprocess.run(["nm", "-u", str(lib)], capture_output=True, text=True, check=True)
    found = []
    for line in res.stdout.splitlines():
        name = line.split()[-1] if line.split() else ""
        if name in HEAP:
            found.append(name)
    return sorted(set(found))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--bench", type=pathlib.Path)
    ap.add_argument("--lib", type=pathlib.Path)
    ap.add_argument("--su-dir", type=pathlib.Path)
    ap.add_argument("--ci-dir", type=pathlib.Path, help="only print the call-graph bound of the .ci files here")
    ap.add_argument("--variant", default="")
    ap.add_argument("--top", type=int, default=8)
    ap.add_argument("--assert-step-stack", action="store_true",
                    help=f"fail when the step's deepest call path is over {STACK_TARGET_B} B")
    args = ap.parse_args()
    if args.ci_dir is not None:
        return print_bound(args.variant or str(args.ci_dir), args.ci_dir)
    if args.bench is None or args.lib is None or args.su_dir is None:
        ap.error("--bench, --lib and --su-dir are required (or --ci-dir alone)")

    rc = subprocess.run([str(args.bench)]).returncode

    su = parse_su(args.su_dir)
    if not su:
        print(f"[stack] {args.variant}: no .su files under {args.su_dir}")
        rc = rc or 1
    else:
        worst = sorted(su.items(), key=lambda kv: -kv[1][0])
        name, (size, qual) = worst[0]
        print(f"[stack] {args.variant} largest frame: {name} {size} B ({qual})")
        for fname, (fsize, fqual) in worst[: args.top]:
            print(f"[stack] {args.variant}   {fname:32s} {fsize:5d} B {fqual}")
        rc = print_bound(args.variant, args.su_dir, args.assert_step_stack) or rc
        dynamic = [f for f, (_, q) in su.items() if "dynamic" in q]
        print(f"[stack] {args.variant} functions with dynamic stack: {dynamic if dynamic else 'none'}")

    heap = heap_symbols(args.lib)
    if heap:
        print(f"[heap] {args.variant} FAIL: core library references {', '.join(heap)}")
        rc = 1
    else:
        print(f"[heap] {args.variant} OK: nm shows no {'/'.join(HEAP)} in {args.lib.name}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
