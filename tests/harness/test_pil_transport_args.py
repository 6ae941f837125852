"""`adcs run --link pil --port PATH|qemu [--baud N]`: the harness hands the serial transport to the PIL bridge
(docs/pil.md, "Transport") and refuses it for the other links."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from adcs_harness import cli, pil, runner

pytestmark = pytest.mark.req("PIL-05")


def _build(tmp: Path) -> Path:
    """A build tree with the bridge and the three images (empty files: only their presence is checked)."""
    b = tmp / "build"
    img = b / "fsw" / "target" / "image" / "f32_cortex-m4f"
    img.mkdir(parents=True)
    bridge = b / "fsw" / "target" / "adcs_pil_bridge"
    bridge.write_text("#!/bin/sh\n")
    bridge.chmod(0o755)
    for name in ("adcs_pil_f32_cortex-m4f.elf", "adcs_pil_f32_cortex-m4f_uart.elf", "adcs_pil_f32_cortex-m4f_board.elf"):
        (img / name).write_bytes(b"")
    return b


def _opt(args: list[str], key: str) -> str | None:
    return args[args.index(key) + 1] if key in args else None


def test_port_and_baud_reach_the_bridge(tmp_path: Path) -> None:
    b, out = _build(tmp_path), tmp_path / "out"
    out.mkdir()
    device = "/dev/ttyUSB0"
    _, args = pil.bridge_command("f32", b, out, port=device, baud=921600)
    assert (_opt(args, "--port"), _opt(args, "--baud")) == (device, "921600")
    assert _opt(args, "--image") == str(b / "fsw" / "target" / "image" / "f32_cortex-m4f" / "adcs_pil_f32_cortex-m4f.elf")
    if shutil.which("qemu-system-arm") is None:
        pytest.skip("qemu-system-arm absent: --port qemu needs it")  # the device case above ran without it
    _, args = pil.bridge_command("f32", b, out, port="qemu")
    assert _opt(args, "--port") == "qemu" and _opt(args, "--baud") is None
    assert _opt(args, "--image") == str(b / "fsw" / "target" / "image" / "f32_cortex-m4f" / "adcs_pil_f32_cortex-m4f_uart.elf")
    _, args = pil.bridge_command("f32", b, out)
    assert "--port" not in args and "--baud" not in args
    assert _opt(args, "--image") == str(b / "fsw" / "target" / "image" / "f32_cortex-m4f" / "adcs_pil_f32_cortex-m4f.elf")


def test_port_refused_without_the_pil_link(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ValueError, match="pil link only"):
        runner.execute(tmp_path / "none.toml", tmp_path, "f32", "lcm", pil_port="qemu")
    rc = cli.main(["run", str(tmp_path / "none.toml"), "--variant", "f32", "--port", "/dev/ttyUSB0",
                   "--out", str(tmp_path / "o")])
    assert rc == 2 and "pil link only" in capsys.readouterr().err


@pytest.mark.req("PIL-04")
def test_the_bridge_error_line_is_reported(tmp_path: Path) -> None:
    line = ("pil_bridge: ERROR: link lost: no valid answer to STEP seq 54 after 5 retransmissions (timeouts 6, "
            "bad CRC 0, damaged requests 0) at step 49; no further steps will be answered")
    assert pil.bridge_error(tmp_path) is None  # no log: nothing to report
    (tmp_path / "fsw_node.log").write_text("pil_bridge: target on serial port /dev/pts/3 at 115200 bit/s\n"
                                           f"{line}\npil_bridge: 49 steps run on the target; ERROR: link lost\n")
    assert pil.bridge_error(tmp_path) == line
    (tmp_path / "fsw_node.log").write_text("pil_bridge: 500 steps run on the target\n")
    assert pil.bridge_error(tmp_path) is None
