"""pytest configuration of the harness tests: the requirement marker (traceability, docs/requirements.md)."""

from __future__ import annotations

import pytest


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "req(*ids): requirements verified")
