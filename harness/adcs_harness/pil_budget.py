"""Per-target budgets benchmark (`tools/pil_budget`, docs/pil.md): every PIL image closed loop on the same scenarios.

For each (variant, target) image of fsw/target it runs the short EKF + PD scenario and a MEKF scenario cut to a few
seconds through the PIL link, and measures the instructions of adcs_fsw_step per step (all steps, and split into
steps whose star-tracker sample was fused by the estimator and the others), the worst stack of one step, the
image's static RAM (.data + .bss) and flash (.text + .data), the size of the core's state, and whether the outputs
are bit-identical to the host core of the same variant (replay). Then the ratios between the fixed-point core on
the Cortex-M3 and its competitors, and each goal met or not.
"""

from __future__ import annotations

import json
import shutil
import statistics
from pathlib import Path
from typing import Any, Callable

from . import pil, runner, telemetry
from .paths import build_dir, repo_root

# (variant, target) of every image, in table order.
IMAGES: tuple[tuple[str, str], ...] = tuple((v, t) for t in pil.TARGETS for v in pil.PIL_VARIANTS[t])
EKF_SCENARIO = Path("tests/integration/data/short_pd_ekf.toml")  # 5 s, PD + EKF, star tracker at 100 Hz
MEKF_SCENARIO = Path("scenarios/uys1_pd_mekf_2hz.toml")  # PD + MEKF, star tracker at 2 Hz
MEKF_DURATION_S = 5.0  # 500 steps, 10 star-tracker samples

# Goals (docs/pil.md, docs/requirements.md): the instruction ratios of the fix core on the M3, the M4F step,
# the stack of one step, the state.
GOAL_FIX_VS_F32SOFT = 0.5  # fix_cortex-m3 / f32_cortex-m3 median instructions <= 0.5
GOAL_FIX_VS_F32_M4F = 1.5  # fix_cortex-m3 / f32_cortex-m4f median instructions <= 1.5
GOAL_M4F_MEDIAN = 2000  # f32_cortex-m4f median instructions per step <= 2000
GOAL_STACK_B = 1024  # worst stack of one adcs_fsw_step <= 1024 B, every image
GOAL_STATE_B = 4096  # sizeof(adcs_fsw_state_t) <= 4096 B, every image


def key(variant: str, target: str) -> str:
    return f"{variant}_{target}"


def _stats(xs: list[int]) -> dict[str, Any]:
    if not xs:
        return {"steps": 0, "min": None, "median": None, "max": None, "mean": None}
    return {"steps": len(xs), "min": min(xs), "median": statistics.median(xs), "max": max(xs),
            "mean": round(statistics.fmean(xs), 1)}


def split_steps(out_dir: Path) -> dict[str, Any]:
    """Instructions per step of a PIL run, all and split by whether the estimator fused that step's star-tracker
    sample (telemetry nis_dof > 0 and nis_rejected == 0: the sample passed the innovation gate) or not."""
    stats = json.loads((out_dir / pil.STATS).read_text())
    per = [int(x) for x in stats["per_step"]]
    tlm = telemetry.read_log(out_dir / "run.lcmlog")["ADCS_FSW_TLM"].last_per_step()
    steps, dof, rej = tlm["step"], tlm["nis_dof"], tlm["nis_rejected"]
    if len(steps) != len(per) or any(int(s) != i for i, s in enumerate(steps)):
        raise runner.RunError(f"{out_dir}: {len(per)} target steps but {len(steps)} telemetry steps (not 0..n-1): "
                              "the per-step instructions cannot be matched with the telemetry")
    fused = [int(d) > 0 and int(r) == 0 for d, r in zip(dof, rej)]
    return {"instructions_per_step": _stats(per),
            "update_steps": _stats([n for n, f in zip(per, fused) if f]),
            "propagation_steps": _stats([n for n, f in zip(per, fused) if not f]),
            "stack_worst_bytes": stats["stack_worst_bytes"], "steps_run": stats["steps_run"],
            "emulator_error": stats["emulator_error"], "icount_shift": stats["icount_shift"],
            "size": stats.get("size")}


def measure_image(variant: str, target: str, work: Path, build: Path | None = None,
                  log: Callable[[str], None] = lambda s: None) -> dict[str, Any]:
    """Both scenarios through the PIL on one image, with the replay of the EKF run through the host core."""
    root = repo_root()
    out: dict[str, Any] = {"variant": variant, "target": target, "machine": pil.TARGET_NAMES[target][1]}
    for name, scen, overrides in (("ekf", root / EKF_SCENARIO, ()),
                                  ("mekf", root / MEKF_SCENARIO, (f"simulation.duration_s={MEKF_DURATION_S}",))):
        d = work / key(variant, target) / name
        if d.exists():
            shutil.rmtree(d)
        log(f"[pil_budget] {key(variant, target)} {name}: {scen.name}")
        runner.run_scenario(scen, d, variant, "pil", build, overrides=overrides, target=target)
        out[name] = split_steps(d)
        if name == "ekf":
            rep = runner.replay(d, variant, build)
            out["identical_to_host"] = bool(rep.get("identical"))
            out["replay_max_abs"] = {k: v for k, v in rep.get("max_abs", {}).items() if v}
    ekf = out["ekf"]
    size = ekf.get("size") or {}
    out.update({"instructions_per_step": ekf["instructions_per_step"],
                "stack_worst_bytes": max(out["ekf"]["stack_worst_bytes"], out["mekf"]["stack_worst_bytes"]),
                "static_ram_bytes": size.get("static_ram"), "flash_bytes": size.get("flash"),
                "state_bytes": size.get("state"), "size": size})
    return out


def _ratio(a: dict[str, Any] | None, b: dict[str, Any] | None) -> float | None:
    if not a or not b:
        return None
    return round(a["instructions_per_step"]["median"] / b["instructions_per_step"]["median"], 3)


def goals(targets: dict[str, dict[str, Any]]) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The ratios (EKF scenario, median instructions) and every goal: name, value, threshold, met."""
    fix, soft, m4f = (targets.get(k) for k in ("fix_cortex-m3", "f32_cortex-m3", "f32_cortex-m4f"))
    ratios = {"fix_cortex-m3/f32_cortex-m3": _ratio(fix, soft), "fix_cortex-m3/f32_cortex-m4f": _ratio(fix, m4f)}
    rows: list[dict[str, Any]] = []

    def goal(name: str, value: Any, threshold: Any) -> None:
        rows.append({"name": name, "value": value, "threshold": threshold, "op": "<=",
                     "met": value is not None and value <= threshold})

    goal("median instructions fix_cortex-m3 / f32_cortex-m3 (soft-float)", ratios["fix_cortex-m3/f32_cortex-m3"],
         GOAL_FIX_VS_F32SOFT)
    goal("median instructions fix_cortex-m3 / f32_cortex-m4f", ratios["fix_cortex-m3/f32_cortex-m4f"],
         GOAL_FIX_VS_F32_M4F)
    goal("median instructions per step f32_cortex-m4f", m4f["instructions_per_step"]["median"] if m4f else None,
         GOAL_M4F_MEDIAN)
    for k, t in targets.items():
        goal(f"worst stack of one step {k} [B]", t["stack_worst_bytes"], GOAL_STACK_B)
        goal(f"state sizeof(adcs_fsw_state_t) {k} [B]", t["state_bytes"], GOAL_STATE_B)
    return ratios, rows


def _fmt(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.0f}" if x == int(x) else (f"{x:.1f}" if abs(x) >= 100 else f"{x:.3g}")
    return str(x)


def table(doc: dict[str, Any]) -> str:
    """The figures and goals as a text table (what tools/pil_budget prints)."""
    head = ("image", "scenario", "all min/median/max", "update steps (n: median)", "other steps (n: median)",
            "stack B", "static RAM B", "flash B", "state B", "= host")
    rows = []
    for k, t in doc["targets"].items():
        for scen in ("ekf", "mekf"):
            s = t[scen]
            a, u, p = s["instructions_per_step"], s["update_steps"], s["propagation_steps"]
            rows.append((k, scen.upper(), f"{a['min']} / {_fmt(a['median'])} / {a['max']}",
                         f"{u['steps']}: {_fmt(u['median'])}", f"{p['steps']}: {_fmt(p['median'])}",
                         str(s["stack_worst_bytes"]), _fmt(t["static_ram_bytes"]), _fmt(t["flash_bytes"]),
                         _fmt(t["state_bytes"]), ("yes" if t["identical_to_host"] else "no") if scen == "ekf" else ""))
    w = [max(len(r[i]) for r in (head, *rows)) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w[i]) for i, c in enumerate(r)).rstrip() for r in (head, *rows)]
    lines.insert(1, "  ".join("-" * n for n in w))
    lines.append("")
    for r in doc["goals"]:
        lines.append(f"{r['name']}: {_fmt(r['value'])} (goal <= {_fmt(r['threshold'])}): "
                     f"{'met' if r['met'] else 'NOT met'}")
    return "\n".join(lines)


def run(work: Path, build: Path | None = None, images: tuple[tuple[str, str], ...] = IMAGES,
        log: Callable[[str], None] = lambda s: None) -> dict[str, Any]:
    """Measure every image; the pil.json document: the f32 Cortex-M4F figures under the keys of a single PIL run
    (instructions_per_step, identical_to_host, ...), "targets" per image, "ratios" and "goals"."""
    b = build or build_dir()
    work.mkdir(parents=True, exist_ok=True)
    targets = {key(v, t): measure_image(v, t, work, b, log) for v, t in images}
    ratios, rows = goals(targets)
    doc: dict[str, Any] = {"scenario": str(EKF_SCENARIO), "mekf_scenario": str(MEKF_SCENARIO),
                           "mekf_duration_s": MEKF_DURATION_S}
    m4f = targets.get("f32_cortex-m4f")
    if m4f is not None:  # the keys of the single f32 M4F run, as before
        e = m4f["ekf"]
        doc.update({"instructions_per_step": e["instructions_per_step"], "stack_worst_bytes": e["stack_worst_bytes"],
                    "steps_run": e["steps_run"], "icount_shift": e["icount_shift"], "size": e["size"],
                    "emulator_error": e["emulator_error"], "identical_to_host": m4f["identical_to_host"]})
    doc.update({"targets": targets, "ratios": ratios, "goals": rows})
    return doc


def write(doc: dict[str, Any], path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2) + "\n")
    return path


def main(argv: list[str] | None = None) -> int:
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="tools/pil_budget", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", type=Path, help="build tree (default: $ADCS_BUILD_DIR, build/release, build/dev)")
    ap.add_argument("--out", type=Path, help="evidence file (default build/evidence/pil.json)")
    ap.add_argument("--work", type=Path, help="run folders (default build/pil_budget)")
    ap.add_argument("--images", help="comma-separated subset, e.g. fix_cortex-m3,f32_cortex-m4f (default: all)")
    ap.add_argument("--strict", action="store_true", help="exit 1 when a goal is not met")
    args = ap.parse_args(argv)
    root = repo_root()
    images = IMAGES
    if args.images:
        by_key = {key(v, t): (v, t) for v, t in IMAGES}
        bad = [k for k in args.images.split(",") if k not in by_key]
        if bad:
            ap.error(f"unknown image(s) {', '.join(bad)}: expected {', '.join(by_key)}")
        images = tuple(by_key[k] for k in args.images.split(","))
    try:
        doc = run(args.work or root / "build" / "pil_budget", args.build, images,
                  log=lambda s: print(s, file=sys.stderr))
    except (RuntimeError, ValueError, OSError) as exc:
        print(f"pil_budget: error: {exc}", file=sys.stderr)
        return 2
    path = write(doc, args.out or root / "build" / "evidence" / "pil.json")
    print(table(doc))
    print(f"evidence: {path}")
    return 1 if args.strict and not all(r["met"] for r in doc["goals"]) else 0


if __name__ == "__main__":
    raise SystemExit(main())
