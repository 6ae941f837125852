"""First-principles model: the Euler 3-1-3 state equations derived with sympy from [000 5.37, 5.38].

Derivation (docs/cbers4.md):
  omega = M(theta, phi) qd, qd = [dpsi, dtheta, dphi]                    [000 5.37]
  Ix dwx = (Iy - Iz) wy wz + hy wz - hz wy - Tx   (and cyclic)          [000 5.38]
  dhx = -J dwx + Tx                                (= the 5.38 h rows)
  qdd = M^-1 (dw - dM/dt qd),  dM/dt = dM/dtheta dtheta + dM/dphi dphi
with det M = -sin(theta) (the 3-1-3 singularity at theta = 0). No term is simplified by hand.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp
from sympy import cos, sin

from . import params
from .symbols import DPH, DPSI, DTH, HX, HY, HZ, PH, TH, UX, UY, UZ

IXs, IYs, IZs, Js = sp.symbols("I_x I_y I_z J", positive=True)


def kinematics_matrix() -> sp.Matrix:
    """M of ``omega_B = M(theta, phi) [dpsi, dtheta, dphi]`` [000 5.37]."""
    return sp.Matrix([[sin(TH) * sin(PH), cos(PH), 0],
                      [sin(TH) * cos(PH), -sin(PH), 0],
                      [cos(TH), 0, 1]])


def body_rates() -> sp.Matrix:
    return kinematics_matrix() * sp.Matrix([DPSI, DTH, DPH])


def body_dynamics(w: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """dw and dh of [000 5.38] as functions of body rates w, wheel momenta h and wheel torques T."""
    wx, wy, wz = w
    dw = sp.Matrix([((IYs - IZs) * wy * wz + HY * wz - HZ * wy - UX) / IXs,
                    ((IZs - IXs) * wx * wz - HX * wz + HZ * wx - UY) / IYs,
                    ((IXs - IYs) * wx * wy + HX * wy - HY * wx - UZ) / IZs])
    dh = sp.Matrix([UX, UY, UZ]) - Js * dw
    return dw, dh


@lru_cache(maxsize=1)
def symbolic_rhs_parametric() -> sp.Matrix:
    """xdot(x, u) with symbolic inertias (state order of [000 5.4])."""
    M = kinematics_matrix()
    qd = sp.Matrix([DPSI, DTH, DPH])
    w = M * qd
    dw, dh = body_dynamics(w)
    Mdot = M.diff(TH) * DTH + M.diff(PH) * DPH
    Minv = sp.simplify(M.inv())
    qdd = Minv * (dw - Mdot * qd)
    return sp.Matrix([DPSI, DTH, DPH, *qdd, *dh])


def parameter_subs() -> dict[sp.Symbol, sp.Float]:
    return {IXs: sp.Float(params.IX, 30), IYs: sp.Float(params.IY, 30), IZs: sp.Float(params.IZ, 30),
            Js: sp.Float(params.JW, 30)}


@lru_cache(maxsize=1)
def symbolic_rhs() -> sp.Matrix:
    """xdot(x, u) with the CBERS-4 inertias substituted."""
    return symbolic_rhs_parametric().subs(parameter_subs())
