"""Monte Carlo campaigns end to end (docs/montecarlo.md): local and distributed runs give identical rows, a case
reruns bit for bit, a restart skips what is done, a hung case is retried and recorded as failed, bad input is
refused before anything runs, variants are compared as distributions, cases over LCM are isolated."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from adcs_harness import cli
from adcs_harness.mc import exec as mce

DATA = Path(__file__).parent / "data"
CAMPAIGN = DATA / "mc_short.toml"
VENV_BIN = Path(sys.executable).parent


def _rows(out: Path) -> pd.DataFrame:
    return pd.read_parquet(out / "cases.parquet").drop(columns=["wall_s"])


def _mc(*args: str) -> int:
    return cli.main(["mc", str(CAMPAIGN), "--no-progress", *args])


@pytest.fixture(scope="module")
def local(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("mc") / "local"
    assert _mc("--out", str(out), "--workers", "2") == 0
    return out


@pytest.mark.req("MC-01")
def test_local_campaign_rows_and_summary(local: Path) -> None:
    """One row per case with its status, seed, every dispersed value as applied (one column per
    component) and every metric; the summary counts and bounds the pass rate (Clopper-Pearson)."""
    df = _rows(local)
    assert len(df) == 6 and list(df["case"]) == list(range(6)) and set(df["status"]) == {"ok"}
    for col in ("initial.q_BN[3]", "initial.w_BN_B_deg_s[1]", "spacecraft.inertia_kg_m2[0][1]",
                "actuators.wheel[1].torque_max_Nm", "actuators.wheel[0].axis_B[2]", "sensors.star_tracker.rate_hz",
                "faults.wheel.wheel", "faults.wheel.time_s", "final_error_deg", "steady_state_band_deg[2]",
                "nees_mean", "nis_mean", "peak_torque_Nm", "mode_transitions", "passed"):
        assert col in df.columns, col
    assert df["seed"].nunique() == 6
    s = json.loads((local / "summary.json").read_text())["overall"]
    assert (s["cases"], s["completed"], s["failed_runs"]) == (6, 6, 0)
    assert s["passed"] == int(df["passed"].sum())
    lo, hi = s["pass_rate_ci95"]
    assert 0.0 <= lo <= s["pass_rate"] <= hi <= 1.0
    html = (local / "report.html").read_text()
    assert "data:image/png;base64" in html and "http://" not in html and "https://" not in html


@pytest.mark.req("MC-02")
def test_distributed_run_gives_identical_rows(local: Path, tmp_path: Path) -> None:
    """The same campaign on an existing Dask cluster (a scheduler and two worker processes started
    here) gives rows identical to the local run."""
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([str(VENV_BIN / "dask"), "scheduler", "--scheduler-file", str(sched_file),
                               "--port", "0", "--no-dashboard", "--host", "127.0.0.1"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(200):
            if sched_file.is_file() and sched_file.stat().st_size > 0:
                break
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        for _ in range(2):
            procs.append(subprocess.Popen([str(VENV_BIN / "dask"), "worker", address, "--nworkers", "1",
                                           "--nthreads", "1", "--no-dashboard"],
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                          env={**os.environ}))
        from distributed import Client

        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
            assert len(c.scheduler_info()["workers"]) == 2
        out = tmp_path / "dist"
        assert _mc("--out", str(out), "--scheduler", address) == 0
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
    pd.testing.assert_frame_equal(_rows(out), _rows(local))
    assert json.loads((out / "summary.json").read_text())["execution"]["scheduler"] == address


@pytest.mark.req("MC-03")
def test_rerun_reproduces_a_case_bit_for_bit(local: Path, tmp_path: Path) -> None:
    """`adcs mc rerun` of a case gives a full single run whose metrics equal the case's row."""
    assert cli.main(["mc", "rerun", str(local), "--case", "4", "--out", str(tmp_path / "r4")]) == 0
    res = json.loads((tmp_path / "r4" / "rerun.json").read_text())
    assert res["identical"] is True and len(res["compared"]) >= 20
    for f in ("report.html", "telemetry.csv", "run.lcmlog", "metrics.json"):
        assert (tmp_path / "r4" / f).is_file(), f


@pytest.mark.req("MC-04")
def test_restart_skips_finished_cases(local: Path, tmp_path: Path) -> None:
    """Restarting with the same --out runs only what is missing; a torn last line is not mixed in."""
    out = tmp_path / "restart"
    out.mkdir()
    (out / "campaign.json").write_text((local / "campaign.json").read_text())
    lines = (local / "cases.jsonl").read_text().splitlines()
    done = sorted(lines, key=lambda ln: json.loads(ln)["case"])[:3]
    (out / "cases.jsonl").write_text("\n".join(done) + "\n" + lines[0][:40])  # 3 rows and a torn write
    assert _mc("--out", str(out), "--workers", "2") == 0
    rows = [json.loads(ln) for ln in (out / "cases.jsonl").read_text().splitlines() if ln.startswith("{") and ln.endswith("}")]
    assert sorted(r["case"] for r in rows) == list(range(6))  # 3 kept + 3 run, none twice
    pd.testing.assert_frame_equal(_rows(out), _rows(local))


@pytest.mark.req("MC-05")
def test_hung_case_is_retried_then_failed(tmp_path: Path) -> None:
    """A case over its time limit is killed, run once more, then recorded as failed with the reason;
    the campaign completes and exits 3 (cases could not run), never 0."""
    # The hang is real, not a race with a fast machine: the cases run 5,000 s of sim time (500,000 steps, seconds
    # at any in-process speed measured here), far beyond the 0.05 s limit.
    data = tmp_path / "data"
    data.mkdir()
    scen = (DATA / "short_pd_mekf_2hz_5deg.toml").read_text()
    assert "duration_s = 30.0" in scen
    (data / "short_pd_mekf_2hz_5deg.toml").write_text(scen.replace("duration_s = 30.0", "duration_s = 5000.0"))
    (data / CAMPAIGN.name).write_text(CAMPAIGN.read_text())
    out = tmp_path / "hung"
    assert cli.main(["mc", str(data / CAMPAIGN.name), "--no-progress", "--out", str(out), "--cases", "2",
                     "--workers", "2", "--timeout", "0.05"]) == 3
    df = pd.read_parquet(out / "cases.parquet")
    assert set(df["status"]) == {"failed"} and set(df["attempts"]) == {2} and not df["passed"].any()
    assert df["error"].str.contains("did not finish within 0.05 s").all()
    s = json.loads((out / "summary.json").read_text())["overall"]
    assert (s["completed"], s["failed_runs"], s["passed"]) == (0, 2, 0)


@pytest.mark.req("MC-06")
def test_required_pass_rate(local: Path, tmp_path: Path) -> None:
    """--require-pass-rate decides the exit code: 6 cases cannot demonstrate 0.99 at 95 %, while an
    observed rate the campaign reached is met."""
    s = json.loads((local / "summary.json").read_text())["overall"]
    assert s["passed"] >= 1, s  # the nominal is near the reference: most cases pass
    out = tmp_path / "req"
    assert _mc("--out", str(out), "--workers", "2", "--require-pass-rate", "0.99@0.95") == 1
    rate = s["passed"] / s["completed"]
    assert _mc("--out", str(out), "--workers", "2", "--require-pass-rate", f"{rate - 1e-9:.12f}") == 0  # rows reused


@pytest.mark.parametrize("text, words", [
    ('"fsw.kdd" = { dist = "uniform", low = 1.0, high = 2.0 }', ["fsw.kdd"]),
    ('"initial.w_BN_B_deg_s" = { dist = "uniform_rotation" }', ["initial.w_BN_B_deg_s", "uniform_rotation"]),
    ('"spacecraft.mass_kg" = { dist = "uniform", low = 2.0, high = 1.0 }', ["spacecraft.mass_kg", "low"]),
    ('"spacecraft.mass_kg" = { dist = "gauss", sigma = 1.0 }', ["spacecraft.mass_kg", "gauss"]),
])
@pytest.mark.req("MC-07")
def test_bad_campaign_is_refused_before_anything_runs(text: str, words: list[str], tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    """Unknown key, wrong type for a key, invalid distribution parameters: one line naming the file
    and the key, exit 2, nothing run."""
    camp = tmp_path / "bad.toml"
    camp.write_text(f'[campaign]\nscenario = "{DATA / "short_pd_mekf_2hz.toml"}"\ncases = 2\nseed = 1\n'
                    f"[disperse]\n{text}\n")
    out = tmp_path / "out"
    assert cli.main(["mc", str(camp), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and all(w in err for w in words), err
    assert not (out / "cases.jsonl").exists()


@pytest.mark.req("MC-08")
def test_variants_compared_as_distributions(tmp_path: Path) -> None:
    """--variant f64,f32,fix runs the same cases under each and compares them: paired per-case
    differences and a two-sample KS test per metric."""
    out = tmp_path / "var"
    assert _mc("--out", str(out), "--cases", "3", "--workers", "2", "--variant", "f64,f32,fix") == 0
    df = _rows(out)
    assert len(df) == 9 and set(df["variant"]) == {"f64", "f32", "fix"}
    cmp = json.loads((out / "summary.json").read_text())["variant_comparison"]
    assert cmp["reference"] == "f64"
    for v in ("f32", "fix"):
        fe = cmp["variants"][v]["metrics"]["final_error_deg"]
        assert fe["n_paired"] == 3 and fe["max_abs_diff"] is not None and fe["ks_p_value"] is not None, fe
        assert fe["max_abs_diff"] < 0.05  # the variants fly the same cases to within a small fraction of 0.5 deg


@pytest.mark.req("MC-09")
def test_cases_over_lcm(tmp_path: Path) -> None:
    """Over LCM each case's nodes run in a network namespace of their own: the rows equal the in-process
    ones (the link changes nothing in lockstep)."""
    a, b = tmp_path / "lcm", tmp_path / "inproc"
    assert _mc("--out", str(a), "--cases", "2", "--workers", "2", "--link", "lcm") == 0
    assert _mc("--out", str(b), "--cases", "2", "--workers", "2") == 0
    pd.testing.assert_frame_equal(_rows(a), _rows(b))


@pytest.mark.req("MC-10")
def test_campaign_folder_is_locked(local: Path) -> None:
    """A folder in use by a campaign is refused to a second one."""
    import fcntl

    with open(local / ".lock", "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(mce.McError, match="in use by another campaign"):
            with mce.locked(local):
                pass
