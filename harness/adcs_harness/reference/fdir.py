"""Wheel failure detection (docs/controllers.md "FDIR", adcs_fdir.h) and the unactuated-axis geometry.

Per wheel: residual r = (h_k - h_{k-1})/dt - tau_{k-1} (momentum rate from the tachometer minus the command
held over the last period), first-order low-pass rf += alpha (r - rf) with alpha = dt/(tau_f + dt) on the
signed residual, up/down persistence counter, failure (latched) at n_persist counts. A wheel without a
valid tach sample this step (or without one the step before) is not updated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

AXIS_FULL = -1   # the remaining wheels still span 3-D
AXIS_NONE = -2   # no single body axis is lost (fewer than 2 independent wheels, or a skewed plane)


@dataclass
class FdirParams:
    enabled: bool = True
    r_thr_Nm: float = 1.0e-3
    tau_f_s: float = 0.1
    n_persist: int = 50


class Fdir:
    def __init__(self, p: FdirParams, dt: float, n_max: int) -> None:
        self.p = p
        self.dt = dt
        self.h_prev = np.zeros(n_max)
        self.tau_prev = np.zeros(n_max)
        self.have_prev = np.zeros(n_max, dtype=bool)
        self.r_f = np.zeros(n_max)
        self.count = np.zeros(n_max, dtype=np.int64)
        self.failed = np.zeros(n_max, dtype=bool)

    def step(self, n_wheels: int, h: Array, h_valid: NDArray[np.bool_]) -> tuple[int, float]:
        """Returns (wheels newly failed, smallest relative margin of |rf| to the threshold this step)."""
        alpha = self.dt / (self.p.tau_f_s + self.dt)
        newly, margin = 0, math.inf
        for j in range(len(self.failed)):
            use = (self.p.enabled and j < n_wheels and bool(h_valid[j]) and not self.failed[j]
                   and math.isfinite(float(h[j])))
            if use and self.have_prev[j]:
                r = (float(h[j]) - self.h_prev[j]) / self.dt - self.tau_prev[j]
                self.r_f[j] += alpha * (r - self.r_f[j])
                margin = min(margin, abs(abs(self.r_f[j]) - self.p.r_thr_Nm) / self.p.r_thr_Nm)
                if abs(self.r_f[j]) > self.p.r_thr_Nm:
                    self.count[j] += 1
                else:
                    self.count[j] = max(self.count[j] - 1, 0)
                if self.count[j] >= self.p.n_persist:
                    self.failed[j] = True
                    newly += 1
            if use:
                self.h_prev[j] = float(h[j])
                self.have_prev[j] = True
            else:
                self.have_prev[j] = False
        return newly, margin

    def command(self, tau: Array) -> None:
        """The motor torques of this step (held over the next period)."""
        self.tau_prev = np.asarray(tau, dtype=np.float64).copy()


def unactuated_axis(axes_B: Array, usable: NDArray[np.bool_]) -> int:
    """Body axis the usable wheels cannot torque: AXIS_FULL when they span 3-D (smallest eigenvalue of
    sum a a^T above 1e-6); otherwise the axis within ~8 deg (cosine 0.99) of the normal of the plane of the
    two most independent wheels (|a x b| > 0.1); AXIS_NONE when there is no such axis."""
    A = axes_B[usable]
    if A.shape[0] >= 3 and float(np.min(np.linalg.eigvalsh(A.T @ A))) > 1e-6:
        return AXIS_FULL
    best, best_n = np.zeros(3), 0.0
    for a in range(A.shape[0]):
        for b in range(a + 1, A.shape[0]):
            c = np.cross(A[a], A[b])
            n = float(np.linalg.norm(c))
            if n > best_n:
                best, best_n = c, n
    if not best_n > 0.1:
        return AXIS_NONE
    f = int(np.argmax(np.abs(best)))
    return f if abs(float(best[f])) >= 0.99 * best_n else AXIS_NONE
