"""adcs_harness.mc.campaign: campaign files loaded and validated before anything runs; every refusal is one line
naming the campaign file, the table or key and the fault."""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

import pytest

from adcs_harness import fswtable
from adcs_harness.mc import campaign as mcc

pytestmark = pytest.mark.req("MC-07")

ROOT = Path(__file__).resolve().parents[2]
UYS1 = ROOT / "scenarios" / "uys1_pd_mekf_2hz.toml"
PYRAMID = ROOT / "scenarios" / "pyramid4_pd_mekf_2hz.toml"
CBERS = ROOT / "scenarios" / "cbers4_open_loop.toml"


@pytest.fixture(scope="module")
def reg() -> fswtable.Registry:
    return fswtable.registry()


def write(tmp: Path, disperse: str = "", *, header: str | None = None, scenario: Path = UYS1,
          name: str = "c.toml") -> Path:
    head = header if header is not None else f"[campaign]\nscenario = '{scenario}'\ncases = 10\nseed = 2026\n"
    path = tmp / name
    path.write_text(head + ("\n[disperse]\n" + disperse if disperse else ""))
    return path


def refused(path: Path, *parts: str, **kw: object) -> str:
    with pytest.raises(mcc.CampaignError) as exc:
        mcc.load(path, **kw)  # type: ignore[arg-type]
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(f"{path}: "), msg
    for p in parts:
        assert p in msg, (p, msg)
    return msg


def test_load_the_example_campaign(tmp_path: Path) -> None:
    shutil.copy(UYS1, tmp_path / "uys1_pd_mekf_2hz.toml")
    path = write(tmp_path, header='[campaign]\nscenario = "uys1_pd_mekf_2hz.toml"\ncases = 500\nseed = 2026\n',
                 disperse="""
"initial.q_BN" = { dist = "uniform_rotation" }
"initial.w_BN_B_deg_s" = { dist = "uniform_ball", radius = 1.0 }
"spacecraft.inertia_kg_m2" = { dist = "normal", rel_sigma = 0.05 }
"actuators.wheel[1].torque_max_Nm" = { dist = "uniform", low = 1.6e-3, high = 2.0e-3 }
"sensors.star_tracker.rate_hz" = { dist = "choice", values = [1.0, 2.0, 4.0] }
"actuators.wheel[0].axis_B" = { dist = "misalignment", sigma_deg = 0.5 }
"faults.wheel" = { dist = "wheel_failure", mode = "stuck", time_s = { low = 50.0, high = 250.0 }, probability = 0.2 }
""")
    c = mcc.load(path)
    assert c.path == path and c.scenario == (tmp_path / "uys1_pd_mekf_2hz.toml").resolve()
    assert c.scenario.is_absolute() and (c.cases, c.seed) == (500, 2026)
    assert c.nominal == tomllib.loads(UYS1.read_text())
    assert [d.key for d in c.dispersions] == [  # file order
        "initial.q_BN", "initial.w_BN_B_deg_s", "spacecraft.inertia_kg_m2", "actuators.wheel[1].torque_max_Nm",
        "sensors.star_tracker.rate_hz", "actuators.wheel[0].axis_B", "faults.wheel"]
    assert c.dispersions[2] == mcc.Dispersion(key="spacecraft.inertia_kg_m2", dist="normal",
                                              params={"rel_sigma": 0.05})
    assert c.dispersions[2].path == ("spacecraft", "inertia_kg_m2")
    # wheel_failure's default wheels are the scenario's
    assert c.dispersions[-1].params == {"mode": "stuck", "time_s": {"low": 50.0, "high": 250.0},
                                        "probability": 0.2, "wheels": [0, 1, 2]}
    # --cases / --seed override the file's
    c2 = mcc.load(path, cases=3, seed=0)
    assert (c2.cases, c2.seed) == (3, 0) and c2.dispersions == c.dispersions


def test_dotted_bare_keys_and_no_dispersion(tmp_path: Path) -> None:
    c = mcc.load(write(tmp_path, 'initial.w_BN_B_deg_s = { dist = "normal", sigma = 0.1 }\n'
                                 'actuators."wheel[2]".momentum_max_Nms = '
                                 '{ dist = "uniform", low = 0.02, high = 0.03 }\n'))
    assert [d.key for d in c.dispersions] == ["initial.w_BN_B_deg_s", "actuators.wheel[2].momentum_max_Nms"]
    assert mcc.load(write(tmp_path, "")).dispersions == ()  # the cases then differ by their sim seed only


def test_fsw_keys_of_the_registry_not_in_the_scenario(tmp_path: Path, reg: fswtable.Registry) -> None:
    c = mcc.load(write(tmp_path, """
"fsw.rd_gain" = { dist = "uniform", low = 0.05, high = 0.2 }
"fsw.wheel_limit" = { dist = "choice", values = ["clip", "scale"] }
"fsw.fdir_threshold_Nm" = { dist = "normal", mean = 1e-4, rel_sigma = 0.1 }
"fsw.kd" = { dist = "normal", rel_sigma = 0.1 }
"fsw.model.inertia_kg_m2" = { dist = "normal", rel_sigma = 0.02 }
"fsw.model.wheel[1].axis_B" = { dist = "misalignment", max_deg = 0.5 }
"""), registry=reg)
    assert [d.key for d in c.dispersions][:2] == ["fsw.rd_gain", "fsw.wheel_limit"]
    c2 = mcc.load(write(tmp_path, '"fsw.ekf_gate_nis" = { dist = "uniform", low = 10.0, high = 20.0 }\n',
                        name="d.toml"))  # the registry read from the build when none is given
    assert c2.dispersions[0].key == "fsw.ekf_gate_nis"


def head(body: str) -> str:
    return "[campaign]\n" + body.replace("{s}", f"scenario = '{UYS1}'")


HEADER_ERRORS = [
    # ([campaign] and other top-level tables, expected parts of the message)
    ("[campaign]\nscenario = 'x'\ncases = 1\nseed = 1\n[extra]\n", ["[extra]", "unknown table or key"]),
    ("[disperse]\n", ["[campaign]", "missing"]),
    (head("{s}\ncases = 1\nseed = 1\nrepeat = 2\n"), ["[campaign] repeat", "unknown key", "scenario, cases, seed"]),
    (head("cases = 1\nseed = 1\n"), ["[campaign] scenario", "missing"]),
    (head("scenario = 'nowhere.toml'\ncases = 1\nseed = 1\n"), ["[campaign] scenario", "nowhere.toml",
                                                               "does not exist"]),
    (head("{s}\ncases = 0\nseed = 1\n"), ["[campaign] cases", "expected an integer in [1, 1000000]", "got 0"]),
    (head("{s}\ncases = 1000001\nseed = 1\n"), ["[campaign] cases", "got 1000001"]),
    (head("{s}\ncases = 2.5\nseed = 1\n"), ["[campaign] cases", "got 2.5"]),
    (head("{s}\ncases = true\nseed = 1\n"), ["[campaign] cases", "got True"]),
    (head("{s}\nseed = 1\n"), ["[campaign] cases", "missing"]),
    (head("{s}\ncases = 1\nseed = -1\n"), ["[campaign] seed", "expected an integer in [0, 9223372036854775807]",
                                            "got -1"]),
    (head("{s}\ncases = 1\nseed = '7'\n"), ["[campaign] seed", "got '7'"]),
    (head("{s}\ncases = 1\n"), ["[campaign] seed", "missing"]),
]


@pytest.mark.parametrize("header, parts", HEADER_ERRORS)
def test_campaign_table_errors(tmp_path: Path, header: str, parts: list[str]) -> None:
    refused(write(tmp_path, header=header), *parts)


WHEEL_0 = "{ axis_B = [1.0, 0.0, 0.0], spin_inertia_kg_m2 = 4.77e-5, torque_max_Nm = 2.0e-3, momentum_max_Nms = 0.03 }"
DISPERSE_ERRORS = [
    # (the [disperse] table, expected parts of the message)
    ('"fsw.kd" = { dist = "lognormal", sigma = 1 }',
     ["[disperse] 'fsw.kd'", "unknown distribution 'lognormal'", "normal, uniform, choice"]),
    ('"fsw.kd" = 2.0', ["[disperse] 'fsw.kd'", "expected an inline table { dist = "]),
    ('"fsw.kd" = { dist = "normal", sigma = 0.1, skew = 1 }', ["'fsw.kd'", "normal: unknown parameter skew"]),
    ('"fsw.kd" = { dist = "uniform", low = 1.0 }', ["'fsw.kd'", "uniform: missing parameter high"]),
    ('"fsw.kd" = { dist = "normal", sigma = -0.1 }', ["'fsw.kd'", "sigma must be >= 0"]),
    ('"fsw.kd" = { dist = "uniform", low = 3.0, high = 2.0 }', ["'fsw.kd'", "low must be <= high"]),
    ('"fsw.kd" = { dist = "choice", values = [] }', ["'fsw.kd'", "values must be a non-empty array"]),
    ('"fsw.kd" = { dist = "choice", values = [1.0, 2.0], weights = [1.0] }', ["weights must be 2 numbers"]),
    ('"fsw.kd" = { dist = "choice", values = [1.0, 2.0], weights = [0, 0] }', ["weights must sum to more than 0"]),
    ('"initial.w_BN_B_deg_s" = { dist = "uniform_ball", radius = 0 }',
     ["'initial.w_BN_B_deg_s'", "radius must be > 0"]),
    ('"faults.wheel" = { dist = "wheel_failure", mode = "stuck", time_s = 1.0, probability = 2.0 }',
     ["'faults.wheel'", "probability must be <= 1"]),
    ('"faults.wheel" = { dist = "wheel_failure", mode = "stuck", time_s = 1.0, wheels = [0, 5] }',
     ["'faults.wheel'", "the scenario has 3 wheel(s)"]),
    ('"faults.wheel" = { dist = "normal", sigma = 1.0 }',
     ["'faults.wheel'", "takes the distribution wheel_failure only"]),
    ('"fsw.kd" = { dist = "wheel_failure", mode = "stuck", time_s = 1.0 }',
     ["'fsw.kd'", "for the key faults.wheel only"]),
    ('"initial.w_BN_B_rad_s" = { dist = "normal", sigma = 0.1 }',
     ["'initial.w_BN_B_rad_s'", "not in the scenario uys1_pd_mekf_2hz.toml", "initial has no key 'w_BN_B_rad_s'"]),
    ('"actuators.wheel[3].torque_max_Nm" = { dist = "normal", sigma = 0.1 }',
     ["'actuators.wheel[3].torque_max_Nm'", "not in the scenario", "actuators.wheel has 3 element(s)"]),
    ('"sensors.gyro.arw_deg_rt_h" = { dist = "normal", sigma = 0.1 }',
     ["'sensors.gyro.arw_deg_rt_h'", "sensors has no key 'gyro'"]),
    ('"fsw.kdd" = { dist = "normal", sigma = 0.1, mean = 1.0 }',
     ["'fsw.kdd'", "'kdd' is not a key of the FSW table registry"]),
    ('"fsw.rd_gain" = { dist = "normal", sigma = 0.1 }', ["'fsw.rd_gain'", "not in the scenario: give mean"]),
    ('"fsw.wheel_limit" = { dist = "choice", values = ["clip", "wrap"] }',
     ["'fsw.wheel_limit'", "values[1]", "expected one of clip, scale, got 'wrap'"]),
    ('"fsw.fdir_enabled" = { dist = "uniform", low = 0, high = 1 }',
     ["'fsw.fdir_enabled'", "takes true or false: use choice"]),
    ('"fsw.ekf_max_rejects" = { dist = "uniform", low = 5, high = 10 }', ["'fsw.ekf_max_rejects'", "integers"]),
    ('"fsw.rd_gain" = { dist = "uniform", low = [0.1, 0.2], high = [0.3, 0.4] }',
     ["gives an array", "fsw.rd_gain has 1 element"]),
    ('"sensors.star_tracker.rate_hz" = { dist = "uniform_rotation" }',
     ["'sensors.star_tracker.rate_hz'", "uniform_rotation", "the nominal is a float"]),
    ('"initial.w_BN_B_deg_s" = { dist = "uniform", low = [0.0, 0.0], high = [1.0, 1.0] }',
     ["low must be a number or an array of shape [3]"]),
    ('"sensors.star_tracker.rate_hz" = { dist = "choice", values = [1.0, "4 Hz"] }',
     ["values[1] = '4 Hz' is a string, the nominal is a float"]),
    ('"initial.w_BN_B_deg_s" = { dist = "choice", values = [[0.0, 1.0, 0.0], [1.0, 0.0]] }',
     ["values[1] = [1.0, 0.0] is 2 numbers, the nominal is 3 numbers"]),
    ('"fsw.estimator" = { dist = "normal", sigma = 1.0 }',
     ["needs a number or an array of numbers; the nominal is a string"]),
    ('"initial.q_BN" = { dist = "normal", sigma = 0.01 }', ["'initial.q_BN'", "would not keep the quaternion unit"]),
    ('"initial.q_BN[3]" = { dist = "uniform", low = 0.9, high = 1.0 }',
     ["'initial.q_BN[3]'", "an element of initial.q_BN"]),
    ('"spacecraft.inertia_kg_m2[0]" = { dist = "normal", sigma = 0.001 }',
     ["an element of spacecraft.inertia_kg_m2"]),
    ('"spacecraft.inertia_kg_m2" = { dist = "uniform", low = 0.1, high = 0.2 }',
     ["would not keep the inertia symmetric and physical: use normal or choice"]),
    ('"spacecraft.inertia_kg_m2" = { dist = "normal", rel_sigma = 0.4 }', ["rel_sigma must be < 1/3"]),
    ('"actuators.wheel[0].axis_B[1]" = { dist = "normal", sigma = 0.01 }',
     ["an element of actuators.wheel[0].axis_B"]),
    ('"simulation.seed" = { dist = "choice", values = [1, 2] }', ["'simulation.seed'", "every case has its own"]),
    ('"meta.name" = { dist = "choice", values = ["a"] }', ["'meta.name'", "[meta] is not dispersed"]),
    ('"fsw..kd" = { dist = "normal", sigma = 1 }', ["[disperse] 'fsw..kd'", "malformed KEY"]),
    ('"initial.w_BN_B_deg_s" = { dist = "normal", sigma = 0.1 }\n'
     'initial."w_BN_B_deg_s[1]" = { dist = "uniform", low = 0, high = 1 }',
     ["[disperse] 'initial.w_BN_B_deg_s[1]'", "overlaps the dispersed key 'initial.w_BN_B_deg_s'"]),
    (f'"actuators.wheel[0]" = {{ dist = "choice", values = [{WHEEL_0}] }}\n'
     '"actuators.wheel[0].torque_max_Nm" = { dist = "uniform", low = 1e-3, high = 2e-3 }',
     ["'actuators.wheel[0].torque_max_Nm'", "overlaps the dispersed key 'actuators.wheel[0]'"]),
]


@pytest.mark.parametrize("disperse, parts", DISPERSE_ERRORS)
def test_dispersion_errors(tmp_path: Path, reg: fswtable.Registry, disperse: str, parts: list[str]) -> None:
    refused(write(tmp_path, disperse), *parts, registry=reg)


def test_the_same_key_twice_dotted_and_quoted(tmp_path: Path) -> None:
    # TOML refuses the same quoted key twice; a dotted bare key and the quoted one are different TOML keys
    path = write(tmp_path, '"initial.w_BN_B_deg_s" = { dist = "normal", sigma = 0.1 }\n'
                           'initial.w_BN_B_deg_s = { dist = "uniform", low = 0, high = 1 }\n')
    refused(path, "[disperse] 'initial.w_BN_B_deg_s'", "dispersed twice")


def test_argument_overrides_are_checked(tmp_path: Path) -> None:
    path = write(tmp_path)
    refused(path, "--cases", "integer in [1, 1000000]", "got 0", cases=0)
    refused(path, "--seed", "got 9223372036854775808", seed=2**63)
    refused(path, "--seed", "got -1", seed=-1)
    assert mcc.load(path, seed=2**63 - 1).seed == 2**63 - 1


def test_file_problems(tmp_path: Path) -> None:
    refused(tmp_path / "absent.toml", "cannot read the campaign file")
    bad = tmp_path / "bad.toml"
    bad.write_text("[campaign\n")
    refused(bad, "not TOML")
    refused(write(tmp_path, header="campaign = 3\n"), "campaign", "expected a table [campaign]")
    scen = tmp_path / "broken.toml"
    scen.write_text("[simulation\n")
    refused(write(tmp_path, header=f"[campaign]\nscenario = '{scen}'\ncases = 1\nseed = 1\n"), "[campaign] scenario",
            "TOML parse error")


def test_open_loop_scenario_has_no_fsw_model(tmp_path: Path) -> None:
    """An open-loop scenario has no FSW table: fsw.model.* keys do not exist there."""
    refused(write(tmp_path, '"fsw.model.inertia_kg_m2" = { dist = "normal", rel_sigma = 0.01 }', scenario=CBERS),
            "'fsw.model.inertia_kg_m2'", "not in the scenario cbers4_open_loop.toml")
    view = mcc.nominal_view(tomllib.loads(PYRAMID.read_text()))
    assert view["fsw"]["model"]["inertia_kg_m2"][0] == [0.30, 0.004, -0.002]
    assert len(view["fsw"]["model"]["wheel"]) == 4
    assert set(view["fsw"]["model"]["wheel"][0]) == {"axis_B", "torque_max_Nm", "momentum_max_Nms"}
