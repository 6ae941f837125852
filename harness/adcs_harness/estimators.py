"""Estimator comparison (docs/mekf.md, "Comparison"): the thesis EKF (as published and the
default form), the MEKF and the raw sensor, at 2 Hz and at 100 Hz star-tracker rate, without and with a rate
gyro, over N noise seeds of the default scenario (uys1_pd_mekf_2hz: 180 deg pitch error + 2 deg/s, PD
kp 1 kd 2.5, no disturbance). In-process link, runs in parallel and cached (seeds/runs.py).

Per run (true error angle 2 atan2(|q_e,v|, |q_e,4|) of q_true^-1 (x) q_ref):
  settling_s      last exit from 0.5 deg (inf when outside at the end)
  band_deg        max error angle over [200, 300] s (the steady-state window of the done criterion)
  est_rms_deg     RMS of the estimate error angle (q_true^-1 (x) q_est) over the same window
  met             settled and band_deg < 0.5
Per case: mean and max over the seeds, and how many seeds met 0.5 deg.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import metrics, quat
from .paths import repo_root
from .seeds import runs

ESTIMATORS = ("ekf_as_published", "ekf", "mekf", "raw")
RATES_HZ = (2.0, 100.0)
GYRO_TABLE = """[sensors.gyro]
enabled = true
arw_deg_rt_h = 0.15
bias_instability_deg_h = 3.0
bias_instability_tau_s = 300.0
rrw_deg_h_rt_h = 0.5
bias_deg_h = [20.0, -15.0, 10.0]
scale_factor_ppm = [300.0, 300.0, 300.0]

"""
GYRO_FSW = "gyro = true\nmekf_gyro_arw_deg_rt_h = 0.15\nmekf_gyro_rrw_deg_h_rt_h = 0.5\nmekf_gyro_bias_sigma_deg_h = 30.0\n"
WINDOW_S = (200.0, 300.0)
REQUIREMENT_DEG = 0.5


@dataclass(frozen=True)
class Case:
    estimator: str
    rate_hz: float
    gyro: bool

    @property
    def name(self) -> str:
        return f"{self.estimator}_{int(self.rate_hz)}hz_{'gyro' if self.gyro else 'nogyro'}"


def base_scenario() -> str:
    return (repo_root() / "scenarios" / "uys1_pd_mekf_2hz.toml").read_text()


def scenario_text(case: Case, seed: int, base: str | None = None, duration_s: float = 300.0) -> str:
    """The default scenario with this case's estimator, star-tracker rate, gyro and noise seed."""
    s = base if base is not None else base_scenario()
    lines = []
    for ln in s.splitlines():
        key = ln.split("=")[0].strip()
        if key == "seed":
            ln = f"seed = {seed}"
        elif key == "rate_hz":
            ln = f"rate_hz = {case.rate_hz:g}"
        elif key == "estimator":
            ln = f'estimator = "{case.estimator}"'
        elif key == "duration_s":
            ln = f"duration_s = {duration_s:g}"
        lines.append(ln)
    s = "\n".join(lines) + "\n"
    if case.gyro:
        s = s.replace("[sensors.tachometer]", GYRO_TABLE + "[sensors.tachometer]")
        s = s.replace("[fsw]\n", "[fsw]\n" + GYRO_FSW)
    return s


def run_metrics(sr: runs.Series, window: tuple[float, float] = WINDOW_S) -> dict[str, float | bool]:
    ang = sr.angle_deg
    settle = metrics.settling_time(sr.t, ang, REQUIREMENT_DEG)
    w = (sr.t >= window[0]) & (sr.t <= window[1])
    band = float(np.max(ang[w])) if np.any(w) else math.nan
    est = quat.angle_deg(quat.mul(sr.qe, quat.conj(sr.qe_est)))  # q_true^-1 (x) q_est
    rms = float(np.sqrt(np.mean(est[w] ** 2))) if np.any(w) else math.nan
    return {"settling_s": float(settle), "band_deg": band, "est_rms_deg": rms,
            "met": bool(math.isfinite(settle) and band < REQUIREMENT_DEG)}


def _agg(vals: list[float]) -> dict[str, float]:
    a = np.asarray(vals, dtype=float)
    return {"mean": float(np.mean(a)), "max": float(np.max(a)), "min": float(np.min(a))}


def run(out_dir: Path, seeds: int = 20, variant: str = "f64", jobs: int = 2, build: Path | None = None,
        progress: bool = True, cases: list[Case] | None = None, duration_s: float = 300.0) -> dict[str, Any]:
    """Run the comparison; writes out_dir/estimators.json and out_dir/report.md; returns the document."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    todo = cases or [Case(e, r, g) for g in (False, True) for r in RATES_HZ for e in ESTIMATORS]
    base = base_scenario()
    seed_list = [1000 + i for i in range(1, seeds + 1)]
    runner = runs.Runner(out_dir / "cache", build=build, jobs=jobs, progress=progress)
    job_list = [runs.Job(f"{c.name}_s{sd}", scenario_text(c, sd, base, duration_s), variant)
                for c in todo for sd in seed_list]
    series = runner.run(job_list, desc="estimators")
    window = (min(WINDOW_S[0], 2.0 * duration_s / 3.0), duration_s)
    rows = []
    for c in todo:
        per = [run_metrics(series[f"{c.name}_s{sd}"], window) for sd in seed_list]
        rows.append({
            "case": c.name, "estimator": c.estimator, "rate_hz": c.rate_hz, "gyro": c.gyro,
            "settling_s": _agg([float(p["settling_s"]) for p in per]),
            "band_deg": _agg([float(p["band_deg"]) for p in per]),
            "est_rms_deg": _agg([float(p["est_rms_deg"]) for p in per]),
            "seeds_met": int(sum(1 for p in per if p["met"])),
            "seeds": len(per),
            "per_seed": per,
        })
    doc = {"variant": variant, "seeds": seed_list, "window_s": list(window), "requirement_deg": REQUIREMENT_DEG,
           "criterion": __doc__.split("Per run")[1].strip() if __doc__ else "", "rows": rows,
           "runs": {"ran": runner.ran, "reused": runner.reused}, "runtime_s": time.monotonic() - t0}
    (out_dir / "estimators.json").write_text(json.dumps(doc, indent=1, default=_json_default) + "\n")
    (out_dir / "report.md").write_text(table_markdown(doc))
    return doc


def _json_default(o: Any) -> Any:
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(type(o).__name__)


def _f(x: float, nd: int = 3) -> str:
    return "inf" if not math.isfinite(x) else f"{x:.{nd}f}"


def table_markdown(doc: dict[str, Any]) -> str:
    n = len(doc["seeds"])
    out = [f"# Estimator comparison ({doc['variant']}, {n} noise seeds, window {doc['window_s'][0]:g}-"
           f"{doc['window_s'][1]:g} s)", "",
           "| estimator | ST rate | gyro | settling < 0.5 deg mean / max [s] | band mean / max [deg] | "
           "estimate RMS mean / max [deg] | seeds < 0.5 deg |",
           "|---|---|---|---|---|---|---|"]
    for r in doc["rows"]:
        out.append(f"| {r['estimator']} | {r['rate_hz']:g} Hz | {'yes' if r['gyro'] else 'no'} | "
                   f"{_f(r['settling_s']['mean'], 2)} / {_f(r['settling_s']['max'], 2)} | "
                   f"{_f(r['band_deg']['mean'], 4)} / {_f(r['band_deg']['max'], 4)} | "
                   f"{_f(r['est_rms_deg']['mean'], 4)} / {_f(r['est_rms_deg']['max'], 4)} | "
                   f"{r['seeds_met']}/{r['seeds']} |")
    return "\n".join(out) + "\n"
