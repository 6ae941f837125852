"""The parameter-table handshake over LCM (docs/tables.md): an FSW node alone on a private URL, and this test as
the sender. Tables go out on ADCS_FSW_TABLE built from fsw_table.toml (adcs_harness.fswtable: enums and flags as
their integer values, the CRC-32 of the canonical encoding); every one is answered on ADCS_FSW_TABLE_STATUS:
a valid table is activated, a field out of its bound is refused naming the field and the rule with the active
table kept, a CRC that does not match the content is corrupt, and the active table sent again is acknowledged
without a second load."""

from __future__ import annotations

import copy
import subprocess
import time
import tomllib
from pathlib import Path
from typing import Any

import lcm

from adcs_harness import fswtable, lcmtypes

from conftest import DATA, Fsw, exe
from test_lockstep import RUN_ID, Peer, control_msg


class TableSender:
    """Publishes tables and collects the FSW's answers."""

    def __init__(self, url: str, build: Path) -> None:
        self.adcs = lcmtypes.load(build)
        self.reg = fswtable.registry(build)
        self.lc = lcm.LCM(url)
        self.answers: list[Any] = []
        self.lc.subscribe("ADCS_FSW_TABLE_STATUS",
                          lambda ch, data: self.answers.append(self.adcs.fsw_table_status_t.decode(data)))

    def send(self, doc: dict[str, Any], utime: int, **kw: Any) -> Any:
        """Send the table of doc (tagged utime) until its answer comes; returns the answer."""
        msg = fswtable.to_lcm(doc, self.reg, self.adcs, utime=utime, run_id=RUN_ID, **kw)
        start = control_msg(self.adcs, self.adcs.run_control_t.CMD_START, RUN_ID)
        for _ in range(20):
            self.lc.publish("ADCS_RUN_CONTROL", start)  # the node's run (a repeat once it has it)
            self.lc.publish("ADCS_FSW_TABLE", msg.encode())
            deadline = time.monotonic() + 0.2
            while time.monotonic() < deadline:
                self.lc.handle_timeout(20)
                for a in self.answers:
                    if a.utime == utime:
                        assert (a.run_id, a.version, a.crc32) == (msg.run_id, msg.version, msg.crc32)
                        return a
        raise AssertionError(f"no ADCS_FSW_TABLE_STATUS for the table sent at {utime}")


def test_table_load_refusal_corruption_and_repeat(build: Path, url: str, fsw_factory: list[Fsw]) -> None:
    """REQ FSW-PARAM-03 (over the link)"""
    scen = DATA / "short_pd_mekf_2hz.toml"  # a table other than the boot one: its acceptance is a load
    text = subprocess.run([str(exe(build, "sim", "f64")), str(scen), "--print-fsw-table"], check=True,
                          capture_output=True, text=True).stdout
    doc = fswtable.load(tomllib.loads(text))
    fsw_factory.append(Fsw(build, "f64", url))
    iss = TableSender(url, build)
    st_t = iss.adcs.fsw_table_status_t
    crc = fswtable.id_int(doc["id"]["crc32"])
    assert fswtable.crc32(doc, iss.reg) == crc

    # (a) a valid table: activated
    a = iss.send(doc, 1_000, version=3)
    assert a.status == st_t.STATUS_ACCEPTED and (a.field, a.element, a.rule) == (-1, -1, 0)
    assert a.active_crc32 == fswtable.signed32(crc) and a.active_version == 3
    assert a.reject_count == 0
    loads = a.load_count
    assert loads == 2  # the boot table, then this one

    # (b) one field out of its bound (a correct CRC, so the content is checked): refused, the active table kept
    bad = copy.deepcopy(doc)
    bad["table"]["kd"] = 2000.0
    bad_crc = fswtable.crc32(bad, iss.reg)
    b = iss.send(bad, 2_000, version=4, crc=bad_crc)
    kd = iss.reg.field("kd")
    assert b.status == st_t.STATUS_REJECTED
    assert (b.field, b.element, b.rule, b.value) == (kd.index, 0, iss.reg.rule("bound"), 2000.0)
    assert iss.reg.rule("bound") == 2
    assert (b.active_crc32, b.active_version) == (fswtable.signed32(crc), 3)
    assert b.reject_count == 1 and b.load_count == loads

    # (c) a CRC that does not match the content: corrupt, nothing activated
    c = iss.send(doc, 3_000, version=5, crc=crc ^ 0x1)
    assert c.status == st_t.STATUS_CORRUPT and c.rule == iss.reg.rule("crc")
    assert (c.active_crc32, c.active_version) == (fswtable.signed32(crc), 3)
    assert c.load_count == loads

    # (d) the active table again (its answer was lost, say): acknowledged, not loaded a second time
    d = iss.send(doc, 4_000, version=3)
    assert d.status == st_t.STATUS_ACCEPTED and d.active_crc32 == fswtable.signed32(crc)
    assert d.load_count == loads and d.reject_count == c.reject_count

    # the core steps on the table accepted; its telemetry says which, and how many were refused
    tlm = Peer(url).step(0)
    assert tlm.table_crc32 == fswtable.signed32(crc) and tlm.table_version == 3
    assert tlm.table_load_count == loads and tlm.table_reject_count == d.reject_count

