"""The campaign benchmark (tools/bench_mc): the same cases on Dask and on a plain process pool, in one run.

usage: python -m adcs_harness.mc.bench CAMPAIGN CASES WORKDIR [WORKERS]
Prints the wall time and cases per second of each executor, the Dask overhead against the pool, and whether the
two gave identical rows (exit 1 when they did not).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from . import exec as mce


def compare_rows(a: Path, b: Path) -> list[str]:
    """Columns whose values differ between two campaigns' cases.parquet (timing columns excepted)."""
    import pandas as pd

    x, y = pd.read_parquet(a / "cases.parquet"), pd.read_parquet(b / "cases.parquet")
    skip = {"wall_s"}
    if list(x.columns) != list(y.columns) or len(x) != len(y):
        return ["shape"]
    return [c for c in x.columns if c not in skip and not x[c].equals(y[c])]


def main(argv: list[str]) -> int:
    campaign, cases, work = Path(argv[0]), int(argv[1]), Path(argv[2])
    workers = int(argv[3]) if len(argv) > 3 else (os.cpu_count() or 1)
    walls: dict[str, float] = {}
    for executor in ("dask", "pool"):
        opts = mce.Options(out=work / executor, executor=executor, workers=workers, progress=False)
        t0 = time.monotonic()
        s = mce.run_campaign(campaign, opts, cases=cases)
        walls[executor] = time.monotonic() - t0
        o = s.get("overall", s)
        print(f"[mc] {executor:4s}: {cases} cases of {campaign.name} on {workers} workers in {walls[executor]:.1f} s "
              f"({cases / walls[executor]:.2f} cases/s; {o['passed']} passed, {o['failed_runs']} failed runs)")
    print(f"[mc] dask overhead vs plain process pool: {walls['dask'] / walls['pool'] - 1.0:+.1%} "
          f"(dask {walls['dask']:.1f} s, pool {walls['pool']:.1f} s)")
    diff = compare_rows(work / "dask", work / "pool")
    print(f"[mc] rows dask vs pool: {'identical' if not diff else 'DIFFERENT in ' + ', '.join(diff)}")
    return 0 if not diff else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
