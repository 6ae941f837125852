"""CLI: python -m adcs_harness.synthesis --out DIR [--reduced] [--jobs N] [--build DIR] (tools/synthesis)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import run


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="synthesis", description="[001 3.3.2] robust gain synthesis (LMI + SA)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--reduced", action="store_true", help="4 iterations, 120 s runs (tests)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--build", help="build tree (default: $ADCS_BUILD_DIR, build/release, build/dev)")
    a = ap.parse_args(argv)
    res = run(Path(a.out), a.reduced, build=Path(a.build) if a.build else None, jobs=a.jobs)
    for law, c in res["chains"].items():
        print(f"{law}: best IAE {c['best_iae']} at lambda {c['best_lambda']}")
        print(f"  gains {c['best_gains']}")
    print(f"wrote {Path(a.out) / 'synthesis.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
