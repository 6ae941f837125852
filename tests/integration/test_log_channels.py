"""adcs_sim_node --log-channels: a log restricted to some channels holds exactly the events of those channels of
the full log, byte for byte but for the run nonce and in the same order (the table and its status always first),
and decodes to the same tables but for the nonce; an unknown channel name is a usage error (docs/sim.md)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from adcs_harness import telemetry

from conftest import DATA, Fsw, exe

ALWAYS = ("ADCS_FSW_TABLE", "ADCS_FSW_TABLE_STATUS")


def events(path: Path) -> list[tuple[str, int, bytes]]:
    """The log's events with the run nonce masked (each run draws its own: docs/security.md)."""
    return telemetry.log_events(path, mask=("run_id",))


def run(build: Path, scenario: Path, log: Path, link: str, url: str = "", channels: str | None = None,
        variant: str = "f64") -> subprocess.CompletedProcess[str]:
    cmd = [str(exe(build, "sim", variant)), str(scenario), "--link", link, "--log", str(log)]
    if url:
        cmd += ["--url", url]
    if channels is not None:
        cmd += ["--log-channels", channels]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("scenario,channels", [
    ("short_pd_ekf.toml", "ADCS_FSW_TLM,ADCS_TRUTH"),
    ("short_pd_mekf_gyro_2hz.toml", "ADCS_TRUTH,ADCS_GYRO,ADCS_FSW_TLM,ADCS_FSW_TABLE"),
])
def test_restricted_log_is_the_full_log_filtered(build: Path, tmp_path: Path, scenario: str, channels: str) -> None:
    full, part = tmp_path / "full.lcmlog", tmp_path / "part.lcmlog"
    assert run(build, DATA / scenario, full, "inproc").returncode == 0
    r = run(build, DATA / scenario, part, "inproc", channels=channels)
    assert r.returncode == 0, r.stderr
    kept = set(channels.split(",")) | set(ALWAYS)
    a, b = events(full), events(part)
    assert [e[0] for e in b[:2]] == list(ALWAYS)
    assert b == [e for e in a if e[0] in kept]
    assert {e[0] for e in b} == kept
    assert part.stat().st_size < full.stat().st_size
    ta, tb = telemetry.read_log(full), telemetry.read_log(part)
    assert set(tb) == kept
    for ch in kept:
        assert list(ta[ch].columns) == list(tb[ch].columns)
        for col in ta[ch].columns:
            if col != "run_id":
                np.testing.assert_array_equal(ta[ch][col], tb[ch][col], err_msg=f"{ch}.{col}")


def test_restricted_lcm_log_equals_restricted_inproc_log(build: Path, tmp_path: Path, url: str,
                                                         fsw_factory: list[Fsw]) -> None:
    """Over LCM too (the table handshake, then the steps): the same bytes as in process."""
    fsw_factory.append(Fsw(build, "f64", url))
    a, b = tmp_path / "lcm.lcmlog", tmp_path / "inproc.lcmlog"
    r = run(build, DATA / "short_pd_ekf.toml", a, "lcm", url=url, channels="ADCS_FSW_TLM,ADCS_TRUTH")
    assert r.returncode == 0, r.stderr
    assert run(build, DATA / "short_pd_ekf.toml", b, "inproc", channels="ADCS_FSW_TLM,ADCS_TRUTH").returncode == 0
    assert len(events(a)) > 0 and events(a) == events(b)


@pytest.mark.parametrize("channels", ["ADCS_FSW_TLM,ADCS_BOGUS", "", "ADCS_FSW_TLM,", "adcs_fsw_tlm",
                                      "ADCS_RUN_CONTROL"])
def test_unknown_channel_is_a_usage_error(build: Path, tmp_path: Path, channels: str) -> None:
    log = tmp_path / "x.lcmlog"
    r = run(build, DATA / "short_pd_ekf.toml", log, "inproc", channels=channels)
    assert r.returncode == 2
    assert "--log-channels: unknown channel" in r.stderr
    assert not log.exists()
