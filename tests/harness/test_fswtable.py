"""adcs_harness.fswtable: the table of fsw_table.toml encoded and CRC-checked as the flight core does, and its
fsw_table_t message."""

from __future__ import annotations

import copy
import struct
import subprocess
import tomllib
import zlib
from pathlib import Path
from typing import Any

import pytest

from adcs_harness import fswtable, lcmtypes
from adcs_harness.paths import build_dir

pytestmark = pytest.mark.req("TBL-07")

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def default_doc() -> dict[str, Any]:
    out = subprocess.run([str(fswtable.table_tool()), "--default-toml"], check=True, capture_output=True,
                         text=True).stdout
    return tomllib.loads(out)


@pytest.fixture(scope="module")
def reg() -> fswtable.Registry:
    return fswtable.registry()


def test_crc_of_the_default_table_is_the_one_the_core_prints(default_doc: dict, reg: fswtable.Registry) -> None:
    assert fswtable.crc32(default_doc, reg) == fswtable.id_int(default_doc["id"]["crc32"])
    assert fswtable.crc32(default_doc["table"], reg) == fswtable.crc32(default_doc, reg)  # [table] alone too
    assert reg.layout_version == default_doc["id"]["layout_version"]
    assert [f.name for f in reg.fields] == list(default_doc["table"])


@pytest.mark.parametrize("scenario", ["pyramid4_pd_mekf_2hz", "uys1_ua_hybrid", "uys1_perturbed_robust_pd"])
def test_crc_of_a_resolved_scenario_is_the_one_the_sim_prints(scenario: str, reg: fswtable.Registry,
                                                              tmp_path: Path) -> None:
    out = subprocess.run([str(build_dir() / "sim" / "adcs_sim_node_f64"), str(ROOT / "scenarios" / f"{scenario}.toml"),
                          "--print-fsw-table"], check=True, capture_output=True, text=True).stdout
    (tmp_path / fswtable.FILE_NAME).write_text(out)
    doc = fswtable.load(tmp_path / fswtable.FILE_NAME)
    assert fswtable.crc32(doc, reg) == fswtable.id_int(doc["id"]["crc32"])


def test_encoding_by_kind_big_endian_in_registry_order(default_doc: dict, reg: fswtable.Registry) -> None:
    values = fswtable.image_values(default_doc, reg)
    blob = fswtable.encode(values, reg)
    size = {"real": 8, "cov": 8, "hgain": 8, "int": 4, "bool": 4, "enum": 4, "time": 8}
    assert len(blob) == sum(size[f.kind] * f.count for f in reg.fields)
    assert blob[:8] == struct.pack(">d", 0.01)  # dt_s first
    assert values["estimator"] == [1] and values["controller"] == [1]  # ekf, pd: value names from lo
    assert values["gyro"] == [0] and values["wheel_enabled"] == [1, 1, 1, 0]
    assert values["J_B"][:4] == [0.1521, 0.0, 0.0, 0.0] and len(values["wheel_axis_B"]) == 12  # rows flattened
    assert values["st_outage_us"] == [2_000_000]
    t = reg.field("st_outage_us")
    off = sum(size[f.kind] * f.count for f in reg.fields[: t.index])
    assert blob[off:off + 8] == struct.pack(">q", 2_000_000)
    assert zlib.crc32(blob) == fswtable.crc32(default_doc, reg)


def test_enum_aliases_and_errors_name_the_field(default_doc: dict, reg: fswtable.Registry) -> None:
    t = copy.deepcopy(default_doc["table"])
    assert reg.field("ua_law").enums == (("horri_palmer",), ("cnbq", "proposed"), ("hybrid",))
    t["ua_law"] = "proposed"
    a = fswtable.image_values(t, reg)["ua_law"]
    t["ua_law"] = "cnbq"
    assert a == fswtable.image_values(t, reg)["ua_law"] == [1]
    t["controller"] = "underactuated"
    assert fswtable.image_values(t, reg)["controller"] == [4]
    for change, message in (({"estimator": "kalman"}, "'estimator': expected one of raw, ekf, ekf_as_published"),
                            ({"gyro": 1}, "'gyro': expected true or false"),
                            ({"kd": "2.5"}, "'kd': expected a finite number"),
                            ({"rd_dwell_us": 5.0}, "'rd_dwell_us': expected an integer"),
                            ({"q_ref": [0.0, 0.0, 1.0]}, "'q_ref': expected 4 element(s), got 3"),
                            ({"kp": None}, "missing field(s) kp"),
                            ({"new_field": 1}, "new_field not in the registry")):
        bad = copy.deepcopy(default_doc["table"])
        for k, v in change.items():
            if v is None:
                del bad[k]
            else:
                bad[k] = v
        with pytest.raises(fswtable.TableError, match=message.replace("(", r"\(").replace(")", r"\)")):
            fswtable.crc32(bad, reg)


def test_lcm_message_carries_the_table(default_doc: dict, reg: fswtable.Registry) -> None:
    adcs = lcmtypes.load()
    msg = fswtable.to_lcm(default_doc, reg, adcs, utime=5, run_id=7)
    back = adcs.fsw_table_t.decode(msg.encode())
    assert (back.utime, back.run_id, back.layout_version, back.version) == (5, 7, 1, 0)
    assert back.crc32 == fswtable.signed32(fswtable.id_int(default_doc["id"]["crc32"]))
    assert back.kd == 2.5 and back.estimator == 1 and list(back.wheel_enabled) == [1, 1, 1, 0]
    assert list(back.J_B) == [0.1521, 0.0, 0.0, 0.0, 0.1521, 0.0, 0.0, 0.0, 0.0375]
    # version and crc as given; without an [id] the CRC is computed
    assert fswtable.to_lcm(default_doc, reg, adcs, version=9, crc=0xFFFFFFFF).crc32 == -1
    assert fswtable.to_lcm({"table": default_doc["table"]}, reg, adcs).crc32 == back.crc32
    assert fswtable.signed32(0x9184A185) == 0x9184A185 - (1 << 32) and fswtable.signed32(5) == 5


def test_load_needs_a_table(tmp_path: Path) -> None:
    (tmp_path / "a.toml").write_text("[id]\nversion = 0\n")
    with pytest.raises(fswtable.TableError, match=r"a.toml: no \[table\]"):
        fswtable.load(tmp_path / "a.toml")
    (tmp_path / "b.toml").write_text("[table\n")
    with pytest.raises(fswtable.TableError, match="b.toml: not TOML"):
        fswtable.load(tmp_path / "b.toml")
