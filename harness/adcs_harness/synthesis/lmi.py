"""LMI conditions of the robust H-infinity PD-type and PID-type laws [001 3.3.2.1-3.3.2.2].

PD-type: (3.13) K_p1 > 0, k_p2 > 0, K_d1 > 0 and (3.15)
    F = [[2 K_p1, b1 J], [*, b2 J]] > 0,   2 k_p2 I > K_p1 > k_p2 I,   R > 0,
    R - Sigma^T Sigma - W^T W / (4 gamma^2) >= 0,
    R = [[(b1/b2)(2 k_p2 I - K_p1), (b1/(2 b2)) K_d1], [*, K_d1 - 1.5 b1 ||J||_2 I]],
    W = [b1 I, b2 I],  Sigma = diag(pi sigma_eta I, sigma_omega I).
PID-type: (3.13), (3.21) k_i > 0 and (3.22), the same with
    F' = [[2 K_p1, b1 J, b2 k_i I], [*, b2 J, 0], [*, *, b1 k_i I]] > 0,
    R' = R - diag((b2 + b2^2/(4 b1)) k_i I, (b2^2/(16 b1)) k_i I).

K_p1 and K_d1 are restricted to the structure of the printed gains [001 4.3, 4.4] (one diagonal value, one
off-diagonal value: d I + o (1 1^T - I)), which is also the only form the flight core's configuration keys
accept ("diagonal,off_diagonal", docs/controllers.md). Strict inequalities are imposed with a margin
``eps`` (times I).

The thesis poses the LMIs as a feasibility problem and does not say which feasible point it took. Here the
point is made unique by an objective (an assumption, stated in docs/seeds.md): the smallest gains,
min tr(K_p1) + 3 k_p2 + tr(K_d1); for the PID-type law k_i is then the largest value the LMIs allow with the
other gains inside ``pid_budget`` times that minimum (otherwise min-gains drives k_i to eps and the law is a
PD-type one).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

J_UYS1 = np.diag([0.1521, 0.1521, 0.0375])  # [001 3.1]


@dataclass(frozen=True)
class Params:
    """The design parameters lambda = (b1, b2, gamma, sigma_eta, sigma_omega) of [001 3.3.2.3]."""

    b1: float
    b2: float
    gamma: float
    sigma_eta: float
    sigma_omega: float

    def as_array(self) -> NDArray[np.float64]:
        return np.array([self.b1, self.b2, self.gamma, self.sigma_eta, self.sigma_omega])

    @staticmethod
    def from_array(a: Any) -> "Params":
        v = [float(x) for x in a]
        return Params(*v)

    def positive(self) -> bool:
        return bool(np.all(self.as_array() > 0) and np.all(np.isfinite(self.as_array())))


@dataclass
class Gains:
    """Gains of (3.11)/(3.20) in the structured form d I + o (1 1^T - I)."""

    Kp1_diag: float
    Kp1_off: float
    kp2: float
    Kd1_diag: float
    Kd1_off: float
    b1: float
    b2: float
    ki: float = 0.0

    @staticmethod
    def struct(d: float, o: float) -> NDArray[np.float64]:
        return d * np.eye(3) + o * (np.ones((3, 3)) - np.eye(3))

    @property
    def Kp1(self) -> NDArray[np.float64]:
        return self.struct(self.Kp1_diag, self.Kp1_off)

    @property
    def Kd1(self) -> NDArray[np.float64]:
        return self.struct(self.Kd1_diag, self.Kd1_off)

    def fsw_entries(self, law: str) -> dict[str, Any]:
        """[fsw] scenario keys of this gain set for law robust_pd or robust_pid (docs/controllers.md)."""
        p = "robust_pd" if law == "robust_pd" else "robust_pid"
        out: dict[str, Any] = {
            f"{p}_Kp1": [self.Kp1_diag, self.Kp1_off],
            f"{p}_kp2": self.kp2,
            f"{p}_Kd1": [self.Kd1_diag, self.Kd1_off],
            f"{p}_b2": self.b2,
        }
        if p == "robust_pid":
            out[f"{p}_b1"] = self.b1
            out[f"{p}_ki"] = self.ki
        return out


# Printed gains [001 4.3] (PD-type: b1, gamma, sigmas not printed) and [001 4.4] (PID-type: gamma, sigmas
# not printed). Transcribed data.
PRINTED_PD = Gains(1.8721e6, -0.1969e6, 1.3787e6, 1.8261e6, 1.0435e6, b1=float("nan"), b2=16.1222)
PRINTED_PID = Gains(1.1004e9, -0.0968e9, 8.6713e8, 1.3318e9, 0.8636e9, b1=19.2771, b2=265.8488, ki=13324.0)


def _blocks(law: str, Kp1: Any, kp2: Any, Kd1: Any, ki: Any, lam: Params, J: NDArray[np.float64],
            bmat: Any, eye: Any, zeros: Any) -> dict[str, Any]:
    """The matrices of (3.15)/(3.22) built with a block constructor (numpy or cvxpy)."""
    b1, b2 = lam.b1, lam.b2
    nJ = float(np.linalg.norm(J, 2))
    I3 = eye
    if law == "robust_pd":
        F = bmat([[2 * Kp1, b1 * J], [b1 * J, b2 * J]])
        r11 = (b1 / b2) * (2 * kp2 * I3 - Kp1)
        r22 = Kd1 - 1.5 * b1 * nJ * I3
    else:
        F = bmat([[2 * Kp1, b1 * J, b2 * ki * I3], [b1 * J, b2 * J, zeros], [b2 * ki * I3, zeros, b1 * ki * I3]])
        r11 = (b1 / b2) * (2 * kp2 * I3 - Kp1) - (b2 + b2 ** 2 / (4 * b1)) * ki * I3
        r22 = Kd1 - 1.5 * b1 * nJ * I3 - (b2 ** 2 / (16 * b1)) * ki * I3
    R = bmat([[r11, (b1 / (2 * b2)) * Kd1], [(b1 / (2 * b2)) * Kd1, r22]])
    W = np.hstack([b1 * np.eye(3), b2 * np.eye(3)])
    Sig = np.diag([np.pi * lam.sigma_eta] * 3 + [lam.sigma_omega] * 3)
    L = Sig.T @ Sig + W.T @ W / (4.0 * lam.gamma ** 2)
    return {"F": F, "R": R, "L": L, "box_lo": Kp1 - kp2 * I3, "box_hi": 2 * kp2 * I3 - Kp1}


@dataclass
class SynthesisResult:
    feasible: bool
    status: str
    gains: Gains | None
    solve_s: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)


def synthesise(law: str, lam: Params, J: NDArray[np.float64] = J_UYS1, eps: float = 1e-3,
               pid_budget: float = 2.0, solver: str = "CLARABEL") -> SynthesisResult:
    """Solve the LMI problem of ``law`` (robust_pd: 3.13 + 3.15; robust_pid: 3.13 + 3.21 + 3.22) for lam."""
    import time
    import warnings

    import cvxpy as cp

    if law not in ("robust_pd", "robust_pid"):
        raise ValueError(f"law must be robust_pd or robust_pid, got {law!r}")
    if not lam.positive():
        return SynthesisResult(False, "non-positive parameter", None)
    t0 = time.perf_counter()
    ones_off = np.ones((3, 3)) - np.eye(3)
    pd_, po, kp2, dd, do = (cp.Variable() for _ in range(5))
    Kp1 = pd_ * np.eye(3) + po * ones_off
    Kd1 = dd * np.eye(3) + do * ones_off
    ki = cp.Variable() if law == "robust_pid" else 0.0
    m = _blocks(law, Kp1, kp2, Kd1, ki, lam, J, cp.bmat, np.eye(3), np.zeros((3, 3)))

    def sym(x: Any) -> Any:
        return (x + x.T) / 2

    nF = 6 if law == "robust_pd" else 9
    cons = [
        sym(Kp1) >> eps * np.eye(3), kp2 >= eps, sym(Kd1) >> eps * np.eye(3),       # (3.13)
        sym(m["F"]) >> eps * np.eye(nF),
        sym(m["box_lo"]) >> eps * np.eye(3), sym(m["box_hi"]) >> eps * np.eye(3),
        sym(m["R"]) >> eps * np.eye(6),
        sym(m["R"] - m["L"]) >> 0,
    ]
    if law == "robust_pid":
        cons.append(ki >= eps)                                                       # (3.21)
    size = 3 * pd_ + 3 * kp2 + 3 * dd
    prob = cp.Problem(cp.Minimize(size), cons)
    # "optimal_inaccurate" is accepted only if the numeric re-check below passes: silence cvxpy's warning.
    warnings.filterwarnings("ignore", message="Solution may be inaccurate", category=UserWarning)
    try:
        prob.solve(solver=solver)
    except cp.error.SolverError as exc:
        return SynthesisResult(False, f"solver error: {exc}", None, time.perf_counter() - t0)
    if prob.status not in ("optimal", "optimal_inaccurate"):
        return SynthesisResult(False, str(prob.status), None, time.perf_counter() - t0)
    info: dict[str, Any] = {"min_size": float(prob.value)}
    if law == "robust_pid":
        prob2 = cp.Problem(cp.Maximize(ki), cons + [size <= pid_budget * float(prob.value)])
        try:
            prob2.solve(solver=solver)
        except cp.error.SolverError as exc:
            return SynthesisResult(False, f"solver error (k_i stage): {exc}", None, time.perf_counter() - t0)
        if prob2.status not in ("optimal", "optimal_inaccurate"):
            return SynthesisResult(False, f"k_i stage: {prob2.status}", None, time.perf_counter() - t0)
        info["ki_stage"] = str(prob2.status)
    g = Gains(float(pd_.value), float(po.value), float(kp2.value), float(dd.value), float(do.value),
              b1=lam.b1, b2=lam.b2, ki=float(ki.value) if law == "robust_pid" else 0.0)  # type: ignore[union-attr]
    chk = check(law, g, lam, J)
    info["check"] = chk
    ok = chk["all"]
    return SynthesisResult(bool(ok), str(prob.status), g, time.perf_counter() - t0, info)


def _min_eig(M: NDArray[np.float64]) -> float:
    return float(np.min(np.linalg.eigvalsh((M + M.T) / 2)))


def check(law: str, g: Gains, lam: Params, J: NDArray[np.float64] = J_UYS1, tol: float = -1e-9) -> dict[str, Any]:
    """Evaluate every condition for numeric gains: minimum eigenvalues (> 0 means satisfied)."""
    m = _blocks(law, g.Kp1, g.kp2, g.Kd1, g.ki, lam, J, np.block, np.eye(3), np.zeros((3, 3)))
    scale = max(abs(g.kp2), 1.0)
    e = {
        "Kp1>0": _min_eig(g.Kp1), "kp2>0": g.kp2, "Kd1>0": _min_eig(g.Kd1),
        "F>0": _min_eig(m["F"]), "Kp1>kp2 I": _min_eig(m["box_lo"]), "2kp2 I>Kp1": _min_eig(m["box_hi"]),
        "R>0": _min_eig(m["R"]), "R-S'S-W'W/4g^2>=0": _min_eig(m["R"] - m["L"]),
    }
    if law == "robust_pid":
        e["ki>0"] = g.ki
    strict = {k: v > 0 for k, v in e.items() if k != "R-S'S-W'W/4g^2>=0"}
    strict["R-S'S-W'W/4g^2>=0"] = e["R-S'S-W'W/4g^2>=0"] >= tol * scale
    return {"min_eig": e, "satisfied": strict, "all": all(strict.values())}


def gamma_min(law: str, g: Gains, lam: Params, J: NDArray[np.float64] = J_UYS1) -> float:
    """Smallest gamma for which the last condition of (3.15)/(3.22) holds with lam's sigmas (inf if none).

    R - S'S - W'W/(4 g^2) >= 0  <=>  W'W/(4 g^2) <= R - S'S  (needs R - S'S > 0):
    1/(4 g^2) <= 1 / lambda_max((R - S'S)^-1/2 W'W (R - S'S)^-1/2).
    """
    m = _blocks(law, g.Kp1, g.kp2, g.Kd1, g.ki, lam, J, np.block, np.eye(3), np.zeros((3, 3)))
    W = np.hstack([lam.b1 * np.eye(3), lam.b2 * np.eye(3)])
    Sig = np.diag([np.pi * lam.sigma_eta] * 3 + [lam.sigma_omega] * 3)
    A = m["R"] - Sig.T @ Sig
    A = (A + A.T) / 2
    w, V = np.linalg.eigh(A)
    if np.min(w) <= 0:
        return float("inf")
    Ai = V @ np.diag(w ** -0.5) @ V.T
    lmax = float(np.max(np.linalg.eigvalsh(Ai @ W.T @ W @ Ai)))
    return 0.5 * float(np.sqrt(lmax))


def check_printed(J: NDArray[np.float64] = J_UYS1) -> dict[str, Any]:
    """Do the printed gains [001 4.3, 4.4] satisfy the LMIs? What can be checked given the omitted values."""
    out: dict[str, Any] = {}
    lam0 = Params(4.0, 40.0, 0.4, 3.0, 1.0)  # lambda^(0) of [001 Table 4.6], for the sigma-dependent check
    # PD-type: b1, gamma, sigma_eta, sigma_omega are not printed. Scan b1 for F > 0 and R > 0; then the
    # smallest gamma with sigma -> 0 and with the sigmas of lambda^(0).
    g = PRINTED_PD
    b1_grid = np.logspace(-3, 3, 601)
    rows = []
    for b1 in b1_grid:
        lam = Params(float(b1), g.b2, 1.0, 1e-12, 1e-12)
        gg = Gains(g.Kp1_diag, g.Kp1_off, g.kp2, g.Kd1_diag, g.Kd1_off, b1=float(b1), b2=g.b2)
        c = check("robust_pd", gg, lam, J)
        ok = {k: v for k, v in c["satisfied"].items() if k != "R-S'S-W'W/4g^2>=0"}
        if all(ok.values()):
            rows.append((float(b1), gamma_min("robust_pd", gg, lam, J),
                         gamma_min("robust_pd", gg, Params(float(b1), g.b2, 1.0, lam0.sigma_eta, lam0.sigma_omega), J)))
    gi = Gains(g.Kp1_diag, g.Kp1_off, g.kp2, g.Kd1_diag, g.Kd1_off, b1=1.0, b2=g.b2)
    indep = check("robust_pd", gi, Params(1.0, g.b2, 1.0, 1e-12, 1e-12), J)["min_eig"]
    out["robust_pd"] = {
        "omitted": ["b1", "gamma", "sigma_eta", "sigma_omega"],
        "b1_independent": {k: indep[k] for k in ("Kp1>0", "kp2>0", "Kd1>0", "Kp1>kp2 I", "2kp2 I>Kp1")},
        "b1_feasible_range": [rows[0][0], rows[-1][0]] if rows else None,
        "gamma_min_sigma0": min(r[1] for r in rows) if rows else None,
        "gamma_min_sigma_lambda0": min(r[2] for r in rows) if rows else None,
        "b1_at_gamma_min_sigma0": min(rows, key=lambda r: r[1])[0] if rows else None,
    }
    # PID-type: gamma, sigma_eta, sigma_omega not printed; b1, b2, k_i are.
    g = PRINTED_PID
    lam = Params(g.b1, g.b2, 1.0, 1e-12, 1e-12)
    c = check("robust_pid", g, lam, J)
    out["robust_pid"] = {
        "omitted": ["gamma", "sigma_eta", "sigma_omega"],
        "min_eig_sigma0": c["min_eig"],
        "all_but_last_satisfied": all(v for k, v in c["satisfied"].items() if k != "R-S'S-W'W/4g^2>=0"),
        "gamma_min_sigma0": gamma_min("robust_pid", g, lam, J),
        "gamma_min_sigma_lambda0": gamma_min("robust_pid", g, Params(g.b1, g.b2, 1.0, lam0.sigma_eta,
                                                                     lam0.sigma_omega), J),
    }
    return out
