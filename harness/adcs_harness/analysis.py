"""Closed-loop metrics and plots of one recorded run (tables decoded from its LCM log)."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from . import metrics, quat
from .telemetry import Table

REQUIREMENT_DEG = 0.5  # pointing requirement of UYS-1 [001 1.3]
TORQUE_SAT_FLAG = 16   # fsw_telemetry_t FAULT_TORQUE_SAT
# fsw_telemetry_t DROP_* in slot order (link_drop_count, and the link_drops of the sim's and the FSW node's summaries)
DROP_REASONS = ("fingerprint", "nonfinite", "size", "stale_step", "truncated", "run_id", "sequence", "no_run")
# the reasons that mean foreign traffic: another run's nonce, or a step the run never sent (docs/security.md)
FOREIGN_REASONS = ("run_id", "sequence")


@dataclass
class RunSeries:
    """Aligned per-step series of a run (one row per FSW step, truth at the start of the step)."""

    t_s: NDArray[np.float64]
    q_true: NDArray[np.float64]
    w_true: NDArray[np.float64]
    h_wheel: NDArray[np.float64]
    q_est: NDArray[np.float64]
    P_diag: NDArray[np.float64]
    n_state: int
    torque_wheel: NDArray[np.float64]
    wheel_speed: NDArray[np.float64]
    fault_flags: NDArray[np.int64]
    mode: NDArray[np.int64]
    q_ref: NDArray[np.float64]
    est_initialized: NDArray[np.int64]
    mode_transition_count: NDArray[np.int64]
    nis: NDArray[np.float64]        # NIS of the sample gated at each step (NaN: a log without it)
    nis_dof: NDArray[np.int64]      # its degrees of freedom, 0 = no sample gated at that step

    @property
    def err_true(self) -> NDArray[np.float64]:
        """True pointing error quaternion q_true^-1 (x) q_ref."""
        return quat.error(self.q_true, self.q_ref)

    @property
    def err_est(self) -> NDArray[np.float64]:
        """Estimation error quaternion q_true^-1 (x) q_est."""
        return quat.error(self.q_true, self.q_est)


def q_ref_from_table(table: Mapping[str, Any]) -> NDArray[np.float64]:
    """Reference attitude of a resolved FSW table (the fsw_table.toml document or its [table]), normalised."""
    t = table.get("table", table)
    if "q_ref" not in t:
        raise ValueError("FSW table without q_ref")
    q = np.asarray(t["q_ref"], dtype=np.float64)
    if q.shape != (4,) or not np.all(np.isfinite(q)) or not float(np.linalg.norm(q)) > 0.0:
        raise ValueError(f"FSW table q_ref is not a quaternion: {t['q_ref']!r}")
    return q / np.linalg.norm(q)


def run_q_ref(out_dir: Path) -> NDArray[np.float64]:
    """q_ref of a run folder from its resolved table (fsw_table.toml); FileNotFoundError naming the file when the
    folder has none."""
    path = Path(out_dir) / "fsw_table.toml"
    if not path.is_file():
        raise FileNotFoundError(f"{path} missing: not a run folder written by 'adcs run' (it writes the table "
                                "the FSW runs there)")
    with open(path, "rb") as f:
        return q_ref_from_table(tomllib.load(f))


# Channels a run's metrics need: a log restricted to these (adcs_sim_node --log-channels, Monte Carlo cases) gives
# the same metrics as the full log, bit for bit (the motor torque is read from the telemetry, which carries the same
# doubles as the command).
METRIC_CHANNELS = ("ADCS_TRUTH", "ADCS_FSW_TLM", "ADCS_WHEEL_TACH")


def series(tables: dict[str, Table], q_ref: NDArray[np.float64]) -> RunSeries:
    """Align truth, telemetry and tachometer by step. q_ref: the reference attitude the FSW ran with (the run's
    fsw_table.toml: run_q_ref)."""
    missing = [c for c in METRIC_CHANNELS if c not in tables]
    if missing:
        raise ValueError(f"log lacks channels {missing}: not a complete closed-loop run")
    tr = tables["ADCS_TRUTH"].last_per_step()
    tl = tables["ADCS_FSW_TLM"].last_per_step()
    tach = tables["ADCS_WHEEL_TACH"].last_per_step()
    n = min(len(tr), len(tl), len(tach))
    if n == 0:
        raise ValueError("log holds no complete step")
    if not (np.array_equal(tr["step"][:n], tl["step"][:n]) and np.array_equal(tr["step"][:n], tach["step"][:n])):
        raise ValueError("truth, telemetry and tachometer steps do not line up")
    nw = int(tr["n_wheels"][0])
    cols = tl.columns
    return RunSeries(
        t_s=tr["utime"][:n] / 1e6,
        q_true=tr["q_BN"][:n],
        w_true=tr["w_BN_B"][:n],
        h_wheel=tr["h_wheel_Nms"][:n, :nw],
        q_est=tl["q_BN_est"][:n],
        P_diag=tl["P_diag"][:n],
        n_state=int(tl["n_state"][n - 1]),
        torque_wheel=tl["torque_wheel_Nm"][:n, :nw],
        wheel_speed=tach["speed_rad_s"][:n, :nw],
        fault_flags=tl["fault_flags"][:n].astype(np.int64),
        mode=tl["mode"][:n].astype(np.int64),
        q_ref=np.asarray(q_ref, dtype=np.float64),
        est_initialized=tl["est_initialized"][:n].astype(np.int64),
        mode_transition_count=tl["mode_transition_count"][:n].astype(np.int64),
        nis=cols["nis"][:n] if "nis" in cols else np.full(n, np.nan),
        nis_dof=cols["nis_dof"][:n].astype(np.int64) if "nis_dof" in cols else np.zeros(n, dtype=np.int64),
    )


def steady_window(t_s: NDArray[np.float64]) -> tuple[float, float]:
    """Steady-state window: the last third of the run, at most its last 100 s."""
    t_end = float(t_s[-1])
    span = min(100.0, (t_end - float(t_s[0])) / 3.0)
    return t_end - span, t_end


# fault_flags bits that are events of the FSW, not the wheel limits doing their job (fsw_telemetry_t FAULT_*)
SATURATION_FLAGS = 16 | 32  # FAULT_TORQUE_SAT, FAULT_MOMENTUM_SAT
CHI2_CONF = 0.95            # two-sided band of the per-step NEES / NIS consistency checks


def _chi2_band(dof: int) -> tuple[float, float]:
    from scipy.stats import chi2

    return float(chi2.ppf((1.0 - CHI2_CONF) / 2.0, dof)), float(chi2.ppf((1.0 + CHI2_CONF) / 2.0, dof))


def attitude_nees(s: RunSeries) -> NDArray[np.float64]:
    """Per-step attitude NEES over 3 degrees of freedom, NaN where the estimator is not initialised.

    MEKF (n_state 6): the small-angle attitude error of the estimate against the truth [rad], body axes, against
    the attitude block of the covariance diagonal (P_diag[0:3], rad^2). EKF (n_state 4): the vector part of the
    quaternion error q_est^-1 (x) q_true (q4 >= 0) against P_diag[0:3] of the quaternion covariance. The
    off-diagonal terms are not in the telemetry: this is the diagonal approximation of e^T P^-1 e."""
    n = s.t_s.shape[0]
    out = np.full(n, np.nan)
    if s.n_state not in (4, 6):
        return out
    dq = quat.error(s.q_est, s.q_true)  # rotation from the estimate to the truth
    dq = np.where(dq[:, 3:4] < 0, -dq, dq)
    e = 2.0 * dq[:, :3] if s.n_state == 6 else dq[:, :3]
    p = s.P_diag[:, :3]
    ok = (s.est_initialized != 0) & np.all(p > 0.0, axis=1)
    out[ok] = np.sum(e[ok] ** 2 / p[ok], axis=1)
    return out


def consistency(values: NDArray[np.float64], dof: NDArray[np.int64] | int) -> tuple[float, float]:
    """(mean of value / dof, fraction of samples within the two-sided chi-square band of their dof) over the
    samples with dof > 0 and a finite value; (nan, nan) when there are none."""
    d = np.broadcast_to(np.asarray(dof, dtype=np.int64), values.shape)
    sel = (d > 0) & np.isfinite(values)
    if not np.any(sel):
        return math.nan, math.nan
    inside = np.zeros(values.shape, dtype=bool)
    for k in np.unique(d[sel]):
        lo, hi = _chi2_band(int(k))
        m = sel & (d == k)
        inside[m] = (values[m] >= lo) & (values[m] <= hi)
    return float(np.mean(values[sel] / d[sel])), float(np.mean(inside[sel]))


def _drops(values: Any) -> dict[str, int]:
    v = [int(x) for x in (values or [])]
    v += [0] * (len(DROP_REASONS) - len(v))
    return dict(zip(DROP_REASONS, v))


def link_metrics(sim_summary: Mapping[str, Any], fsw_summary: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Link anomalies of a run (docs/security.md): the messages each side refused, per DROP_* reason, and the
    foreign ones among them (another run's nonce, or out of sequence). The sim's come from its summary; the FSW's
    from the FSW node's own summary when the run has one (fsw_summary.json: it also covers traffic after the last
    step), else from its last telemetry (the sim summary's fsw_link_drops). A summary of an older run without
    these keys counts as clean."""
    sim = _drops(sim_summary.get("link_drops"))
    if fsw_summary is not None and "link_drops" in fsw_summary:
        fsw, source = _drops(fsw_summary["link_drops"]), "fsw_summary.json"
    else:
        fsw, source = _drops(sim_summary.get("fsw_link_drops")), "telemetry"
    foreign = sum(sim[r] + fsw[r] for r in FOREIGN_REASONS)
    return {
        "run_id": sim_summary.get("run_id"),
        "fsw_link_drops": [fsw[r] for r in DROP_REASONS],
        "link_anomalies": {"sim": sim, "fsw": fsw, "fsw_source": source},
        "link_foreign_messages": foreign,
        "link_clean": foreign == 0,
    }


def verdict(m: Mapping[str, Any]) -> str:
    """The run's verdict: 'foreign traffic' when the link carried messages of another run (its numbers are not
    evidence, whatever they are), else 'pass' or 'requirement not met'."""
    if not m.get("link_clean", True):
        return "foreign traffic"
    return "pass" if m.get("requirement_met") else "requirement not met"


def compute(s: RunSeries) -> dict[str, Any]:
    """Closed-loop metrics of a run (keys documented in docs/harness.md)."""
    ang = quat.angle_deg(s.err_true)
    err_axes = quat.small_angle_deg(s.err_true)
    t0, t1 = steady_window(s.t_s)
    band = metrics.band_max(s.t_s, err_axes, t0, t1)
    band_angle = float(metrics.band_max(s.t_s, ang, t0, t1)[0])
    settle = metrics.settling_time(s.t_s, ang, REQUIREMENT_DEG)
    est_ang = quat.angle_deg(s.err_est)
    sel = (s.t_s >= t0) & (s.t_s <= t1)
    power = metrics.wheel_power_W(s.torque_wheel, s.wheel_speed)
    nees_mean, nees_in = consistency(attitude_nees(s), 3)
    nis_mean, nis_in = consistency(s.nis, s.nis_dof)
    out: dict[str, Any] = {
        "settling_time_s": settle,
        "settling_criterion": f"last exit of the true error angle from {REQUIREMENT_DEG} deg",
        "steady_state_window_s": [t0, t1],
        "steady_state_band_deg": [float(x) for x in band],
        "steady_state_angle_deg": band_angle,
        "final_error_deg": float(ang[-1]),
        "peak_wheel_momentum_Nms": float(np.max(np.abs(s.h_wheel))) if s.h_wheel.size else 0.0,
        "peak_torque_Nm": float(np.max(np.abs(s.torque_wheel))) if s.torque_wheel.size else 0.0,
        "torque_saturation_fraction": metrics.time_fraction((s.fault_flags & TORQUE_SAT_FLAG) != 0),
        "estimate_error_rms_deg": float(np.sqrt(np.mean(est_ang[sel] ** 2))),
        "estimate_error_max_deg": float(np.max(est_ang[sel])),
        "wheel_power_mean_W": float(np.mean(power)),
        "wheel_power_max_W": float(np.max(power)),
        "nees_mean": nees_mean,
        "nees_in_bounds_fraction": nees_in,
        "nis_mean": nis_mean,
        "nis_in_bounds_fraction": nis_in,
        "consistency_band": f"two-sided {CHI2_CONF:.0%} chi-square band per step (NEES: 3 dof; NIS: its dof)",
        "mode_transitions": int(s.mode_transition_count[-1]),
        "fault_steps": int(np.count_nonzero(s.fault_flags & ~SATURATION_FLAGS)),
        "final_mode": int(s.mode[-1]),
        "requirement_deg": REQUIREMENT_DEG,
        "requirement_met": bool(math.isfinite(settle) and band_angle < REQUIREMENT_DEG),
    }
    return out


def plot(s: RunSeries, out_dir: Path) -> list[str]:
    """PNG figures a GNC engineer expects; returns their file names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names: list[str] = []

    def save(fig: Any, name: str) -> None:
        fig.tight_layout()
        fig.savefig(out_dir / name, dpi=90)
        plt.close(fig)
        names.append(name)

    t = s.t_s
    ang = quat.angle_deg(s.err_true)
    axes = quat.small_angle_deg(s.err_true)
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    ax[0].semilogy(t, np.maximum(ang, 1e-6), label="true error angle")
    ax[0].axhline(REQUIREMENT_DEG, color="r", ls="--", label=f"requirement {REQUIREMENT_DEG} deg")
    ax[0].set_ylabel("deg")
    ax[0].legend()
    for i, lab in enumerate(("x (yaw)", "y (pitch)", "z (roll)")):
        ax[1].plot(t, axes[:, i], label=lab)
    ax[1].set_ylabel("error 2 q_e,i q_e,4 [deg]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend()
    save(fig, "attitude_error.png")

    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(t, np.degrees(s.w_true))
    ax.set_ylabel("w_BN_B [deg/s]")
    ax.set_xlabel("t [s]")
    ax.legend(["x", "y", "z"])
    save(fig, "body_rate.png")

    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    ax[0].plot(t, s.h_wheel * 1e3)
    ax[0].set_ylabel("wheel momentum [mN m s]")
    ax[1].plot(t, s.torque_wheel * 1e3)
    ax[1].set_ylabel("wheel torque cmd [mN m]")
    ax[1].set_xlabel("t [s]")
    save(fig, "wheels.png")

    est = quat.small_angle_deg(s.err_est)
    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for i in range(3):
        ax[i].plot(t, est[:, i], lw=0.6, label="estimate error")
        if s.n_state >= 3:
            # For the quaternion EKF a small attitude error is 2 dq_i: sigma_angle ~ 2 sqrt(P_ii).
            sig = np.degrees(2.0 * np.sqrt(np.maximum(s.P_diag[:, i], 0.0)))
            ax[i].plot(t, 3 * sig, "r--", lw=0.6, label="+-3 sigma")
            ax[i].plot(t, -3 * sig, "r--", lw=0.6)
        ax[i].set_ylabel(f"axis {'xyz'[i]} [deg]")
    ax[0].legend()
    ax[2].set_xlabel("t [s]")
    save(fig, "estimate_error.png")
    return names
