"""The reference model configured from the resolved FSW table (fsw_table.toml): params_from_table against the
flight core's default image (adcs_table_tool --default-toml, the format of sim --print-fsw-table), conversions
by kind, errors naming the field."""

from __future__ import annotations

import copy
import dataclasses
import math
import subprocess
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from adcs_harness.paths import build_dir
from adcs_harness.reference import fsw as ref

pytestmark = pytest.mark.req("REF-06")

@pytest.fixture(scope="module")
def default_toml() -> str:
    """The UYS-1 default image as the flight core prints it (the format of sim --print-fsw-table)."""
    tool = build_dir() / "fsw" / "table" / "adcs_table_tool"
    return subprocess.run([str(tool), "--default-toml"], check=True, capture_output=True, text=True).stdout


def _fields_equal(a: Any, b: Any, path: str = "") -> list[str]:
    """Paths where two parameter objects differ (dataclasses walked field by field, arrays exactly)."""
    if dataclasses.is_dataclass(a):
        out: list[str] = []
        for f in dataclasses.fields(a):
            if f.name == "P0_diag":  # None means "P0 = R"; the table always states it
                out += _fields_equal(a.P0, b.P0, f"{path}P0")
            else:
                out += _fields_equal(getattr(a, f.name), getattr(b, f.name), f"{path}{f.name}.")
        return out
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        ok = np.shape(a) == np.shape(b) and np.array_equal(np.asarray(a, dtype=np.float64),
                                                           np.asarray(b, dtype=np.float64))
        return [] if ok else [f"{path} {a!r} != {b!r}"]
    return [] if (a == b and type(a) is type(b)) else [f"{path} {a!r} != {b!r}"]


# ---- the table ------------------------------------------------------------------------------------------------

def test_default_table_gives_todays_defaults_field_by_field(default_toml: str) -> None:
    doc = tomllib.loads(default_toml)
    assert doc["id"]["layout_version"] == 1
    p = ref.params_from_table(doc)
    assert _fields_equal(p, ref.FswParams()) == []
    # and the other way round: the model's defaults written as a table are the core's default image
    assert ref.table_from_params(ref.FswParams()) == doc["table"]
    assert [f[0] for f in ref.TABLE_FIELDS] == list(doc["table"])  # registry order


def test_table_sources_path_document_and_table_agree(default_toml: str, tmp_path: Path) -> None:
    path = tmp_path / "fsw_table.toml"
    path.write_text(default_toml)
    doc = tomllib.loads(default_toml)
    for src in (path, str(path), doc, doc["table"]):
        assert _fields_equal(ref.params_from_table(src), ref.FswParams()) == []
    for src in (path, doc, doc["table"], None):  # None: the UYS-1 default table
        assert _fields_equal(ref.ReferenceFsw(src).p, ref.FswParams()) == []
    with pytest.raises(TypeError, match="fsw_table.toml"):
        ref.ReferenceFsw(["kd=2.5"])  # type: ignore[arg-type]  # key=value entries are no configuration


def test_table_with_changes_named_fields_of_the_default_table(default_toml: str) -> None:
    assert ref.table_with() == tomllib.loads(default_toml)["table"]
    t = ref.table_with(kd=3.0, wheel_enabled=[True, True, False, False], ua_law="hybrid")
    assert (t["kd"], t["wheel_enabled"], t["ua_law"]) == (3.0, [True, True, False, False], "hybrid")
    assert {k: v for k, v in t.items() if k not in ("kd", "wheel_enabled", "ua_law")} == {
        k: v for k, v in ref.table_with().items() if k not in ("kd", "wheel_enabled", "ua_law")}
    with pytest.raises(ref.ConfigError, match="kdd not a table field"):
        ref.table_with(kdd=3.0)


def test_table_values_are_converted_by_kind() -> None:
    t = ref.table_from_params(ref.FswParams())
    t.update(estimator="mekf", controller="underactuated", ua_law="proposed", ua_axis="x", wheel_limit="scale",
             gyro=True, kd=3, st_outage_us=500_000, wheel_enabled=[True, False, True, False],
             J_B=[[1.0, 0.1, 0.0], [0.1, 2.0, 0.0], [0.0, 0.0, 3.0]])
    p = ref.params_from_table(t)
    assert (p.estimator, p.controller, p.ua.law, p.ua_axis, p.wheel_limit) == (
        ref.EST_MEKF, ref.CTRL_UNDERACTUATED, 1, 0, ref.WHEEL_LIMIT_SCALE)
    assert p.gyro is True and p.kd == 3.0 and isinstance(p.kd, float) and p.st_outage_us == 500_000
    assert p.wheel_enabled.tolist() == [1, 0, 1, 0]
    assert p.J_B[0, 1] == 0.1 and p.J_diag.tolist() == [1.0, 2.0, 3.0]
    assert ref.table_from_params(p)["ua_law"] == "cnbq"  # the first name of the value


@pytest.mark.parametrize("change, message", [
    ({"kp": None}, "missing field(s) kp"),
    ({"new_field": 1.0}, "new_field unknown to the reference model"),
    ({"estimator": "kalman"}, "'estimator': expected one of raw, ekf, ekf_as_published, mekf"),
    ({"J_B": [0.1521, 0.1521, 0.0375]}, "'J_B': expected 3 rows of 3"),
    ({"wheel_axis_B": [[1.0, 0.0, 0.0]]}, "'wheel_axis_B': expected 4 rows"),
    ({"q_ref": [0.0, 0.0, 1.0]}, "'q_ref': expected 4 values"),
    ({"kd": True}, "'kd': expected a finite number"),
    ({"kd": "2.5"}, "'kd': expected a finite number"),
    ({"gyro": 1}, "'gyro': expected true or false"),
    ({"rd_dwell_us": 5.0}, "'rd_dwell_us': expected an integer [us]"),
    ({"n_wheels": 5}, "'n_wheels': 1..4"),
])
def test_table_errors_name_the_field(change: dict[str, Any], message: str) -> None:
    t = ref.table_from_params(ref.FswParams())
    for k, v in change.items():
        if v is None:
            del t[k]
        else:
            t[k] = v
    with pytest.raises(ref.ConfigError) as exc:
        ref.params_from_table(t)
    assert message in str(exc.value)


def test_reference_fsw_from_table_steps_like_the_defaults(default_toml: str) -> None:
    a, b = ref.ReferenceFsw(tomllib.loads(default_toml)), ref.ReferenceFsw(ref.table_from_params(ref.FswParams()))
    tach = {"n_wheels": 3, "h_Nms": np.zeros(4), "status": np.zeros(4, dtype=int)}
    q = np.array([0.0, math.sin(0.3), 0.0, math.cos(0.3)])
    for k in range(20):
        st = {"utime": 10_000 * k, "sample_utime": 10_000 * k, "q_BN": q, "w_BN_B": np.array([0.0, 0.01, 0.0]),
              "status": 0}
        oa, ob = a.step(copy.deepcopy(st), tach), b.step(st, tach)
        for key in ("q_BN_est", "P_diag", "torque_body_Nm", "torque_wheel_Nm", "fault_flags", "mode"):
            np.testing.assert_array_equal(oa[key], ob[key])
