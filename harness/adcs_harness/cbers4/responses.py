"""Time responses over the 2 s horizon of Appendix A: nonlinear and linear, each model, each input."""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from . import attitude, params

TorqueFn = Callable[[float], np.ndarray]
Rhs = Callable[[np.ndarray, np.ndarray], np.ndarray]

RTOL, ATOL = 1e-11, 1e-14


def integrate(rhs: Rhs, x0: np.ndarray, torque: TorqueFn, t_eval: np.ndarray,
              breakpoints: tuple[float, ...] = ()) -> np.ndarray:
    """Integrate x' = rhs(x, u(t)) with DOP853, restarting at every input discontinuity; states at t_eval.
    On each piece [a, b) the input is evaluated inside the piece (the value in force from a). Raises
    RuntimeError if the integrator fails (e.g. the Euler model running into theta = 0)."""
    t_end = float(t_eval[-1])
    edges = [0.0, *sorted(b for b in breakpoints if 0.0 < b < t_end), t_end]
    out = np.full((t_eval.size, np.asarray(x0).size), np.nan)
    x = np.asarray(x0, dtype=float)
    for a, b in zip(edges, edges[1:]):
        last = b == t_end
        sel = (t_eval >= a) & ((t_eval <= b) if last else (t_eval < b))
        b_in = np.nextafter(b, a)

        def f(t: float, y: np.ndarray, a: float = a, b_in: float = b_in) -> np.ndarray:
            return rhs(y, torque(min(max(t, a), b_in)))

        pts = np.unique(np.concatenate([t_eval[sel], [b]]))
        sol = solve_ivp(f, (a, b), x, method="DOP853", rtol=RTOL, atol=ATOL, t_eval=pts)
        if sol.status != 0 or sol.t.size != pts.size:
            raise RuntimeError(f"integration failed on [{a}, {b}]: {sol.message}")
        out[sel] = sol.y.T[np.searchsorted(pts, t_eval[sel])]
        x = sol.y[:, -1]
    return out


def linear_rhs(A: np.ndarray, B: np.ndarray, x_op: np.ndarray) -> Rhs:
    """x' = A (x - x_op) + B u in absolute coordinates (what Appendix A's diff_eq_linear integrates)."""
    def rhs(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return A @ (x - x_op) + B @ u

    return rhs


def euler_from_quat_run(x0: np.ndarray, torque: TorqueFn, t_eval: np.ndarray,
                        breakpoints: tuple[float, ...] = ()) -> np.ndarray:
    """Quaternion/body-rate integration of [000 5.38] converted to Euler 3-1-3: columns psi, theta, phi,
    then the wheel momenta (the thesis's h) -> [n, 6]."""
    s = integrate(attitude.quat_rhs, attitude.quat_state_from_euler(x0), torque, t_eval, breakpoints)
    q = s[:, :4] / np.linalg.norm(s[:, :4], axis=1, keepdims=True)
    return np.hstack([attitude.euler313_series(q), s[:, 7:10]])


def zoh(torque: TorqueFn, period: float) -> TorqueFn:
    """The input as the sim's torque table sees it: sampled at k * period and held."""
    def held(t: float) -> np.ndarray:
        return torque(np.floor(t / period + 1e-9) * period)

    return held
