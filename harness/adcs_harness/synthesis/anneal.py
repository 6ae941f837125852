"""Simulated-annealing search over lambda = (b1, b2, gamma, sigma_eta, sigma_omega) [001 3.3.2.4].

Algorithm as printed: start from lambda^(0) (feasible), T = T^(0); propose lambda_new = lambda + delta,
delta ~ N(0, T) (T diagonal: variances); simulate to T_MAX and compute the IAE (3.27); accept when
dE = eps_new - eps <= 0, else with probability exp(-dE / trace(T)); then T = exp(-k/d) T^(0).
A proposal with a non-positive parameter (the constraints of 3.27) or an infeasible LMI problem has
eps_new = inf and is rejected (assumption: the thesis does not say what it does with them; they count as
iterations). The closed loop is simulated by the flight core and the plant simulator over the in-process link.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import lmi

# [001 Table 4.6] (transcribed): lambda^(0) = diag{4, 40, 0.4, 3, I3}, T^(0) = diag{lambda^(0) / 3},
# T_MAX = 300 s, T_MIN = 100 s, IAE criterion, 120 iterations, decay factor 10.
LAMBDA0 = (4.0, 40.0, 0.4, 3.0, 1.0)


@dataclass
class Settings:
    lambda0: tuple[float, ...] = LAMBDA0
    T0_factor: float = 1.0 / 3.0
    t_max_s: float = 300.0
    t_min_s: float = 100.0
    iterations: int = 120
    decay: float = 10.0
    seed: int = 1

    @staticmethod
    def reduced() -> "Settings":
        """Fast mode for tests: 4 iterations, 120 s runs, IAE over [60, 120] s."""
        return Settings(iterations=4, t_max_s=120.0, t_min_s=60.0)


@dataclass
class Step:
    k: int
    lam: list[float]
    feasible: bool
    iae: float
    accepted: bool
    current_iae: float
    best_iae: float
    trace_T: float


@dataclass
class Result:
    law: str
    settings: Settings
    steps: list[Step] = field(default_factory=list)
    best_lam: list[float] | None = None
    best_iae: float = math.inf
    best_gains: lmi.Gains | None = None
    lambda0_feasible: bool = False
    lambda0_iae: float = math.inf

    def to_json(self) -> dict[str, Any]:
        return {
            "law": self.law, "settings": asdict(self.settings),
            "lambda0_feasible": self.lambda0_feasible, "lambda0_iae": _f(self.lambda0_iae),
            "best_lambda": self.best_lam, "best_iae": _f(self.best_iae),
            "best_gains": asdict(self.best_gains) if self.best_gains else None,
            "steps": [{**asdict(s), "iae": _f(s.iae), "current_iae": _f(s.current_iae), "best_iae": _f(s.best_iae)}
                      for s in self.steps],
        }


def _f(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def iae(t: np.ndarray, qe: np.ndarray, t_min: float, t_max: float) -> float:
    """IAE of (3.27): sum over i = 1..3 of the integral of |q_e,i| over [T_MIN, T_MAX] (trapezoid)."""
    sel = (t >= t_min) & (t <= t_max)
    if sel.sum() < 2:
        raise ValueError(f"no samples in [{t_min}, {t_max}] s")
    return float(sum(np.trapezoid(np.abs(qe[sel, i]), t[sel]) for i in range(3)))


Evaluator = Callable[[lmi.Gains], float]


def anneal(law: str, simulate: Evaluator, settings: Settings | None = None,
           on_step: Callable[[Step], None] | None = None) -> Result:
    """Run the search; simulate(gains) returns the IAE of one closed-loop run with those gains."""
    st = settings or Settings()
    rng = np.random.default_rng(st.seed)
    lam0 = np.array(st.lambda0, dtype=float)
    T0 = st.T0_factor * lam0  # diagonal of T^(0)
    res = Result(law, st)

    def evaluate(lam: np.ndarray) -> tuple[bool, float, lmi.Gains | None]:
        p = lmi.Params.from_array(lam)
        if not p.positive():
            return False, math.inf, None
        syn = lmi.synthesise(law, p)
        if not syn.feasible or syn.gains is None:
            return False, math.inf, None
        return True, float(simulate(syn.gains)), syn.gains

    ok, e0, g0 = evaluate(lam0)
    res.lambda0_feasible, res.lambda0_iae = ok, e0
    lam, eps = lam0.copy(), e0
    res.best_lam, res.best_iae, res.best_gains = lam0.tolist(), e0, g0
    T = T0.copy()
    s0 = Step(0, lam0.tolist(), ok, e0, True, eps, res.best_iae, float(T.sum()))
    res.steps.append(s0)
    if on_step:
        on_step(s0)
    for k in range(1, st.iterations + 1):
        cand = lam + rng.normal(0.0, np.sqrt(T))
        u = rng.random()  # drawn every iteration so the random stream does not depend on the outcomes
        ok, e_new, g = evaluate(cand)
        dE = e_new - eps
        if not math.isfinite(e_new):
            acc = False
        elif dE <= 0:
            acc = True
        else:
            acc = bool(u < math.exp(-dE / float(T.sum())))
        if acc:
            lam, eps = cand, e_new
        if math.isfinite(e_new) and e_new < res.best_iae:
            res.best_lam, res.best_iae, res.best_gains = cand.tolist(), e_new, g
        step = Step(k, cand.tolist(), ok, e_new, acc, eps, res.best_iae, float(T.sum()))
        res.steps.append(step)
        if on_step:
            on_step(step)
        T = math.exp(-k / st.decay) * T0
    return res


def plot_convergence(results: list[Result], path: Path) -> Path:
    """The convergence curve (the thesis's Fig 4.5): current and best IAE per iteration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    for r in results:
        k = [s.k for s in r.steps]
        cur = [s.current_iae if math.isfinite(s.current_iae) else np.nan for s in r.steps]
        best = [s.best_iae if math.isfinite(s.best_iae) else np.nan for s in r.steps]
        ax.semilogy(k, cur, lw=1, label=f"{r.law}: accepted (epsilon)")
        ax.semilogy(k, best, "--", lw=1, label=f"{r.law}: best")
    ax.set_xlabel("iteration k")
    ax.set_ylabel("IAE (3.27) [s]")
    ax.set_title("Simulated annealing convergence (cf. [001 Fig 4.5])")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
