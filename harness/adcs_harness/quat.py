"""Quaternion helpers in the convention of docs/sim.md (vector part first, scalar last), vectorised over rows."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def mul(q: ArrayLike, qp: ArrayLike) -> NDArray[np.float64]:
    """q'' = q (x) q' of [001 2.10-2.12]: first q, then q' (A(q'') = A(q') A(q)). Shapes (..., 4)."""
    a = np.asarray(qp, dtype=float)
    b = np.asarray(q, dtype=float)
    a1, a2, a3, a4 = (a[..., i] for i in range(4))
    b1, b2, b3, b4 = (b[..., i] for i in range(4))
    return np.stack(
        [
            a4 * b1 + a3 * b2 - a2 * b3 + a1 * b4,
            -a3 * b1 + a4 * b2 + a1 * b3 + a2 * b4,
            a2 * b1 - a1 * b2 + a4 * b3 + a3 * b4,
            -a1 * b1 - a2 * b2 - a3 * b3 + a4 * b4,
        ],
        axis=-1,
    )


def conj(q: ArrayLike) -> NDArray[np.float64]:
    """Inverse of a unit quaternion [001 2.13]."""
    c = np.array(q, dtype=float, copy=True)
    c[..., :3] *= -1.0
    return c


def error(q_est: ArrayLike, q_ref: ArrayLike) -> NDArray[np.float64]:
    """q_e = q_est^-1 (x) q_ref [001 3.9]."""
    return mul(conj(q_est), q_ref)


def angle_deg(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation angle of q in [0, 180] degrees, 2 atan2(|q_v|, |q4|)."""
    a = np.asarray(q, dtype=float)
    return np.degrees(2.0 * np.arctan2(np.linalg.norm(a[..., :3], axis=-1), np.abs(a[..., 3])))


def small_angle_deg(q: ArrayLike) -> NDArray[np.float64]:
    """Per-axis small-angle error 2 q_i q4 [001 3.10], degrees."""
    a = np.asarray(q, dtype=float)
    return np.degrees(2.0 * a[..., :3] * a[..., 3:4])
