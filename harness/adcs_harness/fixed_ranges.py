"""Measured signal ranges of the flight core and the 32-bit Q formats they call for (docs/fixed-point.md).

Each nominal scenario runs in-process (f64) for a number of seeds (the sensor-noise seed `simulation.seed`,
the scenario's own value plus 0, 1, ...); the range probe (fsw/app/adcs_range_probe.c) replays every run's log
through the f64 core and records, per signal, the largest magnitude, the smallest non-zero one and a histogram
of floor(log2 |x|). The runs are merged; per signal the table states today's format (Q23.40 and its scaled
classes), its headroom above the largest magnitude and its resolution bits below the smallest, and the 32-bit
format the signal would need in the q31 convention of CMSIS-DSP (value = int32 * 2^-n, Qm.n with m + n = 31):

- m from the measured maximum with at least HEADROOM_BITS bits of headroom, except for the quaternion
  elements, bounded by 1 by construction (normalised), which take Q1.30;
- the signal needs NEED_BITS significant bits at its QUANTILE magnitude (the smallest non-zero magnitude of a
  signed signal is a zero crossing, not a need); a signal whose dynamic range, max / that magnitude, leaves
  fewer bits in 31 does not fit one 32-bit format.

Writes build/evidence/fixed_ranges.json ({"signals": {name: {"class", "format", "min_nonzero", "max_abs",
"headroom_bits", "resolution", "proposed_q31", ...}}, "runs", "scenarios"}) and fixed_ranges.md; with
update_doc the table between the markers of docs/fixed-point.md is replaced.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import tempfile
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Callable, Iterable

from . import runner
from .paths import BuildNotFoundError, build_dir, repo_root

# The nominal scenarios: each estimator form (tangent EKF at 100 Hz and 2 Hz, MEKF model and gyro form) and each
# full-actuation law (PD, robust PD, robust PID); no fault, no outage.
SCENARIOS = ("uys1_pd_ekf", "uys1_pd_ekf_2hz", "uys1_pd_mekf_2hz", "uys1_pd_mekf_gyro_2hz", "uys1_robust_pd",
             "uys1_robust_pid")
SEEDS = 20
HEADROOM_BITS = 2
NEED_BITS = 8
QUANTILE = 1e-2
Q31_BITS = 31
BEGIN_MARKER = "<!-- fixed-ranges -->"
END_MARKER = "<!-- /fixed-ranges -->"
EVIDENCE_NAME = "fixed_ranges.json"
RAW_NAME = "fixed_ranges_raw.json"

# Today's format per signal class: (integer bits m, fraction bits n) of the value (m + n = 63 magnitude bits of
# the int64 container, after the class scale), and its name.
FORMATS: dict[str, tuple[int, int, str]] = {
    "unit": (23, 40, "Q23.40"),
    "rate": (23, 40, "Q23.40"),
    "torque": (23, 40, "Q23.40"),
    "angle": (23, 40, "Q23.40"),
    "integrator": (23, 40, "Q23.40"),
    "nis": (23, 16, "Q23.40 (multiples of 2^-16)"),
    "cov": (-1, 64, "Q(-1).64 (x2^24)"),
    "cov_sqrt": (11, 52, "Q11.52 (x2^12)"),
    "icov_sqrt": (35, 28, "Q35.28 (x2^-12)"),
    "icov": (47, 16, "Q47.16 (x2^-24)"),
    "hgain": (33, 30, "Q33.30 (x2^-10)"),
}
UNIT_BOUND = {"ekf.q_BN", "mekf.q_BN", "q_BN_est", "q_err"}  # |x| <= 1: normalised quaternions


class ProbeError(RuntimeError):
    """A run or its probe failed; the message says which and why."""


def probe_exe(build: Path | None = None) -> Path:
    exe = (build or build_dir()) / "fsw" / "app" / "adcs_range_probe"
    if not os.access(exe, os.X_OK):
        raise BuildNotFoundError(f"{exe} missing: build it with 'cmake --build {build or build_dir()} "
                                 "--target adcs_range_probe'")
    return exe


def probe_log(log: Path, build: Path | None = None) -> dict[str, Any]:
    """The probe's JSON for one recorded run; ProbeError when the replay was not identical or the covariance
    read from the state differs from the recorded telemetry."""
    p = subprocess.run([str(probe_exe(build)), str(log)], capture_output=True, text=True)
    if p.returncode == 2 or not p.stdout.strip():
        raise ProbeError(f"adcs_range_probe {log}: {p.stderr.strip() or 'no output'}")
    res: dict[str, Any] = json.loads(p.stdout)
    if p.returncode != 0:
        raise ProbeError(f"adcs_range_probe {log}: identical {res['identical']}, first_diff_step "
                         f"{res['first_diff_step']}, P_diag vs telemetry {res['p_diag_tlm_max_abs_diff']}, "
                         f"signals dropped {res['signals_dropped']}")
    return res


def base_seed(scenario: str) -> int:
    doc = tomllib.loads((repo_root() / "scenarios" / f"{scenario}.toml").read_text())
    return int(doc["simulation"]["seed"])


def run_and_probe(scenario: str, seed: int, work: Path, build: Path | None = None,
                  overrides: tuple[str, ...] = ()) -> dict[str, Any]:
    """One in-process f64 run of the scenario with this sensor-noise seed, probed; the log is removed after."""
    out = work / f"{scenario}_{seed}"
    log = runner.execute(repo_root() / "scenarios" / f"{scenario}.toml", out, "f64", "inproc", build,
                         overrides=(f"simulation.seed={seed}", *overrides))
    try:
        res = probe_log(log, build)
    finally:
        log.unlink(missing_ok=True)
    res["scenario"] = scenario
    res["seed"] = seed
    return res


def merge(probes: Iterable[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per signal over all probes: largest magnitude, smallest non-zero one, summed counts and histogram."""
    out: dict[str, dict[str, Any]] = {}
    for pr in probes:
        for name, s in pr["signals"].items():
            m = out.setdefault(name, {"class": s["class"], "samples": 0, "zeros": 0, "nonfinite": 0,
                                      "max_abs": 0.0, "min_nonzero": None, "log2_hist": {}})
            if m["class"] != s["class"]:
                raise ProbeError(f"signal {name}: class {s['class']} and {m['class']} in different runs")
            for k in ("samples", "zeros", "nonfinite"):
                m[k] += s[k]
            if s["max_abs"] is not None:
                m["max_abs"] = max(m["max_abs"], s["max_abs"])
            if s["min_nonzero"] is not None:
                m["min_nonzero"] = (s["min_nonzero"] if m["min_nonzero"] is None
                                    else min(m["min_nonzero"], s["min_nonzero"]))
            for b, c in s["log2_hist"].items():
                m["log2_hist"][b] = m["log2_hist"].get(b, 0) + c
    return out


def quantile_magnitude(hist: dict[str, int], q: float = QUANTILE) -> float | None:
    """Lower edge 2^b of the histogram bin holding the q-quantile of the non-zero magnitudes."""
    total = sum(hist.values())
    if total == 0:
        return None
    acc = 0
    for b in sorted(hist, key=int):
        acc += hist[b]
        if acc >= q * total:
            return 2.0 ** int(b)
    return None


def proposed_q31(name: str, max_abs: float) -> tuple[int, int]:
    """(m, n) of the 32-bit format, m + n = 31: Q1.30 for the normalised quaternions, else the smallest m
    with 2^m >= 2^HEADROOM_BITS max_abs."""
    if name in UNIT_BOUND:
        return 1, Q31_BITS - 1
    m = math.ceil(math.log2(max_abs)) + HEADROOM_BITS
    return m, Q31_BITS - m


def qname(m: int, n: int) -> str:
    return f"Q{m}.{n}" if m >= 0 else f"Q({m}).{n}"


def describe(name: str, s: dict[str, Any]) -> dict[str, Any]:
    """The evidence row of one merged signal."""
    if s["class"] not in FORMATS:
        raise ProbeError(f"signal {name}: class {s['class']!r} has no format (fixed_ranges.FORMATS)")
    m_now, n_now, fmt = FORMATS[s["class"]]
    mx, mn = s["max_abs"], s["min_nonzero"]
    row: dict[str, Any] = {"class": s["class"], "format": fmt, "range": 2.0 ** m_now, "resolution": 2.0 ** -n_now,
                           "min_nonzero": mn, "max_abs": mx, "samples": s["samples"], "zeros": s["zeros"],
                           "nonfinite": s["nonfinite"]}
    if mn is None or mx <= 0.0:
        row.update({"headroom_bits": None, "resolution_bits": None, "quantile_magnitude": None,
                    "proposed_q31": None, "proposed_resolution": None, "proposed_bits_at_quantile": None,
                    "proposed_bits_at_min": None, "dynamic_range_bits": None, "fits_q31": None})
        return row
    qm = quantile_magnitude(s["log2_hist"]) or mn
    m, n = proposed_q31(name, mx)
    res = 2.0 ** -n
    row.update({
        "headroom_bits": m_now - math.log2(mx),
        "resolution_bits": math.log2(mn) + n_now,
        "quantile_magnitude": qm,
        "proposed_q31": qname(m, n),
        "proposed_headroom_bits": m - math.log2(mx),
        "proposed_resolution": res,
        "proposed_bits_at_quantile": math.log2(qm / res),
        "proposed_bits_at_min": math.log2(mn / res),
        "dynamic_range_bits": math.log2(mx / qm),
        "fits_q31": math.log2(qm / res) >= NEED_BITS,
    })
    if s["class"] == "cov" and name.endswith("_diag") and not name.endswith("offdiag"):
        # a square-root (Cholesky / UD) form stores sqrt(x) of a variance: half the dynamic range, the same rules
        # (its off-diagonal entries are measured as such: mekf.L_offdiag)
        row["sqrt_dynamic_range_bits"] = row["dynamic_range_bits"] / 2
        row["sqrt_fits_q31"] = row["sqrt_dynamic_range_bits"] <= Q31_BITS - HEADROOM_BITS - NEED_BITS
    return row


def raw(probes: list[dict[str, Any]]) -> dict[str, Any]:
    """The merged measurements (with histograms) and what they were measured on: the input of evidence()."""
    return {"signals": merge(probes), "runs": len(probes), "scenarios": sorted({p["scenario"] for p in probes}),
            "seeds": sorted({p["seed"] for p in probes}), "steps": sum(p["steps"] for p in probes)}


def evidence(measured: dict[str, Any]) -> dict[str, Any]:
    """The evidence document from raw(): one described row per signal, and the criteria used."""
    sig = measured["signals"]
    return {"signals": {k: describe(k, sig[k]) for k in sorted(sig)}, "runs": measured["runs"],
            "scenarios": measured["scenarios"], "seeds": measured["seeds"], "steps": measured["steps"],
            "criteria": {"headroom_bits": HEADROOM_BITS, "need_bits": NEED_BITS, "quantile": QUANTILE,
                         "q31_magnitude_bits": Q31_BITS}}


def _g(x: float | None, fmt: str = ".3g") -> str:
    return "—" if x is None else format(x, fmt)


def markdown(ev: dict[str, Any]) -> str:
    """The table of docs/fixed-point.md (generated; between the markers)."""
    lines = [f"Measured over {ev['runs']} runs ({ev['steps']} steps, f64): "
             f"{', '.join('`' + s + '`' for s in ev['scenarios'])}, {len(ev['seeds'])} sensor-noise seeds each. "
             f"Generated by `tools/fixed_ranges --update-doc`. Headroom: bits between the largest magnitude and "
             f"the format's range; res. bits: bits of resolution below the smallest non-zero magnitude; "
             f"q{QUANTILE:g}: the {QUANTILE:g}-quantile of the non-zero magnitudes (power of two below); "
             f"proposed: q31 convention, >= {HEADROOM_BITS} bits headroom (normalised quaternions Q1.30); "
             f"fits: >= {NEED_BITS} significant bits at q{QUANTILE:g}; (√: ...) for a variance: whether its square root (half "
             f"the dynamic range, as a square-root filter stores it) would fit.",
             "",
             "| signal | class | format | min \\|x\\| ≠ 0 | max \\|x\\| | headroom bits | res. bits | "
             f"q{QUANTILE:g} | dyn. range bits | proposed q31 | resolution | bits at q{QUANTILE:g} | bits at min | fits |",
             "|" + "---|" * 14]
    for name, r in ev["signals"].items():
        fits = "—" if r["fits_q31"] is None else ("yes" if r["fits_q31"] else "**no**")
        if r.get("sqrt_fits_q31") is not None and not r["fits_q31"]:
            fits += " (√: yes)" if r["sqrt_fits_q31"] else " (√: no)"
        lines.append(
            f"| `{name}` | {r['class']} | {r['format']} | {_g(r['min_nonzero'])} | {_g(r['max_abs'])} | "
            f"{_g(r['headroom_bits'], '.1f')} | {_g(r['resolution_bits'], '.1f')} | {_g(r['quantile_magnitude'])} | "
            f"{_g(r['dynamic_range_bits'], '.1f')} | {r['proposed_q31'] or '—'} | {_g(r['proposed_resolution'])} | "
            f"{_g(r['proposed_bits_at_quantile'], '.1f')} | {_g(r['proposed_bits_at_min'], '.1f')} | {fits} |")
    return "\n".join(lines) + "\n"


def update_doc(path: Path, table: str) -> None:
    """Replace the text between BEGIN_MARKER and END_MARKER of the document by the table."""
    text = path.read_text(encoding="utf-8")
    a, b = text.find(BEGIN_MARKER), text.find(END_MARKER)
    if a < 0 or b < a:
        raise ProbeError(f"{path}: markers {BEGIN_MARKER} ... {END_MARKER} not found")
    path.write_text(text[:a + len(BEGIN_MARKER)] + "\n" + table + text[b:], encoding="utf-8")


def sweep(scenarios: Iterable[str] = SCENARIOS, seeds: int = SEEDS, jobs: int = 1, build: Path | None = None,
          work: Path | None = None, on_done: Callable[[dict[str, Any]], None] | None = None) -> list[dict[str, Any]]:
    """Run and probe every (scenario, seed); jobs runs at a time."""
    tasks = [(sc, base_seed(sc) + k) for sc in scenarios for k in range(seeds)]
    with tempfile.TemporaryDirectory() as tmp:
        w = work or Path(tmp)

        def one(t: tuple[str, int]) -> dict[str, Any]:
            r = run_and_probe(t[0], t[1], w, build)
            if on_done is not None:
                on_done(r)
            return r

        with ThreadPoolExecutor(max_workers=max(1, jobs)) as ex:
            return list(ex.map(one, tasks))


def write(ev: dict[str, Any], out: Path, measured: dict[str, Any] | None = None) -> tuple[Path, Path]:
    """fixed_ranges.json and .md into out (and, given, the measurements as fixed_ranges_raw.json)."""
    out.mkdir(parents=True, exist_ok=True)
    j, m = out / EVIDENCE_NAME, out / "fixed_ranges.md"
    if measured is not None:
        (out / RAW_NAME).write_text(json.dumps(measured) + "\n", encoding="utf-8")
    j.write_text(json.dumps(ev, indent=1) + "\n", encoding="utf-8")
    m.write_text(markdown(ev), encoding="utf-8")
    return j, m


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(
        prog="tools/fixed_ranges",
        description="Measured signal ranges of the f64 core over seeds of the nominal scenarios, today's fixed-point "
                    "formats and the 32-bit Q formats they call for; writes fixed_ranges.json and .md.")
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), help="scenario names (default: the nominal set)")
    ap.add_argument("--seeds", type=int, default=SEEDS, help=f"seeds per scenario (default {SEEDS})")
    ap.add_argument("--jobs", type=int, default=1, help="runs at a time (default 1)")
    ap.add_argument("--build", type=Path, default=None, help="build tree (default: as adcs run)")
    ap.add_argument("--out", type=Path, default=repo_root() / "build" / "evidence", help="default build/evidence")
    ap.add_argument("--update-doc", action="store_true", help="replace the table in docs/fixed-point.md")
    ap.add_argument("--from-raw", type=Path, default=None,
                    help=f"describe the measurements of an earlier sweep ({RAW_NAME}) instead of running one")
    args = ap.parse_args(argv)
    if args.seeds < 1:
        ap.error("--seeds must be >= 1")
    n = len(args.scenarios) * args.seeds
    done = [0]

    def progress(r: dict[str, Any]) -> None:
        done[0] += 1
        print(f"fixed_ranges: {done[0]}/{n} {r['scenario']} seed {r['seed']}: {r['steps']} steps", flush=True)

    try:
        if args.from_raw is not None:
            measured = json.loads(args.from_raw.read_text(encoding="utf-8"))
        else:
            measured = raw(sweep(args.scenarios, args.seeds, args.jobs, args.build, on_done=progress))
        ev = evidence(measured)
    except (ProbeError, runner.RunError, BuildNotFoundError, OSError) as exc:
        print(f"fixed_ranges: error: {exc}")
        return 2
    j, m = write(ev, args.out, measured)
    print(f"fixed_ranges: {len(ev['signals'])} signals over {ev['runs']} runs -> {j}, {m}")
    if args.update_doc:
        update_doc(repo_root() / "docs" / "fixed-point.md", markdown(ev))
        print("fixed_ranges: docs/fixed-point.md table rewritten")
    bad = [k for k, r in ev["signals"].items() if r["fits_q31"] is False]
    print(f"fixed_ranges: {len(ev['signals']) - len(bad)} signals fit a 32-bit format; not: {', '.join(bad) or 'none'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
