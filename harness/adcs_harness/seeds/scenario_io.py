"""Scenario templates: read a committed scenario (tomllib), change keys, write TOML back (the subset used)."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path
from typing import Any

from ..paths import repo_root


def load(name: str) -> dict[str, Any]:
    """A committed scenario of scenarios/ as a dict (name without .toml)."""
    with open(repo_root() / "scenarios" / f"{name}.toml", "rb") as f:
        return tomllib.load(f)


def _scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"non-finite number {v} cannot be written to a scenario")
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_scalar(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def _emit(d: dict[str, Any], prefix: str, out: list[str]) -> None:
    plain = {k: v for k, v in d.items() if not isinstance(v, dict) and not _is_table_array(v)}
    for k, v in plain.items():
        out.append(f"{k} = {_scalar(v)}")
    for k, v in d.items():
        name = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            out.append("")
            out.append(f"[{name}]")
            _emit(v, name, out)
        elif _is_table_array(v):
            for item in v:
                out.append("")
                out.append(f"[[{name}]]")
                _emit(item, name, out)


def dumps(d: dict[str, Any]) -> str:
    """TOML text of a scenario dict (tables, arrays of tables, numbers, strings, bools, nested arrays)."""
    out: list[str] = []
    _emit(d, "", out)
    return "\n".join(out).lstrip("\n") + "\n"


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
