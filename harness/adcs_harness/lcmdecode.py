"""Vectorised decoding of fixed-size LCM messages: one numpy structured array per channel.

Every type of the interface contract (lcmtypes/*.lcm) has only fixed-size fields, so each message of a type
has the same length and layout: an 8-byte fingerprint followed by the fields in declaration order, big endian
(the LCM type reference). The layout is read from the .lcm files themselves, the fingerprint from the lcm-gen
Python class, so this decoder follows the contract without a hand-written copy of it; a message whose length
or fingerprint does not match is refused, never misread.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .paths import repo_root

_PRIMITIVES = {"int8_t": ">i1", "byte": ">u1", "boolean": ">i1", "int16_t": ">i2", "int32_t": ">i4",
               "int64_t": ">i8", "float": ">f4", "double": ">f8"}
_FIELD = re.compile(r"^\s*(\w+)\s+(\w+)\s*((?:\[\s*\d+\s*\])*)\s*;")
_STRUCT = re.compile(r"^\s*struct\s+(\w+)")


class LayoutError(ValueError):
    """A .lcm declaration this decoder cannot lay out (a variable-size array, a nested or unknown type)."""


@lru_cache(maxsize=None)
def layout(type_name: str, lcm_dir: Path | None = None) -> np.dtype:
    """Big-endian structured dtype of one encoded message of type_name: 'fingerprint' then every field."""
    path = (lcm_dir or repo_root() / "lcmtypes") / f"{type_name}.lcm"
    fields: list[tuple[str, str] | tuple[str, str, tuple[int, ...]]] = [("fingerprint", ">u8")]
    in_struct = False
    for raw in path.read_text().splitlines():
        line = raw.split("//", 1)[0]
        if _STRUCT.match(line):
            in_struct = True
            continue
        if not in_struct or line.strip().startswith("const"):
            continue
        m = _FIELD.match(line)
        if m is None:
            continue
        typ, name, dims = m.groups()
        if typ not in _PRIMITIVES:
            raise LayoutError(f"{path}: field {name} has type {typ}, not a fixed-size primitive")
        shape = tuple(int(d) for d in re.findall(r"\d+", dims))
        fields.append((name, _PRIMITIVES[typ], shape) if shape else (name, _PRIMITIVES[typ]))
    return np.dtype(fields)


def decode(type_name: str, payloads: list[bytes] | list[memoryview], fingerprint: int) -> dict[str, NDArray]:
    """Decode equally typed payloads into columns (native byte order: int64 for integers, float64 for reals).

    Raises ValueError naming the first payload whose size or fingerprint is wrong."""
    dt = layout(type_name)
    for i, p in enumerate(payloads):
        if len(p) != dt.itemsize:
            raise ValueError(f"message {i} of {type_name}: {len(p)} bytes, the type has {dt.itemsize}")
    return decode_joined(type_name, b"".join(payloads), len(payloads), fingerprint)


def decode_joined(type_name: str, buf: bytes, n: int, fingerprint: int) -> dict[str, NDArray]:
    """decode() of n payloads laid end to end in buf, all of one length (ValueError when that is not the type's)."""
    dt = layout(type_name)
    if n and len(buf) != n * dt.itemsize:
        raise ValueError(f"message 0 of {type_name}: {len(buf) // n} bytes, the type has {dt.itemsize}")
    arr = np.frombuffer(buf, dtype=dt)
    bad = np.flatnonzero(arr["fingerprint"] != np.uint64(fingerprint))
    if bad.size:
        raise ValueError(f"message {int(bad[0])} of {type_name}: fingerprint 0x{int(arr['fingerprint'][bad[0]]):016x}, "
                         f"expected 0x{fingerprint:016x}")
    out: dict[str, NDArray] = {}
    for name in dt.names[1:]:
        col = arr[name]
        out[name] = col.astype(np.float64 if col.dtype.kind == "f" else np.int64)
    return out


def field_span(type_name: str, name: str) -> tuple[int, int]:
    """(byte offset, byte size) of field name inside an encoded message of type_name (after the fingerprint)."""
    dt = layout(type_name)
    if name not in dt.names:
        raise KeyError(f"{type_name} has no field {name}")
    sub, off = dt.fields[name][:2]
    return int(off), int(sub.itemsize)


def mask_field(type_name: str, payload: bytes, name: str) -> bytes:
    """payload with field name set to zero bytes (e.g. run_id, the per-run nonce, to compare two runs' messages)."""
    off, size = field_span(type_name, name)
    if len(payload) != layout(type_name).itemsize:
        raise ValueError(f"{type_name}: {len(payload)} bytes, the type has {layout(type_name).itemsize}")
    return payload[:off] + bytes(size) + payload[off + size:]
