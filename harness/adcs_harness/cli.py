"""The ``adcs`` command: a thin layer over the importable functions of the harness."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import AdcsError
from .paths import BuildNotFoundError

EXIT_FOREIGN_TRAFFIC = 4  # adcs run: the link carried messages of another run (refused), the run is not a pass

EXIT_CODES = """exit codes:
  0    done (adcs run: whatever the pointing result; see requirement met / verdict)
  1    a check failed: compare verdict fail, replay not bit-identical, mc pass rate not met, mc rerun differs
  2    bad input, a missing build, or a run that could not complete (the message says which)
  3    adcs mc: some cases could not run
  4    adcs run: foreign traffic on the link: messages of another run (wrong run nonce) or out of sequence were
       refused by the sim or the FSW; the numbers are not evidence (docs/security.md)
  130  interrupted"""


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
                                  args.set or [], target=args.target or "cortex-m4f", pil_port=args.port,
                                  pil_baud=args.baud, allow_long_run=args.allow_long_run)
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
    print(f"  verdict: {m.get('verdict', 'n/a')} (link: {m.get('link_foreign_messages', 0)} foreign message(s))")
    print(f"report: {res.report}")
    if not m.get("link_clean", True):
        a = m["link_anomalies"]
        print(f"  FOREIGN TRAFFIC: {m['link_foreign_messages']} message(s) refused (sim: run_id "
              f"{a['sim']['run_id']}, sequence {a['sim']['sequence']}; FSW: run_id {a['fsw']['run_id']}, sequence "
              f"{a['fsw']['sequence']}): verdict {m['verdict']}, not a pass (exit {EXIT_FOREIGN_TRAFFIC})")
        return EXIT_FOREIGN_TRAFFIC
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from . import rundir, runner
    from .reference import compare

    out = Path(args.dir)
    rundir.require_complete(out, "a comparison")  # an incomplete run has no verdict to compare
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


def _parse_rate(text: str) -> tuple[float, float | None]:
    """--require-pass-rate P or P@C (C: the confidence of the Clopper-Pearson lower bound)."""
    p, _, c = text.partition("@")
    try:
        rate, conf = float(p), (float(c) if c else None)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected P or P@C with numbers in (0, 1), got {text!r}") from None
    if not 0.0 < rate < 1.0 or (conf is not None and not 0.0 < conf < 1.0):
        raise argparse.ArgumentTypeError(f"expected P or P@C with numbers in (0, 1), got {text!r}")
    return rate, conf


def _cmd_mc(args: argparse.Namespace) -> int:
    from .mc import exec as mce
    from .mc import stats

    variants = tuple(v.strip() for v in args.variant.split(",") if v.strip())
    bad = [v for v in variants if v not in ("f64", "f32", "fix")]
    if bad or not variants or len(set(variants)) != len(variants):
        raise ValueError(f"--variant: expected a comma-separated list of f64, f32, fix, got {args.variant!r}")
    req = args.require_pass_rate
    opts = mce.Options(out=Path(args.out), variants=variants, link=args.link, workers=args.workers,
                       scheduler=args.scheduler, executor=args.executor, timeout_s=args.timeout,
                       build=Path(args.build) if args.build else None, progress=not args.no_progress,
                       requirement=(req[0], req[1] or 0.95) if req else (0.99, 0.95))
    summary = mce.run_campaign(Path(args.campaign), opts, cases=args.cases, seed=args.seed)
    o = summary["overall"] if "overall" in summary else summary
    lo, hi = o["pass_rate_ci95"]

    def f4(x: float | None) -> str:
        return "n/a" if x is None else f"{x:.4f}"  # no case completed: no rate
    print(f"campaign {Path(args.campaign).name}: {o['cases']} cases x {len(variants)} variant(s), {o['completed']} "
          f"completed, {o['failed_runs']} failed runs, {o['passed']} passed: pass rate {f4(o['pass_rate'])} "
          f"(95 % CI {f4(lo)} .. {f4(hi)}); {summary['execution']['wall_s']:.1f} s")
    print(f"report: {Path(args.out) / 'report.html'}")
    if o["failed_runs"]:
        return 3  # the campaign is incomplete: some cases could not run
    if req and not stats.pass_rate_meets(o, req[0], req[1]):
        print(f"required pass rate {req[0]}{'' if req[1] is None else f' at {req[1]} confidence'} not met")
        return 1
    return 0


def _cmd_mc_rerun(args: argparse.Namespace) -> int:
    from .mc import rerun

    res = rerun.rerun(Path(args.dir), args.case, Path(args.out), args.variant,
                      Path(args.build) if args.build else None)
    if res["identical"]:
        print(f"case {res['case']} [{res['variant']}] rerun into {res['out']}: metrics identical to the campaign's row "
              f"({len(res['compared'])} compared)")
        return 0
    print(f"case {res['case']} [{res['variant']}] rerun differs from the campaign's row:")
    for k, d in res["differences"].items():
        print(f"  {k}: campaign {d['campaign']}, rerun {d['rerun']}")
    return 1


def _cmd_review(args: argparse.Namespace) -> int:
    from .evidence import review

    from .paths import repo_root

    evidence = Path(args.evidence) if args.evidence else repo_root() / "build" / "evidence"
    try:
        return review.main(Path(args.out), evidence, args.fuzz_seconds, Path(args.mc) if args.mc else None,
                           Path(args.build) if args.build else None, Path(args.tools) if args.tools else None,
                           not args.no_run)
    except OSError as exc:
        print(f"adcs review: error: {exc}", file=sys.stderr)
        return review.EXIT_USAGE


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:2] == ["mc", "rerun"]:  # `adcs mc rerun DIR ...` beside `adcs mc CAMPAIGN.toml ...`
        argv = ["mc-rerun", *argv[2:]]
    ap = argparse.ArgumentParser(prog="adcs", description="ADCS prototype harness (docs/harness.md)",
                                 epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a scenario closed loop, record it, write metrics and a report",
                       epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    r.add_argument("scenario")
    r.add_argument("--variant", default="f64", choices=["f64", "f32", "fix"])
    r.add_argument("--link", default="lcm", choices=["lcm", "inproc", "pil"])
    r.add_argument("--target", choices=["cortex-m4f", "cortex-m3"],
                   help="PIL processor (--link pil; default cortex-m4f: f32; cortex-m3: fix, f32, f64 soft-float)")
    r.add_argument("--port", metavar="PATH|qemu",
                   help="--link pil: frames on a serial device (a board, a pty) or, with 'qemu', on QEMU's UART over a "
                        "pty, instead of QEMU's semihosting pipes (docs/pil.md)")
    r.add_argument("--baud", type=int, metavar="N", help="--link pil --port: bit/s of the serial device (default 115200)")
    r.add_argument("--out", help="output folder (default out/<scenario name>)")
    r.add_argument("--build", help="build tree (default: $ADCS_BUILD_DIR, build/release, build/dev)")
    r.add_argument("--no-progress", action="store_true")
    r.add_argument("--realtime", type=float, default=0.0, metavar="X",
                   help="free-running: pace sim time at X times wall-clock time (default: lockstep, max speed)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scenario key (dotted TOML path, indices from 0: actuators.wheel[1].torque_max_Nm) "
                        "with a TOML literal (strings quoted: fsw.estimator='\"mekf\"'); repeatable, later wins")
    r.add_argument("--allow-long-run", action="store_true",
                   help="accept a run of more than 1e6 steps (10,000 s at 100 Hz), refused otherwise")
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
    mc = sub.add_parser("mc", help="Monte Carlo campaign of a dispersed scenario (docs/montecarlo.md); "
                                   "`adcs mc rerun DIR --case K --out D2` reruns one case")
    mc.add_argument("campaign", help="campaign file (TOML: [campaign], [disperse])")
    mc.add_argument("--out", required=True, help="campaign folder (a restart with the same folder skips finished cases)")
    mc.add_argument("--cases", type=int, help="number of cases (default: the file's)")
    mc.add_argument("--seed", type=int, help="campaign seed (default: the file's)")
    where = mc.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local Dask workers (default: the number of cores)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask cluster, tcp://HOST:PORT")
    mc.add_argument("--variant", default="f64", help="numeric variants, comma-separated: f64,f32,fix")
    mc.add_argument("--link", default="inproc", choices=["inproc", "lcm"])
    mc.add_argument("--timeout", type=float, metavar="S", help="seconds per case before it is killed and retried")
    mc.add_argument("--require-pass-rate", type=_parse_rate, metavar="P[@C]",
                    help="exit 1 unless the pass rate is at least P (with @C: its Clopper-Pearson lower bound at "
                         "confidence C)")
    mc.add_argument("--executor", default="dask", choices=["dask", "pool"],
                    help="dask (default) or a plain process pool (the benchmark's baseline)")
    mc.add_argument("--build", help="build tree (default: $ADCS_BUILD_DIR, build/release, build/dev)")
    mc.add_argument("--no-progress", action="store_true")
    mc.set_defaults(func=_cmd_mc)
    mr = sub.add_parser("mc-rerun", help="(adcs mc rerun) one case of a campaign again, as a full run")
    mr.add_argument("dir", help="the campaign folder")
    mr.add_argument("--case", type=int, required=True)
    mr.add_argument("--variant", help="variant of the row to compare with (default: the campaign's first)")
    mr.add_argument("--out", required=True, help="folder of the full run")
    mr.add_argument("--build", help="build tree (default: $ADCS_BUILD_DIR, build/release, build/dev)")
    mr.set_defaults(func=_cmd_mc_rerun)
    rv = sub.add_parser(
        "review", formatter_class=argparse.RawDescriptionHelpFormatter,
        help="the flight-readiness review package: evidence, provenance, gates (docs/review.md)",
        description="Gather the review evidence (coverage, fuzz, MISRA, complexity, requirements trace, memory, PIL, "
                    "regression, Monte Carlo), produce what is missing or older than the current revision's commit, "
                    "check every gate and write DIR/review.json and a self-contained DIR/index.html.",
        epilog="exit codes:\n  0  every gate passes, or fails under an open non-compliance of docs/requirements.md (shown waived)\n  1  at least one gate fails (all evidence present and readable)"
               "\n  2  usage error, or the package cannot be written\n  3  evidence missing, not produced or "
               "malformed (its gates fail; the package is still written)")
    rv.add_argument("--out", required=True, help="package folder: review.json, index.html, logs/")
    rv.add_argument("--evidence",
                    help="evidence folder read and completed (default build/evidence)")
    rv.add_argument("--fuzz-seconds", type=float, default=20.0, metavar="N",
                    help="seconds per fuzz target when tools/fuzz runs (default 20)")
    rv.add_argument("--mc", metavar="DIR", help="Monte Carlo campaign folder (its summary.json of `adcs mc`)")
    rv.add_argument("--build", help="build tree for the memory, PIL and regression figures (default: build/release, "
                                    "then build/dev)")
    rv.add_argument("--tools", help=argparse.SUPPRESS)  # tests: another folder of producers
    rv.add_argument("--no-run", action="store_true",
                    help="produce nothing: review the evidence folder as it is (missing or stale files fail)")
    rv.set_defaults(func=_cmd_review)
    args = ap.parse_args(argv)
    try:
        return int(args.func(args))
    except AdcsError as exc:
        print(f"adcs {args.cmd}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except (BuildNotFoundError, FileNotFoundError, ValueError, RuntimeError) as exc:
        print(f"adcs {args.cmd}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"adcs {args.cmd}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
