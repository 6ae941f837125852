"""The ``adcs`` command: a thin layer over the importable functions of the harness."""

from __future__ import annotations

import argparse
import errno
import os
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterator

from . import __version__
from .errors import (EXIT_CHECK_FAILED, EXIT_FOREIGN_TRAFFIC, EXIT_INTERRUPTED, EXIT_OK, EXIT_RUN_FAILED,
                     EXIT_USAGE, AdcsError, UsageError, sigterm_raises)

EXIT_CODES = f"""exit codes (every command):
  {EXIT_OK:<4} done: the requirement is met / the check passes (adcs run: requirement met and verdict pass)
  {EXIT_CHECK_FAILED:<4} completed, but the requirement is missed or the check fails (adcs run: pointing requirement
       missed; compare verdict fail; replay not bit-identical; regress metrics moved; mc pass rate not met, rerun
       differs; review gate fails)
  {EXIT_USAGE:<4} bad input: an option, a scenario, a file, an output folder in use or not writable, a missing build
  {EXIT_RUN_FAILED:<4} the run failed or is incomplete (a node exited non-zero or by a signal, a write failed, cases of
       a campaign could not run, review evidence missing or malformed); there is no verdict
  {EXIT_FOREIGN_TRAFFIC:<4} adcs run: the link carried another run's messages (wrong run nonce or out of sequence, refused by
       the sim or the FSW); the numbers are not evidence
  {EXIT_INTERRUPTED:<4} interrupted (Ctrl-C, SIGTERM)"""

GLOBAL_HELP = {"debug": "on an error, show the Python traceback instead of the one-line message",
               "quiet": "no progress bars and no chatter: only the result line and errors (CI)",
               "progress": "show progress bars on stderr even when it is not a terminal"}

ProgressFn = Callable[[int, int], None]


# -- progress and chatter -------------------------------------------------------------------------------------------


def progress_enabled(args: argparse.Namespace) -> bool:
    """Progress bars go to stderr when it is a terminal, or when forced (--progress, ADCS_PROGRESS=1); never with
    --quiet or the command's --no-progress."""
    if args.quiet or getattr(args, "no_progress", False):
        return False
    return bool(args.progress) or os.environ.get("ADCS_PROGRESS") == "1" or sys.stderr.isatty()


def _say(args: argparse.Namespace) -> Callable[..., None]:
    """print() for the chatter lines (detail beyond the result line); a no-op with --quiet."""
    return (lambda *a, **k: None) if args.quiet else print


@contextmanager
def _bar(args: argparse.Namespace, unit: str, desc: str, total: int | None = None) -> Iterator[Any]:
    """A tqdm bar on stderr (None when progress is off); closed on the way out, whatever happens."""
    if not progress_enabled(args):
        yield None
        return
    from tqdm import tqdm

    bar = tqdm(total=total, unit=unit, desc=desc, file=sys.stderr, dynamic_ncols=True, leave=False)
    try:
        yield bar
    finally:
        bar.close()


def _stepper(bar: Any) -> ProgressFn:
    """A (k of n) progress callback that moves `bar` (nothing when it is None: progress off)."""
    def progress(k: int, n: int) -> None:
        if bar is not None:
            if bar.total != n:
                bar.total = n
            bar.n = k
            bar.refresh()
    return progress


# -- input checks that give one-line errors naming the option ----------------------------------------------------


def check_out_dir(option: str, path: Path) -> Path:
    """An output folder the command can write: created if missing; UsageError naming the option when it is a file,
    or when it cannot be created or written (read-only file system, permissions)."""
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option} {path}: exists and is not a folder: give a folder path")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):  # the only sure test (access() says yes to root on read-only mounts)
            pass
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot write there ({exc.strerror or exc}): choose a writable folder") \
            from None
    return path


def resolve_scenario(text: str) -> Path:
    """A scenario file: the path as given, else (a bare name) scenarios/NAME.toml of the checkout."""
    p = Path(text)
    if p.is_file():
        return p
    if p.is_dir():
        raise UsageError(f"scenario {p}: is a folder: give a scenario file (.toml)")
    where = "scenarios/"
    if len(p.parts) == 1:  # a bare name: uys1_pd_ekf or uys1_pd_ekf.toml
        from .paths import find_repo_root

        root = find_repo_root()
        if root is None:
            where = "scenarios/ of a checkout (none found here: run inside one or set ADCS_ROOT)"
        else:
            cand = root / "scenarios" / (p.name if p.suffix == ".toml" else f"{p.name}.toml")
            if cand.is_file():
                return cand
    raise UsageError(f"scenario {p} not found: give a scenario file (e.g. scenarios/uys1_pd_mekf_2hz.toml) or the "
                     f"name of one in {where}")


def _build(args: argparse.Namespace) -> Path | None:
    if not getattr(args, "build", None):
        return None
    b = Path(args.build)
    if not b.is_dir():
        raise UsageError(f"--build {b}: not a folder: give a build tree (cmake --preset release && cmake --build "
                         "--preset release makes build/release)")
    return b


def _run_dir(option: str, text: str) -> Path:
    d = Path(text)
    if not d.is_dir():
        raise UsageError(f"{option} {d}: not a folder: give the output folder of an earlier 'adcs run'")
    return d


# -- commands -----------------------------------------------------------------------------------------------------


def _cmd_run(args: argparse.Namespace) -> int:
    from . import runner

    if (args.port is not None or args.baud is not None) and args.link != "pil":  # options first, then files
        raise UsageError("a serial port (--port, --baud) is a setting of the pil link only: add --link pil")
    if args.target is not None and args.link != "pil":
        raise UsageError(f"--target {args.target} applies to --link pil only (got --link {args.link})")
    scenario = resolve_scenario(args.scenario)
    out = check_out_dir("--out", Path(args.out) if args.out else Path("out") / scenario.stem)
    build = _build(args)
    say = _say(args)
    with _bar(args, "step", f"{scenario.stem} [{args.variant}, {args.link}]") as bar:
        progress = _stepper(bar)
        res = runner.run_scenario(scenario, out, args.variant, args.link, build, progress,
                                  ["--realtime", str(args.realtime)] if args.realtime else None,
                                  args.set or [], target=args.target or "cortex-m4f", pil_port=args.port,
                                  pil_baud=args.baud, allow_long_run=args.allow_long_run)
    m = res.metrics
    say(f"scenario {m['scenario']} [{m['variant']}, {m['link']}]: {m['steps']} steps, {m['steps_per_s']:.0f} steps/s")
    if m["overrides"]:
        say(f"  overrides: {', '.join(m['overrides'])} (resolved scenario: {m['scenario_file']})")
    say(f"  settling (< {m['requirement_deg']} deg) {m['settling_time_s']:.2f} s, steady-state band "
        f"{', '.join(f'{b:.4f}' for b in m['steady_state_band_deg'])} deg, final error "
        f"{m['final_error_deg']:.4f} deg")
    say(f"report: {res.report}")
    verdict = m.get("verdict", "n/a")
    if not m.get("link_clean", True):
        a = m["link_anomalies"]
        say(f"  FOREIGN TRAFFIC: {m['link_foreign_messages']} message(s) refused (sim: run_id "
            f"{a['sim']['run_id']}, sequence {a['sim']['sequence']}; FSW: run_id {a['fsw']['run_id']}, sequence "
            f"{a['fsw']['sequence']}): not a pass")
        code = EXIT_FOREIGN_TRAFFIC
    elif m.get("requirement_met") and verdict == "pass":
        code = EXIT_OK
    else:
        code = EXIT_CHECK_FAILED
    print(f"verdict: {verdict} (requirement {m['requirement_deg']} deg met: {m['requirement_met']}; link: "
          f"{m.get('link_foreign_messages', 0)} foreign message(s)) -> exit {code}")
    return code


def _cmd_compare(args: argparse.Namespace) -> int:
    from . import rundir, runner
    from .reference import compare

    out = _run_dir("DIR", args.dir)
    rundir.require_complete(out, "a comparison")  # an incomplete run has no verdict to compare
    say = _say(args)
    with _bar(args, "step", f"compare {out.name}") as bar:
        progress = _stepper(bar)
        res = compare.compare_run(out, on_step=progress)
        if (out / "metrics.json").is_file():
            runner.analyse(out)  # re-write the report with the comparison table
    for name, o in res["outputs"].items():
        flag = "" if o["first_exceed_step"] is None else f"  FIRST EXCEED at step {o['first_exceed_step']}"
        tol = o["tolerance"]
        tol_s = tol if isinstance(tol, str) else ", ".join(
            f"{k} {v:.1e}" for k, v in tol.items() if isinstance(v, (int, float)))
        say(f"  {name:22s} max_abs {o['max_abs']:.3e}  tolerance {tol_s}{flag}")
    print(f"compare {out}: {res['verdict']}")
    return EXIT_OK if res["verdict"] == "pass" else EXIT_CHECK_FAILED


def _cmd_replay(args: argparse.Namespace) -> int:
    from . import runner

    d = _run_dir("DIR", args.dir)
    res = runner.replay(d, args.variant)
    tables = f"tables loaded {res['tables_loaded']}, refused {res['tables_refused']}"
    if res["identical"]:
        print(f"replay [{res['variant']}] of {d}: {res['steps']} steps, {tables}, bit-identical")
        return EXIT_OK
    print(f"replay [{res['variant']}] of {d}: {res['steps']} steps, {tables}, first difference at step "
          f"{res['first_diff_step']}")
    say = _say(args)
    for k, v in res["max_abs"].items():
        say(f"  {k:16s} max |diff| {v:.3e}")
    return EXIT_CHECK_FAILED


def _cmd_report(args: argparse.Namespace) -> int:
    from . import runner

    res = runner.analyse(_run_dir("DIR", args.dir))
    print(f"report: {res.report}")
    return EXIT_OK


def _cmd_analyze(args: argparse.Namespace) -> int:
    from .cbers4 import run_analysis

    out = check_out_dir("--out", Path(args.out) if args.out else Path("out") / "cbers4")
    say = _say(args)
    with _bar(args, "stage", "analyze cbers4") as bar:
        def progress(msg: str) -> None:
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(msg)

        doc = run_analysis(out, with_sim=not args.no_sim, build=_build(args), progress=progress)
    for k, m in doc["models"].items():
        poles = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in m["poles"] if (re, im) != (0.0, 0.0))
        say(f"{k}: non-zero poles {poles}")
    print(f"discrepancies: {len(doc['discrepancies'])}; report: {out / 'report.html'}")
    return EXIT_OK


def _cmd_seeds(args: argparse.Namespace) -> int:
    from .seeds.core import run as run_seeds

    out = check_out_dir("--out", Path(args.out))
    doc = run_seeds(out, jobs=args.jobs, reduced=args.reduced, build=_build(args), progress=progress_enabled(args))
    n = len(doc["rows"])
    agree = sum(1 for r in doc["rows"] if r["agrees"])
    print(f"seeds [001]: {n} rows ({agree} agree), {doc['runs']['ran']} runs + {doc['runs']['reused']} reused, "
          f"{doc['runtime_s']['total']:.0f} s; report: {out / 'report.html'}")
    return EXIT_OK


def _cmd_estimators(args: argparse.Namespace) -> int:
    from . import estimators

    out = check_out_dir("--out", Path(args.out))
    doc = estimators.run(out, seeds=args.seeds, variant=args.variant, jobs=args.jobs, build=_build(args),
                         progress=progress_enabled(args))
    _say(args)(estimators.table_markdown(doc), end="")
    print(f"estimators: {doc['runs']['ran']} runs + {doc['runs']['reused']} reused, {doc['runtime_s']:.0f} s; "
          f"{out / 'estimators.json'}")
    return EXIT_OK


def _cmd_regress(args: argparse.Namespace) -> int:
    from . import regress, runner

    out = check_out_dir("--out", Path(args.out)) if args.out else None
    total = len(regress.SCENARIOS) * len(runner.VARIANTS)
    with _bar(args, "run", "regress", total=total) as bar:
        def on_run(scenario: str, variant: str) -> None:
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(f"{scenario} [{variant}]")

        return regress.main(out, args.update, _build(args), quiet=args.quiet, on_run=on_run)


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
        raise UsageError(f"--variant: expected a comma-separated list of f64, f32, fix, got {args.variant!r}")
    campaign = Path(args.campaign)
    if not campaign.is_file():
        raise UsageError(f"campaign {campaign} not found: give a campaign file (e.g. "
                         "scenarios/campaigns/uys1_pd_mekf_2hz_dispersed.toml)")
    out = check_out_dir("--out", Path(args.out))
    req = args.require_pass_rate
    opts = mce.Options(out=out, variants=variants, link=args.link, workers=args.workers,
                       scheduler=args.scheduler, executor=args.executor, timeout_s=args.timeout,
                       build=_build(args), progress=progress_enabled(args),
                       requirement=(req[0], req[1] or 0.95) if req else (0.99, 0.95))
    summary = mce.run_campaign(campaign, opts, cases=args.cases, seed=args.seed)
    o = summary["overall"] if "overall" in summary else summary
    lo, hi = o["pass_rate_ci95"]

    def f4(x: float | None) -> str:
        return "n/a" if x is None else f"{x:.4f}"  # no case completed: no rate
    print(f"campaign {campaign.name}: {o['cases']} cases x {len(variants)} variant(s), {o['completed']} "
          f"completed, {o['failed_runs']} failed runs, {o['passed']} passed: pass rate {f4(o['pass_rate'])} "
          f"(95 % CI {f4(lo)} .. {f4(hi)}); {summary['execution']['wall_s']:.1f} s")
    _say(args)(f"report: {out / 'report.html'}")
    if o["failed_runs"]:
        return EXIT_RUN_FAILED  # the campaign is incomplete: some cases could not run
    if req and not stats.pass_rate_meets(o, req[0], req[1]):
        print(f"required pass rate {req[0]}{'' if req[1] is None else f' at {req[1]} confidence'} not met")
        return EXIT_CHECK_FAILED
    return EXIT_OK


def _cmd_mc_rerun(args: argparse.Namespace) -> int:
    from .mc import rerun

    res = rerun.rerun(_run_dir("DIR", args.dir), args.case, check_out_dir("--out", Path(args.out)), args.variant,
                      _build(args))
    if res["identical"]:
        print(f"case {res['case']} [{res['variant']}] rerun into {res['out']}: metrics identical to the campaign's row "
              f"({len(res['compared'])} compared)")
        return EXIT_OK
    print(f"case {res['case']} [{res['variant']}] rerun differs from the campaign's row:")
    say = _say(args)
    for k, d in res["differences"].items():
        say(f"  {k}: campaign {d['campaign']}, rerun {d['rerun']}")
    return EXIT_CHECK_FAILED


def _cmd_review(args: argparse.Namespace) -> int:
    from .evidence import review
    from .paths import repo_root

    out = check_out_dir("--out", Path(args.out))
    evidence = Path(args.evidence) if args.evidence else repo_root() / "build" / "evidence"
    with _bar(args, "producer", "review") as bar:
        def log(msg: str) -> None:
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(msg.removeprefix("review: ").removesuffix(" ..."))
            elif not args.quiet:
                print(msg, file=sys.stderr)

        return review.main(out, evidence, args.fuzz_seconds, Path(args.mc) if args.mc else None, _build(args),
                           Path(args.tools) if args.tools else None, not args.no_run, log=log)


# -- the parser ---------------------------------------------------------------------------------------------------


def _version_text() -> str:
    from .paths import find_repo_root, git_revision

    root = find_repo_root()
    rev = git_revision(root) if root is not None else None
    if rev is None:
        return f"adcs {__version__}"
    return f"adcs {__version__} (git {rev[0]}{', dirty' if rev[1] else ''})"


class _VersionAction(argparse.Action):
    """--version computed only when asked (it runs git)."""

    def __init__(self, option_strings: list[str], dest: str = argparse.SUPPRESS, **kw: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kw)

    def __call__(self, parser: argparse.ArgumentParser, *_a: Any, **_k: Any) -> None:
        print(_version_text())
        parser.exit(EXIT_OK)


def _global_options(p: argparse.ArgumentParser, suppress: bool) -> None:
    """--debug, --quiet, --progress: on the top-level parser and on each subcommand (so they go before or after it).
    On the subcommands their default is SUPPRESS, so they do not overwrite what was given before the subcommand."""
    kw: dict[str, Any] = {"default": argparse.SUPPRESS} if suppress else {}
    p.add_argument("--debug", action="store_true", help=GLOBAL_HELP["debug"], **kw)
    p.add_argument("-q", "--quiet", action="store_true", help=GLOBAL_HELP["quiet"], **kw)
    p.add_argument("--progress", action="store_true", help=GLOBAL_HELP["progress"], **kw)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="adcs", description="ADCS prototype harness (docs/harness.md)",
                                 epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action=_VersionAction, help="show the version (and the checkout's git revision)")
    _global_options(ap, suppress=False)
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND")

    def add(name: str, help_text: str, epilog: str = EXIT_CODES, **kw: Any) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_text, epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter,
                           **kw)
        _global_options(p, suppress=True)
        return p

    no_progress = "no progress bar (as --quiet does for the bars; kept for scripts)"
    r = add("run", "run a scenario closed loop, record it, write metrics and a report")
    r.add_argument("scenario", help="scenario file, or the name of one in scenarios/ (uys1_pd_ekf)")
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
    r.add_argument("--no-progress", action="store_true", help=no_progress)
    r.add_argument("--realtime", type=float, default=0.0, metavar="X",
                   help="free-running: pace sim time at X times wall-clock time (default: lockstep, max speed)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scenario key (dotted TOML path, indices from 0: actuators.wheel[1].torque_max_Nm) "
                        "with a TOML literal (strings quoted: fsw.estimator='\"mekf\"'); repeatable, later wins")
    r.add_argument("--allow-long-run", action="store_true",
                   help="accept a run of more than 1e6 steps (10,000 s at 100 Hz), refused otherwise")
    r.set_defaults(func=_cmd_run)
    c = add("compare", "replay a run's FSW inputs through the reference model")
    c.add_argument("dir")
    c.set_defaults(func=_cmd_compare)
    rp = add("replay", "re-run a recorded log's FSW inputs and diff the outputs")
    rp.add_argument("dir")
    rp.add_argument("--variant", choices=["f64", "f32", "fix"], help="core to replay with (default: the run's)")
    rp.set_defaults(func=_cmd_replay)
    p = add("report", "re-compute metrics and the report of a run folder")
    p.add_argument("dir")
    p.set_defaults(func=_cmd_report)
    an = add("analyze", "reproduce a thesis analysis (cbers4: [000], docs/cbers4.md)")
    an.add_argument("case", choices=["cbers4"])
    an.add_argument("--out", help="output folder (default out/cbers4)")
    an.add_argument("--build", help="build tree with adcs_sim_openloop (default: paths.build_dir())")
    an.add_argument("--no-sim", action="store_true", help="skip the C++ sim comparison")
    an.set_defaults(func=_cmd_analyze)
    rg = add("regress", "closed-loop metrics of every variant in-process vs tests/golden/regress.json")
    rg.add_argument("--out", help="write regress.json and regress.md here")
    rg.add_argument("--update", action="store_true", help="rewrite the golden file on purpose")
    rg.add_argument("--build", help="build directory (default: ADCS_BUILD_DIR or build/release)")
    rg.set_defaults(func=_cmd_regress)
    sd = add("seeds", "reproduce [001] chapter 4 side by side (docs/seeds.md)")
    sd.add_argument("--out", required=True, help="output folder: seeds.json, report.html, cache/")
    sd.add_argument("--jobs", type=int, help="parallel runs (default: the number of cores)")
    sd.add_argument("--reduced", action="store_true", help="small subset and a 4-iteration synthesis (tests)")
    sd.add_argument("--build", help="build tree (default: $ADCS_BUILD_DIR, build/release, build/dev)")
    sd.add_argument("--no-progress", action="store_true", help=no_progress)
    sd.set_defaults(func=_cmd_seeds)
    es = add("estimators", "thesis EKF vs MEKF vs raw over noise seeds (docs/mekf.md)")
    es.add_argument("--out", required=True, help="output folder: estimators.json, report.md, cache/")
    es.add_argument("--seeds", type=int, default=20)
    es.add_argument("--variant", default="f64", choices=["f64", "f32"])
    es.add_argument("--jobs", type=int, default=2, help="parallel runs (default 2)")
    es.add_argument("--build", help="build tree (default: $ADCS_BUILD_DIR, build/release, build/dev)")
    es.add_argument("--no-progress", action="store_true", help=no_progress)
    es.set_defaults(func=_cmd_estimators)
    mc = add("mc", "Monte Carlo campaign of a dispersed scenario (docs/montecarlo.md); "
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
    mc.add_argument("--no-progress", action="store_true", help=no_progress)
    mc.set_defaults(func=_cmd_mc)
    mr = add("mc-rerun", "(adcs mc rerun) one case of a campaign again, as a full run")
    mr.add_argument("dir", help="the campaign folder")
    mr.add_argument("--case", type=int, required=True)
    mr.add_argument("--variant", help="variant of the row to compare with (default: the campaign's first)")
    mr.add_argument("--out", required=True, help="folder of the full run")
    mr.add_argument("--build", help="build tree (default: $ADCS_BUILD_DIR, build/release, build/dev)")
    mr.set_defaults(func=_cmd_mc_rerun)
    rv = add("review", "the flight-readiness review package: evidence, provenance, gates (docs/review.md)",
             description="Gather the review evidence (coverage, fuzz, MISRA, complexity, requirements trace, memory, "
                         "PIL, regression, Monte Carlo), produce what is missing or older than the current revision's "
                         "commit, check every gate and write DIR/review.json and a self-contained DIR/index.html.",
             epilog=f"exit codes:\n  {EXIT_OK}    every gate passes, or fails under an open non-compliance of "
                    f"docs/requirements.md (shown waived)\n  {EXIT_CHECK_FAILED}    at least one gate fails (all "
                    f"evidence present and readable)\n  {EXIT_USAGE}    usage error, or the package cannot be "
                    f"written\n  {EXIT_RUN_FAILED}    evidence missing, not produced or malformed (its gates fail; "
                    f"the package is still written)\n  {EXIT_INTERRUPTED}  interrupted")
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
    return ap


# -- errors -------------------------------------------------------------------------------------------------------

#: OSError numbers that mean "the input (a file, a folder, an option) is wrong", exit 2; any other is exit 3.
_INPUT_ERRNOS = {errno.ENOENT, errno.EACCES, errno.EPERM, errno.EROFS, errno.EEXIST, errno.ENOTDIR, errno.EISDIR,
                 errno.ENAMETOOLONG, errno.ELOOP}


def _os_error(exc: OSError) -> tuple[str, int]:
    """One line naming the file and the reason, and the exit code (bad input 2, failed write / I/O 3)."""
    names = [str(n) for n in (exc.filename, exc.filename2) if n is not None]
    reason = exc.strerror or str(exc)
    text = f"{' -> '.join(names)}: {reason}" if names else reason
    code = EXIT_USAGE if exc.errno in _INPUT_ERRNOS or exc.errno is None else EXIT_RUN_FAILED
    hint = ": check the path and its permissions" if code == EXIT_USAGE else ": check the disk and the output folder"
    return text + hint, code


def _classify(exc: BaseException) -> tuple[str, int]:
    """Message and exit code of an error raised by a command."""
    if isinstance(exc, AdcsError):
        return str(exc), exc.exit_code
    if isinstance(exc, OSError) and (exc.filename is not None or exc.strerror is not None):
        return _os_error(exc)
    if isinstance(exc, (FileNotFoundError, ValueError)):  # the harness's own bad-input errors (one line each)
        return str(exc), EXIT_USAGE
    if isinstance(exc, RuntimeError) and type(exc).__module__.startswith("adcs_harness."):
        return str(exc), EXIT_RUN_FAILED  # the harness's own "could not complete" errors (RunError, LogError, ...)
    if isinstance(exc, OSError):
        return str(exc), EXIT_RUN_FAILED
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return (f"internal error: {type(exc).__name__}{': ' + first if first else ''} (run with --debug for the "
            "traceback)"), EXIT_RUN_FAILED


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    i = next((k for k, a in enumerate(argv) if not a.startswith("-")), len(argv))  # the subcommand
    if argv[i:i + 2] == ["mc", "rerun"]:  # `adcs mc rerun DIR ...` beside `adcs mc CAMPAIGN.toml ...`
        argv[i:i + 2] = ["mc-rerun"]
    args = build_parser().parse_args(argv)
    cmd = f"adcs {args.cmd}"
    try:
        with sigterm_raises(KeyboardInterrupt):  # SIGTERM stops a command as Ctrl-C does
            return int(args.func(args))
    except KeyboardInterrupt:
        if args.debug:
            raise
        print(f"{cmd}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # noqa: BLE001 - every error ends as one line and a documented exit code
        if args.debug:
            raise
        msg, code = _classify(exc)
        print(f"{cmd}: error: {msg}", file=sys.stderr)
        return code


if __name__ == "__main__":
    sys.exit(main())
