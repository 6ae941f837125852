"""PIL over a serial transport (docs/pil.md, "Transport"): the bridge on a pty (--port PATH) with a
fault-injecting relay in front of the image, and the bridge driving QEMU's UART (--port qemu).

Injected at known STEP positions: a request dropped, a request corrupted, an answer dropped, an answer
corrupted, an answer duplicated, an answer delayed past its retransmission, an old answer replayed. The link
counters of pil_stats.json must equal what these faults cause, the target must have executed every step once
(its retransmitted requests answered from its cache), and telemetry and commands must be bit-identical to a
clean run. A link that dies must end the run loudly. Runs inside tools/netns-run (ctest pil_serial)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from adcs_harness import runner, telemetry
from adcs_harness.paths import build_dir

from pil_relay import Faults, Relay

DATA = Path(__file__).resolve().parents[1] / "integration" / "data"
SCENARIO = DATA / "short_pd_ekf.toml"  # 5 s, PD + EKF: 500 steps
STEPS = 500


def _relayed_run(tmp: Path, name: str, faults: Faults | None) -> tuple[Path, dict[str, Any], Relay, int]:
    out = tmp / name
    relay = Relay(os.environ["ADCS_QEMU"], os.environ["ADCS_PIL_IMAGE"], tmp / f"{name}_qemu.log", faults)
    try:
        runner.run_scenario(SCENARIO, out, "f32", "pil", pil_port=relay.path)
    finally:
        rc = relay.close()
    return out, json.loads((out / "pil_stats.json").read_text()), relay, rc


def _outputs(run: Path) -> dict[str, Any]:
    log = telemetry.read_log(run / "run.lcmlog")
    return {ch: log[ch].last_per_step() for ch in ("ADCS_FSW_TLM", "ADCS_WHEEL_CMD")}


def _assert_identical(a: dict[str, Any], b: dict[str, Any]) -> None:
    for ch in a:
        ta, tb = a[ch], b[ch]
        assert len(ta) == len(tb) == STEPS, ch
        for col in ta.columns:
            if col == "run_id":
                continue  # the nonce each run draws
            assert np.array_equal(ta[col], tb[col], equal_nan=True), f"{ch}.{col} differs"


@pytest.mark.req("PIL-04")
def test_injected_link_faults_are_counted_and_recovered(tmp_path: Path) -> None:
    clean_dir, clean, _, rc = _relayed_run(tmp_path, "clean", None)
    assert rc == 0 and clean["transport"] == "serial" and clean["steps_run"] == STEPS
    assert all(clean["link"][k] == 0 for k in ("retransmits", "timeouts", "bad_crc", "oversize", "peer_bad_crc",
                                                "duplicates", "stale"))

    faults = Faults(drop_up={20}, corrupt_up={60}, drop_down={40}, corrupt_down={80}, dup_down={100},
                    delay_down={120}, stale_down={140: 130})
    bad_dir, bad, relay, rc = _relayed_run(tmp_path, "faults", faults)
    assert rc == 0
    assert relay.injected == {"drop_up": 1, "corrupt_up": 1, "drop_down": 1, "corrupt_down": 1, "dup_down": 1,
                              "delay_down": 1, "stale_down": 1, "dead": 0}
    # What each fault costs the bridge: a lost request or answer (20, 40) and a delayed answer (120) a timeout
    # each; those three and the two damaged frames (60 reported by the target, 80 seen by the bridge) one
    # retransmission each; the copy (100) and the late original (120) one duplicate each; the old answer (140)
    # one stale frame.
    link = {k: bad["link"][k] for k in ("retransmits", "timeouts", "bad_crc", "oversize", "peer_bad_crc",
                                        "duplicates", "stale")}
    expected = {"retransmits": 5, "timeouts": 3, "bad_crc": 1, "oversize": 0, "peer_bad_crc": 1, "duplicates": 2,
                "stale": 1}
    assert link == expected
    assert bad["link"]["lost"] is False and bad["emulator_error"] is None and bad["error_frames"] == 0
    # The target executed each step once: the retransmitted requests whose answer was lost (40, 80, 120) were
    # answered from its cache; the dropped request (20) was new to it; the damaged one (60) failed its CRC there.
    tgt = bad["target"]
    assert (tgt["steps"], tgt["replays"], tgt["bad_crc"]) == (STEPS, 3, 1)
    assert bad["steps_run"] == STEPS and len(bad["per_step"]) == STEPS
    assert bad["per_step"] == clean["per_step"]  # same instructions in every step: the same state evolution
    _assert_identical(_outputs(bad_dir), _outputs(clean_dir))


@pytest.mark.req("PIL-04")
def test_dead_link_fails_loudly(tmp_path: Path) -> None:
    b = build_dir()
    relay = Relay(os.environ["ADCS_QEMU"], os.environ["ADCS_PIL_IMAGE"], tmp_path / "qemu.log", Faults(dead_from=50))
    url = f"udpm://239.255.76.67:{7750 + os.getpid() % 50}?ttl=0"
    stats = tmp_path / "pil_stats.json"
    br = subprocess.Popen([str(b / "fsw" / "target" / "adcs_pil_bridge"), "--url", url, "--image",
                           os.environ["ADCS_PIL_IMAGE"], "--port", relay.path, "--stats", str(stats),
                           "--link-timeout-ms", "200", "--link-retries", "3", "--idle-timeout-s", "5"],
                          stderr=subprocess.PIPE, text=True)
    try:
        s = subprocess.run([str(b / "sim" / "adcs_sim_node_f32"), str(SCENARIO), "--link", "lcm", "--url", url,
                            "--log", str(tmp_path / "r.lcmlog"), "--summary", str(tmp_path / "s.json"),
                            "--timeout-ms", "50", "--retries", "60", "--per-channel"],  # the bridge's form (docs/pil.md)
                           capture_output=True, text=True, timeout=90)
        _, err = br.communicate(timeout=30)
    finally:
        if br.poll() is None:
            br.kill()
        relay.close()
    assert s.returncode == 5, s.stderr  # the sim sees a dead peer
    assert br.returncode == 6, err      # the bridge: link lost
    lost = [ln for ln in err.splitlines() if ln.startswith("pil_bridge: ERROR:")]  # one line says what broke
    assert len(lost) == 1 and "link lost: no valid answer to STEP" in lost[0], err
    assert "after 3 retransmissions (timeouts 4" in lost[0] and "at step 49" in lost[0], err  # STEP 50: step 49
    st = json.loads(stats.read_text())
    assert st["link"]["lost"] is True and st["emulator_error"].startswith("link lost")
    # STEP 50 and its 3 retransmissions, each unanswered
    assert (st["link"]["timeouts"], st["link"]["retransmits"]) == (4, 3)
    assert st["steps_run"] == 49 and st["steps_unanswered"] >= 1


@pytest.mark.req("PIL-05")
def test_closed_loop_over_qemu_uart(tmp_path: Path) -> None:
    uart, semi = tmp_path / "uart", tmp_path / "semi"
    res = runner.run_scenario(SCENARIO, uart, "f32", "pil", pil_port="qemu")
    runner.run_scenario(SCENARIO, semi, "f32", "pil")
    su, ss = (json.loads((d / "pil_stats.json").read_text()) for d in (uart, semi))
    assert su["transport"] == "serial" and su["port"].startswith("/dev/pts/") and su["baud"] == 115200
    assert ss["transport"] == "semihosting"
    assert su["steps_run"] == ss["steps_run"] == STEPS and su["emulator_error"] is None
    assert res.metrics["pil_transport"] == "serial"
    # The channel is outside the SysTick window: every step costs the same instructions on both channels.
    assert su["per_step"] == ss["per_step"]
    assert su["target"]["steps"] == STEPS and su["target"]["rx_overruns"] == 0
    _assert_identical(_outputs(uart), _outputs(semi))
    rep = runner.replay(uart, "f32")
    assert rep["identical"] is True and rep["steps"] == STEPS, rep


@pytest.mark.req("PIL-05")
@pytest.mark.parametrize("option,value,why", [
    ("--idle-timeout-s", "5x", "a number in [0.001, 1e+09]"),
    ("--reply-timeout-s", "inf", "a number in [0.001, 3600]"),
    ("--link-retries", "1000", "a whole number in [0, 100]"),
    ("--baud", "9600.5", "a whole number in [1, 4000000]"),
])
def test_a_bad_option_value_is_a_usage_error_naming_it(option: str, value: str, why: str) -> None:
    bridge = build_dir() / "fsw" / "target" / "adcs_pil_bridge"
    p = subprocess.run([str(bridge), "--url", "udpm://239.255.76.67:7799?ttl=0", "--image",
                        os.environ["ADCS_PIL_IMAGE"], option, value], capture_output=True, text=True, timeout=30)
    assert p.returncode == 2
    assert p.stderr.splitlines()[0] == f"pil_bridge: {option} needs {why}, got '{value}'"


@pytest.mark.req("PIL-05")
def test_port_must_be_a_serial_device(tmp_path: Path) -> None:
    bridge = build_dir() / "fsw" / "target" / "adcs_pil_bridge"
    p = subprocess.run([str(bridge), "--url", "udpm://239.255.76.67:7799?ttl=0", "--image",
                        os.environ["ADCS_PIL_IMAGE"], "--port", "/dev/null", "--stats", str(tmp_path / "s.json")],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and "/dev/null is not a serial device" in p.stderr, p.stderr
    p = subprocess.run([str(bridge), "--url", "udpm://239.255.76.67:7799?ttl=0", "--image",
                        os.environ["ADCS_PIL_IMAGE"], "--port", "qemu", "--baud", "12345"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and "--baud 12345 is not a standard rate" in p.stderr, p.stderr


@pytest.mark.req("PIL-05")
def test_board_image_has_no_semihosting() -> None:
    """The board image takes its frames from the UART and never executes BKPT: there is none in its code.
    Control: the QEMU UART image keeps exactly one (the exit report), the semihosting image more."""
    img = Path(os.environ["ADCS_PIL_IMAGE"])
    objdump = os.environ.get("ADCS_ARM_OBJDUMP", "arm-none-eabi-objdump")

    def bkpts(elf: Path) -> int:
        d = subprocess.run([objdump, "-d", str(elf)], check=True, capture_output=True, text=True).stdout
        return sum(1 for ln in d.splitlines() if "\tbkpt" in ln)

    board, uart = img.with_name(img.stem + "_board.elf"), img.with_name(img.stem + "_uart.elf")
    assert board.is_file() and uart.is_file()
    assert bkpts(board) == 0
    assert bkpts(uart) == 1
    assert bkpts(img) > 1


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
