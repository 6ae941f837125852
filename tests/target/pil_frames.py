"""Python side of the PIL frame format (fsw/target/adcs_frame.h), for tests that talk to the image directly."""

from __future__ import annotations

import struct
import zlib

SYNC = b"\xad\xc5"
VERSION = 2
T_RESET, T_STEP, T_STATS, T_HALT, T_TABLE = 0x01, 0x02, 0x03, 0x04, 0x05
T_RESET_ACK, T_STEP_REPLY, T_STATS_REPLY, T_TABLE_STATUS, T_TABLE_PART, T_ERROR = 0x81, 0x82, 0x83, 0x85, 0x86, 0xFF
E_CRC, E_OVERSIZE, E_TYPE, E_PAYLOAD = 3, 4, 6, 7
MAX_PAYLOAD = 1024


def encode(ftype: int, seq: int, payload: bytes = b"") -> bytes:
    head = SYNC + struct.pack(">BBIH", ftype, VERSION, seq, len(payload))
    body = head + payload
    return body + struct.pack(">I", zlib.crc32(body))


def table_frames(msg: bytes, seq: int) -> list[bytes]:
    """An encoded LCM fsw_table_t as TABLE frames: each u16 offset, u16 total length, then its part of the bytes."""
    chunk = MAX_PAYLOAD - 4
    return [encode(T_TABLE, seq + i, struct.pack(">HH", off, len(msg)) + msg[off:off + chunk])
            for i, off in enumerate(range(0, len(msg), chunk))]


def read_frame(stream) -> tuple[int, int, bytes]:
    """(type, seq, payload) of the next frame on a binary stream; EOFError at its end."""
    def exact(n: int) -> bytes:
        b = stream.read(n)
        if len(b) != n:
            raise EOFError("stream ended")
        return b
    while exact(1) != SYNC[:1] or exact(1) != SYNC[1:]:
        pass
    ftype, _ver, seq, n = struct.unpack(">BBIH", exact(8))
    payload = exact(n)
    crc, = struct.unpack(">I", exact(4))
    if zlib.crc32(SYNC + struct.pack(">BBIH", ftype, _ver, seq, n) + payload) != crc:
        raise ValueError("bad CRC from the target")
    return ftype, seq, payload
