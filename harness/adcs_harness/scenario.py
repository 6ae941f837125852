"""Scenario files: load, apply `--set KEY=VALUE` overrides, resolve relative paths, write the resolved copy.

KEY is the dotted TOML path into the scenario, with array indices from 0 (``fsw.kd``,
``actuators.wheel[1].torque_max_Nm``, ``spacecraft.inertia_kg_m2[2]``, ``fsw.model.wheel[0].axis_B``);
VALUE is a TOML literal, parsed as ``tomllib.loads("v = " + VALUE)`` (strings in quotes: ``'"mekf"'``).
A key missing from a table is added (tables on the way are created); the sim's loader then accepts or
refuses it exactly as if it were in the file. An index past the end of an array, a path through a value
that is not a table, a malformed KEY and a VALUE that is not a TOML literal are OverrideError.

The resolved scenario (``OUT/scenario.resolved.toml``, what `adcs run` hands to the sim) is the original
with the overrides applied, relative paths made absolute (against the original's folder, as the sim's
loader resolves them) and ``[meta] source`` / ``[meta] overrides`` recording where it came from.
"""

from __future__ import annotations

import copy
import os
import re
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence, Union

import tomli_w

from .errors import UsageError

RESOLVED_NAME = "scenario.resolved.toml"
MAX_BYTES = 1024 * 1024  # largest scenario file read (the sim's loader has the same bound: kMaxScenarioBytes)
# Scenario keys holding a file path, resolved by the sim against the scenario file's folder (sim/src/scenario.cpp).
PATH_KEYS: tuple[tuple[str, ...], ...] = (("openloop", "torque_csv"),)

Segment = Union[str, int]  # a table key or an array index

_KEY_RE = re.compile(r"[A-Za-z0-9_-]+")
_INDEX_RE = re.compile(r"\[(\d+)\]")


class OverrideError(ValueError):
    """A --set option that cannot be applied; the one-line message names the option, the key and the fault."""


@dataclass(frozen=True)
class Override:
    """One parsed --set option."""

    text: str                     # as given: KEY=VALUE
    key: str                      # KEY
    path: tuple[Segment, ...]     # KEY split into table keys and array indices
    value: Any                    # VALUE parsed as a TOML literal


def _fail(text: str, what: str) -> OverrideError:
    shown = text if text.isprintable() else repr(text)  # the message stays one line
    return OverrideError(f"--set {shown}: {what}")


def parse_key(key: str, text: str | None = None) -> tuple[Segment, ...]:
    """``a.b[1].c`` -> ("a", "b", 1, "c"); OverrideError for anything else (quoted keys are not supported)."""
    opt = text if text is not None else key
    if not key:
        raise _fail(opt, "empty KEY (expected KEY=VALUE, KEY a dotted path such as fsw.kd)")
    path: list[Segment] = []
    for part in key.split("."):
        m = _KEY_RE.match(part)
        if m is None:
            raise _fail(opt, f"malformed KEY {key!r}: segment {part!r} does not start with a bare TOML key "
                             "(letters, digits, _ and -)")
        path.append(m.group(0))
        rest = part[m.end():]
        while rest:
            im = _INDEX_RE.match(rest)
            if im is None:
                raise _fail(opt, f"malformed KEY {key!r}: {rest!r} after {m.group(0)!r} is neither '.' nor "
                                 "an index [N] (N a non-negative integer)")
            path.append(int(im.group(1)))
            rest = rest[im.end():]
    return tuple(path)


def parse_value(value: str, text: str) -> Any:
    """VALUE as a TOML literal; OverrideError naming the option when it is not exactly one."""
    try:
        doc = tomllib.loads("v = " + value)
    except tomllib.TOMLDecodeError as exc:
        hint = " (a string needs its quotes: --set fsw.estimator='\"mekf\"')" if value and value[0] not in "[{'\"" else ""
        raise _fail(text, f"VALUE {value!r} is not a TOML literal: {exc}{hint}") from None
    if list(doc) != ["v"]:
        raise _fail(text, f"VALUE {value!r} is not a single TOML literal")
    return doc["v"]


def parse_override(text: str) -> Override:
    """Parse one KEY=VALUE (the first '=' separates them)."""
    key, sep, value = text.partition("=")
    if not sep:
        raise _fail(text, "expected KEY=VALUE")
    key = key.strip()
    path = parse_key(key, text)
    return Override(text=text, key=key, path=path, value=parse_value(value.strip(), text))


def format_path(path: Sequence[Segment]) -> str:
    """("actuators", "wheel", 1) -> "actuators.wheel[1]"."""
    out = ""
    for seg in path:
        out += f"[{seg}]" if isinstance(seg, int) else (f".{seg}" if out else seg)
    return out


def _type_name(v: Any) -> str:
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return "an array"
    return {bool: "a boolean", int: "an integer", float: "a float", str: "a string"}.get(type(v), type(v).__name__)


def apply_override(doc: dict[str, Any], ov: Override) -> None:
    """Set ov.value at ov.path in doc (in place)."""
    cur: Any = doc
    for i, seg in enumerate(ov.path):
        last = i == len(ov.path) - 1
        where = format_path(ov.path[:i]) or "the scenario"
        if isinstance(seg, int):
            if not isinstance(cur, list):
                raise _fail(ov.text, f"{where} is {_type_name(cur)}, not an array: cannot take index [{seg}]")
            if seg >= len(cur):
                raise _fail(ov.text, f"index [{seg}] past the end of {where} ({len(cur)} element(s), indices from 0)")
            if last:
                cur[seg] = copy.deepcopy(ov.value)
            else:
                cur = cur[seg]
        else:
            if not isinstance(cur, dict):
                hint = f" (an element of it is: {where}[0].{seg})" if isinstance(cur, list) and cur and all(
                    isinstance(x, dict) for x in cur) else ""
                raise _fail(ov.text, f"{where} is {_type_name(cur)}, not a table: cannot take key {seg!r}{hint}")
            if last:
                cur[seg] = copy.deepcopy(ov.value)
            elif seg in cur:
                cur = cur[seg]
            elif isinstance(ov.path[i + 1], int):
                raise _fail(ov.text, f"{format_path(ov.path[:i + 1])} does not exist: cannot take index "
                                     f"[{ov.path[i + 1]}] (only keys of tables are added)")
            else:
                cur[seg] = {}  # a missing table on the way is added
                cur = cur[seg]


def apply_overrides(doc: dict[str, Any], overrides: Sequence[str | Override]) -> dict[str, Any]:
    """Copy of doc with every override applied in order (a later one wins)."""
    out = copy.deepcopy(doc)
    for o in overrides:
        apply_override(out, o if isinstance(o, Override) else parse_override(o))
    return out


class ScenarioFileError(UsageError):
    """A scenario path that is not a regular file of at most MAX_BYTES, or not TOML."""


def read_text(path: Path) -> str:
    """The text of a scenario file, read with a bound: ScenarioFileError for a device, FIFO or folder (never
    read: a link to /dev/zero would never end), a file over MAX_BYTES, or text that is not UTF-8."""
    try:
        # O_NONBLOCK: a FIFO opens at once (and is then refused) instead of waiting for a writer
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise ScenarioFileError(f"{path}: cannot open the scenario: {exc.strerror}") from None
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise ScenarioFileError(f"{path}: not a regular file (a device, FIFO or folder is never read as a "
                                    "scenario)")
        data = f.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise ScenarioFileError(f"{path}: larger than {MAX_BYTES // 1024} KiB: not a scenario")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioFileError(f"{path}: not UTF-8 text ({exc})") from None


def load(path: Path) -> dict[str, Any]:
    """A scenario file as a dict (tomllib); ScenarioFileError (a ValueError) naming the file when it is not a
    regular file of at most MAX_BYTES or not TOML."""
    text = read_text(path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioFileError(f"{path}: TOML parse error: {exc}") from None


def absolute_paths(doc: dict[str, Any], base: Path) -> dict[str, Any]:
    """Copy of doc with the relative file paths of PATH_KEYS made absolute against base (the scenario's folder)."""
    out = copy.deepcopy(doc)
    for keys in PATH_KEYS:
        cur: Any = out
        for k in keys[:-1]:
            cur = cur.get(k) if isinstance(cur, dict) else None
        if isinstance(cur, dict) and isinstance(cur.get(keys[-1]), str) and cur[keys[-1]]:
            p = Path(cur[keys[-1]])
            if not p.is_absolute():
                cur[keys[-1]] = str((base / p).resolve())
    return out


def resolve(scenario: Path, overrides: Sequence[str] = ()) -> dict[str, Any]:
    """The resolved scenario: scenario + overrides, relative paths absolute, [meta] source (the scenario's
    absolute path) and [meta] overrides (the option texts, in order) added."""
    scenario = Path(scenario).resolve()
    parsed = [parse_override(o) for o in overrides]  # every option checked before any is applied
    doc = absolute_paths(apply_overrides(load(scenario), parsed), scenario.parent)
    m = doc.setdefault("meta", {})
    if not isinstance(m, dict):
        raise ValueError(f"{scenario}: 'meta' is {_type_name(m)}, not a table")
    m["source"] = str(scenario)
    m["overrides"] = [o.text for o in parsed]
    return doc


def dumps(doc: dict[str, Any]) -> str:
    return tomli_w.dumps(doc)


def write(doc: dict[str, Any], path: Path) -> Path:
    """Write doc as TOML (tomli-w; tomllib reads back the same dict)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(dumps(doc))
    return path


def run_record(out_dir: Path) -> tuple[str | None, list[str]]:
    """(source scenario, overrides) of a run folder: [meta] of its scenario.resolved.toml; (None, []) for a
    folder without that file or without [meta] source."""
    path = Path(out_dir) / RESOLVED_NAME
    if not path.is_file():
        return None, []
    meta = load(path).get("meta", {})
    if not isinstance(meta, dict) or "source" not in meta:
        return None, []
    return str(meta["source"]), [str(o) for o in meta.get("overrides", [])]
