"""Decode an LCM event log of a run into per-channel tables of numpy arrays, aligned by FSW step."""

from __future__ import annotations

import csv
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


def read_log(path: Path) -> dict[str, Table]:
    """Read every message of an LCM event log, decoded with the contract's types, keyed by channel.

    Messages are decoded per channel in one vectorised pass (lcmdecode): the fixed layout of each type is read
    from its .lcm file and every message's size and fingerprint are checked."""
    if not Path(path).is_file():
        raise LogError(f"log {path} does not exist")
    adcs = lcmtypes.load()
    payloads: dict[str, list[bytes]] = {}
    events: dict[str, list[int]] = {}
    log = lcm.EventLog(str(path), "r")
    try:
        for ev in log:
            if ev.channel not in lcmtypes.CHANNELS:
                continue  # foreign channel: not part of the contract
            payloads.setdefault(ev.channel, []).append(ev.data)
            events.setdefault(ev.channel, []).append(ev.eventnum)
    finally:
        log.close()
    out: dict[str, Table] = {}
    for ch, data in payloads.items():
        type_name = lcmtypes.CHANNELS[ch]
        try:
            cols = lcmdecode.decode(type_name, data, lcmtypes.fingerprint(getattr(adcs, type_name)))
        except ValueError as exc:
            i = int(str(exc).split()[1]) if str(exc).startswith("message ") else 0
            raise LogError(f"{path}: event {events[ch][i]} on {ch} does not decode: {exc}") from exc
        out[ch] = Table(ch, cols)
    return out


def write_csv(table: Table, path: Path) -> None:
    """Write a table as CSV; array fields are expanded into name[0], name[1], ..."""
    names: list[str] = []
    cols: list[NDArray[np.float64]] = []
    for name, arr in table.columns.items():
        if arr.ndim == 1:
            names.append(name)
            cols.append(arr[:, None])
        else:
            names.extend(f"{name}[{i}]" for i in range(arr.shape[1]))
            cols.append(arr)
    data = np.hstack(cols) if cols else np.zeros((0, 0))
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for row in data:
            w.writerow([repr(float(x)) if not float(x).is_integer() else int(x) for x in row])
