"""End-to-end closed loop over LCM: bit-identical to in-process, peer death, restart, malformed traffic."""

from __future__ import annotations

import json
import math
import struct
import subprocess
import time
from pathlib import Path

import lcm
import numpy as np
import pytest

from adcs_harness import errors, lcmtypes, telemetry

from conftest import DATA, Fsw, exe


def run_sim(build: Path, variant: str, scenario: Path, out: Path, link: str, url: str = "",
            extra: list[str] | None = None) -> subprocess.CompletedProcess[str]:
    cmd = [str(exe(build, "sim", variant)), str(scenario), "--link", link, "--log", str(out / "run.lcmlog"),
           "--summary", str(out / "summary.json"), *(extra or [])]
    if url:
        cmd += ["--url", url]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def assert_same_but_nonce(a: Path, b: Path, summary_a: Path, summary_b: Path) -> None:
    """Two runs' logs are equal event for event, byte for byte, but for the run nonce (run_id, random per run), and
    each log carries its own run's nonce in every message of every channel."""
    ea = telemetry.log_events(a, mask=("run_id",))
    eb = telemetry.log_events(b, mask=("run_id",))
    assert len(ea) > 0 and ea == eb
    ids = []
    for log, summary in ((a, summary_a), (b, summary_b)):
        rid = json.loads(summary.read_text())["run_id"]
        assert 0 < rid < 2**63
        for ch, t in telemetry.read_log(log).items():
            assert np.all(t["run_id"] == rid), ch
        ids.append(rid)
    assert ids[0] != ids[1]  # a fresh nonce per run


@pytest.mark.parametrize("variant,split", [("f64", False), ("f32", False), ("f64", True)])
@pytest.mark.req("LINK-01")
def test_lcm_run_equals_inproc_bit_for_bit(build: Path, url: str, tmp_path: Path, fsw_factory: list[Fsw],
                                            variant: str, split: bool) -> None:
    """Same scenario, seed and variant give byte-identical logs over LCM (one URL, or a split
    reply URL) and in-process, but for the run nonce each run draws."""
    scenario = DATA / "short_pd_ekf.toml"
    (tmp_path / "lcm").mkdir()
    (tmp_path / "inproc").mkdir()
    port = int(url.rsplit(":", 1)[1].split("?")[0])
    reply = f"udpm://239.255.76.67:{port + 10000}?ttl=0" if split else ""  # distinct private port
    fsw_factory.append(Fsw(build, variant, url, ["--reply-url", reply] if split else []))
    r = run_sim(build, variant, scenario, tmp_path / "lcm", "lcm", url,
                ["--reply-url", reply] if split else [])
    assert r.returncode == 0, r.stderr
    r = run_sim(build, variant, scenario, tmp_path / "inproc", "inproc")
    assert r.returncode == 0, r.stderr
    assert_same_but_nonce(tmp_path / "lcm" / "run.lcmlog", tmp_path / "inproc" / "run.lcmlog",
                          tmp_path / "lcm" / "summary.json", tmp_path / "inproc" / "summary.json")
    s = json.loads((tmp_path / "lcm" / "summary.json").read_text())
    assert s["steps"] == 500 and s["exit_code"] == 0


def _progress_reached(proc: subprocess.Popen[str], steps: int) -> None:
    assert proc.stdout is not None
    for line in proc.stdout:
        parts = line.split()
        if parts[:1] == ["progress"] and int(parts[1]) >= steps:
            return
    raise AssertionError("sim ended before the expected progress")


@pytest.mark.req("LINK-02")
def test_killed_fsw_gives_peer_dead_and_complete_log(build: Path, url: str, tmp_path: Path,
                                                     fsw_factory: list[Fsw]) -> None:
    """A dead FSW stops the sim with exit code 5 and a log complete up to the last step."""
    scenario = DATA / "long_pd_ekf.toml"
    fsw = Fsw(build, "f64", url)
    fsw_factory.append(fsw)
    sim = subprocess.Popen([str(exe(build, "sim", "f64")), str(scenario), "--link", "lcm", "--url", url,
                            "--log", str(tmp_path / "run.lcmlog"), "--summary", str(tmp_path / "summary.json"),
                            "--timeout-ms", "20", "--retries", "5", "--progress"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _progress_reached(sim, 1200)
    fsw.kill()
    _, err = sim.communicate(timeout=60)
    assert sim.returncode == 5, err
    assert "peer dead" in err
    summary = json.loads((tmp_path / "summary.json").read_text())
    k = summary["steps"]
    assert 1200 <= k < summary["steps_planned"]
    tables = telemetry.read_log(tmp_path / "run.lcmlog")
    for ch in ("ADCS_TRUTH", "ADCS_WHEEL_TACH", "ADCS_STAR_TRACKER", "ADCS_FSW_TLM", "ADCS_WHEEL_CMD"):
        assert np.array_equal(tables[ch]["step"], np.arange(k)), ch


@pytest.mark.req("LINK-03")
def test_restarted_fsw_resumes(build: Path, url: str, tmp_path: Path, fsw_factory: list[Fsw]) -> None:
    """A restarted FSW node picks up the run; the sim re-publishes until it answers, sees from its
    telemetry that it is back on its boot table, re-loads the run's table and counts the steps answered on
    another table (a run that did not fly its table throughout must say so)."""
    scenario = DATA / "long_pd_ekf.toml"
    fsw = Fsw(build, "f64", url)
    fsw_factory.append(fsw)
    sim = subprocess.Popen([str(exe(build, "sim", "f64")), str(scenario), "--link", "lcm", "--url", url,
                            "--log", str(tmp_path / "run.lcmlog"), "--summary", str(tmp_path / "summary.json"),
                            "--timeout-ms", "50", "--retries", "100", "--progress"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _progress_reached(sim, 1200)
    fsw.kill()
    time.sleep(0.3)
    fsw_factory.append(Fsw(build, "f64", url))
    _, err = sim.communicate(timeout=120)
    assert sim.returncode == 0, err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["steps"] == summary["steps_planned"] and summary["retries"] >= 1
    assert summary["table_reloads"] == 1 and summary["steps_off_table"] == 1, summary
    assert "re-loading the run's table" in err
    tlm = telemetry.read_log(tmp_path / "run.lcmlog")["ADCS_FSW_TLM"].last_per_step()
    off = np.flatnonzero((tlm["table_crc32"] != summary["table_crc32"]) |
                         (tlm["table_version"] != summary["table_version"]))
    assert off.size == 1 and off[0] >= 1200  # the one step the restarted node ran on its boot table


RUN_ID = 42  # the run nonce of the hand-driven peers (the sim draws a random one)


def control_msg(adcs: object, command: int, run_id: int, step: int = 0) -> bytes:
    """An encoded run_control_t of this interface version."""
    rc = adcs.run_control_t()  # type: ignore[attr-defined]
    rc.command, rc.run_id, rc.step, rc.icd_version = command, run_id, step, rc.ICD_VERSION
    return rc.encode()


class Peer:
    """A hand-driven LCM peer that feeds the FSW node and collects its telemetry. It is the node's run: its
    CMD_START (run_id) goes out before every sensor pair, as the sim re-sends it with each retry (the node takes
    the first, ignores the repeats)."""

    def __init__(self, url: str, run_id: int = RUN_ID) -> None:
        self.adcs = lcmtypes.load()
        self.lc = lcm.LCM(url)
        self.run_id = run_id
        self.tlm: list = []
        self.lc.subscribe("ADCS_FSW_TLM", lambda ch, data: self.tlm.append(self.adcs.fsw_telemetry_t.decode(data)))

    def start(self) -> None:
        self.send("ADCS_RUN_CONTROL", control_msg(self.adcs, self.adcs.run_control_t.CMD_START, self.run_id))

    def sensors(self, step: int, run_id: int | None = None) -> tuple[bytes, bytes]:
        """A valid star-tracker / tachometer pair of step (of this peer's run, or of run_id)."""
        rid = self.run_id if run_id is None else run_id
        st = self.adcs.star_tracker_t()
        st.utime = st.sample_utime = 10_000 * step
        st.step = step
        st.run_id = rid
        st.q_BN = [0.0, 0.0, 0.0, 1.0]
        st.w_BN_B = [0.0, 0.0, 0.0]
        st.status = 0
        tach = self.adcs.wheel_tach_t()
        tach.utime, tach.step, tach.n_wheels, tach.run_id = 10_000 * step, step, 3, rid
        tach.speed_rad_s = [0.0] * 4
        tach.h_Nms = [0.0] * 4
        tach.status = [0] * 4
        return st.encode(), tach.encode()

    def bundle(self, step: int, run_id: int | None = None) -> object:
        """The valid pair of step as one fsw_sensors_t (no gyro), decoded: change a field, then encode()."""
        st, tach = self.sensors(step, run_id)
        b = self.adcs.fsw_sensors_t()
        b.st, b.tach = self.adcs.star_tracker_t.decode(st), self.adcs.wheel_tach_t.decode(tach)
        b.has_gyro = 0
        return b

    def send(self, channel: str, data: bytes) -> None:
        self.lc.publish(channel, data)

    def step(self, step: int) -> object:
        """Send a valid pair for step and wait for the telemetry answering it."""
        st, tach = self.sensors(step)
        for _ in range(20):
            self.start()
            self.send("ADCS_STAR_TRACKER", st)
            self.send("ADCS_WHEEL_TACH", tach)
            deadline = time.monotonic() + 0.2
            while time.monotonic() < deadline:
                self.lc.handle_timeout(20)
                if self.tlm and self.tlm[-1].step == step:
                    return self.tlm[-1]
        raise AssertionError(f"no telemetry for step {step}")

    def drain(self, ms: int = 100) -> None:
        deadline = time.monotonic() + ms / 1000
        while time.monotonic() < deadline:
            self.lc.handle_timeout(10)


@pytest.mark.req("LINK-04")
def test_every_malformed_kind_is_counted_and_dropped(build: Path, url: str, fsw_factory: list[Fsw]) -> None:
    """Wrong fingerprint, truncated, NaN, wrong array size, oversize, stale: counted per reason."""
    fsw_factory.append(Fsw(build, "f64", url))  # the boot table
    peer = Peer(url)
    adcs = peer.adcs
    peer.step(0)
    peer.step(1)
    peer.step(2)
    st, tach = peer.sensors(3)
    truth = adcs.truth_t()
    truth.q_BN, truth.w_BN_B, truth.h_wheel_Nms = [0, 0, 0, 1], [0, 0, 0], [0] * 4
    truth.tau_ext_B, truth.H_N = [0, 0, 0], [0, 0, 0]
    peer.send("ADCS_STAR_TRACKER", truth.encode())          # wrong fingerprint
    peer.send("ADCS_STAR_TRACKER", st[:-5])                  # truncated
    peer.send("ADCS_STAR_TRACKER", st[:4])                   # shorter than a fingerprint
    bad = adcs.star_tracker_t.decode(st)
    bad.q_BN = [math.nan, 0.0, 0.0, 1.0]
    peer.send("ADCS_STAR_TRACKER", bad.encode())             # NaN field
    wide = adcs.wheel_tach_t.decode(tach)
    wide.n_wheels = 9
    peer.send("ADCS_WHEEL_TACH", wide.encode())              # array count out of range
    peer.send("ADCS_WHEEL_TACH", tach + b"\0\0")             # bytes past the struct
    old_st, old_tach = peer.sensors(1)
    peer.send("ADCS_STAR_TRACKER", old_st)                   # stale step (two messages)
    peer.send("ADCS_WHEEL_TACH", old_tach)
    peer.drain(200)
    tlm = peer.step(3)
    drops = list(tlm.link_drop_count)
    assert drops[adcs.fsw_telemetry_t.DROP_FINGERPRINT] == 1
    assert drops[adcs.fsw_telemetry_t.DROP_TRUNCATED] == 2
    assert drops[adcs.fsw_telemetry_t.DROP_NONFINITE] == 1
    assert drops[adcs.fsw_telemetry_t.DROP_SIZE] == 2
    assert drops[adcs.fsw_telemetry_t.DROP_STALE_STEP] == 2
    assert all(math.isfinite(x) for x in tlm.torque_wheel_Nm)
    # A repeated step is answered from the cache: same command, the core is not stepped again.
    again = peer.step(3)
    assert again.step == 3 and list(again.q_BN_est) == list(tlm.q_BN_est)


@pytest.mark.req("LINK-08", "LINK-04")
def test_one_message_per_step_each_way_and_malformed_bundles(build: Path, url: str, fsw_factory: list[Fsw]) -> None:
    """The FSW node takes a step's sensors as one ADCS_FSW_SENSORS message and answers with one ADCS_FSW_ANSWER
    (telemetry and command of that step, nothing on the per-channel answer channels); a malformed bundle is
    refused and counted per reason as a per-channel message is; a per-channel pair is still answered per channel."""
    fsw_factory.append(Fsw(build, "f64", url))
    peer = Peer(url)
    adcs = peer.adcs
    answers: list = []
    peer.lc.subscribe("ADCS_FSW_ANSWER", lambda ch, data: answers.append(adcs.fsw_answer_t.decode(data)))

    def step(k: int) -> object:
        data = peer.bundle(k).encode()
        for _ in range(20):
            peer.start()
            peer.send("ADCS_FSW_SENSORS", data)
            deadline = time.monotonic() + 0.2
            while time.monotonic() < deadline:
                peer.lc.handle_timeout(20)
                if answers and answers[-1].cmd.step == k:
                    return answers[-1]
        raise AssertionError(f"no answer for step {k}")

    step(0)
    a1 = step(1)
    assert a1.tlm.step == a1.cmd.step == 1 and a1.tlm.run_id == a1.cmd.run_id == RUN_ID
    assert a1.cmd.n_wheels == 3 and all(math.isfinite(x) for x in a1.cmd.torque_Nm)
    assert peer.tlm == []  # one message back per step: no ADCS_FSW_TLM beside it
    truth = adcs.truth_t()
    truth.q_BN, truth.w_BN_B, truth.h_wheel_Nms = [0, 0, 0, 1], [0, 0, 0], [0] * 4
    truth.tau_ext_B, truth.H_N = [0, 0, 0], [0, 0, 0]
    good = peer.bundle(2).encode()
    peer.send("ADCS_FSW_SENSORS", truth.encode())                # wrong fingerprint
    peer.send("ADCS_FSW_SENSORS", good[:-5])                     # truncated
    nan = peer.bundle(2)
    nan.st.q_BN = [math.nan, 0.0, 0.0, 1.0]
    peer.send("ADCS_FSW_SENSORS", nan.encode())                  # NaN in a part
    split = peer.bundle(2)
    split.tach.step = 3
    peer.send("ADCS_FSW_SENSORS", split.encode())                # parts of two steps
    flag = peer.bundle(2)
    flag.has_gyro = 2
    peer.send("ADCS_FSW_SENSORS", flag.encode())                 # has_gyro neither 0 nor 1
    peer.send("ADCS_FSW_SENSORS", peer.bundle(0).encode())       # stale step
    peer.send("ADCS_FSW_SENSORS", peer.bundle(2, run_id=RUN_ID + 1).encode())  # another run
    peer.send("ADCS_FSW_SENSORS", peer.bundle(7).encode())       # past the next step
    peer.drain(200)
    a2 = step(2)
    drops = list(a2.tlm.link_drop_count)
    d = adcs.fsw_telemetry_t
    assert drops[d.DROP_FINGERPRINT] == 1 and drops[d.DROP_TRUNCATED] == 1 and drops[d.DROP_NONFINITE] == 1
    assert drops[d.DROP_SIZE] == 2 and drops[d.DROP_STALE_STEP] == 1
    assert drops[d.DROP_RUN_ID] == 1 and drops[d.DROP_SEQUENCE] == 1 and drops[d.DROP_NO_RUN] == 0
    # a repeat is answered from the cache, in the bundle's form; a per-channel pair gets the per-channel answer
    n = len(answers)
    again = step(2)
    assert len(answers) > n and list(again.tlm.q_BN_est) == list(a2.tlm.q_BN_est)
    tlm = peer.step(3)
    assert tlm.step == 3 and list(tlm.link_drop_count) == drops


@pytest.mark.req("LINK-05")
def test_replay_is_bit_exact_for_same_build_and_reports_other_variant(build: Path, tmp_path: Path) -> None:
    """Replaying a log through the same core is bit-exact; another variant's first difference
    and magnitude are reported (f32 vs f64: float rounding, far below the 0.5 deg requirement)."""
    from adcs_harness import runner

    out = tmp_path / "run"
    runner.execute(DATA / "short_pd_ekf.toml", out, "f64", "inproc", build)
    same = runner.replay(out, "f64", build)
    assert same["identical"] and same["steps"] == 500 and same["first_diff_step"] is None
    other = runner.replay(out, "f32", build)
    assert not other["identical"] and other["first_diff_step"] == 0
    assert 0 < other["max_abs"]["q_BN_est"] < 1e-4
    assert other["max_abs"]["mode"] == 0


@pytest.mark.parametrize("variant", ["f64", "f32"])
@pytest.mark.req("HAR-01")
def test_cli_run_over_lcm_then_compare_passes(build: Path, tmp_path: Path, variant: str,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """`adcs run --link lcm` + `adcs compare` end to end: metrics, report, passing verdict."""
    from adcs_harness import cli

    monkeypatch.setenv("ADCS_BUILD_DIR", str(build))
    out = tmp_path / variant
    rc = cli.main(["run", str(DATA / "short_pd_ekf.toml"), "--variant", variant, "--link", "lcm",
                   "--out", str(out), "--no-progress"])
    m = json.loads((out / "metrics.json").read_text())
    # 5 s cannot settle a 180 deg error: the run completes and misses the requirement (exit 1, not 0)
    assert m["verdict"] == "requirement not met" and rc == errors.EXIT_CHECK_FAILED, (rc, m["verdict"])
    for key in ("scenario", "variant", "link", "steps", "wall_s", "steps_per_s", "settling_time_s",
                "steady_state_band_deg", "final_error_deg", "peak_wheel_momentum_Nms", "requirement_met"):
        assert key in m, key
    assert m["variant"] == variant and m["link"] == "lcm" and m["steps"] == 500
    assert cli.main(["compare", str(out)]) == 0
    c = json.loads((out / "compare.json").read_text())
    assert c["verdict"] == "pass"
    assert "Reference-model comparison: pass" in (out / "report.html").read_text()
    assert (out / "attitude_error.png").stat().st_size > 10_000
