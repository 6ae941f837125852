"""adcs_harness.mc.cases: case seeds and values (reproducible whatever the number or order of cases), columns,
the case's scenario document (nominal + values, the FSW's model pinned to the nominal) and check_echo against
hand-written echoes; one test runs the real sim's --print-fsw-table on case documents."""

from __future__ import annotations

import copy
import math
import subprocess
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import tomli_w

from adcs_harness import fswtable
from adcs_harness import scenario as scn
from adcs_harness.mc import Case, CampaignError, case_document, case_seeds, check_echo, dists, make_case
from adcs_harness.mc import campaign as mcc
from adcs_harness.mc import cases as mcases
from adcs_harness.paths import build_dir

pytestmark = pytest.mark.req("MC-11")

ROOT = Path(__file__).resolve().parents[2]
UYS1 = ROOT / "scenarios" / "uys1_pd_mekf_2hz.toml"
PYRAMID = ROOT / "scenarios" / "pyramid4_pd_mekf_2hz.toml"
CBERS = ROOT / "scenarios" / "cbers4_open_loop.toml"

DISPERSE = """
"initial.q_BN" = { dist = "uniform_rotation" }
"initial.w_BN_B_deg_s" = { dist = "uniform_ball", radius = 1.0 }
"spacecraft.inertia_kg_m2" = { dist = "normal", rel_sigma = 0.05, axes_sigma_deg = 1.0 }
"actuators.wheel[1].torque_max_Nm" = { dist = "uniform", low = 1.6e-3, high = 2.0e-3 }
"sensors.star_tracker.rate_hz" = { dist = "choice", values = [1.0, 2.0, 4.0] }
"fsw.estimator" = { dist = "choice", values = ["ekf", "mekf"] }
"actuators.wheel[0].axis_B" = { dist = "misalignment", max_deg = 1.0 }
"faults.wheel" = { dist = "wheel_failure", mode = "stuck", time_s = { low = 50.0, high = 250.0 }, probability = 0.5 }
"""

# The nominal model of UYS-1 as its fsw_table.toml [table] has it (the fields the pinned model reads).
UYS1_MODEL: dict[str, Any] = {
    "J_B": [[0.1521, 0.0, 0.0], [0.0, 0.1521, 0.0], [0.0, 0.0, 0.0375]],
    "n_wheels": 3,
    "wheel_axis_B": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]],
    "wheel_torque_max_Nm": [0.002, 0.002, 0.002, 0.001],
    "wheel_h_max_Nms": [0.03, 0.03, 0.03, 0.01],
}
UYS1_PINNED = {
    "inertia_kg_m2": [[0.1521, 0.0, 0.0], [0.0, 0.1521, 0.0], [0.0, 0.0, 0.0375]],
    "wheel": [{"axis_B": [1.0, 0.0, 0.0], "torque_max_Nm": 0.002, "momentum_max_Nms": 0.03},
              {"axis_B": [0.0, 1.0, 0.0], "torque_max_Nm": 0.002, "momentum_max_Nms": 0.03},
              {"axis_B": [0.0, 0.0, 1.0], "torque_max_Nm": 0.002, "momentum_max_Nms": 0.03}],
}


def campaign_file(tmp: Path, disperse: str = DISPERSE, scenario: Path = UYS1, cases: int = 20,
                  name: str = "c.toml") -> Path:
    path = tmp / name
    path.write_text(f"[campaign]\nscenario = '{scenario}'\ncases = {cases}\nseed = 2026\n[disperse]\n{disperse}")
    return path


@pytest.fixture()
def camp(tmp_path: Path) -> mcc.Campaign:
    return mcc.load(campaign_file(tmp_path))


@pytest.fixture(scope="module")
def reg() -> fswtable.Registry:
    return fswtable.registry()


# --- seeds and reproducibility --------------------------------------------------------------------


def test_case_seeds_are_reproducible_and_distinct() -> None:
    rng_a, seed_a = case_seeds(2026, 7)
    rng_b, seed_b = case_seeds(2026, 7)
    assert seed_a == seed_b and rng_a.random(5).tolist() == rng_b.random(5).tolist()
    seeds = {case_seeds(s, k)[1] for s in (0, 2026, 2**63 - 1) for k in range(200)}
    assert len(seeds) == 600 and all(0 <= x < 2**63 for x in seeds)
    assert case_seeds(2026, 7)[0].random() != case_seeds(2026, 8)[0].random()
    with pytest.raises(ValueError):
        case_seeds(2**63, 0)


def test_a_case_does_not_depend_on_the_number_or_order_of_cases(tmp_path: Path) -> None:
    few = mcc.load(campaign_file(tmp_path, cases=10))
    many = mcc.load(campaign_file(tmp_path, cases=10), cases=100_000)
    forward = [make_case(few, k, UYS1_MODEL) for k in range(10)]
    backward = [make_case(many, k, UYS1_MODEL) for k in reversed(range(10))][::-1]
    assert [_plain(c) for c in forward] == [_plain(c) for c in backward]
    assert _plain(make_case(many, 5, UYS1_MODEL)) == _plain(forward[5])
    # another case: another sim seed and other values at every continuous key
    a, b = forward[3], forward[4]
    assert a.index == 3 and a.seed != b.seed
    for key in ("initial.q_BN", "initial.w_BN_B_deg_s", "spacecraft.inertia_kg_m2", "actuators.wheel[1].torque_max_Nm",
                "actuators.wheel[0].axis_B"):
        assert a.values[key] != b.values[key], key
    # another campaign seed: other cases
    other = mcc.load(campaign_file(tmp_path, cases=10), seed=2027)
    assert make_case(other, 3, UYS1_MODEL).values["initial.q_BN"] != a.values["initial.q_BN"]


def _plain(c: Case) -> tuple[Any, ...]:
    return c.index, c.seed, c.values, {k: ("nan" if isinstance(v, float) and math.isnan(v) else v)
                                       for k, v in c.columns.items()}


def test_columns_are_one_scalar_per_component(camp: mcc.Campaign) -> None:
    expected = (["initial.q_BN[0]", "initial.q_BN[1]", "initial.q_BN[2]", "initial.q_BN[3]"]
                + [f"initial.w_BN_B_deg_s[{i}]" for i in range(3)]
                + [f"spacecraft.inertia_kg_m2[{i}][{j}]" for i in range(3) for j in range(3)]
                + ["actuators.wheel[1].torque_max_Nm", "sensors.star_tracker.rate_hz", "fsw.estimator"]
                + [f"actuators.wheel[0].axis_B[{i}]" for i in range(3)]
                + ["faults.wheel.wheel", "faults.wheel.time_s"])
    cases = [make_case(camp, k, UYS1_MODEL) for k in range(camp.cases)]
    failed = [c for c in cases if "faults.wheel" in c.values]
    assert 0 < len(failed) < len(cases)  # probability 0.5 over 20 cases: both kinds appear
    for c in cases:
        assert list(c.columns) == expected
        assert c.columns["initial.q_BN[2]"] == c.values["initial.q_BN"][2]
        assert c.columns["spacecraft.inertia_kg_m2[0][1]"] == c.values["spacecraft.inertia_kg_m2"][0][1]
        assert isinstance(c.columns["fsw.estimator"], str) and c.columns["fsw.estimator"] in ("ekf", "mekf")
        floats = [v for k, v in c.columns.items() if k not in ("fsw.estimator", "faults.wheel.wheel")]
        assert all(isinstance(v, float) for v in floats)
        w, t = c.columns["faults.wheel.wheel"], c.columns["faults.wheel.time_s"]
        assert isinstance(w, int)
        if "faults.wheel" in c.values:
            assert c.values["faults.wheel"] == {"wheels": [w], "mode": "stuck", "time_s": t} and 50.0 <= t <= 250.0
        else:
            assert w == -1 and math.isnan(t)


def test_a_choice_of_differently_shaped_values_is_one_string_column(tmp_path: Path) -> None:
    c = mcc.load(campaign_file(tmp_path, '"sensors.star_tracker.rate_noise_deg_s" = { dist = "choice", values = '
                                         '[[0.03, 0.03, 0.3], [0.06, 0.06, 0.6]] }\n'
                                         '"fsw.kd" = { dist = "choice", values = [2.5, 3] }\n'))
    case = make_case(c, 0, UYS1_MODEL)
    assert list(case.columns) == [f"sensors.star_tracker.rate_noise_deg_s[{i}]" for i in range(3)] + ["fsw.kd"]
    assert mcases.columns(c, {"sensors.star_tracker.rate_noise_deg_s": [1.0, 2.0, 3.0], "fsw.kd": 3}) == {
        "sensors.star_tracker.rate_noise_deg_s[0]": 1.0, "sensors.star_tracker.rate_noise_deg_s[1]": 2.0,
        "sensors.star_tracker.rate_noise_deg_s[2]": 3.0, "fsw.kd": 3}
    axes = mcc.load(campaign_file(tmp_path, '"sensors.star_tracker.exclusion_box" = { dist = "choice", values = '
                                            '[{ axes = ["x"] }, { axes = ["x", "y"] }] }\n',
                                  scenario=_with(tmp_path, "[sensors.star_tracker.exclusion_box]\naxes = [\"y\"]\n"),
                                  name="d.toml"))
    case = make_case(axes, 1, UYS1_MODEL)
    assert list(case.columns) == ["sensors.star_tracker.exclusion_box"]
    assert case.columns["sensors.star_tracker.exclusion_box"] in ('{ axes = ["x"] }', '{ axes = ["x", "y"] }')


def _with(tmp: Path, extra: str, base: Path = UYS1, name: str = "scenario.toml") -> Path:
    """A copy of a shipped scenario with extra TOML appended."""
    out = tmp / name
    out.write_text(base.read_text() + "\n" + extra)
    return out


def test_make_case_refuses_an_index_outside_the_campaign_and_names_a_failed_draw(
        camp: mcc.Campaign, monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(CampaignError, match=r"c.toml: case 20: not a case of the campaign \(0..19\)"):
        make_case(camp, 20, UYS1_MODEL)
    with pytest.raises(CampaignError, match="case -1"):
        make_case(camp, -1, UYS1_MODEL)
    monkeypatch.setattr(dists, "INERTIA_MAX_DRAWS", 0)
    with pytest.raises(CampaignError) as exc:
        make_case(camp, 0, UYS1_MODEL)
    assert "[disperse] 'spacecraft.inertia_kg_m2': case 0: normal: no physical inertia in 0 draws" in str(exc.value)


# --- the case document ----------------------------------------------------------------------------


def test_case_document_applies_the_values_and_pins_the_fsw_model(camp: mcc.Campaign) -> None:
    case = next(make_case(camp, k, UYS1_MODEL) for k in range(camp.cases) if "faults.wheel" in make_case(
        camp, k, UYS1_MODEL).values)
    doc = case_document(camp, case, UYS1_MODEL)
    assert tomllib.loads(tomli_w.dumps(doc)) == doc  # a TOML document as it is
    assert doc["simulation"]["seed"] == case.seed
    assert doc["fsw"]["model"] == UYS1_PINNED  # the FSW keeps its nominal knowledge
    assert doc["fsw"]["estimator"] == case.values["fsw.estimator"] and doc["fsw"]["kd"] == 2.5
    assert doc["initial"]["q_BN"] == case.values["initial.q_BN"]
    assert doc["spacecraft"]["inertia_kg_m2"] == case.values["spacecraft.inertia_kg_m2"]
    assert doc["actuators"]["wheel"][1]["torque_max_Nm"] == case.values["actuators.wheel[1].torque_max_Nm"]
    assert doc["actuators"]["wheel"][0]["axis_B"] == case.values["actuators.wheel[0].axis_B"]
    assert doc["actuators"]["wheel"][2] == camp.nominal["actuators"]["wheel"][2]
    assert doc["faults"]["wheel"] == [case.values["faults.wheel"]]
    assert doc["meta"]["name"] == "uys1_pd_mekf_2hz" and doc["meta"]["source"] == str(UYS1)
    ov = doc["meta"]["overrides"]
    assert ov[0] == f"simulation.seed={case.seed}" and ov[1].startswith("fsw.model={ inertia_kg_m2 = [[0.1521, 0.0,")
    assert [o.partition("=")[0] for o in ov[2:]] == [d.key for d in camp.dispersions]
    assert ov[-1] == "faults.wheel=" + mcases.toml_literal([case.values["faults.wheel"]])
    # the case is exactly what `adcs run NOMINAL --set O ...` resolves with its overrides
    assert scn.resolve(camp.scenario, ov) == doc
    assert camp.nominal == tomllib.loads(UYS1.read_text())  # the nominal is left alone


def test_wheel_failure_is_appended_and_fsw_model_keys_apply_on_the_pinned_model(tmp_path: Path) -> None:
    scen = _with(tmp_path, '[[faults.wheel]]\nwheels = [2]\nmode = "no_torque"\ntime_s = 10.0\n'
                           "[fsw.model]\ninertia_kg_m2 = [0.16, 0.16, 0.04]\n")
    c = mcc.load(campaign_file(tmp_path, '"faults.wheel" = { dist = "wheel_failure", mode = "stuck", time_s = 99.0, '
                                         'wheels = [0] }\n'
                                         '"fsw.model.wheel[1].torque_max_Nm" = { dist = "uniform", low = 1e-3, '
                                         'high = 1.5e-3 }\n', scenario=scen))
    model = copy.deepcopy(UYS1_MODEL)
    model["J_B"] = [[0.16, 0.0, 0.0], [0.0, 0.16, 0.0], [0.0, 0.0, 0.04]]  # the scenario's own [fsw.model]
    case = make_case(c, 0, model)
    doc = case_document(c, case, model)
    assert doc["faults"]["wheel"] == [{"wheels": [2], "mode": "no_torque", "time_s": 10.0},
                                      {"wheels": [0], "mode": "stuck", "time_s": 99.0}]
    assert doc["fsw"]["model"]["inertia_kg_m2"] == model["J_B"]
    w = doc["fsw"]["model"]["wheel"]
    assert len(w) == 3 and 1e-3 <= w[1]["torque_max_Nm"] <= 1.5e-3 and w[0]["torque_max_Nm"] == 0.002
    assert doc["actuators"]["wheel"][1]["torque_max_Nm"] == 2.0e-3  # the plant is not changed
    assert scn.resolve(c.scenario, doc["meta"]["overrides"]) == doc


def test_case_document_without_a_model_and_of_an_open_loop_scenario(tmp_path: Path) -> None:
    c = mcc.load(campaign_file(tmp_path, '"initial.w_BN_B_deg_s" = { dist = "uniform_ball", radius = 0.1 }\n',
                               scenario=CBERS))
    case = make_case(c, 4, UYS1_MODEL)
    doc = case_document(c, case, UYS1_MODEL)  # open loop: no FSW table, nothing to pin
    assert "fsw" not in doc
    assert doc["openloop"]["torque_csv"] == str(ROOT / "scenarios" / "cbers4_open_loop_torque.csv")  # absolute
    w = mcases.toml_literal(case.values["initial.w_BN_B_deg_s"])
    assert doc["meta"]["overrides"] == [f"simulation.seed={case.seed}", f"initial.w_BN_B_deg_s={w}"]
    assert scn.resolve(c.scenario, doc["meta"]["overrides"]) == doc
    u = mcc.load(campaign_file(tmp_path, '"fsw.kd" = { dist = "uniform", low = 2.0, high = 3.0 }\n', name="u.toml"))
    assert "model" not in case_document(u, make_case(u, 0, None), None)["fsw"]
    m = mcc.load(campaign_file(tmp_path, '"fsw.model.wheel[0].torque_max_Nm" = { dist = "uniform", low = 1e-3, '
                                         'high = 2e-3 }\n', name="m.toml"))
    with pytest.raises(CampaignError, match=r"m.toml: \[disperse\] 'fsw.model.wheel\[0\].torque_max_Nm': case 0: the "
                                            r"scenario has no \[fsw.model\] to set it in: give the nominal model"):
        case_document(m, make_case(m, 0, None), None)


def test_toml_literals_read_back_equal() -> None:
    values: list[Any] = [0.1, 1e-300, -2.5e17, 5e-324, math.inf, -math.inf, 7, -3, True, False, "mekf",
                         'a "quoted" \\ back\nslash\x7f é', [], [1, 2.0, [3.5, "x"]],
                         {"wheels": [1], "mode": "stuck", "time_s": 12.5, "odd key": {}}, 0.30000000000000004]
    for v in values:
        assert scn.parse_value(mcases.toml_literal(v), "test") == v, v
    assert math.isnan(scn.parse_value(mcases.toml_literal(math.nan), "test"))
    assert mcases.toml_literal(np.float64(0.1)) == "0.1"


# --- check_echo -----------------------------------------------------------------------------------


NOMINAL_TABLE: dict[str, Any] = {
    "dt_s": 0.01, "J_B": [[0.1521, 0.0, 0.0], [0.0, 0.1521, 0.0], [0.0, 0.0, 0.0375]], "estimator": "mekf",
    "controller": "pd", "kp": 1.0, "kd": 2.5, "ua_law": "cnbq", "fdir_persist_steps": 50, "gyro": False,
    "n_wheels": 3, "wheel_axis_B": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]],
    "wheel_torque_max_Nm": [0.002, 0.002, 0.002, 0.001], "wheel_h_max_Nms": [0.03, 0.03, 0.03, 0.01],
}

REQUEST = Case(index=7, seed=123, columns={}, values={
    "initial.q_BN": [0.5, 0.5, 0.5, 0.5000000001],             # unit within the loader's 1e-6: normalised
    "actuators.wheel[0].axis_B": [2.0, 0.0, 0.1],              # a direction: normalised
    "spacecraft.inertia_kg_m2": [0.16, 0.15, 0.04],            # echoed as 3x3
    "actuators.wheel[1].torque_max_Nm": 1.7e-3,                # echoed inside actuators.wheel
    "sensors.star_tracker.rate_hz": 4,                         # an integer for a float key: the same number
    "fsw.estimator": "ekf",
    "faults.wheel": {"wheels": [1], "mode": "stuck", "time_s": 120.25},
})


def faithful_echo() -> dict[str, Any]:
    q = np.array(REQUEST.values["initial.q_BN"])
    a = np.array(REQUEST.values["actuators.wheel[0].axis_B"])
    return {"keys": {
        "initial.q_BN": (q / np.linalg.norm(q)).tolist(),
        "actuators.wheel[0].axis_B": (a / np.linalg.norm(a)).tolist(),
        "spacecraft.inertia_kg_m2": [[0.16, 0.0, 0.0], [0.0, 0.15, 0.0], [0.0, 0.0, 0.04]],
        "actuators.wheel": [{"torque_max_Nm": 2e-3}, {"torque_max_Nm": 1.7e-3, "coulomb_Nm": 0.0}, {}],
        "sensors.star_tracker.rate_hz": 4.0,
        "fsw.estimator": "ekf",
        "faults.wheel": [{"wheels": [0], "mode": "no_torque", "time_s": 5.0},
                         {"wheels": [1], "mode": "stuck", "time_s": 120.25}],
        "simulation.seed": 123,
    }, "fsw_table": NOMINAL_TABLE}


def case_table(**changes: Any) -> dict[str, Any]:
    t = copy.deepcopy(NOMINAL_TABLE)
    t["estimator"] = "ekf"  # what fsw.estimator set
    t.update(changes)
    return {"id": {"version": 1}, "table": t}


def test_check_echo_accepts_a_faithful_echo(reg: fswtable.Registry) -> None:
    assert check_echo(REQUEST, faithful_echo(), case_table(), NOMINAL_TABLE, registry=reg) == []
    # a pinned axis the loader normalised again may move in its last bits
    t = case_table(wheel_axis_B=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0 - 2**-52], [0.0, 0.0, 0.0]])
    assert check_echo(REQUEST, faithful_echo(), t, NOMINAL_TABLE, registry=reg) == []


@pytest.mark.parametrize("key, echoed, parts", [
    ("actuators.wheel[0].axis_B", [0.999, 0.0, 0.0447], ["actuators.wheel[0].axis_B: requested [2.0, 0.0, 0.1], "
                                                         "the sim applied [0.999, 0.0, 0.0447]"]),
    ("initial.q_BN", [0.5, 0.5, 0.5, 0.5 + 1e-9], ["initial.q_BN: requested"]),
    ("spacecraft.inertia_kg_m2", [[0.16, 0.0, 0.0], [0.0, 0.15, 0.0], [0.0, 0.0, 0.0375]],
     ["spacecraft.inertia_kg_m2: requested [0.16, 0.15, 0.04]"]),
    ("sensors.star_tracker.rate_hz", 2.0, ["sensors.star_tracker.rate_hz: requested 4, the sim applied 2.0"]),
    ("fsw.estimator", "mekf", ['fsw.estimator: requested "ekf", the sim applied "mekf"']),
    ("faults.wheel", [{"wheels": [1], "mode": "stuck", "time_s": 120.0}],
     ['faults.wheel: the requested failure { wheels = [1], mode = "stuck", time_s = 120.25 } is not in the '
      'echoed list']),
])
def test_check_echo_finds_an_altered_value(reg: fswtable.Registry, key: str, echoed: Any, parts: list[str]) -> None:
    echo = faithful_echo()
    echo["keys"][key] = echoed
    lines = check_echo(REQUEST, echo, case_table(), NOMINAL_TABLE, registry=reg)
    assert len(lines) == 1 and lines[0].startswith("case 7: "), lines
    for p in parts:
        assert p in lines[0], (p, lines[0])


def test_check_echo_finds_a_value_inside_a_table_and_a_missing_key(reg: fswtable.Registry) -> None:
    echo = faithful_echo()
    echo["keys"]["actuators.wheel"][1]["torque_max_Nm"] = 2e-3
    del echo["keys"]["fsw.estimator"]
    lines = check_echo(REQUEST, echo, case_table(), NOMINAL_TABLE, registry=reg)
    assert lines == ["case 7: actuators.wheel[1].torque_max_Nm: requested 0.0017, the sim applied 0.002",
                     'case 7: fsw.estimator: requested "ekf", not in the echo']
    assert check_echo(REQUEST, {"fsw_table": {}}, case_table(), NOMINAL_TABLE, registry=reg)[0] == \
        'case 7: the echo has no "keys" table'


def test_check_echo_finds_an_fsw_table_that_learnt_the_plant(reg: fswtable.Registry) -> None:
    lines = check_echo(REQUEST, faithful_echo(), case_table(J_B=[[0.16, 0.0, 0.0], [0.0, 0.15, 0.0],
                                                                 [0.0, 0.0, 0.04]]), NOMINAL_TABLE, registry=reg)
    assert lines == ["case 7: fsw table J_B: [[0.16, 0.0, 0.0], [0.0, 0.15, 0.0], [0.0, 0.0, 0.04]], the nominal's is "
                     "[[0.1521, 0.0, 0.0], [0.0, 0.1521, 0.0], [0.0, 0.0, 0.0375]] (no dispersed key sets it: the "
                     "FSW did not keep its nominal knowledge)"]
    lines = check_echo(REQUEST, faithful_echo(), case_table(kp=1.5, wheel_torque_max_Nm=[0.002, 0.0017, 0.002, 0.001]),
                       NOMINAL_TABLE, registry=reg)
    assert [ln.split(":")[1] for ln in lines] == [" fsw table kp", " fsw table wheel_torque_max_Nm"]
    t = case_table()
    del t["table"]["gyro"]
    assert check_echo(REQUEST, faithful_echo(), t, NOMINAL_TABLE, registry=reg) == [
        "case 7: fsw table gyro: missing from the case's table"]


def test_the_fields_a_dispersed_key_may_change(reg: fswtable.Registry) -> None:
    assert mcases.table_fields_set(["fsw.kd", "initial.q_BN", "actuators.wheel[0].axis_B"], reg) == {"kd"}
    assert mcases.table_fields_set(["fsw.controller"], reg) == {"controller", "ua_law"}
    assert mcases.table_fields_set(["fsw.ki", "fsw.wheel_disabled", "fsw.mekf_att_noise_deg"], reg) == {
        "robust_pid_ki", "wheel_enabled", "mekf_R_att"}
    assert mcases.table_fields_set(["simulation.fsw_period_s"], reg) == {"dt_s", "fdir_persist_steps"}
    assert mcases.table_fields_set(["fsw.model.inertia_kg_m2", "fsw.model.wheel[1].momentum_max_Nms"], reg) == {
        "J_B", "wheel_h_max_Nms"}
    assert mcases.table_fields_set(["fsw.model.wheel[1]"]) == {"wheel_axis_B", "wheel_torque_max_Nm", "wheel_h_max_Nms"}
    assert mcases.table_fields_set(["fsw.model.wheel"]) == set(mcases.MODEL_FIELDS)
    # the fields a dispersed key sets are not compared
    req = Case(index=0, seed=1, columns={}, values={"fsw.kd": 3.0, "fsw.controller": "hybrid"})
    t = copy.deepcopy(NOMINAL_TABLE) | {"kd": 3.0, "controller": "underactuated", "ua_law": "hybrid"}
    echo = {"keys": {"fsw.kd": 3.0, "fsw.controller": "hybrid"}}
    assert check_echo(req, echo, t, NOMINAL_TABLE, registry=reg) == []


# --- with the real sim ----------------------------------------------------------------------------


def _table(sim: Path, path: Path) -> dict[str, Any]:
    out = subprocess.run([str(sim), str(path), "--print-fsw-table"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return tomllib.loads(out.stdout)


def test_case_documents_run_and_the_fsw_keeps_its_nominal_model(tmp_path: Path, reg: fswtable.Registry) -> None:
    """The sim's loader accepts case documents of the pyramid (full inertia, four tilted wheels): their FSW table
    is the nominal's bit for bit (same CRC-32) except the dispersed fsw.kd, and check_echo agrees."""
    sim = build_dir() / "sim" / "adcs_sim_node_f64"
    c = mcc.load(campaign_file(tmp_path, """
"spacecraft.inertia_kg_m2" = { dist = "normal", rel_sigma = 0.1, axes_sigma_deg = 3.0 }
"actuators.wheel[0].axis_B" = { dist = "misalignment", sigma_deg = 1.0 }
"actuators.wheel[3].momentum_max_Nms" = { dist = "normal", rel_sigma = 0.05, truncate_sigma = 3 }
"initial.q_BN" = { dist = "uniform_rotation" }
"fsw.kd" = { dist = "uniform", low = 2.0, high = 3.0 }
"faults.wheel" = { dist = "wheel_failure", mode = "no_torque", time_s = 100.0 }
""", scenario=PYRAMID), registry=reg)
    nominal = _table(sim, PYRAMID)
    for k in range(3):
        case = make_case(c, k, nominal["table"])
        path = tmp_path / f"case_{k}.toml"
        path.write_text(tomli_w.dumps(case_document(c, case, nominal["table"])))
        table = _table(sim, path)
        t, n = table["table"], nominal["table"]
        assert t["kd"] == case.values["fsw.kd"]
        assert {f: t[f] for f in n if f != "kd"} == {f: n[f] for f in n if f != "kd"}
        assert fswtable.crc32(dict(t, kd=n["kd"]), reg) == fswtable.crc32(n, reg)
        echo = {"keys": {key: _as_loaded(key, v) for key, v in case.values.items()}}
        assert check_echo(case, echo, table, nominal, registry=reg) == []
        learnt = copy.deepcopy(table)
        learnt["table"]["J_B"] = case.values["spacecraft.inertia_kg_m2"]
        assert [ln.split(":")[1] for ln in check_echo(case, echo, learnt, nominal, registry=reg)] == [" fsw table J_B"]


def _as_loaded(key: str, v: Any) -> Any:
    """A hand-written echo of a requested value: what the loader keeps of it."""
    if key == "faults.wheel":
        return [v]
    if dists.QUATERNION_KEYS.fullmatch(key) or dists.UNIT_VECTOR_KEYS.fullmatch(key):
        a = np.array(v)
        return (a / np.linalg.norm(a)).tolist()
    return v
