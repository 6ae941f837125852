"""Closed loop with the fixed-point core on the emulated Cortex-M3 (`adcs run --link pil --variant fix --target
cortex-m3`, QEMU mps2-an385, no FPU): the run goes through the M3 machine, and its replay through the host fix core is
bit-identical (fix is integer arithmetic: exact on any processor by construction). Runs inside tools/netns-run
(ctest pil_closed_loop_cortex-m3)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from adcs_harness import pil, runner

DATA = Path(__file__).resolve().parents[1] / "integration" / "data"
SCENARIO = DATA / "short_pd_ekf.toml"  # 5 s, PD + EKF


@pytest.mark.req("PIL-06")
def test_fix_on_cortex_m3_replays_bit_identical(tmp_path: Path) -> None:
    out = tmp_path / "pil_fix_m3"
    res = runner.run_scenario(SCENARIO, out, "fix", "pil", target="cortex-m3")
    m = res.metrics
    assert m["link"] == "pil" and m["pil_target"] == "cortex-m3" and m["variant"] == "fix" and m["steps"] == 500
    stats = json.loads((out / "pil_stats.json").read_text())
    # The M3 machine ran the M3 image; every step answered, no error frame, no emulator error.
    assert stats["machine"] == "mps2-an385" and stats["processor"] == "cortex-m3"
    assert stats["image"].endswith("adcs_pil_fix_cortex-m3.elf")
    assert stats["steps_run"] == 500 and stats["emulator_error"] is None and stats["error_frames"] == 0
    ins = stats["instructions_per_step"]
    assert 0 < ins["min"] <= ins["median"] <= ins["max"] and len(stats["per_step"]) == 500
    assert stats["target"]["init_arena_bytes"] == 0  # nothing allocates on the target
    assert 0 < stats["size"]["state"] <= stats["size"]["static_ram"]  # the state object is in .bss
    assert "Processor in the loop (Cortex-M3, QEMU mps2-an385)" in res.report.read_text()

    rep = runner.replay(out, "fix")
    assert rep["identical"] is True and rep["steps"] == 500, rep
    assert all(v == 0 for v in rep["max_abs"].values()), rep["max_abs"]


@pytest.mark.req("PIL-06")
def test_unsupported_pairs_refused_in_one_line(tmp_path: Path) -> None:
    for variant, target in (("f64", "cortex-m4f"), ("fix", "cortex-m4f")):
        with pytest.raises(pil.PilError) as e:
            runner.execute(SCENARIO, tmp_path, variant, "pil", target=target)
        msg = str(e.value)
        assert "\n" not in msg and f"--target {target}" in msg and f"got {variant}" in msg, msg
    with pytest.raises(pil.PilError, match="unknown PIL target 'cortex-m7'"):
        runner.execute(SCENARIO, tmp_path, "f32", "pil", target="cortex-m7")
    with pytest.raises(ValueError, match="applies to --link pil only"):
        runner.execute(SCENARIO, tmp_path, "f32", "inproc", target="cortex-m3")
    assert not (tmp_path / "run.lcmlog").exists()  # refused before anything ran
