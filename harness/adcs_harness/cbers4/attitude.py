"""Body-rate + quaternion integration of [000 5.38] (no Euler singularity) and Euler 3-1-3 conversions.

Quaternion convention of docs/sim.md, Frames and conventions / [001 2.9]: q = [q1 q2 q3 q4] scalar last, A(q) maps N to B.
The 3-1-3 angles are those of [000 5.32]: A = R3(phi) R1(theta) R3(psi).
"""

from __future__ import annotations

import numpy as np

from . import params


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def attitude_matrix(q: np.ndarray) -> np.ndarray:
    """A(q) of [001 2.9]: (q4^2 - |v|^2) I + 2 v v^T - 2 q4 [v x]."""
    v, s = q[:3], q[3]
    return (s * s - v @ v) * np.eye(3) + 2.0 * np.outer(v, v) - 2.0 * s * skew(v)


def euler313_matrix(psi: float, theta: float, phi: float) -> np.ndarray:
    """[T] of [000 5.32] = R3(phi) R1(theta) R3(psi)."""
    def r3(a: float) -> np.ndarray:
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])

    c, s = np.cos(theta), np.sin(theta)
    r1 = np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])
    return r3(phi) @ r1 @ r3(psi)


def matrix_to_quat(A: np.ndarray) -> np.ndarray:
    """Inverse of attitude_matrix (Shepperd's choice of the largest pivot)."""
    tr = np.trace(A)
    cand = [1 + 2 * A[0, 0] - tr, 1 + 2 * A[1, 1] - tr, 1 + 2 * A[2, 2] - tr, 1 + tr]
    k = int(np.argmax(cand))
    q = np.zeros(4)
    q[k] = 0.5 * np.sqrt(cand[k])
    f = 0.25 / q[k]
    if k == 3:
        q[:3] = f * np.array([A[1, 2] - A[2, 1], A[2, 0] - A[0, 2], A[0, 1] - A[1, 0]])
    elif k == 0:
        q[1], q[2], q[3] = f * (A[0, 1] + A[1, 0]), f * (A[0, 2] + A[2, 0]), f * (A[1, 2] - A[2, 1])
    elif k == 1:
        q[0], q[2], q[3] = f * (A[0, 1] + A[1, 0]), f * (A[1, 2] + A[2, 1]), f * (A[2, 0] - A[0, 2])
    else:
        q[0], q[1], q[3] = f * (A[0, 2] + A[2, 0]), f * (A[1, 2] + A[2, 1]), f * (A[0, 1] - A[1, 0])
    return q if q[3] >= 0 else -q


def euler313_from_matrix(A: np.ndarray) -> np.ndarray:
    """(psi, theta, phi) with theta in [0, pi]: theta = acos A33, psi = atan2(A31, -A32), phi = atan2(A13, A23)."""
    theta = float(np.arccos(np.clip(A[2, 2], -1.0, 1.0)))
    return np.array([np.arctan2(A[2, 0], -A[2, 1]), theta, np.arctan2(A[0, 2], A[1, 2])])


def euler313_series(q: np.ndarray) -> np.ndarray:
    """Euler angles of a quaternion time series [n, 4] -> [n, 3], psi and phi unwrapped."""
    e = np.array([euler313_from_matrix(attitude_matrix(qi)) for qi in q])
    e[:, 0] = np.unwrap(e[:, 0])
    e[:, 2] = np.unwrap(e[:, 2])
    return e


def body_rates_from_euler(x: np.ndarray) -> np.ndarray:
    """omega_B of [000 5.37] from the Euler state [psi, theta, phi, dpsi, dtheta, dphi, ...]."""
    _, th, ph, dpsi, dth, dph = x[:6]
    return np.array([dpsi * np.sin(th) * np.sin(ph) + dth * np.cos(ph),
                     dpsi * np.sin(th) * np.cos(ph) - dth * np.sin(ph),
                     dpsi * np.cos(th) + dph])


def quat_state_from_euler(x: np.ndarray) -> np.ndarray:
    """[q(4), w(3), h(3)] from the thesis's Euler state."""
    q = matrix_to_quat(euler313_matrix(*x[:3]))
    return np.concatenate([q, body_rates_from_euler(x), x[6:9]])


def quat_rhs(s: np.ndarray, u: np.ndarray) -> np.ndarray:
    """[000 5.38] in body rates with q' = 1/2 Omega(w) q (docs/sim.md); h the thesis's wheel momenta."""
    q, w, h = s[:4], s[4:7], s[7:10]
    I = np.array([params.IX, params.IY, params.IZ])
    dw = (np.array([(I[1] - I[2]) * w[1] * w[2], (I[2] - I[0]) * w[0] * w[2], (I[0] - I[1]) * w[0] * w[1]])
          - np.cross(w, h) - u) / I
    dh = u - params.JW * dw
    v, q4 = q[:3], q[3]
    dq = np.concatenate([0.5 * (q4 * w - np.cross(w, v)), [-0.5 * (w @ v)]])
    return np.concatenate([dq, dw, dh])
