"""Locate the sim binaries and record a short in-process run into a run directory (tests, tools).

The runner of `adcs run` (harness/adcs_harness/runner.py) is the full tool; this is the minimal path
the reference-model tests need: sim node inproc -> run.lcmlog, sim_summary.json and fsw_table.toml (the table the
flight core ran, which the reference is configured from).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

from ..paths import BuildNotFoundError, build_dir


def sim_binary(name: str, build: Path | None = None) -> Path:
    """build/<dir>/sim/<name>; BuildNotFoundError naming the CMake target when it is missing."""
    path = (build or build_dir()) / "sim" / name
    if not path.is_file():
        raise BuildNotFoundError(
            f"{path} missing: build the target with 'cmake --build {path.parent.parent} --target {name}'"
        )
    return path


def record_inproc_run(scenario: Path, variant: str, out_dir: Path, build: Path | None = None) -> Path:
    """Run adcs_sim_node_<variant> SCENARIO --link inproc into out_dir (run.lcmlog, sim_summary.json, and
    fsw_table.toml from --print-fsw-table). Returns out_dir."""
    exe = sim_binary(f"adcs_sim_node_{variant}", build)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table = subprocess.run([str(exe), str(scenario), "--print-fsw-table"], check=True, capture_output=True, text=True)
    (out_dir / "fsw_table.toml").write_text(table.stdout)
    subprocess.run(
        [str(exe), str(scenario), "--link", "inproc", "--log", str(out_dir / "run.lcmlog"),
         "--summary", str(out_dir / "sim_summary.json")],
        check=True, capture_output=True, text=True,
    )
    return out_dir
