"""Reference FSW model (harness/adcs_harness/reference/fsw.py) against hand-derived vectors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adcs_harness.reference import fsw as ref
from adcs_harness.reference import quat

pytestmark = pytest.mark.req("REF-03")

Q = np.array([1.3538e-12, 1.3538e-12, 2.1662e-11, 0.0])  # [001 4.1]
R = np.array([3.3847e-7, 3.3847e-7, 1.0154e-5, 1.1458e-11])  # [001 4.2]


def axis_angle(axis: list[float], deg: float) -> np.ndarray:
    a = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    h = math.radians(deg) / 2.0
    return np.concatenate([a * math.sin(h), [math.cos(h)]])


# ---- quaternion conventions ------------------------------------------------------------------------

def test_composition_matches_dcm_order_and_transition_is_exact_rotation() -> None:
    q1, q2 = axis_angle([1, 2, 3], 40.0), axis_angle([-1, 0, 2], 25.0)
    # [001 2.11]: A(q (x) q') = A(q') A(q)
    assert np.allclose(quat.dcm(quat.mul(q1, q2)), quat.dcm(q2) @ quat.dcm(q1), atol=1e-15)
    # v_B = A(q) v_N: a rotation of 90 deg about z maps N x onto B -y
    assert np.allclose(quat.dcm(axis_angle([0, 0, 1], 90.0)) @ [1, 0, 0], [0, -1, 0], atol=1e-15)
    # [001 2.19-2.21]: w held over T rotates the body by |w| T about w: q_{k+1} = q_k (x) dq(w T)
    w, T = np.array([0.02, -0.05, 0.1]), 0.7
    dq = axis_angle(list(w), math.degrees(np.linalg.norm(w) * T))
    assert np.allclose(quat.transition(w, T) @ q1, quat.mul(q1, dq), atol=1e-15)
    assert np.allclose(quat.transition(np.zeros(3), T), np.eye(4))


# ---- PD [001 3.7-3.10] -----------------------------------------------------------------------------

def test_pd_torque_for_a_known_error() -> None:
    p = ref.FswParams()
    q_est = axis_angle([1, 0, 0], 10.0)
    out = ref.pd_torque(p, q_est, np.array([0.01, 0.0, 0.0]))
    # q_e = q_est^-1 (x) identity = [-sin 5deg, 0, 0, cos 5deg]; 2 q_e1 q_e4 = -sin 10deg
    # tau_x = kp J1 (-sin 10 deg) + kd J1 (0 - 0.01) = -0.1521 * 0.17364817766693033 - 2.5 * 0.1521 * 0.01
    assert out["torque_B"] == pytest.approx([-0.030214387823140107, 0.0, 0.0], abs=1e-17)
    assert out["err_angle"] == pytest.approx(math.radians(10.0), rel=1e-14)
    # reference attitude other than identity: the error is the rotation from estimate to reference
    p.q_ref = axis_angle([0, 1, 0], 3.0)
    out = ref.pd_torque(p, quat.identity(), np.zeros(3))
    assert out["torque_B"] == pytest.approx([0.0, 0.1521 * math.sin(math.radians(3.0)), 0.0], rel=1e-14)


# ---- wheels ----------------------------------------------------------------------------------------

def test_wheel_allocation_clip_and_momentum_limit() -> None:
    p = ref.FswParams()
    h = np.zeros(4)
    # u = -A tau with A = I: tau = -u
    out = ref.wheel_torques(p, np.array([1e-3, -5e-4, 2e-4]), h)
    assert out["torque"] == pytest.approx([-1e-3, 5e-4, -2e-4, 0.0], abs=1e-18)
    assert out["clipped"] == 0 and list(out["enabled"]) == [1, 1, 1, 0]
    # clip to 2 mNm
    out = ref.wheel_torques(p, np.array([-5e-3, 0.0, 0.0]), h)
    assert out["torque"][0] == 2e-3 and out["clipped"] == 1
    # momentum: h = 29.99 mNms leaves room (30 - 29.99) mNms / 10 ms = 1 mNm for a positive torque
    out = ref.wheel_torques(p, np.array([-2e-3, 0.0, 0.0]), np.array([0.02999, 0.0, 0.0, 0.0]))
    assert out["torque"][0] == pytest.approx(1e-3, rel=1e-9) and out["momentum_limited"] == 1
    # beyond the limit: only back toward it
    out = ref.wheel_torques(p, np.array([-1e-3, 0.0, 0.0]), np.array([0.031, 0.0, 0.0, 0.0]))
    assert out["torque"][0] == 0.0
    out = ref.wheel_torques(p, np.array([1e-3, 0.0, 0.0]), np.array([0.031, 0.0, 0.0, 0.0]))
    assert out["torque"][0] == -1e-3 and out["momentum_limited"] == 0


def test_four_wheel_pyramid_gets_minimum_norm_exact_torque() -> None:
    p = ref.FswParams()
    p.n_wheels = 4
    p.axes_B = np.vstack([np.eye(3), np.ones((1, 3)) / math.sqrt(3.0)])
    p.wheel_enabled = np.array([1, 1, 1, 1])
    u = np.array([3e-4, -2e-4, 1e-4])
    tau = ref.wheel_torques(p, u, np.zeros(4))["torque"]
    assert -(p.axes_B.T @ tau) == pytest.approx(u, abs=1e-18)
    # minimum norm: tau is in the row space of A (orthogonal to the null vector [1, 1, 1, -sqrt 3])
    assert float(np.dot(tau, [1.0, 1.0, 1.0, -math.sqrt(3.0)])) == pytest.approx(0.0, abs=1e-18)


# ---- EKF [001 2.31-2.41] ---------------------------------------------------------------------------

def test_ekf_steady_state_is_the_scalar_riccati_fixed_point() -> None:
    for est, radial in ((ref.EST_EKF, "zero"), (ref.EST_EKF_AS_PUBLISHED, "information")):
        p = ref.FswParams(estimator=est)
        ekf = ref.ReferenceEkf(p)
        n = 12000
        for _ in range(n):
            r = ekf.step(np.zeros(3), quat.identity(), True)
        fixed = (-Q[:3] + np.sqrt(Q[:3] ** 2 + 4.0 * Q[:3] * R[:3])) / 2.0  # posterior fixed point
        assert r.P_diag[:3] == pytest.approx(fixed, rel=1e-9)
        if radial == "zero":
            assert r.P_diag[3] == 0.0  # tangent form: no variance along q = e4
        else:
            assert r.P_diag[3] == pytest.approx(R[3] / n, rel=1e-9)  # Q4 = 0: information adds up


def test_ekf_one_update_by_hand_literal_form() -> None:
    p = ref.FswParams(estimator=ref.EST_EKF_AS_PUBLISHED)
    ekf = ref.ReferenceEkf(p)
    ekf.step(np.zeros(3), quat.identity(), True)  # init: q = identity, P = diag(R)
    y = axis_angle([1, 0, 0], 0.01)
    r = ekf.step(np.zeros(3), y, True)
    # F = I: P- = R + Q, K = P- / (P- + R), q+ = q- + K (y - q-) then normalised, P+ = P- R / (P- + R)
    pm = R + Q
    k = pm / (pm + R)
    qu = np.array([k[0] * y[0], 0.0, 0.0, 1.0 + k[3] * (y[3] - 1.0)])
    assert r.updated and not r.rejected
    assert r.q == pytest.approx(qu / np.linalg.norm(qu), abs=1e-16)
    assert r.P_diag == pytest.approx(pm * R / (pm + R), rel=1e-12)
    assert r.nis == pytest.approx(float(np.sum((y - quat.identity()) ** 2 / (pm + R))), rel=1e-12)


def test_ekf_tangent_form_keeps_p_orthogonal_to_q_and_gates_outliers() -> None:
    p = ref.FswParams()
    ekf = ref.ReferenceEkf(p)
    q0 = axis_angle([1, 1, 0], 30.0)
    for _ in range(300):
        ekf.step(np.zeros(3), q0, True)
    assert np.abs(ekf.P @ ekf.q).max() < 1e-14 * np.abs(ekf.P).max() + 1e-25
    # 5 deg outlier about x: tangent NIS ~ (2 sin 2.5deg)^2 / (4 (P + R)) >> 18.47 -> rejected
    bad = quat.mul(q0, axis_angle([1, 0, 0], 5.0))
    q_before = ekf.q.copy()
    for i in range(1, 10):
        r = ekf.step(np.zeros(3), bad, True)
        assert r.rejected and not r.reinitialized and r.nis > 1e3
        assert ekf.reject_count == i
    assert ekf.q == pytest.approx(q_before, abs=1e-15)
    r = ekf.step(np.zeros(3), bad, True)  # the 10th consecutive reject re-initialises on the sample
    assert r.reinitialized and ekf.reinit_count == 1
    assert abs(float(np.dot(ekf.q, bad))) == pytest.approx(1.0, abs=1e-15)


def test_ekf_measurement_sign_is_aligned_to_the_predicted_estimate() -> None:
    # Near 180 deg the scalar part crosses zero between steps: -y must be fused like y.
    p = ref.FswParams()
    w = np.array([0.0, math.radians(2.0), 0.0])
    truth = axis_angle([0, 1, 0], 179.99)
    a, b = ref.ReferenceEkf(p), ref.ReferenceEkf(p)
    for k in range(50):
        truth = quat.transition(w, p.dt_s) @ truth
        ra = a.step(w, truth, True)
        rb = b.step(w, -truth, True)
        assert (ra.updated and rb.updated) or (k == 0 and ra.reinitialized and rb.reinitialized)
    assert abs(float(np.dot(ra.q, truth))) == pytest.approx(1.0, abs=1e-14)
    assert abs(float(np.dot(rb.q, truth))) == pytest.approx(1.0, abs=1e-14)


# ---- step: input rules, modes, config --------------------------------------------------------------

def _st(k: int, q: np.ndarray, w: np.ndarray | None = None, tag: int | None = None, status: int = 0) -> dict:
    return {"utime": 10_000 * k, "sample_utime": 10_000 * k if tag is None else tag, "q_BN": q,
            "w_BN_B": np.zeros(3) if w is None else w, "status": status}


TACH = {"n_wheels": 3, "h_Nms": np.zeros(4), "status": np.array([0, 0, 0, 1])}


def test_step_input_rules_and_mode_logic() -> None:
    m = ref.ReferenceFsw(ref.table_from_params(ref.FswParams()))
    out = m.step(_st(0, quat.identity(), status=1), TACH)  # not valid: rejected, still standby
    assert out["fault_flags"] == ref.FAULT_ST_INVALID and out["mode"] == ref.MODE_STANDBY
    assert out["input_reject_count"][ref.REJECT_STATUS] == 1 and out["torque_wheel_Nm"].tolist() == [0.0] * 4
    out = m.step(_st(1, quat.identity() * 1.01), TACH)  # | |q| - 1 | = 0.01 > 1e-3
    assert out["input_reject_count"][ref.REJECT_NOT_UNIT] == 1 and out["mode"] == ref.MODE_STANDBY
    q = axis_angle([0, 0, 1], 2.0)
    out = m.step(_st(2, q * (1 + 5e-4)), TACH)  # within tolerance: accepted, normalised, EKF initialised
    assert out["fault_flags"] == 0 and out["mode"] == ref.MODE_POINTING and out["est_initialized"] == 1
    assert out["q_BN_est"] == pytest.approx(q, abs=1e-15)
    assert out["torque_wheel_Nm"][2] == pytest.approx(0.0375 * math.sin(math.radians(2.0)), rel=1e-12)
    out = m.step(_st(3, q, tag=20_000), TACH)  # same tag: no new sample, not a fault
    assert out["fault_flags"] == 0
    out = m.step(_st(4, q, tag=10_000), TACH)  # tag before the last accepted one
    assert out["fault_flags"] == ref.FAULT_ST_INVALID and out["input_reject_count"][ref.REJECT_NONMONOTONIC] == 1
    out = m.step(_st(4, q), TACH)  # step time not increasing: step not run
    assert out["input_reject_count"][ref.REJECT_STALE] == 1 and out["step"] == 5
    out = m.step(_st(5, q, w=np.array([0.6, 0.0, 0.0])), TACH)  # |w| > 0.5 rad/s
    assert out["input_reject_count"][ref.REJECT_RANGE] == 1
    bad_tach = {"n_wheels": 3, "h_Nms": np.array([0.0, 0.04, 0.0, 0.0]), "status": np.array([0, 0, 0, 1])}
    out = m.step(_st(6, q), bad_tach)
    assert out["fault_flags"] == ref.FAULT_TACH_INVALID
    # outage: no accepted sample for more than 2 s (steps of 10 ms: a 2.01 s jump would be a refused step time)
    for k in range(7, 6 + 202):
        out = m.step(_st(k, q, tag=60_000), TACH)
        assert bool(out["fault_flags"] & ref.FAULT_ST_OUTAGE) == (k > 6 + 200), k


@pytest.mark.parametrize("estimator,dof", [("ekf", 3), ("ekf_as_published", 4), ("mekf", 6), ("raw", 0)])
def test_step_reports_the_nis_of_the_gated_sample(estimator: str, dof: int) -> None:
    # As the core: the estimator's NIS, its dof and the gate's decision on a step whose sample went through the
    # gate; 0, dof 0 at initialisation, on propagation-only steps and with the raw estimator.
    q = axis_angle([1, 0, 0], 1.0)
    # reference = the attitude held: no torque, so the held zero rate agrees with the MEKF's rate model
    m = ref.ReferenceFsw(ref.table_with(estimator=estimator, q_ref=[float(x) for x in q]))
    outs = [m.step(_st(k, q if k < 150 else quat.mul(q, axis_angle([0, 1, 0], 5.0)), tag=10_000 * (k - k % 50)),
                   TACH) for k in range(151)]
    for k, o in enumerate(outs):
        gated = dof > 0 and k > 0 and k % 50 == 0
        assert (o["nis_dof"], o["nis_rejected"] if gated else 0) == ((dof, int(k == 150)) if gated else (0, 0)), k
        assert (o["nis"] > 0.0 or k < 150) if gated else o["nis"] == 0.0, k
        assert (o["nis_scale"] > 0.0) == gated, k
    if dof:
        est = m.mekf if estimator == "mekf" else m.ekf
        assert est.reject_count == 1 and outs[150]["nis"] > (22.46 if estimator == "mekf" else 18.47)


def test_table_fields_configure_the_model() -> None:
    m = ref.ReferenceFsw(ref.table_with(estimator="ekf_as_published", kp=2.0, kd=0.5, wheel_torque_max_Nm=[1e-3] * 4,
                                        q_ref=[0.0, 0.0, 0.7071067811865476, 0.7071067811865476],
                                        st_outage_us=500_000, J_B=[[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]],
                                        ekf_max_rejects=3))
    assert m.p.estimator == ref.EST_EKF_AS_PUBLISHED and not m.p.tangent
    assert (m.p.kp, m.p.kd, m.p.u_max, m.p.st_outage_us, m.p.max_consecutive_rejects) == (
        2.0, 0.5, 1e-3, 500_000, 3)
    assert m.p.wheel_torque_max_Nm.tolist() == [1e-3] * 4
    assert m.p.J_diag.tolist() == [1.0, 2.0, 3.0]
    att_var = (np.radians([1.0, 2.0, 3.0]) ** 2).tolist()
    mk = ref.ReferenceFsw(ref.table_with(estimator="mekf", gyro=True, mekf_torque_noise_sq=1e-5 * 1e-5,
                                         mekf_R_att=att_var))
    assert mk.p.estimator == ref.EST_MEKF and mk.p.gyro and mk.p.mekf.torque_noise_sq == 1e-5 * 1e-5
    assert np.allclose(mk.p.mekf.R_att, (np.radians([1.0, 2.0, 3.0])) ** 2)
    for bad in ({"estimator": "mekfx"}, {"gyro": 2}, {"kp": "abc"}, {"q_ref": [1.0, 0.0, 0.0]}):
        with pytest.raises(ref.ConfigError):
            ref.ReferenceFsw(ref.table_with(**bad))
    for unknown in ({"nokey": 1}, {"unknown": 1, "kp": 1.0}):
        with pytest.raises(ref.ConfigError, match="not a table field"):
            ref.table_with(**unknown)
