"""CBERS-4: the C++ open-loop sim on the same torque inputs agrees with the first-principles model
(short horizon); skipped when no build tree with adcs_sim_openloop exists."""

from __future__ import annotations

from pathlib import Path

import pytest

from adcs_harness import paths
from adcs_harness.cbers4 import analysis, simcompare

pytestmark = pytest.mark.req("HAR-05")


def test_sim_matches_first_principles_not_as_published(tmp_path: Path) -> None:
    try:
        simcompare.openloop_binary()
    except paths.BuildNotFoundError as exc:
        pytest.fail(f"{exc} (build target adcs_sim_openloop)")
    models = {k: analysis.analyse_model(k) for k in analysis.MODEL_TITLES}
    res = analysis.sim_comparison(models, tmp_path, horizon=0.3)
    for key, r in res["inputs"].items():
        d = r["max_abs_diff_rad"]
        assert d["sim_vs_fp_nonlinear"][1] < 1e-9, (key, d)  # theta
        assert d["sim_vs_fp_nonlinear"][3] < 1e-9, (key, d)  # psi + phi
        assert r["max_abs_diff_h_Nms"]["sim_vs_fp_nonlinear"] < 1e-7, key
        assert d["sim_vs_pub_nonlinear"][1] > 1e-7, (key, d)
