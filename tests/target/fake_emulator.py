#!/usr/bin/env python3
"""Stand-in for QEMU in the bridge-survival test: acknowledges the reset and accepts the run's table (an
fsw_table_status_t echoing it, as the image answers), then 'crashes' (exit 3) on the first STEP frame, as an
emulator that dies in the middle of a run would."""

import struct
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import pil_frames as pf  # noqa: E402

from adcs_harness import lcmtypes  # noqa: E402

adcs = lcmtypes.load()
inp, out = sys.stdin.buffer, sys.stdout.buffer
table = b""
while True:
    t, seq, payload = pf.read_frame(inp)
    if t == pf.T_RESET:
        out.write(pf.encode(pf.T_RESET_ACK, seq, b"\x00"))
    elif t == pf.T_TABLE:
        off, total = struct.unpack(">HH", payload[:4])
        table = (table if off else b"") + payload[4:]
        if len(table) < total:
            out.write(pf.encode(pf.T_TABLE_PART, seq, struct.pack(">H", len(table))))
        else:
            msg = adcs.fsw_table_t.decode(table)
            st = adcs.fsw_table_status_t()
            st.utime, st.run_id, st.version, st.crc32 = msg.utime, msg.run_id, msg.version, msg.crc32
            st.status, st.field, st.element, st.rule, st.value = st.STATUS_ACCEPTED, -1, -1, 0, 0.0
            st.active_version, st.active_crc32, st.load_count, st.reject_count = msg.version, msg.crc32, 2, 0
            out.write(pf.encode(pf.T_TABLE_STATUS, seq, st.encode()))
    elif t == pf.T_STEP:
        print("fake emulator: simulated crash at the first step", file=sys.stderr, flush=True)
        sys.exit(3)
    out.flush()
