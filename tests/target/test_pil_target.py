"""The PIL image alone under QEMU (no LCM): bad frames are counted and answered with error frames, the good
frames around them are still served, a parameter table sent in TABLE frames is loaded or refused as the host
FSW node does (answered with an fsw_table_status_t), HALT exits cleanly."""

from __future__ import annotations

import copy
import os
import struct
import subprocess
import tomllib
from pathlib import Path
from typing import Any, Iterator

import pytest

import pil_frames as pf

from adcs_harness import fswtable, lcmtypes
from adcs_harness.paths import build_dir

pytestmark = pytest.mark.req("PIL-02")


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
    return struct.unpack(">16I", pl)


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


def _send_table(p: subprocess.Popen[bytes], msg: Any, seq: int) -> Any:
    """An fsw_table_t in TABLE frames: every part before the last acknowledged with the bytes held, the last
    answered with the decoded fsw_table_status_t."""
    adcs = lcmtypes.load()
    data = msg.encode()
    frames = pf.table_frames(data, seq)
    assert len(frames) >= 2  # the table does not fit one frame: the parts are assembled
    for i, fr in enumerate(frames):
        send(p, fr)
        t, s, pl = recv(p)
        if i < len(frames) - 1:
            assert (t, s) == (pf.T_TABLE_PART, seq + i)
            assert struct.unpack(">H", pl)[0] == min(len(data), (i + 1) * (pf.MAX_PAYLOAD - 4))
    assert (t, s) == (pf.T_TABLE_STATUS, seq + len(frames) - 1)
    return adcs.fsw_table_status_t.decode(pl)


def _scenario_table(name: str) -> dict:
    """The FSW table the sim resolves from a scenario of tests/integration/data (as a TOML document)."""
    sim = build_dir() / "sim" / "adcs_sim_node_f32"
    scen = Path(__file__).resolve().parents[1] / "integration" / "data" / name
    return tomllib.loads(subprocess.run([str(sim), str(scen), "--print-fsw-table"], check=True,
                                        capture_output=True, text=True).stdout)


@pytest.mark.req("FSW-PARAM-03")
def test_table_loaded_and_refused(target: subprocess.Popen[bytes]) -> None:
    adcs = lcmtypes.load()
    reg = fswtable.registry()
    doc = _scenario_table("short_pd_mekf_2hz.toml")
    crc = fswtable.signed32(fswtable.id_int(doc["id"]["crc32"]))
    st = _send_table(target, fswtable.to_lcm(doc, reg, adcs, utime=10, version=1), 1)
    assert st.status == st.STATUS_ACCEPTED and (st.utime, st.crc32, st.active_crc32) == (10, crc, crc)
    assert (st.load_count, st.reject_count) == (2, 0)  # the boot table, then this one
    # A field out of its bound: refused naming the field, element and rule; the table just loaded stays active.
    bad = copy.deepcopy(doc)
    bad["table"]["kd"] = 2000.0
    st = _send_table(target, fswtable.to_lcm(bad, reg, adcs, utime=20, version=2,
                                             crc=fswtable.crc32(bad, reg)), 10)
    assert st.status == st.STATUS_REJECTED
    assert (st.field, st.element, st.rule, st.value) == (reg.field("kd").index, 0, reg.rule("bound"), 2000.0)
    assert (st.active_crc32, st.active_version, st.load_count, st.reject_count) == (crc, 1, 2, 1)
    # A part out of order is a bad payload, and the assembly starts again from offset 0.
    send(target, pf.table_frames(fswtable.to_lcm(doc, reg, adcs).encode(), 20)[1])
    t, s, pl = recv(target)
    assert (t, s, pl[0]) == (pf.T_ERROR, 21, pf.E_PAYLOAD)
    send(target, pf.encode(pf.T_HALT, 30))
    assert target.wait(timeout=10) == 0


@pytest.mark.req("PIL-04")
def test_retransmitted_table_part_answered_from_cache(target: subprocess.Popen[bytes]) -> None:
    """A TABLE part sent again with the same seq (its answer was lost) gets the same answer, byte for byte,
    and is not stored twice (which would put the assembly out of order): the table is still accepted."""
    adcs = lcmtypes.load()
    reg = fswtable.registry()
    doc = _scenario_table("short_pd_ekf.toml")
    frames = pf.table_frames(fswtable.to_lcm(doc, reg, adcs, utime=5, version=3).encode(), 40)
    assert len(frames) >= 2
    send(target, frames[0])
    first = recv(target)
    send(target, frames[0])  # the same request again
    assert recv(target) == first and first[:2] == (pf.T_TABLE_PART, 40)
    for fr in frames[1:]:
        send(target, fr)
        t, s, pl = recv(target)
    assert (t, s) == (pf.T_TABLE_STATUS, 40 + len(frames) - 1)
    st = adcs.fsw_table_status_t.decode(pl)
    assert st.status == st.STATUS_ACCEPTED and st.active_version == 3
    c = stats(target, 60)
    assert (c[5], c[14]) == (0, 1)  # no bad payload, one request answered from the cache
    # A new seq with the same bytes is a new request: executed (here: a first part again restarts the assembly).
    send(target, pf.encode(pf.T_TABLE, 61, frames[0][10:-4]))
    assert recv(target)[:2] == (pf.T_TABLE_PART, 61)
    assert stats(target, 62)[14] == 1
    send(target, pf.encode(pf.T_HALT, 63))
    assert target.wait(timeout=10) == 0


def test_end_of_input_exits(target: subprocess.Popen[bytes]) -> None:
    assert target.stdin is not None
    target.stdin.close()
    assert target.wait(timeout=10) == 0


@pytest.mark.req("PIL-06")
def test_cortex_m3_images_boot_on_the_an385() -> None:
    """Every Cortex-M3 image (fix, f32 and f64 soft-float) boots on QEMU's mps2-an385 with the same memory map as the
    AN386: it restarts its core on RESET, calibrates SysTick as on the M4F (25 MHz, 2^8 ns per instruction), reports
    its stack and an unused arena, answers a bad frame and exits 0 on HALT."""
    images = os.environ["ADCS_PIL_IMAGES"].split(os.pathsep)
    m3 = [i for i in images if i.endswith("_cortex-m3.elf")]
    assert len(m3) == 3, images
    for img in m3:
        cmd = [os.environ["ADCS_QEMU"], "-M", "mps2-an385", "-cpu", "cortex-m3", "-nodefaults", "-display", "none",
               "-monitor", "none", "-serial", "none", "-net", "none", "-semihosting-config", "enable=on,target=native",
               "-icount", "shift=8,align=off,sleep=off", "-kernel", img]
        p = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            send(p, pf.encode(pf.T_RESET, 1))
            assert recv(p) == (pf.T_RESET_ACK, 1, b"\x00"), img
            send(p, pf.encode(0x22, 2))  # unknown type
            t, s, pl = recv(p)
            assert (t, s, pl[0]) == (pf.T_ERROR, 2, pf.E_TYPE), img
            v = stats(p, 3)
            # frames_ok 3 (RESET, unknown, STATS), bad_type 1, no step, stack used < size, arena 0, calibration
            assert (v[0], v[4], v[6]) == (3, 1, 0) and 0 < v[9] < v[10] == 16384 and v[11] == 0, (img, v)
            # 25 MHz SysTick, 256 ns per instruction: 6.4 ticks per instruction, 32 ticks between two reads
            assert (v[12], v[13]) == (32, 6400), (img, v)
            send(p, pf.encode(pf.T_HALT, 4))
            assert p.wait(timeout=10) == 0, img
        finally:
            if p.poll() is None:
                p.kill()
            p.wait(timeout=5)
