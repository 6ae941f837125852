"""Gain synthesis of the robust H-infinity PD-type / PID-type laws of [001 3.3.2.1-3.3.2.4].

LMI feasibility (3.13, 3.15; 3.13, 3.21, 3.22) with cvxpy + Clarabel inside the simulated-annealing search
over (b1, b2, gamma, sigma_eta, sigma_omega) with the settings of [001 Table 4.6] and the IAE (3.27).
Importable: ``adcs_harness.synthesis.run(out_dir, reduced=False)``; CLI: ``tools/synthesis --out DIR``
(or ``python -m adcs_harness.synthesis``).
"""

from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from . import anneal, lmi

__all__ = ["anneal", "lmi", "run", "run_law"]


def run_law(law: str, cache_dir: str, build: str | None, reduced: bool) -> dict[str, Any]:
    """One annealing chain (runs sequentially: each step depends on the last)."""
    from ..seeds import runs

    from .closed_loop import Evaluator

    st = anneal.Settings.reduced() if reduced else anneal.Settings()
    runner = runs.Runner(Path(cache_dir), Path(build) if build else None, jobs=1, progress=False)
    res = anneal.anneal(law, Evaluator(law, runner, st), st)
    d = res.to_json()
    d["runs"] = {"ran": runner.ran, "reused": runner.reused}
    return d


def run(out_dir: Path, reduced: bool = False, cache_dir: Path | None = None, build: Path | None = None,
        jobs: int = 2) -> dict[str, Any]:
    """Both chains (in parallel when jobs > 1), the printed-gain LMI check, synthesis.json, Fig 4.5 PNG."""
    out_dir.mkdir(parents=True, exist_ok=True)
    cache = cache_dir or (out_dir / "cache")
    cache.mkdir(parents=True, exist_ok=True)
    laws = ["robust_pd", "robust_pid"]
    args = [(law, str(cache), str(build) if build else None, reduced) for law in laws]
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=min(jobs, 2)) as ex:
            chains = list(ex.map(run_law, *zip(*args)))
    else:
        chains = [run_law(*a) for a in args]
    out: dict[str, Any] = {"reduced": reduced, "chains": {c["law"]: c for c in chains},
                           "printed_check": lmi.check_printed()}
    # Do the gains found satisfy the LMIs (re-checked numerically, independent of the solver's status)?
    for c in chains:
        if c["best_gains"]:
            g = lmi.Gains(**c["best_gains"])
            c["best_check"] = lmi.check(c["law"], g, lmi.Params.from_array(c["best_lambda"]))
    results = []
    for c in chains:
        r = anneal.Result(c["law"], anneal.Settings(**c["settings"]))
        for s in c["steps"]:
            r.steps.append(anneal.Step(**{**s, "iae": _inf(s["iae"]), "current_iae": _inf(s["current_iae"]),
                                          "best_iae": _inf(s["best_iae"])}))
        results.append(r)
    anneal.plot_convergence(results, out_dir / "synthesis_convergence.png")
    (out_dir / "synthesis.json").write_text(json.dumps(out, indent=1, default=_json_default) + "\n")
    return out


def _inf(x: float | None) -> float:
    return float("inf") if x is None else float(x)


def _json_default(o: Any) -> Any:
    if hasattr(o, "item"):
        return o.item()
    if isinstance(o, bool):
        return bool(o)
    raise TypeError(type(o).__name__)
