"""Step-by-step comparison of a recorded run against the reference model (`adcs compare DIR`).

The recorded FSW inputs of every step (ADCS_STAR_TRACKER, ADCS_WHEEL_TACH) are replayed through
ReferenceFsw (configured from the run's resolved table fsw_table.toml) and every output is compared with the recorded
ADCS_FSW_TLM / ADCS_WHEEL_CMD of the same step. The replay is open loop on the recorded inputs, so the
differences measured are those of one FSW implementation against another on identical data, never the
closed-loop divergence of two trajectories.

Error measure (continuous outputs, per element, per step): d = |recorded - reference| (quaternions:
sign-invariant, d = min(|a - b|, |a + b|) with the sign chosen per step by the dot product);
a step exceeds when d > abs + rel * |reference|. `max_abs` = max d, `max_rel` = max d / max(|reference|,
scale), with `scale` the physical size of the signal given in the table below (so the relative figure of
a quantity that passes through zero is not divided by ~0).

Tolerances (docs/reference-model.md gives the derivations):

f64 (eps = 2.2e-16). The core and this model evaluate the same equations in a different order, so each
step differs by a few eps. The EKF error dynamics are a contraction with factor (1 - k) per step
(k ~ 1.5e-3 to 2e-3 at the steady-state Riccati gain of [001 4.1, 4.2]), so per-step rounding c eps sums
to at most c eps / k ~ 1e-12 in q (c ~ 4). The covariance recursion contracts with (1 - k)^2 and each
Joseph update has conditioning ~ R/P ~ 500, so P is good to ~ 500 eps / (2k) ~ 3e-11 relative; we allow
1e-9 relative. Torques are linear in q_err (gain 2 kp J_max = 0.30 N m) and in the held rate (exact):
abs 1e-12 * torque scale. Angles in degrees: the q tolerance times 2 * 57.3.

f32 (u = 6.0e-8 unit roundoff). Inputs are rounded to float (relative u). In the EKF an update K nu
smaller than half an ulp of q (u ~ 6e-8) is lost (docs/ekf.md), so the float estimate can sit up to
u / k ~ 4e-5 away from the exact one on the same data; with accumulation of the per-step rounding
(4 u / k ~ 1.6e-4) we allow 2e-4 in q. P: conditioning 500 and accumulation 1/(2k) give 500 u / (2k)
~ 1e-2 relative; docs/ekf.md measures the f32 fixed point within 1e-2: we allow 3e-2 relative plus an
absolute floor of u * max(R) for the near-zero radial entry. Torques: 2 kp J_max * tol_q = 1e-4 N m;
angles: 2 * 57.3 * tol_q deg.

fix (Q23.40: LSB = 2^-40 = 9.1e-13 absolute; covariance class LSB 2^-64 = 5.4e-20; docs/fixed-point.md).
An error model, not a second implementation: every operation rounds to nearest (0.5 LSB absolute), the
inputs are quantised to 0.5 LSB, trig/sqrt are within 1 LSB. Through the EKF contraction (1/k ~ 700
steps) c LSB per step (c ~ 4) sums to ~3e-9 in q: we allow 8e-9 (~8800 LSB). P: the covariance class
keeps 24..42 significant bits at 1e-12..1e-5, the recursion adds ~4 LSB(cov) per step over 1/(2k)
steps: abs 1e4 LSB(cov) plus 1e-3 relative. The held rate is the quantised input: 1 LSB. Torques
2 kp J_max * tol_q + 64 LSB; angles 2 * 57.3 * tol_q deg. Each continuous output of the fix build also
reports `max_lsb` (the largest difference in LSBs of its format) and, for every variant, `snr_db`
= 10 log10(sum ref^2 / sum d^2) (CMSIS-DSP style).

NIS (nis, the normalised innovation squared of the sample the gate saw; 0 on every other step, where the
recorded value must be exactly 0). NIS = nu^T S^-1 nu, so to first order
  |d NIS| <= 2 sqrt(NIS) |S^-1/2 d nu| + |nu^T S^-1 dS S^-1 nu| <= 2 sqrt(NIS) s d_nu + NIS d_S
with s = 1/sqrt(lambda_min(S)) of the gate's S (the tangent S_t of the default EKF), which the reference
reports per step (`nis_scale`, 1.7e3..2.7e5 on uys1_pd_ekf: the radial R4 = 1.1e-11 enters S_t while the
estimate is far from the identity), d_nu the innovation's difference and d_S the relative difference of S.
The innovation is the sample (identical input) minus the prediction, so d_nu is the estimate's tolerance:
EKF 2 tol_q (4 elements), MEKF sqrt(3 (2 tol_q)^2 + 3 tol_w) (dtheta = 2 dq, then the rate); S = P + R >= R,
so d_S <= the relative P tolerance. Floors: f64/f32 8 unit roundoffs of the NIS (its own evaluation, folded
into the relative term); fix: the NIS is a multiple of 2^-16 (the sum of squares is formed in Q23.40 before
adcs_icov_form shifts it by 24 bits): 8 of those, and the fix core saturates it at 2^23, so the reference is
compared clipped there. nis_dof (3 EKF tangent, 4 as published, 6 MEKF, 0 without a gated sample) and
nis_rejected (the gate's decision) must match exactly (a flipped gate is not excused, see below).

Discrete outputs (mode, fault_flags, est_initialized, wheel enabled, counters) must match exactly,
except a fault bit whose deciding continuous quantity was, at that step, within the variant's
threshold tolerance of its threshold (the reference reports these margins): torque clip and momentum
limit (relative margin < torque tolerance / torque_max), input plausibility checks (relative margin
< 1e-9 f64 / 1e-4 f32). Such steps are listed in `excused`; the clip/momentum counters may then differ
by the number of wheels times the excused events so far. With wheel_limit = "scale" and four wheels, the scale
s is found by bisection to 2^-24: a feasibility decision within the torque threshold of flipping (margin
`wheel_scale`) moves s by one bisection step, so the wheel torques of such a step are excused (listed). An innovation-gate decision is not
excused: a flipped gate changes the estimate, which the continuous comparison then reports; the
smallest gate margin of the run is reported in `min_margins` so such a case can be recognised.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
from numpy.typing import NDArray

from .. import fswtable, telemetry
from . import fsw as ref

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Tol:
    """|d| <= abs + rel * |reference|; scale is the physical size of the signal (for max_rel)."""

    abs: float
    rel: float
    scale: float

    def as_dict(self) -> dict[str, float]:
        return {"abs": self.abs, "rel": self.rel, "scale": self.scale}


_TORQUE_SCALE = 2.0e-3  # [N m] RW-0.03 torque limit
FIX_LSB = 2.0 ** -40     # Q23.40 resolution (fix variant)
FIX_COV_LSB = 2.0 ** -64  # covariance-class resolution (fix variant: Q23.40 of P * 2^24)
FIX_NIS_LSB = 2.0 ** -16  # resolution of the fix variant's NIS (Q23.40 sum of squares of a 2^-24 form, shifted)
FIX_MAX = 2.0 ** 23 - FIX_LSB  # largest Q23.40 value: the fix variant's NIS saturates there
_P_SCALE = 1.0154e-5    # [-^2] largest R entry = largest P at initialisation


def mekf_tolerances(variant: str) -> dict[str, Tol]:
    """Overrides for the MEKF (docs/mekf.md, "Reference model"): its rate is a filter state, not a copy of
    the input. Between two star-tracker samples (50 steps) the RK4 rate propagation accumulates rounding
    without contraction: ~50 steps x a few operations x u x |w| (|w| <= 0.25 rad/s in the slews): f32
    u = 6e-8 gives ~4e-6 (measured 3.7e-6 on the 30 s slew), f64 ~1e-14 (measured 2e-15); 10x / 500x
    margins. The attitude and covariance tolerances of the EKF hold as they are (measured 1.3e-15 / 1.2e-6
    in q, relative 1e-9 / 3e-2 in P). fix: every operation rounds to 0.5 LSB of Q23.40 (absolute, not
    relative to |w|), so 50 steps x ~4 RK4 stages x a few operations give ~1e2 LSB between samples, and the
    update (K = P S^-1 with P, S covariance class) adds the q-error of the EKF model (8800 LSB through the
    contraction, see tolerances); 1e4 LSB = 9.1e-9 rad/s (measured 66 LSB = 6.0e-11 on uys1_pd_mekf_2hz)."""
    if variant == "f64":
        return {"w_BN_B_est": Tol(1e-12, 0.0, 0.5)}
    if variant == "fix":
        return {"w_BN_B_est": Tol(1e4 * FIX_LSB, 0.0, 0.5)}
    return {"w_BN_B_est": Tol(4e-5, 0.0, 0.5)}


def tolerances(variant: str) -> dict[str, Tol]:
    """Per-output tolerances of a variant (see the module docstring for the derivation)."""
    if variant == "f64":
        tq = 2e-12
        tp = 1e-9
        ttorque = 2.0 * 0.1521 * tq + 1e-15
        thr = 1e-9
    elif variant == "f32":
        tq = 2e-4
        tp = 3e-2
        ttorque = 2.0 * 0.1521 * tq
        thr = 1e-4
    elif variant == "fix":
        tq = 8e-9
        tp = 1e-3
        ttorque = 2.0 * 0.1521 * tq + 64 * FIX_LSB
        thr = 1e-8
    else:
        raise ValueError(f"no tolerances for variant {variant!r} (known: f64, f32, fix)")
    tdeg = 2.0 * ref.RAD2DEG * tq
    return {
        "q_BN_est": Tol(tq, 0.0, 1.0),
        # Exact copy of the measured rate in normal operation; during a star-tracker outage fallback the rate
        # is dead-reckoned, integrating up to ~1e4 steps whose rounding is ulp(|w| ~ 0.01 rad/s): 1e4 x 1.7e-18
        # (f64) and 1e4 x 9.3e-10 (f32) bound the abs floors; fix: 1e4 x 1 LSB (9.1e-13) = 1e-8.
        "w_BN_B_est": (Tol(1e-8, 0.0, 0.5) if variant == "fix"
                       else Tol((2e-14 if variant == "f64" else 1e-5), (1e-15 if variant == "f64" else 1.2e-7), 0.5)),
        "P_diag": Tol({"f64": tp * 1e-7 * _P_SCALE, "f32": 6e-8 * _P_SCALE, "fix": 1e4 * FIX_COV_LSB}[variant],
                      tp, _P_SCALE),
        "q_err": Tol(tq, 0.0, 1.0),
        "err_B_deg": Tol(tdeg, 0.0, 180.0),
        # fix: the norm of a small error vector is sqrt of a sum of squares rounded to 0.5 LSB each:
        # |sqrt(s + e) - sqrt(s)| <= sqrt(|e|) <= sqrt(2 LSB), times 2 * 57.3 deg (docs/fixed-point.md)
        "err_angle_deg": Tol(tdeg + (2.0 * ref.RAD2DEG * math.sqrt(2.0 * FIX_LSB) if variant == "fix" else 0.0),
                             0.0, 180.0),
        "torque_body_Nm": Tol(ttorque, 0.0, _TORQUE_SCALE),
        "torque_wheel_Nm": Tol(ttorque, (0.0 if variant == "f64" else 6e-8), _TORQUE_SCALE),
        "wheel_cmd_torque_Nm": Tol(ttorque, (0.0 if variant == "f64" else 6e-8), _TORQUE_SCALE),
        "_threshold": Tol(thr, thr, 1.0),
    }


# Discrete outputs: recorded column (channel, field) -> reference key
_DISCRETE = {
    "mode": ("ADCS_FSW_TLM", "mode"),
    "fault_flags": ("ADCS_FSW_TLM", "fault_flags"),
    "est_initialized": ("ADCS_FSW_TLM", "est_initialized"),
    "wheel_enabled": ("ADCS_WHEEL_CMD", "enabled"),
    "torque_clip_count": ("ADCS_FSW_TLM", "torque_clip_count"),
    "momentum_limit_count": ("ADCS_FSW_TLM", "momentum_limit_count"),
    "innov_reject_count": ("ADCS_FSW_TLM", "innov_reject_count"),
    "input_reject_count": ("ADCS_FSW_TLM", "input_reject_count"),
    "controller": ("ADCS_FSW_TLM", "controller"),
    "mode_reason": ("ADCS_FSW_TLM", "mode_reason"),
    "mode_since_utime": ("ADCS_FSW_TLM", "mode_since_utime"),
    "mode_transition_count": ("ADCS_FSW_TLM", "mode_transition_count"),
    "ctrl_sat_count": ("ADCS_FSW_TLM", "ctrl_sat_count"),
    "wheel_failed": ("ADCS_FSW_TLM", "wheel_failed"),
    "ua_axis": ("ADCS_FSW_TLM", "ua_axis"),
    "ua_kD": ("ADCS_FSW_TLM", "ua_kD"),
    "nis_dof": ("ADCS_FSW_TLM", "nis_dof"),
    "nis_rejected": ("ADCS_FSW_TLM", "nis_rejected"),
}
# mode-manager outputs: a mismatch is excused at a step where one of its deciding quantities (rate vs
# rd_enter / rd_exit, FDIR |rf| vs its threshold, hybrid |1 - q4| vs eps) was within the threshold tolerance
_MODE_GROUP = ("mode", "controller", "mode_reason", "mode_since_utime", "mode_transition_count", "ua_axis",
               "wheel_failed", "ua_kD", "wheel_enabled")
_MODE_MARGINS = ("rate", "fdir", "hybrid")
_CONTINUOUS = {
    "q_BN_est": ("ADCS_FSW_TLM", "q_BN_est"),
    "w_BN_B_est": ("ADCS_FSW_TLM", "w_BN_B_est"),
    "P_diag": ("ADCS_FSW_TLM", "P_diag"),
    "q_err": ("ADCS_FSW_TLM", "q_err"),
    "err_B_deg": ("ADCS_FSW_TLM", "err_B_deg"),
    "err_angle_deg": ("ADCS_FSW_TLM", "err_angle_deg"),
    "torque_body_Nm": ("ADCS_FSW_TLM", "torque_body_Nm"),
    "torque_wheel_Nm": ("ADCS_FSW_TLM", "torque_wheel_Nm"),
    "wheel_cmd_torque_Nm": ("ADCS_WHEEL_CMD", "torque_Nm"),
}
_QUATS = ("q_BN_est", "q_err")
# fault bit -> margin names that can flip it
_BIT_MARGINS = {
    ref.FAULT_TORQUE_SAT: ("torque_clip",),
    ref.FAULT_MOMENTUM_SAT: ("momentum",),
    ref.FAULT_ST_INVALID: ("q_unit", "w_range"),
    ref.FAULT_TACH_INVALID: ("h_range",),
    ref.FAULT_WHEEL_FAILED: ("fdir",),
}
# rounding band of a control law evaluated twice on the same input: c unit roundoffs times the sum of the
# magnitudes of its terms (c = 8: the longest chain of the laws is ~8 operations per term)
_LAW_ROUND = {"f64": 8 * 2.2e-16, "f32": 8 * 6.0e-8, "fix": 8 * 2.2e-16}
# floor: the clamp value itself is u_max rounded to the variant (f32: 2e-3 * 6e-8 = 1.2e-10), x2
# fix: rounding is absolute: 512 LSB of Q23.40 = the law's inputs quantised to 0.5 LSB times the largest
# sensitivity of a law (underactuated: K = 10 and the 1/n terms of (3.43-3.49); measured 113 LSB on
# uys1_ua_proposed), plus the law's own roundings
_LAW_FLOOR = {"f64": 1e-18, "f32": 2.4e-10, "fix": 512 * 2.0 ** -40}


Config = Mapping[str, Any]  # a resolved table: the fsw_table.toml document ([id], [table]) or its [table]
FSW_TABLE = "fsw_table.toml"


def read_run_config(run_dir: Path) -> tuple[Config, str]:
    """The table the run's core ran with, and the file it came from: the resolved table fsw_table.toml (written
    by `adcs run` from `sim --print-fsw-table`). FileNotFoundError naming the file when the folder has none."""
    table = Path(run_dir) / FSW_TABLE
    if not table.is_file():
        raise FileNotFoundError(f"{table} missing: `adcs run` writes it (the output of "
                                f"'adcs_sim_node_<variant> SCENARIO --print-fsw-table')")
    with open(table, "rb") as f:
        return tomllib.load(f), FSW_TABLE


def replay(tables: dict[str, telemetry.Table], config: Config, forced: bool = True,
           on_step: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """Run the reference over the recorded inputs of every step; one output dict per step. on_step(k, n): progress,
    every 100 steps and at the end.

    forced: drive each block with the recorded output of the block upstream (the control law with the
    recorded q_err and w_BN_B_est, the wheel allocation with the recorded torque_body_Nm, FDIR and the
    dead-reckoned rate with the recorded command of the previous step), so that a law that amplifies its
    input by 1e5 (the robust gains) or near-singular ratios (the underactuated laws) is compared on the
    same input and not on an estimate that differs by rounding. The estimator, the error quaternion and
    every other output are still the model's own."""
    st = tables["ADCS_STAR_TRACKER"].last_per_step()
    tach = tables["ADCS_WHEEL_TACH"].last_per_step()
    if len(st) != len(tach) or not np.array_equal(st["step"], tach["step"]):
        raise ValueError("star-tracker and tach messages do not cover the same steps")
    tlm = tables["ADCS_FSW_TLM"].last_per_step() if forced else None
    cmd = tables["ADCS_WHEEL_CMD"].last_per_step() if forced else None
    if tlm is not None and cmd is not None and (len(tlm) != len(st) or len(cmd) != len(st)):
        raise ValueError(f"{len(st)} input steps but {len(tlm)} telemetry and {len(cmd)} command messages")
    model = ref.ReferenceFsw(config)
    gy = tables["ADCS_GYRO"].last_per_step() if (model.p.gyro and "ADCS_GYRO" in tables) else None
    if gy is not None and (len(gy) != len(st) or not np.array_equal(gy["step"], st["step"])):
        raise ValueError("gyro and star-tracker messages do not cover the same steps")
    outs = []
    for k in range(len(st)):
        st_k = {f: st[f][k] for f in ("utime", "sample_utime", "q_BN", "w_BN_B", "status")}
        tach_k = {f: tach[f][k] for f in ("n_wheels", "h_Nms", "status")}
        frc: dict[str, Any] | None = None
        if tlm is not None and cmd is not None:
            frc = {"q_err": tlm["q_err"][k], "w_est": tlm["w_BN_B_est"][k], "torque_body": tlm["torque_body_Nm"][k]}
            if k > 0:
                frc["wheel_cmd_prev"] = cmd["torque_Nm"][k - 1]
        gy_k = {f: gy[f][k] for f in ("w_BN_B", "status")} if gy is not None else None
        outs.append(model.step(st_k, tach_k, frc, gy_k))
        if on_step is not None and ((k + 1) % 100 == 0 or k + 1 == len(st)):
            on_step(k + 1, len(st))
    return outs


def _stack(outs: list[dict[str, Any]], key: str) -> Array:
    return np.asarray([np.atleast_1d(np.asarray(o[key], dtype=np.float64)) for o in outs])


def _snr_db(refv: Array, d: Array) -> float:
    """10 log10(sum ref^2 / sum d^2); inf when identical."""
    num = float(np.sum(refv[np.isfinite(refv)] ** 2))
    den = float(np.sum(np.where(np.isfinite(d), d, 0.0) ** 2))
    if not np.all(np.isfinite(d)):
        return float("-inf")
    return float("inf") if den == 0.0 else 10.0 * math.log10(num / den) if num > 0.0 else float("-inf")


def fix_lsb(name: str) -> float:
    """LSB of an output of the fix build (P_diag is covariance class)."""
    return FIX_COV_LSB if name == "P_diag" else FIX_LSB


def _continuous(name: str, rec: Array, refv: Array, tol: Tol, steps: NDArray[np.int64],
                excuse: NDArray[np.bool_] | None = None) -> dict[str, Any]:
    rec = rec.reshape(refv.shape)
    if name in _QUATS:
        sgn = np.where(np.sum(rec * refv, axis=1) < 0.0, -1.0, 1.0)[:, None]
        d = np.abs(rec * sgn - refv)
    else:
        d = np.abs(rec - refv)
    d = np.where(np.isfinite(d), d, np.inf)
    limit = tol.abs + tol.rel * np.abs(refv)
    bad = np.any(d > limit, axis=1)
    if excuse is not None:
        bad &= ~excuse
    first = int(steps[int(np.argmax(bad))]) if bool(np.any(bad)) else None
    rel = d / np.maximum(np.abs(refv), tol.scale)
    return {
        "max_abs": float(np.max(d)) if d.size else 0.0,
        "max_rel": float(np.max(rel)) if rel.size else 0.0,
        "tolerance": tol.as_dict(),
        "first_exceed_step": first,
        "n_exceed": int(np.sum(bad)),
        "snr_db": _snr_db(refv, d),
    }


def _law_torque(outs: list[dict[str, Any]], rec: Array, variant: str,
                steps: NDArray[np.int64]) -> tuple[dict[str, Any], NDArray[np.int64]]:
    """torque_body_Nm: the law's output on the recorded law input. Allowed per axis: the interval
    [clamp(u - b), clamp(u + b)] (no clamp for the PD-empirical law) widened by a floor, with
    b = c eps u_mag + u_doubt the rounding band of the unclamped torque u (laws.py). Away from the clamp
    and from 0 this is |d| <= b; near them, either side of the decision is accepted. Returns the summary
    and, per step, 1 when a clamp decision was inside the band (ctrl_sat_count may then differ by one)."""
    eps, floor = _LAW_ROUND[variant], _LAW_FLOOR[variant]
    u = _stack(outs, "law_u_unsat")
    band = eps * _stack(outs, "law_u_mag") + _stack(outs, "law_u_doubt")
    refv = _stack(outs, "torque_body_Nm")
    umax = np.asarray([o["law_u_max"] for o in outs])[:, None]
    clamps = np.asarray([bool(o["law_clamps"]) for o in outs])[:, None]
    lo = np.where(clamps, np.clip(u - band, -umax, umax), u - band)
    hi = np.where(clamps, np.clip(u + band, -umax, umax), u + band)
    exact_zero = (u == 0.0) & (band == 0.0)  # an axis without torque: exactly 0
    lo = np.where(exact_zero, refv, lo)
    hi = np.where(exact_zero, refv, hi)
    rec = rec.reshape(refv.shape)
    outside = np.maximum(lo - floor - rec, rec - hi - floor)
    outside = np.where(np.isfinite(rec), outside, np.inf)
    bad = np.any(outside > 0.0, axis=1)
    amb = np.any(clamps & (np.abs(np.abs(u) - umax) <= band), axis=1).astype(np.int64)
    d = np.abs(rec - refv)
    first = int(steps[int(np.argmax(bad))]) if bool(np.any(bad)) else None
    return {
        "max_abs": float(np.max(d)) if d.size else 0.0,
        "max_rel": float(np.max(d / np.maximum(np.abs(refv), _TORQUE_SCALE))) if d.size else 0.0,
        "max_band": float(np.max(band)) if band.size else 0.0,
        "tolerance": {"rel_round": eps, "abs": floor, "scale": _TORQUE_SCALE,
                      "rule": "within [clamp(u - b), clamp(u + b)] + abs, b = rel_round * u_mag + k_i * eta_doubt"},
        "first_exceed_step": first,
        "n_exceed": int(np.sum(bad)),
        "n_ambiguous_clamp": int(np.sum(amb)),
    }, amb


# the NIS's own rounding, relative (8 unit roundoffs), and the fix variant's absolute floor (8 of its LSB)
_NIS_ROUND = {"f64": 8 * 2.2e-16, "f32": 8 * 6.0e-8, "fix": 0.0}
_NIS_FLOOR = {"f64": 0.0, "f32": 0.0, "fix": 8 * FIX_NIS_LSB}


def _nis(outs: list[dict[str, Any]], rec: Array, variant: str, tol: dict[str, Tol], mekf: bool,
         steps: NDArray[np.int64]) -> dict[str, Any]:
    """nis against the reference's: |d| <= 2 sqrt(NIS) s d_nu + NIS (d_S + rel_round) + floor on a step whose
    sample went through the gate (s the reference's nis_scale), exactly 0 elsewhere (module docstring)."""
    refv = np.asarray([float(o["nis"]) for o in outs])
    scale = np.asarray([float(o["nis_scale"]) for o in outs])
    gated = np.asarray([int(o["nis_dof"]) > 0 for o in outs])
    tq = tol["q_BN_est"].abs
    d_nu = math.sqrt(3.0 * (2.0 * tq) ** 2 + 3.0 * tol["w_BN_B_est"].abs ** 2) if mekf else 2.0 * tq
    d_s = tol["P_diag"].rel
    ref_cmp = np.minimum(refv, FIX_MAX) if variant == "fix" else refv  # the fix core saturates at 2^23
    rec = np.asarray(rec, dtype=np.float64).reshape(refv.shape)
    d = np.abs(rec - ref_cmp)
    d = np.where(np.isfinite(d), d, np.inf)
    limit = np.where(gated, 2.0 * np.sqrt(np.maximum(ref_cmp, 0.0)) * scale * d_nu
                     + ref_cmp * (d_s + _NIS_ROUND[variant]) + _NIS_FLOOR[variant], 0.0)
    bad = d > limit
    first = int(steps[int(np.argmax(bad))]) if bool(np.any(bad)) else None
    used = np.where(gated, d / np.where(limit > 0.0, limit, 1.0), 0.0)
    out = {
        "max_abs": float(np.max(d)) if d.size else 0.0,
        "max_rel": float(np.max(d[gated] / np.maximum(ref_cmp[gated], 1.0))) if np.any(gated) else 0.0,
        "max_of_tolerance": float(np.max(used)) if used.size else 0.0,
        "tolerance": {"d_nu": d_nu, "d_S": d_s, "rel_round": _NIS_ROUND[variant], "abs": _NIS_FLOOR[variant],
                      "rule": "gated: |d| <= 2 sqrt(nis) nis_scale d_nu + nis (d_S + rel_round) + abs; else exactly 0"},
        "first_exceed_step": first,
        "n_exceed": int(np.sum(bad)),
        "n_gated": int(np.sum(gated)),
        "snr_db": _snr_db(ref_cmp, d),
    }
    if variant == "fix":
        out["lsb"] = FIX_NIS_LSB
        out["max_lsb"] = out["max_abs"] / FIX_NIS_LSB
        out["tolerance_lsb"] = _NIS_FLOOR["fix"] / FIX_NIS_LSB
    return out


def _table_identity(config: Config, tables: dict[str, telemetry.Table], tlm: telemetry.Table,
                    steps: NDArray[np.int64]) -> dict[str, Any]:
    """The telemetry's table identity against the table the reference ran with, so that the core is known to have
    run that table: table_crc32 against the CRC-32 of the table's [id] (the content), table_version against the
    version of the table the log shows was sent (ADCS_FSW_TABLE: its sender picks it; without that message, the
    [id] version). Only when the table has an [id] (a whole fsw_table.toml document)."""
    ident = config.get("id")
    if not isinstance(ident, Mapping):
        return {}
    sent = tables.get("ADCS_FSW_TABLE")
    wants: dict[str, tuple[int, str]] = {}
    if "crc32" in ident:
        wants["table_crc32"] = (fswtable.id_int(ident["crc32"]) & 0xFFFFFFFF, f"the table's [id] crc32 {ident['crc32']}")
    if sent is not None and len(sent) > 0:
        wants["table_version"] = (int(sent["version"][-1]), "the version of the ADCS_FSW_TABLE message sent")
    elif "version" in ident:
        wants["table_version"] = (fswtable.id_int(ident["version"]), f"the table's [id] version {ident['version']}")
    out: dict[str, Any] = {}
    for name, (want, what) in wants.items():
        if name not in tlm.columns:
            continue
        rec = np.asarray(tlm[name], dtype=np.int64)
        if name == "table_crc32":
            rec = rec & 0xFFFFFFFF  # an int32 on the wire, 32 bits either way
        bad = rec != want
        out[name] = {
            "max_abs": float(np.max(np.abs(rec - want))) if rec.size else 0.0,
            "max_rel": 0.0,
            "tolerance": f"exact: {what}",
            "first_exceed_step": int(steps[int(np.argmax(bad))]) if bool(np.any(bad)) else None,
            "n_exceed": int(np.sum(bad)),
        }
    return out


def compare_tables(tables: dict[str, telemetry.Table], config: Config, variant: str,
                   on_step: Callable[[int, int], None] | None = None) -> dict[str, Any]:
    """Compare recorded outputs with the reference replay; the compare.json dictionary."""
    tol = tolerances(variant)
    params = ref.params_of(config)
    if params.estimator == ref.EST_MEKF:
        tol.update(mekf_tolerances(variant))
    outs = replay(tables, config, on_step=on_step)
    tlm = tables["ADCS_FSW_TLM"].last_per_step()
    cmd = tables["ADCS_WHEEL_CMD"].last_per_step()
    steps = np.asarray(tlm["step"], dtype=np.int64)
    n = len(outs)
    if len(tlm) != n or len(cmd) != n:
        raise ValueError(f"{n} input steps but {len(tlm)} telemetry and {len(cmd)} command messages")
    recorded = {"ADCS_FSW_TLM": tlm, "ADCS_WHEEL_CMD": cmd}
    ref_keys = {"wheel_cmd_torque_Nm": "torque_wheel_Nm"}
    torque_thr = tol["torque_wheel_Nm"].abs / _TORQUE_SCALE
    scale_excused = np.array([o["margins"].get("wheel_scale", math.inf) < torque_thr for o in outs], dtype=bool)
    result: dict[str, Any] = {}
    for name, (ch, fld) in _CONTINUOUS.items():
        refv = _stack(outs, ref_keys.get(name, name))
        recv = np.asarray(recorded[ch][fld], dtype=np.float64)
        if name == "torque_body_Nm":
            result[name], amb = _law_torque(outs, recv, variant, steps)
        else:
            wheel = name in ("torque_wheel_Nm", "wheel_cmd_torque_Nm")
            result[name] = _continuous(name, recv, refv, tol[name], steps, scale_excused if wheel else None)
        if variant == "fix":
            lsb = fix_lsb(name)
            result[name]["lsb"] = lsb
            result[name]["max_lsb"] = result[name]["max_abs"] / lsb
            result[name]["tolerance_lsb"] = (tol[name].abs / lsb if name != "torque_body_Nm"
                                             else _LAW_FLOOR["fix"] / lsb)
        if "snr_db" not in result[name]:
            rv = recv.reshape(refv.shape)
            result[name]["snr_db"] = _snr_db(refv, np.abs(rv - refv))

    # Discrete outputs, with threshold excuses.
    thr_tol = tol["_threshold"].rel
    excused: list[dict[str, Any]] = [{"step": int(s), "bit": "wheel-scale"} for s in steps[scale_excused]]
    flags_ok = np.ones(n, dtype=bool)
    rec_flags = np.asarray(tlm["fault_flags"], dtype=np.int64)
    for k, o in enumerate(outs):
        diff = int(rec_flags[k]) ^ int(o["fault_flags"])
        for bit, names in _BIT_MARGINS.items():
            if diff & bit:
                lim = torque_thr if bit in (ref.FAULT_TORQUE_SAT, ref.FAULT_MOMENTUM_SAT) else thr_tol
                if any(o["margins"].get(m, math.inf) < lim for m in names):
                    diff &= ~bit
                    excused.append({"step": int(steps[k]), "bit": bit})
        flags_ok[k] = diff == 0
    exc_set = {(e["step"], e["bit"]) for e in excused}
    n_exc = {b: np.cumsum([1 if (int(s), b) in exc_set else 0 for s in steps])
             for b in (ref.FAULT_TORQUE_SAT, ref.FAULT_MOMENTUM_SAT)}
    counter_allow = {
        "torque_clip_count": params.n_wheels * n_exc[ref.FAULT_TORQUE_SAT],
        "momentum_limit_count": params.n_wheels * n_exc[ref.FAULT_MOMENTUM_SAT],
        "ctrl_sat_count": np.cumsum(amb),
    }
    mode_excused = np.array([any(o["margins"].get(m, math.inf) < thr_tol for m in _MODE_MARGINS) for o in outs])
    for k in np.flatnonzero(mode_excused):
        excused.append({"step": int(steps[k]), "bit": "mode-group"})
    for name, (ch, fld) in _DISCRETE.items():
        ref_key = "wheel_enabled" if name == "wheel_enabled" else name
        refv = _stack(outs, ref_key)
        recv = np.asarray(recorded[ch][fld], dtype=np.float64).reshape(refv.shape)
        d = np.abs(recv - refv)
        if name == "fault_flags":
            bad = ~flags_ok
        else:
            allow = counter_allow.get(name)
            bad = np.any(d > (0 if allow is None else allow[:, None]), axis=1)
            if name in _MODE_GROUP:
                bad &= ~mode_excused
        first = int(steps[int(np.argmax(bad))]) if bool(np.any(bad)) else None
        result[name] = {
            "max_abs": float(np.max(d)) if d.size else 0.0,
            "max_rel": float(np.max(d / np.maximum(np.abs(refv), 1.0))) if d.size else 0.0,
            "tolerance": "exact (threshold-margin excuses listed in 'excused')",
            "first_exceed_step": first,
            "n_exceed": int(np.sum(bad)),
        }
    result["nis"] = _nis(outs, np.asarray(tlm["nis"], dtype=np.float64), variant, tol,
                         params.estimator == ref.EST_MEKF, steps)
    result.update(_table_identity(config, tables, tlm, steps))
    verdict = "pass" if all(v["first_exceed_step"] is None for v in result.values()) else "fail"
    min_margins: dict[str, Any] = {}
    for o, s in zip(outs, steps):
        for m, v in o["margins"].items():
            if m not in min_margins or v < min_margins[m]["margin"]:
                min_margins[m] = {"margin": float(v), "step": int(s)}
    return {
        "verdict": verdict,
        "law_ambiguous_steps": int(np.sum(amb)),
        "variant": variant,
        "steps": n,
        "reference": "harness/adcs_harness/reference (numpy float64, docs/reference-model.md)",
        "criterion": "per element: |recorded - reference| <= abs + rel * |reference| (quaternions sign-invariant)",
        "outputs": result,
        "excused": excused,
        "min_margins": min_margins,
    }


def compare_run(run_dir: Path, log_name: str = "run.lcmlog",
                on_step: Callable[[int, int], None] | None = None) -> dict[str, Any]:
    """Compare the run in run_dir (run.lcmlog, fsw_table.toml, sim_summary.json) and write compare.json."""
    run_dir = Path(run_dir)
    summary_path = run_dir / "sim_summary.json"
    if not summary_path.is_file():
        raise FileNotFoundError(f"{summary_path} missing: not a run directory written by 'adcs run'")
    summary = json.loads(summary_path.read_text())
    variant = str(summary.get("variant", ""))
    config, source = read_run_config(run_dir)
    tables = telemetry.read_log(run_dir / log_name)
    res = compare_tables(tables, config, variant, on_step=on_step)
    res["config"] = source
    res["run_dir"] = str(run_dir)
    res["scenario_file"] = summary.get("scenario_file")
    res["link"] = summary.get("link")
    (run_dir / "compare.json").write_text(json.dumps(res, indent=2) + "\n")
    return res
