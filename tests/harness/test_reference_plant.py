"""The C++ plant (adcs_sim_openloop) against the numpy reference plant, open loop, same torque table."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

from adcs_harness.reference import plant as rp
from adcs_harness import quat
from adcs_harness.reference.runs import sim_binary
import pytest

pytestmark = pytest.mark.req("REF-05")

DATA = Path(__file__).parent / "data"
SCENARIO = DATA / "openloop_gyrostat.toml"
TORQUE = DATA / "openloop_gyrostat_torque.csv"


def agreement(c: np.ndarray, r: np.ndarray) -> dict[str, float]:
    """Max over FSW steps of: |q_c - q_r| (sign-invariant, unitless), |w_c - w_r| / max|w_r|,
    |h_c - h_r| / max|h_r| (relative to the signal scale)."""
    qc, qr = c[:, 1:5], r[:, 1:5]
    sgn = np.where(np.sum(qc * qr, axis=1) < 0.0, -1.0, 1.0)[:, None]
    return {
        "t": float(np.max(np.abs(c[:, 0] - r[:, 0]))),
        "q": float(np.max(np.abs(qc * sgn - qr))),
        "w_rel": float(np.max(np.abs(c[:, 5:8] - r[:, 5:8])) / np.max(np.abs(r[:, 5:8]))),
        "h_rel": float(np.max(np.abs(c[:, 8:] - r[:, 8:])) / np.max(np.abs(r[:, 8:]))),
    }


def test_cpp_openloop_matches_reference_plant_to_1e9(tmp_path: Path) -> None:
    exe = sim_binary("adcs_sim_openloop")
    out = tmp_path / "truth.csv"
    subprocess.run([str(exe), str(SCENARIO), "--torque-csv", str(TORQUE), "--out", str(out)], check=True)
    c = np.loadtxt(out, delimiter=",", skiprows=1)
    sc = rp.load_scenario(SCENARIO)
    r = rp.run_openloop(sc, TORQUE)
    assert c.shape == r.shape == (sc.n_steps + 1, 8 + len(sc.wheels))
    a = agreement(c, r)
    print(f"[record] open-loop agreement over {sc.n_steps} FSW steps: {a}")
    assert a["t"] < 1e-9 and a["q"] < 1e-9 and a["w_rel"] < 1e-9 and a["h_rel"] < 1e-9, a
    # the table was really applied: wheel 0 went 5 -> ... mNms, torque 3 mNm clipped to 2 mNm at 2.0 s
    h0 = r[:, 8]
    dh = (h0[260] - h0[200]) / 0.6  # 2.0 s .. 2.6 s: clipped command
    assert abs(dh - 2e-3) < 1e-12


def test_reference_plant_conserves_momentum_and_norm() -> None:
    sc = rp.load_scenario(SCENARIO)
    p = rp.ReferencePlant(sc)
    H0 = p.momentum_N()
    p.set_command(np.array([1e-3, -1e-3, 5e-4, 2e-4]))  # internal torques only
    for _ in range(2000):
        p.rk4(sc.sim_dt)
    assert np.max(np.abs(p.momentum_N() - H0)) < 1e-12 * max(1.0, float(np.linalg.norm(H0))) + 1e-15
    assert abs(float(np.linalg.norm(p.x[:4])) - 1.0) < 1e-15
    # torque-free rigid body about a principal axis spins at constant rate
    sc2 = rp.PlantScenario(inertia=np.diag([0.1521, 0.1521, 0.0375]), wheels=[], q0=quat.identity(),
                           w0=np.array([0.0, 0.0, 0.1]))
    p2 = rp.ReferencePlant(sc2)
    for _ in range(1000):
        p2.rk4(0.001)
    assert np.allclose(p2.x[4:7], [0.0, 0.0, 0.1], atol=1e-15)
    assert abs(quat.angle(p2.x[:4]) - 0.1) < 1e-12  # 0.1 rad/s for 1 s
