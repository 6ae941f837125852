#!/usr/bin/env python3
"""Benchmark report for one flight-core variant (ctest label `bench`).

Runs the bench binary (ns per adcs_fsw_step, sizeof state), parses the -fstack-usage .su files of the core
library (worst stack per function, and the sum along the call chain of adcs_fsw_step given in CHAIN as an
upper bound of the step's stack), and checks with nm that the core library references no heap function.
Prints everything; exits non-zero only when the no-heap check or the bench run fails (time not asserted).
"""
from __future__ import annotations

import argparse
import pathlib
import subprocess
import sys

HEAP = ("malloc", "calloc", "realloc", "free", "aligned_alloc", "posix_memalign")
# Deepest call chain of one step (EKF update path); static helpers appear here at -O0 (at -O2 inlined).
CHAIN = ("adcs_fsw_step", "estimate", "adcs_ekf_step", "ekf_measure", "ekf_fuse")
# ekf_fuse calls these leaves one after the other: the deepest one adds to the chain.
LEAVES = (("adcs_m4_spd_inverse",), ("ekf_nis_tangent", "adcs_m3_spd_inverse"))
# The MEKF path (docs/mekf.md): propagation (with the Jacobian) or the update (with the reset), deepest of both.
CHAIN_MEKF = ("adcs_fsw_step", "estimate", "estimate_mekf", "adcs_mekf_step")
LEAVES_MEKF = (("mekf_propagate", "adcs_quat_propagate"), ("mekf_propagate", "adcs_mekf_jacobian"),
               ("mekf_fuse", "adcs_mekf_apply"), ("mekf_fuse", "adcs_mekf_residual"))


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
    ap.add_argument("--bench", required=True, type=pathlib.Path)
    ap.add_argument("--lib", required=True, type=pathlib.Path)
    ap.add_argument("--su-dir", required=True, type=pathlib.Path)
    ap.add_argument("--variant", required=True)
    ap.add_argument("--top", type=int, default=8)
    args = ap.parse_args()

    rc = subprocess.run([str(args.bench)]).returncode

    su = parse_su(args.su_dir)
    if not su:
        print(f"[stack] {args.variant}: no .su files under {args.su_dir}")
        rc = rc or 1
    else:
        worst = sorted(su.items(), key=lambda kv: -kv[1][0])
        name, (size, qual) = worst[0]
        print(f"[stack] {args.variant} worst function: {name} {size} B ({qual}); target <= 1024 B per step")
        for fname, (fsize, fqual) in worst[: args.top]:
            print(f"[stack] {args.variant}   {fname:32s} {fsize:5d} B {fqual}")
        chain = [(f, su[f][0]) for f in CHAIN if f in su]
        leaves = [[(f, su[f][0]) for f in leaf if f in su] for leaf in LEAVES]
        chain += max(leaves, key=lambda lf: sum(s for _, s in lf))
        total = sum(s for _, s in chain)
        print(f"[stack] {args.variant} step chain bound {total} B = " + " + ".join(f"{f} {s}" for f, s in chain))
        chain_m = [(f, su[f][0]) for f in CHAIN_MEKF if f in su]
        leaves_m = [[(f, su[f][0]) for f in leaf if f in su] for leaf in LEAVES_MEKF]
        chain_m += max(leaves_m, key=lambda lf: sum(s for _, s in lf))
        total_m = sum(s for _, s in chain_m)
        print(f"[stack] {args.variant} MEKF step chain bound {total_m} B = "
              + " + ".join(f"{f} {s}" for f, s in chain_m))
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
