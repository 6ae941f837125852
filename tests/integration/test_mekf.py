"""MEKF end to end: one seed of the 2 Hz MEKF scenario (and its gyro form) over LCM is
byte-identical to the in-process run (but for the run nonce), and the reference model's comparison passes on it."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from adcs_harness.reference.compare import compare_run

from conftest import DATA, Fsw, exe
from test_lockstep import assert_same_but_nonce, run_sim


@pytest.mark.parametrize("variant,scenario", [("f64", "short_pd_mekf_2hz.toml"), ("f32", "short_pd_mekf_2hz.toml"),
                                              ("f64", "short_pd_mekf_gyro_2hz.toml")])
def test_mekf_lcm_equals_inproc_and_compare_passes(build: Path, url: str, tmp_path: Path,
                                                   fsw_factory: list[Fsw], variant: str, scenario: str) -> None:
    """REQ LINK-01, FSW-MEKF-06"""
    scen = DATA / scenario
    for d in ("lcm", "inproc"):
        (tmp_path / d).mkdir()
    fsw_factory.append(Fsw(build, variant, url))
    r = run_sim(build, variant, scen, tmp_path / "lcm", "lcm", url)
    assert r.returncode == 0, r.stderr
    r = run_sim(build, variant, scen, tmp_path / "inproc", "inproc")
    assert r.returncode == 0, r.stderr
    assert_same_but_nonce(tmp_path / "lcm" / "run.lcmlog", tmp_path / "inproc" / "run.lcmlog",
                          tmp_path / "lcm" / "summary.json", tmp_path / "inproc" / "summary.json")
    # reference-model comparison on the LCM run (the run folder layout of adcs run)
    run_dir = tmp_path / "lcm"
    table = subprocess.run([str(exe(build, "sim", variant)), str(scen), "--print-fsw-table"],
                           capture_output=True, text=True, check=True).stdout
    (run_dir / "fsw_table.toml").write_text(table)
    summary = json.loads((run_dir / "summary.json").read_text())
    (run_dir / "sim_summary.json").write_text(json.dumps(summary))
    res = compare_run(run_dir)
    assert res["verdict"] == "pass", {k: v for k, v in res["outputs"].items() if v.get("n_exceed")}
    assert res["steps"] == 2000
    assert res["outputs"]["table_crc32"]["n_exceed"] == 0  # the FSW node ran the table compared
    shutil.rmtree(tmp_path / "inproc")
