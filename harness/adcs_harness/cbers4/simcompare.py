"""Run the C++ open-loop sim (``adcs_sim_openloop``) on the CBERS-4 scenario with the Appendix A inputs.

Per input a scenario and a torque table are generated into the output folder from
``scenarios/cbers4_open_loop.toml``. Mapping between the thesis's model and the sim (docs/cbers4.md):
* the thesis's I_x is the body inertia excluding the rotors' axial inertia (5.38 has I_x dw = ... - T with
  dh = T - J dw), the sim's inertia is the locked-rotor total: the generated scenario uses I + J
  (``locked_inertia=False`` keeps the committed scenario's I, to show the size of that choice);
* the thesis's h is the rotor momentum relative to the body, the sim's the rotor's inertial momentum:
  h_thesis = h_sim - J w;
* the sim holds the command for each 10 ms FSW period: the table samples the input every 10 ms.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np

from .. import paths
from . import attitude, params

SCENARIO = "cbers4_open_loop.toml"


def openloop_binary(build: Path | None = None) -> Path:
    exe = (build or paths.build_dir()) / "sim" / "adcs_sim_openloop"
    if not exe.is_file():
        raise paths.BuildNotFoundError(f"{exe} missing: build target adcs_sim_openloop")
    return exe


def write_inputs(inp: params.Input, out: Path, period: float = params.DT, locked_inertia: bool = True,
                 tag: str = "") -> Path:
    """Scenario + torque table for one input in `out`; returns the scenario path."""
    out.mkdir(parents=True, exist_ok=True)
    name = f"cbers4_{inp.key}{tag}"
    n = int(round(params.T_FINAL / period))
    rows = [f"{k * period:.6f},{inp.scalar(k * period)!r},{inp.scalar(k * period)!r},{inp.scalar(k * period)!r}"
            for k in range(n)]
    (out / f"{name}_torque.csv").write_text(
        f"# CBERS-4 input '{inp.key}' ({inp.label}), sampled every {period} s (generated)\n"
        "t_s,tau_x_Nm,tau_y_Nm,tau_z_Nm\n" + "\n".join(rows) + "\n")
    text = (paths.repo_root() / "scenarios" / SCENARIO).read_text()
    text = re.sub(r'torque_csv\s*=\s*"[^"]*"', f'torque_csv = "{name}_torque.csv"', text)
    text = re.sub(r'name\s*=\s*"cbers4_open_loop"', f'name = "{name}"', text)
    if locked_inertia:
        I = [params.IX + params.JW, params.IY + params.JW, params.IZ + params.JW]
        text = re.sub(r"inertia_kg_m2\s*=\s*\[[^\]]*\]", f"inertia_kg_m2 = [{I[0]!r}, {I[1]!r}, {I[2]!r}]", text)
    scen = out / f"{name}.toml"
    scen.write_text(text)
    return scen


def run(scenario: Path, out_csv: Path, build: Path | None = None) -> dict[str, np.ndarray]:
    """Run the open-loop driver; returns t, euler (psi, theta, phi), w, h_sim and h_thesis."""
    exe = openloop_binary(build)
    res = subprocess.run([str(exe), str(scenario), "--out", str(out_csv)], capture_output=True, text=True,
                         timeout=120)
    if res.returncode != 0:
        raise RuntimeError(f"{exe.name} {scenario.name} failed ({res.returncode}): {res.stderr.strip()}")
    d = np.genfromtxt(out_csv, delimiter=",", names=True)
    t = np.asarray(d["t_s"])
    q = np.column_stack([d["q1"], d["q2"], d["q3"], d["q4"]])
    w = np.column_stack([d["wx_rad_s"], d["wy_rad_s"], d["wz_rad_s"]])
    h = np.column_stack([d["h0_Nms"], d["h1_Nms"], d["h2_Nms"]])
    return {"t": t, "euler": attitude.euler313_series(q), "w": w, "h_sim": h, "h_thesis": h - params.JW * w}
