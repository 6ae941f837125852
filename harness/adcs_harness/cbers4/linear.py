"""Linear analysis of x' = A x + B u: characteristic polynomial, poles, Routh table, transfer matrix,
Phi/Gamma by Taylor series (and by the matrix exponential), discrete responses, Bode data."""

from __future__ import annotations

from dataclasses import dataclass
from math import factorial
from typing import Sequence

import mpmath
import numpy as np
import scipy.linalg

MP_DPS = 50  # working precision of the polynomial algebra (the poles' real parts are ~1e-7 of ~1)


def _mp_matrix(a: Sequence[Sequence[object]]) -> mpmath.matrix:
    with mpmath.workdps(MP_DPS):
        return mpmath.matrix([[mpmath.mpf(str(v)) for v in row] for row in a])


@dataclass
class Leverrier:
    """Faddeev-LeVerrier: det(sI - A) = sum c_k s^(n-k) and adj(sI - A) = sum_{k=1..n} N_k s^(n-k)."""

    charpoly: list[mpmath.mpf]  # c_0 = 1, ..., c_n (highest power first)
    adj_coeffs: list[mpmath.matrix]  # N_1 = I, ..., N_n


def leverrier(a: Sequence[Sequence[object]]) -> Leverrier:
    """Exact-in-principle recursion in MP_DPS digits (entries passed as sympy Floats, floats or strings)."""
    with mpmath.workdps(MP_DPS):
        A = _mp_matrix(a)
        n = A.rows
        eye = mpmath.eye(n)
        c = [mpmath.mpf(1)]
        Nk = eye
        adj = [Nk]
        for k in range(1, n + 1):
            AN = A * Nk
            ck = -sum(AN[i, i] for i in range(n)) / k
            c.append(ck)
            if k < n:
                Nk = AN + ck * eye
                adj.append(Nk)
        return Leverrier(c, adj)


def clean_poly(c: Sequence[object], rel: float = 1e-30) -> list[float]:
    """Coefficients as floats, those below rel * max|c| set to 0 (round-off of the MP_DPS arithmetic)."""
    vals = [float(v) for v in c]
    big = max(abs(v) for v in vals)
    return [0.0 if abs(v) <= rel * big else v for v in vals]


def poles_from_charpoly(c: Sequence[float]) -> np.ndarray:
    """Roots of the (cleaned) characteristic polynomial: exact zero roots for the trailing zero coefficients."""
    cs = list(c)
    nz = 0
    while cs and cs[-1] == 0.0:
        cs.pop()
        nz += 1
    roots = np.roots(cs) if len(cs) > 1 else np.array([])
    z = np.concatenate([roots, np.zeros(nz)]).astype(complex)
    return z.real + 0.0 + 1j * (z.imag + 0.0)  # no negative zeros


def transfer_numerators(lev: Leverrier, B: Sequence[Sequence[object]], C: np.ndarray) -> np.ndarray:
    """Numerator coefficients of C (sI - A)^-1 B over det(sI - A): array [ny, nu, n] (s^(n-1) first)."""
    with mpmath.workdps(MP_DPS):
        Bm = _mp_matrix(B)
        ny, nu, n = C.shape[0], Bm.cols, len(lev.adj_coeffs)
        out = np.zeros((ny, nu, n))
        for k, Nk in enumerate(lev.adj_coeffs):
            NB = Nk * Bm
            for i in range(ny):
                for j in range(nu):
                    out[i, j, k] = float(sum(C[i, m] * NB[m, j] for m in range(NB.rows)))
        return out


@dataclass
class Routh:
    rows: list[list[float]]  # row s^n first
    first_column: list[float]
    notes: list[str]  # where a zero row (auxiliary polynomial) or a zero pivot (epsilon) was handled
    sign_changes: int


def routh(coeffs: Sequence[float], zero_rel: float = 1e-12, eps: float = 1e-9) -> Routh:
    """Routh array of sum c_k s^(n-k). A row that is all zero (|v| <= zero_rel * max|c|) is replaced by the
    derivative of the auxiliary polynomial of the row above (the rule that reproduces [000 Table 5]); a zero
    pivot in a non-zero row by eps * max|c|."""
    c = [float(v) for v in coeffs]
    n = len(c) - 1
    tol = zero_rel * max(abs(v) for v in c)
    width = n // 2 + 1
    r0 = c[0::2] + [0.0] * (width - len(c[0::2]))
    r1 = c[1::2] + [0.0] * (width - len(c[1::2]))
    rows = [r0, r1]
    notes: list[str] = []

    def fix_row(k: int) -> None:
        row = rows[k]
        order = n - k
        if all(abs(v) <= tol for v in row):
            above = rows[k - 1]
            p_order = order + 1
            rows[k] = [above[m] * (p_order - 2 * m) for m in range(width)]
            rows[k] = [v if p_order - 2 * m > 0 else 0.0 for m, v in enumerate(rows[k])]
            notes.append(f"s^{order}: zero row, replaced by the derivative of the auxiliary polynomial of s^{p_order}")
        elif abs(row[0]) <= tol:
            rows[k][0] = eps * max(abs(v) for v in c)
            notes.append(f"s^{order}: zero pivot replaced by eps = {rows[k][0]:.1e}")

    fix_row(1)
    for k in range(2, n + 1):
        a, b = rows[k - 2], rows[k - 1]
        new = [(b[0] * a[m + 1] - a[0] * b[m + 1]) / b[0] if m + 1 < width else 0.0 for m in range(width)]
        rows.append(new)
        fix_row(k)
    first = [r[0] for r in rows]
    changes = sum(1 for u, v in zip(first, first[1:]) if u * v < 0)
    return Routh(rows, first, notes, changes)


def taylor_phi_gamma(A: np.ndarray, dt: float, n_terms: int) -> tuple[np.ndarray, np.ndarray]:
    """[000 6.6, 6.7]: Phi = sum_{i<N} A^i dt^i / i!, Gamma = dt sum_{i<N} A^i dt^i / (i+1)!."""
    n = A.shape[0]
    Phi = np.zeros((n, n))
    Gamma = np.zeros((n, n))
    Ai = np.eye(n)
    for i in range(n_terms):
        Phi += Ai * dt ** i / factorial(i)
        Gamma += Ai * dt ** (i + 1) / factorial(i + 1)
        Ai = Ai @ A
    return Phi, Gamma


def expm_phi_gamma(A: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact Phi = e^(A dt), Gamma = int_0^dt e^(A s) ds from the augmented matrix exponential."""
    n = A.shape[0]
    aug = np.zeros((2 * n, 2 * n))
    aug[:n, :n] = A
    aug[:n, n:] = np.eye(n)
    E = scipy.linalg.expm(aug * dt)
    return E[:n, :n], E[:n, n:]


def discrete_response(Phi: np.ndarray, GammaB: np.ndarray, x0: np.ndarray, u: np.ndarray) -> np.ndarray:
    """[000 6.10]: x_i = Phi x_{i-1} + Gamma B u_{i-1}; u has one row per step; returns len(u) + 1 states."""
    x = np.zeros((u.shape[0] + 1, x0.size))
    x[0] = x0
    for i in range(u.shape[0]):
        x[i + 1] = Phi @ x[i] + GammaB @ u[i]
    return x


def bode(A: np.ndarray, B: np.ndarray, f_hz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Magnitude [dB] and phase [deg] of the nine angle/torque pairs, python-control: arrays [3, 3, nf]."""
    import control

    sys = control.ss(A, B, np.eye(9)[:3], np.zeros((3, 3)))
    resp = control.frequency_response(sys, 2 * np.pi * f_hz)
    mag = np.asarray(resp.magnitude).reshape(3, 3, -1)
    phase = np.unwrap(np.asarray(resp.phase).reshape(3, 3, -1), axis=-1)
    return 20 * np.log10(mag), np.degrees(phase)
