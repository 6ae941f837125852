"""Control laws of docs/controllers.md in float64 numpy, transcribed from the equations.

Sources: robust PD-type [001 3.11-3.12] and PID-type [001 3.20] with the gains of [001 4.3, 4.4];
underactuated desired rates of Horri-Palmer (3.40/3.41), the proposed CNBQ (3.43-3.49) with
k_D = k'_D sign(q3) sign(q4) (3.44), the hybrid switch [001 4.6], the rate loop (3.50); rate damping.
The documented conventions (docs/controllers.md, adcs_ctrl_robust.h, adcs_ctrl_ua.h): q is the body
attitude relative to the reference q_BR = conj(q_est^-1 (x) q_ref), w_e = w_est - w_ref, every body axis
clamped to u_max and the clamped steps counted; anti-windup by conditional integration plus
|k_i eta_i| <= u_max; the underactuated laws run on the cyclic relabelling (f+1, f+2, f) of a failed axis f.

Every law returns, besides the clamped torque, the torque before the clamp (`u_unsat`) and a rounding
magnitude `u_mag` per axis (the sum of the absolute values of the terms that make u_unsat up): two
implementations of the same law on the same input can differ by a few unit roundoffs times u_mag, and
compare.py uses it to tell a legitimately ambiguous clamp (|u_unsat| within that band of u_max, or u_unsat
within it of 0 for a law that is clamped on both sides) from a wrong torque.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .. import quat

Array = NDArray[np.float64]

UA_HORRI_PALMER = 0
UA_CNBQ = 1
UA_HYBRID = 2


def _sym(diag: float, off: float) -> Array:
    """The symmetric 3x3 gain structure of [001 4.3, 4.4]: one diagonal and one off-diagonal value."""
    return np.full((3, 3), off) + (diag - off) * np.eye(3)


@dataclass
class RobustGains:
    """Gains of (3.11)/(3.20) before the 1/b2 factor. Defaults: PD-type of [001 4.3]."""

    integral: bool = False
    Kp1: Array = field(default_factory=lambda: _sym(1.8721e6, -0.1969e6))
    kp2: float = 1.3787e6
    Kd1: Array = field(default_factory=lambda: _sym(1.8261e6, 1.0435e6))
    b1: float = 1.0
    b2: float = 16.1222
    ki: float = 0.0


def robust_pid_gains() -> RobustGains:
    """PID-type gains of [001 4.4]."""
    return RobustGains(integral=True, Kp1=_sym(1.1004e9, -0.0968e9), kp2=8.6713e8,
                       Kd1=_sym(1.3318e9, 0.8636e9), b1=19.2771, b2=265.8488, ki=13324.0)


@dataclass
class LawOut:
    torque: Array             # [N m] after the per-axis clamp
    u_unsat: Array            # [N m] before the clamp
    u_mag: Array              # [N m] rounding magnitude per axis
    clamped: int = 0          # axes clamped this step
    kD: float = 0.0           # underactuated: k_D used
    w_d: Array = field(default_factory=lambda: np.zeros(3))
    q_BR: Array = field(default_factory=quat.identity)
    u_doubt: Array = field(default_factory=lambda: np.zeros(3))  # [N m] absolute widening (integrator)
    clamps: bool = True       # False: a law without a clamp (PD-empirical)


def clamp_count(u: Array, u_max: float) -> tuple[Array, int]:
    c = np.clip(u, -u_max, u_max)
    return c, int(np.sum(c != u))


def relative_attitude(q_err: Array) -> Array:
    """q_BR = conj(q_e): the body relative to the reference, whose kinematics are qdot = 1/2 Omega(w_e) q."""
    return quat.conj(q_err)


def kinematic_T(q_BR: Array) -> Array:
    """(q4 I + S(q)): qdot_v = 1/2 (q4 I + S(q)) w [001 3.38a-c]; its transpose (q4 I - S(q)) enters (3.12)."""
    return q_BR[3] * np.eye(3) + quat.skew(q_BR[:3])


class RobustLaw:
    """Robust PD-type (3.11) or PID-type (3.20) with the clamp, its counter and the anti-windup integrator.
    One state for both (the integrator is zeroed whenever a law is (re)selected); gains per step."""

    def __init__(self, u_max: float, dt: float) -> None:
        self.u_max = u_max
        self.dt = dt
        self.eta = np.zeros(3)
        self.sat_count = 0
        self.aw_hold_count = 0
        # bound on how far eta can be from another implementation's integrator, grown by every
        # anti-windup decision that rounding could flip (compare.py widens the torque band by k_i times it)
        self.eta_doubt = np.zeros(3)

    def reset(self) -> None:
        self.eta = np.zeros(3)
        self.eta_doubt = np.zeros(3)

    def step(self, g: RobustGains, q_err: Array, w_e: Array, ambiguous_rel: float = 0.0) -> LawOut:
        q = relative_attitude(q_err)
        qv, q4 = q[:3], float(q[3])
        KT = kinematic_T(q).T                                                 # q4 I - S(q)
        Kq = KT @ g.Kp1 + g.kp2 * (1.0 - q4) * np.eye(3)                      # (3.12)
        u = -(Kq @ qv + g.Kd1 @ w_e) / g.b2                                   # (3.11)
        mag = (np.abs(KT) @ (np.abs(g.Kp1) @ np.abs(qv)) + g.kp2 * abs(1.0 - q4) * np.abs(qv)
               + np.abs(g.Kd1) @ np.abs(w_e)) / g.b2
        doubt = np.zeros(3)
        if g.integral:
            u = u - g.ki * self.eta                                           # (3.20)
            mag = mag + g.ki * np.abs(self.eta)
            doubt = g.ki * self.eta_doubt
        torque, n = clamp_count(u, self.u_max)
        if n:
            self.sat_count += 1
        if g.integral:
            Tq = (2.0 - q4) * np.eye(3) - quat.skew(qv)
            d = qv + (g.b2 / (2.0 * g.b1)) * (Tq @ w_e)                       # eta' of (3.20)
            eta_max = self.u_max / g.ki
            for i in range(3):
                # -k_i eta: integrating d_i moves u_i by -k_i dt d_i; freeze it when that goes deeper
                deeper = (u[i] > self.u_max and d[i] < 0.0) or (u[i] < -self.u_max and d[i] > 0.0)
                band = ambiguous_rel * float(mag[i]) + float(doubt[i])
                if abs(abs(float(u[i])) - self.u_max) <= band:
                    self.eta_doubt[i] = min(self.eta_doubt[i] + self.dt * abs(float(d[i])), 2.0 * eta_max)
                if deeper:
                    self.aw_hold_count += 1
                else:
                    self.eta[i] = float(np.clip(self.eta[i] + self.dt * d[i], -eta_max, eta_max))
        return LawOut(torque=torque, u_unsat=u, u_mag=mag, clamped=n, q_BR=q, u_doubt=doubt)


@dataclass
class UaParams:
    """Underactuated law, defaults of [001 4.4]: CNBQ, saturated, a = 0.04, k = 0.4, g = 1.2, k'_D = 0.5."""

    law: int = UA_CNBQ
    saturate: bool = True
    k: float = 0.4
    g: float = 1.2
    a: Array = field(default_factory=lambda: np.full(4, 0.04))  # a3 := a2, a4 := a1 as printed in (3.49)
    kD_prime: float = 0.5
    hybrid_eps: float = 1.0e-4
    K_rate: Array = field(default_factory=lambda: np.array([10.0, 10.0]))
    den_min: float = 1.0e-12


def sat(x: float, a: float) -> float:
    """(3.42)."""
    return a if x > a else (-a if x < -a else x)


def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def ua_axes(f: int) -> tuple[int, int, int]:
    """Body indices playing the thesis axes 1, 2, 3 for a failed axis f (even permutation)."""
    return ((f + 1) % 3, (f + 2) % 3, f)


def desired_rates(p: UaParams, q: Array, kD: float) -> tuple[float, float, tuple[float, float]]:
    """(w_d1, w_d2) of (3.41)+(3.49) (saturated) or (3.40)+(3.48), in the thesis labelling (3 unactuated),
    and their rounding magnitudes."""
    q1, q2, q3 = float(q[0]), float(q[1]), float(q[2])
    n = max(q1 * q1 + q2 * q2, p.den_min)
    s = sat if p.saturate else (lambda x, a: x)
    r23, r13 = q2 * q3 / n, q1 * q3 / n
    t1 = (-p.k * q1, p.g * s(r23, p.a[0]), 0.5 * p.g * kD * s(r13, p.a[2]))
    t2 = (-p.k * q2, -p.g * s(r13, p.a[1]), 0.5 * p.g * kD * s(r23, p.a[3]))
    return sum(t1), sum(t2), (sum(abs(t) for t in t1), sum(abs(t) for t in t2))


class UaLaw:
    """Desired rates, then (3.50) u = J (-K (w - w_d) + w_d'), w_d' the backward difference."""

    def __init__(self, p: UaParams, J_diag: Array, u_max: float, dt: float) -> None:
        self.p = p
        self.J = np.asarray(J_diag, dtype=np.float64)
        self.u_max = u_max
        self.dt = dt
        self.w_d_prev: Array | None = None
        self.switched = False
        self.sat_count = 0

    def reset(self) -> None:
        self.w_d_prev = None
        self.switched = False

    def k_D(self, q: Array) -> float:
        p = self.p
        if p.law == UA_HYBRID and abs(1.0 - float(q[3])) <= p.hybrid_eps:
            self.switched = True  # T_e of (4.6): k_D = 0 from this step on
        if p.law == UA_CNBQ or (p.law == UA_HYBRID and not self.switched):
            return p.kD_prime * _sign(float(q[2])) * _sign(float(q[3]))  # (3.44)
        return 0.0

    def step(self, q_err: Array, w_e: Array, failed_axis: int) -> LawOut:
        had_prev = self.w_d_prev is not None
        qb = relative_attitude(q_err)
        if qb[3] < 0.0:
            qb = -qb  # shortest rotation: sign(q4) = +1
        ia, ib, f = ua_axes(failed_axis)
        q = np.array([qb[ia], qb[ib], qb[f], qb[3]])
        kD = self.k_D(q)
        wd1, wd2, (m1, m2) = desired_rates(self.p, q, kD)
        w_d = np.zeros(3)
        w_d[ia], w_d[ib] = wd1, wd2
        w_d_dot = np.zeros(3) if self.w_d_prev is None else (w_d - self.w_d_prev) / self.dt
        wd_mag = np.zeros(3)
        wd_mag[ia], wd_mag[ib] = m1, m2
        prev_mag = np.abs(self.w_d_prev) if self.w_d_prev is not None else np.zeros(3)
        self.w_d_prev = w_d
        u = np.zeros(3)
        mag = np.zeros(3)
        for j, i in enumerate((ia, ib)):
            K = float(self.p.K_rate[j])
            u[i] = self.J[i] * (-K * (w_e[i] - w_d[i]) + w_d_dot[i])
            dd = (wd_mag[i] + prev_mag[i]) / self.dt if had_prev else 0.0
            mag[i] = self.J[i] * (K * (abs(w_e[i]) + wd_mag[i]) + dd)
        torque, n = clamp_count(u, self.u_max)
        if n:
            self.sat_count += 1
        return LawOut(torque=torque, u_unsat=u, u_mag=mag, clamped=n, kD=kD, w_d=w_d, q_BR=qb)


def pd_empirical(kp: float, kd: float, J_diag: Array, q_err: Array, w_e: Array) -> LawOut:
    """[001 3.7-3.10]: tau_i = 2 kp J_i q_e,i q_e,4 - kd J_i w_e,i (w_e = w_est - w_ref); no clamp of its own."""
    t1 = kp * J_diag * quat.small_angle(q_err)
    t2 = -kd * J_diag * w_e
    u = t1 + t2
    return LawOut(torque=u, u_unsat=u, u_mag=np.abs(t1) + np.abs(t2), clamps=False)


def rate_damping(gain: float, J: Array, w: Array, u_max: float, no_torque_axis: int) -> LawOut:
    """u = -rd_gain J w, clamped per axis, 0 on the axis without torque (docs/controllers.md).

    The clamp is counted on every axis before the unactuated one is zeroed (what the core does; the document
    does not say)."""
    u = -gain * (J @ w)
    mag = gain * (np.abs(J) @ np.abs(w))
    torque, n = clamp_count(u, u_max)
    if 0 <= no_torque_axis <= 2:
        torque[no_torque_axis] = 0.0
    return LawOut(torque=torque, u_unsat=u, u_mag=mag, clamped=n)


def hybrid_margin(q4: float, eps: float) -> float:
    return abs(abs(1.0 - q4) - eps) / eps if eps > 0.0 else math.inf
