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
    # [N m] motor torque limit of each wheel, from the table the FSW was sent (ADCS_FSW_TABLE, always logged);
    # NaN: a log without it
    torque_max_Nm: NDArray[np.float64]
    mode_reason: NDArray[np.int64]  # REASON_* of the current mode (-1: a log without it)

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
    u_max = np.full(nw, np.nan)
    table = tables.get("ADCS_FSW_TABLE")
    if table is not None and len(table) > 0 and "wheel_torque_max_Nm" in table.columns:
        u_max = np.asarray(table["wheel_torque_max_Nm"][-1][:nw], dtype=np.float64)  # the last table sent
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
        torque_max_Nm=u_max,
        mode_reason=cols["mode_reason"][:n].astype(np.int64) if "mode_reason" in cols else np.full(n, -1),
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


CONSISTENCY_WINDOW = 100  # samples averaged per window of the windowed NEES / NIS check


@dataclass
class Windowed:
    """Averages of a consistency statistic over consecutive windows of `CONSISTENCY_WINDOW` valid samples.

    K samples of chi-square values with d_1..d_K dof sum to a chi-square with sum(d) dof when the samples are
    independent, so the window mean lies in [chi2.ppf(0.025, sum d) / K, chi2.ppf(0.975, sum d) / K] with 95 %
    probability. Consecutive NEES samples of a filter are correlated, which widens the true spread: a window
    outside its band is a warning, not a proof of inconsistency."""

    t_s: NDArray[np.float64]    # [s] time of the window's last sample
    mean: NDArray[np.float64]   # [-] mean of the statistic over the window
    lo: NDArray[np.float64]     # [-] lower 95 % bound of that mean
    hi: NDArray[np.float64]     # [-] upper 95 % bound
    samples: int                # K

    @property
    def inside_fraction(self) -> float:
        if self.mean.size == 0:
            return math.nan
        return float(np.mean((self.mean >= self.lo) & (self.mean <= self.hi)))


def windowed(t_s: NDArray[np.float64], values: NDArray[np.float64], dof: NDArray[np.int64] | int,
             k: int = CONSISTENCY_WINDOW) -> Windowed:
    """Window means of the valid samples (dof > 0, finite), k samples per window (a last partial window is
    dropped), each with its two-sided chi-square band (see Windowed)."""
    from scipy.stats import chi2

    if k < 1:
        raise ValueError(f"window of {k} samples: need at least 1")
    d = np.broadcast_to(np.asarray(dof, dtype=np.int64), values.shape)
    sel = (d > 0) & np.isfinite(values)
    v, dd, tt = values[sel], d[sel], t_s[sel]
    nwin = v.size // k
    if nwin == 0:
        e = np.zeros(0)
        return Windowed(e, e, e, e, k)
    v = v[: nwin * k].reshape(nwin, k)
    dsum = dd[: nwin * k].reshape(nwin, k).sum(axis=1)
    alpha = 1.0 - CHI2_CONF
    return Windowed(t_s=tt[k - 1: nwin * k: k], mean=v.mean(axis=1),
                    lo=chi2.ppf(alpha / 2.0, dsum) / k, hi=chi2.ppf(1.0 - alpha / 2.0, dsum) / k, samples=k)


def torque_at_limit(s: RunSeries) -> NDArray[np.bool_]:
    """(N, wheels): the commanded wheel torque at its limit, |u_i| >= u_max,i (1 - 1e-6) (the relative margin
    takes the rounding of the clip in f32 and fix). All false when the log carries no limits."""
    u_max = np.asarray(s.torque_max_Nm, dtype=np.float64)
    if s.torque_wheel.size == 0 or not np.all(np.isfinite(u_max)):
        return np.zeros(s.torque_wheel.shape, dtype=bool)
    return np.abs(s.torque_wheel) >= u_max * (1.0 - 1e-6)


# Names of the fsw_telemetry_t constants (lcmtypes/fsw_telemetry_t.lcm; tests/harness/test_report_analysis.py checks
# them against that file).
MODE_NAMES = {0: "STANDBY", 1: "RATE_DAMPING", 2: "POINTING", 3: "UNDERACTUATED"}
REASON_NAMES = {0: "INIT", 1: "EST_READY", 2: "EST_LOST", 3: "RATE_HIGH", 4: "RATE_LOW", 5: "WHEEL_FAILED",
                6: "ST_OUTAGE", 7: "ST_RECOVERED", 8: "NUMERIC", 9: "TABLE_CORRUPT", 10: "NUM_SAT"}
FAULT_NAMES = {1: "ST_INVALID", 2: "ST_OUTAGE", 4: "TACH_INVALID", 8: "WHEEL_FAILED", 16: "TORQUE_SAT",
               32: "MOMENTUM_SAT", 64: "EST_DIVERGED", 128: "GYRO_INVALID", 256: "TABLE_CORRUPT",
               512: "TABLE_REJECTED", 1024: "NUM_SAT"}


def _flag_names(bits: int) -> str:
    return ", ".join(name for bit, name in FAULT_NAMES.items() if bits & bit) or "-"


@dataclass
class Event:
    t_s: float     # [s] step time
    kind: str      # "mode" or "fault"
    what: str      # the new mode, or the fault flags raised
    detail: str    # the reason code, or the fault flags cleared


def events(s: RunSeries) -> list[Event]:
    """The mode / fault / FDIR timeline of a run from its telemetry: the mode at the first step, every mode
    transition (a change of mode or of its reason, with the REASON_* code) and every step where fault flags
    were raised or cleared. A flag that is raised and cleared every step (the torque or momentum limit at
    work) shows up as such pairs."""
    out: list[Event] = []
    n = s.t_s.shape[0]
    if n == 0:
        return out
    prev_mode, prev_reason, prev_flags = None, None, 0
    for i in range(n):
        m, r, f = int(s.mode[i]), int(s.mode_reason[i]), int(s.fault_flags[i])
        if m != prev_mode or r != prev_reason:
            came = (" (at the first step)" if prev_mode is None
                    else f" (from {MODE_NAMES.get(prev_mode, str(prev_mode))})")
            out.append(Event(float(s.t_s[i]), "mode", f"{MODE_NAMES.get(m, str(m))}{came}",
                             f"REASON_{REASON_NAMES[r]}" if r in REASON_NAMES else f"reason {r}"))
        if f != prev_flags:
            raised, cleared = f & ~prev_flags, prev_flags & ~f
            out.append(Event(float(s.t_s[i]), "fault", f"raised: {_flag_names(raised)}",
                             f"cleared: {_flag_names(cleared)}"))
        prev_mode, prev_reason, prev_flags = m, r, f
    return out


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
    nees = attitude_nees(s)
    nees_mean, nees_in = consistency(nees, 3)
    nis_mean, nis_in = consistency(s.nis, s.nis_dof)
    nees_w = windowed(s.t_s, nees, 3)
    nis_w = windowed(s.t_s, s.nis, s.nis_dof)
    at_limit = torque_at_limit(s)
    limits_known = bool(np.all(np.isfinite(s.torque_max_Nm)))
    out: dict[str, Any] = {
        "settling_time_s": settle,
        "settling_criterion": f"last exit of the true error angle from {REQUIREMENT_DEG} deg",
        "steady_state_window_s": [t0, t1],
        "steady_state_band_deg": [float(x) for x in band],
        "steady_state_angle_deg": band_angle,
        "final_error_deg": float(ang[-1]),
        "peak_wheel_momentum_Nms": float(np.max(np.abs(s.h_wheel))) if s.h_wheel.size else 0.0,
        "peak_torque_Nm": float(np.max(np.abs(s.torque_wheel))) if s.torque_wheel.size else 0.0,
        # steps with any wheel's command at its limit |u| >= u_max (1 - 1e-6), measured from the command
        "torque_at_limit_fraction": (metrics.time_fraction(np.any(at_limit, axis=1)) if limits_known
                                     else math.nan),
        "torque_at_limit_fraction_per_wheel": ([metrics.time_fraction(at_limit[:, i])
                                                for i in range(at_limit.shape[1])] if limits_known else []),
        # steps the FSW raised FAULT_TORQUE_SAT (its demand was clipped: the flag, not a measurement)
        "torque_clip_flag_fraction": metrics.time_fraction((s.fault_flags & TORQUE_SAT_FLAG) != 0),
        "estimate_error_rms_deg": float(np.sqrt(np.mean(est_ang[sel] ** 2))),
        "estimate_error_max_deg": float(np.max(est_ang[sel])),
        "wheel_power_mean_W": float(np.mean(power)),
        "wheel_power_max_W": float(np.max(power)),
        "nees_mean": nees_mean,
        "nees_in_bounds_fraction": nees_in,
        "nis_mean": nis_mean,
        "nis_in_bounds_fraction": nis_in,
        "nees_window_in_bounds_fraction": nees_w.inside_fraction,
        "nis_window_in_bounds_fraction": nis_w.inside_fraction,
        "consistency_band": (f"two-sided {CHI2_CONF:.0%} chi-square band per sample (NEES: 3 dof; NIS: its dof) "
                             f"and of the mean over windows of {CONSISTENCY_WINDOW} samples"),
        "mode_transitions": int(s.mode_transition_count[-1]),
        "fault_steps": int(np.count_nonzero(s.fault_flags & ~SATURATION_FLAGS)),
        "final_mode": int(s.mode[-1]),
        "requirement_deg": REQUIREMENT_DEG,
        "requirement_met": bool(math.isfinite(settle) and band_angle < REQUIREMENT_DEG),
    }
    return out


AXES = ("x (yaw)", "y (pitch)", "z (roll)")


def plot(s: RunSeries, out_dir: Path) -> list[str]:
    """PNG figures a GNC engineer expects (each with a title, axis labels with units and a legend); returns
    their file names (written to out_dir)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names: list[str] = []

    def save(fig: Any, name: str, title: str) -> None:
        names.append(_save(plt, fig, out_dir, name, title))

    t = s.t_s
    ang = quat.angle_deg(s.err_true)
    axes = quat.small_angle_deg(s.err_true)
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    ax[0].semilogy(t, np.maximum(ang, 1e-6), label="true error angle 2 atan2(|q_e,v|, |q_e,4|)")
    ax[0].axhline(REQUIREMENT_DEG, color="r", ls="--", label=f"requirement {REQUIREMENT_DEG} deg")
    ax[0].set_ylabel("error angle [deg]")
    ax[0].legend(loc="upper right")
    for i, lab in enumerate(AXES):
        ax[1].plot(t, axes[:, i], label=lab)
    ax[1].set_ylabel("2 q_e,i q_e,4 [deg]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend(loc="upper right")
    save(fig, "attitude_error.png", "True pointing error q_true^-1 (x) q_ref")

    fig, ax = plt.subplots(figsize=(9, 3.8))
    for i, lab in enumerate(AXES):
        ax.plot(t, np.degrees(s.w_true[:, i]), label=lab)
    ax.set_ylabel("w_BN_B [deg/s]")
    ax.set_xlabel("t [s]")
    ax.legend(loc="upper right")
    save(fig, "body_rate.png", "True body rate")

    nw = s.h_wheel.shape[1]
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i in range(nw):
        ax[0].plot(t, s.h_wheel[:, i] * 1e3, label=f"wheel {i}")
        ax[1].plot(t, s.torque_wheel[:, i] * 1e3, label=f"wheel {i}")
    u_max = np.asarray(s.torque_max_Nm, dtype=np.float64)
    if nw and np.all(np.isfinite(u_max)):
        for sign in (1.0, -1.0):
            ax[1].axhline(sign * float(np.max(u_max)) * 1e3, color="k", ls=":", lw=0.8,
                          label="torque limit" if sign > 0 else None)
    ax[0].set_ylabel("wheel momentum [mN m s]")
    ax[1].set_ylabel("wheel torque cmd [mN m]")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.legend(loc="upper right")
    save(fig, "wheels.png", "Reaction wheels: momentum (truth) and commanded motor torque")

    est = quat.small_angle_deg(s.err_est)
    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for i in range(3):
        ax[i].plot(t, est[:, i], lw=0.6, label="estimate error")
        if s.n_state >= 3:
            # For the quaternion EKF a small attitude error is 2 dq_i: sigma_angle ~ 2 sqrt(P_ii); for the MEKF
            # P_ii is the attitude error itself (rad^2).
            scale = 1.0 if s.n_state == 6 else 2.0
            sig = np.degrees(scale * np.sqrt(np.maximum(s.P_diag[:, i], 0.0)))
            ax[i].plot(t, 3 * sig, "r--", lw=0.6, label="+-3 sigma (P diag)")
            ax[i].plot(t, -3 * sig, "r--", lw=0.6)
        ax[i].set_ylabel(f"{AXES[i]} [deg]")
        ax[i].legend(loc="upper right")
    ax[2].set_xlabel("t [s]")
    save(fig, "estimate_error.png", "Estimation error q_true^-1 (x) q_est, 2 q_e,i q_e,4")

    names.append(_plot_consistency(plt, s, out_dir))
    names.append(_plot_events(plt, s, out_dir))
    return names


def _save(plt: Any, fig: Any, out_dir: Path, name: str, title: str) -> str:
    """Title, lay out, write out_dir/name (PNG) and close a figure; returns name."""
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out_dir / name, dpi=90)
    plt.close(fig)
    return name


def _plot_consistency(plt: Any, s: RunSeries, out_dir: Path) -> str:
    """NEES and NIS per sample against their 95 % chi-square band, and their window means against theirs."""
    nees = attitude_nees(s)
    fig, ax = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for a, vals, dof, name in ((ax[0], nees, np.full(nees.shape, 3), "NEES (attitude, 3 dof)"),
                               (ax[1], s.nis, s.nis_dof, "NIS (star tracker)")):
        sel = (dof > 0) & np.isfinite(vals)
        if np.any(sel):
            a.semilogy(s.t_s[sel], np.maximum(vals[sel], 1e-6), ".", ms=1.5, color="0.55", label=f"{name} per sample")
            k = int(np.max(dof[sel]))
            lo, hi = _chi2_band(k)
            a.axhline(lo, color="r", ls="--", lw=0.8, label=f"95 % band, {k} dof")
            a.axhline(hi, color="r", ls="--", lw=0.8)
            w = windowed(s.t_s, vals, dof)
            if w.mean.size:
                a.step(w.t_s, w.mean, where="post", color="b", label=f"mean of {w.samples} samples")
                a.step(w.t_s, w.lo, where="post", color="b", ls=":", lw=0.8, label="95 % band of the mean")
                a.step(w.t_s, w.hi, where="post", color="b", ls=":", lw=0.8)
        else:
            a.plot([], [], label=f"{name}: no samples")
        a.set_ylabel(f"{name.split()[0]} [-]")
        a.legend(loc="upper right", fontsize=8)
    ax[1].set_xlabel("t [s]")
    return _save(plt, fig, out_dir, "consistency.png", "Estimator consistency (chi-square, two-sided 95 %)")


def _plot_events(plt: Any, s: RunSeries, out_dir: Path) -> str:
    """Mode as a step plot, the fault flags raised per step as markers per flag."""
    fig, ax = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True, gridspec_kw={"height_ratios": [1, 1.4]})
    ax[0].step(s.t_s, s.mode, where="post", label="mode")
    ax[0].set_yticks(list(MODE_NAMES), list(MODE_NAMES.values()))
    ax[0].set_ylim(min(MODE_NAMES) - 0.5, max(MODE_NAMES) + 0.5)
    ax[0].set_ylabel("mode [-]")
    changed = (np.diff(s.mode) != 0) | (np.diff(s.mode_reason) != 0)
    trans = np.flatnonzero(changed) + 1
    if trans.size:
        ax[0].plot(s.t_s[trans], s.mode[trans], "kv", ms=5, label="transition (see the event table)")
    ax[0].legend(loc="upper right", fontsize=8)
    bits = list(FAULT_NAMES)
    for row, bit in enumerate(bits):
        on = (s.fault_flags & bit) != 0
        if np.any(on):
            ax[1].plot(s.t_s[on], np.full(int(np.count_nonzero(on)), row), "|", ms=6, label=FAULT_NAMES[bit])
    ax[1].set_yticks(range(len(bits)), [FAULT_NAMES[b] for b in bits], fontsize=7)
    ax[1].set_ylim(-0.5, len(bits) - 0.5)
    ax[1].set_ylabel("fault flag set [-]")
    ax[1].set_xlabel("t [s]")
    if not ax[1].get_legend_handles_labels()[0]:
        ax[1].plot([], [], " ", label="no fault flag set")
    ax[1].legend(loc="upper right", fontsize=7)
    return _save(plt, fig, out_dir, "modes.png", "Mode and fault / FDIR timeline (FSW telemetry)")
