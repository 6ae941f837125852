"""`adcs regress`: closed-loop regression of the numeric variants (f64, f32, fix) of the same flight code.

Each scenario of the set is run in-process (sim + FSW core linked together, no LCM) for every variant;
the table holds, per scenario and variant, the closed-loop metrics and their differences from f64. The
golden file (tests/golden/regress.json) holds the committed table; `check` fails when a metric moved
beyond its stated tolerance, `--update` rewrites the golden on purpose (change indication, as PX4 does).

Tolerances (absolute, per metric, against the golden value of the same scenario and variant). A run is
bit-reproducible on one machine, so any change is a change of the code or the compiler; the tolerances
allow libm / compiler differences between machines (f64 ~1e-12 relative; f32 ~1e-6; fix is integer
and reproduces exactly except through the double conversions at init) while catching real changes:
  settling time 0.05 s (5 FSW periods), band / final error 1e-4 deg (1/1000 of the 0.16 deg band),
  peak momentum 1e-6 N m s (3e-5 of the 30 mN m s limit), saturation counts: exact +-2% (+1).
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import runner, telemetry
from .paths import repo_root

SCENARIOS = ("uys1_pd_ekf", "uys1_perturbed", "uys1_robust_pd", "uys1_robust_pid", "uys1_ua_hybrid",
             "uys1_wheel_fail_fdir", "uys1_pd_mekf_2hz")
METRICS = ("settling_time_s", "steady_state_angle_deg", "final_error_deg", "peak_wheel_momentum_Nms",
           "torque_clip_count", "momentum_limit_count", "ctrl_sat_count", "num_sat_count")
TOL_ABS = {"settling_time_s": 0.05, "steady_state_angle_deg": 1e-4, "final_error_deg": 1e-4,
           "peak_wheel_momentum_Nms": 1e-6}
COUNTS = ("torque_clip_count", "momentum_limit_count", "ctrl_sat_count", "num_sat_count")


def golden_path() -> Path:
    return repo_root() / "tests" / "golden" / "regress.json"


def _counts(out_dir: Path) -> dict[str, int]:
    tables = telemetry.read_log(out_dir / "run.lcmlog")
    tlm = tables["ADCS_FSW_TLM"].last_per_step()
    out = {}
    for k in COUNTS:
        if k in tlm.columns:
            out[k] = int(np.asarray(tlm[k])[-1])
    # the arithmetic saturation count is not telemetry: the in-process sim writes the core's final count
    n_sat = json.loads((out_dir / "sim_summary.json").read_text()).get("fsw_num_sat_count")
    if n_sat is not None:
        out["num_sat_count"] = int(n_sat)
    return out


def run_one(scenario: str, variant: str, work: Path, build: Path | None = None) -> dict[str, Any]:
    """Metrics of one in-process run."""
    res = runner.run_scenario(repo_root() / "scenarios" / f"{scenario}.toml", work / scenario / variant, variant,
                              "inproc", build)
    m = res.metrics
    row: dict[str, Any] = {k: m[k] for k in METRICS if k in m}
    row["steady_state_band_deg"] = m["steady_state_band_deg"]
    row["requirement_met"] = m["requirement_met"]
    row.update(_counts(res.out_dir))
    return row


def _num(x: Any) -> float:
    return float(x) if x is not None else math.nan


def table(scenarios: tuple[str, ...] = SCENARIOS, variants: tuple[str, ...] = runner.VARIANTS,
          build: Path | None = None, work: Path | None = None,
          on_run: Callable[[str, str], None] | None = None) -> dict[str, Any]:
    """Run everything; {scenario: {variant: metrics + 'diff_f64'}}. on_run(scenario, variant) after each run."""
    with tempfile.TemporaryDirectory() as tmp:
        w = work or Path(tmp)
        out: dict[str, Any] = {}
        for sc in scenarios:
            rows = {}
            for v in variants:
                rows[v] = run_one(sc, v, w, build)
                if on_run is not None:
                    on_run(sc, v)
            base = rows.get("f64")
            for v, r in rows.items():
                if base is not None:
                    r["diff_f64"] = {k: _num(r.get(k)) - _num(base.get(k)) for k in METRICS if k in r and k in base}
                    bb = base["steady_state_angle_deg"]
                    r["band_ratio_f64"] = r["steady_state_angle_deg"] / bb if bb > 0 else math.nan
            out[sc] = rows
    return {"scenarios": out, "tolerances_abs": TOL_ABS,
            "count_tolerance": "max(1, 2 % of the golden count)"}


def check(new: dict[str, Any], golden: dict[str, Any]) -> list[str]:
    """Every metric that moved beyond its tolerance (empty: pass)."""
    bad = []
    for sc, rows in golden["scenarios"].items():
        for v, g in rows.items():
            n = new["scenarios"].get(sc, {}).get(v)
            if n is None:
                bad.append(f"{sc}/{v}: missing")
                continue
            for k in METRICS:
                if k not in g:
                    continue
                a, b = _num(n.get(k)), _num(g[k])
                if math.isinf(a) or math.isinf(b):
                    ok = a == b
                elif k in COUNTS:
                    ok = abs(a - b) <= max(1.0, 0.02 * abs(b))
                else:
                    ok = abs(a - b) <= TOL_ABS[k]
                if not ok:
                    bad.append(f"{sc}/{v}: {k} {a:.9g} vs golden {b:.9g}")
    return bad


BAND_RATIO_LIMIT = 1.5  # a variant's steady-state band against f64's on the same scenario


def accuracy(t: dict[str, Any], reference: str = "f64") -> list[str]:
    """Where a variant falls short of the reference on a scenario the reference meets: the pointing
    requirement missed, or a steady-state band above BAND_RATIO_LIMIT times the reference's (empty: pass)."""
    bad = []
    for sc, rows in t["scenarios"].items():
        ref = rows.get(reference)
        if ref is None or not ref.get("requirement_met"):
            continue
        for v, r in rows.items():
            if v == reference:
                continue
            if not r.get("requirement_met"):
                bad.append(f"{sc}/{v}: requirement missed ({reference} meets it)")
            ratio = _num(r.get("band_ratio_f64"))
            if not ratio <= BAND_RATIO_LIMIT:  # NaN fails too
                bad.append(f"{sc}/{v}: steady-state band {ratio:.4g} x {reference}'s (limit {BAND_RATIO_LIMIT})")
    return bad


def format_table(t: dict[str, Any]) -> str:
    """Markdown table of the regress results."""
    hdr = ("| scenario | variant | settling s | band deg | band/f64 | final deg | peak h Nms | clip | mom | "
           "ctrl sat | num sat | d settling | d band | d final |")
    lines = [hdr, "|" + "---|" * 14]
    for sc, rows in t["scenarios"].items():
        for v, r in rows.items():
            d = r.get("diff_f64", {})
            lines.append(
                f"| {sc} | {v} | {r['settling_time_s']:.2f} | {r['steady_state_angle_deg']:.6f} | "
                f"{r.get('band_ratio_f64', math.nan):.6f} | {r['final_error_deg']:.6f} | "
                f"{r['peak_wheel_momentum_Nms']:.6f} | {r.get('torque_clip_count', '-')} | "
                f"{r.get('momentum_limit_count', '-')} | {r.get('ctrl_sat_count', '-')} | "
                f"{r.get('num_sat_count', '-')} | {d.get('settling_time_s', 0.0):+.3g} | "
                f"{d.get('steady_state_angle_deg', 0.0):+.3g} | {d.get('final_error_deg', 0.0):+.3g} |")
    return "\n".join(lines) + "\n"


def main(out: Path | None, update: bool, build: Path | None = None, quiet: bool = False,
         on_run: Callable[[str, str], None] | None = None) -> int:
    """Run the set, print the table (not when quiet) and the verdict lines; 0 pass, 1 a metric moved."""
    t = table(build=build, on_run=on_run)
    text = format_table(t)
    if not quiet:
        print(text, end="")
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "regress.json").write_text(json.dumps(t, indent=2) + "\n")
        (out / "regress.md").write_text(text)
    g = golden_path()
    if update:
        g.write_text(json.dumps(t, indent=2) + "\n")
        print(f"golden rewritten: {g}")
        return 0
    if not g.is_file():
        print(f"no golden {g}: run 'adcs regress --update'")
        return 1
    bad = check(t, json.loads(g.read_text()))
    for b in bad:
        print("REGRESSION", b)
    short = accuracy(t)
    for b in short:
        print("ACCURACY", b)
    print("regress:", "pass" if not bad else f"fail ({len(bad)} metrics moved)")
    print("accuracy against f64:", "pass" if not short else f"fail ({len(short)})")
    return 0 if not (bad or short) else 1
