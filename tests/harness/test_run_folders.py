"""Run folders (docs/harness.md, "Run folders"): the lock, the status record run.json, no verdict for an incomplete
run, write errors and signals reported as such, and the bounds on scenario files, run length, disk and orphans.
Real runs of the release build's nodes (short scenarios), real write errors (a file size limit, a tiny tmpfs)."""

from __future__ import annotations

import fcntl
import fnmatch
import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

import pytest

from adcs_harness import errors, rundir, runner
from adcs_harness import scenario as scn
from adcs_harness.paths import repo_root

DATA = Path(__file__).parent / "data"
SHORT = DATA / "short_pd_ekf.toml"  # 8 s at 100 Hz: 800 steps, about 0.85 MB of log
ENV = {**os.environ, "PYTHONPATH": str(repo_root() / "harness")}
# SHORT completes in these tests but cannot settle in a few seconds: `adcs run` exits 1 (requirement missed), the
# code of a completed run; a failed or incomplete one exits 3, bad input 2.
DONE = errors.EXIT_CHECK_FAILED


def _adcs(*args: str, limit_bytes: int | None = None, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """`adcs ARGS` in a child process (optionally under RLIMIT_FSIZE: every write past the limit fails, EFBIG)."""
    def preexec() -> None:
        if limit_bytes is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    return subprocess.run([sys.executable, "-m", "adcs_harness.cli", *args], capture_output=True, text=True,
                          env=ENV, preexec_fn=preexec, timeout=timeout)


def _pids_with(text: str) -> dict[int, str]:
    """Processes (pid: command line) whose command line contains text, this one excepted."""
    out: dict[int, str] = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            state = (d / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if text in cmd and state != "Z":
            out[int(d.name)] = cmd
    return out


def _wait_for(pred, timeout: float = 20.0) -> bool:  # type: ignore[no-untyped-def]
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        time.sleep(0.05)
    return False


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.req("HAR-09")
def test_every_file_a_complete_run_writes_is_one_a_rerun_clears(tmp_path: Path) -> None:
    """A new output that the clearing does not know would survive into the next run and pass for its own."""
    out = tmp_path / "run"
    p = _adcs("run", str(SHORT), "--link", "inproc", "--out", str(out), "--no-progress",
              "--set", "simulation.duration_s=1")
    assert p.returncode == DONE, p.stderr
    assert _adcs("compare", str(out)).returncode in (errors.EXIT_OK, errors.EXIT_CHECK_FAILED)
    assert _adcs("replay", str(out)).returncode == errors.EXIT_OK
    written = {f.name for f in out.iterdir()} - {rundir.LOCK}
    assert {"report.html", "metrics.json", "compare.json", "replay_f64.json", "modes.png"} <= written
    unknown = {n for n in written if n not in rundir.OUTPUTS and not any(fnmatch.fnmatch(n, g)
                                                                           for g in rundir.OUTPUT_GLOBS)}
    assert not unknown, f"outputs a re-run would not clear: {sorted(unknown)}"


@pytest.mark.req("HAR-09")
def test_write_error_makes_an_incomplete_run_without_verdict_and_clears_the_old_one(tmp_path: Path) -> None:
    out = tmp_path / "run"
    ok = _adcs("run", str(SHORT), "--link", "inproc", "--out", str(out), "--no-progress",
               "--set", "simulation.duration_s=1")
    assert ok.returncode == DONE, ok.stderr
    first = json.loads((out / "run.json").read_text())
    assert first["complete"] is True and first["steps"] == first["steps_planned"] == 100
    assert first["sim_exit_code"] == 0 and first["sim_signal"] is None
    (out / "replay_f64.json").write_text("{}")  # outputs of commands on the first run
    (out / "compare.json").write_text("{}")
    (out / "notes.txt").write_text("mine")      # not a run output: stays
    # 200 kB: the 800-step log (about 1 kB a step) fails with EFBIG, a real write error, in the writer's first
    # 256 KiB chunk (near step 240)
    bad = _adcs("run", str(SHORT), "--link", "inproc", "--out", str(out), "--no-progress", limit_bytes=200_000)
    assert bad.returncode == errors.EXIT_RUN_FAILED
    line = _one_line(bad.stderr)
    assert line.startswith("adcs run: error: sim node exited 8 (write error") and "File too large" in line
    rec = json.loads((out / "run.json").read_text())
    assert rec["complete"] is False and rec["sim_exit_code"] == 8 and "File too large" in rec["reason"]
    # the log's writer thread reports the error asynchronously: the loop stops at the step after it sees it, or has
    # already done all 800 steps when the writer was slower than the loop; the run is incomplete either way
    assert rec["steps_planned"] == 800 and 0 < rec["steps"] <= 800
    assert rec["started_utc"] <= rec["ended_utc"]
    names = {p.name for p in out.iterdir()}
    for stale in ("metrics.json", "telemetry.csv", "truth.csv", "attitude_error.png", "replay_f64.json",
                  "compare.json", "run.lcmlog", "sim_summary.json"):
        assert stale not in names, stale  # nothing of the first run passes for this one
    assert "notes.txt" in names and "run.lcmlog.part" in names
    assert "<title>ADCS run INCOMPLETE: " in (out / "report.html").read_text()
    # the partial summary the sim wrote says the same as run.json
    part = json.loads((out / "sim_summary.json.part").read_text())
    assert part["steps"] == rec["steps"] and part["exit_code"] == 8
    for cmd in ("report", "compare"):
        p = _adcs(cmd, str(out))
        assert p.returncode == errors.EXIT_RUN_FAILED, (cmd, p.stderr)
        assert "INCOMPLETE run" in _one_line(p.stderr)
    rp = _adcs("replay", str(out))
    assert f"INCOMPLETE run" in rp.stderr and f"({rec['steps']} of 800 steps)" in rp.stderr
    assert json.loads((out / "replay_f64.json").read_text())["run_complete"] is False


@pytest.mark.req("HAR-09")
def test_a_second_run_into_a_folder_in_use_fails_at_once(tmp_path: Path) -> None:
    out = tmp_path / "run"
    # the first run: 2 s of sim time at 1x wall clock
    first = subprocess.Popen([sys.executable, "-m", "adcs_harness.cli", "run", str(SHORT), "--link", "inproc", "--out",
                              str(out), "--no-progress", "--realtime", "1", "--set", "simulation.duration_s=2"],
                             env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert _wait_for(lambda: (out / "run.lcmlog.part").is_file())
        t0 = time.monotonic()
        second = _adcs("run", str(SHORT), "--link", "inproc", "--out", str(out), "--no-progress")
        assert time.monotonic() - t0 < 15
        assert second.returncode == errors.EXIT_USAGE
        assert _one_line(second.stderr) == (f"adcs run: error: {out} is in use by another run (pid {first.pid}): "
                                            "wait for it to end or choose another --out")
        assert (out / "run.lcmlog.part").is_file()  # the first run's log is untouched
        assert _adcs("report", str(out)).returncode in (errors.EXIT_USAGE, errors.EXIT_RUN_FAILED)
    finally:
        o, e = first.communicate(timeout=60)
    assert first.returncode == DONE, e
    assert json.loads((out / "metrics.json").read_text())["steps"] == 200
    # the lock went with the first run: a third run into the folder is accepted
    fd = os.open(out / ".lock", os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    finally:
        os.close(fd)


@pytest.mark.req("HAR-10")
def test_a_log_that_would_not_fit_is_refused_and_one_that_fits_runs(tmp_path: Path) -> None:
    unshare = shutil.which("unshare")
    probe = subprocess.run([unshare or "unshare", "-rm", "sh", "-c", f"mount -t tmpfs -o size=1m tmpfs {tmp_path}"],
                           capture_output=True)
    if unshare is None or probe.returncode != 0:
        pytest.skip("no unprivileged user+mount namespace here for a small tmpfs")
    disk = tmp_path / "disk"
    disk.mkdir()
    # 32 MiB tmpfs, 16 MiB margin: room for about 16 MiB of log, 15,000 steps of about 1.07 kB
    script = (f"mount -t tmpfs -o size=32m tmpfs {disk} && "
              f"{sys.executable} -m adcs_harness.cli run {SHORT} --link inproc --no-progress --out {disk}/big "
              f"--set simulation.duration_s=300; echo rc=$?; "
              f"{sys.executable} -m adcs_harness.cli run {SHORT} --link inproc --no-progress --out {disk}/small "
              f"--set simulation.duration_s=20; echo rc=$?; "
              f"cat {disk}/big/run.json; ls {disk}/small")
    p = subprocess.run([unshare, "-rm", "sh", "-c", script], capture_output=True, text=True, env=ENV, timeout=300)
    rcs = [ln for ln in p.stdout.splitlines() if ln.startswith("rc=")]
    assert rcs == [f"rc={errors.EXIT_USAGE}", f"rc={DONE}"], p.stdout + p.stderr
    err = [ln for ln in p.stderr.splitlines() if ln.startswith("adcs run: error:")]
    assert len(err) == 1 and "sim node exited 9 (not enough free disk" in err[0]
    assert "MiB needed" in err[0] and "x 30000 steps" in err[0]
    rec = json.loads(p.stdout[p.stdout.index("{"):p.stdout.rindex("}") + 1])
    assert rec["complete"] is False and rec["sim_exit_code"] == 9 and rec["steps"] <= 1  # refused after step 0
    assert "metrics.json" in p.stdout  # the 20 s run fitted


@pytest.mark.req("HAR-10")
def test_a_disk_filling_up_during_the_run_stops_it(tmp_path: Path) -> None:
    unshare = shutil.which("unshare")
    disk = tmp_path / "disk"
    disk.mkdir()
    probe = subprocess.run([unshare or "unshare", "-rm", "sh", "-c", f"mount -t tmpfs -o size=1m tmpfs {disk}"],
                           capture_output=True)
    if unshare is None or probe.returncode != 0:
        pytest.skip("no unprivileged user+mount namespace here for a small tmpfs")
    # 24 MiB: the 3,000-step log (3.2 MB) fits with the 16 MiB margin at the start; 9 MiB written by someone
    # else 1 s into the run leave less than the margin, seen at the check of step 1000 (2 s at 5x wall clock)
    script = (f"mount -t tmpfs -o size=24m tmpfs {disk} && "
              f"{{ {sys.executable} -m adcs_harness.cli run {SHORT} --link inproc --no-progress --out {disk}/run "
              f"--realtime 5 --set simulation.duration_s=30 & }}; pid=$!; sleep 1; "
              f"head -c 9437184 /dev/zero > {disk}/filler; wait $pid; echo rc=$?; cat {disk}/run/run.json")
    p = subprocess.run([unshare, "-rm", "sh", "-c", script], capture_output=True, text=True, env=ENV, timeout=300)
    assert f"rc={errors.EXIT_RUN_FAILED}" in p.stdout, p.stdout + p.stderr
    err = [ln for ln in p.stderr.splitlines() if ln.startswith("adcs run: error:")]
    assert len(err) == 1 and "sim node exited 8" in err[0] and "disk nearly full at step 1000" in err[0]
    rec = json.loads(p.stdout[p.stdout.index("{"):p.stdout.rindex("}") + 1])
    assert rec["complete"] is False and rec["sim_exit_code"] == 8 and rec["steps"] == 1000


@pytest.mark.req("HAR-10")
def test_run_length_is_bounded_unless_allowed(tmp_path: Path) -> None:
    sim, _ = runner.binaries("f64")
    with pytest.raises(errors.UsageError) as exc:
        runner.prepare_scenario(sim, SHORT, tmp_path / "a", ["simulation.duration_s=9e7"])
    msg = str(exc.value)
    assert "9000000000 steps" in msg and "above the maximum of 1000000" in msg and "--allow-long-run" in msg
    assert msg.endswith("(set by --set simulation.duration_s=9e7)")
    # the maximum itself is accepted; with allow_long_run the long one is too (validated only, nothing runs)
    runner.prepare_scenario(sim, SHORT, tmp_path / "b", ["simulation.duration_s=10000"])
    runner.prepare_scenario(sim, SHORT, tmp_path / "c", ["simulation.duration_s=9e7"], allow_long_run=True)
    p = _adcs("run", str(SHORT), "--link", "inproc", "--out", str(tmp_path / "d"), "--no-progress",
              "--set", "simulation.duration_s=10000.01")
    assert p.returncode == errors.EXIT_USAGE and "1000001 steps" in _one_line(p.stderr)
    assert not (tmp_path / "d" / "run.lcmlog.part").exists()


@pytest.mark.req("HAR-10")
def test_scenario_files_are_read_with_a_bound_and_only_when_regular(tmp_path: Path) -> None:
    big = tmp_path / "big.toml"
    big.write_text(SHORT.read_text() + ("# padding\n" * (scn.MAX_BYTES // 10 + 1)))
    dev = tmp_path / "dev.toml"
    dev.symlink_to("/dev/null")
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    with pytest.raises(errors.UsageError, match=r"big.toml: larger than 1024 KiB: not a scenario$"):
        scn.load(big)
    with pytest.raises(errors.UsageError, match=r"dev.toml: not a regular file"):
        scn.load(dev)
    sim, _ = runner.binaries("f64")
    for path, why in ((big, "larger than 1024 KiB"), (dev, "not a regular file"), (fifo, "not a regular file")):
        p = subprocess.run([str(sim), str(path), "--print-fsw-table"], capture_output=True, text=True, timeout=10)
        assert p.returncode == 2 and why in p.stderr.splitlines()[0], (path, p.stderr)
    # just under the bound is read
    ok = tmp_path / "ok.toml"
    text = SHORT.read_text()
    ok.write_text(text + "#" * (scn.MAX_BYTES - len(text.encode()) - 1) + "\n")
    assert ok.stat().st_size == scn.MAX_BYTES and scn.load(ok)["meta"]["name"] == "short_pd_ekf"
    assert subprocess.run([str(sim), str(ok), "--print-fsw-table"], capture_output=True).returncode == 0


@pytest.mark.req("HAR-10")
@pytest.mark.parametrize("link", ["lcm", "inproc"])
def test_a_killed_sim_is_reported_by_its_signal(tmp_path: Path, link: str) -> None:
    out = tmp_path / link
    rc, err = _kill_mid_run(out, ["--link", link], lambda: _sims(out), 0.3, 60)
    assert rc == errors.EXIT_RUN_FAILED
    assert _one_line(err).startswith("adcs run: error: sim node killed by signal SIGKILL")
    rec = json.loads((out / "run.json").read_text())
    assert rec["complete"] is False and rec["sim_signal"] == "SIGKILL" and rec["sim_exit_code"] is None
    assert not (out / "metrics.json").exists()


def _sims(out: Path) -> list[int]:
    return [p for p, c in _pids_with(str(out)).items() if "adcs_sim_node" in c.split()[0]]


def _kill_mid_run(out: Path, args: list[str], victims: Callable[[], list[int]], settle_s: float,
                  timeout_s: float) -> tuple[int, str]:
    """Start a 30 s real-time run of SHORT into out, SIGKILL the processes victims() names once it is logging
    (after settle_s), and return the harness's exit code and stderr."""
    run = subprocess.Popen([sys.executable, "-m", "adcs_harness.cli", "run", str(SHORT), *args, "--out", str(out),
                            "--no-progress", "--realtime", "1", "--set", "simulation.duration_s=30"],
                           env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert _wait_for(lambda: (out / "run.lcmlog.part").is_file() and bool(victims()))
        time.sleep(settle_s)
        for pid in victims():
            os.kill(pid, signal.SIGKILL)
        _, err = run.communicate(timeout=timeout_s)
    finally:
        if run.poll() is None:
            run.kill()
    return run.returncode, err


@pytest.mark.req("HAR-10")
def test_no_node_outlives_a_killed_harness(tmp_path: Path) -> None:
    out = tmp_path / "run"
    run = subprocess.Popen([sys.executable, "-m", "adcs_harness.cli", "run", str(SHORT), "--out", str(out),
                            "--no-progress", "--realtime", "1", "--set", "simulation.duration_s=60"],
                           env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        # the launcher, the sim and the FSW node (its summary path names the folder) are running
        assert _wait_for(lambda: len(_pids_with(str(out))) >= 3 and bool(_sims(out)))
        assert any("adcs_fsw_node" in c for c in _pids_with(str(out)).values())
        os.kill(run.pid, signal.SIGKILL)
        run.wait(timeout=10)
        time.sleep(2.0)
        left = _pids_with(str(out))
    finally:
        for pid in _pids_with(str(out)):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    assert left == {}, left
    assert json.loads((out / "run.json").read_text())["complete"] is False  # written at the start


@pytest.mark.req("HAR-10")
def test_a_scenario_name_with_quote_backslash_and_newline_runs(tmp_path: Path) -> None:
    out = tmp_path / "run"
    name = 'a "quoted" \\ name\nwith a newline\t\x01'
    literal = json.dumps(name)  # a JSON string is a TOML basic string here (\" \\ \n \t \u0001)
    p = _adcs("run", str(SHORT), "--link", "inproc", "--out", str(out), "--no-progress",
              "--set", "simulation.duration_s=0.5", "--set", f"meta.name={literal}")
    assert p.returncode == DONE, p.stderr
    summary = json.loads((out / "sim_summary.json").read_text())
    assert summary["scenario"] == name and summary["steps"] == 50
    assert json.loads((out / "metrics.json").read_text())["scenario"] == name


@pytest.mark.req("HAR-10")
def test_realtime_over_lcm_paces_the_run(tmp_path: Path) -> None:
    out = tmp_path / "run"
    p = _adcs("run", str(SHORT), "--out", str(out), "--no-progress", "--realtime", "4",
              "--set", "simulation.duration_s=1")
    assert p.returncode == DONE, p.stderr
    s = json.loads((out / "sim_summary.json").read_text())
    assert s["link"] == "lcm" and s["steps"] == 100
    assert s["wall_s"] >= 0.99 * (1.0 - 0.01) / 4  # step 99 is due at 0.99 s sim time: 0.2475 s of wall time



@pytest.mark.req("HAR-09")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_an_interrupted_run_is_marked_incomplete_and_exits_130(tmp_path: Path, sig: signal.Signals) -> None:
    out = tmp_path / "run"
    # SIGINT at its default in the child, as in a terminal: a test suite started in the background of a script
    # inherits SIGINT ignored (POSIX, for asynchronous lists), and Python keeps an ignored SIGINT ignored.
    run = subprocess.Popen([sys.executable, "-m", "adcs_harness.cli", "run", str(SHORT), "--link", "inproc", "--out",
                            str(out), "--no-progress", "--realtime", "1", "--set", "simulation.duration_s=30"],
                           env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert _wait_for(lambda: (out / "run.lcmlog.part").is_file() and bool(_sims(out)))
        time.sleep(0.5)
        run.send_signal(sig)
        _, err = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == errors.EXIT_INTERRUPTED, err
    assert "interrupted" in _one_line(err)
    rec = json.loads((out / "run.json").read_text())
    assert rec["complete"] is False and rec["reason"].startswith("interrupted")
    assert rec["steps"] is not None and 0 < rec["steps"] < rec["steps_planned"] == 3000
    assert not (out / "metrics.json").exists() and not (out / "run.lcmlog").exists()
    assert "<title>ADCS run INCOMPLETE: " in (out / "report.html").read_text()
    assert not _sims(out)


@pytest.mark.req("HAR-09")
def test_a_killed_fsw_node_fails_the_run_and_its_report_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "run"

    def fsw() -> list[int]:
        return [p for p, c in _pids_with(str(out)).items() if "adcs_fsw_node" in c.split()[0]]
    rc, err = _kill_mid_run(out, [], fsw, 0.5, 120)
    assert rc == errors.EXIT_RUN_FAILED
    assert "sim node exited 5 (FSW peer dead" in _one_line(err)
    rec = json.loads((out / "run.json").read_text())
    assert rec["complete"] is False and rec["sim_exit_code"] == 5 and 0 < rec["steps"] < rec["steps_planned"]
    assert not (out / "metrics.json").exists()
    rep = _adcs("report", str(out))
    assert rep.returncode == errors.EXIT_RUN_FAILED and "INCOMPLETE run" in _one_line(rep.stderr)
