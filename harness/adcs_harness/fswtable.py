"""The FSW parameter table as the flight core checks it: fsw_table.toml -> image values, CRC-32, fsw_table_t.

The registry (fsw/inc/adcs/adcs_table_fields.h) is read from ``adcs_table_tool --json`` (`registry()`): its
fields in table order, each with its kind, element count and, for an enum, the value names ("|" between
values, numbered from the field's lo, "," between aliases of one value). fsw_table.toml (``adcs_sim_node_<v>
SCENARIO --print-fsw-table``, ``adcs_table_tool --default-toml``) holds an [id] (layout_version, version,
crc32) and a [table] with every field in its stored unit: enums by name, flags as true/false, matrices as rows.

The CRC-32 is the flight core's (adcs_table_image_crc, docs/tables.md): zlib's CRC-32 of the canonical
encoding, every element of every field in registry order, big endian: real, cov and hgain elements as the
IEEE 754 double bit pattern, int, bool and enum elements as int32, time elements as int64 [us].
"""

from __future__ import annotations

import math
import os
import struct
import subprocess
import tomllib
import zlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping, Sequence, Union

from .paths import BuildNotFoundError, build_dir

FILE_NAME = "fsw_table.toml"
DOUBLE_KINDS = ("real", "cov", "hgain")
INT32_KINDS = ("int", "bool", "enum")
INT64_KINDS = ("time",)
_FORMAT = {**{k: ">d" for k in DOUBLE_KINDS}, **{k: ">i" for k in INT32_KINDS}, **{k: ">q" for k in INT64_KINDS}}

Value = Union[float, int]


class TableError(ValueError):
    """A table document that does not fit the registry; the one-line message names the field."""


@dataclass(frozen=True)
class Field:
    """One registry field (adcs_table_tool --json)."""

    index: int                 # registry index (the status message's `field`)
    name: str                  # table field: fsw_table.toml key, fsw_table_t member
    kind: str                  # real, cov, hgain, int, bool, enum, time
    count: int                 # elements
    lo: float
    hi: float
    enums: tuple[tuple[str, ...], ...]  # enum value names from lo on, aliases of a value together; () otherwise
    key: str                   # the scenario's [fsw] key ("" when not set there)

    def enum_value(self, name: str) -> int:
        for i, aliases in enumerate(self.enums):
            if name in aliases:
                return int(self.lo) + i
        choices = ", ".join(a for aliases in self.enums for a in aliases)
        raise TableError(f"fsw table '{self.name}': expected one of {choices}, got {name!r}")


@dataclass(frozen=True)
class Registry:
    layout_version: int
    fields: tuple[Field, ...]
    rules: tuple[str, ...]     # ADCS_TABLE_RULE_* names by value

    def field(self, name: str) -> Field:
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(f"no table field {name!r} in the registry")

    def rule(self, name: str) -> int:
        """The value of an ADCS_TABLE_RULE_* by its name ("bound" -> 2)."""
        return self.rules.index(name)


def parse_registry(doc: Mapping[str, Any]) -> Registry:
    """The Registry of a parsed ``adcs_table_tool --json`` document."""
    fields = []
    for i, f in enumerate(doc["fields"]):
        enums = tuple(tuple(v.split(",")) for v in f["enums"].split("|")) if f.get("enums") else ()
        fields.append(Field(index=i, name=f["name"], kind=f["kind"], count=int(f["count"]), lo=float(f["lo"]),
                            hi=float(f["hi"]), enums=enums, key=f.get("key", "")))
        if f["kind"] not in _FORMAT:
            raise TableError(f"registry field {f['name']!r}: unknown kind {f['kind']!r}")
    return Registry(layout_version=int(doc["layout_version"]), fields=tuple(fields),
                    rules=tuple(doc.get("rules", ())))


def table_tool(build: Path | None = None) -> Path:
    path = (build or build_dir()) / "fsw" / "table" / "adcs_table_tool"
    if not os.access(path, os.X_OK):
        raise BuildNotFoundError(f"{path} missing: build it with 'cmake --build {path.parents[2]} --target "
                                 "adcs_table_tool'")
    return path


@lru_cache(maxsize=8)
def _registry_of(tool: str, mtime_ns: int) -> Registry:
    import json

    out = subprocess.run([tool, "--json"], check=True, capture_output=True, text=True).stdout
    return parse_registry(json.loads(out))


def registry(build: Path | None = None) -> Registry:
    """The registry of the build's flight core (adcs_table_tool --json; read once per tool binary)."""
    tool = table_tool(build)
    return _registry_of(str(tool), os.stat(tool).st_mtime_ns)


def load(source: Mapping[str, Any] | str | os.PathLike[str]) -> dict[str, Any]:
    """The fsw_table.toml document (a path, or the parsed document itself); TableError without a [table]."""
    if isinstance(source, Mapping):
        doc = dict(source)
    else:
        try:
            with open(source, "rb") as f:
                doc = tomllib.load(f)
        except tomllib.TOMLDecodeError as exc:
            raise TableError(f"{source}: not TOML: {exc}") from None
    if not isinstance(doc.get("table"), Mapping):
        raise TableError(f"{source if not isinstance(source, Mapping) else 'fsw table'}: no [table]")
    return doc


def id_int(v: Any) -> int:
    """An [id] number as an int ("0x2184a185" as written by the core, or a TOML integer)."""
    return int(v, 0) if isinstance(v, str) else int(v)


def signed32(v: int) -> int:
    """A 32-bit value as the int32 the LCM messages carry (0x9184a185 -> -1853578875)."""
    v &= 0xFFFFFFFF
    return v - (1 << 32) if v >= 1 << 31 else v


def _flatten(v: Any) -> list[Any]:
    if isinstance(v, (list, tuple)):
        return [x for e in v for x in _flatten(e)]
    return [v]


def _element(f: Field, v: Any) -> Value:
    if f.kind == "enum":
        if isinstance(v, str):
            return f.enum_value(v)
        raise TableError(f"fsw table '{f.name}': expected a value name, got {v!r}")
    if f.kind == "bool":
        if isinstance(v, bool):
            return int(v)
        raise TableError(f"fsw table '{f.name}': expected true or false, got {v!r}")
    if f.kind in ("int", "time"):
        if isinstance(v, int) and not isinstance(v, bool):
            return v
        raise TableError(f"fsw table '{f.name}': expected an integer, got {v!r}")
    if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v)):
        return float(v)
    raise TableError(f"fsw table '{f.name}': expected a finite number, got {v!r}")


def image_values(table: Mapping[str, Any], reg: Registry) -> dict[str, list[Value]]:
    """Every field's elements as the image stores them (registry order; matrices row by row, enums and flags
    as integers). `table`: the [table] or the whole document. Every registry field must be there, no other."""
    t = table.get("table", table) if isinstance(table.get("table"), Mapping) else table
    names = [f.name for f in reg.fields]
    missing = [n for n in names if n not in t]
    unknown = sorted(set(t) - set(names))
    if missing or unknown:
        raise TableError("fsw table: " + "; ".join(
            ([f"missing field(s) {', '.join(missing)}"] if missing else [])
            + ([f"field(s) {', '.join(unknown)} not in the registry"] if unknown else [])))
    out: dict[str, list[Value]] = {}
    for f in reg.fields:
        elems = _flatten(t[f.name])
        if len(elems) != f.count:
            raise TableError(f"fsw table '{f.name}': expected {f.count} element(s), got {len(elems)}")
        out[f.name] = [_element(f, v) for v in elems]
    return out


def encode(values: Mapping[str, Sequence[Value]], reg: Registry) -> bytes:
    """The canonical encoding the CRC is computed on (big endian, registry order)."""
    return b"".join(struct.pack(_FORMAT[f.kind], v) for f in reg.fields for v in values[f.name])


def crc32(table: Mapping[str, Any], reg: Registry) -> int:
    """CRC-32 of a table (its [table] or document) as the flight core computes it, as an unsigned int."""
    return zlib.crc32(encode(image_values(table, reg), reg)) & 0xFFFFFFFF


def to_lcm(doc: Mapping[str, Any], reg: Registry, adcs: Any, *, utime: int = 0, run_id: int = 0,
           version: int | None = None, crc: int | None = None) -> Any:
    """The fsw_table_t message of a table document (adcs: the generated package, lcmtypes.load()). version and
    crc default to the document's [id] (the CRC computed when the [id] has none); crc is sent as given
    (a wrong one makes the FSW answer STATUS_CORRUPT)."""
    values = image_values(doc, reg)
    ident = doc.get("id", {}) if isinstance(doc.get("id"), Mapping) else {}
    msg = adcs.fsw_table_t()
    msg.utime = utime
    msg.run_id = run_id
    msg.layout_version = int(ident.get("layout_version", reg.layout_version))
    msg.version = int(version if version is not None else ident.get("version", 0))
    if crc is None:
        crc = id_int(ident["crc32"]) if "crc32" in ident else zlib.crc32(encode(values, reg))
    msg.crc32 = signed32(crc)
    for f in reg.fields:
        v = values[f.name]
        setattr(msg, f.name, v[0] if f.count == 1 else list(v))
    return msg
