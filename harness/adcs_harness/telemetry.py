"""Decode an LCM event log of a run into per-channel tables of numpy arrays, aligned by FSW step."""

from __future__ import annotations

import csv
import struct
from dataclasses import dataclass, field
from pathlib import Path

import lcm
import numpy as np
from numpy.typing import NDArray

from . import lcmdecode, lcmtypes

class LogError(RuntimeError):
    """The log is missing, unreadable, or holds a message that does not decode as its channel's type."""


@dataclass
class Table:
    """Messages of one channel: ``columns[name]`` is an array with one row per message, in log order."""

    channel: str
    columns: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    def __len__(self) -> int:
        return 0 if not self.columns else int(next(iter(self.columns.values())).shape[0])

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.columns[name]

    def last_per_step(self) -> "Table":
        """Keep the last message of each step (re-published steps appear more than once), sorted by step."""
        if len(self) == 0:
            return self
        steps = self.columns["step"]
        # index of the last occurrence of each step value
        _, rev_idx = np.unique(steps[::-1], return_index=True)
        idx = np.sort(len(steps) - 1 - rev_idx)
        idx = idx[np.argsort(steps[idx], kind="stable")]
        return Table(self.channel, {k: v[idx] for k, v in self.columns.items()})


_EVENT_HEAD = struct.Struct(">IqqII")  # LCM log event: sync word, event number, timestamp, channel and data lengths
_SYNC = 0xEDA1DA01


def _events(path: Path) -> dict[str, tuple[list[bytes], list[int]]]:
    """Payloads (and event numbers) of every channel of an LCM event log, read with struct from the file's bytes
    (the log format of lcm-logger: docs of LCM's eventlog): about ten times faster than iterating
    lcm.EventLog, which builds an object per event. A sync word out of place or a truncated last event is a
    LogError naming the byte offset."""
    data = Path(path).read_bytes()
    view = memoryview(data)
    head = _EVENT_HEAD.size
    out: dict[str, tuple[list[bytes], list[int]]] = {}
    names: dict[bytes, str] = {}
    pos, end = 0, len(data)
    unpack = _EVENT_HEAD.unpack_from
    while pos < end:
        if end - pos < head:
            raise LogError(f"{path}: truncated at byte {pos} (an incomplete event header): the log was not written to the end")
        sync, num, _ts, clen, dlen = unpack(data, pos)
        if sync != _SYNC:
            raise LogError(f"{path}: no event at byte {pos} (sync word 0x{sync:08x}): not an LCM log, or corrupt")
        c0 = pos + head
        d0 = c0 + clen
        pos = d0 + dlen
        if pos > end:
            raise LogError(f"{path}: truncated at byte {c0 - head} (event {num} ends past the file): the log was not "
                           "written to the end")
        key = bytes(view[c0:d0])
        ch = names.get(key)
        if ch is None:
            ch = names[key] = key.decode("utf-8", "replace")
        slot = out.get(ch)
        if slot is None:
            slot = out[ch] = ([], [])
        slot[0].append(view[d0:pos])
        slot[1].append(num)
    return out


def _events_vectorised(data: bytes) -> dict[str, tuple[bytes, int, list[int]]] | None:
    """The same as _events, without a Python loop over the events, for logs whose events chain up from byte 0:
    every place the sync word appears is taken for an event start, and that is accepted only when each such event
    ends exactly where the next starts and the last at the end of the file (a sync pattern inside a payload would
    break the chain: then None, and the caller parses event by event). Per channel: the payloads laid end to end
    (all of one length, else None), their count and event numbers."""
    a = np.frombuffer(data, dtype=np.uint8)
    head = _EVENT_HEAD.size
    if a.size < head:
        return None
    c = np.flatnonzero(a[: a.size - head + 1] == 0xED)  # first byte of the sync word, then the other three
    starts = c[(a[c + 1] == 0xA1) & (a[c + 2] == 0xDA) & (a[c + 3] == 0x01)]
    if starts.size == 0 or starts[0] != 0:
        return None

    def field(off: int, size: int, dtype: str) -> NDArray[np.int64]:
        b = np.ascontiguousarray(a[(starts + off)[:, None] + np.arange(size)])
        return b.view(dtype).ravel().astype(np.int64)

    clen, dlen = field(20, 4, ">u4"), field(24, 4, ">u4")
    ends = starts + head + clen + dlen
    if not (np.array_equal(ends[:-1], starts[1:]) and ends[-1] == a.size):
        return None
    nums = field(4, 8, ">i8")  # event numbers
    width = int(clen.max())
    if width > 256:
        return None
    cols = np.arange(width)
    names = a[(starts + head)[:, None] + np.minimum(cols, clen[:, None] - 1)] * (cols < clen[:, None])
    keys, inverse = np.unique(np.ascontiguousarray(names).view(f"V{width}").ravel(), return_inverse=True)
    out: dict[str, tuple[bytes, int, list[int]]] = {}
    for i, key in enumerate(keys):
        sel = np.flatnonzero(inverse == i)
        n = int(dlen[sel[0]])
        if np.any(dlen[sel] != n):
            return None
        view = memoryview(data)
        payload = b"".join([view[d:d + n] for d in (starts[sel] + head + clen[sel]).tolist()])
        out[bytes(key).rstrip(b"\0").decode("utf-8", "replace")] = (payload, int(sel.size), nums[sel].tolist())
    return out


def read_log(path: Path) -> dict[str, Table]:
    """Read every message of an LCM event log, decoded with the contract's types, keyed by channel.

    Messages are decoded per channel in one vectorised pass (lcmdecode): the fixed layout of each type is read
    from its .lcm file and every message's size and fingerprint are checked."""
    if not Path(path).is_file():
        raise LogError(f"log {path} does not exist")
    adcs = lcmtypes.load()
    data = Path(path).read_bytes()
    channels = _events_vectorised(data)
    if channels is None:  # a log whose events do not chain up simply (or of varying sizes): event by event
        channels = {}
        for ch, (p, e) in _events(path).items():
            sizes = {len(x) for x in p}
            if len(sizes) > 1 and lcmtypes.CHANNELS.get(ch) is not None:
                size = lcmdecode.layout(lcmtypes.CHANNELS[ch]).itemsize
                i = next(k for k, x in enumerate(p) if len(x) != size)
                raise LogError(f"{path}: event {e[i]} on {ch} does not decode: message {i} of "
                               f"{lcmtypes.CHANNELS[ch]}: {len(p[i])} bytes, the type has {size}")
            channels[ch] = (b"".join(p), len(p), e)
    out: dict[str, Table] = {}
    for ch, (payload, n, events) in channels.items():
        type_name = lcmtypes.CHANNELS.get(ch)
        if type_name is None:
            continue  # foreign channel: not part of the contract
        try:
            cols = lcmdecode.decode_joined(type_name, payload, n, lcmtypes.fingerprint(getattr(adcs, type_name)))
        except ValueError as exc:
            i = int(str(exc).split()[1]) if str(exc).startswith("message ") else 0
            raise LogError(f"{path}: event {events[i]} on {ch} does not decode: {exc}") from exc
        out[ch] = Table(ch, cols)
    return out


def write_csv(table: Table, path: Path) -> None:
    """Write a table as CSV; array fields are expanded into name[0], name[1], ... Integer fields are written
    exactly (a 63-bit run_id does not survive a trip through a double), reals as repr of the double (an
    integral real as an integer)."""
    names: list[str] = []
    cols: list[list[object]] = []
    for name, arr in table.columns.items():
        a = arr[:, None] if arr.ndim == 1 else arr
        names.extend([name] if arr.ndim == 1 else [f"{name}[{i}]" for i in range(arr.shape[1])])
        for j in range(a.shape[1]):
            col = a[:, j]
            if col.dtype.kind in "iu":
                cols.append(col.tolist())
            else:
                cols.append([repr(x) if not x.is_integer() else int(x) for x in col.tolist()])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        w.writerows(zip(*cols))


def log_events(path: Path, mask: tuple[str, ...] = ()) -> list[tuple[str, int, bytes]]:
    """(channel, timestamp, payload) of every event of a log, in order, with the fields named in mask zeroed in
    the messages of the contract's channels (mask=("run_id",): two runs' logs compare equal when everything but
    their nonce is)."""
    out: list[tuple[str, int, bytes]] = []
    log = lcm.EventLog(str(path), "r")
    try:
        for ev in log:
            data = bytes(ev.data)
            type_name = lcmtypes.CHANNELS.get(ev.channel)
            if type_name is not None:
                for name in mask:
                    if name in lcmdecode.layout(type_name).names:
                        data = lcmdecode.mask_field(type_name, data, name)
            out.append((ev.channel, ev.timestamp, data))
    finally:
        log.close()
    return out
