"""Closed loop with the flight core on the emulated Cortex-M4F (`adcs run --link pil`), against the host f32
core: the PIL run must be bit-identical to the host f32 core (replay of its log through the host core) and to
a host f32 run of the same scenario (same plant trajectory). The bridge must survive the emulator exiting.
Runs inside tools/netns-run (ctest pil_closed_loop)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adcs_harness import runner, telemetry
from adcs_harness.paths import build_dir

pytestmark = pytest.mark.req("PIL-03")

DATA = Path(__file__).resolve().parents[1] / "integration" / "data"
SCENARIO = DATA / "short_pd_ekf.toml"  # 5 s, PD + EKF


@pytest.mark.req("MIS-TIME-01")
def test_pil_equals_host_f32(tmp_path: Path) -> None:
    pil_dir, host_dir = tmp_path / "pil", tmp_path / "host"
    res = runner.run_scenario(SCENARIO, pil_dir, "f32", "pil")  # default target: cortex-m4f
    assert res.metrics["link"] == "pil" and res.metrics["steps"] == 500 and res.metrics["pil_target"] == "cortex-m4f"
    assert "Processor in the loop (Cortex-M4F, QEMU mps2-an386)" in res.report.read_text()
    stats = json.loads((pil_dir / "pil_stats.json").read_text())
    assert stats["steps_run"] == 500 and stats["emulator_error"] is None and stats["error_frames"] == 0
    ins = stats["instructions_per_step"]
    assert 0 < ins["min"] <= ins["median"] <= ins["max"] and len(stats["per_step"]) == 500
    assert ins["max"] <= 3000, ins  # the step budget on the Cortex-M4F (EKF + PD, f32)
    assert 0 < stats["stack_worst_bytes"] < stats["target"]["stack_size_bytes"]
    assert stats["target"]["init_arena_bytes"] <= 4096 and stats["size"]["text"] > 0

    # 1. Replay: every recorded PIL output equals the host f32 core's, bit for bit.
    rep = runner.replay(pil_dir, "f32")
    assert rep["identical"] is True and rep["steps"] == 500, rep
    assert res.metrics["link_clean"] is True and res.metrics["link_anomalies"]["fsw_source"] == "fsw_summary.json"
    assert np.all(telemetry.read_log(pil_dir / "run.lcmlog")["ADCS_FSW_TLM"]["run_id"] == res.metrics["run_id"])

    # 2. The same scenario with the host f32 core in process: identical telemetry, commands and truth.
    runner.execute(SCENARIO, host_dir, "f32", "inproc")
    a, b = telemetry.read_log(pil_dir / "run.lcmlog"), telemetry.read_log(host_dir / "run.lcmlog")
    for ch in ("ADCS_FSW_TLM", "ADCS_WHEEL_CMD", "ADCS_TRUTH"):
        ta, tb = a[ch].last_per_step(), b[ch].last_per_step()
        assert len(ta) == len(tb) == 500, ch
        for col in ta.columns:
            if col == "link_drop_count" or col.startswith("link_drop_count") or col == "run_id":
                continue  # link properties: the drops, and the nonce each run draws
            assert np.array_equal(ta[col], tb[col], equal_nan=True), f"{ch}.{col} differs"


def test_bridge_survives_emulator_exit(tmp_path: Path) -> None:
    b = build_dir()
    bridge = b / "fsw" / "target" / "adcs_pil_bridge"
    sim = b / "sim" / "adcs_sim_node_f32"
    url = f"udpm://239.255.76.67:{7700 + os.getpid() % 50}?ttl=0"
    # The fake emulator runs on this interpreter directly: a pyenv shim on PATH can take a second to start
    # on a loaded machine.
    fake = tmp_path / "fake_emulator"
    fake.write_text(f'#!/bin/sh\nexec "{sys.executable}" "{Path(__file__).parent / "fake_emulator.py"}" "$@"\n')
    fake.chmod(0o755)
    log, stats = tmp_path / "emulator.log", tmp_path / "pil_stats.json"
    br = subprocess.Popen([str(bridge), "--url", url, "--image", os.environ["ADCS_PIL_IMAGE"],
                           "--qemu", str(fake), "--emulator-log", str(log), "--stats", str(stats),
                           # 5 s: long enough that a slow start of the sim on a loaded machine is not taken for
                           # the end of the run (with 1 s the bridge could quit before step 0 and time out on HALT)
                           "--idle-timeout-s", "5"], stderr=subprocess.PIPE, text=True)
    try:
        s = subprocess.run([str(sim), str(SCENARIO), "--link", "lcm", "--url", url, "--log", str(tmp_path / "r.lcmlog"),
                            "--summary", str(tmp_path / "s.json"), "--timeout-ms", "50", "--retries", "60",
                            "--per-channel"],  # the PIL bridge speaks the per-channel form (docs/pil.md)
                           capture_output=True, text=True, timeout=60)
        assert s.returncode == 5, s.stderr  # the sim sees a dead peer after its retries, with its own message
        assert br.poll() is None or br.returncode == 5  # the bridge did not crash with the emulator
        _, err = br.communicate(timeout=30)
    finally:
        if br.poll() is None:
            br.kill()
    assert br.returncode == 5, err
    assert "ERROR: emulator exited with status 3" in err and str(log) in err, err
    assert "simulated crash" in log.read_text()  # the emulator's log is kept
    st = json.loads(stats.read_text())
    assert st["emulator_error"].startswith("emulator exited with status 3") and st["steps_run"] == 0
    assert st["steps_unanswered"] >= 1


def test_harness_refuses_other_variants(tmp_path: Path) -> None:
    try:
        runner.execute(SCENARIO, tmp_path, "f64", "pil")  # default target: the Cortex-M4F runs f32 only
    except RuntimeError as e:
        assert "cortex-m4f runs the f32 core only" in str(e)
    else:
        raise AssertionError("f64 over pil accepted")
