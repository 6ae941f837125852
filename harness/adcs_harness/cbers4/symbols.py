"""Shared sympy symbols of the Euler 3-1-3 model and helpers to linearize / lambdify a symbolic rhs."""

from __future__ import annotations

from typing import Callable

import numpy as np
import sympy as sp

PSI, TH, PH = sp.symbols("psi theta phi", real=True)
DPSI, DTH, DPH = sp.symbols("dpsi dtheta dphi", real=True)
HX, HY, HZ = sp.symbols("hx hy hz", real=True)
UX, UY, UZ = sp.symbols("ux uy uz", real=True)
X_SYMS: list[sp.Symbol] = [PSI, TH, PH, DPSI, DTH, DPH, HX, HY, HZ]
U_SYMS: list[sp.Symbol] = [UX, UY, UZ]

RhsFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


def operating_subs(x0: np.ndarray, u0: np.ndarray) -> dict[sp.Symbol, sp.Rational]:
    """Substitution dict of the operating point (exact rationals of the given doubles)."""
    vals = [*map(float, x0), *map(float, u0)]
    return {s: sp.Rational(v) for s, v in zip(X_SYMS + U_SYMS, vals)}


def jacobians_hp(f: sp.Matrix, x0: np.ndarray, u0: np.ndarray, digits: int = 40) -> tuple[sp.Matrix, sp.Matrix]:
    """d f / d x and d f / d u at (x0, u0), evaluated with `digits` significant digits (sympy Floats)."""
    subs = operating_subs(x0, u0)
    jx = f.jacobian(X_SYMS).subs(subs).evalf(digits)
    ju = f.jacobian(U_SYMS).subs(subs).evalf(digits)
    return jx, ju


def to_numpy(m: sp.Matrix) -> np.ndarray:
    return np.array(m.tolist(), dtype=float)


def lambdify_rhs(f: sp.Matrix) -> RhsFn:
    """Numpy callable rhs(x, u) -> xdot of a 9x1 symbolic rhs in X_SYMS, U_SYMS."""
    fn = sp.lambdify([X_SYMS, U_SYMS], list(f), modules="numpy", cse=True)

    def rhs(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.array(fn(list(x), list(u)), dtype=float)

    return rhs
