"""Full-run replay on the target: the default 300 s scenario (30,000 steps) flown with the flight core on the emulated
target (`adcs run --link pil`), then replayed through the host core of the same variant (`adcs replay`): every
telemetry and command message of every step must be bit-equal. Runs inside tools/netns-run (ctest pil_full_run).

One case per (variant, target) pair: a new pair is one more entry of PAIRS."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from adcs_harness import telemetry
from adcs_harness.paths import repo_root

pytestmark = pytest.mark.req("PIL-08")

SCENARIO = repo_root() / "scenarios" / "uys1_pd_ekf.toml"  # the thesis EKF scenario: 300 s at 100 Hz
STEPS = 30000
DEFAULT_TARGET = "cortex-m4f"  # the harness's PIL target when none is named
PAIRS = [("f32", "cortex-m4f"), ("fix", "cortex-m3")]
WALL_LIMIT_S = 60.0  # run + replay of one pair; the CI budget of this test


def _adcs(*args: str) -> subprocess.CompletedProcess[str]:
    """The `adcs` CLI of this interpreter's environment (the same package the tests import)."""
    return subprocess.run([sys.executable, "-c", "import sys; from adcs_harness.cli import main; sys.exit(main())",
                           *args], capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize(("variant", "target"), PAIRS)
def test_full_run_replays_bit_exact(tmp_path: Path, variant: str, target: str) -> None:
    out = tmp_path / "pil"
    t0 = time.monotonic()
    run = _adcs("run", str(SCENARIO), "--link", "pil", "--variant", variant, "--out", str(out), "--no-progress",
                *([] if target == DEFAULT_TARGET else ["--target", target]))
    t_run = time.monotonic() - t0
    assert run.returncode == 0, run.stdout + run.stderr  # exit 0: completed, requirement met, verdict pass
    m = json.loads((out / "metrics.json").read_text())
    assert m["requirement_met"] is True and m["verdict"] == "pass", m
    t1 = time.monotonic()
    rep = _adcs("replay", str(out), "--variant", variant)
    t_replay = time.monotonic() - t1
    assert rep.returncode == 0, rep.stdout + rep.stderr
    print(f"full run {variant} on {target}: PIL run {t_run:.1f} s, replay {t_replay:.1f} s")

    stats = json.loads((out / "pil_stats.json").read_text())
    assert stats["steps_run"] == STEPS and stats["emulator_error"] is None and stats["error_frames"] == 0
    res = json.loads((out / f"replay_{variant}.json").read_text())
    assert res["identical"] is True and res["first_diff_step"] is None, res
    assert res["steps"] == STEPS and res["undecodable_events"] == 0
    assert all(v == 0.0 for v in res["max_abs"].values()), res["max_abs"]
    # every step answered with one telemetry and one command message, so every output of every step was compared
    log = telemetry.read_log(out / "run.lcmlog")
    for ch in ("ADCS_FSW_TLM", "ADCS_WHEEL_CMD"):
        steps = log[ch]["step"]
        assert len(steps) == STEPS and sorted(int(k) for k in steps) == list(range(STEPS)), ch
    assert t_run + t_replay < WALL_LIMIT_S, (t_run, t_replay)
