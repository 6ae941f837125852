"""Scenario templates: read a committed scenario (tomllib), change keys, write TOML back (tomli-w)."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path
from typing import Any

import tomli_w

from ..paths import repo_root


def load(name: str) -> dict[str, Any]:
    """A committed scenario of scenarios/ as a dict (name without .toml)."""
    with open(repo_root() / "scenarios" / f"{name}.toml", "rb") as f:
        return tomllib.load(f)


def _check_finite(v: Any, key: str) -> None:
    """A scenario holds no NaN or inf (the sim refuses them): ValueError naming the key."""
    if isinstance(v, float) and not math.isfinite(v):
        raise ValueError(f"non-finite number {v} at {key} cannot be written to a scenario")
    if isinstance(v, dict):
        for k, x in v.items():
            _check_finite(x, f"{key}.{k}" if key else k)
    elif isinstance(v, (list, tuple)):
        for i, x in enumerate(v):
            _check_finite(x, f"{key}[{i}]")


def dumps(d: dict[str, Any]) -> str:
    """TOML text of a scenario dict (tomli-w: tables, arrays of tables, numbers, strings, bools, nested
    arrays); tomllib reads back the same dict."""
    _check_finite(d, "")
    return tomli_w.dumps(d)


def derive(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """Copy of base with dotted keys set ("initial.q_BN": [...]); a value None deletes the key."""
    d = copy.deepcopy(base)
    for dotted, v in changes.items():
        parts = dotted.split(".")
        cur = d
        for p in parts[:-1]:
            cur = cur.setdefault(p, {})
        if v is None:
            cur.pop(parts[-1], None)
        else:
            cur[parts[-1]] = copy.deepcopy(v)
    return d


def write(d: dict[str, Any], path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(dumps(d))
    return path
