"""PIL tests: skipped as a whole (exit 77, ctest "Skipped") when the toolchain or QEMU is absent."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "req(*ids): requirements verified (docs/requirements.md)")
    reason = os.environ.get("ADCS_PIL_SKIP")
    if reason:
        pytest.exit(f"PIL tests not run: {reason}", returncode=77)
