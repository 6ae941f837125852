"""The reference model where the flight core became general: full inertia J_B (MEKF, rate damping), per-wheel
torque and momentum limits (the laws clamp at the smallest installed one), the "scale" wheel-limit mode
against hand-derived vectors, and the full-J MEKF propagation against an independent computation."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import linprog
from scipy.spatial.transform import Rotation

from adcs_harness.reference import fsw as ref
from adcs_harness.reference import mekf as mk
from adcs_harness import quat

pytestmark = pytest.mark.req("REF-04")

TMAX = 2.0e-3
S3 = math.sqrt(3.0)
PYRAMID = np.vstack([np.eye(3), np.ones((1, 3)) / S3])  # x, y, z and a skew wheel on (1, 1, 1)/sqrt 3
J_FULL = np.array([[0.1521, 0.0012, -0.0008], [0.0012, 0.1490, 0.0005], [-0.0008, 0.0005, 0.0375]])



# ---- general model: per-wheel limits, full inertia --------------------------------------------------------------

def _params(**kw: Any) -> ref.FswParams:
    p = ref.FswParams()
    for k, v in kw.items():
        setattr(p, k, v)
    return p


def test_per_wheel_torque_and_momentum_limits_clip_mode() -> None:
    p = _params(wheel_torque_max_Nm=np.array([1e-3, 2e-3, 3e-3, 1e-4]), wheel_h_max_Nms=np.array([0.03, 0.03, 0.01, 0.03]))
    h = np.array([0.0, 0.0, 0.00999, 0.0])  # wheel 2: (0.01 - 0.00999) / 0.01 s = 1e-3 N m of room
    out = ref.wheel_torques(p, -np.array([2e-3, 2e-3, 2e-3]), h)
    assert out["torque"][:3] == pytest.approx([1e-3, 2e-3, 1e-3], rel=1e-9)
    assert out["clipped"] == 1 and out["momentum_limited"] == 1
    # "scale" with the same limits: s = min(1/2 (wheel 0 torque), room/2 (wheel 2 momentum)), direction kept
    p.wheel_limit = ref.WHEEL_LIMIT_SCALE
    out = ref.wheel_torques(p, -np.array([2e-3, 2e-3, 2e-3]), h)
    room = (0.01 - 0.00999) / 0.01
    assert out["scale"] == min(0.5, room / 2e-3)
    np.testing.assert_allclose(out["torque"][:3], [2e-3 * out["scale"]] * 3, rtol=1e-15)
    assert out["clipped"] == 1 and out["momentum_limited"] == 1
    # the laws clamp at the smallest installed torque_max (wheel 3 is not installed)
    assert p.u_max == 1e-3
    p.n_wheels = 4
    assert p.u_max == 1e-4


def test_laws_and_rate_damping_use_the_smallest_installed_limit() -> None:
    p = _params(estimator=ref.EST_RAW, wheel_torque_max_Nm=np.array([2e-3, 1.5e-3, 2e-3, 1e-6]), J_B=J_FULL.copy())
    p.fdir.enabled = False
    m = ref.ReferenceFsw(ref.table_from_params(p))
    assert m.robust.u_max == 1.5e-3 and m.ua.u_max == 1.5e-3
    assert m.ua.J.tolist() == np.diag(J_FULL).tolist()  # the underactuated law: the diagonal
    w = np.array([0.3, -0.2, 0.05])  # > rd_enter: rate damping with the full J, clamped at 1.5 mNm
    st = {"utime": 0, "sample_utime": 0, "q_BN": quat.identity(), "w_BN_B": w, "status": 0}
    tach = {"n_wheels": 3, "h_Nms": np.zeros(4), "status": np.zeros(4, dtype=int)}
    o = m.step(st, tach)
    assert o["mode"] == ref.MODE_RATE_DAMPING
    np.testing.assert_array_equal(o["torque_body_Nm"], np.clip(-0.5 * (J_FULL @ w), -1.5e-3, 1.5e-3))
    np.testing.assert_array_equal(o["law_u_unsat"], -0.5 * (J_FULL @ w))


def test_pd_uses_the_diagonal_and_the_mekf_the_full_inertia() -> None:
    p = _params(J_B=J_FULL.copy())
    p.fdir.enabled = False
    m = ref.ReferenceFsw(ref.table_from_params(p))
    np.testing.assert_array_equal(m.mekf.J, J_FULL)
    np.testing.assert_array_equal(m.J_inv, np.linalg.inv(J_FULL))
    q = np.array([math.sin(math.radians(1.0)), 0.0, 0.0, math.cos(math.radians(1.0))])  # 2 deg about x
    st = {"utime": 0, "sample_utime": 0, "q_BN": q, "w_BN_B": np.zeros(3), "status": 0}
    tach = {"n_wheels": 3, "h_Nms": np.zeros(4), "status": np.zeros(4, dtype=int)}
    o = m.step(st, tach)
    assert o["mode"] == ref.MODE_POINTING
    # tau_i = 2 kp J_ii q_e,i q_e,4: only the x axis, with J_xx (no product of inertia)
    assert o["torque_body_Nm"] == pytest.approx([-0.1521 * math.sin(math.radians(2.0)), 0.0, 0.0], abs=1e-18)


# ---- "scale" ---------------------------------------------------------------------------------------------------

def test_scale_triad_keeps_the_direction_and_s_is_exact() -> None:
    p = _params(wheel_limit=ref.WHEEL_LIMIT_SCALE)
    u = np.array([-4e-3, 1e-3, 0.5e-3])  # tau0 = -u = (4, -1, -0.5) mNm: wheel 0 at twice its limit
    out = ref.wheel_torques(p, u, np.zeros(4))
    assert out["scale"] == 0.5
    np.testing.assert_array_equal(out["torque"], [2e-3, -0.5e-3, -0.25e-3, 0.0])
    np.testing.assert_array_equal(out["achieved_B"], 0.5 * u)
    assert out["clipped"] == 1 and out["momentum_limited"] == 0
    clip = ref.wheel_torques(_params(), u, np.zeros(4))  # clip: each wheel alone, the direction changes
    np.testing.assert_array_equal(clip["torque"], [2e-3, -1e-3, -0.5e-3, 0.0])
    assert clip["clipped"] == 1
    # within every bound: untouched
    np.testing.assert_array_equal(ref.wheel_torques(p, u / 4, np.zeros(4))["torque"][:3], -u / 4)


def test_scale_momentum_bound_binding() -> None:
    p = _params(wheel_limit=ref.WHEEL_LIMIT_SCALE)
    h = np.array([0.0, 0.02999, 0.0, 0.0])  # wheel 1: (30 - 29.99) mNms / 10 ms = 1 mNm of room upward
    u = np.array([0.0, -1.5e-3, 0.6e-3])    # tau0 = (0, 1.5, -0.6) mNm: within torque_max, beyond the room
    room = (0.03 - 0.02999) / 0.01
    out = ref.wheel_torques(p, u, h)
    assert out["scale"] == room / 1.5e-3
    np.testing.assert_allclose(out["torque"], [0.0, room, -0.6e-3 * room / 1.5e-3, 0.0], rtol=1e-15)
    assert out["clipped"] == 0 and out["momentum_limited"] == 1
    # beyond the limit a wheel may only move back: a request that would push it further stops everything
    out = ref.wheel_torques(p, u, np.array([0.0, 0.031, 0.0, 0.0]))
    assert out["scale"] == 0.0 and out["torque"].tolist() == [0.0] * 4 and out["momentum_limited"] == 1
    out = ref.wheel_torques(p, -u, np.array([0.0, 0.031, 0.0, 0.0]))  # back toward the limit: allowed in full
    assert out["scale"] == 1.0 and out["torque"][1] == -1.5e-3


def _pyramid(**kw: Any) -> ref.FswParams:
    base: dict[str, Any] = {"n_wheels": 4, "axes_B": PYRAMID.copy(), "wheel_enabled": np.array([1, 1, 1, 1]),
                            "wheel_limit": ref.WHEEL_LIMIT_SCALE}
    return _params(**{**base, **kw})


def test_null_vector_of_the_pyramid() -> None:
    nv = ref.null_vector(PYRAMID.T)
    np.testing.assert_allclose(nv, np.array([-1.0, -1.0, -1.0, S3]) / math.sqrt(6.0), rtol=1e-15)
    assert np.abs(PYRAMID.T @ nv).max() < 1e-16
    # a component that is exactly zero stays exactly zero (x, y, z and a wheel in the x-y plane)
    a = np.vstack([np.eye(3), [[2 ** -0.5, 2 ** -0.5, 0.0]]]).T
    assert ref.null_vector(a)[2] == 0.0


def test_scale_pyramid_meets_a_request_in_full_through_the_null_space() -> None:
    # u = -c (1, 1, 1): tau0 = c/2 (1, 1, 1, sqrt 3); the skew wheel asks c sqrt 3 / 2 = 2.6 mNm > 2 mNm.
    # With alpha along nv = (-1, -1, -1, sqrt 3)/sqrt 6 the skew wheel comes to exactly t = 2 mNm and the others
    # to c - t / sqrt 3 = 1.85 mNm: tau = (c - t/sqrt 3) (1, 1, 1) + t e4, -A tau = u, s = 1.
    c = 3e-3
    p = _pyramid()
    u = -c * np.ones(3)
    out = ref.wheel_torques(p, u, np.zeros(4))
    assert out["scale"] == 1.0
    np.testing.assert_allclose(out["torque"], [c - TMAX / S3] * 3 + [TMAX], rtol=1e-14)
    np.testing.assert_allclose(out["achieved_B"], u, rtol=1e-14)
    assert out["clipped"] == 1 and out["momentum_limited"] == 0  # counted on tau0
    # the same request under "clip": the skew wheel is clipped and the body torque falls short
    clip = ref.wheel_torques(_pyramid(wheel_limit=ref.WHEEL_LIMIT_CLIP), u, np.zeros(4))
    assert clip["torque"][3] == TMAX and np.abs(clip["achieved_B"] - u).max() > 1e-4


def test_scale_pyramid_momentum_room_met_through_the_null_space() -> None:
    # the skew wheel has r = 1 mNm of momentum room: tau = (c - r/sqrt 3) (1, 1, 1) + r e4 with c = 2.5 mNm
    c, r = 2.5e-3, 1e-3
    p = _pyramid()
    h = np.array([0.0, 0.0, 0.0, 0.03 - r * p.dt_s])
    room = (0.03 - h[3]) / p.dt_s
    out = ref.wheel_torques(p, -c * np.ones(3), h)
    assert out["scale"] == 1.0
    np.testing.assert_allclose(out["torque"], [c - room / S3] * 3 + [room], rtol=1e-12)
    assert out["clipped"] == 1 and out["momentum_limited"] == 1


def _s_star(A: np.ndarray, u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Largest s with -A tau = s u for some lo <= tau <= hi (linear programme, independent of the bisection)."""
    n = A.shape[1]
    cost = np.zeros(n + 1)
    cost[-1] = -1.0
    res = linprog(cost, A_eq=np.hstack([-A, -u[:, None]]), b_eq=np.zeros(3),
                  bounds=[(float(a), float(b)) for a, b in zip(lo, hi)] + [(0.0, 1.0)], method="highs")
    assert res.status == 0
    return float(res.x[-1])


@pytest.mark.parametrize("u", [-6e-3 * np.ones(3), np.array([-6e-3, -2e-3, 1e-3]), np.array([4e-3, -5e-3, 3.5e-3])])
def test_scale_pyramid_larger_request_is_scaled_parallel_to_u(u: np.ndarray) -> None:
    p = _pyramid()
    h = np.array([0.0, 0.01, -0.02, 0.0])
    out = ref.wheel_torques(p, u, h)
    a = out["achieved_B"]
    assert float(np.linalg.norm(np.cross(a, u))) <= 1e-12 * float(np.linalg.norm(a) * np.linalg.norm(u))
    assert float(np.dot(a, u)) > 0.0
    lo, hi = ref.wheel_bounds(p.wheel_torque_max_Nm, p.wheel_h_max_Nms, h, p.dt_s)
    assert np.all(out["torque"] >= lo - 1e-18) and np.all(out["torque"] <= hi + 1e-18)
    s = out["scale"]
    s_star = _s_star(PYRAMID.T, u, lo, hi)
    assert s_star - 2.0 ** -24 - 1e-12 <= s <= s_star + 1e-12  # 24 bisection steps below the optimum
    np.testing.assert_allclose(a, s * u, rtol=1e-12, atol=1e-18)
    if np.allclose(u, -6e-3):  # by hand: all four wheels at the limit, s* = t (1 + 1/sqrt 3) / c
        assert s_star == pytest.approx(TMAX * (1.0 + 1.0 / S3) / 6e-3, rel=1e-9)


def test_scale_bisection_is_24_steps_from_0_1_and_alpha_is_closest_to_zero() -> None:
    tau0 = np.array([3e-3, 3e-3, 3e-3, 3e-3 * S3])  # u = -6e-3 (1, 1, 1)
    nv = ref.null_vector(PYRAMID.T)
    lo, hi = -np.full(4, TMAX), np.full(4, TMAX)
    res = ref.scale_allocation(tau0, lo, hi, nv)
    # replay the specified bisection by hand: s_lo stays feasible, s = s_lo
    s_lo, s_hi = 0.0, 1.0
    s_max = TMAX * (1.0 + 1.0 / S3) / 6e-3
    for _ in range(24):
        mid = 0.5 * (s_lo + s_hi)
        if mid <= s_max:
            s_lo = mid
        else:
            s_hi = mid
    assert res["s"] == s_lo and res["null_space"]
    # at s < s*, the feasible alpha interval is not a point: alpha is the end closest to 0
    a_lo, a_hi, _ = ref._alpha_interval(res["s"], tau0, nv, lo, hi)
    assert a_lo <= res["alpha"] <= a_hi and res["alpha"] == min(max(0.0, a_lo), a_hi)


def test_scale_without_a_null_space_scales_uniformly() -> None:
    # 4 wheels with one disabled: three span 3-D, no null space; s from the violating wheels
    p = _pyramid(wheel_enabled=np.array([1, 1, 0, 1]))
    u = np.array([-5e-3, 0.0, 0.0])
    out = ref.wheel_torques(p, u, np.zeros(4))
    tau0 = -(np.linalg.pinv(PYRAMID[[0, 1, 3]].T) @ u)
    s = min(TMAX / abs(t) for t in tau0 if abs(t) > TMAX)
    assert out["scale"] == s
    np.testing.assert_allclose(out["torque"][[0, 1, 3]], s * tau0, rtol=1e-15)
    assert out["torque"][2] == 0.0


def test_scale_margin_reported_only_in_scale_mode() -> None:
    m = ref.ReferenceFsw(ref.table_from_params(_pyramid()))
    st = {"utime": 0, "sample_utime": 0, "q_BN": quat.identity(), "w_BN_B": np.zeros(3), "status": 0}
    tach = {"n_wheels": 4, "h_Nms": np.zeros(4), "status": np.zeros(4, dtype=int)}
    o = m.step(st, tach, forced={"torque_body": -6e-3 * np.ones(3)})
    assert "wheel_scale" in o["margins"] and o["margins"]["wheel_scale"] >= 0.0
    assert o["fault_flags"] & ref.FAULT_TORQUE_SAT
    o = ref.ReferenceFsw().step(st, {**tach, "n_wheels": 3})
    assert "wheel_scale" not in o["margins"]


# ---- MEKF with the full inertia ---------------------------------------------------------------------------------

def test_mekf_jacobian_of_the_euler_equation_with_products_of_inertia() -> None:
    f = mk.ReferenceMekf(mk.MekfParams(), J_FULL, 0.01, False)
    w, h, u = np.array([0.05, -0.03, 0.14]), np.array([5e-3, -3e-3, 2e-3]), np.array([1e-3, -2e-3, 5e-4])
    F = f.jacobian(w, h)
    num = np.zeros((3, 3))
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1e-6
        num[:, k] = (f.wdot(w + e, h, u) - f.wdot(w - e, h, u)) / 2e-6
    np.testing.assert_allclose(F[3:, 3:], num, rtol=1e-7, atol=1e-12)
    # the Euler equation itself: J wdot = u - w x (J w + h) with the full matrix
    np.testing.assert_allclose(J_FULL @ f.wdot(w, h, u), u - np.cross(w, J_FULL @ w + h), rtol=1e-14, atol=1e-18)


def test_mekf_propagation_with_full_inertia_against_an_independent_computation() -> None:
    dt = 0.01
    f = mk.ReferenceMekf(mk.MekfParams(), J_FULL, dt, False)
    q0 = np.array([0.1, -0.2, 0.3, 0.9273618495495703])
    w0 = np.radians([3.0, -2.0, 8.0])
    h0, h1 = np.array([5e-3, -3e-3, 2e-3]), np.array([5.1e-3, -3.05e-3, 2.02e-3])
    u = np.array([1e-3, -2e-3, 5e-4])
    f.step(np.zeros(3), h0, None, q0, w0, True)  # initialise: q, w from the measurement, P = R
    P0 = f.P.copy()
    r = f.step(u, h1, None, q0, w0, False)       # one propagation, no update

    hm = 0.5 * (h0 + h1)
    Jinv = np.linalg.inv(J_FULL)
    sol = solve_ivp(lambda _t, w: Jinv @ (u - np.cross(w, J_FULL @ w + hm)), (0.0, dt), w0,
                    method="DOP853", rtol=1e-13, atol=1e-16)
    w1 = sol.y[:, -1]
    np.testing.assert_allclose(r.w, w1, rtol=0.0, atol=1e-13)  # RK4 over 10 ms: truncation ~1e-15
    diag_only = mk.ReferenceMekf(mk.MekfParams(), np.diag(np.diag(J_FULL)), dt, False)
    diag_only.step(np.zeros(3), h0, None, q0, w0, True)
    assert np.abs(diag_only.step(u, h1, None, q0, w0, False).w - w1).max() > 1e-7  # the products matter

    # attitude: body rotation by the mean rate over dt (scipy's rotation vector -> quaternion, scalar last)
    dq = Rotation.from_rotvec(0.5 * (w0 + r.w) * dt).as_quat()
    q1 = quat.mul(q0, dq)
    np.testing.assert_allclose(r.q, q1 / np.linalg.norm(q1) * np.sign(q1[3]), rtol=0.0, atol=1e-15)

    # covariance: Phi = I + F T + (F T)^2 / 2 with F built here from the continuous error dynamics
    wm = 0.5 * (w0 + r.w)
    S = quat.skew
    F = np.zeros((6, 6))
    F[:3, :3], F[:3, 3:] = -S(wm), np.eye(3)
    F[3:, 3:] = Jinv @ (S(J_FULL @ wm + hm) - S(wm) @ J_FULL)
    Phi = np.eye(6) + F * dt + 0.5 * (F * dt) @ (F * dt)
    M = mk.MekfParams().torque_noise_sq * Jinv @ Jinv.T
    Qd = np.block([[M * dt ** 3 / 3.0, M * dt ** 2 / 2.0], [M * dt ** 2 / 2.0, M * dt]])
    np.testing.assert_allclose(f.P, Phi @ P0 @ Phi.T + Qd, rtol=1e-12, atol=1e-24)
    assert np.abs(Qd[:3, :3] - np.diag(np.diag(Qd[:3, :3]))).max() > 0.0  # J^-1 J^-T is not diagonal
