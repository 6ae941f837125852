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


def fsw_args(build: Path, variant: str, scenario: Path) -> list[str]:
    out = subprocess.run([str(exe(build, "sim", variant)), str(scenario), "--print-fsw-config"],
                         capture_output=True, text=True, check=True).stdout.split()
    return [a for e in out for a in ("--set", e)]


class Fsw:
    """An FSW node process on a URL; stopped (and reaped) by the fixture."""

    def __init__(self, build: Path, variant: str, url: str, scenario: Path, extra: list[str] | None = None) -> None:
        self.proc = subprocess.Popen([str(exe(build, "fsw", variant)), "--url", url, "--idle-timeout-s", "10",
                                      *(extra or []),
                                      *fsw_args(build, variant, scenario)],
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
