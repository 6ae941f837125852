"""Reference model of one FSW step (docs/reference-model.md) in float64 numpy, written from the equations.

Sources: [001 2.9-2.22] (quaternions, discrete kinematics), [001 2.31-2.41, 3.2.1] (EKF), [001 3.7-3.10]
(PD-empirical), and the behaviour documented in fsw/inc/adcs/*.h, docs/ekf.md and docs/icd.md (the
star-tracker time checks and the step-time rule; validation order, gating, re-initialisation, sign
alignment, mode logic, wheel allocation and limits). The structure is ours: a parameter dataclass, an EKF
class, pure functions for the controller and the wheels, and ReferenceFsw.step() that chains them.

Besides the outputs, every step reports `margins`: how close (relative) each discrete decision came to
its threshold (torque clip, momentum limit, innovation gate, input checks). compare.py uses them to tell a
genuine discrete mismatch from a threshold that rounding can flip.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field
from typing import Any, Mapping, Union

import numpy as np
from numpy.typing import NDArray

from . import fdir as fd
from . import laws
from . import mekf as mk
from .. import quat

Array = NDArray[np.float64]

RAD2DEG = 180.0 / math.pi

# fsw_telemetry_t constants (lcmtypes/fsw_telemetry_t.lcm)
MODE_STANDBY = 0
MODE_RATE_DAMPING = 1
MODE_POINTING = 2
MODE_UNDERACTUATED = 3
CTRL_NONE = 0
CTRL_PD_EMPIRICAL = 1
CTRL_ROBUST_PD = 2
CTRL_ROBUST_PID = 3
CTRL_UNDERACTUATED = 4
CTRL_RATE_DAMPING = 5
REASON_INIT = 0
REASON_EST_READY = 1
REASON_EST_LOST = 2
REASON_RATE_HIGH = 3
REASON_RATE_LOW = 4
REASON_WHEEL_FAILED = 5
REASON_ST_OUTAGE = 6
REASON_ST_RECOVERED = 7
REASON_NUMERIC = 8
REASON_TABLE_CORRUPT = 9  # not modelled: the reference runs one valid table
REASON_NUM_SAT = 10  # not modelled: the reference is double precision, it never saturates
EST_RAW = 0
EST_EKF = 1
EST_EKF_AS_PUBLISHED = 2
EST_MEKF = 3
FAULT_ST_INVALID = 1
FAULT_ST_OUTAGE = 2
FAULT_TACH_INVALID = 4
FAULT_WHEEL_FAILED = 8
FAULT_TORQUE_SAT = 16
FAULT_MOMENTUM_SAT = 32
FAULT_EST_DIVERGED = 64
FAULT_GYRO_INVALID = 128
FAULT_TABLE_CORRUPT = 256   # the active table failed its CRC scrub (not modelled: never set by the reference)
FAULT_TABLE_REJECTED = 512  # a candidate table was refused (not modelled)
FAULT_NUM_SAT = 1024  # fixed-point saturation (not modelled: never set by the double-precision reference)
GYRO_STATUS_VALID = 0
REJECT_NONFINITE = 0
REJECT_NOT_UNIT = 1
REJECT_STALE = 2
REJECT_STATUS = 3
REJECT_RANGE = 4
REJECT_FUTURE = 5         # sample tag later than the step time; step time too far ahead (docs/icd.md)
REJECT_NONMONOTONIC = 6   # sample tag before the last accepted one
REJECT_SLOTS = 8
ST_STATUS_VALID = 0
TACH_STATUS_OK = 0
WHEELS_MAX = 4
P_DIAG_MAX = 9

# Time tags and step times are int64 microseconds (docs/icd.md "Time checks of a star-tracker sample")
INT64_MIN = -(2**63)
INT64_MAX = 2**63 - 1
RESYNC_STEPS = 3  # ADCS_FSW_RESYNC_STEPS: consecutive refused step times that make a new time base


def time_diff_us(a: int, b: int) -> int:
    """a - b [us] as the core computes it for int64 tags: the exact difference clamped to the int64 range."""
    return min(max(int(a) - int(b), INT64_MIN), INT64_MAX)


# relative rounding band used by the integrator's doubt bound (f32 level, a few unit roundoffs)
AMBIGUOUS_REL = 1.0e-6

EKF_MIN_NORM = 0.5          # normalising a q shorter than this is a numeric fault (docs/ekf.md guard)
EKF_PIVOT_FRACTION = 1e-2   # S = P + R must stay positive definite by this fraction of min(R)
WHEELS_GRAM_MIN = 1e-6      # enabled axes span 3-D when the Gram matrix A A^T is above this
WHEELS_DAMPING = 1e-6       # damped least squares for rank-deficient geometries (adcs_wheels.h)


WHEEL_LIMIT_CLIP = 0   # wheel_limit = "clip": each wheel clipped alone, then momentum refusal (the thesis)
WHEEL_LIMIT_SCALE = 1  # wheel_limit = "scale": the commanded torque direction is kept
SCALE_BISECTIONS = 24  # iterations of the bisection on s of the "scale" mode (4 wheels, null space used)


@dataclass
class FswParams:
    """The parameter table; defaults = adcs_cfg_uys1 (UYS-1 [001]) with the RW-0.03 wheels on x, y, z.

    Built from a resolved table (fsw_table.toml) by params_from_table; table_from_params is the inverse."""

    dt_s: float = 0.01
    J_B: Array = field(default_factory=lambda: np.diag([0.1521, 0.1521, 0.0375]))  # full inertia [kg m^2]
    estimator: int = EST_EKF
    controller: int = CTRL_PD_EMPIRICAL
    kp: float = 1.0
    kd: float = 2.5
    q_ref: Array = field(default_factory=quat.identity)
    w_ref: Array = field(default_factory=lambda: np.zeros(3))
    Q_diag: Array = field(default_factory=lambda: np.array([1.3538e-12, 1.3538e-12, 2.1662e-11, 0.0]))
    R_diag: Array = field(default_factory=lambda: np.array([3.3847e-7, 3.3847e-7, 1.0154e-5, 1.1458e-11]))
    P0_diag: Array | None = None  # None: P0 = R (initialised from one measurement)
    gate_nis: float = 18.47
    max_consecutive_rejects: int = 10
    n_wheels: int = 3
    axes_B: Array = field(default_factory=lambda: np.vstack([np.eye(3), np.zeros((1, 3))]))
    wheel_enabled: Array = field(default_factory=lambda: np.array([1, 1, 1, 0]))
    wheel_torque_max_Nm: Array = field(default_factory=lambda: np.full(WHEELS_MAX, 2.0e-3))  # per wheel
    wheel_h_max_Nms: Array = field(default_factory=lambda: np.full(WHEELS_MAX, 30.0e-3))     # per wheel
    wheel_limit: int = WHEEL_LIMIT_CLIP
    q_unit_tol: float = 1.0e-3
    w_meas_max_rad_s: float = 0.5
    h_meas_max_Nms: float = 36.0e-3
    st_outage_us: int = 2_000_000
    robust_pd: laws.RobustGains = field(default_factory=laws.RobustGains)
    robust_pid: laws.RobustGains = field(default_factory=laws.robust_pid_gains)
    ua: laws.UaParams = field(default_factory=laws.UaParams)
    ua_axis: int = 2
    fdir: fd.FdirParams = field(default_factory=fd.FdirParams)
    rd_enter_rad_s: float = 0.349
    rd_exit_rad_s: float = 0.0349
    rd_dwell_us: int = 5_000_000
    rd_gain: float = 0.5
    st_fallback_us: int = 30_000_000
    mode_min_dwell_us: int = 5_000_000
    gyro: bool = False
    mekf: mk.MekfParams = field(default_factory=mk.MekfParams)
    table_scrub_bytes: int = 8  # memory scrub of the active table (no effect on the outputs modelled here)

    @property
    def J_diag(self) -> Array:
        """Diagonal of J_B: what the PD-empirical and the underactuated laws use (docs/controllers.md)."""
        return np.diag(self.J_B).copy()

    @property
    def u_max(self) -> float:
        """Body-axis torque clamp of the laws and the rate damping: the smallest installed wheel torque_max."""
        return float(np.min(self.wheel_torque_max_Nm[: self.n_wheels]))

    @property
    def P0(self) -> Array:
        return self.R_diag.copy() if self.P0_diag is None else self.P0_diag

    @property
    def tangent(self) -> bool:
        return self.estimator != EST_EKF_AS_PUBLISHED


class ConfigError(ValueError):
    """A parameter table the reference model cannot take (a field missing, unknown, of the wrong type or shape)."""


# ----------------------------------------------------------------------------------------------------
# The resolved FSW table (fsw_table.toml: `adcs_table_tool --default-toml`, `adcs_sim_node_<v> S --print-fsw-table`)

# Enumerations of the registry (fsw/inc/adcs/adcs_table_fields.h): table name -> (value of the first name, names
# in value order; aliases of one value separated by ',').
TABLE_ENUMS: dict[str, tuple[int, tuple[str, ...]]] = {
    "estimator": (0, ("raw", "ekf", "ekf_as_published", "mekf")),
    "controller": (1, ("pd", "robust_pd", "robust_pid", "underactuated")),
    "wheel_limit": (0, ("clip", "scale")),
    "ua_law": (0, ("horri_palmer", "cnbq,proposed", "hybrid")),
    "ua_axis": (0, ("x", "y", "z")),
}

# Every table field, in registry order: (name, kind, shape, FswParams attribute). kind: real, int, bool, enum,
# time (int64 microseconds); shape () for a scalar, (n,) for a list, (r, c) for r rows of c.
TABLE_FIELDS: tuple[tuple[str, str, tuple[int, ...], str], ...] = (
    ("dt_s", "real", (), "dt_s"),
    ("J_B", "real", (3, 3), "J_B"),
    ("estimator", "enum", (), "estimator"),
    ("gyro", "bool", (), "gyro"),
    ("controller", "enum", (), "controller"),
    ("kp", "real", (), "kp"),
    ("kd", "real", (), "kd"),
    ("q_ref", "real", (4,), "q_ref"),
    ("w_ref_rad_s", "real", (3,), "w_ref"),
    ("ekf_Q_diag", "real", (4,), "Q_diag"),
    ("ekf_R_diag", "real", (4,), "R_diag"),
    ("ekf_P0_diag", "real", (4,), "P0_diag"),
    ("ekf_gate_nis", "real", (), "gate_nis"),
    ("ekf_max_rejects", "int", (), "max_consecutive_rejects"),
    ("mekf_torque_noise_sq", "real", (), "mekf.torque_noise_sq"),
    ("mekf_R_att", "real", (3,), "mekf.R_att"),
    ("mekf_R_rate", "real", (3,), "mekf.R_rate"),
    ("mekf_gyro_arw_sq", "real", (), "mekf.gyro_arw_sq"),
    ("mekf_gyro_rrw_sq", "real", (), "mekf.gyro_rrw_sq"),
    ("mekf_gyro_bias0_var", "real", (), "mekf.gyro_bias0_var"),
    ("mekf_gate_nis", "real", (), "mekf.gate_nis"),
    ("mekf_max_rejects", "int", (), "mekf.max_consecutive_rejects"),
    ("n_wheels", "int", (), "n_wheels"),
    ("wheel_axis_B", "real", (WHEELS_MAX, 3), "axes_B"),
    ("wheel_torque_max_Nm", "real", (WHEELS_MAX,), "wheel_torque_max_Nm"),
    ("wheel_h_max_Nms", "real", (WHEELS_MAX,), "wheel_h_max_Nms"),
    ("wheel_enabled", "bool", (WHEELS_MAX,), "wheel_enabled"),
    ("wheel_limit", "enum", (), "wheel_limit"),
    ("q_unit_tol", "real", (), "q_unit_tol"),
    ("w_meas_max_rad_s", "real", (), "w_meas_max_rad_s"),
    ("h_meas_max_Nms", "real", (), "h_meas_max_Nms"),
    ("st_outage_us", "time", (), "st_outage_us"),
    ("robust_pd_Kp1", "real", (3, 3), "robust_pd.Kp1"),
    ("robust_pd_kp2", "real", (), "robust_pd.kp2"),
    ("robust_pd_Kd1", "real", (3, 3), "robust_pd.Kd1"),
    ("robust_pd_b1", "real", (), "robust_pd.b1"),
    ("robust_pd_b2", "real", (), "robust_pd.b2"),
    ("robust_pd_ki", "real", (), "robust_pd.ki"),
    ("robust_pid_Kp1", "real", (3, 3), "robust_pid.Kp1"),
    ("robust_pid_kp2", "real", (), "robust_pid.kp2"),
    ("robust_pid_Kd1", "real", (3, 3), "robust_pid.Kd1"),
    ("robust_pid_b1", "real", (), "robust_pid.b1"),
    ("robust_pid_b2", "real", (), "robust_pid.b2"),
    ("robust_pid_ki", "real", (), "robust_pid.ki"),
    ("ua_law", "enum", (), "ua.law"),
    ("ua_saturate", "bool", (), "ua.saturate"),
    ("ua_k", "real", (), "ua.k"),
    ("ua_g", "real", (), "ua.g"),
    ("ua_a", "real", (4,), "ua.a"),
    ("ua_kD", "real", (), "ua.kD_prime"),
    ("ua_hybrid_eps", "real", (), "ua.hybrid_eps"),
    ("ua_K", "real", (2,), "ua.K_rate"),
    ("ua_den_min", "real", (), "ua.den_min"),
    ("ua_axis", "enum", (), "ua_axis"),
    ("fdir_enabled", "bool", (), "fdir.enabled"),
    ("fdir_threshold_Nm", "real", (), "fdir.r_thr_Nm"),
    ("fdir_filter_s", "real", (), "fdir.tau_f_s"),
    ("fdir_persist_steps", "int", (), "fdir.n_persist"),
    ("rd_enter_rad_s", "real", (), "rd_enter_rad_s"),
    ("rd_exit_rad_s", "real", (), "rd_exit_rad_s"),
    ("rd_dwell_us", "time", (), "rd_dwell_us"),
    ("rd_gain", "real", (), "rd_gain"),
    ("st_fallback_us", "time", (), "st_fallback_us"),
    ("mode_min_dwell_us", "time", (), "mode_min_dwell_us"),
    ("table_scrub_bytes", "int", (), "table_scrub_bytes"),
)


def _enum_value(name: str, v: Any) -> int:
    first, names = TABLE_ENUMS[name]
    if isinstance(v, str):
        for i, alts in enumerate(names):
            if v in alts.split(","):
                return first + i
    choices = ", ".join(a for alts in names for a in alts.split(","))
    raise ConfigError(f"fsw table '{name}': expected one of {choices}, got {v!r}")


def _enum_name(name: str, v: int) -> str:
    first, names = TABLE_ENUMS[name]
    if not first <= v < first + len(names):
        raise ConfigError(f"fsw table '{name}': value {v} has no name")
    return names[v - first].split(",")[0]


def _table_element(name: str, kind: str, v: Any) -> Any:
    if kind == "bool":
        if not isinstance(v, bool):
            raise ConfigError(f"fsw table '{name}': expected true or false, got {v!r}")
        return v
    if kind in ("int", "time"):
        if isinstance(v, bool) or not isinstance(v, int):
            raise ConfigError(f"fsw table '{name}': expected an integer{' [us]' if kind == 'time' else ''}, got {v!r}")
        return v
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise ConfigError(f"fsw table '{name}': expected a finite number, got {v!r}")
    return float(v)


def _table_value(name: str, kind: str, shape: tuple[int, ...], v: Any) -> Any:
    """A field of the TOML table as the FswParams value (scalar, or numpy array of the shape)."""
    if kind == "enum":
        return _enum_value(name, v)
    if not shape:
        return _table_element(name, kind, v)
    rows = shape[0]
    if not isinstance(v, list) or len(v) != rows:
        raise ConfigError(f"fsw table '{name}': expected {rows} {'rows' if len(shape) == 2 else 'values'}, got {v!r}")
    if len(shape) == 2:
        if not all(isinstance(r, list) and len(r) == shape[1] for r in v):
            raise ConfigError(f"fsw table '{name}': expected {rows} rows of {shape[1]}, got {v!r}")
        flat = [_table_element(name, kind, x) for r in v for x in r]
    else:
        flat = [_table_element(name, kind, x) for x in v]
    dtype = np.float64 if kind == "real" else np.int64
    return np.asarray(flat, dtype=dtype).reshape(shape)


def _attr_owner(p: FswParams, path: str) -> tuple[Any, str]:
    owner: Any = p
    *parents, attr = path.split(".")
    for a in parents:
        owner = getattr(owner, a)
    return owner, attr


def load_table(path_or_dict: Any) -> dict[str, Any]:
    """The [table] of a resolved FSW table: a path to fsw_table.toml, its parsed document, or the [table] itself."""
    if isinstance(path_or_dict, Mapping):
        doc: Mapping[str, Any] = path_or_dict
    else:
        with open(path_or_dict, "rb") as f:
            doc = tomllib.load(f)
    t = doc.get("table", doc)
    if not isinstance(t, Mapping):
        raise ConfigError("fsw table: [table] is not a table")
    return dict(t)


def params_from_table(path_or_dict: Any) -> FswParams:
    """FswParams of a resolved FSW table (fsw_table.toml, its document or its [table]), in the table's stored
    units: every field of the registry must be there, with its type and shape (matrices as rows, enums by
    name, TIME in integer microseconds); an unknown field is refused too (the model would not implement it).
    Bounds and rules across fields are the flight core's (a table it refuses never runs)."""
    t = load_table(path_or_dict)
    known = {f[0] for f in TABLE_FIELDS}
    missing = [f[0] for f in TABLE_FIELDS if f[0] not in t]
    unknown = sorted(set(t) - known)
    if missing:
        raise ConfigError(f"fsw table: missing field(s) {', '.join(missing)}")
    if unknown:
        raise ConfigError(f"fsw table: field(s) {', '.join(unknown)} unknown to the reference model (reference/fsw.py "
                          "TABLE_FIELDS): it would not model them")
    p = FswParams()
    for name, kind, shape, attr in TABLE_FIELDS:
        owner, a = _attr_owner(p, attr)
        setattr(owner, a, _table_value(name, kind, shape, t[name]))
    if not 1 <= p.n_wheels <= WHEELS_MAX:
        raise ConfigError(f"fsw table 'n_wheels': 1..{WHEELS_MAX}, got {p.n_wheels}")
    p.wheel_enabled = np.asarray(p.wheel_enabled, dtype=np.int64)
    return p


def table_from_params(p: FswParams) -> dict[str, Any]:
    """The [table] of FswParams as tomllib reads fsw_table.toml (inverse of params_from_table)."""
    out: dict[str, Any] = {}
    for name, kind, shape, attr in TABLE_FIELDS:
        owner, a = _attr_owner(p, attr)
        v: Any = p.P0 if attr == "P0_diag" else getattr(owner, a)
        if kind == "enum":
            out[name] = _enum_name(name, int(v))
        elif not shape:
            out[name] = bool(v) if kind == "bool" else (int(v) if kind in ("int", "time") else float(v))
        else:
            arr = np.asarray(v).reshape(shape)
            conv: Any = bool if kind == "bool" else (int if kind in ("int", "time") else float)
            out[name] = [[conv(x) for x in r] for r in arr] if len(shape) == 2 else [conv(x) for x in arr]
    return out


TableSource = Union[Mapping[str, Any], str, "os.PathLike[str]", None]


def params_of(config: TableSource) -> FswParams:
    """FswParams of a resolved table: the fsw_table.toml document or its [table] (a mapping), the path of the
    file, or None for the UYS-1 default table (table_from_params(FswParams()))."""
    if config is None:
        return FswParams()
    if isinstance(config, (Mapping, str, os.PathLike)):
        return params_from_table(config)
    raise TypeError(f"FSW table: expected a mapping, a path to fsw_table.toml or None, got {type(config).__name__}")


def table_with(**fields: Any) -> dict[str, Any]:
    """The UYS-1 default table (the [table] of fsw_table.toml as tomllib reads it) with some fields replaced, in
    the file's form (enums by name, flags true/false, matrices as rows): table_with(estimator="raw", kd=3.0).
    A name that is not a table field is a ConfigError (a typo would otherwise leave the default in place)."""
    t = table_from_params(FswParams())
    unknown = sorted(set(fields) - set(t))
    if unknown:
        raise ConfigError(f"table_with: {', '.join(unknown)} not a table field (reference/fsw.py TABLE_FIELDS)")
    t.update(fields)
    return t


# ----------------------------------------------------------------------------------------------------
# EKF [001 2.31-2.41]


def _spd_ok(s: Array, min_pivot: float) -> bool:
    """True when the symmetric s is positive definite with every Cholesky pivot (L_ii^2) above min_pivot."""
    try:
        low = np.linalg.cholesky(s)
    except np.linalg.LinAlgError:
        return False
    return bool(np.all(np.diag(low) ** 2 > min_pivot))


def _aligned(y: Array, q: Array) -> Array:
    """q and -q are the same attitude: the sign of y closest to q."""
    return -y if float(np.dot(y, q)) < 0.0 else y


@dataclass
class EkfResult:
    q: Array
    P_diag: Array
    nis: float = 0.0
    gated: bool = False     # the sample went through the gate: nis is its NIS (3 dof tangent, 4 literal)
    nis_scale: float = 0.0  # 1/sqrt(smallest eigenvalue of the gate's S): |d nis| <= 2 sqrt(nis) nis_scale |d nu|
    updated: bool = False
    rejected: bool = False
    reinitialized: bool = False
    diverged: bool = False


class ReferenceEkf:
    """The thesis EKF, state q_BN (4), in the tangent (default) or the literal form (docs/ekf.md)."""

    def __init__(self, p: FswParams) -> None:
        self.p = p
        self.q = quat.identity()
        self.P = np.zeros((4, 4))
        self.initialized = False
        self.consecutive_rejects = 0
        self.reject_count = 0
        self.reinit_count = 0
        self.update_count = 0

    def reset(self) -> None:
        """Back to "waiting for a sample"; cumulative counters are kept."""
        self.q = quat.identity()
        self.P = np.zeros((4, 4))
        self.initialized = False
        self.consecutive_rejects = 0

    def _normalize(self, q: Array) -> bool:
        """q <- q/|q|; tangent form: P <- N P N^T with N = (I - q' q'^T)/|q| (Jacobian of q/|q|)."""
        n = float(np.linalg.norm(q))
        if not math.isfinite(n) or n < EKF_MIN_NORM:
            return False
        qn = q / n
        if qn[3] < 0.0:
            qn = -qn  # the state keeps q4 >= 0 (adcs_ekf.h); P is unchanged (it depends on q q^T only)
        self.q = qn
        if self.p.tangent:
            jac = (np.eye(4) - np.outer(qn, qn)) / n
            self.P = jac @ self.P @ jac.T
        self.P = 0.5 * (self.P + self.P.T)
        return True

    def _init_from(self, y: Array) -> None:
        self.P = np.diag(self.p.P0)
        self.consecutive_rejects = 0
        if self._normalize(y):
            self.initialized = True
        else:
            self.reset()

    def _fuse(self, y: Array) -> tuple[str, float, float | None]:
        """Gate, then K = P (P + R)^-1, q += K nu, Joseph P = (I-K) P (I-K)^T + K R K^T [2.39-2.41].
        Returns the verdict, the NIS and 1/sqrt(min eig) of the gate's S (None: the gate was not reached)."""
        R = np.diag(self.p.R_diag)
        min_pivot = float(np.min(self.p.R_diag)) * EKF_PIVOT_FRACTION
        y = _aligned(y, self.q)  # against the estimate being updated (the prediction)
        nu = y - self.q
        S = self.P + R
        if not _spd_ok(S, min_pivot):
            return "numeric", 0.0, None
        if self.p.tangent:
            T = quat.xi(self.q)
            St = T.T @ S @ T
            if not _spd_ok(St, min_pivot):
                return "numeric", 0.0, None
            nut = T.T @ nu
            nis = float(nut @ np.linalg.solve(St, nut))
            scale = 1.0 / math.sqrt(float(np.min(np.linalg.eigvalsh(St))))
        else:
            nis = float(nu @ np.linalg.solve(S, nu))
            scale = 1.0 / math.sqrt(float(np.min(np.linalg.eigvalsh(S))))
        if not math.isfinite(nis) or nis > self.p.gate_nis:
            return "gated", nis, scale
        K = np.linalg.solve(S, self.P).T  # P S^-1 (S, P symmetric)
        q = self.q + K @ nu
        IK = np.eye(4) - K
        self.P = IK @ self.P @ IK.T + K @ R @ K.T
        return ("fused" if self._normalize(q) else "numeric"), nis, scale

    def step(self, w: Array, y: Array, meas_new: bool) -> EkfResult:
        res = EkfResult(q=self.q, P_diag=np.diag(self.P).copy())
        if not self.initialized:
            if meas_new:
                self._init_from(_aligned(y, self.q))  # to identity: the first estimate has q4 >= 0
                res.reinitialized = self.initialized
        else:
            F = quat.transition(w, self.p.dt_s)
            ok = True
            q_pred = F @ self.q
            self.P = F @ self.P @ F.T + np.diag(self.p.Q_diag)
            if not self._normalize(q_pred):
                ok = False
            elif meas_new:
                verdict, res.nis, scale = self._fuse(y)
                res.gated, res.nis_scale = scale is not None, (scale or 0.0)
                if verdict == "fused":
                    self.consecutive_rejects = 0
                    self.update_count += 1
                    res.updated = True
                elif verdict == "gated":
                    res.rejected = True
                    self.reject_count += 1
                    self.consecutive_rejects += 1
                    if self.consecutive_rejects >= self.p.max_consecutive_rejects:
                        self._init_from(_aligned(y, self.q))
                        self.reinit_count += 1
                        res.reinitialized = True
                else:
                    self._init_from(_aligned(y, self.q))
                    self.reinit_count += 1
                    res.reinitialized = True
                    res.diverged = True
            valid = bool(np.all(np.isfinite(self.q)) and np.all(np.isfinite(self.P)) and np.all(np.diag(self.P) >= 0))
            if not ok or not valid:
                res.diverged = True
                self.reset()
                self.reinit_count += 1
        res.q = self.q.copy()
        res.P_diag = np.diag(self.P).copy()
        return res


# ----------------------------------------------------------------------------------------------------
# PD-empirical [001 3.7-3.10] and wheels (adcs_wheels.h)


def pd_torque(p: FswParams, q_est: Array, w_est: Array) -> dict[str, Any]:
    """tau_i = 2 kp J_i q_e,i q_e,4 + kd J_i w_e,i with q_e = q_est^-1 (x) q_ref, w_e = w_ref - w_est."""
    q_e = quat.error(q_est, p.q_ref)
    w_e = p.w_ref - w_est
    tau = p.kp * p.J_diag * quat.small_angle(q_e) + p.kd * p.J_diag * w_e
    return {"q_err": q_e, "err_B": quat.small_angle(q_e), "err_angle": quat.angle(q_e), "torque_B": tau}


def wheel_bounds(tmax: Array, hmax: Array, h: Array, dt: float) -> tuple[Array, Array]:
    """Per-wheel torque bounds of one period: lo = min(0, max(-tmax, (-hmax - h)/dt)),
    hi = max(0, min(tmax, (hmax - h)/dt)) (a wheel beyond its momentum limit may only move back)."""
    lo = np.minimum(0.0, np.maximum(-tmax, (-hmax - h) / dt))
    hi = np.maximum(0.0, np.minimum(tmax, (hmax - h) / dt))
    return lo, hi


def null_vector(A: Array) -> Array:
    """Unit null vector of a 3 x 4 matrix of rank 3: the signed 3 x 3 minors (exact zeros where a minor is
    zero), normalised, sign fixed so that its largest-magnitude element (the first of equals) is positive. The
    "scale" result does not depend on the sign: it only makes the vector unique."""
    n = np.array([(-1.0) ** j * float(np.linalg.det(np.delete(A, j, axis=1))) for j in range(A.shape[1])])
    n = n / np.linalg.norm(n)
    return -n if n[int(np.argmax(np.abs(n)))] < 0.0 else n


def _alpha_interval(s: float, tau0: Array, nv: Array, lo: Array, hi: Array) -> tuple[float, float, float]:
    """Interval [a_lo, a_hi] of alpha with lo_j <= s tau0_j + alpha nv_j <= hi_j for every j, and the signed
    feasibility gap (>= 0: feasible; its size is how far rounding is from flipping the decision) [N m]."""
    a_lo, a_hi, gap = -math.inf, math.inf, math.inf
    for t0, n, l, h in zip(tau0, nv, lo, hi):
        c = s * float(t0)
        if n > 0.0:
            a_lo, a_hi = max(a_lo, (l - c) / n), min(a_hi, (h - c) / n)
        elif n < 0.0:
            a_lo, a_hi = max(a_lo, (h - c) / n), min(a_hi, (l - c) / n)
        else:
            gap = min(gap, c - l, h - c)  # alpha does not move this wheel
    if a_lo > -math.inf and a_hi < math.inf:
        gap = min(gap, (a_hi - a_lo) * float(np.min(np.abs(nv[nv != 0.0]))))
    return a_lo, a_hi, gap


def scale_allocation(tau0: Array, lo: Array, hi: Array, nv: Array | None) -> dict[str, Any]:
    """wheel_limit = "scale": the motor torques closest in direction to tau0 (the minimum-norm allocation) within
    [lo, hi] per wheel (docs/reference-model.md; the flight core implements the same):
      - every tau0_j within its bounds: tau = tau0;
      - a one-dimensional null space nv (4 enabled wheels spanning 3-D): the largest s in [0, 1] for which some
        alpha keeps s tau0 + alpha nv within the bounds (s = 1 checked first, else 24 bisection steps on [0, 1]
        with s_lo feasible, s = s_lo), alpha the feasible value closest to 0; tau = s tau0 + alpha nv;
      - otherwise: s = min over the violating wheels of hi_j / tau0_j or lo_j / tau0_j; tau = s tau0.
    Returns tau, s, alpha and `margin`: the smallest |feasibility gap| of the decisions taken [N m]."""
    tau0 = np.asarray(tau0, dtype=np.float64)
    out: dict[str, Any] = {"torque": tau0.copy(), "s": 1.0, "alpha": 0.0, "margin": math.inf, "null_space": False}
    if bool(np.all((lo <= tau0) & (tau0 <= hi))):
        return out
    if nv is not None:
        out["null_space"] = True
        a_lo, a_hi, gap = _alpha_interval(1.0, tau0, nv, lo, hi)
        margin = abs(gap)
        if gap >= 0.0 and a_lo <= a_hi:
            s = 1.0
        else:
            s_lo, s_hi = 0.0, 1.0
            for _ in range(SCALE_BISECTIONS):
                mid = 0.5 * (s_lo + s_hi)
                m_lo, m_hi, g = _alpha_interval(mid, tau0, nv, lo, hi)
                margin = min(margin, abs(g))
                if g >= 0.0 and m_lo <= m_hi:
                    s_lo = mid
                else:
                    s_hi = mid
            s = s_lo
            a_lo, a_hi, _ = _alpha_interval(s, tau0, nv, lo, hi)
        alpha = min(max(0.0, a_lo), a_hi)
        out.update(torque=s * tau0 + alpha * nv, s=s, alpha=alpha, margin=margin)
        return out
    s = 1.0
    for t0, l, h in zip(tau0, lo, hi):
        if t0 > h:
            s = min(s, h / t0)
        elif t0 < l:
            s = min(s, l / t0)
    out.update(torque=s * tau0, s=s)
    return out


def wheel_torques(p: FswParams, u: Array, h: Array, failed: NDArray[np.bool_] | None = None) -> dict[str, Any]:
    """Body torque u -> motor torques: tau0 = -W u (u = -A tau; W = pinv(A), damped least squares when the
    enabled axes do not span 3-D), then the per-wheel limits (torque_max_j, h_max_j) of the table's wheel_limit:
      clip:  each wheel clipped to +-torque_max_j, then what would take |h + tau dt| past h_max_j refused (a
             wheel beyond may only move back);
      scale: scale_allocation (the direction of the torque kept).
    Counters (both modes): `clipped` = wheels with |tau0_j| > torque_max_j; `momentum_limited` = wheels whose
    binding bound was the momentum room, not the torque limit. Excluded wheels (configuration, or declared
    failed by FDIR: never commanded): 0."""
    en = np.array([1 if (j < p.n_wheels and p.wheel_enabled[j] and (failed is None or not failed[j])) else 0
                   for j in range(WHEELS_MAX)])
    tau_out = np.zeros(WHEELS_MAX)
    out: dict[str, Any] = {"enabled": en, "clipped": 0, "momentum_limited": 0, "rank_deficient": False,
                           "clip_margin": math.inf, "momentum_margin": math.inf, "scale_margin": math.inf,
                           "scale": 1.0}
    idx = np.flatnonzero(en)
    if idx.size == 0:
        out["torque"] = tau_out
        out["achieved_B"] = np.zeros(3)
        return out
    A = p.axes_B[idx].T  # 3 x n_enabled
    gram = A @ A.T
    if float(np.min(np.linalg.eigvalsh(gram))) > WHEELS_GRAM_MIN:
        tau0 = -(np.linalg.pinv(A) @ u)
    else:
        out["rank_deficient"] = True
        n = idx.size
        tau0 = -np.linalg.solve(A.T @ A + WHEELS_DAMPING * np.eye(n), A.T @ u)
    tmax, hmax, dt = p.wheel_torque_max_Nm[idx], p.wheel_h_max_Nms[idx], p.dt_s
    hj = np.asarray(h, dtype=np.float64)[idx]
    lo, hi = wheel_bounds(tmax, hmax, hj, dt)
    tau = np.empty(idx.size)
    for k in range(idx.size):
        t0, tm = float(tau0[k]), float(tmax[k])
        t = min(max(t0, -tm), tm) if math.isfinite(t0) else 0.0  # clip (a non-finite request: 0, counted)
        out["clip_margin"] = min(out["clip_margin"], abs(abs(t0) - tm) / tm)
        if t != t0:
            out["clipped"] += 1
        if t > 0.0:
            room = max((float(hmax[k]) - float(hj[k])) / dt, 0.0)
            tl = min(t, room)
        elif t < 0.0:
            room = min((-float(hmax[k]) - float(hj[k])) / dt, 0.0)
            tl = max(t, room)
        else:
            room, tl = math.inf, t
        if t != 0.0:
            out["momentum_margin"] = min(out["momentum_margin"], abs(abs(t) - abs(room)) / tm)
        if tl != t:  # the momentum room binds (tighter than the torque limit): the same count in both modes
            out["momentum_limited"] += 1
        tau[k] = tl
    if p.wheel_limit == WHEEL_LIMIT_SCALE:
        nv = null_vector(A) if (idx.size == 4 and not out["rank_deficient"]) else None
        sc = scale_allocation(np.where(np.isfinite(tau0), tau0, 0.0), lo, hi, nv)
        tau = sc["torque"]
        out["scale"] = sc["s"]
        out["scale_margin"] = sc["margin"] / float(np.min(tmax))
    tau_out[idx] = tau
    out["torque"] = tau_out
    out["achieved_B"] = -(p.axes_B.T @ tau_out)
    return out


# ----------------------------------------------------------------------------------------------------
# The step


class ReferenceFsw:
    """One FSW cycle at a time: validate inputs -> FDIR -> estimate -> mode -> control -> wheel limits.

    `config` is the resolved FSW table the core runs with: the fsw_table.toml document (a mapping: the file
    parsed, or its [table]), the path of the file (params_from_table), or None for the UYS-1 default table.
    table_with(**fields) builds a default table with some fields changed (tests).

    step(st, tach, forced=None): with `forced`, each block is driven by the recorded output of the block
    upstream of it instead of the model's own (compare.py): "q_err", "w_est" -> the control law,
    "torque_body" -> the wheel allocation, "wheel_cmd_prev" (the recorded command of the previous step) ->
    the FDIR residual and the dead-reckoned rate. The model's own q_err / w_est / torques are still what
    it reports, so every block is compared on identical inputs and the chain as a whole is still checked.
    """

    def __init__(self, config: TableSource = None) -> None:
        self.p = params_of(config)
        p = self.p
        self.ekf = ReferenceEkf(p)
        self.mode = MODE_STANDBY
        self.mode_reason = REASON_INIT
        self.mode_since_us = 0
        self.mode_transitions = 0
        self.rd_low = False
        self.rd_low_since_us = 0
        self.active_ctrl = CTRL_NONE
        self.step_count = 0
        self.last_utime: int | None = None          # step time of the last step run (None: none yet)
        self.refused_times: list[int] = []          # refused step times in a row that follow like steps
        self.last_seen_sample: int | None = None    # tag of the last sample judged (a future tag is not)
        self.last_accepted_sample: int | None = None  # freshness reference: tag of the last accepted sample
        self.order_from_accepted = False            # the order rule applies (False after a new time base)
        self.q_meas = quat.identity()
        self.w_meas = np.zeros(3)
        self.h = np.zeros(WHEELS_MAX)
        self.input_reject = np.zeros(REJECT_SLOTS, dtype=np.int64)
        self.torque_clip_count = 0
        self.momentum_limit_count = 0
        self.J = np.asarray(p.J_B, dtype=np.float64).copy()  # full inertia: MEKF, rate damping, dead reckoning
        self.J_inv = np.linalg.inv(self.J)
        self.robust = laws.RobustLaw(p.u_max, p.dt_s)
        self.ua = laws.UaLaw(p.ua, p.J_diag, p.u_max, p.dt_s)  # its diagonal (docs/controllers.md)
        self.rd_sat_count = 0
        self.fdir = fd.Fdir(p.fdir, p.dt_s, WHEELS_MAX)
        self.ua_axis = self._geometry_axis()
        self.w_dr = np.zeros(3)
        self.u_prev = np.zeros(3)
        self.mekf = mk.ReferenceMekf(p.mekf, self.J, p.dt_s, p.gyro)
        self.w_gyro = np.zeros(3)

    def _gyro(self, g: dict[str, Any] | None, faults: list[int]) -> bool:
        """Gyro sample when installed: status, finite, |w_i| <= w_meas_max; else the last good rate is held."""
        if not self.p.gyro:
            return False
        status = GYRO_STATUS_VALID if g is not None else 1
        w = np.asarray(g["w_BN_B"], dtype=np.float64) if g is not None else np.zeros(3)
        if g is not None:
            status = int(g["status"])
        if status != GYRO_STATUS_VALID:
            self._reject(REJECT_STATUS, FAULT_GYRO_INVALID, faults)
        elif not np.all(np.isfinite(w)):
            self._reject(REJECT_NONFINITE, FAULT_GYRO_INVALID, faults)
        elif np.any(np.abs(w) > self.p.w_meas_max_rad_s):
            self._reject(REJECT_RANGE, FAULT_GYRO_INVALID, faults)
        else:
            self.w_gyro = w.copy()
            return True
        return False

    def _geometry_axis(self) -> int:
        usable = np.array([j < self.p.n_wheels and bool(self.p.wheel_enabled[j]) and not self.fdir.failed[j]
                           for j in range(WHEELS_MAX)])
        return fd.unactuated_axis(self.p.axes_B, usable)

    # -- inputs ---------------------------------------------------------------------------------------
    def _reject(self, why: int, fault: int, faults: list[int]) -> None:
        self.input_reject[why] += 1
        faults[0] |= fault

    def _star_tracker(self, st: dict[str, Any], utime: int, faults: list[int], margins: dict[str, float]) -> bool:
        """The sample of this step (docs/icd.md "Time checks of a star-tracker sample"): True when accepted.

        A re-sent copy (tag of the last judged or of the last accepted sample) is no new sample. A new one is
        judged by its age at the step time (future, before the last accepted, older than st_outage), then by
        its content; only an accepted one changes q_meas / w_meas and the freshness reference."""
        tag = int(st["sample_utime"])
        judged = self.last_seen_sample is not None and tag == self.last_seen_sample
        resent = self.order_from_accepted and tag == self.last_accepted_sample
        if judged or resent:
            return False
        age = time_diff_us(utime, tag)
        if age < 0:  # later than the step time: rejected and forgotten, judged again when re-sent in time
            self._reject(REJECT_FUTURE, FAULT_ST_INVALID, faults)
            return False
        self.last_seen_sample = tag  # judged: a re-sent copy of it is not counted again
        if self.order_from_accepted and self.last_accepted_sample is not None and tag < self.last_accepted_sample:
            self._reject(REJECT_NONMONOTONIC, FAULT_ST_INVALID, faults)
            return False
        if age > self.p.st_outage_us:  # an outage on arrival
            self._reject(REJECT_STALE, FAULT_ST_INVALID, faults)
            return False
        q = np.asarray(st["q_BN"], dtype=np.float64)
        w = np.asarray(st["w_BN_B"], dtype=np.float64)
        why: int | None = None
        if int(st["status"]) != ST_STATUS_VALID:
            why = REJECT_STATUS
        elif not (np.all(np.isfinite(q)) and np.all(np.isfinite(w))):
            why = REJECT_NONFINITE
        else:
            dev = abs(float(np.linalg.norm(q)) - 1.0)
            margins["q_unit"] = abs(dev - self.p.q_unit_tol) / self.p.q_unit_tol
            margins["w_range"] = float(np.min(np.abs(np.abs(w) - self.p.w_meas_max_rad_s))) / self.p.w_meas_max_rad_s
            if dev > self.p.q_unit_tol:
                why = REJECT_NOT_UNIT
            elif bool(np.any(np.abs(w) > self.p.w_meas_max_rad_s)):
                why = REJECT_RANGE
        if why is not None:
            self._reject(why, FAULT_ST_INVALID, faults)
            return False
        q = q / np.linalg.norm(q)
        if age > 0:  # attitude of the tag carried to the step time with the measured rate: q (x) exp(w age / 2)
            q = quat.mul(q, quat.rotation(w, age / 1.0e6))
            q = q / np.linalg.norm(q)
        self.q_meas = q
        self.w_meas = w.copy()  # the rate is held as measured
        self.last_accepted_sample = tag
        self.order_from_accepted = True
        return True

    def _step_time(self, utime: int, faults: list[int]) -> bool:
        """The step-time rule (docs/icd.md): True when the step runs at utime.

        It runs when utime is 1 us .. st_outage_us after the last step run (the first always runs); else it is
        refused, STALE when not later, FUTURE when too far ahead. RESYNC_STEPS refused step times in a row, each
        1 us .. st_outage_us after the refused one before, are a clock that was set: the last of them runs as
        the new time base, the time marks keeping their distance to the last step run."""
        lim = self.p.st_outage_us
        if self.last_utime is None or 1 <= time_diff_us(utime, self.last_utime) <= lim:
            self.last_utime = utime
            self.refused_times = []
            return True
        chain = self.refused_times
        follows = bool(chain) and 1 <= time_diff_us(utime, chain[-1]) <= lim
        self.refused_times = chain + [utime] if follows else [utime]
        if len(self.refused_times) < RESYNC_STEPS:
            why = REJECT_FUTURE if time_diff_us(utime, self.last_utime) > 0 else REJECT_STALE
            self._reject(why, FAULT_ST_INVALID, faults)
            return False

        def carried(mark: int) -> int:  # same distance before utime as it was before the last step run
            return time_diff_us(utime, time_diff_us(self.last_utime, mark))

        if self.last_accepted_sample is not None:
            self.last_accepted_sample = carried(self.last_accepted_sample)
        self.mode_since_us = carried(self.mode_since_us)
        self.rd_low_since_us = carried(self.rd_low_since_us)
        self.last_seen_sample = None  # the next sample is judged in the new time base, without the order rule
        self.order_from_accepted = False
        self.last_utime = utime
        self.refused_times = []
        return True

    def _tach(self, tach: dict[str, Any], faults: list[int], margins: dict[str, float]) -> NDArray[np.bool_]:
        n_msg = int(tach.get("n_wheels", WHEELS_MAX))
        valid = np.zeros(WHEELS_MAX, dtype=bool)
        for j in range(self.p.n_wheels):
            present = j < n_msg
            status = int(tach["status"][j]) if present else 1
            h = float(tach["h_Nms"][j]) if present else 0.0
            if status != TACH_STATUS_OK:
                self._reject(REJECT_STATUS, FAULT_TACH_INVALID, faults)
            elif not math.isfinite(h):
                self._reject(REJECT_NONFINITE, FAULT_TACH_INVALID, faults)
            else:
                margins["h_range"] = min(margins.get("h_range", math.inf),
                                         abs(abs(h) - self.p.h_meas_max_Nms) / self.p.h_meas_max_Nms)
                if abs(h) > self.p.h_meas_max_Nms:
                    self._reject(REJECT_RANGE, FAULT_TACH_INVALID, faults)
                else:
                    self.h[j] = h
                    valid[j] = True
        return valid

    # -- mode manager (docs/controllers.md "Mode transitions") ---------------------------------------
    def _set_mode(self, mode: int, why: int, t: int, force: bool) -> None:
        if mode == self.mode and not force:
            return
        self.mode, self.mode_reason, self.mode_since_us = mode, why, t
        self.mode_transitions += 1
        self.rd_low, self.rd_low_since_us = False, t

    def _base_mode(self) -> int:
        if self.ua_axis == fd.AXIS_FULL:
            return MODE_POINTING
        return MODE_UNDERACTUATED if self.ua_axis >= 0 else MODE_RATE_DAMPING

    def _rate(self, w: Array) -> float:
        """|w| over the axes the wheels can still torque."""
        return float(np.sqrt(sum(float(w[i]) ** 2 for i in range(3) if i != self.ua_axis)))

    def _mode_update(self, t: int, est_ok: bool, newly_failed: int, w: Array, margins: dict[str, float]) -> None:
        p = self.p
        outage = (self.last_accepted_sample is not None
                  and time_diff_us(t, self.last_accepted_sample) > p.st_fallback_us)
        r = self._rate(w)
        margins["rate"] = min(abs(r - p.rd_enter_rad_s) / p.rd_enter_rad_s, abs(r - p.rd_exit_rad_s) / p.rd_exit_rad_s)
        base = self._base_mode()
        if not est_ok:
            self._set_mode(MODE_STANDBY, REASON_EST_LOST, t, False)
        elif self.mode == MODE_STANDBY:
            if r > p.rd_enter_rad_s:
                self._set_mode(MODE_RATE_DAMPING, REASON_RATE_HIGH, t, True)
            else:
                self._set_mode(base, REASON_EST_READY if base == MODE_POINTING else REASON_WHEEL_FAILED, t, True)
        elif self.mode != MODE_RATE_DAMPING:
            if newly_failed:
                self._set_mode(base, REASON_WHEEL_FAILED, t, True)
            elif outage:
                self._set_mode(MODE_RATE_DAMPING, REASON_ST_OUTAGE, t, True)
            elif r > p.rd_enter_rad_s:
                self._set_mode(MODE_RATE_DAMPING, REASON_RATE_HIGH, t, True)
        elif outage:
            if self.mode_reason != REASON_ST_OUTAGE:
                self._set_mode(MODE_RATE_DAMPING, REASON_ST_OUTAGE, t, True)
        elif self.mode_reason == REASON_ST_OUTAGE:
            if time_diff_us(t, self.mode_since_us) >= p.mode_min_dwell_us:
                self._set_mode(base, REASON_ST_RECOVERED, t, True)
        else:
            if newly_failed:
                self._set_mode(MODE_RATE_DAMPING, REASON_WHEEL_FAILED, t, True)
            if not r < p.rd_exit_rad_s:
                self.rd_low = False
            elif not self.rd_low:
                self.rd_low, self.rd_low_since_us = True, t
            elif time_diff_us(t, self.rd_low_since_us) >= p.rd_dwell_us and base != MODE_RATE_DAMPING:
                self._set_mode(base, REASON_RATE_LOW, t, True)

    # -- control --------------------------------------------------------------------------------------
    def _law(self, q_err: Array, w_est: Array, margins: dict[str, float]) -> tuple[int, laws.LawOut]:
        p = self.p
        axis = self.ua_axis
        if self.mode == MODE_POINTING:
            law, axis = p.controller, p.ua_axis
        elif self.mode == MODE_UNDERACTUATED:
            law = CTRL_UNDERACTUATED
        elif self.mode == MODE_RATE_DAMPING:
            law = CTRL_RATE_DAMPING
        else:
            law = CTRL_NONE
        if law != self.active_ctrl:  # (re)selection: integrator, derivative memory and hybrid latch cleared
            self.robust.reset()
            self.ua.reset()
            self.active_ctrl = law
        w_e = w_est - p.w_ref
        if law == CTRL_PD_EMPIRICAL:
            out = laws.pd_empirical(p.kp, p.kd, p.J_diag, q_err, w_e)
        elif law in (CTRL_ROBUST_PD, CTRL_ROBUST_PID):
            gains = p.robust_pd if law == CTRL_ROBUST_PD else p.robust_pid
            out = self.robust.step(gains, q_err, w_e, AMBIGUOUS_REL)
        elif law == CTRL_UNDERACTUATED:
            out = self.ua.step(q_err, w_e, axis if axis >= 0 else 2)
            if p.ua.law == laws.UA_HYBRID and not self.ua.switched:
                margins["hybrid"] = laws.hybrid_margin(float(out.q_BR[3]), p.ua.hybrid_eps)
        elif law == CTRL_RATE_DAMPING:
            out = laws.rate_damping(p.rd_gain, self.J, w_est, p.u_max, self.ua_axis)
            if out.clamped:
                self.rd_sat_count += 1
        else:
            z = np.zeros(3)
            out = laws.LawOut(torque=z, u_unsat=z.copy(), u_mag=z.copy(), clamps=False)
        if out.clamps:
            with np.errstate(divide="ignore", invalid="ignore"):
                m = np.abs(np.abs(out.u_unsat) - p.u_max) / out.u_mag
            m = m[np.isfinite(m)]
            margins["ctrl_clamp"] = float(np.min(m)) if m.size else math.inf
        return law, out

    # -- outputs --------------------------------------------------------------------------------------
    def _blank(self, utime: int) -> dict[str, Any]:
        z3 = np.zeros(3)
        return {
            "utime": utime, "step": self.step_count, "mode": MODE_STANDBY,
            "controller": self.active_ctrl, "estimator": self.p.estimator, "est_initialized": 0,
            "q_BN_est": quat.identity(), "w_BN_B_est": z3.copy(), "n_state": 0,
            "P_diag": np.zeros(P_DIAG_MAX), "nis": 0.0, "nis_dof": 0, "nis_rejected": 0, "nis_scale": 0.0,
            "q_err": quat.identity(), "err_B_deg": z3.copy(),
            "err_angle_deg": 0.0, "torque_body_Nm": z3.copy(), "torque_wheel_Nm": np.zeros(WHEELS_MAX),
            "wheel_enabled": np.zeros(WHEELS_MAX, dtype=np.int64), "n_wheels": self.p.n_wheels,
            "fault_flags": 0, "margins": {}, "ua_kD": 0.0,
            "law_u_unsat": z3.copy(), "law_u_mag": z3.copy(), "law_u_doubt": z3.copy(), "law_clamps": False,
            "law_u_max": self.p.u_max,
        }

    def _counters(self, out: dict[str, Any]) -> None:
        out["torque_clip_count"] = self.torque_clip_count
        out["momentum_limit_count"] = self.momentum_limit_count
        est = self.mekf if self.p.estimator == EST_MEKF else self.ekf
        out["innov_reject_count"] = est.reject_count
        out["est_reinit_count"] = est.reinit_count
        out["input_reject_count"] = self.input_reject.copy()
        out["mode_reason"] = self.mode_reason
        out["mode_since_utime"] = self.mode_since_us
        out["mode_transition_count"] = self.mode_transitions
        out["ctrl_sat_count"] = self.robust.sat_count + self.ua.sat_count + self.rd_sat_count
        out["wheel_failed"] = self.fdir.failed.astype(np.int64)
        out["ua_axis"] = self.ua_axis if self.mode == MODE_UNDERACTUATED else -1
        out["controller"] = self.active_ctrl

    def step(self, st: dict[str, Any], tach: dict[str, Any], forced: dict[str, Any] | None = None,
             gyro: dict[str, Any] | None = None) -> dict[str, Any]:
        """One step from the star_tracker_t fields (utime, sample_utime, q_BN, w_BN_B, status), the
        wheel_tach_t fields (n_wheels, h_Nms, status) and, with gyro=1, the gyro_t fields (w_BN_B, status).
        Returns the fsw_telemetry_t / wheel_cmd_t outputs."""
        p = self.p
        forced = forced or {}
        utime = int(st["utime"])
        out = self._blank(utime)
        faults = [0]
        margins: dict[str, float] = {}
        if not self._step_time(utime, faults):
            out["mode"] = self.mode
            out["fault_flags"] = faults[0]
            self._counters(out)
            return out  # step not run: safe output, state unchanged, step counter not advanced

        meas_new = self._star_tracker(st, utime, faults, margins)
        tach_ok = self._tach(tach, faults, margins)
        gyro_ok = self._gyro(gyro, faults)
        if self.last_accepted_sample is not None and time_diff_us(utime, self.last_accepted_sample) > p.st_outage_us:
            faults[0] |= FAULT_ST_OUTAGE

        if "wheel_cmd_prev" in forced:  # the command the core really sent over the last period
            cmd = np.asarray(forced["wheel_cmd_prev"], dtype=np.float64)
            self.fdir.command(cmd)
            self.u_prev = -(p.axes_B.T @ cmd)
        newly, fmargin = self.fdir.step(p.n_wheels, self.h, tach_ok)
        margins["fdir"] = fmargin
        if newly:
            self.ua_axis = self._geometry_axis()
        # rate dead-reckoned from the last accepted sample with the torques the wheels were told to give
        self.w_dr = self.w_meas.copy() if meas_new else self.w_dr + p.dt_s * (self.J_inv @ self.u_prev)
        u_applied = self.u_prev.copy()
        self.u_prev = np.zeros(3)

        w_rate = self.w_gyro if p.gyro else self.w_meas
        out["w_BN_B_est"] = w_rate.copy()
        if p.estimator == EST_MEKF:
            h_B = p.axes_B[: p.n_wheels].T @ self.h[: p.n_wheels]
            r = self.mekf.step(u_applied, h_B, self.w_gyro if gyro_ok else None, self.q_meas, self.w_meas,
                               meas_new)
            if r.diverged:
                faults[0] |= FAULT_EST_DIVERGED
            if r.nis > 0.0:
                margins["gate"] = abs(r.nis - p.mekf.gate_nis) / p.mekf.gate_nis
            if r.gated:  # the NIS of the sample the gate saw: attitude and rate residual, 6 dof
                out["nis"], out["nis_dof"], out["nis_rejected"] = r.nis, 6, int(r.rejected)
                out["nis_scale"] = r.nis_scale
            out["q_BN_est"] = r.q
            out["n_state"] = 6
            out["P_diag"][:6] = r.P_diag
            if self.mekf.initialized:
                out["w_BN_B_est"] = r.w
            initialized = self.mekf.initialized
        elif p.estimator == EST_RAW:
            out["q_BN_est"] = self.q_meas.copy()
            initialized = self.last_accepted_sample is not None
        else:
            r = self.ekf.step(w_rate, self.q_meas, meas_new)
            if r.diverged:
                faults[0] |= FAULT_EST_DIVERGED
            if r.nis > 0.0:
                margins["gate"] = abs(r.nis - p.gate_nis) / p.gate_nis
            if r.gated:  # tangent form: the 3 tangent components of the innovation; literal form: all 4
                out["nis"], out["nis_dof"], out["nis_rejected"] = r.nis, (3 if p.tangent else 4), int(r.rejected)
                out["nis_scale"] = r.nis_scale
            out["q_BN_est"] = r.q
            out["n_state"] = 4
            out["P_diag"][:4] = r.P_diag
            initialized = self.ekf.initialized
        out["est_initialized"] = int(initialized)
        self._mode_update(utime, bool(initialized), newly, out["w_BN_B_est"], margins)
        if self.mode == MODE_RATE_DAMPING and self.mode_reason == REASON_ST_OUTAGE:
            out["w_BN_B_est"] = self.w_dr.copy()  # fallback: the last good rate, propagated with our torques

        q_err = quat.error(out["q_BN_est"], p.q_ref)
        out["q_err"] = q_err
        out["err_B_deg"] = quat.small_angle(q_err) * RAD2DEG
        out["err_angle_deg"] = quat.angle(q_err) * RAD2DEG
        q_in = np.asarray(forced.get("q_err", q_err), dtype=np.float64)
        w_in = np.asarray(forced.get("w_est", out["w_BN_B_est"]), dtype=np.float64)
        law, lo = self._law(q_in, w_in, margins)
        if law == CTRL_UNDERACTUATED:
            out["ua_kD"] = lo.kD
        if self.mode != MODE_STANDBY:
            out["torque_body_Nm"] = lo.torque
            out["law_u_unsat"], out["law_u_mag"], out["law_u_doubt"] = lo.u_unsat, lo.u_mag, lo.u_doubt
            out["law_clamps"] = lo.clamps
            u_w = np.asarray(forced.get("torque_body", lo.torque), dtype=np.float64)
            wh = wheel_torques(p, u_w, self.h, self.fdir.failed)
            out["torque_wheel_Nm"] = wh["torque"]
            out["wheel_enabled"] = wh["enabled"]
            self.torque_clip_count += wh["clipped"]
            self.momentum_limit_count += wh["momentum_limited"]
            margins["torque_clip"] = wh["clip_margin"]
            margins["momentum"] = wh["momentum_margin"]
            if p.wheel_limit == WHEEL_LIMIT_SCALE:
                margins["wheel_scale"] = wh["scale_margin"]
            self.u_prev = wh["achieved_B"]
            if wh["clipped"]:
                faults[0] |= FAULT_TORQUE_SAT
            if wh["momentum_limited"]:
                faults[0] |= FAULT_MOMENTUM_SAT

        finite = all(bool(np.all(np.isfinite(np.asarray(out[k], dtype=np.float64)))) for k in (
            "q_BN_est", "w_BN_B_est", "q_err", "err_B_deg", "err_angle_deg", "torque_body_Nm", "P_diag",
            "torque_wheel_Nm", "nis"))
        if not finite:  # never emit NaN/Inf: safe output, estimator reset
            self.ekf.reset()
            self.mekf.reset()
            self._set_mode(MODE_STANDBY, REASON_NUMERIC, utime, False)
            self.u_prev = np.zeros(3)
            self.w_dr = np.zeros(3)
            out = self._blank(utime)
            faults[0] |= FAULT_EST_DIVERGED
        self.fdir.command(out["torque_wheel_Nm"])
        out["mode"] = self.mode
        if bool(np.any(self.fdir.failed)):
            faults[0] |= FAULT_WHEEL_FAILED
        out["fault_flags"] = faults[0]
        out["margins"] = margins
        self._counters(out)
        self.step_count += 1
        return out
