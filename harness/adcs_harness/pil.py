"""Processor-in-the-loop link (`adcs run --link pil`, docs/pil.md).

The PIL bridge (fsw/target/bridge) takes the FSW node's place on LCM and runs the flight core on a target image
under QEMU (--target cortex-m4f: f32 on the FPU, mps2-an386; cortex-m3: fix, or f32/f64 in soft-float,
mps2-an385); to the sim it looks exactly like the host FSW node. The bridge writes
``pil_stats.json`` (instructions per step, stack, target counters) into the run directory; this module
adds those figures to metrics.json and the report.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

from . import report
from .paths import BuildNotFoundError

DEFAULT_TARGET = "cortex-m4f"
TARGETS = ("cortex-m4f", "cortex-m3")
# The images fsw/target builds per target. The M4F's FPU runs f32 only (single precision); f64 would be soft-float
# beside an FPU and fix ignores the FPU: neither is the M4F's flight configuration, so neither is built for it.
# The M3 has no FPU: fix, and f32/f64 in soft-float (the honest competitors of fix on that processor).
PIL_VARIANTS: dict[str, tuple[str, ...]] = {"cortex-m4f": ("f32",), "cortex-m3": ("fix", "f32", "f64")}
# Display name and QEMU machine of each target (the bridge's --target chooses the machine and cpu).
TARGET_NAMES = {"cortex-m4f": ("Cortex-M4F", "mps2-an386"), "cortex-m3": ("Cortex-M3", "mps2-an385")}
STATS = "pil_stats.json"


class PilError(RuntimeError):
    """The PIL link cannot run (variant not built for the target, toolchain or emulator missing)."""


def check_pair(variant: str, target: str) -> None:
    """PilError with a one-line message unless an image of variant is built for target."""
    if target not in PIL_VARIANTS:
        raise PilError(f"unknown PIL target {target!r}: expected one of {', '.join(TARGETS)}")
    if variant not in PIL_VARIANTS[target]:
        ok = "; ".join(f"{t}: {', '.join(v)}" for t, v in PIL_VARIANTS.items())
        raise PilError(f"--link pil --target {target} runs the {', '.join(PIL_VARIANTS[target])} core only "
                       f"(got {variant}; images: {ok})")


def image(build: Path, variant: str = "f32", target: str = DEFAULT_TARGET, channel: str = "") -> Path:
    """The PIL image of variant for target: semihosting channel (channel ""), or "uart" (QEMU's UART on -serial)
    or "board" (UART, no semihosting)."""
    name = f"{variant}_{target}"
    return build / "fsw" / "target" / "image" / name / f"adcs_pil_{name}{'_' + channel if channel else ''}.elf"


def bridge_command(variant: str, build: Path, out_dir: Path, target: str = DEFAULT_TARGET,
                   port: str | None = None, baud: int | None = None) -> tuple[Path, list[str]]:
    """(bridge executable, its extra arguments) for a run in out_dir; removes a stale pil_stats.json.
    port: None (QEMU, frames on semihosting), "qemu" (QEMU, frames on its UART over a pty) or the path of a
    serial device with a board (or a pty) on it; baud: its rate (bridge default 115200)."""
    check_pair(variant, target)
    bridge = build / "fsw" / "target" / "adcs_pil_bridge"
    img = image(build, variant, target, "uart" if port == "qemu" else "")
    if not os.access(bridge, os.X_OK):
        raise BuildNotFoundError(f"{bridge} missing: build it with 'cmake --build {build} --target adcs_pil_bridge'")
    if not img.is_file():
        raise BuildNotFoundError(f"{img} missing: install the toolchain (tools/bootstrap --pil), re-run cmake and "
                                 f"build target adcs_pil_image_{variant}_{target}")
    qemu = shutil.which("qemu-system-arm")
    if qemu is None and (port is None or port == "qemu"):
        raise PilError("qemu-system-arm not found: tools/bootstrap --pil")
    (out_dir / STATS).unlink(missing_ok=True)
    args = ["--image", str(img), "--qemu", qemu or "qemu-system-arm", "--stats", str(out_dir / STATS),
            "--emulator-log", str(out_dir / "emulator.log"), "--target", target]
    if port is not None:
        args += ["--port", port]
    if baud is not None:
        args += ["--baud", str(baud)]
    return bridge, args


def bridge_error(out_dir: Path) -> str | None:
    """The bridge's one-line account of what broke the run (emulator exit, link lost), from fsw_node.log."""
    log = out_dir / "fsw_node.log"
    if not log.is_file():
        return None
    for line in log.read_text(errors="replace").splitlines():
        if line.startswith("pil_bridge: ERROR:"):
            return line
    return None


def size(build: Path, variant: str = "f32", target: str = DEFAULT_TARGET) -> dict[str, int] | None:
    """text/data/bss of the image (arm-none-eabi-size output written by the image build)."""
    p = image(build, variant, target).with_suffix(".size")
    if not p.is_file():
        return None
    lines = p.read_text().split("\n")
    text, data, bss = (int(x) for x in lines[1].split()[:3])
    return {"text": text, "data": data, "bss": bss, "flash": text + data, "static_ram": data + bss}


def metrics(out_dir: Path) -> dict[str, Any]:
    """Keys added to metrics.json for a PIL run (empty for other links)."""
    p = out_dir / STATS
    if not p.is_file():
        return {}
    s = json.loads(p.read_text())
    return {"link": "pil", "pil_target": s.get("processor", DEFAULT_TARGET),
            "pil_instructions_per_step": s["instructions_per_step"],
            "pil_stack_worst_bytes": s["stack_worst_bytes"], "pil_steps_run": s["steps_run"],
            "pil_round_trips_per_s": s["round_trips_per_s"], "pil_emulator_error": s["emulator_error"],
            "pil_transport": s.get("transport"), "pil_link": s.get("link")}


def report_sections(out_dir: Path) -> list[report.Section]:
    p = out_dir / STATS
    if not p.is_file():
        return []
    s = json.loads(p.read_text())
    ins = s["instructions_per_step"]
    target = s.get("processor", DEFAULT_TARGET)
    cpu, machine = TARGET_NAMES.get(target, (target, s.get("machine", "?")))
    rows: list[tuple[str, Any]] = [
        ("instructions per step min / median / max", f"{ins['min']} / {ins['median']} / {ins['max']}"),
        ("instructions per step mean", ins["mean"]),
        ("target, QEMU machine", f"{cpu}, {s.get('machine', machine)}"),
        ("budget (EKF + PD f32 on the Cortex-M4F, 10 ms step)", "3000 instructions"),
        ("worst stack of one adcs_fsw_step [bytes] (budget 1024)", s["stack_worst_bytes"]),
        ("worst stack of the whole image [bytes]", s.get("target", {}).get("stack_used_bytes", "n/a")),
        ("steps run on the target", s["steps_run"]),
        ("round trips per second", s["round_trips_per_s"]),
        ("QEMU -icount shift", s["icount_shift"]),
        ("emulator error", s["emulator_error"] or "none"),
        ("transport", f"{s.get('transport')}" + (f" {s['port']} at {s['baud']} bit/s" if s.get("port") else "")),
    ]
    if s.get("link"):
        rows.append(("link: retransmits / timeouts / bad CRC / damaged requests / duplicates / stale",
                     " / ".join(str(s["link"][k]) for k in ("retransmits", "timeouts", "bad_crc", "peer_bad_crc",
                                                             "duplicates", "stale"))))
    if s.get("size"):
        rows += [(f"image {k} [bytes]", v) for k, v in s["size"].items()]
    return [report.Section(f"Processor in the loop ({cpu}, QEMU {s.get('machine', machine)})",
                           text="Instruction counts of adcs_fsw_step from SysTick under deterministic -icount "
                                "(docs/pil.md); the per-step list is in pil_stats.json.", rows=rows)]


def state_bytes(elf: Path) -> int | None:
    """sizeof(adcs_fsw_state_t) of the image's build: the size of its state object (arm-none-eabi-nm -S)."""
    nm = shutil.which("arm-none-eabi-nm")
    if nm is None or not elf.is_file():
        return None
    r = subprocess.run([nm, "-S", str(elf)], capture_output=True, text=True, check=False)
    for line in r.stdout.splitlines():
        f = line.split()
        if len(f) == 4 and f[3] == "adcs_fsw_state":
            return int(f[1], 16)
    return None


def add_size(out_dir: Path, build: Path, variant: str = "f32", target: str = DEFAULT_TARGET) -> None:
    """Record the image's code size, static RAM and state size in pil_stats.json (after the run)."""
    p = out_dir / STATS
    sz = size(build, variant, target)
    if sz is not None:
        st = state_bytes(image(build, variant, target))
        if st is not None:
            sz["state"] = st
    if p.is_file() and sz is not None:
        s = json.loads(p.read_text())
        s["size"] = sz
        p.write_text(json.dumps(s, indent=2) + "\n")
