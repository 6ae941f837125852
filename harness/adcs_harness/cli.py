"""The ``adcs`` command: a thin layer over the importable functions of the harness."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .paths import BuildNotFoundError


def _cmd_run(args: argparse.Namespace) -> int:
    from . import runner

    out = Path(args.out) if args.out else Path("out") / Path(args.scenario).stem
    bar = None
    if not args.no_progress and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=100, unit="%", desc=f"{Path(args.scenario).stem} [{args.variant}, {args.link}]")

    def progress(k: int, n: int) -> None:
        if bar is not None:
            bar.n = int(100 * k / max(n, 1))
            bar.refresh()

    try:
        res = runner.run_scenario(Path(args.scenario), out, args.variant, args.link,
                                  Path(args.build) if args.build else None, progress,
                                  ["--realtime", str(args.realtime)] if args.realtime else None,
                                  args.set or [])
    finally:
        if bar is not None:
            bar.close()
    m = res.metrics
    print(f"scenario {m['scenario']} [{m['variant']}, {m['link']}]: {m['steps']} steps, "
          f"{m['steps_per_s']:.0f} steps/s")
    if m["overrides"]:
        print(f"  overrides: {', '.join(m['overrides'])} (resolved scenario: {m['scenario_file']})")
    print(f"  settling (< {m['requirement_deg']} deg) {m['settling_time_s']:.2f} s, steady-state band "
          f"{', '.join(f'{b:.4f}' for b in m['steady_state_band_deg'])} deg, final error "
          f"{m['final_error_deg']:.4f} deg, requirement met: {m['requirement_met']}")
    print(f"report: {res.report}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from . import runner
    from .reference import compare

    out = Path(args.dir)
    res = compare.compare_run(out)
    if (out / "metrics.json").is_file():
        runner.analyse(out)  # re-write the report with the comparison table
    print(f"compare {out}: {res['verdict']}")
    for name, o in res["outputs"].items():
        flag = "" if o["first_exceed_step"] is None else f"  FIRST EXCEED at step {o['first_exceed_step']}"
        tol = o["tolerance"]
        tol_s = tol if isinstance(tol, str) else ", ".join(
            f"{k} {v:.1e}" for k, v in tol.items() if isinstance(v, (int, float)))
        print(f"  {name:22s} max_abs {o['max_abs']:.3e}  tolerance {tol_s}{flag}")
    return 0 if res["verdict"] == "pass" else 1


def _cmd_replay(args: argparse.Namespace) -> int:
    from . import runner

    res = runner.replay(Path(args.dir), args.variant)
    tables = f"tables loaded {res['tables_loaded']}, refused {res['tables_refused']}"
    if res["identical"]:
        print(f"replay [{res['variant']}] of {args.dir}: {res['steps']} steps, {tables}, bit-identical")
        return 0
    print(f"replay [{res['variant']}] of {args.dir}: {res['steps']} steps, {tables}, first difference at step "
          f"{res['first_diff_step']}")
    for k, v in res["max_abs"].items():
        print(f"  {k:16s} max |diff| {v:.3e}")
    return 1


def _cmd_report(args: argparse.Namespace) -> int:
    from . import runner

    res = runner.analyse(Path(args.dir))
    print(f"report: {res.report}")
    return 0


def _cmd_analyze(args: argparse.Namespace) -> int:
    from .cbers4 import run_analysis

    out = Path(args.out) if args.out else Path("out") / "cbers4"
    doc = run_analysis(out, with_sim=not args.no_sim, build=Path(args.build) if args.build else None,
                       progress=lambda m: print(f"  {m}", file=sys.stderr))
    for k, m in doc["models"].items():
        poles = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in m["poles"] if (re, im) != (0.0, 0.0))
        print(f"{k}: non-zero poles {poles}")
    print(f"discrepancies: {len(doc['discrepancies'])}; report: {out / 'report.html'}")
    return 0


def _cmd_seeds(args: argparse.Namespace) -> int:
    from .seeds.core import run as run_seeds

    doc = run_seeds(Path(args.out), jobs=args.jobs, reduced=args.reduced,
                    build=Path(args.build) if args.build else None, progress=not args.no_progress)
    n = len(doc["rows"])
    agree = sum(1 for r in doc["rows"] if r["agrees"])
    print(f"seeds [001]: {n} rows ({agree} agree), {doc['runs']['ran']} runs + {doc['runs']['reused']} reused, "
          f"{doc['runtime_s']['total']:.0f} s; report: {Path(args.out) / 'report.html'}")
    return 0


def _cmd_estimators(args: argparse.Namespace) -> int:
    from . import estimators

    doc = estimators.run(Path(args.out), seeds=args.seeds, variant=args.variant, jobs=args.jobs,
                         build=Path(args.build) if args.build else None, progress=not args.no_progress)
    print(estimators.table_markdown(doc), end="")
    print(f"{doc['runs']['ran']} runs + {doc['runs']['reused']} reused, {doc['runtime_s']:.0f} s; "
          f"{Path(args.out) / 'estimators.json'}")
    return 0


def _cmd_regress(args: argparse.Namespace) -> int:
    from . import regress

    return regress.main(Path(args.out) if args.out else None, args.update, Path(args.build) if args.build else None)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="adcs", description="ADCS prototype harness (docs/harness.md)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a scenario closed loop, record it, write metrics and a report")
    r.add_argument("scenario")
    r.add_argument("--variant", default="f64", choices=["f64", "f32", "fix"])
    r.add_argument("--link", default="lcm", choices=["lcm", "inproc", "pil"])
    r.add_argument("--out", help="output folder (default out/<scenario name>)")
    r.add_argument("--build", help="build tree (default: $ADCS_BUILD_DIR, build/release, build/dev)")
    r.add_argument("--no-progress", action="store_true")
    r.add_argument("--realtime", type=float, default=0.0, metavar="X",
                   help="free-running: pace sim time at X times wall-clock time (default: lockstep, max speed)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scenario key (dotted TOML path, indices from 0: actuators.wheel[1].torque_max_Nm) "
                        "with a TOML literal (strings quoted: fsw.estimator='\"mekf\"'); repeatable, later wins")
    r.set_defaults(func=_cmd_run)
    c = sub.add_parser("compare", help="replay a run's FSW inputs through the reference model")
    c.add_argument("dir")
    c.set_defaults(func=_cmd_compare)
    rp = sub.add_parser("replay", help="re-run a recorded log's FSW inputs and diff the outputs")
    rp.add_argument("dir")
    rp.add_argument("--variant", choices=["f64", "f32", "fix"], help="core to replay with (default: the run's)")
    rp.set_defaults(func=_cmd_replay)
    p = sub.add_parser("report", help="re-compute metrics and the report of a run folder")
    p.add_argument("dir")
    p.set_defaults(func=_cmd_report)
    an = sub.add_parser("analyze", help="reproduce a thesis analysis (cbers4: [000], docs/cbers4.md)")
    an.add_argument("case", choices=["cbers4"])
    an.add_argument("--out", help="output folder (default out/cbers4)")
    an.add_argument("--build", help="build tree with adcs_sim_openloop (default: paths.build_dir())")
    an.add_argument("--no-sim", action="store_true", help="skip the C++ sim comparison")
    an.set_defaults(func=_cmd_analyze)
    rg = sub.add_parser("regress", help="closed-loop metrics of every variant in-process vs tests/golden/regress.json")
    rg.add_argument("--out", help="write regress.json and regress.md here")
    rg.add_argument("--update", action="store_true", help="rewrite the golden file on purpose")
    rg.add_argument("--build", help="build directory (default: ADCS_BUILD_DIR or build/release)")
    rg.set_defaults(func=_cmd_regress)
    sd = sub.add_parser("seeds", help="reproduce [001] chapter 4 side by side (docs/seeds.md)")
    sd.add_argument("--out", required=True, help="output folder: seeds.json, report.html, cache/")
    sd.add_argument("--jobs", type=int, help="parallel runs (default: the number of cores)")
    sd.add_argument("--reduced", action="store_true", help="small subset and a 4-iteration synthesis (tests)")
    sd.add_argument("--build", help="build tree (default: $ADCS_BUILD_DIR, build/release, build/dev)")
    sd.add_argument("--no-progress", action="store_true")
    sd.set_defaults(func=_cmd_seeds)
    es = sub.add_parser("estimators", help="thesis EKF vs MEKF vs raw over noise seeds (docs/mekf.md)")
    es.add_argument("--out", required=True, help="output folder: estimators.json, report.md, cache/")
    es.add_argument("--seeds", type=int, default=20)
    es.add_argument("--variant", default="f64", choices=["f64", "f32"])
    es.add_argument("--jobs", type=int, default=2, help="parallel runs (default 2)")
    es.add_argument("--build", help="build tree (default: $ADCS_BUILD_DIR, build/release, build/dev)")
    es.add_argument("--no-progress", action="store_true")
    es.set_defaults(func=_cmd_estimators)
    args = ap.parse_args(argv)
    try:
        return int(args.func(args))
    except (BuildNotFoundError, FileNotFoundError, ValueError, RuntimeError) as exc:
        print(f"adcs {args.cmd}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"adcs {args.cmd}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
