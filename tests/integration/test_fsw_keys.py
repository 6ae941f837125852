"""Every [fsw] key the sim's loader accepts reaches the flight core. The keys are those of the table registry
(fsw/inc/adcs/adcs_table_fields.h, read from `adcs_table_tool --json`): a scenario sets every one of them to a
value that changes its field from the UYS-1 default table, the sim resolves it (--print-fsw-table), and the
closed loop runs a few steps in process and over LCM; in both, the FSW's telemetry reports the CRC-32 of that
table, so the core ran exactly the table the keys resolve to. The spacecraft model left [fsw] (J_diag,
torque_max_Nm, h_max_Nms): the loader refuses those keys and says where the model is now."""

from __future__ import annotations

import math
import subprocess
import tomllib
from pathlib import Path
from typing import Any

import pytest

from adcs_harness import fswtable, telemetry

from conftest import DATA, Fsw, exe
from test_lockstep import run_sim

GYRO = "[sensors.gyro]\nenabled = true\narw_deg_rt_h = 0.15\n\n"

# The values the generic rule below cannot pick: the pointing law must be underactuated once a wheel is left out
# (a 3-axis law on two wheels is refused), q_ref must stay a unit quaternion, w_ref must stay within the measured
# rate limit. Every other key: its default value changed by a factor (reals; a small value when it is 0), a step
# (integers), the other flag or the next value name.
SPECIAL: dict[str, Any] = {
    "controller": "underactuated",
    "wheel_disabled": 2,
    "q_ref": [0.0, 0.0, math.sin(math.radians(0.5)), math.cos(math.radians(0.5))],
    "w_ref_deg_s": [0.001, -0.001, 0.002],
}


def _default_table(build: Path) -> dict[str, Any]:
    out = subprocess.run([str(fswtable.table_tool(build)), "--default-toml"], check=True, capture_output=True,
                         text=True).stdout
    return tomllib.loads(out)["table"]


def _flat(v: Any) -> list[Any]:
    return [x for e in v for x in _flat(e)] if isinstance(v, list) else [v]


def _key_value(f: fswtable.Field, xform: str, scale: float, stored: Any, dt_s: float) -> Any:
    """A scenario value for field f's key that resolves to a stored value other than the default `stored`."""
    if f.kind == "enum":
        names = [a[0] for a in f.enums]
        return names[(names.index(next(a[0] for a in f.enums if stored in a)) + 1) % len(names)]
    if f.kind == "bool":
        return not stored
    if xform == "steps":
        return (stored + 1) * dt_s
    if f.kind == "int":
        return stored + 1 if stored + 1 <= f.hi else stored - 1
    elems = _flat(stored)
    if all(x == 0 for x in elems):  # a factor would keep it: a small value inside the bounds instead
        elems = [max(f.lo, 0.0) + 1e-3 * min(f.hi - max(f.lo, 0.0), 1.0)] * len(elems)
    factor = 1.01 if all(abs(x) * 1.01 <= f.hi for x in elems) else 0.99
    if xform == "square":
        key = [math.sqrt(x) / scale * factor for x in elems]
    elif xform == "scale":
        key = [x / scale * factor for x in elems]
    else:  # none, sym2 (the 3x3 form), broadcast (one number per element)
        key = [x * factor for x in elems]
    if isinstance(stored, list) and isinstance(stored[0], list):
        n = len(stored[0])
        return [key[i:i + n] for i in range(0, len(key), n)]
    return key if isinstance(stored, list) else key[0]


def _every_key_scenario(build: Path, tmp_path: Path) -> tuple[Path, list[str]]:
    """A short scenario with every [fsw] key of the registry set; returns (its path, the keys)."""
    import json

    reg_doc = json.loads(subprocess.run([str(fswtable.table_tool(build)), "--json"], check=True,
                                        capture_output=True, text=True).stdout)
    reg = fswtable.parse_registry(reg_doc)
    default = _default_table(build)
    lines = ["[fsw]"]
    keys = []
    for f, raw in zip(reg.fields, reg_doc["fields"]):
        if not raw["key"]:
            continue
        keys.append(raw["key"])
        v = SPECIAL[raw["key"]] if raw["key"] in SPECIAL else _key_value(
            f, raw["xform"], float(raw["scale"]), default[f.name], default["dt_s"])
        lines.append(f"{raw['key']} = {json.dumps(v)}")
    base = (DATA / "short_pd_ekf.toml").read_text()
    base = base[: base.index("[fsw]")].replace("duration_s = 5.0", "duration_s = 0.05")
    path = tmp_path / "every_key.toml"
    path.write_text(base + GYRO + "\n".join(lines) + "\n")
    return path, keys


def _scenario(tmp_path: Path, fsw: str) -> Path:
    base = (DATA / "short_pd_ekf.toml").read_text()
    path = tmp_path / "s.toml"
    path.write_text(base[: base.index("[fsw]")].replace("duration_s = 5.0", "duration_s = 0.1") + fsw)
    return path


@pytest.mark.req("LINK-06")
def test_every_fsw_key_reaches_the_core(build: Path, url: str, tmp_path: Path, fsw_factory: list[Fsw]) -> None:
    scen, keys = _every_key_scenario(build, tmp_path)
    assert len(keys) >= 50 and "wheel_disabled" in keys and "kd" in keys
    sim = exe(build, "sim", "f64")
    p = subprocess.run([str(sim), str(scen), "--print-fsw-table"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    (tmp_path / "fsw_table.toml").write_text(p.stdout)
    doc = fswtable.load(tmp_path / "fsw_table.toml")
    reg = fswtable.registry(build)
    crc = fswtable.id_int(doc["id"]["crc32"])
    assert fswtable.crc32(doc, reg) == crc
    # every key changed its field: none was dropped on the way into the table
    default = _default_table(build)
    keyed = [f.name for f in reg.fields if f.key]
    assert len(keyed) == len(keys)
    assert [n for n in keyed if doc["table"][n] == default[n]] == []
    for link in ("inproc", "lcm"):
        out = tmp_path / link
        out.mkdir()
        if link == "lcm":
            fsw_factory.append(Fsw(build, "f64", url))
        r = run_sim(build, "f64", scen, out, link, url if link == "lcm" else "")
        assert r.returncode == 0, r.stderr
        tables = telemetry.read_log(out / "run.lcmlog")
        tlm = tables["ADCS_FSW_TLM"]
        assert len(tlm) == 5
        assert set(tlm["table_crc32"].tolist()) == {fswtable.signed32(crc)}, link
        st = tables["ADCS_FSW_TABLE_STATUS"]
        assert int(st["status"][0]) == 0 and int(st["active_crc32"][0]) == fswtable.signed32(crc), link


@pytest.mark.req("LINK-06")
def test_out_of_range_table_names_the_entry(build: Path, tmp_path: Path) -> None:
    """A value the loader accepts but the core's table validation refuses is named."""
    r = subprocess.run([str(exe(build, "sim", "f64")),
                        str(_scenario(tmp_path, "[fsw]\nrobust_pd_Kd1 = [1.0, 5.0]\n")), "--link", "inproc"],
                       capture_output=True, text=True)
    assert r.returncode == 4
    assert "refuses the table: robust_pd_Kd1 (fsw.robust_pd_Kd1)" in r.stderr, r.stderr
    assert "not symmetric positive definite" in r.stderr, r.stderr


@pytest.mark.parametrize("fsw, key", [
    ('[fsw]\nestimatr = "ekf"\n', "estimatr"), ('[fsw]\nestimator = "none"\n', "estimator"),
    ("[fsw]\nkp = -1.0\n", "kp"),
])
@pytest.mark.req("LINK-06")
def test_unknown_key_and_bad_value_name_the_key(build: Path, tmp_path: Path, fsw: str, key: str) -> None:
    r = subprocess.run([str(exe(build, "sim", "f64")), str(_scenario(tmp_path, fsw)), "--print-fsw-table"],
                       capture_output=True, text=True)
    assert r.returncode == 2, fsw
    first = r.stderr.splitlines()[0]
    assert f"'fsw.{key}'" in first and "s.toml" in first, r.stderr


@pytest.mark.parametrize("fsw, where", [
    ("[fsw]\nJ_diag = [1.0, 1.0, 1.0]\n", "spacecraft.inertia_kg_m2"),
    ("[fsw]\ntorque_max_Nm = 2.0e-3\n", "[[actuators.wheel]]"),
    ("[fsw]\nh_max_Nms = 30.0e-3\n", "[[actuators.wheel]]"),
])
@pytest.mark.req("LINK-06")
def test_the_model_keys_left_fsw_and_the_message_says_where_they_are(build: Path, tmp_path: Path, fsw: str,
                                                                       where: str) -> None:
    r = subprocess.run([str(exe(build, "sim", "f64")), str(_scenario(tmp_path, fsw)), "--print-fsw-table"],
                       capture_output=True, text=True)
    assert r.returncode == 2, fsw
    first = r.stderr.splitlines()[0]
    key = fsw.split("\n")[1].split(" =")[0]
    assert f"unknown key 'fsw.{key}'" in first and where in first and "fsw.model" in first, first


@pytest.mark.req("LINK-06")
def test_mekf_estimator_and_gyro_flag(build: Path, tmp_path: Path) -> None:
    """With estimator = "mekf" and the gyro the run works (the table and its status first in the log, then
    ADCS_GYRO after ADCS_STAR_TRACKER); fsw.gyro = true without a simulated gyro is refused by the loader, naming
    the key."""
    sim = exe(build, "sim", "f64")
    scen = _scenario(tmp_path, GYRO + '[fsw]\nestimator = "mekf"\ngyro = true\n')
    log = tmp_path / "run.lcmlog"
    r = subprocess.run([str(sim), str(scen), "--link", "inproc", "--log", str(log)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    import lcm  # noqa: PLC0415

    channels = [ev.channel for ev in lcm.EventLog(str(log), "r")]
    assert channels[:8] == ["ADCS_FSW_TABLE", "ADCS_FSW_TABLE_STATUS", "ADCS_TRUTH", "ADCS_WHEEL_TACH",
                            "ADCS_STAR_TRACKER", "ADCS_GYRO", "ADCS_FSW_TLM", "ADCS_WHEEL_CMD"]
    bad = tmp_path / "bad.toml"
    bad.write_text(scen.read_text().replace(GYRO, ""))
    r = subprocess.run([str(sim), str(bad), "--print-fsw-table"], capture_output=True, text=True)
    assert r.returncode == 2 and "fsw.gyro" in r.stderr, r.stderr
