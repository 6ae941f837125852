"""Reference FSW model (harness/adcs_harness/reference/fsw.py) against hand-derived vectors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adcs_harness.reference import fsw as ref
from adcs_harness import quat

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


# ---- time tags and step times (docs/icd.md "Time checks of a star-tracker sample") -----------------
# The cases of tests/fsw/test_adcs_fsw_time.c on the model: UYS-1 table (st_outage 2 s, 10 ms step), FDIR off
# (no wheel is simulated: the tach momentum stays 0 whatever the command), a sample every 50 steps.

STEP_US = 10_000
OUTAGE_US = 2_000_000
TACH_OK = {"n_wheels": 3, "h_Nms": np.zeros(4), "status": np.zeros(4, dtype=int)}
ST_FAULTS = ref.FAULT_ST_INVALID | ref.FAULT_ST_OUTAGE


def _model(estimator: str = "ekf") -> ref.ReferenceFsw:
    return ref.ReferenceFsw(ref.table_with(estimator=estimator, fdir_enabled=False))


def _at(t: int, tag: int, q: np.ndarray, w: np.ndarray | None = None) -> dict:
    return {"utime": t, "sample_utime": tag, "q_BN": q, "w_BN_B": np.zeros(3) if w is None else w, "status": 0}


def _good(k: int, q: np.ndarray, w: np.ndarray | None = None) -> dict:
    """Step k at 10 ms, its sample taken at the last multiple of 50 steps."""
    return _at(STEP_US * k, STEP_US * (k - k % 50), q, w)


def _rot_x(deg: float) -> np.ndarray:
    return axis_angle([1, 0, 0], deg)


def _rejects(out: dict) -> int:
    return int(np.sum(out["input_reject_count"]))


def _finite(out: dict) -> bool:
    return all(bool(np.all(np.isfinite(np.asarray(out[k], dtype=np.float64))))
               for k in ("q_BN_est", "w_BN_B_est", "torque_wheel_Nm", "torque_body_Nm", "err_angle_deg"))


@pytest.mark.req("FSW-IN-12")
def test_time_differences_saturate_to_int64() -> None:
    # exact a - b where it fits in int64, else the int64 bound on its side
    I64_MIN, I64_MAX = -(2**63), 2**63 - 1
    assert (ref.INT64_MIN, ref.INT64_MAX) == (I64_MIN, I64_MAX)
    assert ref.time_diff_us(5, 3) == 2 and ref.time_diff_us(3, 5) == -2
    assert ref.time_diff_us(0, I64_MIN) == I64_MAX  # 2^63 does not fit
    assert ref.time_diff_us(-1, I64_MIN) == I64_MAX  # 2^63 - 1 fits exactly
    assert ref.time_diff_us(I64_MIN, 1) == I64_MIN and ref.time_diff_us(-2, I64_MAX) == I64_MIN
    assert ref.time_diff_us(-1, I64_MAX) == I64_MIN  # -2^63 fits exactly
    assert ref.time_diff_us(I64_MAX, I64_MIN) == I64_MAX and ref.time_diff_us(I64_MIN, I64_MAX) == I64_MIN


@pytest.mark.req("FSW-IN-13", "FSW-IN-12")
@pytest.mark.parametrize("first", [True, False])
def test_int64_min_tag_is_counted_once_and_not_kept(first: bool) -> None:
    # A sample tagged INT64_MIN: as the first sample its age t - INT64_MIN saturates at INT64_MAX > st_outage
    # (STALE); after an accepted sample it is before it (NONMONOTONIC). Counted once, nothing of it kept, and
    # every genuine sample after it is accepted up to 35 s (past st_fallback, 30 s).
    m = _model()
    k0 = 0
    if not first:
        out = m.step(_good(0, _rot_x(1.0)), TACH_OK)
        assert out["fault_flags"] & ST_FAULTS == 0 and out["est_initialized"] == 1
        k0 = 1
    bad = _good(k0, _rot_x(20.0))
    bad["sample_utime"] = ref.INT64_MIN
    out = m.step(bad, TACH_OK)
    why = ref.REJECT_STALE if first else ref.REJECT_NONMONOTONIC
    assert out["fault_flags"] & ref.FAULT_ST_INVALID and out["input_reject_count"][why] == 1 and _rejects(out) == 1
    assert out["est_initialized"] == (0 if first else 1) and _finite(out)
    for k in range(k0 + 1, 3501):
        out = m.step(_good(k, _rot_x(1.0)), TACH_OK)
        assert out["fault_flags"] & ST_FAULTS == 0, k
    assert _rejects(out) == 1 and out["mode"] == ref.MODE_POINTING
    assert out["err_angle_deg"] == pytest.approx(1.0, abs=1e-9)


@pytest.mark.req("FSW-IN-10", "FSW-IN-12")
def test_extreme_step_times_and_tags_never_stop_the_model() -> None:
    # Every pair of extreme step time and tag, sent twice, then a normal run from t = 0: finite outputs; the
    # model runs again within RESYNC_STEPS normal steps (at worst RESYNC_STEPS: a step time far from the
    # normal clock needs a new time base) and every normal step runs from then on.
    ext = [ref.INT64_MIN, ref.INT64_MIN + 1, -OUTAGE_US - 1, -1, 0, 1, OUTAGE_US + 1, ref.INT64_MAX - 1,
           ref.INT64_MAX]
    worst = 0
    for a in ext:
        for b in ext:
            m = _model()
            for _ in range(2):
                assert _finite(m.step(_at(a, b, _rot_x(0.5)), TACH_OK))
            first_run = None
            for k in range(1, 101):
                before = m.step_count
                out = m.step(_good(k, _rot_x(0.5)), TACH_OK)
                assert _finite(out)
                ran = m.step_count != before
                if first_run is None and ran:
                    first_run = k
                assert ran or first_run is None, (a, b, k)
            assert first_run is not None and 1 <= first_run <= ref.RESYNC_STEPS, (a, b, first_run)
            worst = max(worst, first_run)
            assert out["fault_flags"] & ST_FAULTS == 0 and out["est_initialized"] == 1, (a, b)
            assert out["mode"] == ref.MODE_POINTING and out["err_angle_deg"] == pytest.approx(0.5, abs=1e-9)
    assert worst == ref.RESYNC_STEPS


@pytest.mark.req("FSW-IN-05", "FSW-IN-13")
@pytest.mark.parametrize("estimator", ["raw", "ekf"])
@pytest.mark.parametrize("future", ["int64_max", "t_plus_1s"])
def test_future_tag_is_counted_once_and_does_not_latch(estimator: str, future: str) -> None:
    # A slow rotation about x (0.01 rad/s, truth [sin(w t / 2), 0, 0, cos(w t / 2)]) sampled every 50 steps; at
    # step 120 one sample of another attitude (45 deg about z) tagged in the future. It is counted once
    # (FUTURE) and every genuine sample after it is accepted: no outage, POINTING, the estimate on the truth
    # (raw: the sample held, at most 49 steps x 10 ms x 0.01 rad/s = 0.28 deg behind; EKF: propagated).
    w = 0.01
    m = _model(estimator)
    err_max = 0.0
    for k in range(0, 601):  # 6 s: a latched model would be in outage from 3.2 s
        ks = k - k % 50
        st = _good(k, _rot_x(math.degrees(w * ks * 0.01)), np.array([w, 0.0, 0.0]))
        if k == 120:
            st["q_BN"] = axis_angle([0, 0, 1], 45.0)
            st["sample_utime"] = ref.INT64_MAX if future == "int64_max" else st["utime"] + 1_000_000
        out = m.step(st, TACH_OK)
        assert out["fault_flags"] & ref.FAULT_ST_OUTAGE == 0, k
        assert bool(out["fault_flags"] & ref.FAULT_ST_INVALID) == (k == 120), k
        if k >= 100:
            assert out["mode"] == ref.MODE_POINTING, k
            truth = _rot_x(math.degrees(w * k * 0.01))
            err = math.degrees(quat.angle(quat.error(out["q_BN_est"], truth)))
            err_max = max(err_max, err)
    assert out["input_reject_count"][ref.REJECT_FUTURE] == 1 and _rejects(out) == 1
    tol = math.degrees(w * 0.49) + 1e-9 if estimator == "raw" else 1e-9
    assert err_max <= tol


@pytest.mark.req("FSW-IN-05")
def test_future_tag_resent_is_judged_again_once_the_step_time_reaches_it() -> None:
    # tag 30 ms (step 3) sent from step 1 on: FUTURE at steps 1 and 2 (each time: not remembered), accepted at
    # step 3 with age 0 (raw: q_est is the sample, 2 deg about x -> q1 = sin 1 deg)
    m = _model("raw")
    assert m.step(_good(0, quat.identity()), TACH_OK)["fault_flags"] & ST_FAULTS == 0
    for k in (1, 2, 3):
        out = m.step(_at(STEP_US * k, 3 * STEP_US, _rot_x(2.0)), TACH_OK)
        assert bool(out["fault_flags"] & ref.FAULT_ST_INVALID) == (k < 3)
        assert out["input_reject_count"][ref.REJECT_FUTURE] == min(k, 2)
    assert out["q_BN_est"][0] == pytest.approx(math.sin(math.radians(1.0)), abs=1e-16)
    assert _rejects(out) == 2


@pytest.mark.req("FSW-IN-03", "FSW-IN-13")
def test_nonmonotonic_and_stale_tags_each_in_its_slot_counted_once() -> None:
    m = _model("raw")
    qa, qbad = _rot_x(1.0), _rot_x(7.0)
    out = m.step(_at(500_000, 500_000, qa), TACH_OK)
    qa0 = float(out["q_BN_est"][0])
    assert qa0 == pytest.approx(math.sin(math.radians(0.5)), abs=1e-16)
    for r in range(2):  # older than the accepted sample, sent twice: one NONMONOTONIC
        out = m.step(_at(510_000 + r * STEP_US, 400_000, qbad), TACH_OK)
        assert bool(out["fault_flags"] & ref.FAULT_ST_INVALID) == (r == 0)
    assert out["input_reject_count"][ref.REJECT_NONMONOTONIC] == 1
    # the accepted tag after another tag was judged: a copy of the accepted sample, not a new one
    out = m.step(_at(530_000, 500_000, qbad), TACH_OK)
    assert out["fault_flags"] & ref.FAULT_ST_INVALID == 0
    for t in range(540_000, 3_000_000, STEP_US):  # no new sample up to 3 s: outage once t - 0.5 s > 2 s
        out = m.step(_at(t, 500_000, qbad), TACH_OK)
        assert bool(out["fault_flags"] & ref.FAULT_ST_OUTAGE) == (t > 500_000 + OUTAGE_US), t
    for r in range(2):  # newer than the accepted sample but 1 us older than st_outage at t: one STALE
        out = m.step(_at(3_000_000 + r * STEP_US, 3_000_000 - OUTAGE_US - 1, qbad), TACH_OK)
        assert bool(out["fault_flags"] & ref.FAULT_ST_INVALID) == (r == 0)
    assert out["input_reject_count"][ref.REJECT_STALE] == 1 and _rejects(out) == 2
    assert float(out["q_BN_est"][0]) == qa0  # nothing of the rejected samples was kept
    # exactly st_outage old: accepted (carried with w = 0: the sample itself, 3 deg about x)
    out = m.step(_at(3_020_000, 3_020_000 - OUTAGE_US, _rot_x(3.0)), TACH_OK)
    assert out["q_BN_est"][0] == pytest.approx(math.sin(math.radians(1.5)), abs=1e-16)
    assert out["fault_flags"] & ST_FAULTS == 0 and _rejects(out) == 2


@pytest.mark.req("FSW-IN-10")
def test_step_time_int64_max_is_refused_then_the_next_normal_step_runs() -> None:
    m = _model()
    for k in range(101):
        assert m.step(_good(k, _rot_x(2.0)), TACH_OK)["fault_flags"] & ST_FAULTS == 0
    steps = m.step_count
    st = _good(101, _rot_x(2.0))
    st["utime"] = ref.INT64_MAX
    out = m.step(st, TACH_OK)  # more than st_outage ahead: FUTURE, safe output, state unchanged
    assert out["fault_flags"] & ref.FAULT_ST_INVALID and out["input_reject_count"][ref.REJECT_FUTURE] == 1
    assert out["mode"] == ref.MODE_POINTING and out["torque_wheel_Nm"].tolist() == [0.0] * 4
    assert out["q_BN_est"].tolist() == [0.0, 0.0, 0.0, 1.0] and m.step_count == steps
    for k in range(102, 401):  # 20 ms after the last step run: runs
        out = m.step(_good(k, _rot_x(2.0)), TACH_OK)
        assert out["fault_flags"] & ST_FAULTS == 0, k
    assert _rejects(out) == 1 and out["err_angle_deg"] == pytest.approx(2.0, abs=1e-9)


@pytest.mark.req("FSW-IN-10")
def test_step_time_int64_max_first_then_the_normal_clock_after_resync_steps() -> None:
    # INT64_MAX as the very first step time runs (nothing to compare with); its sample, tag 0, is INT64_MAX old:
    # STALE. The normal clock is then refused twice (STALE: not after INT64_MAX), its third step time, 30 ms,
    # becomes the new time base: the mode start (0, INT64_MAX before the last step run, saturated) is carried to
    # 30 ms - INT64_MAX, and the sample tag 0 is judged again (last judged forgotten): 30 ms old, accepted.
    m = _model()
    st = _good(0, _rot_x(2.0))
    st["utime"] = ref.INT64_MAX
    out = m.step(st, TACH_OK)
    assert out["input_reject_count"][ref.REJECT_STALE] == 1 and out["est_initialized"] == 0
    for k in (1, 2):
        out = m.step(_good(k, _rot_x(2.0)), TACH_OK)
        assert out["fault_flags"] & ref.FAULT_ST_INVALID and out["input_reject_count"][ref.REJECT_STALE] == 1 + k
        assert m.step_count == 1 and out["mode_since_utime"] == 0
    out = m.step(_good(3, _rot_x(2.0)), TACH_OK)
    assert m.step_count == 2 and m.last_utime == 30_000 and out["fault_flags"] & ST_FAULTS == 0
    assert out["est_initialized"] == 1 and out["mode"] == ref.MODE_POINTING
    assert out["mode_since_utime"] == 30_000  # the transition of this step; before it, the carried mark:
    m2 = _model()
    for t in (ref.INT64_MAX, 10_000, 20_000):
        m2.step(_at(t, 0, _rot_x(2.0)), TACH_OK)
    assert m2._step_time(30_000, [0])  # the guard alone: the new time base, before the mode manager runs
    assert m2.mode_since_us == 30_000 - ref.INT64_MAX and m2.last_accepted_sample is None
    for k in range(4, 3501):
        out = m.step(_good(k, _rot_x(2.0)), TACH_OK)
        assert out["fault_flags"] & ST_FAULTS == 0, k
    assert out["input_reject_count"][ref.REJECT_STALE] == ref.RESYNC_STEPS and _rejects(out) == ref.RESYNC_STEPS
    assert out["mode"] == ref.MODE_POINTING and out["err_angle_deg"] == pytest.approx(2.0, abs=1e-9)


@pytest.mark.req("FSW-IN-10")
@pytest.mark.parametrize("jump", [3_600_000_000, -1_000_000_000])
def test_clock_set_forwards_or_backwards_is_a_new_time_base(jump: int) -> None:
    # Step times and sample tags shifted by the jump from step 520 on: steps 520 and 521 are refused (FUTURE /
    # STALE), step 522 (5.22 s + jump) is the new time base. The marks keep their distance to the last step
    # run (5.19 s): the mode start 0 -> jump + 30 ms, the last accepted tag 5.0 s -> 5.03 s + jump, so no
    # outage and no lost dwell; the sample of step 522 (tag 5.0 s + jump) is judged without the order rule.
    m = _model()
    off = 0
    for k in range(1001):
        if k == 520:
            off = jump
        st = _good(k, _rot_x(1.0))
        st["utime"] += off
        st["sample_utime"] += off
        before = m.step_count
        out = m.step(st, TACH_OK)
        refused = 520 <= k < 520 + ref.RESYNC_STEPS - 1
        assert (m.step_count == before) == refused and bool(out["fault_flags"] & ref.FAULT_ST_INVALID) == refused
        assert out["fault_flags"] & ref.FAULT_ST_OUTAGE == 0 and out["mode"] == ref.MODE_POINTING, k
        if k == 522:
            assert m.last_accepted_sample == 5_000_000 + jump  # accepted again in the new base
    why = ref.REJECT_FUTURE if jump > 0 else ref.REJECT_STALE
    assert out["input_reject_count"][why] == ref.RESYNC_STEPS - 1 and _rejects(out) == ref.RESYNC_STEPS - 1
    assert out["mode_since_utime"] == jump + 30_000
    assert out["err_angle_deg"] == pytest.approx(1.0, abs=1e-9)


@pytest.mark.req("FSW-IN-10", "FSW-IN-13")
def test_time_marks_carried_when_the_sample_of_the_new_base_is_rejected() -> None:
    # As above with the clock set forwards by an hour, but the sample of step 522 is not valid (STATUS): the
    # freshness reference is then the carried mark, 5.0 s -> 5.0 s + (5.22 s + jump - 5.19 s): no outage
    # although the last accepted tag (5.0 s) is an hour before the step time; the mode start and the dwell
    # start (both 0, the transition at t = 0) -> jump + 30 ms.
    jump = 3_600_000_000
    m = _model()
    for k in range(520):
        m.step(_good(k, _rot_x(1.0)), TACH_OK)
    assert (m.last_accepted_sample, m.mode_since_us, m.rd_low_since_us) == (5_000_000, 0, 0)
    for k in (520, 521):
        st = _good(k, _rot_x(1.0))
        st["utime"] += jump
        st["sample_utime"] += jump
        out = m.step(st, TACH_OK)
        assert out["input_reject_count"][ref.REJECT_FUTURE] == k - 519
    st = _good(522, _rot_x(1.0))
    st["utime"] += jump
    st["sample_utime"] += jump
    st["status"] = 1
    out = m.step(st, TACH_OK)
    assert m.last_utime == 5_220_000 + jump and out["input_reject_count"][ref.REJECT_STATUS] == 1
    assert m.last_accepted_sample == 5_030_000 + jump and out["fault_flags"] & ref.FAULT_ST_OUTAGE == 0
    assert (m.mode_since_us, m.rd_low_since_us) == (jump + 30_000, jump + 30_000)
    assert out["mode"] == ref.MODE_POINTING and out["mode_since_utime"] == jump + 30_000


@pytest.mark.req("FSW-IN-10")
def test_repeated_step_time_never_resynchronises() -> None:
    m = _model()
    for r in range(20):
        out = m.step(_good(10, quat.identity()), TACH_OK)
        assert bool(out["fault_flags"] & ref.FAULT_ST_INVALID) == (r > 0)
    assert out["input_reject_count"][ref.REJECT_STALE] == 19 and out["step"] == 1 and m.step_count == 1


@pytest.mark.req("FSW-IN-11")
def test_sample_age_propagation_by_hand() -> None:
    # q0 = 30 deg about x, w = 0.2 rad/s about y, age 0.25 s: exp(w age / 2) = [0, sin b, 0, cos b] with
    # b = 0.2 * 0.25 / 2 = 0.025 rad, and with a = 15 deg, [sin a, 0, 0, cos a] (x) [0, sin b, 0, cos b] =
    # [sin a cos b, cos a sin b, sin a sin b, cos a cos b] ([001 2.12]: M(q') q)
    m = _model("raw")
    a, b = math.radians(15.0), 0.5 * 0.2 * 0.25
    out = m.step(_at(1_000_000, 750_000, _rot_x(30.0), np.array([0.0, 0.2, 0.0])), TACH_OK)
    assert out["fault_flags"] & ST_FAULTS == 0
    expect = [math.sin(a) * math.cos(b), math.cos(a) * math.sin(b), math.sin(a) * math.sin(b),
              math.cos(a) * math.cos(b)]
    assert out["q_BN_est"] == pytest.approx(expect, abs=4e-16)
    assert out["w_BN_B_est"].tolist() == [0.0, 0.2, 0.0]  # the rate is held as measured
    # general axis, age 1.5 s: A(q) = A(e) A(q0) [001 2.11], A(e) the attitude matrix of the rotation by
    # |w| age about n = w / |w| (Rodrigues: cos th I + (1 - cos th) n n^T - sin th S(n))
    w = np.array([0.1, -0.2, 0.3])
    q0 = np.array([0.1, -0.3, 0.2, 0.92736184954957])
    q0 = q0 / np.linalg.norm(q0)
    out = m.step(_at(3_000_000, 1_500_000, q0, w), TACH_OK)
    th, n = float(np.linalg.norm(w)) * 1.5, w / np.linalg.norm(w)
    a_e = math.cos(th) * np.eye(3) + (1.0 - math.cos(th)) * np.outer(n, n) - math.sin(th) * quat.skew(n)
    assert np.allclose(quat.dcm(out["q_BN_est"]), a_e @ quat.dcm(q0), rtol=0.0, atol=1e-15)
    assert float(np.linalg.norm(out["q_BN_est"])) == pytest.approx(1.0, abs=1e-15)
    # age 0: the sample as sent (normalised), nothing propagated
    out = m.step(_at(3_010_000, 3_010_000, q0, w), TACH_OK)
    assert np.array_equal(out["q_BN_est"], q0 / np.linalg.norm(q0)) and _rejects(out) == 0


@pytest.mark.req("FSW-IN-11")
def test_latency_250ms_is_tracked_by_the_ekf() -> None:
    # exposure 250 ms before the step of delivery (steps 25, 75, ... delivered at 50, 100, ...), a constant
    # 0.02 rad/s about y: carried to the step time, the EKF estimate matches the truth of the step (a held
    # sample would lag by 0.02 rad/s x 0.25 s = 0.29 deg)
    m = _model("ekf")
    wy = 0.02
    err_max = 0.0
    for k in range(1001):
        kx = k - k % 50 - 25
        out = m.step(_at(STEP_US * k, STEP_US * kx, axis_angle([0, 1, 0], math.degrees(wy * kx * 0.01)),
                         np.array([0.0, wy, 0.0])), TACH_OK)
        assert out["fault_flags"] & ST_FAULTS == 0, k
        truth = axis_angle([0, 1, 0], math.degrees(wy * k * 0.01))
        err_max = max(err_max, math.degrees(quat.angle(quat.error(out["q_BN_est"], truth))))
    assert err_max < 1e-9 and out["innov_reject_count"] == 0
