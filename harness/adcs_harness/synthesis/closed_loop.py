"""Closed-loop IAE of a gain set: the flight core + plant simulator over the in-process link (cached runs)."""

from __future__ import annotations

from typing import Any

from ..seeds import runs, scenario_io

from . import lmi
from .anneal import Settings, iae

# Base of the tuning runs: the nominal robust scenario (no disturbance, EKF, S3S noise as 1-sigma sampled
# every 10 ms, initial condition of (3.27)). The thesis writes tau_EXT in (3.27) but gives no value for it:
# assumption, tau_EXT = 0 (the nominal first simulation of [001 4.3]).
BASE = {"robust_pd": "uys1_robust_pd", "robust_pid": "uys1_robust_pid"}


def scenario(law: str, gains: lmi.Gains, t_max_s: float) -> dict[str, Any]:
    base = scenario_io.load(BASE[law])
    fsw = {"estimator": base["fsw"].get("estimator", "ekf"), "controller": law, **gains.fsw_entries(law)}
    return scenario_io.derive(base, {"simulation.duration_s": float(t_max_s), "fsw": fsw,
                                     "meta.name": f"synthesis_{law}"})


class Evaluator:
    """Callable gains -> IAE, running through a seeds Runner (parallel-safe cache, same build hash rules)."""

    def __init__(self, law: str, runner: runs.Runner, settings: Settings) -> None:
        self.law, self.runner, self.settings = law, runner, settings
        self.n = 0

    def __call__(self, gains: lmi.Gains) -> float:
        self.n += 1
        sc = scenario(self.law, gains, self.settings.t_max_s)
        job = runs.job_from(f"syn_{self.law}_{self.n}", sc)
        s = self.runner.run([job], desc=f"synthesis {self.law}")[job.name]
        return iae(s.t, s.qe, self.settings.t_min_s, self.settings.t_max_s)
