"""Closed-loop metrics computed from time series (no knowledge of where the series came from).

Conventions: time in seconds, errors in degrees, arrays of shape (N,) or (N, k) for k axes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _as_2d(x: ArrayLike) -> NDArray[np.float64]:
    a = np.asarray(x, dtype=float)
    return a[:, None] if a.ndim == 1 else a


def settling_time(t: ArrayLike, err: ArrayLike, band: ArrayLike) -> float:
    """Time after which |err| stays within band for good (the last exit from the band), in seconds.

    ``band`` is a scalar or one value per column of ``err``. A sample with any axis outside its band (or
    not finite) counts as outside. Returns ``t[0]`` when the signal never leaves the band and ``inf`` when
    it is outside the band at the last sample (not settled within the record).
    """
    tt = np.asarray(t, dtype=float)
    e = _as_2d(err)
    if tt.ndim != 1 or e.shape[0] != tt.shape[0] or tt.size == 0:
        raise ValueError(f"t has {tt.shape}, err has {e.shape}: need matching non-empty first dimensions")
    b = np.broadcast_to(np.asarray(band, dtype=float), (e.shape[1],))
    if np.any(~np.isfinite(b)) or np.any(b <= 0):
        raise ValueError(f"band must be positive and finite, got {band}")
    outside = np.any(~(np.abs(e) <= b), axis=1)  # NaN counts as outside
    if not outside.any():
        return float(tt[0])
    last = int(np.flatnonzero(outside)[-1])
    if last == tt.size - 1:
        return float("inf")
    return float(tt[last + 1])


def band_max(t: ArrayLike, err: ArrayLike, t_start: float, t_end: float | None = None) -> NDArray[np.float64]:
    """Steady-state band: max |err| per axis over t_start <= t <= t_end (t_end None: to the end)."""
    tt = np.asarray(t, dtype=float)
    e = _as_2d(err)
    hi = np.inf if t_end is None else t_end
    sel = (tt >= t_start) & (tt <= hi)
    if not sel.any():
        raise ValueError(f"no samples in window [{t_start}, {t_end}] (record spans {tt[0]}..{tt[-1]} s)")
    return np.max(np.abs(e[sel]), axis=0)


def time_fraction(mask: ArrayLike) -> float:
    """Fraction of samples where mask is true (e.g. time in torque saturation)."""
    m = np.asarray(mask, dtype=bool)
    return float(m.mean()) if m.size else 0.0


def wheel_power_W(torque_Nm: ArrayLike, speed_rad_s: ArrayLike) -> NDArray[np.float64]:
    """Mechanical wheel power sum_i |tau_i w_i| per sample [W] (an estimate: no motor losses)."""
    tau = _as_2d(torque_Nm)
    w = _as_2d(speed_rad_s)
    if tau.shape != w.shape:
        raise ValueError(f"torque {tau.shape} and speed {w.shape} differ in shape")
    return np.sum(np.abs(tau * w), axis=1)
