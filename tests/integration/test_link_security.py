"""Forged traffic on a run's own LCM group (docs/security.md): every message carries the run nonce and its step;
the FSW node and the sim refuse, count and never act on another run's messages or a step out of sequence; a run
that saw any is not a pass (verdict "foreign traffic", `adcs run` exit 4) and its genuine numbers are the clean
run's. Runs inside tools/netns-run (ctest integration_lockstep): the injector shares the run's namespace."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from adcs_harness import cli, errors, runner, telemetry

from conftest import DATA, Fsw
from test_lockstep import Peer, control_msg

INJECTOR = Path(__file__).parent / "link_injector.py"
# Keys of metrics.json that differ between two runs of one scenario whatever the link saw: timing, the output
# folder, the nonce drawn per run, and the link counters and verdict this test compares on their own.
PER_RUN = {"wall_s", "steps_per_s", "harness_wall_s", "scenario_file", "run_id", "link_drops", "fsw_link_drops",
           "link_anomalies", "link_foreign_messages", "link_clean", "verdict"}


def _run(out: Path, build: Path) -> int:
    # --realtime 2: 5 s of sim time in about 2.5 s, so the injector lands mid-run (pacing never changes a number)
    return cli.main(["run", str(DATA / "short_pd_ekf.toml"), "--variant", "f64", "--link", "lcm", "--out", str(out),
                     "--no-progress", "--realtime", "2", "--build", str(build)])


@pytest.mark.req("LINK-SEC-01", "LINK-SEC-02", "LINK-SEC-03")
def test_forged_traffic_is_refused_counted_and_fails_the_run(build: Path, tmp_path: Path) -> None:
    clean, attacked = tmp_path / "clean", tmp_path / "attacked"
    rc_clean = _run(clean, build)
    mc = json.loads((clean / "metrics.json").read_text())
    # a clean 5 s run completes and misses the pointing requirement: exit 1 (foreign traffic would be 4)
    assert mc["verdict"] == "requirement not met" and rc_clean == errors.EXIT_CHECK_FAILED, (rc_clean, mc["verdict"])
    assert mc["link_clean"] is True and mc["link_foreign_messages"] == 0 and mc["verdict"] != "foreign traffic"

    url, reply = runner.lcm_urls()  # the URLs the next run of this process gets
    sent_path = tmp_path / "sent.json"
    inj = subprocess.Popen([sys.executable, str(INJECTOR), "--url", url, "--reply-url", reply, "--after-step", "100",
                            "--out", str(sent_path)], stdout=subprocess.PIPE, text=True)
    try:
        assert inj.stdout is not None and inj.stdout.readline().strip() == "ready"
        rc = _run(attacked, build)
        assert inj.wait(timeout=60) == 0
    finally:
        if inj.poll() is None:
            inj.kill()
    sent: dict[str, Any] = json.loads(sent_path.read_text())
    ma = json.loads((attacked / "metrics.json").read_text())

    # the verdict: foreign traffic, exit 4, distinct from a requirement miss (that one is the clean run's)
    assert rc == errors.EXIT_FOREIGN_TRAFFIC == 4
    assert ma["verdict"] == "foreign traffic" and ma["link_clean"] is False
    assert ma["requirement_met"] == mc["requirement_met"]
    assert "Verdict: foreign traffic" in (attacked / "report.html").read_text()

    # the counters equal what was forged, on each side, per reason and per channel
    a = ma["link_anomalies"]
    assert a["fsw_source"] == "fsw_summary.json"
    for side in ("fsw", "sim"):
        for reason in ("run_id", "sequence"):
            assert a[side][reason] == sent[side][reason], (side, reason, a[side], sent[side])
        assert a[side]["no_run"] == a[side]["stale_step"] == a[side]["fingerprint"] == 0
    forged = sum(sent[s][r] for s in ("fsw", "sim") for r in ("run_id", "sequence"))
    assert ma["link_foreign_messages"] == forged == 18
    fsw_summary = json.loads((attacked / "fsw_summary.json").read_text())
    assert fsw_summary["foreign_by_channel"] == sent["fsw_by_channel"]
    assert fsw_summary["runs_started"] == 1 and fsw_summary["steps_run"] == 500
    assert fsw_summary["run_id"] == ma["run_id"] == sent["nonce_read"]
    # ... and reached the FSW's telemetry while the run went on (the last step's counters hold them all)
    tlm = telemetry.read_log(attacked / "run.lcmlog")["ADCS_FSW_TLM"].last_per_step()
    last = tlm["link_drop_count"][-1]
    assert (last[5], last[6]) == (sent["fsw"]["run_id"], sent["fsw"]["sequence"])
    assert np.all(tlm["link_drop_count"][: sent["at_step"]] == 0)  # nothing before the injection

    # never acted on: the forged CMD_STOP did not end the FSW, the 7 CMD_START did not re-initialise it, the
    # future-step pairs did not blind the star tracker: the genuine numbers are the clean run's, bit for bit
    assert ma["steps"] == mc["steps"] == 500
    assert ma["run_id"] != mc["run_id"]
    for k in sorted(set(mc) - PER_RUN):
        assert ma[k] == mc[k], k
    ec = telemetry.log_events(clean / "run.lcmlog", mask=("run_id", "link_drop_count"))
    ea = telemetry.log_events(attacked / "run.lcmlog", mask=("run_id", "link_drop_count"))
    assert len(ec) > 1000 and ea == ec
    for ch, t in telemetry.read_log(attacked / "run.lcmlog").items():
        assert np.all(t["run_id"] == ma["run_id"]), ch  # the log holds the genuine channels only

    # the new log still replays bit for bit and compares with the reference model
    rep = runner.replay(attacked, "f64", build)
    assert rep["identical"] is True and rep["steps"] == 500
    assert cli.main(["compare", str(attacked)]) == 0


@pytest.mark.req("LINK-SEC-01", "LINK-SEC-02")
def test_fsw_node_acts_only_on_its_run(build: Path, url: str, fsw_factory: list[Fsw]) -> None:
    port = int(url.rsplit(":", 1)[1].split("?")[0])
    url_ref = f"udpm://239.255.76.67:{port + 10000}?ttl=0"  # a second, undisturbed node: the reference
    node = Fsw(build, "f64", url)
    fsw_factory.extend([node, Fsw(build, "f64", url_ref)])
    peer, ref = Peer(url), Peer(url_ref)
    adcs = peer.adcs
    drop = adcs.fsw_telemetry_t
    # before any CMD_START the node has no run: sensors are dropped (not foreign: nothing to belong to yet)
    st, tach = peer.sensors(0)
    peer.send("ADCS_STAR_TRACKER", st)
    peer.send("ADCS_WHEEL_TACH", tach)
    peer.drain(200)
    assert peer.tlm == []
    for k in range(3):
        a, b = peer.step(k), ref.step(k)
    assert (a.run_id, a.step) == (peer.run_id, 2)
    expect = {"run_id": 0, "sequence": 0}

    def forge(channel: str, data: bytes, reason: str) -> None:
        peer.send(channel, data)
        expect[reason] += 1

    start, stop = adcs.run_control_t.CMD_START, adcs.run_control_t.CMD_STOP
    for i in range(7):
        forge("ADCS_RUN_CONTROL", control_msg(adcs, start, 1000 + i), "run_id")
    forge("ADCS_RUN_CONTROL", control_msg(adcs, stop, 999, 3), "run_id")
    st, tach = peer.sensors(50, run_id=77)  # another run's sensors for a step ahead
    forge("ADCS_STAR_TRACKER", st, "run_id")
    forge("ADCS_WHEEL_TACH", tach, "run_id")
    table = adcs.fsw_table_t()
    table.run_id = 77
    forge("ADCS_FSW_TABLE", table.encode(), "run_id")
    st, tach = peer.sensors(60)  # the run's nonce, a step past the next one
    forge("ADCS_STAR_TRACKER", st, "sequence")
    forge("ADCS_WHEEL_TACH", tach, "sequence")
    peer.drain(300)
    assert node.proc.poll() is None  # the forged CMD_STOP did not stop it
    a, b = peer.step(3), ref.step(3)
    drops = list(a.link_drop_count)
    assert drops[drop.DROP_RUN_ID] == expect["run_id"] == 11
    assert drops[drop.DROP_SEQUENCE] == expect["sequence"] == 2
    assert drops[drop.DROP_NO_RUN] == 2
    assert list(b.link_drop_count) == [0] * 8
    # the core never saw the forged messages: its outputs are the undisturbed node's
    for f in ("q_BN_est", "w_BN_B_est", "P_diag", "torque_wheel_Nm", "err_angle_deg", "fault_flags",
              "input_reject_count", "mode", "table_load_count", "mode_transition_count"):
        assert np.array_equal(np.asarray(getattr(a, f)), np.asarray(getattr(b, f))), f
    # the run's own CMD_STOP ends it
    peer.send("ADCS_RUN_CONTROL", control_msg(adcs, stop, peer.run_id, 4))
    deadline = time.monotonic() + 5
    while node.proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert node.proc.returncode == 0


@pytest.mark.req("LINK-SEC-02", "LINK-SEC-03")
def test_link_metrics_and_verdict_from_the_summaries() -> None:
    from adcs_harness import analysis

    # a clean run: nothing foreign, the verdict is the pointing result's
    sim = {"run_id": 5, "link_drops": [0, 0, 0, 2, 0, 0, 0, 0], "fsw_link_drops": [0] * 8}
    m = analysis.link_metrics(sim, {"link_drops": [0, 0, 0, 0, 0, 0, 0, 1]})
    assert m["link_clean"] is True and m["link_foreign_messages"] == 0
    assert m["link_anomalies"]["sim"]["stale_step"] == 2 and m["link_anomalies"]["fsw"]["no_run"] == 1
    assert analysis.verdict({**m, "requirement_met": True}) == "pass"
    assert analysis.verdict({**m, "requirement_met": False}) == "requirement not met"
    # foreign on either side: 3 + 4 of the sim's, 5 + 6 of the FSW's summary (not its last telemetry's 1 + 1)
    sim = {"run_id": 5, "link_drops": [0, 0, 0, 0, 0, 3, 4, 0], "fsw_link_drops": [0, 0, 0, 0, 0, 1, 1, 0]}
    m = analysis.link_metrics(sim, {"link_drops": [0, 0, 0, 0, 0, 5, 6, 9]})
    assert m["link_foreign_messages"] == 3 + 4 + 5 + 6 and m["link_clean"] is False
    assert m["link_anomalies"]["fsw_source"] == "fsw_summary.json" and m["fsw_link_drops"][7] == 9
    assert analysis.verdict({**m, "requirement_met": True}) == "foreign traffic"
    # no FSW summary (in process, or a node that did not write one): its last telemetry counts
    m = analysis.link_metrics(sim, None)
    assert m["link_foreign_messages"] == 3 + 4 + 1 + 1 and m["link_anomalies"]["fsw_source"] == "telemetry"
    # a summary of a run from before the nonce: no counters, clean
    m = analysis.link_metrics({"link_drops": [0, 0, 0, 0, 0]}, None)
    assert m["link_clean"] is True and m["run_id"] is None and len(m["fsw_link_drops"]) == 8
