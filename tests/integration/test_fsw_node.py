"""The FSW node's own command line and exits: a bad option value is a usage error that names it, a signal is a
stop (exit 0, with the run's totals), silence past --idle-timeout-s is exit 4."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import exe

pytestmark = pytest.mark.req("HAR-10")

EXIT_USAGE, EXIT_IDLE = 2, 4


@pytest.mark.parametrize("value", ["5x", "", "nan", "inf", "0", "-1", "1e10"])
def test_a_bad_idle_timeout_is_a_usage_error_naming_it(build: Path, url: str, value: str) -> None:
    p = subprocess.run([str(exe(build, "fsw", "f64")), "--url", url, "--idle-timeout-s", value],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == EXIT_USAGE
    assert f"--idle-timeout-s needs a number of seconds > 0, got '{value}'" in p.stderr


def test_sigterm_is_a_stop_with_the_totals(build: Path, url: str) -> None:
    p = subprocess.Popen([str(exe(build, "fsw", "f64")), "--url", url, "--idle-timeout-s", "20"],
                         stderr=subprocess.PIPE, text=True)
    time.sleep(0.5)  # in its wait for traffic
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
