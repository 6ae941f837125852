"""Fault-injecting relay for the PIL serial transport: a pty on the bridge's side (its --port), the PIL image
under QEMU (semihosting pipes) on the other. It cuts both byte streams into frames and, at known positions,
drops, corrupts (one payload byte flipped), duplicates, delays (held until the next answer has passed) or
replays an old answer (stale), each fault on the first occurrence of its frame only, so the retransmission
the bridge makes passes clean. Positions are ordinals of STEP requests: n = the n-th distinct STEP seq."""

from __future__ import annotations

import os
import select
import struct
import subprocess
import threading
import tty
from dataclasses import dataclass, field
from pathlib import Path

import pil_frames as pf

HEADER, TRAILER = 10, 4


@dataclass
class Faults:
    """STEP ordinals (1-based) of each fault. up: bridge -> target (the request), down: target -> bridge (its
    answer). dead_from: from this STEP on nothing passes in either direction (a dead link)."""
    drop_up: set[int] = field(default_factory=set)
    corrupt_up: set[int] = field(default_factory=set)
    drop_down: set[int] = field(default_factory=set)
    corrupt_down: set[int] = field(default_factory=set)
    dup_down: set[int] = field(default_factory=set)
    delay_down: set[int] = field(default_factory=set)
    stale_down: dict[int, int] = field(default_factory=dict)  # ordinal -> ordinal of the old answer sent first
    dead_from: int | None = None


class Splitter:
    """Cuts a byte stream into ("frame", bytes) and ("raw", bytes) pieces (raw: bytes before a sync)."""

    def __init__(self) -> None:
        self.buf = b""

    def feed(self, data: bytes) -> list[tuple[str, bytes]]:
        self.buf += data
        out: list[tuple[str, bytes]] = []
        while self.buf:
            at = self.buf.find(pf.SYNC[:1])
            if at != 0:
                raw = self.buf if at < 0 else self.buf[:at]
                out.append(("raw", raw))
                self.buf = self.buf[len(raw):]
                continue
            if len(self.buf) < HEADER:
                break
            n, = struct.unpack(">H", self.buf[8:10])
            if self.buf[1:2] != pf.SYNC[1:] or n > pf.MAX_PAYLOAD:
                out.append(("raw", self.buf[:1]))
                self.buf = self.buf[1:]
                continue
            total = HEADER + n + TRAILER
            if len(self.buf) < total:
                break
            out.append(("frame", self.buf[:total]))
            self.buf = self.buf[total:]
        return out


def corrupt(frame: bytes) -> bytes:
    """One payload byte flipped (the header and so the length stay intact: the CRC fails, nothing else)."""
    n, = struct.unpack(">H", frame[8:10])
    b = bytearray(frame)
    b[HEADER + n // 2] ^= 0xFF
    return bytes(b)


class Relay:
    def __init__(self, qemu: str, image: str, log: Path, faults: Faults | None = None) -> None:
        self.faults = faults or Faults()
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)
        self.log = open(log, "wb")
        self.qemu = subprocess.Popen(
            [qemu, "-M", "mps2-an386", "-cpu", "cortex-m4", "-nodefaults", "-display", "none", "-monitor", "none",
             "-serial", "none", "-net", "none", "-semihosting-config", "enable=on,target=native",
             "-icount", "shift=8,align=off,sleep=off", "-kernel", image],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.log)
        self.up, self.down = Splitter(), Splitter()
        self.ordinal: dict[int, int] = {}  # STEP seq -> ordinal
        self.seen_up: set[int] = set()     # STEP ordinals already relayed once
        self.seen_down: set[int] = set()   # STEP_REPLY ordinals already relayed once
        self.answers: dict[int, bytes] = {}  # STEP_REPLY frames by ordinal (for the stale replay)
        self.held: list[bytes] = []
        self.injected: dict[str, int] = {k: 0 for k in ("drop_up", "corrupt_up", "drop_down", "corrupt_down",
                                                         "dup_down", "delay_down", "stale_down", "dead")}
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    # -- direction bridge -> target
    def _from_bridge(self, kind: str, fr: bytes) -> None:
        assert self.qemu.stdin is not None
        if kind == "frame" and fr[2] == pf.T_STEP:
            seq, = struct.unpack(">I", fr[4:8])
            k = self.ordinal.setdefault(seq, len(self.ordinal) + 1)
            f = self.faults
            if f.dead_from is not None and k >= f.dead_from:
                self.injected["dead"] += 1
                return
            if k not in self.seen_up:
                self.seen_up.add(k)
                if k in f.drop_up:
                    self.injected["drop_up"] += 1
                    return
                if k in f.corrupt_up:
                    self.injected["corrupt_up"] += 1
                    fr = corrupt(fr)
        elif self._dead():
            self.injected["dead"] += 1
            return
        self.qemu.stdin.write(fr)
        self.qemu.stdin.flush()

    def _dead(self) -> bool:
        return self.faults.dead_from is not None and len(self.ordinal) >= self.faults.dead_from

    # -- direction target -> bridge
    def _to_bridge(self, data: bytes) -> None:
        os.write(self.master, data)

    def _from_target(self, kind: str, fr: bytes) -> None:
        if self._dead():
            self.injected["dead"] += 1
            return
        if kind != "frame" or fr[2] != pf.T_STEP_REPLY:
            self._to_bridge(fr)
            self._release()
            return
        seq, = struct.unpack(">I", fr[4:8])
        k = self.ordinal.get(seq, 0)
        f = self.faults
        first = k not in self.seen_down
        self.seen_down.add(k)
        self.answers.setdefault(k, fr)
        if first and k in f.stale_down:
            self.injected["stale_down"] += 1
            self._to_bridge(self.answers[f.stale_down[k]])
        if first and k in f.drop_down:
            self.injected["drop_down"] += 1
            return
        if first and k in f.delay_down:
            self.injected["delay_down"] += 1
            self.held.append(fr)
            return
        if first and k in f.corrupt_down:
            self.injected["corrupt_down"] += 1
            self._to_bridge(corrupt(fr))
            return
        self._to_bridge(fr)
        if first and k in f.dup_down:
            self.injected["dup_down"] += 1
            self._to_bridge(fr)
        self._release()

    def _release(self) -> None:
        """A delayed answer goes right after the next answer (the bridge has its retransmitted copy by then)."""
        while self.held:
            self._to_bridge(self.held.pop(0))

    def _run(self) -> None:
        assert self.qemu.stdout is not None
        out = self.qemu.stdout.fileno()
        while not self.stop.is_set():
            r, _, _ = select.select([self.master, out], [], [], 0.05)
            if self.master in r:
                try:
                    data = os.read(self.master, 4096)
                except OSError:
                    data = b""
                for kind, fr in self.up.feed(data):
                    self._from_bridge(kind, fr)
            if out in r:
                data = os.read(out, 4096)
                if not data:
                    break  # the emulator exited
                for kind, fr in self.down.feed(data):
                    self._from_target(kind, fr)

    def close(self) -> int:
        """Stop relaying, halt the emulator (end of its input) and return its exit status."""
        self.stop.set()
        self.thread.join(timeout=5)
        assert self.qemu.stdin is not None
        try:
            self.qemu.stdin.close()
        except OSError:
            pass
        try:
            rc = self.qemu.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.qemu.kill()
            rc = self.qemu.wait()
        for fd in (self.master, self.slave):
            os.close(fd)
        self.log.close()
        return rc
