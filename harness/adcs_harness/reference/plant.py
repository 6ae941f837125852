"""Reference plant: rigid body + reaction wheels (docs/sim.md, Dynamics), RK4, numpy float64. No environment.

Physics (written from first principles, docs/sim.md / [001 2.25-2.28] with the ordinary cross product):
  state x = [q_BN (4), w_BN_B (3), h (n)], h_i the axial angular momentum of rotor i in the inertial
  sense, h_i = Js_i (Omega_i + a_i . w), Omega_i the rotor speed relative to the body;
  total momentum (body frame) H = J_b w + sum_i a_i h_i, with J_b = J - sum_i Js_i a_i a_i^T the inertia
  of the body without the rotors' spin inertia (J: the scenario's inertia, rotors locked);
  dH/dt (inertial) = 0 without external torque  =>  J_b wdot = -w x H + u,  u = -sum_i a_i hdot_i;
  hdot_i = tau_i, the motor torque (command held over the FSW period, clipped to +-torque_max, and cut
  while |h_i| >= momentum_max and pushing further out);
  qdot = 0.5 Omega(w) q with Omega of [001 2.17].
Integration: classic RK4 at sim_dt, q renormalised after each step; commands change only at FSW steps
(every fsw_period) and are looked up in the torque table as the last row with time <= t_k (zero before
the first row), the table convention of docs/sim.md.
"""

from __future__ import annotations

import csv
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .. import quat

Array = NDArray[np.float64]


@dataclass
class Wheel:
    axis_B: Array
    spin_inertia: float
    torque_max: float
    momentum_max: float
    h0: float = 0.0


@dataclass
class PlantScenario:
    """The subset of a scenario TOML the open-loop plant needs."""

    inertia: Array
    wheels: list[Wheel]
    q0: Array
    w0: Array
    sim_dt: float = 0.001
    fsw_period: float = 0.01
    duration: float = 1.0
    torque_csv: Path | None = None
    extras: dict[str, object] = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        return int(round(self.duration / self.fsw_period))

    @property
    def substeps(self) -> int:
        return int(round(self.fsw_period / self.sim_dt))


def load_scenario(path: Path) -> PlantScenario:
    """Parse inertia, wheels, initial state and timing from a scenario TOML (environment ignored)."""
    path = Path(path)
    doc = tomllib.loads(path.read_text())
    sim = doc.get("simulation", {})
    j = np.asarray(doc["spacecraft"]["inertia_kg_m2"], dtype=np.float64)
    inertia = np.diag(j) if j.ndim == 1 else j
    wheels = []
    for w in doc.get("actuators", {}).get("wheel", []):
        a = np.asarray(w["axis_B"], dtype=np.float64)
        wheels.append(Wheel(a / np.linalg.norm(a), float(w["spin_inertia_kg_m2"]), float(w["torque_max_Nm"]),
                            float(w["momentum_max_Nms"]), float(w.get("h0_Nms", 0.0))))
    init = doc.get("initial", {})
    q0 = np.asarray(init.get("q_BN", [0.0, 0.0, 0.0, 1.0]), dtype=np.float64)
    w0 = np.asarray(init.get("w_BN_B_deg_s", [0.0, 0.0, 0.0]), dtype=np.float64) * (math.pi / 180.0)
    csv_name = doc.get("openloop", {}).get("torque_csv")
    return PlantScenario(
        inertia=inertia, wheels=wheels, q0=q0 / np.linalg.norm(q0), w0=w0,
        sim_dt=float(sim.get("sim_dt_s", 0.001)), fsw_period=float(sim.get("fsw_period_s", 0.01)),
        duration=float(sim["duration_s"]),
        torque_csv=(path.parent / csv_name) if csv_name else None,
    )


def load_torque_table(path: Path, n_wheels: int) -> tuple[Array, Array]:
    """time,tau_0..tau_{n-1} rows (an optional header line, '#' comments) -> (t[k], tau[k, n])."""
    ts, taus = [], []
    with open(path, newline="") as fh:
        for row in csv.reader(fh):
            if not row or row[0].strip().startswith("#"):
                continue
            if row[0].strip()[:1].isalpha():
                continue  # header
            vals = [float(x) for x in row]
            if len(vals) != n_wheels + 1:
                raise ValueError(f"{path}: expected {n_wheels + 1} columns, got {len(vals)}")
            ts.append(vals[0])
            taus.append(vals[1:])
    return np.asarray(ts), np.asarray(taus).reshape(len(ts), n_wheels)


def torque_at(t_tab: Array, tau_tab: Array, t: float) -> Array:
    """Last row with time <= t (1e-9 relative slack for the float step times), zero before the first."""
    k = int(np.searchsorted(t_tab, t + 1e-9 * max(1.0, abs(t)), side="right"))
    return np.zeros(tau_tab.shape[1]) if k == 0 else tau_tab[k - 1].copy()


class ReferencePlant:
    """Gyrostat with n reaction wheels; state q (4), w (3), h (n)."""

    def __init__(self, sc: PlantScenario) -> None:
        self.sc = sc
        self.A = np.array([w.axis_B for w in sc.wheels]).T.reshape(3, len(sc.wheels))  # 3 x n
        js = np.array([w.spin_inertia for w in sc.wheels])
        self.J_b = sc.inertia - (self.A * js) @ self.A.T
        self.J_b_inv = np.linalg.inv(self.J_b)
        self.tmax = np.array([w.torque_max for w in sc.wheels])
        self.hmax = np.array([w.momentum_max for w in sc.wheels])
        self.x = np.concatenate([sc.q0, sc.w0, [w.h0 for w in sc.wheels]])
        self.cmd = np.zeros(len(sc.wheels))

    def set_command(self, tau: Array) -> None:
        tau = np.where(np.isfinite(tau), tau, 0.0)
        self.cmd = np.clip(tau, -self.tmax, self.tmax)

    def derivative(self, x: Array) -> Array:
        q, w, h = x[:4], x[4:7], x[7:]
        drive = np.where(((h >= self.hmax) & (self.cmd > 0)) | ((h <= -self.hmax) & (self.cmd < 0)), 0.0, self.cmd)
        hdot = drive
        u = -self.A @ hdot
        H = self.J_b @ w + self.A @ h
        wdot = self.J_b_inv @ (u - np.cross(w, H))
        qdot = 0.5 * quat.omega_rate(w) @ q
        return np.concatenate([qdot, wdot, hdot])

    def rk4(self, dt: float) -> None:
        x = self.x
        k1 = self.derivative(x)
        k2 = self.derivative(x + 0.5 * dt * k1)
        k3 = self.derivative(x + 0.5 * dt * k2)
        k4 = self.derivative(x + dt * k3)
        self.x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        self.x[:4] /= np.linalg.norm(self.x[:4])

    def momentum_N(self) -> Array:
        """Total angular momentum in N: A(q)^T (J_b w + sum a_i h_i) (conserved without torque)."""
        q, w, h = self.x[:4], self.x[4:7], self.x[7:]
        return quat.dcm(q).T @ (self.J_b @ w + self.A @ h)


def run_openloop(sc: PlantScenario, torque_csv: Path | None = None) -> Array:
    """Rows t, q1..q4, w (3), h (n) at every FSW step k = 0..N (the layout of adcs_sim_openloop --out)."""
    path = torque_csv or sc.torque_csv
    if path is None:
        raise ValueError("no torque table: pass torque_csv or set [openloop] torque_csv")
    t_tab, tau_tab = load_torque_table(path, len(sc.wheels))
    plant = ReferencePlant(sc)
    rows = []
    for k in range(sc.n_steps):
        t = k * sc.fsw_period
        rows.append(np.concatenate([[t], plant.x]))
        plant.set_command(torque_at(t_tab, tau_tab, t))
        for _ in range(sc.substeps):
            plant.rk4(sc.sim_dt)
    rows.append(np.concatenate([[sc.n_steps * sc.fsw_period], plant.x]))
    return np.asarray(rows)
