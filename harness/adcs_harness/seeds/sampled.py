"""The PD-empirical on a held star-tracker sample: the sampled-data loop of one axis, exactly discretised.

With K = k J the PD [001 3.8] makes every axis theta'' = -kp theta_h - kd omega_h (small angles, rad and rad/s,
kp in 1/s^2, kd in 1/s), where theta_h, omega_h are the latest star-tracker sample. The raw estimator of the
flight core holds that sample unchanged between samples (no propagation without latency) and the PD has no
memory, so the 100 Hz command is constant over each sample period T and the loop from one sample to the next
is the exact zero-order-hold map x_{k+1} = Phi x_k, Phi = e^{A T} - (int_0^T e^{A s} ds B) K with
A = [[0, 1], [0, 0]], B = [0, 1]^T, K = [kp, kd]. Small-signal only: the 2 mNm torque limit is not in it
(the simulation has it).

Closed form: Phi = [[1 - kp T^2/2, T - kd T^2/2], [-kp T, 1 - kd T]], characteristic polynomial
z^2 - (2 - kd T - kp T^2/2) z + (1 - kd T + kp T^2/2). The Jury conditions give stability exactly for
kp T / 2 < kd < 2 / T (the upper bound does not depend on kp; at kd = 2/T a pole sits at z = -1, an
oscillation of period 2 T).
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

A_DI = np.array([[0.0, 1.0], [0.0, 0.0]])  # double integrator theta'' = a
B_DI = np.array([[0.0], [1.0]])


def zoh_matrices(T: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(e^{A T}, int_0^T e^{A s} ds B) of the double integrator, from one matrix exponential."""
    if not (math.isfinite(T) and T > 0.0):
        raise ValueError(f"sample period must be positive and finite, got {T}")
    M = np.zeros((3, 3))
    M[:2, :2] = A_DI
    M[:2, 2:] = B_DI
    E = expm(M * T)
    return E[:2, :2], E[:2, 2:]


def held_pd_transition(kp: float, kd: float, T: float, substeps: int = 1) -> NDArray[np.float64]:
    """State transition over one sample period T of [theta, omega] with the PD on the held sample.

    substeps > 1 computes the command every T/substeps (the 100 Hz FSW step) from the held sample, as the
    flight core does: the product of the sub-step maps, which equals the single held-command map because
    the held sample does not change within T and the PD keeps no state.
    """
    if substeps < 1:
        raise ValueError("substeps must be >= 1")
    K = np.array([[kp, kd]])
    Ad, Bd = zoh_matrices(T / substeps)
    # augmented state [x; x_held]: x_held stays, x moves under the command computed from x_held
    n = 2
    step = np.block([[Ad, -Bd @ K], [np.zeros((n, n)), np.eye(n)]])
    lifted = np.linalg.matrix_power(step, substeps)
    # at the sample instant x_held = x: Phi = lifted[:2, :2] + lifted[:2, 2:]
    return lifted[:n, :n] + lifted[:n, n:]


def charpoly(kp: float, kd: float, T: float) -> tuple[float, float, float]:
    """Coefficients (1, a1, a0) of det(z I - Phi), closed form."""
    return 1.0, -(2.0 - kd * T - kp * T * T / 2.0), 1.0 - kd * T + kp * T * T / 2.0


def spectral_radius(kp: float, kd: float, T: float) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(held_pd_transition(kp, kd, T)))))


def jury_bounds(kp: float, T: float) -> tuple[float, float]:
    """(kd_low, kd_high): the held loop is stable exactly for kd_low < kd < kd_high (closed form)."""
    return kp * T / 2.0, 2.0 / T


def bisect_boundary(f: Callable[[float], float], lo: float, hi: float, tol: float = 1e-10,
                    max_iter: int = 200) -> float:
    """x in [lo, hi] where f(x) = rho(x) - 1 changes sign (f(lo), f(hi) of opposite signs)."""
    flo, fhi = f(lo), f(hi)
    if flo * fhi > 0.0:
        raise ValueError(f"no sign change of rho - 1 on [{lo}, {hi}] ({flo:.3g}, {fhi:.3g})")
    for _ in range(max_iter):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if (fm < 0.0) == (flo < 0.0):
            lo, flo = mid, fm
        else:
            hi = mid
        if abs(hi - lo) <= tol:
            break
    return 0.5 * (lo + hi)


def stability_boundary_kd(kp: float, T: float, kd_stable: float, kd_unstable: float) -> float:
    """kd where the spectral radius crosses 1 between a stable and an unstable kd (numerical bisection)."""
    return bisect_boundary(lambda kd: spectral_radius(kp, kd, T) - 1.0, kd_stable, kd_unstable)


def analysis(kp: float, T: float, kds: Sequence[float]) -> dict[str, object]:
    """Spectral radius per kd and both boundaries, numerically (bisection) and in closed form."""
    lo_cf, hi_cf = jury_bounds(kp, T)
    mid = 0.5 * (lo_cf + hi_cf)  # stable: between the two bounds
    return {
        "kp": kp, "T_s": T,
        "spectral_radius": {f"{kd:g}": spectral_radius(kp, kd, T) for kd in kds},
        "kd_upper_bisection": stability_boundary_kd(kp, T, mid, 10.0 * hi_cf),
        "kd_lower_bisection": stability_boundary_kd(kp, T, mid, 0.0),
        "kd_upper_closed_form": hi_cf, "kd_lower_closed_form": lo_cf,
        "note": ("small-signal: the 2 mNm torque limit is not in the linear map; the command is constant over "
                 "each sample period (raw estimator holds the sample, the PD has no state)"),
    }


def limit_cycle_amplitude(kp: float, kd: float, T: float, a_max: float) -> float:
    """Largest |theta| [rad] of the period-2T bang-bang orbit of the held PD under the acceleration limit a_max
    [rad/s^2], for kd > 2/T (None-free: 0 below the boundary, where the loop settles).

    On the orbit the applied acceleration alternates +-a_max every sample, so the sampled rate alternates
    +-omega_s with omega_s = a_max T / 2, and the attitude at the samples sits at theta_s where the command of
    one phase is exactly at the limit, kp theta_s - kd omega_s = -a_max: |theta_s| = a_max (kd T/2 - 1) / kp.
    Between samples theta moves on a parabola whose vertex is a_max T^2 / 8 beyond theta_s, so the largest
    |theta| is a_max ((kd T / 2 - 1) / kp + T^2 / 8)."""
    if kd * T <= 2.0:
        return 0.0
    return a_max * ((kd * T / 2.0 - 1.0) / kp + T * T / 8.0)


# ---------------------------------------------------------------------------------------------- simulated loop
def growth_ratio(t: NDArray[np.float64], err_deg: NDArray[np.float64], window_s: float = 100.0) -> float:
    """max |err| over the last window divided by max |err| over the window before it (1 = steady limit cycle,
    < 1 decaying, > 1 growing); inf when the earlier window is exactly zero and the last is not."""
    t_end = float(t[-1])
    last = np.abs(err_deg[t > t_end - window_s])
    prev = np.abs(err_deg[(t > t_end - 2.0 * window_s) & (t <= t_end - window_s)])
    if last.size == 0 or prev.size == 0:
        raise ValueError("run shorter than two windows")
    a, b = float(np.max(last)), float(np.max(prev))
    if b == 0.0:
        return 0.0 if a == 0.0 else math.inf
    return a / b


# A noise-free run "does not decay" (diverges or limit-cycles) when its last-window peak is at least this
# fraction of the window before: a limit cycle repeats to rounding (ratio 1), a stable loop near the boundary
# still loses > 50 % per 100 s (|z| <= 0.9966 at kd <= 3.99, T = 0.5 s).
NOT_DECAYING_RATIO = 0.999
DECAYED_DEG = 1e-9  # below this the error is rounding, whatever the ratio


def decays(t: NDArray[np.float64], err_deg: NDArray[np.float64], window_s: float = 100.0) -> bool:
    if float(np.max(np.abs(err_deg[t > float(t[-1]) - window_s]))) < DECAYED_DEG:
        return True
    return growth_ratio(t, err_deg, window_s) < NOT_DECAYING_RATIO


def piecewise_constant_blocks(u: NDArray[np.float64], block: int) -> tuple[float, int]:
    """(largest change of u within a block of `block` steps, number of blocks where u changes at the block
    start): the first is 0 and the second large when the command is held per sample."""
    n = (u.shape[0] // block) * block
    if n < 2 * block:
        raise ValueError("need at least two blocks")
    b = u[:n].reshape(n // block, block, -1)
    within = float(np.max(np.abs(b - b[:, :1, :])))
    changes = int(np.count_nonzero(np.any(b[1:, 0, :] != b[:-1, 0, :], axis=1)))
    return within, changes
