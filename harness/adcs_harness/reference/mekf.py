"""Reference multiplicative EKF (docs/mekf.md), float64 numpy, written from the equations.

Markley & Crassidis (2014) formulation in the project's conventions (docs/sim.md, Frames and conventions): the truth is
``q_true = q_est ⊗ δq(δθ)`` (``A(q_true) = A(δq) A(q_est)``, a body-frame error), error state
``[δθ, δω]`` (model form) or ``[δθ, δb]`` (gyro form), update with attitude and rate, Joseph form,
multiplicative reset, gate on the 6-dof NIS, re-initialisation after repeated rejects.

Numerics differ from the C on purpose where the result does not: rotations are built from
``np.sinc``, the covariance is propagated with ``Φ`` from an explicit matrix polynomial, ``S⁻¹`` through
``np.linalg.cholesky`` + ``solve``; the discretisation itself (RK4 for Euler's equation, exact quaternion step
with the mean rate, ``Φ = I + F T + (F T)²/2``, the discrete process noise) is the documented model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .. import quat

Array = NDArray[np.float64]
DEG = np.pi / 180.0


def _sq(x: float) -> float:
    return x * x


@dataclass
class MekfParams:
    """MEKF table in the stored units of the FSW table (variances; defaults = the UYS-1 default image)."""

    torque_noise_sq: float = _sq(7.0e-6)                                       # [N^2 m^2 s]
    R_att: Array = field(default_factory=lambda: (np.array([0.002, 0.002, 0.02]) * DEG) ** 2)  # [rad^2]
    R_rate: Array = field(default_factory=lambda: (np.array([0.03, 0.03, 0.3]) * DEG) ** 2)    # [rad^2/s^2]
    gyro_arw_sq: float = _sq(0.15 * DEG / 60.0)                                # [rad^2/s]
    gyro_rrw_sq: float = _sq(0.5 * DEG / 3600.0 / 60.0)                        # [rad^2/s^3]
    gyro_bias0_var: float = _sq(20.0 * DEG / 3600.0)                           # [rad^2/s^2]
    gate_nis: float = 22.46
    max_consecutive_rejects: int = 10


@dataclass
class MekfResult:
    q: Array
    w: Array
    bias: Array
    P_diag: Array
    nis: float = 0.0
    gated: bool = False     # the sample went through the gate: nis is its NIS (6 dof)
    nis_scale: float = 0.0  # 1/sqrt(smallest eigenvalue of S): |d nis| <= 2 sqrt(nis) nis_scale |d nu| + ...
    updated: bool = False
    rejected: bool = False
    reinitialized: bool = False
    diverged: bool = False


def rotation_quat(w: Array, dt: float) -> Array:
    """Quaternion of the body rotation by a constant rate w over dt, in the kinematics q_{k+1} = dq ⊗ ... form:
    q_{k+1} = q_k ⊗ [sin(|w|dt/2) w/|w|, cos(|w|dt/2)] (a body-frame increment; equals Ω(w) q_k)."""
    half = 0.5 * dt * float(np.linalg.norm(w))
    v = 0.5 * dt * np.sinc(half / np.pi) * np.asarray(w, dtype=np.float64)
    return np.array([v[0], v[1], v[2], np.cos(half)])


def residual(q_est: Array, q_meas: Array) -> Array:
    """δθ with A(q_meas) = A(δq) A(q_est): 2 sign(δq4) δq_v, δq = q_est⁻¹ ⊗ q_meas."""
    dq = quat.mul(quat.conj(q_est), q_meas)
    return (2.0 if dq[3] >= 0.0 else -2.0) * dq[:3]


def apply(q: Array, dtheta: Array) -> Array:
    dq = np.array([0.5 * dtheta[0], 0.5 * dtheta[1], 0.5 * dtheta[2], 1.0])
    r = quat.mul(q, dq / np.linalg.norm(dq))
    r = r / np.linalg.norm(r)
    return -r if r[3] < 0.0 else r


class ReferenceMekf:
    def __init__(self, p: MekfParams, J: Array, dt: float, use_gyro: bool) -> None:
        self.p = p
        self.J = np.asarray(J, dtype=np.float64)
        self.J_inv = np.linalg.inv(self.J)
        self.dt = dt
        self.gyro = use_gyro
        self.reject_count = 0
        self.reinit_count = 0
        self.reset()

    def reset(self) -> None:
        self.q = quat.identity()
        self.w = np.zeros(3)
        self.b = np.zeros(3)
        self.h_prev = np.zeros(3)
        self.g_prev = np.zeros(3)
        self.P = np.zeros((6, 6))
        self.initialized = False
        self.consecutive = 0

    # model ---------------------------------------------------------------------------------------------
    def wdot(self, w: Array, h: Array, u: Array) -> Array:
        return self.J_inv @ (u - np.cross(w, self.J @ w + h))

    def jacobian(self, w: Array, h: Array) -> Array:
        F = np.zeros((6, 6))
        F[:3, :3] = -quat.skew(w)
        if self.gyro:
            F[:3, 3:] = -np.eye(3)
            return F
        F[:3, 3:] = np.eye(3)
        F[3:, 3:] = self.J_inv @ (quat.skew(self.J @ w + h) - quat.skew(w) @ self.J)
        return F

    def _R(self) -> Array:
        rg = self.p.gyro_arw_sq / self.dt if self.gyro else 0.0
        return np.concatenate([self.p.R_att, self.p.R_rate + rg])

    def _Qd(self) -> Array:
        T = self.dt
        Q = np.zeros((6, 6))
        if self.gyro:
            sv2, su2 = self.p.gyro_arw_sq, self.p.gyro_rrw_sq
            I3 = np.eye(3)
            Q[:3, :3] = (sv2 * T + su2 * T**3 / 3.0) * I3
            Q[:3, 3:] = Q[3:, :3] = -su2 * T**2 / 2.0 * I3
            Q[3:, 3:] = su2 * T * I3
            return Q
        M = self.p.torque_noise_sq * (self.J_inv @ self.J_inv.T)
        Q[:3, :3] = M * T**3 / 3.0
        Q[:3, 3:] = Q[3:, :3] = M * T**2 / 2.0
        Q[3:, 3:] = M * T
        return Q

    def _init_from(self, q: Array, w_meas: Array, h: Array, g: Array | None) -> None:
        qn = q / np.linalg.norm(q)
        self.q = -qn if qn[3] < 0.0 else qn
        self.h_prev = h.copy()
        R = self._R()
        self.P = np.diag(R)
        if self.gyro:
            self.b = np.zeros(3)
            self.g_prev = (g if g is not None else w_meas).copy()
            self.w = self.g_prev.copy()
            self.P[3:, 3:] = np.eye(3) * self.p.gyro_bias0_var
        else:
            self.w = w_meas.copy()
        self.consecutive = 0
        self.initialized = True

    def _propagate(self, u: Array, h: Array, g: Array | None) -> None:
        T = self.dt
        if self.gyro:
            gk = g if g is not None else self.g_prev
            wm = 0.5 * (self.g_prev + gk) - self.b
            self.g_prev = gk.copy()
            self.w = gk - self.b
            hm = self.h_prev
        else:
            hm = 0.5 * (self.h_prev + h)
            w0 = self.w
            k1 = self.wdot(w0, hm, u)
            k2 = self.wdot(w0 + 0.5 * T * k1, hm, u)
            k3 = self.wdot(w0 + 0.5 * T * k2, hm, u)
            k4 = self.wdot(w0 + T * k3, hm, u)
            self.w = w0 + T / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            wm = 0.5 * (w0 + self.w)
        q = quat.mul(self.q, rotation_quat(wm, T))
        q = q / np.linalg.norm(q)
        self.q = -q if q[3] < 0.0 else q
        FT = self.jacobian(wm, hm) * T
        Phi = np.eye(6) + FT + 0.5 * (FT @ FT)
        self.h_prev = h.copy()
        P = Phi @ self.P @ Phi.T + self._Qd()
        self.P = 0.5 * (P + P.T)

    def _fuse(self, q_meas: Array, w_meas: Array) -> tuple[str, float, float]:
        """Gate and update; (verdict, NIS, 1/sqrt(min eig S)), NIS 0 when the gate was not reached."""
        R = self._R()
        hsig = np.concatenate([np.ones(3), (-1.0 if self.gyro else 1.0) * np.ones(3)])
        H = np.diag(hsig)
        nu = np.concatenate([residual(self.q, q_meas), w_meas - self.w])
        S = H @ self.P @ H.T + np.diag(R)
        try:
            L = np.linalg.cholesky(S)
        except np.linalg.LinAlgError:
            return "numeric", 0.0, 0.0
        if float(np.min(np.diag(L)) ** 2) <= 1e-2 * float(np.min(R)):
            return "numeric", 0.0, 0.0
        z = np.linalg.solve(L, nu)
        nis = float(z @ z)
        scale = 1.0 / math.sqrt(float(np.min(np.linalg.eigvalsh(S))))
        if not np.isfinite(nis) or nis > self.p.gate_nis:
            return "gated", nis, scale
        K = np.linalg.solve(S, H @ self.P).T  # P H^T S^-1 (S symmetric)
        dx = K @ nu
        A = np.eye(6) - K @ H
        P = A @ self.P @ A.T + K @ np.diag(R) @ K.T
        self.P = 0.5 * (P + P.T)
        self.q = apply(self.q, dx[:3])
        if self.gyro:
            self.b = self.b + dx[3:]
            self.w = self.w - dx[3:]
        else:
            self.w = self.w + dx[3:]
        return "fused", nis, scale

    def step(self, u: Array, h: Array, g: Array | None, q_meas: Array, w_meas: Array, meas_new: bool) -> MekfResult:
        r = MekfResult(self.q, self.w, self.b, np.diag(self.P).copy())
        if not self.initialized:
            if meas_new:
                self._init_from(q_meas, w_meas, h, g)
                r.reinitialized = True
            return self._fill(r)
        self._propagate(u, h, g)
        if meas_new:
            what, r.nis, r.nis_scale = self._fuse(q_meas, w_meas)
            r.gated = what != "numeric"
            if what == "fused":
                self.consecutive = 0
                r.updated = True
            elif what == "gated":
                r.rejected = True
                self.reject_count += 1
                self.consecutive += 1
                if self.consecutive >= self.p.max_consecutive_rejects:
                    self._init_from(q_meas, w_meas, h, g)
                    self.reinit_count += 1
                    r.reinitialized = True
            else:
                self._init_from(q_meas, w_meas, h, g)
                self.reinit_count += 1
                r.reinitialized = r.diverged = True
        ok = bool(np.all(np.isfinite(self.P)) and np.all(np.isfinite(self.q)) and np.all(np.isfinite(self.w))
                  and np.all(np.diag(self.P) >= 0.0))
        if not ok:
            r.diverged = True
            self.reset()
            self.reinit_count += 1
        return self._fill(r)

    def _fill(self, r: MekfResult) -> MekfResult:
        r.q, r.w, r.bias, r.P_diag = self.q.copy(), self.w.copy(), self.b.copy(), np.diag(self.P).copy()
        return r
