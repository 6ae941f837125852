"""Parameters of the CBERS-4 case [000 6.1, Table 1-3, Appendix A] and the four open-loop inputs."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

IX = 9840.05  # kg m^2 [000 Table 1]
IY = 9558.05
IZ = 2520.89
JW = 0.68  # wheel axial inertia [000 Table 3, 5.28]

# Operating point [000 6.1]; state x = [psi, theta, phi, dpsi, dtheta, dphi, hx, hy, hz] (thesis 5.4 order).
X0 = np.array([0.0, 1e-3, 1e-3, 0.0, 0.0, 0.0, 10.0, 10.0, 10.0])
U0 = np.zeros(3)

DT = 0.01  # s, [000 6.4] and Appendix B line 54
N_TERMS = 10  # Taylor terms [000 6.6-6.7]
T_FINAL = 2.0  # s, Appendix A line 14
BODE_F_HZ = (0.01, 100.0)  # Appendix A lines 384-385 (Scilab bode takes Hz)

STATE_NAMES = ["psi", "theta", "phi", "dpsi", "dtheta", "dphi", "hx", "hy", "hz"]
INPUT_NAMES = ["Tx", "Ty", "Tz"]


@dataclass(frozen=True)
class Input:
    """One of the four open-loop torque inputs of Appendix A (same torque on the three wheels)."""

    key: str
    entrada: int  # the `entrada` switch of Appendix A
    label: str
    figure: str  # thesis figure showing it ('' when none)
    scalar: Callable[[float], float]
    breakpoints: tuple[float, ...]  # discontinuities inside (0, T_FINAL)

    def torque(self, t: float) -> np.ndarray:
        v = self.scalar(t)
        return np.array([v, v, v])


INPUTS: tuple[Input, ...] = (
    Input("constant", 0, "12 N m constant", "Fig. 8", lambda t: 12.0, ()),
    Input("step", 1, "12 N m, 24 N m from 0.5 s", "", lambda t: 12.0 if t < 0.5 else 24.0, (0.5,)),
    Input("impulse", 2, "680 N m for 0.02 s", "Fig. 9", lambda t: 680.0 if t < 0.02 else 0.0, (0.02,)),
    Input("sine", 3, "12 sin(10 t) N m", "Fig. 10", lambda t: 12.0 * float(np.sin(10.0 * t)), ()),
)


def input_by_key(key: str) -> Input:
    for i in INPUTS:
        if i.key == key:
            return i
    raise ValueError(f"unknown CBERS-4 input {key!r} (one of {', '.join(i.key for i in INPUTS)})")
