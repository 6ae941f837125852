"""Run many scenarios in parallel (in-process link), cache each run's series by content, variant and build.

A run is reused only when the scenario text, the variant and the SHA-256 of the sim node binary (which links
the flight core for the in-process link) are all unchanged: the cache key is the hash of the three.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np
from numpy.typing import NDArray

from .. import analysis, quat, telemetry
from ..metrics import wheel_power_W
from ..paths import build_dir
from . import scenario_io


@dataclass(frozen=True)
class Job:
    """One closed-loop run: a scenario (as TOML text) and the variant to run it with."""

    name: str
    toml: str
    variant: str = "f64"


@dataclass
class Series:
    """Per-step series of a run kept in the cache (truth at the start of each FSW step)."""

    t: NDArray[np.float64]
    qe: NDArray[np.float64]       # true error quaternion q_true^-1 (x) q_ref [001 3.9], q4 >= 0
    qe_est: NDArray[np.float64]   # error quaternion the FSW sees, q_est^-1 (x) q_ref
    w: NDArray[np.float64]        # true body rate [rad/s]
    power: NDArray[np.float64]    # mechanical wheel power sum |tau w| [W]
    h_peak: float                 # peak |wheel momentum| [N m s]
    wall_s: float

    @property
    def axes_deg(self) -> NDArray[np.float64]:
        """Per-axis error 2 q_e,i q_e,4 [001 3.10], degrees (x yaw, y pitch, z roll)."""
        return quat.small_angle_deg(self.qe)

    @property
    def angle_deg(self) -> NDArray[np.float64]:
        return quat.angle_deg(self.qe)


def binary_hash(variant: str, build: Path) -> str:
    exe = build / "sim" / f"adcs_sim_node_{variant}"
    h = hashlib.sha256()
    with open(exe, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def cache_key(job: Job, bin_hash: str) -> str:
    return hashlib.sha256(f"{job.toml}\0{job.variant}\0{bin_hash}".encode()).hexdigest()[:32]


def _run_one(job: Job, build: str, cache_dir: str, bin_hash: str) -> tuple[str, str, bool]:
    """Worker: run (or reuse) one job; returns (name, cache file, reused)."""
    from .. import runner

    key = cache_key(job, bin_hash)
    path = Path(cache_dir) / f"{key}.npz"
    if path.is_file():
        return job.name, str(path), True
    os.environ["ADCS_BUILD_DIR"] = build
    tmp = Path(tempfile.mkdtemp(prefix="seeds_", dir=cache_dir))
    try:
        scen = tmp / f"{job.name.replace(':', '_').replace('/', '_')}.toml"
        scen.write_text(job.toml)
        runner.execute(scen, tmp / "run", job.variant, "inproc", Path(build))
        summary = json.loads((tmp / "run" / "sim_summary.json").read_text())
        tables = telemetry.read_log(tmp / "run" / "run.lcmlog")
        s = analysis.series(tables, analysis.run_q_ref(tmp / "run"))
        qe = s.err_true
        qe = np.where(qe[:, 3:4] < 0, -qe, qe)
        qe_fsw = quat.error(s.q_est, s.q_ref)  # the error the FSW acts on
        qe_fsw = np.where(qe_fsw[:, 3:4] < 0, -qe_fsw, qe_fsw)
        power = wheel_power_W(s.torque_wheel, s.wheel_speed)
        h_peak = float(np.max(np.abs(s.h_wheel))) if s.h_wheel.size else 0.0
        part = path.with_suffix(".part.npz")
        np.savez_compressed(part, t=s.t_s, qe=qe, qe_est=qe_fsw, w=s.w_true, power=power,
                            h_peak=np.array(h_peak), wall_s=np.array(float(summary["wall_s"])))
        os.replace(part, path)
        return job.name, str(path), False
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def load_series(path: Path) -> Series:
    with np.load(path) as z:
        return Series(t=z["t"], qe=z["qe"], qe_est=z["qe_est"], w=z["w"], power=z["power"],
                      h_peak=float(z["h_peak"]), wall_s=float(z["wall_s"]))


@dataclass
class Runner:
    """Parallel runner with a content-addressed cache under cache_dir."""

    cache_dir: Path
    build: Path | None = None
    jobs: int | None = None
    progress: bool = True

    def __post_init__(self) -> None:
        self.build = (self.build or build_dir()).resolve()
        os.environ["ADCS_BUILD_DIR"] = str(self.build)
        self.cache_dir = Path(self.cache_dir)
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        self.jobs = max(1, self.jobs or (os.cpu_count() or 1))
        self._hash: dict[str, str] = {}
        self.reused = 0
        self.ran = 0

    def bin_hash(self, variant: str) -> str:
        if variant not in self._hash:
            assert self.build is not None
            self._hash[variant] = binary_hash(variant, self.build)
        return self._hash[variant]

    def run(self, jobs: Iterable[Job], desc: str = "runs") -> dict[str, Series]:
        """Run every job (in parallel, reusing cached runs); returns name -> series."""
        todo = list(jobs)
        names = [j.name for j in todo]
        if len(set(names)) != len(names):
            raise ValueError("job names must be unique")
        out: dict[str, str] = {}
        bar = None
        if self.progress:
            from tqdm import tqdm

            bar = tqdm(total=len(todo), desc=desc, unit="run", leave=False)
        try:
            if self.jobs == 1 or len(todo) <= 1:
                for j in todo:
                    n, p, reused = _run_one(j, str(self.build), str(self.cache_dir), self.bin_hash(j.variant))
                    self._count(reused)
                    out[n] = p
                    if bar is not None:
                        bar.update(1)
            else:
                with ProcessPoolExecutor(max_workers=self.jobs) as ex:
                    futs = [ex.submit(_run_one, j, str(self.build), str(self.cache_dir), self.bin_hash(j.variant))
                            for j in todo]
                    for f in as_completed(futs):
                        n, p, reused = f.result()
                        self._count(reused)
                        out[n] = p
                        if bar is not None:
                            bar.update(1)
        finally:
            if bar is not None:
                bar.close()
        return {n: load_series(Path(out[n])) for n in names}

    def _count(self, reused: bool) -> None:
        if reused:
            self.reused += 1
        else:
            self.ran += 1


def job_from(name: str, scenario: dict[str, Any], variant: str = "f64") -> Job:
    return Job(name, scenario_io.dumps(scenario), variant)
