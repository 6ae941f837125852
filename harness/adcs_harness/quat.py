"""Quaternion algebra of docs/sim.md / [001 2.6-2.22] in numpy (float64): the one module of the harness and of
the reference model (written from the equations, independent of the C code).

q = [q1, q2, q3, q4]: vector part first, scalar last; A(q) maps N components to B components [001 2.9].
Composition q'' = q (x) q' means "first q, then q'": A(q'') = A(q') A(q), the product M(q') q with the 4x4
matrix of [001 2.12]. The products, conjugate, error and angles work on one quaternion (shape (4,)) or on rows
of them (shape (..., 4)); the matrices (dcm, omega_rate, transition, xi) take one.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def identity() -> Array:
    """The identity rotation [0, 0, 0, 1]."""
    return np.array([0.0, 0.0, 0.0, 1.0])


def skew(v: Array) -> Array:
    """S(v) of [001 2.22]: S(v) x = v x x (the ordinary cross-product matrix)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def comp_matrix(qp: Array) -> Array:
    """The 4x4 matrix of q' in [001 2.12]: q (x) q' = comp_matrix(q') @ q."""
    a, b, c, d = qp
    return np.array([[d, c, -b, a], [-c, d, a, b], [b, -a, d, c], [-a, -b, -c, d]])


def mul(q: ArrayLike, qp: ArrayLike) -> Array:
    """q'' = q (x) q' [001 2.10-2.12]: first q, then q' (A(q'') = A(q') A(q)). Shapes (..., 4).

    The rows of comp_matrix(q') times q, written out term by term (same terms in the same order for one
    quaternion and for rows of them, no BLAS summation order in between)."""
    a = np.asarray(qp, dtype=np.float64)
    b = np.asarray(q, dtype=np.float64)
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


def conj(q: ArrayLike) -> Array:
    """Conjugate = inverse of a unit quaternion [001 2.13] (a new array)."""
    c = np.array(q, dtype=np.float64, copy=True)
    c[..., :3] *= -1.0
    return c


def dcm(q: Array) -> Array:
    """Attitude matrix A(q) of [001 2.9] (q unit)."""
    q1, q2, q3, q4 = q
    return np.array(
        [
            [q1 * q1 - q2 * q2 - q3 * q3 + q4 * q4, 2 * (q1 * q2 + q3 * q4), 2 * (q1 * q3 - q2 * q4)],
            [2 * (q1 * q2 - q3 * q4), -q1 * q1 + q2 * q2 - q3 * q3 + q4 * q4, 2 * (q2 * q3 + q1 * q4)],
            [2 * (q1 * q3 + q2 * q4), 2 * (q2 * q3 - q1 * q4), -q1 * q1 - q2 * q2 + q3 * q3 + q4 * q4],
        ]
    )


def omega_rate(w: Array) -> Array:
    """Omega(w) of [001 2.17]: qdot = 0.5 Omega(w) q."""
    wx, wy, wz = w
    return np.array([[0.0, wz, -wy, wx], [-wz, 0.0, wx, wy], [wy, -wx, 0.0, wz], [-wx, -wy, -wz, 0.0]])


def transition(w: Array, dt: float) -> Array:
    """Exact discrete transition Omega(w_k) of [001 2.19-2.21] for w held over dt.

    Psi = sin(|w| T / 2) w / |w| (-> w T / 2 as |w| -> 0, evaluated with np.sinc, which is exact at 0).
    """
    wn = float(np.linalg.norm(w))
    half = 0.5 * wn * dt
    c = np.cos(half)
    # sin(x)/x with x = half; np.sinc(y) = sin(pi y)/(pi y)
    psi = (0.5 * dt * np.sinc(half / np.pi)) * np.asarray(w, dtype=np.float64)
    out = np.empty((4, 4))
    out[:3, :3] = c * np.eye(3) - skew(psi)
    out[:3, 3] = psi
    out[3, :3] = -psi
    out[3, 3] = c
    return out


def rotation(w: Array, tau: float) -> Array:
    """exp(w tau / 2): the body rotation of a rate w [rad/s] held for tau [s], as a quaternion.

    Angle |w| tau about w / |w|: [sin(|w| tau / 2) w / |w|, cos(|w| tau / 2)], written with np.sinc (exact at
    w = 0, where it is the identity). q (x) rotation(w, tau) is q carried forward by tau with the body rate w.
    """
    w = np.asarray(w, dtype=np.float64)
    half = 0.5 * float(np.linalg.norm(w)) * tau
    return np.concatenate([(0.5 * tau * np.sinc(half / np.pi)) * w, [np.cos(half)]])


def error(q_est: ArrayLike, q_ref: ArrayLike) -> Array:
    """Error quaternion q_e = q_est^-1 (x) q_ref [001 3.9]."""
    return mul(conj(q_est), q_ref)


def small_angle(q_e: ArrayLike) -> Array:
    """Phi_e,i = 2 q_e,i q_e,4 [001 3.10], in rad, shape (..., 3)."""
    a = np.asarray(q_e, dtype=np.float64)
    return 2.0 * a[..., 3:4] * a[..., :3]


def small_angle_deg(q_e: ArrayLike) -> Array:
    """Per-axis small-angle error 2 q_e,i q_e,4 [001 3.10] in degrees, shape (..., 3)."""
    return np.degrees(small_angle(q_e))


def _angle_rad(q: ArrayLike) -> Array:
    a = np.asarray(q, dtype=np.float64)
    return 2.0 * np.arctan2(np.linalg.norm(a[..., :3], axis=-1), np.abs(a[..., 3]))


def angle(q_e: ArrayLike) -> float:
    """Total rotation angle 2 acos|q4| of one quaternion, in rad, in [0, pi], written as 2 atan2(|q_v|, |q4|)
    (accurate near 0)."""
    return float(_angle_rad(q_e))


def angle_deg(q: ArrayLike) -> Array:
    """Rotation angle in [0, 180] degrees, 2 atan2(|q_v|, |q4|), of each row (shape (...,))."""
    return np.degrees(_angle_rad(q))


def xi(q: Array) -> Array:
    """Xi(q) (4x3): orthonormal columns spanning the tangent space at the unit q (orthogonal to q)."""
    out = np.empty((4, 3))
    out[:3, :] = q[3] * np.eye(3) + skew(q[:3])
    out[3, :] = -q[:3]
    return out
