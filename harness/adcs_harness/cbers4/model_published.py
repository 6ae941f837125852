"""As-published model: a literal transcription of the thesis's own code, typos included [000 App. A, B].

* ``mathematica_rhs``: Appendix B lines 8-22 (the code the thesis used to obtain A and B, eq. 6.2-6.3), with
  its numeric inertias (lines 3-6) substituted as Mathematica did.
* ``scilab_rhs``: Appendix A lines 161-190 (``diff_eq``, the nonlinear model behind Figs 8-10), returned in
  the thesis's linear state order (the Scilab state vector is [psi dpsi theta dtheta phi dphi hx hy hz]).
* ``scilab_linear_matrices``: the closed-form a_ij, b_ij of Appendix A lines 207-249 (= the text's 5.43).
* ``scilab_linear_rhs_as_coded``: ``diff_eq_linear`` of lines 274-294, which uses a36 where a66 belongs
  (line 290) -- the linear curves of Figs 8-10 come from that code.

Symbols ``ux, uy, uz`` are the thesis's T_x, T_y, T_z: motor torque on each rotor; the body gets -T.
"""

from __future__ import annotations

import numpy as np
import sympy as sp
from sympy import cos, cot, sin, tan

from . import params
from .symbols import DPH, DPSI, DTH, HX, HY, HZ, PH, TH, UX, UY, UZ

# Mathematica line 3-6 values (Floats, as in the notebook).
_IX, _IY, _IZ, _J = (sp.Float(v, 30) for v in (params.IX, params.IY, params.IZ, params.JW))


def mathematica_rhs() -> sp.Matrix:
    """Appendix B lines 8-22 verbatim, as the 9x1 vector `Funcoes` (line 24)."""
    Ix, Iy, Iz, J = _IX, _IY, _IZ, _J
    dpsi, dth, dph, th, ph = DPSI, DTH, DPH, TH, PH
    hx, hy, hz, ux, uy, uz = HX, HY, HZ, UX, UY, UZ
    wx = dpsi * sin(th) * sin(ph) + dth * cos(ph)  # line 8
    wy = dpsi * sin(th) * cos(ph) - dth * sin(ph)  # line 9
    wz = dpsi * cos(th) + dph  # line 10
    dx = hy * wz - hz * wy - ux  # line 12
    dy = -hx * wz + hz * wx - uy  # line 13
    dz = hx * wy - hy * wx - uz  # line 14
    ddpsi = (-dpsi * dth * cot(th) + dth * dph / sin(th)  # line 16
             + sin(ph) * (Iy - Iz) / Ix * (dpsi * sin(th) * cos(ph) - dth * sin(ph)) * (dpsi * cot(th) + dph / sin(th))
             + cos(ph) * (Iz - Ix) / Iy * (dpsi * sin(th) * sin(ph) + dth * cos(ph)) * (dpsi * cot(th) + dph / sin(th))
             + dx / Ix * sin(ph) / sin(th) + dy / Iy * cos(ph) / sin(th))
    ddth = (-dpsi * dph * sin(th)  # line 17
            + cos(ph) * (Iy - Iz) / Ix * (dpsi * sin(th) * cos(ph) - dth * sin(ph)) * (dpsi * cos(th) + dph)
            - sin(ph) * (Iz - Ix) / Iy * (dpsi * sin(th) * sin(ph) + dth * cos(ph)) * (dpsi * cos(th) + dph)
            - dx / Ix * sin(ph) ** 2 / cos(ph) - dy / Iy * sin(ph))
    ddph = (dpsi * dth * cot(th) * cos(th) - dth * dph * cot(th) + dpsi * dth * sin(th)  # line 18
            - sin(ph) * (Iy - Iz) / Ix * (dpsi * sin(th) * cos(ph) - dth * sin(ph)) * (dpsi * cot(th) * cos(th) + dph * cot(th))
            + (1 - cos(ph)) * (Ix - Iy) / Iz * (dpsi * sin(th) * sin(ph) + dth * cos(ph)) * (dpsi * sin(th) * cos(ph) - dth * sin(ph))
            - dx / Ix * sin(ph) * cot(th) - dy / Iy * cos(ph) * cot(th) + dz / Iz)
    dhx = ux - J * ((Iy - Iz) / Ix * wy * wz + hy / Ix * wz - hz / Ix * wy - ux / Ix)  # line 20
    dhy = uy - J * ((Iz - Ix) / Iy * wx * wz - hx / Iy * wz + hz / Iy * wx - uy / Iy)  # line 21
    dhz = uz - J * ((Ix - Iy) / Iz * wx * wy + hx / Iz * wy - hy / Iz * wx - uz / Iz)  # line 22
    return sp.Matrix([dpsi, dth, dph, ddpsi, ddth, ddph, dhx, dhy, dhz])


def scilab_rhs() -> sp.Matrix:
    """Appendix A ``diff_eq`` (lines 161-190) verbatim, reordered to the thesis's linear state order."""
    I1, I2, I3, J = _IX, _IY, _IZ, _J
    dpsi, dtheta, dphi, theta, phi = DPSI, DTH, DPH, TH, PH
    hx, hy, hz, Tx, Ty, Tz = HX, HY, HZ, UX, UY, UZ
    wx_aux = dpsi * sin(theta) * sin(phi) + dtheta * cos(phi)  # line 172
    wy_aux = dpsi * sin(theta) * cos(phi) - dtheta * sin(phi)
    wz_aux = dpsi * cos(theta) + dphi
    delta_x = + hy * wz_aux - hz * wy_aux - Tx  # line 176
    delta_y = - hx * wz_aux + hz * wx_aux - Ty
    delta_z = + hx * wy_aux - hy * wx_aux - Tz
    dy2 = (- dpsi * dtheta * cot(theta) + dtheta * dphi / sin(theta)  # line 181
           + sin(phi) * ((I2 - I3) / I1) * (dpsi * sin(theta) * cos(phi) - dtheta * sin(phi)) * (dpsi * cot(theta) + dphi / sin(theta))
           + cos(phi) * ((I3 - I1) / I2) * (dpsi * sin(theta) * sin(phi) + dtheta * cos(phi)) * (dpsi * cot(theta) + dphi / sin(theta))
           + delta_x * sin(phi) / (I1 * sin(theta)) + delta_y * cos(phi) / (I2 * sin(theta)))
    dy4 = (-dpsi * dphi * sin(theta)  # line 183
           + cos(phi) * ((I2 - I3) / I1) * (dpsi * sin(theta) * cos(phi) - dtheta * sin(phi)) * (dpsi * cos(theta) + dphi)
           - sin(phi) * ((I3 - I1) / I2) * (dpsi * sin(theta) * sin(phi) + dtheta * cos(phi)) * (dpsi * cos(theta) + dphi)
           - delta_x * sin(phi) ** 2 / (I1 * cos(phi)) - delta_y * sin(phi) / I2)
    dy6 = (dpsi * dtheta * cot(theta) * cos(theta) - dtheta * dphi * cot(theta)  # line 185
           - sin(phi) * ((I2 - I3) / I1) * (dpsi * sin(theta) * cos(phi) - dtheta * sin(phi)) * (dpsi * cot(theta) * cos(theta) + dphi * cot(theta))
           - cos(phi) * ((I3 - I1) / I2) * (dpsi * sin(theta) * sin(phi) + dtheta * cos(phi)) * (dpsi * cot(theta) * cos(theta) + dphi * cot(theta))
           + dpsi * dtheta * sin(theta)
           + ((I1 - I2) / I3) * (dpsi * sin(theta) * sin(phi) + dtheta * cos(phi)) * (dpsi * sin(theta) * cos(phi) - dtheta * sin(phi))
           - delta_x * sin(phi) * cot(theta) / I1 - delta_y * cos(phi) * cot(theta) / I2 + delta_z / I3)
    dy7 = Tx - J * (((I2 - I3) / I1) * wy_aux * wz_aux + hy * wz_aux / I1 - hz * wy_aux / I1 - Tx / I1)  # line 187
    dy8 = Ty - J * (((I3 - I1) / I2) * wx_aux * wz_aux - hx * wz_aux / I2 + hz * wx_aux / I2 - Ty / I2)
    dy9 = Tz - J * (((I1 - I2) / I3) * wx_aux * wy_aux + hx * wy_aux / I3 - hy * wx_aux / I3 - Tz / I3)
    return sp.Matrix([dpsi, dtheta, dphi, dy2, dy4, dy6, dy7, dy8, dy9])


def scilab_linear_matrices(x0: np.ndarray = params.X0) -> tuple[np.ndarray, np.ndarray]:
    """A, B from the closed-form coefficients of Appendix A lines 207-249 (same formulas as the text's 5.43)."""
    I1, I2, I3, J = params.IX, params.IY, params.IZ, params.JW
    thetap, phip = float(x0[1]), float(x0[2])
    hxp, hyp, hzp = (float(v) for v in x0[6:9])
    c, s, tn = np.cos, np.sin, np.tan

    def csc(v: float) -> float:
        return 1.0 / np.sin(v)

    def cotg(v: float) -> float:
        return 1.0 / np.tan(v)

    a44 = ((csc(thetap) * (hyp * c(thetap) - hzp * c(phip) * s(thetap)) * s(phip)) / I1
           + (c(phip) * csc(thetap) * (-hxp * c(thetap) + hzp * s(thetap) * s(phip))) / I2)
    a45 = (hzp * c(phip) ** 2 * csc(thetap)) / I2 + (hzp * csc(thetap) * s(phip) ** 2) / I1
    a46 = -((hxp * c(phip) * csc(thetap)) / I2) + (hyp * csc(thetap) * s(phip)) / I1
    a54 = (-((s(phip) * (-hxp * c(thetap) + hzp * s(phip) * s(thetap))) / I2)
           - (s(phip) * (hyp * c(thetap) - hzp * c(phip) * s(thetap)) * tn(phip)) / I1)
    a55 = -((hzp * c(phip) * s(phip)) / I2) - (hzp * s(phip) ** 2 * tn(phip)) / I1
    a56 = (hxp * s(phip)) / I2 - (hyp * s(phip) * tn(phip)) / I1
    a64 = (-((cotg(thetap) * s(phip) * (hyp * c(thetap) - hzp * c(phip) * s(thetap))) / I1)
           + (hxp * c(phip) * s(thetap) - hyp * s(phip) * s(thetap)) / I3
           - (c(phip) * cotg(thetap) * (-hxp * c(thetap) + hzp * s(phip) * s(thetap))) / I2)
    a65 = (-((hzp * c(phip) ** 2 * cotg(thetap)) / I2) - (hzp * cotg(thetap) * s(phip) ** 2) / I1
           + (-hyp * c(phip) - hxp * s(phip)) / I3)
    a66 = (hxp * c(phip) * cotg(thetap)) / I2 - (hyp * cotg(thetap) * s(phip)) / I1
    a74 = -J * ((hyp * c(thetap)) / I1 - (hzp * c(phip) * s(thetap)) / I1)
    a75 = -((hzp * J * s(phip)) / I1)
    a76 = -((hyp * J) / I1)
    a84 = -J * (-((hxp * c(thetap)) / I2) + (hzp * s(phip) * s(thetap)) / I2)
    a85 = -((hzp * J * c(phip)) / I2)
    a86 = (hxp * J) / I2
    a94 = -J * ((hxp * c(phip) * s(thetap)) / I3 - (hyp * s(phip) * s(thetap)) / I3)
    a95 = -J * (-((hyp * c(phip)) / I3) - (hxp * s(phip)) / I3)
    a96 = 0.0
    b41 = -((csc(thetap) * s(phip)) / I1)
    b42 = -((c(phip) * csc(thetap)) / I2)
    b51 = (s(phip) * tn(phip)) / I1
    b52 = s(phip) / I2
    b61 = (cotg(thetap) * s(phip)) / I1
    b62 = (c(phip) * cotg(thetap)) / I2
    b63 = -(1 / I3)
    b71, b82, b93 = 1 + J / I1, 1 + J / I2, 1 + J / I3
    A = np.zeros((9, 9))
    A[0, 3] = A[1, 4] = A[2, 5] = 1.0
    A[3, 3:6] = [a44, a45, a46]
    A[4, 3:6] = [a54, a55, a56]
    A[5, 3:6] = [a64, a65, a66]
    A[6, 3:6] = [a74, a75, a76]
    A[7, 3:6] = [a84, a85, a86]
    A[8, 3:6] = [a94, a95, a96]
    B = np.zeros((9, 3))
    B[3, :2] = [b41, b42]
    B[4, :2] = [b51, b52]
    B[5, :] = [b61, b62, b63]
    B[6, 0], B[7, 1], B[8, 2] = b71, b82, b93
    return A, B


def scilab_linear_as_coded(x0: np.ndarray = params.X0) -> tuple[np.ndarray, np.ndarray]:
    """The A, B actually integrated by ``diff_eq_linear`` (Appendix A line 290: a36 = 1 in place of a66)."""
    A, B = scilab_linear_matrices(x0)
    A = A.copy()
    A[5, 5] = A[2, 5]  # dy(6) = ... + a36*(dphi - dphip) + ...
    return A, B


def mathematica_taylor(A: np.ndarray, dt: float = params.DT, n: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Appendix B lines 53-60 verbatim: Phi = I + sum_{k=1..n}, Gamma = I dt + sum_{k=1..n} (n + 1 terms)."""
    Phi = np.eye(9)
    Gamma = np.eye(9) * dt
    for k in range(1, n + 1):
        Ak = np.linalg.matrix_power(A, k)
        Phi = Phi + Ak * dt ** k / float(np.prod(np.arange(1, k + 1)))
        Gamma = Gamma + Ak * dt ** (k + 1) / float(np.prod(np.arange(1, k + 2)))
    return Phi, Gamma
