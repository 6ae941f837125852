"""Regress golden check (adcs regress): the thesis EKF scenario (uys1_pd_ekf) for every variant vs tests/golden/regress.json.

The full set (6 scenarios x 3 variants, ~3 min) runs with `adcs regress`; this test keeps CI short with
that scenario and checks that the check itself can fail.
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from adcs_harness import regress, runner, telemetry
from adcs_harness.reference import fsw as ref


def _build() -> Path | None:
    b = os.environ.get("ADCS_BUILD_DIR")
    return Path(b) if b else None


@pytest.mark.req("MIS-POINT-01", "MIS-SETTLE-01", "MIS-VAR-01")
def test_default_scenario_matches_golden(tmp_path: Path) -> None:
    # A missing golden file or build is a failure with the message that says what to do, never a skip.
    assert regress.golden_path().is_file(), f"{regress.golden_path()} missing: run 'adcs regress --update'"
    t = regress.table(("uys1_pd_ekf",), runner.VARIANTS, _build(), tmp_path)
    g = json.loads(regress.golden_path().read_text())
    g = {**g, "scenarios": {"uys1_pd_ekf": g["scenarios"]["uys1_pd_ekf"]}}
    assert regress.check(t, g) == []
    fix = t["scenarios"]["uys1_pd_ekf"]["fix"]
    assert fix["requirement_met"]
    assert fix["band_ratio_f64"] <= 1.5  # fix band within 1.5x of f64 (docs/fixed-point.md)


@pytest.mark.req("HAR-07")
def test_check_detects_a_moved_metric() -> None:
    g = {"scenarios": {"s": {"fix": {"settling_time_s": 10.0, "steady_state_angle_deg": 0.1,
                                     "final_error_deg": 0.05, "peak_wheel_momentum_Nms": 0.01,
                                     "torque_clip_count": 100}}}}
    n = json.loads(json.dumps(g))
    assert regress.check(n, g) == []
    n["scenarios"]["s"]["fix"]["steady_state_angle_deg"] = 0.1 + 2e-4
    n["scenarios"]["s"]["fix"]["torque_clip_count"] = 103
    assert len(regress.check(n, g)) == 2


@pytest.mark.req("MIS-VAR-01")
def test_accuracy_against_f64() -> None:
    def row(met: bool, ratio: float) -> dict:
        return {"requirement_met": met, "band_ratio_f64": ratio}
    t = {"scenarios": {
        "a": {"f64": row(True, 1.0), "f32": row(True, 1.0), "fix": row(True, 1.49)},
        "b": {"f64": row(True, 1.0), "f32": row(True, 1.0), "fix": row(False, 1.94)},
        "c": {"f64": row(False, 1.0), "fix": row(False, 9.0)},  # f64 misses it too: not a shortfall of fix
        "d": {"f64": row(True, 1.0), "fix": row(True, float("nan"))}}}
    bad = regress.accuracy(t)
    assert bad == ["b/fix: requirement missed (f64 meets it)", "b/fix: steady-state band 1.94 x f64's (limit 1.5)",
                   "d/fix: steady-state band nan x f64's (limit 1.5)"]


@pytest.mark.req("FSW-NUM-07")
@pytest.mark.parametrize("scenario", regress.SCENARIOS)
def test_fix_never_saturates_in_the_regression_set(tmp_path: Path, scenario: str) -> None:
    # The fixed-point core's final saturation count (in-process run) is 0, and no step raised FAULT_NUM_SAT.
    row = regress.run_one(scenario, "fix", tmp_path, _build())
    assert row["num_sat_count"] == 0, f"{scenario}: {row['num_sat_count']} saturation(s)"
    tlm = telemetry.read_log(tmp_path / scenario / "fix" / "run.lcmlog")["ADCS_FSW_TLM"].last_per_step()
    flags = np.asarray(tlm["fault_flags"])
    assert len(flags) > 0
    assert not np.any(flags & ref.FAULT_NUM_SAT), np.flatnonzero(flags & ref.FAULT_NUM_SAT)[:10]
