"""End to end: record a short closed-loop run (sim node, inproc) per variant, replay it through the
reference model, check the verdict; a perturbed recorded output must make the comparison fail."""

from __future__ import annotations

import json
import shutil
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest

from adcs_harness import telemetry
from adcs_harness.paths import build_dir
from adcs_harness.reference import compare
from adcs_harness.reference import fsw as ref
from adcs_harness.reference.runs import record_inproc_run

pytestmark = pytest.mark.req("REF-01")

DATA = Path(__file__).parent / "data"
SHORT = DATA / "short_pd_ekf.toml"              # scenarios/uys1_pd_ekf.toml, 8 s (180 deg pitch error)
SHORT_20 = DATA / "short_pd_ekf_20deg.toml"     # the same with a 20 deg pitch error
REQUIRED = ("q_BN_est", "P_diag", "q_err", "torque_wheel_Nm", "torque_body_Nm", "mode", "fault_flags")


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str], Path]:
    out = {}
    for name, scen in (("20deg", SHORT_20), ("180deg", SHORT)):
        for variant in ("f64", "f32"):
            out[(name, variant)] = record_inproc_run(scen, variant, tmp_path_factory.mktemp(f"{name}_{variant}"))
    return out


@pytest.mark.parametrize("variant", ["f64", "f32"])
def test_compare_passes_on_short_run(runs: dict, variant: str) -> None:
    run_dir = runs[("20deg", variant)]
    res = compare.compare_run(run_dir)
    on_disk = json.loads((run_dir / "compare.json").read_text())
    assert on_disk["verdict"] == res["verdict"] and on_disk["variant"] == variant
    assert on_disk["steps"] == 800
    for name in REQUIRED:
        o = on_disk["outputs"][name]
        assert set(("max_abs", "max_rel", "tolerance", "first_exceed_step")) <= set(o), name
    summary = {k: (v["max_abs"], v["first_exceed_step"]) for k, v in res["outputs"].items()}
    print(f"[record] {variant} compare on {SHORT_20.name}: {summary}")
    assert res["verdict"] == "pass", summary
    # the run exercised the torque clip (20 deg error + 2 deg/s saturates the pitch wheel)
    tlm = telemetry.read_log(run_dir / "run.lcmlog")["ADCS_FSW_TLM"]
    assert int(tlm["torque_clip_count"][-1]) > 0


@pytest.mark.parametrize("variant", ["f64", "f32"])
def test_compare_passes_on_short_180deg_run(runs: dict, variant: str) -> None:
    res = compare.compare_run(runs[("180deg", variant)])
    assert res["verdict"] == "pass", {k: v["first_exceed_step"] for k, v in res["outputs"].items()}


def test_reference_tracks_truth_on_the_180deg_run(runs: dict) -> None:
    # The reference itself stays on the truth through the 180 deg start (q4 ~ 0).
    tables = telemetry.read_log(runs[("180deg", "f64")] / "run.lcmlog")
    outs = compare.replay(tables, compare.read_run_config(runs[("180deg", "f64")])[0])
    truth = tables["ADCS_TRUTH"]["q_BN"]
    est = np.array([o["q_BN_est"] for o in outs])
    dots = np.abs(np.sum(est * truth, axis=1))
    err_deg = np.degrees(2.0 * np.arccos(np.clip(dots, 0.0, 1.0)))
    assert err_deg[1:].max() < 0.1  # star-tracker noise 0.002/0.002/0.02 deg


@pytest.mark.parametrize("variant", ["f64", "f32"])
def test_perturbed_output_fails_at_the_right_step(runs: dict, variant: str) -> None:
    run_dir = runs[("20deg", variant)]
    cfg, _ = compare.read_run_config(run_dir)
    tol = compare.tolerances(variant)
    tables = telemetry.read_log(run_dir / "run.lcmlog")
    assert compare.compare_tables(tables, cfg, variant)["verdict"] == "pass"

    tlm = tables["ADCS_FSW_TLM"]
    k = 417
    tlm.columns["q_BN_est"] = tlm["q_BN_est"].copy()
    tlm.columns["q_BN_est"][k, 2] += 3.0 * tol["q_BN_est"].abs
    res = compare.compare_tables(tables, cfg, variant)
    assert res["verdict"] == "fail"
    assert res["outputs"]["q_BN_est"]["first_exceed_step"] == int(tlm["step"][k]) == k
    assert res["outputs"]["q_err"]["first_exceed_step"] is None  # only the perturbed output

    tables = telemetry.read_log(run_dir / "run.lcmlog")
    cmd = tables["ADCS_WHEEL_CMD"]
    cmd.columns["torque_Nm"] = cmd["torque_Nm"].copy()
    cmd.columns["torque_Nm"][600, 1] += 3.0 * tol["wheel_cmd_torque_Nm"].abs
    tlm = tables["ADCS_FSW_TLM"]
    tlm.columns["fault_flags"] = tlm["fault_flags"].copy()
    tlm.columns["fault_flags"][123] |= 64  # FAULT_EST_DIVERGED never set in this run
    res = compare.compare_tables(tables, cfg, variant)
    assert res["outputs"]["wheel_cmd_torque_Nm"]["first_exceed_step"] == 600
    assert res["outputs"]["torque_wheel_Nm"]["first_exceed_step"] is None
    assert res["outputs"]["fault_flags"]["first_exceed_step"] == 123
    assert res["verdict"] == "fail"


@pytest.mark.parametrize("variant", ["f64", "f32"])
def test_nis_is_compared_with_the_reference(runs: dict, variant: str) -> None:
    # Every sample after the first goes through the EKF's gate (100 Hz samples): its NIS (3 dof, tangent form)
    # within the tolerance derived from the estimate's; 0 on the first step (the filter starts from it).
    run_dir = runs[("20deg", variant)]
    cfg, _ = compare.read_run_config(run_dir)
    tables = telemetry.read_log(run_dir / "run.lcmlog")
    tlm = tables["ADCS_FSW_TLM"]
    assert tlm["nis"][0] == 0.0 and tlm["nis_dof"][0] == 0
    assert np.all(tlm["nis_dof"][1:] == 3) and np.all(tlm["nis"][1:] > 0.0)
    res = compare.compare_tables(tables, cfg, variant)
    nis = res["outputs"]["nis"]
    print(f"[record] {variant} nis: max_abs {nis['max_abs']:.3g}, max_rel {nis['max_rel']:.3g}, "
          f"{nis['max_of_tolerance']:.3g} of the tolerance")
    assert res["verdict"] == "pass" and nis["n_gated"] == 799 and nis["max_of_tolerance"] < 1e-2
    for name in ("nis_dof", "nis_rejected"):
        assert res["outputs"][name]["n_exceed"] == 0

    tlm.columns["nis"] = tlm["nis"].copy()
    tlm.columns["nis"][0] = 1e-12    # a NIS on a step without a gated sample
    tlm.columns["nis"][417] += 100.0  # far outside the tolerance
    tlm.columns["nis_dof"] = tlm["nis_dof"].copy()
    tlm.columns["nis_dof"][500] = 4
    tlm.columns["nis_rejected"] = tlm["nis_rejected"].copy()
    tlm.columns["nis_rejected"][600] = 1
    res = compare.compare_tables(tables, cfg, variant)
    assert res["verdict"] == "fail"
    assert res["outputs"]["nis"]["first_exceed_step"] == 0 and res["outputs"]["nis"]["n_exceed"] == 2
    assert res["outputs"]["nis_dof"]["first_exceed_step"] == 500
    assert res["outputs"]["nis_rejected"]["first_exceed_step"] == 600
    assert res["outputs"]["q_BN_est"]["first_exceed_step"] is None  # only the perturbed outputs
    if variant == "f64":  # f64's tolerance is tight: a relative 1e-6 on the NIS is caught
        tables = telemetry.read_log(run_dir / "run.lcmlog")
        tables["ADCS_FSW_TLM"].columns["nis"] = tables["ADCS_FSW_TLM"]["nis"] * (1.0 + 1e-6)
        assert compare.compare_tables(tables, cfg, variant)["outputs"]["nis"]["first_exceed_step"] == 1


def test_quaternions_compare_sign_invariantly(runs: dict) -> None:
    run_dir = runs[("20deg", "f64")]
    tables = telemetry.read_log(run_dir / "run.lcmlog")
    tlm = tables["ADCS_FSW_TLM"]
    tlm.columns["q_BN_est"] = tlm["q_BN_est"].copy()
    tlm.columns["q_BN_est"][100:200] *= -1.0
    res = compare.compare_tables(tables, compare.read_run_config(run_dir)[0], "f64")
    assert res["outputs"]["q_BN_est"]["first_exceed_step"] is None


def test_unknown_variant_and_missing_files_say_what_to_do(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="f64, f32"):
        compare.tolerances("f16")
    with pytest.raises(FileNotFoundError, match="sim_summary.json"):
        compare.compare_run(tmp_path)


@pytest.mark.parametrize("variant", ["f64", "f32"])
def test_compare_from_the_resolved_table(runs: dict, variant: str, tmp_path: Path) -> None:
    # The run folder's fsw_table.toml (sim --print-fsw-table) configures the reference. short_pd_ekf_20deg resolves
    # to the UYS-1 default image: the table is the core's own default one (adcs_table_tool --default-toml).
    src = runs[("20deg", variant)]
    text = subprocess.run([str(build_dir() / "fsw" / "table" / "adcs_table_tool"), "--default-toml"], check=True,
                          capture_output=True, text=True).stdout
    run_table, default = tomllib.loads((src / compare.FSW_TABLE).read_text()), tomllib.loads(text)
    assert run_table["table"] == default["table"] and run_table["id"]["crc32"] == default["id"]["crc32"]
    assert (run_table["id"]["version"], default["id"]["version"]) == (1, 0)  # a scenario's table is sent as v1
    assert ref.table_from_params(ref.FswParams()) == tomllib.loads(text)["table"]
    run = tmp_path / "run"
    shutil.copytree(src, run)
    res = compare.compare_run(run)
    assert res["config"] == "fsw_table.toml"
    assert res["verdict"] == "pass", {k: v["first_exceed_step"] for k, v in res["outputs"].items()}
    # the core ran exactly that table: its telemetry reports the table's CRC, and the version it was sent
    for name in ("table_crc32", "table_version"):
        assert res["outputs"][name]["first_exceed_step"] is None and res["outputs"][name]["n_exceed"] == 0
    (run / compare.FSW_TABLE).unlink()
    with pytest.raises(FileNotFoundError, match=r"fsw_table.toml missing: `adcs run` writes it .*--print-fsw-table"):
        compare.compare_run(run)


def test_a_scale_bisection_decision_at_its_margin_excuses_that_steps_wheel_torques(
        runs: dict, monkeypatch: pytest.MonkeyPatch) -> None:
    # "scale" with four wheels finds s by bisection to 2^-24: a decision within rounding of flipping moves the
    # torques by one bisection step (2e-3 N m x 6e-8). The model reports that margin; compare excuses the step.
    run_dir = runs[("20deg", "f64")]
    cfg, _ = compare.read_run_config(run_dir)
    orig = ref.ReferenceFsw.step

    def step(self: ref.ReferenceFsw, *a: object, **kw: object) -> dict:
        out = orig(self, *a, **kw)  # type: ignore[arg-type]
        if out["step"] == 300:
            out["margins"]["wheel_scale"] = 0.0
        return out

    monkeypatch.setattr(ref.ReferenceFsw, "step", step)
    for k, verdict in ((300, "pass"), (301, "fail")):
        tables = telemetry.read_log(run_dir / "run.lcmlog")
        cmd = tables["ADCS_WHEEL_CMD"]
        cmd.columns["torque_Nm"] = cmd["torque_Nm"].copy()
        cmd.columns["torque_Nm"][k, 1] += 2e-3 * 2.0 ** -24
        res = compare.compare_tables(tables, cfg, "f64")
        assert res["verdict"] == verdict
        assert {"step": 300, "bit": "wheel-scale"} in res["excused"]
        assert res["outputs"]["wheel_cmd_torque_Nm"]["first_exceed_step"] == (None if k == 300 else k)


def test_telemetry_table_identity_is_checked_against_the_table(runs: dict) -> None:
    # The telemetry must report the CRC-32 of the table the reference ran with ([id] crc32) and the version of the
    # table the log shows was sent (ADCS_FSW_TABLE; the table's [id] version when the log has no such message).
    run_dir = runs[("20deg", "f64")]
    doc = {"id": {"layout_version": 1, "version": 7, "crc32": "0x9184a185"},
           "table": ref.table_from_params(ref.FswParams())}
    tables = telemetry.read_log(run_dir / "run.lcmlog")
    tlm = tables["ADCS_FSW_TLM"]
    n = len(tlm)
    tlm.columns["table_crc32"] = np.full(n, np.int32(0x9184A185 - (1 << 32)), dtype=np.int32)  # negative on the wire
    sent = tables["ADCS_FSW_TABLE"]
    sent.columns["version"] = np.full(len(sent), 5, dtype=np.int32)
    tlm.columns["table_version"] = np.full(n, 5, dtype=np.int32)
    res = compare.compare_tables(tables, doc, "f64")
    assert res["verdict"] == "pass" and res["outputs"]["table_crc32"]["first_exceed_step"] is None
    assert res["outputs"]["table_version"]["first_exceed_step"] is None
    tlm.columns["table_version"][250:] = 8
    res = compare.compare_tables(tables, doc, "f64")
    assert res["verdict"] == "fail" and res["outputs"]["table_version"]["first_exceed_step"] == 250
    del tables["ADCS_FSW_TABLE"]
    tlm.columns["table_version"][:] = 7
    tlm.columns["table_crc32"][100] = 0
    res = compare.compare_tables(tables, doc, "f64")
    assert res["outputs"]["table_version"]["first_exceed_step"] is None
    assert res["verdict"] == "fail" and res["outputs"]["table_crc32"]["first_exceed_step"] == 100
