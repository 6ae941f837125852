"""The `adcs` command's contract: exit codes (errors.py) of real runs that meet and miss the requirement, one-line
errors naming the file or option (bad input, missing build, output folder, OSError), internal errors and
--debug, Ctrl-C, --quiet and forced progress, the exit codes in every help text, --version."""

from __future__ import annotations

import errno
import json
import re
import subprocess
from pathlib import Path
from typing import Any

import pytest

from adcs_harness import cli, errors, paths, runner

ROOT = paths.repo_root()
MAIN = ROOT / "scenarios" / "uys1_pd_mekf_2hz.toml"  # the default scenario of tools/run
CODES = {n: getattr(errors, n) for n in dir(errors) if n.startswith("EXIT_")}


def _build() -> Path:
    try:
        b = paths.build_dir()
    except paths.BuildNotFoundError as exc:
        pytest.fail(str(exc))
    if not (b / "sim" / "adcs_sim_node_f64").is_file():
        pytest.fail(f"no sim node in {b}: build target adcs_sim_node_f64")
    return b


def _one_error_line(err: str, cmd: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"adcs {cmd}: error: "), err
    return lines[0]


@pytest.mark.req("HAR-11")
def test_run_that_meets_the_requirement_exits_0_and_one_that_misses_exits_1(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The default scenario (MEKF, star tracker at 2 Hz) meets 0.5 deg: exit 0. The same scenario cut to 2 s cannot
    settle a 180 deg error: it completes, misses the requirement, exit 1. The exit code follows the metrics."""
    build = str(_build())
    met, missed = tmp_path / "met", tmp_path / "missed"
    rc_met = cli.main(["run", str(MAIN), "--link", "inproc", "--out", str(met), "--build", build, "--quiet"])
    out_met = capsys.readouterr().out
    rc_missed = cli.main(["--quiet", "run", str(MAIN), "--link", "inproc", "--out", str(missed), "--build", build,
                          "--set", "simulation.duration_s=2"])
    out_missed = capsys.readouterr().out
    a, b = (json.loads((d / "metrics.json").read_text()) for d in (met, missed))
    assert a["requirement_met"] is True and a["verdict"] == "pass" and a["settling_time_s"] < 300.0, a
    assert b["requirement_met"] is False and b["verdict"] == "requirement not met", b
    assert (rc_met, rc_missed) == (errors.EXIT_OK, errors.EXIT_CHECK_FAILED)
    # --quiet: the verdict line only, with the code it exits with
    for out, rc, verdict in ((out_met, rc_met, "pass"), (out_missed, rc_missed, "requirement not met")):
        assert out.count("\n") == 1 and out.startswith(f"verdict: {verdict} ") and out.endswith(f"-> exit {rc}\n"), out


@pytest.mark.req("HAR-11", "HAR-12")
def test_bad_input_exits_2_with_one_line_naming_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    build = str(_build())
    cases: list[tuple[list[str], list[str]]] = [
        (["run", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")], ["scenario", "none.toml", "not found"]),
        (["run", str(tmp_path), "--out", str(tmp_path / "o")], ["is a folder", "scenario file"]),
        (["run", str(MAIN), "--link", "inproc", "--out", str(tmp_path / "o"), "--build", build,
          "--set", "fsw.kd_typo=1"], ["fsw.kd_typo"]),
        (["mc", str(tmp_path / "none.toml"), "--out", str(tmp_path / "mc")], ["campaign", "none.toml", "not found"]),
        (["mc", str(MAIN), "--out", str(tmp_path / "mc"), "--variant", "f64,f16"], ["--variant", "f16"]),
        (["compare", str(tmp_path / "nothing")], ["DIR", "nothing", "not a folder"]),
        (["replay", str(tmp_path)], ["sim_summary.json"]),
    ]
    for argv, words in cases:
        assert cli.main(argv) == errors.EXIT_USAGE, argv
        line = _one_error_line(capsys.readouterr().err, argv[0])
        for w in words:
            assert w in line, (w, line)


@pytest.mark.req("HAR-11", "HAR-12")
def test_missing_build_exits_2_and_says_what_to_build(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    empty = tmp_path / "build"
    empty.mkdir()
    assert cli.main(["run", str(MAIN), "--out", str(tmp_path / "o"), "--build", str(empty)]) == errors.EXIT_USAGE
    line = _one_error_line(capsys.readouterr().err, "run")
    assert f"{empty}/sim/adcs_sim_node_f64 missing" in line and "cmake --build" in line, line
    assert cli.main(["run", str(MAIN), "--out", str(tmp_path / "o"), "--build", str(tmp_path / "nope")]) == 2
    assert "--build" in _one_error_line(capsys.readouterr().err, "run")
    monkeypatch.setenv("ADCS_BUILD_DIR", str(tmp_path / "absent"))
    assert cli.main(["run", str(MAIN), "--out", str(tmp_path / "o")]) == errors.EXIT_USAGE
    line = _one_error_line(capsys.readouterr().err, "run")
    assert "ADCS_BUILD_DIR" in line and "absent" in line, line
    assert issubclass(paths.BuildNotFoundError, errors.UsageError)


@pytest.mark.req("HAR-12")
def test_output_folder_that_is_a_file_or_not_writable_is_refused_before_the_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    started: list[Any] = []
    monkeypatch.setattr(runner, "run_scenario", lambda *a, **k: started.append(a))
    a_file = tmp_path / "taken"
    a_file.write_text("x")
    for out, words in ((a_file, ["--out", "taken", "not a folder"]),
                       (Path("/proc/self/adcs-out"), ["--out", "/proc/self/adcs-out", "cannot write"])):
        assert cli.main(["run", str(MAIN), "--out", str(out)]) == errors.EXIT_USAGE
        line = _one_error_line(capsys.readouterr().err, "run")
        for w in words:
            assert w in line, (w, line)
    assert cli.main(["seeds", "--out", str(a_file)]) == errors.EXIT_USAGE
    assert "--out" in _one_error_line(capsys.readouterr().err, "seeds")
    assert started == [] and a_file.read_text() == "x"


def _raising(exc: BaseException) -> Any:
    def f(*_a: Any, **_k: Any) -> Any:
        raise exc
    return f


@pytest.mark.req("HAR-12")
def test_os_errors_name_the_file_and_exit_2_or_3(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """A file the command cannot read is bad input (2); a write that fails for lack of space is a failed run (3)."""
    missing = tmp_path / "gone" / "metrics.json"

    def reads_a_missing_file(*_a: Any, **_k: Any) -> Any:
        return missing.read_text()  # a real FileNotFoundError, with its file name
    monkeypatch.setattr(runner, "analyse", reads_a_missing_file)
    assert cli.main(["report", str(tmp_path)]) == errors.EXIT_USAGE
    line = _one_error_line(capsys.readouterr().err, "report")
    assert f"{missing}: No such file or directory" in line, line
    full = OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "run.lcmlog"))
    monkeypatch.setattr(runner, "analyse", _raising(full))
    assert cli.main(["report", str(tmp_path)]) == errors.EXIT_RUN_FAILED
    line = _one_error_line(capsys.readouterr().err, "report")
    assert "run.lcmlog: No space left on device" in line, line


@pytest.mark.req("HAR-12")
def test_internal_error_is_one_line_and_debug_shows_the_traceback(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(runner, "analyse", _raising(ZeroDivisionError("float division by zero")))
    assert cli.main(["report", str(tmp_path)]) == errors.EXIT_RUN_FAILED
    line = _one_error_line(capsys.readouterr().err, "report")
    assert "internal error: ZeroDivisionError: float division by zero (run with --debug" in line, line
    for argv in (["--debug", "report", str(tmp_path)], ["report", str(tmp_path), "--debug"]):
        with pytest.raises(ZeroDivisionError):
            cli.main(argv)
    monkeypatch.setattr(runner, "analyse", _raising(errors.RunFailed("sim node exited 3: disk full")))
    assert cli.main(["report", str(tmp_path)]) == errors.EXIT_RUN_FAILED
    assert _one_error_line(capsys.readouterr().err, "report").endswith("error: sim node exited 3: disk full")
    from adcs_harness.mc import exec as mce
    monkeypatch.setattr(runner, "analyse", _raising(mce.McError("out/mc is in use by another campaign")))
    assert cli.main(["report", str(tmp_path)]) == errors.EXIT_USAGE  # an output folder in use: bad input
    assert "in use by another campaign" in _one_error_line(capsys.readouterr().err, "report")
    monkeypatch.setattr(runner, "analyse", _raising(KeyboardInterrupt()))
    assert cli.main(["report", str(tmp_path)]) == errors.EXIT_INTERRUPTED == 130
    assert capsys.readouterr().err == "adcs report: interrupted\n"


@pytest.mark.req("HAR-14")
def test_quiet_silences_progress_and_chatter_and_progress_can_be_forced(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """The run's progress callback drives a bar in steps on stderr when forced; --quiet (before or after the
    subcommand) and --no-progress drop it; --quiet also drops every line but the verdict."""
    m = {"scenario": "s", "variant": "f64", "link": "inproc", "steps": 400, "steps_per_s": 1e4, "overrides": [],
         "requirement_deg": 0.5, "settling_time_s": 1.0, "steady_state_band_deg": [0.1, 0.1, 0.1],
         "final_error_deg": 0.1, "requirement_met": True, "verdict": "pass", "link_clean": True}

    def fake_run(scenario: Path, out: Path, variant: str, link: str, build: Any, progress: Any, *_a: Any,
                 **_k: Any) -> runner.RunResult:
        for k in range(0, 401, 100):
            progress(k, 400)
        return runner.RunResult(out, m, out / "report.html")
    monkeypatch.setattr(runner, "run_scenario", fake_run)
    argv = ["run", str(MAIN), "--out", str(tmp_path / "o")]
    assert cli.main(["--progress", *argv]) == errors.EXIT_OK
    cap = capsys.readouterr()
    assert re.search(r"400/400 \[.*step/s", cap.err) and len(cap.out.splitlines()) == 4, cap
    for extra in (["--progress", "--quiet"], ["--progress", "--no-progress"]):
        assert cli.main([*argv, *extra]) == errors.EXIT_OK
        cap = capsys.readouterr()
        assert cap.err == "", (extra, cap.err)
        assert len(cap.out.splitlines()) == (1 if "--quiet" in extra else 4), cap.out


@pytest.mark.req("HAR-11")
def test_every_help_lists_the_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    ap = cli.build_parser()
    subs = next(a for a in ap._actions if a.dest == "cmd").choices  # type: ignore[attr-defined]
    assert {"run", "compare", "replay", "report", "regress", "seeds", "estimators", "mc", "mc-rerun",
            "review", "analyze"} <= set(subs)
    for name, parser in [("adcs", ap), *subs.items()]:
        text = parser.format_help()
        wanted = CODES.values() if name in ("adcs", "run") else (errors.EXIT_OK, errors.EXIT_CHECK_FAILED,
                                                                   errors.EXIT_USAGE, errors.EXIT_RUN_FAILED)
        for code in wanted:
            assert re.search(rf"(?m)^  {code} +\S", text), (name, code)
    assert "--debug" in subs["run"].format_help() and "--quiet" in ap.format_help()


@pytest.mark.req("HAR-13")
def test_version_names_the_package_and_the_checkouts_revision(capsys: pytest.CaptureFixture[str]) -> None:
    from adcs_harness import __version__

    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True).stdout.strip() != ""
    assert rev.returncode == 0, rev.stderr
    assert capsys.readouterr().out == (f"adcs {__version__} (git {rev.stdout.strip()}"
                                       f"{', dirty' if dirty else ''})\n")


@pytest.mark.req("HAR-13")
def test_repo_root_from_adcs_root_or_refused_with_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ADCS_ROOT", str(ROOT))
    assert paths.repo_root() == ROOT
    monkeypatch.setenv("ADCS_ROOT", str(tmp_path))
    with pytest.raises(errors.UsageError, match=r"ADCS_ROOT=.* is not an ADCS checkout .*: point it at"):
        paths.repo_root()
    assert paths.find_repo_root() is None


@pytest.mark.req("HAR-11")
def test_sigterm_stops_a_run_with_exit_130_and_no_process_left(tmp_path: Path) -> None:
    """SIGTERM during a run over LCM: the run's processes are killed, one line, exit 130."""
    import os
    import signal
    import sys
    import time

    out = tmp_path / "o"
    env = {**os.environ, "ADCS_BUILD_DIR": str(_build())}
    proc = subprocess.Popen([sys.executable, "-m", "adcs_harness", "run", str(MAIN), "--link", "lcm", "--out",
                             str(out), "--realtime", "1"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (out / "sim_node.log").is_file() and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(2.0)  # the nodes are up and stepping (300 s of sim time at 1x wall-clock time)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == errors.EXIT_INTERRUPTED, (stdout, stderr)
    last = stderr.strip().splitlines()[-1]  # one line: what stopped it and that the folder is incomplete
    assert last.startswith("adcs run: ") and "interrupted" in last and "incomplete" in last, stderr
    left = subprocess.run(["pgrep", "-f", str(out)], capture_output=True, text=True).stdout.split()
    assert left == [], left  # no node of this run outlives the command
