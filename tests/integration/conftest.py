"""Fixtures of the end-to-end tests: build tree, executables, a private LCM URL per test.

These tests run inside tools/netns-run (ctest does that), so multicast stays on a private loopback.
"""

from __future__ import annotations

import itertools
import os
import subprocess
import time
from pathlib import Path
from typing import Iterator

import pytest

from adcs_harness.paths import build_dir

DATA = Path(__file__).parent / "data"


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "req(*ids): requirements verified")
_ports = itertools.count(7900 + (os.getpid() % 50) * 20)


@pytest.fixture
def build() -> Path:
    return build_dir()


@pytest.fixture
def url() -> str:
    return f"udpm://239.255.76.67:{next(_ports)}?ttl=0"


def exe(build: Path, kind: str, variant: str) -> Path:
    path = build / ("sim" if kind == "sim" else "fsw/app") / f"adcs_{kind}_node_{variant}"
    if not os.access(path, os.X_OK):
        pytest.fail(f"{path} missing: build target adcs_{kind}_node_{variant}")
    return path


class Fsw:
    """An FSW node process on a URL; stopped (and reaped) by the fixture. It boots with its compiled-in table and
    runs the table the sim sends on ADCS_FSW_TABLE (or a test's own publisher)."""

    def __init__(self, build: Path, variant: str, url: str, extra: list[str] | None = None) -> None:
        self.proc = subprocess.Popen([str(exe(build, "fsw", variant)), "--url", url, "--idle-timeout-s", "10",
                                      *(extra or [])],
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        time.sleep(0.1)

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=5)


@pytest.fixture
def fsw_factory() -> Iterator[list[Fsw]]:
    procs: list[Fsw] = []
    yield procs
    for p in procs:
        p.kill()
