"""--set overrides (harness/adcs_harness/scenario.py): parsing, application, errors, the resolved file."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from adcs_harness import scenario as scn

pytestmark = pytest.mark.req("HAR-03")

ROOT = Path(__file__).resolve().parents[2]
PD = ROOT / "scenarios" / "uys1_pd_ekf.toml"
CBERS = ROOT / "scenarios" / "cbers4_open_loop.toml"


def test_parse_key_splits_tables_and_indices() -> None:
    assert scn.parse_key("fsw.kd") == ("fsw", "kd")
    assert scn.parse_key("actuators.wheel[1].torque_max_Nm") == ("actuators", "wheel", 1, "torque_max_Nm")
    assert scn.parse_key("spacecraft.inertia_kg_m2[2][0]") == ("spacecraft", "inertia_kg_m2", 2, 0)
    assert scn.parse_key("fsw.model.wheel[0].axis_B") == ("fsw", "model", "wheel", 0, "axis_B")
    assert scn.format_path(("actuators", "wheel", 1, "torque_max_Nm")) == "actuators.wheel[1].torque_max_Nm"


def test_values_are_toml_literals() -> None:
    o = scn.parse_override('fsw.estimator="mekf"')
    assert (o.key, o.path, o.value) == ("fsw.estimator", ("fsw", "estimator"), "mekf")
    assert scn.parse_override("fsw.kd=5").value == 5 and isinstance(scn.parse_override("fsw.kd=5").value, int)
    assert scn.parse_override("fsw.kd = 2.5").value == 2.5  # blanks around '=' are ignored
    assert scn.parse_override("fsw.gyro=true").value is True
    assert scn.parse_override("spacecraft.inertia_kg_m2=[0.2,0.2,0.05]").value == [0.2, 0.2, 0.05]
    assert scn.parse_override("fsw.kd=-1e-3").value == -1e-3
    assert scn.parse_override("x.y={ a = 1 }").value == {"a": 1}
    assert scn.parse_override("fsw.q_ref=[0, 0, 0.7071067811865476, 0.7071067811865476]").value[2] == 0.7071067811865476


def test_apply_scalars_arrays_and_arrays_of_tables() -> None:
    doc = scn.load(PD)
    out = scn.apply_overrides(doc, [
        "fsw.kd=5",
        'fsw.estimator="mekf"',
        "sensors.star_tracker.rate_hz=2.0",
        "spacecraft.inertia_kg_m2=[[0.2, 0.001, 0.0], [0.001, 0.2, 0.0], [0.0, 0.0, 0.05]]",
        "spacecraft.inertia_kg_m2[2][2]=0.06",          # into an array of values (nested)
        "initial.q_BN[3]=0.5",                          # into an array of values
        "actuators.wheel[1].torque_max_Nm=1.5e-3",      # into an array of tables
        "fsw.kd=6",                                     # a later option wins
    ])
    assert doc["fsw"]["kd"] == 2.5 and doc["actuators"]["wheel"][1]["torque_max_Nm"] == 2.0e-3  # input kept
    assert out["fsw"]["kd"] == 6 and out["fsw"]["estimator"] == "mekf"
    assert out["sensors"]["star_tracker"]["rate_hz"] == 2.0
    assert out["spacecraft"]["inertia_kg_m2"] == [[0.2, 0.001, 0.0], [0.001, 0.2, 0.0], [0.0, 0.0, 0.06]]
    assert out["initial"]["q_BN"] == [0.0, 1.0, 0.0, 0.5]
    assert [w["torque_max_Nm"] for w in out["actuators"]["wheel"]] == [2.0e-3, 1.5e-3, 2.0e-3]


def test_new_keys_and_tables_are_added() -> None:
    out = scn.apply_overrides(scn.load(PD), ["fsw.wheel_limit=\"scale\"", "fsw.model.J_B=[0.2, 0.2, 0.05]",
                                             "actuators.wheel[0].h0_Nms=1e-3"])
    assert out["fsw"]["wheel_limit"] == "scale"
    assert out["fsw"]["model"] == {"J_B": [0.2, 0.2, 0.05]}
    assert out["actuators"]["wheel"][0]["h0_Nms"] == 1e-3


@pytest.mark.parametrize("opt, message", [
    ("fsw.kd", "--set fsw.kd: expected KEY=VALUE"),
    ("=5", "--set =5: empty KEY"),
    ("fsw..kd=1", "--set fsw..kd=1: malformed KEY 'fsw..kd'"),
    ("fsw.kd[x]=1", "--set fsw.kd[x]=1: malformed KEY 'fsw.kd[x]'"),
    ("fsw.kd[-1]=1", "--set fsw.kd[-1]=1: malformed KEY"),
    ('"fsw.kd"=1', "malformed KEY"),
    ("actuators.wheel[3].torque_max_Nm=1e-3",
     "--set actuators.wheel[3].torque_max_Nm=1e-3: index [3] past the end of actuators.wheel (3 element(s)"),
    ("initial.q_BN[4]=0.0", "--set initial.q_BN[4]=0.0: index [4] past the end of initial.q_BN (4 element(s)"),
    ("fsw.kd.x=1", "--set fsw.kd.x=1: fsw.kd is an integer, not a table: cannot take key 'x'"),
    ("fsw.kd[0]=1", "--set fsw.kd[0]=1: fsw.kd is an integer, not an array: cannot take index [0]"),
    ("actuators.wheel.torque_max_Nm=1", "actuators.wheel is an array, not a table: cannot take key 'torque_max_Nm' "
                                        "(an element of it is: actuators.wheel[0].torque_max_Nm)"),
    ("fsw.model.wheel[0].axis_B=[1.0, 0.0, 0.0]", "fsw.model.wheel does not exist: cannot take index [0]"),
    ("fsw.estimator=mekf", "--set fsw.estimator=mekf: VALUE 'mekf' is not a TOML literal"),
    ("fsw.kd=[1, 2", "--set fsw.kd=[1, 2: VALUE '[1, 2' is not a TOML literal"),
    ("fsw.kd=", "--set fsw.kd=: VALUE '' is not a TOML literal"),
    ("fsw.kd=1\nkp = 2", "--set 'fsw.kd=1\\nkp = 2': VALUE '1\\nkp = 2' is not a single TOML literal"),
])
def test_each_error_is_one_line_naming_option_key_and_fault(opt: str, message: str) -> None:
    doc = scn.apply_overrides(scn.load(PD), ["fsw.kd=2"])  # an integer, for the type names
    with pytest.raises(scn.OverrideError) as exc:
        scn.apply_overrides(doc, [opt])
    text = str(exc.value)
    assert message in text and "\n" not in text
    assert isinstance(exc.value, ValueError)  # the CLI reports ValueError as "adcs run: error: ..."


def test_resolved_file_round_trips_and_records_source_and_overrides(tmp_path: Path) -> None:
    ovs = ["simulation.duration_s=2.0", "actuators.wheel[2].momentum_max_Nms=0.02"]
    doc = scn.resolve(CBERS, ovs)
    path = scn.write(doc, tmp_path / scn.RESOLVED_NAME)
    back = tomllib.loads(path.read_text())
    assert back == doc
    assert back["meta"]["source"] == str(CBERS.resolve())
    assert back["meta"]["overrides"] == ovs
    assert back["meta"]["name"] == scn.load(CBERS)["meta"]["name"]  # the scenario's own [meta] is kept
    assert back["simulation"]["duration_s"] == 2.0
    # the relative torque table is made absolute against the original's folder, so the copy runs from OUT
    csv = Path(back["openloop"]["torque_csv"])
    assert csv.is_absolute() and csv == (CBERS.parent / scn.load(CBERS)["openloop"]["torque_csv"]).resolve()
    assert csv.is_file()
    assert scn.run_record(tmp_path) == (str(CBERS.resolve()), ovs)
    # a folder without a resolved scenario, or with one that lacks [meta] source: nothing recorded
    other = tmp_path / "other"
    assert scn.run_record(other) == (None, [])
    bare = scn.load(CBERS)
    scn.write(bare, other / scn.RESOLVED_NAME)
    assert "source" not in bare["meta"] and scn.run_record(other) == (None, [])


def test_absolute_paths_stay_and_a_scenario_without_meta_gains_one(tmp_path: Path) -> None:
    text = (CBERS.read_text().replace('torque_csv = "cbers4_open_loop_torque.csv"',
                                      f'torque_csv = "{CBERS.parent / "cbers4_open_loop_torque.csv"}"'))
    lines = text.splitlines()
    start = lines.index("[meta]")
    end = next(i for i in range(start + 1, len(lines)) if lines[i].startswith("["))
    s = tmp_path / "no_meta.toml"
    s.write_text("\n".join(lines[:start] + lines[end:]) + "\n")
    doc = scn.resolve(s, [])
    assert doc["openloop"]["torque_csv"] == str(CBERS.parent / "cbers4_open_loop_torque.csv")
    assert doc["meta"] == {"source": str(s.resolve()), "overrides": []}


def test_a_bad_option_is_reported_before_the_file_is_touched(tmp_path: Path) -> None:
    with pytest.raises(scn.OverrideError, match=r"--set fsw\.kd\[0\]=1"):
        scn.resolve(PD, ["fsw.kd=3", "fsw.kd[0]=1"])
    bad = tmp_path / "bad.toml"
    bad.write_text("[fsw\nkd = 1\n")
    with pytest.raises(ValueError, match="bad.toml: TOML parse error"):
        scn.resolve(bad, [])
