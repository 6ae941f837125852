"""The FSW flies the scenario's spacecraft (docs/tables.md): its model comes from [spacecraft] and
[[actuators.wheel]], so a spacecraft other than UYS-1 meets the 0.5 deg requirement; --set changes a run and is
recorded; a table the FSW would refuse never runs, with a message naming the file, key, value and bound."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from adcs_harness import cli, errors, runner
from adcs_harness.paths import repo_root

SCEN = repo_root() / "scenarios"
SHORT = Path(__file__).parent / "data" / "short_pd_ekf.toml"
VARIANTS = ("f64", "f32", "fix")


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("name", ["pyramid4_pd_mekf_2hz", "uys1_permuted_x1p5_pd_mekf_2hz"])
@pytest.mark.req("TBL-01", "MIS-POINT-01")
def test_other_spacecraft_meet_the_requirement(name: str, variant: str, tmp_path: Path) -> None:
    """A 4-wheel pyramid with another inertia (products of inertia) and UYS-1 with permuted wheel
    axes and 1.5 x the inertia meet 0.5 deg with PD + MEKF at 2 Hz, in every numeric variant."""
    res = runner.run_scenario(SCEN / f"{name}.toml", tmp_path, variant, "inproc")
    m = res.metrics
    assert m["requirement_met"] is True, m
    assert m["final_error_deg"] < 0.1 and max(m["steady_state_band_deg"]) < 0.1, m
    assert m["settling_time_s"] < 120.0, m
    table = tomllib.loads((tmp_path / "fsw_table.toml").read_text())["table"]
    doc = tomllib.loads((SCEN / f"{name}.toml").read_text())
    wheels = doc["actuators"]["wheel"]
    assert table["n_wheels"] == len(wheels)  # the FSW's model is the plant's description
    J = doc["spacecraft"]["inertia_kg_m2"]
    J = J if isinstance(J[0], list) else [[J[i] if i == j else 0.0 for j in range(3)] for i in range(3)]
    assert table["J_B"] == J


@pytest.mark.req("TBL-02")
def test_model_mismatch_is_only_what_the_scenario_asks(tmp_path: Path) -> None:
    """[fsw.model] overrides the FSW's model on purpose: the pyramid flown with the UYS-1 model (three
    wheels on the body axes, UYS-1 inertia) does not point: the failure a compiled-in model used to cause."""
    ovs = ["fsw.model.inertia_kg_m2=[0.1521, 0.1521, 0.0375]",
           'fsw.model.wheel=[{axis_B = [1.0, 0.0, 0.0]}, {axis_B = [0.0, 1.0, 0.0]}, {axis_B = [0.0, 0.0, 1.0]}]',
           'fsw.wheel_limit="clip"']
    res = runner.run_scenario(SCEN / "pyramid4_pd_mekf_2hz.toml", tmp_path, "f64", "inproc", overrides=ovs)
    assert res.metrics["requirement_met"] is False, res.metrics
    assert res.metrics["final_error_deg"] > 1.0, res.metrics
    assert tomllib.loads((tmp_path / "fsw_table.toml").read_text())["table"]["n_wheels"] == 3


@pytest.mark.req("TBL-03")
def test_set_kd_changes_the_run_and_is_recorded(tmp_path: Path) -> None:
    """--set fsw.kd=5 is validated like the file, changes the run and is recorded in the resolved
    scenario, the resolved table and the metrics."""
    base, kd5 = tmp_path / "base", tmp_path / "kd5"
    assert cli.main(["run", str(SCEN / "uys1_pd_mekf_2hz.toml"), "--link", "inproc", "--out", str(base),
                     "--no-progress"]) == 0
    assert cli.main(["run", str(SCEN / "uys1_pd_mekf_2hz.toml"), "--link", "inproc", "--out", str(kd5),
                     "--no-progress", "--set", "fsw.kd=5"]) == 0
    resolved = tomllib.loads((kd5 / "scenario.resolved.toml").read_text())
    assert resolved["fsw"]["kd"] == 5 and resolved["meta"]["overrides"] == ["fsw.kd=5"]
    assert tomllib.loads((kd5 / "fsw_table.toml").read_text())["table"]["kd"] == 5.0
    a, b = (json.loads((d / "metrics.json").read_text()) for d in (base, kd5))
    assert b["overrides"] == ["fsw.kd=5"] and a["overrides"] == []
    assert a["settling_time_s"] != b["settling_time_s"] and a["final_error_deg"] != b["final_error_deg"]


# Each bad input, with what the message must name (file, key, value, bound or rule).
BAD = {
    "bound": (["fsw.kd=2000"], ["fsw.kd", "2000", "[0, 1000]"]),
    "non_spd_inertia": (["spacecraft.inertia_kg_m2=[[0.1, 0.2, 0.0], [0.2, 0.1, 0.0], [0.0, 0.0, 0.1]]"],
                        ["spacecraft.inertia_kg_m2", "positive definite"]),
    "zero_axis": (["actuators.wheel[1].axis_B=[0.0, 0.0, 0.0]"], ["actuators.wheel[1].axis_B", "non-zero"]),
    "parallel_axes": (["actuators.wheel[1].axis_B=[1.0, 0.0, 0.0]"], ["axis_B", "parallel"]),
    "no_span": (["fsw.wheel_disabled=2"], ["fsw.wheel_disabled", "span 3 axes", "controller pd"]),
    "wheel_disabled_range": (["fsw.wheel_disabled=3"], ["fsw.wheel_disabled", "3"]),
    "unknown_key": (["fsw.kdd=3"], ["fsw.kdd", "unknown key"]),
}


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("case", sorted(BAD))
@pytest.mark.req("TBL-04")
def test_bad_table_input_never_runs(case: str, variant: str, tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    """A table field out of its bound, non-SPD inertia, zero or parallel wheel axes, axes that do not
    span 3-D for a 3-axis law, wheel_disabled out of range, unknown keys: refused before the run, non-zero exit,
    one line naming the file and the key; no log is written."""
    ovs, words = BAD[case]
    out = tmp_path / "run"
    args = ["run", str(SHORT), "--variant", variant, "--link", "inproc", "--out", str(out), "--no-progress"]
    for o in ovs:
        args += ["--set", o]
    assert cli.main(args) != 0
    err = capsys.readouterr().err
    assert "scenario.resolved.toml" in err, err  # the file that was run (the overrides are in it)
    for w in words:
        assert w in err, (w, err)
    assert not (out / "run.lcmlog").exists()


@pytest.mark.req("TBL-05")
def test_a_value_this_variant_cannot_represent_is_refused_by_it_alone(tmp_path: Path,
                                                                       capsys: pytest.CaptureFixture[str]) -> None:
    """The fixed-point core refuses a gain it cannot hold (robust gains beyond its high-gain range)
    with the field named, where the floating-point cores accept the same table: each variant validates the
    table it will fly."""
    ovs = ["fsw.robust_pid_Kp1=[5.0e10, 0.0]"]
    args = ["--link", "inproc", "--no-progress", "--set", ovs[0]]
    # f64 runs it to the end (5 s cannot settle: exit 1, requirement missed); fix refuses the table (exit 2)
    assert cli.main(["run", str(SHORT), "--variant", "f64", "--out", str(tmp_path / "f64"), *args]) == \
        errors.EXIT_CHECK_FAILED
    assert cli.main(["run", str(SHORT), "--variant", "fix", "--out", str(tmp_path / "fix"), *args]) not in \
        (errors.EXIT_OK, errors.EXIT_CHECK_FAILED)
    err = capsys.readouterr().err
    assert "robust_pid_Kp1" in err and "representable" in err, err
