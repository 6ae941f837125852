"""The PIL image alone under QEMU (no LCM): bad frames are counted and answered with error frames, the good
frames around them are still served, HALT exits cleanly. Table loading on the target: test_pil_table.py."""

from __future__ import annotations

import os
import struct
import subprocess
from typing import Iterator

import pytest

import pil_frames as pf


@pytest.fixture
def target() -> Iterator[subprocess.Popen[bytes]]:
    cmd = [os.environ["ADCS_QEMU"], "-M", "mps2-an386", "-cpu", "cortex-m4", "-nodefaults", "-display", "none",
           "-monitor", "none", "-serial", "none", "-net", "none", "-semihosting-config", "enable=on,target=native",
           "-icount", "shift=8,align=off,sleep=off", "-kernel", os.environ["ADCS_PIL_IMAGE"]]
    p = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    yield p
    if p.poll() is None:
        p.kill()
    p.wait(timeout=5)


def send(p: subprocess.Popen[bytes], data: bytes) -> None:
    assert p.stdin is not None
    p.stdin.write(data)
    p.stdin.flush()


def recv(p: subprocess.Popen[bytes]) -> tuple[int, int, bytes]:
    return pf.read_frame(p.stdout)


def stats(p: subprocess.Popen[bytes], seq: int) -> tuple[int, ...]:
    send(p, pf.encode(pf.T_STATS, seq))
    t, s, pl = recv(p)
    assert (t, s) == (pf.T_STATS_REPLY, seq)
    return struct.unpack(">14I", pl)


def test_reset_and_bad_frames(target: subprocess.Popen[bytes]) -> None:
    send(target, pf.encode(pf.T_RESET, 1))
    assert recv(target) == (pf.T_RESET_ACK, 1, b"\x00")

    bad = bytearray(pf.encode(pf.T_STATS, 2))
    bad[-1] ^= 0x01  # bad CRC
    send(target, bytes(bad))
    t, _, pl = recv(target)
    assert t == pf.T_ERROR and pl[0] == pf.E_CRC

    # Oversized length field: rejected from the header; the target resynchronises on the next frame.
    send(target, pf.SYNC + struct.pack(">BBIH", pf.T_STEP, pf.VERSION, 3, 0xFFFF))
    t, _, pl = recv(target)
    assert t == pf.T_ERROR and pl[0] == pf.E_OVERSIZE

    # Truncated frame (20 of its 54 bytes) followed by good ones: on a stream the truncated frame swallows
    # the bytes that follow and fails its CRC; the receiver then rescans from the byte after its sync and
    # finds and answers every good frame.
    goods = pf.encode(pf.T_STATS, 5) + pf.encode(pf.T_STATS, 51) + pf.encode(pf.T_STATS, 52)
    send(target, pf.encode(pf.T_STEP, 4, bytes(40))[:20] + goods)
    t, _, pl = recv(target)
    assert t == pf.T_ERROR and pl[0] == pf.E_CRC
    assert [recv(target)[:2] for _ in range(3)] == [(pf.T_STATS_REPLY, 5), (pf.T_STATS_REPLY, 51),
                                                     (pf.T_STATS_REPLY, 52)]

    send(target, pf.encode(0x22, 6))  # unknown type
    t, s, pl = recv(target)
    assert (t, s, pl[0]) == (pf.T_ERROR, 6, pf.E_TYPE)
    send(target, pf.encode(pf.T_STEP, 7, b"not lcm"))  # undecodable payload
    t, s, pl = recv(target)
    assert (t, s, pl[0]) == (pf.T_ERROR, 7, pf.E_PAYLOAD)

    c = stats(target, 8)
    frames_ok, bad_crc, oversize, _sync, bad_type, bad_payload, steps = c[:7]
    assert (bad_crc, oversize, bad_type, bad_payload, steps) == (2, 1, 1, 1, 0)
    assert frames_ok == 7  # reset, stats 5/51/52, type 0x22, step 7, stats 8
    assert c[12] > 0 and c[13] > 0  # SysTick calibration ran

    send(target, pf.encode(pf.T_HALT, 9))
    assert target.wait(timeout=10) == 0


def test_end_of_input_exits(target: subprocess.Popen[bytes]) -> None:
    assert target.stdin is not None
    target.stdin.close()
    assert target.wait(timeout=10) == 0
