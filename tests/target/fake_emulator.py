#!/usr/bin/env python3
"""Stand-in for QEMU in the bridge-survival test: accepts the configuration, then 'crashes' (exit 3) on the
first STEP frame, as an emulator that dies in the middle of a run would."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import pil_frames as pf  # noqa: E402

inp, out = sys.stdin.buffer, sys.stdout.buffer
while True:
    t, seq, _ = pf.read_frame(inp)
    if t == pf.T_CONFIG:
        out.write(pf.encode(pf.T_CONFIG_ACK, seq, b"\x00"))
        out.flush()
    elif t == pf.T_STEP:
        print("fake emulator: simulated crash at the first step", file=sys.stderr, flush=True)
        sys.exit(3)
