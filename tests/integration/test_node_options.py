"""The FSW and sim nodes' own command lines and exits (the PIL bridge's: tests/target/test_pil_serial.py): a bad
option value is a usage error (exit 2) that names the option and the range; the FSW node stops on a signal (exit 0,
with the run's totals) and exits 4 after --idle-timeout-s of silence."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import DATA, exe

pytestmark = pytest.mark.req("HAR-10")

EXIT_USAGE, EXIT_IDLE = 2, 4


@pytest.mark.parametrize("value", ["5x", "", "nan", "inf", "0", "-1", "1e10"])
def test_a_bad_idle_timeout_is_a_usage_error_naming_it(build: Path, url: str, value: str) -> None:
    p = subprocess.run([str(exe(build, "fsw", "f64")), "--url", url, "--idle-timeout-s", value],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == EXIT_USAGE
    assert f"--idle-timeout-s needs a number of seconds > 0, got '{value}'" in p.stderr


def _wait_until_catching(pid: int, sig: int, timeout_s: float = 20.0) -> None:
    """Until the process catches sig (its bit in SigCgt of /proc/PID/status): a signal sent before would kill it."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:") and (int(line.split()[1], 16) >> (sig - 1)) & 1:
                return
        time.sleep(0.01)
    pytest.fail(f"process {pid} did not install its handler of signal {sig} within {timeout_s} s")


def test_sigterm_is_a_stop_with_the_totals(build: Path, url: str) -> None:
    p = subprocess.Popen([str(exe(build, "fsw", "f64")), "--url", url, "--idle-timeout-s", "20"],
                         stderr=subprocess.PIPE, text=True)
    _wait_until_catching(p.pid, signal.SIGTERM)  # its handler is in place: it is in its wait for traffic
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=10)
    assert p.returncode == 0, err
    assert "0 steps run" in err and "LCM error" not in err


def test_silence_past_the_idle_timeout_is_exit_4(build: Path, url: str) -> None:
    t0 = time.monotonic()
    p = subprocess.run([str(exe(build, "fsw", "f64")), "--url", url, "--idle-timeout-s", "0.5"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == EXIT_IDLE, p.stderr
    assert "no traffic for 0.5 s, exiting" in p.stderr
    assert time.monotonic() - t0 >= 0.5


@pytest.mark.parametrize("option,value,why", [
    ("--timeout-ms", "5x", "a number in [1, 3600000]"),
    ("--timeout-ms", "0", "a number in [1, 3600000]"),
    ("--timeout-ms", "1.5", "a whole number"),
    ("--retries", "-1", "a number in [0, 1000000]"),
    ("--realtime", "inf", "a number in [0, 1000000]"),
    ("--realtime", "nan", "a number in [0, 1000000]"),
    ("--disk-margin-mb", "", "a number in [0, 1000000000]"),
])
def test_a_bad_sim_option_value_is_a_usage_error_naming_it(build: Path, option: str, value: str, why: str) -> None:
    p = subprocess.run([str(exe(build, "sim", "f64")), str(DATA / "short_pd_ekf.toml"), "--link", "inproc",
                        option, value], capture_output=True, text=True, timeout=30)
    assert p.returncode == EXIT_USAGE
    assert p.stderr.splitlines()[0] == f"adcs_sim_node: {option} needs {why}, got '{value}'"

