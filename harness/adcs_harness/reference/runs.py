"""Locate the sim binaries and record a short in-process run into a run directory (tests, tools).

The runner of `adcs run` (harness/adcs_harness/runner.py) is the full tool; this is the minimal path
the reference-model tests need: sim node inproc -> run.lcmlog, sim_summary.json, fsw_config.txt and, when the
sim can print it, fsw_table.toml.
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
    """Run adcs_sim_node_<variant> SCENARIO --link inproc into out_dir (run.lcmlog, sim_summary.json,
    fsw_config.txt from --print-fsw-config, fsw_table.toml from --print-fsw-table when the sim has it).
    Returns out_dir."""
    from ..runner import write_fsw_table

    exe = sim_binary(f"adcs_sim_node_{variant}", build)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = subprocess.run([str(exe), str(scenario), "--print-fsw-config"], check=True, capture_output=True, text=True)
    (out_dir / "fsw_config.txt").write_text(cfg.stdout)
    write_fsw_table(exe, Path(scenario), out_dir)
    subprocess.run(
        [str(exe), str(scenario), "--link", "inproc", "--log", str(out_dir / "run.lcmlog"),
         "--summary", str(out_dir / "sim_summary.json")],
        check=True, capture_output=True, text=True,
    )
    return out_dir
