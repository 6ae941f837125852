"""Monte Carlo report (adcs_harness.mc.report): a self-contained page with embedded PNGs, the numbers of
the summary and data shown as text, on a synthetic campaign with the columns of a real one."""

from __future__ import annotations

import base64
import io
import json
import math
import re

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from adcs_harness.mc import report, stats

pytestmark = pytest.mark.req("MC-14")

EVIL = '<script>alert("x")</script><img src=http://evil.example/x.png>'

METRICS = [
    "settling_time_s", "final_error_deg", "steady_state_angle_deg", "steady_state_band_deg[0]",
    "steady_state_band_deg[1]", "steady_state_band_deg[2]", "estimate_error_rms_deg", "estimate_error_max_deg",
    "peak_torque_Nm", "torque_saturation_fraction", "peak_wheel_momentum_Nms", "wheel_power_mean_W",
    "nees_mean", "nees_in_bounds_fraction", "nis_mean", "nis_in_bounds_fraction", "mode_transitions",
    "fault_steps", "final_mode",
]


def synthetic_campaign(n: int = 60, seed: int = 1, evil: str | None = EVIL):
    """A campaign of n cases x (f64, f32, fix): the final error grows with the initial rate and the inertia,
    a few cases never settle, two runs failed, 'fix' a little worse than 'f64'. Returns df, dispersed, traces."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w = rng.normal(0.0, 0.5, size=(n, 3))
    inertia = rng.uniform(0.8, 1.2, size=n)
    tmax = rng.uniform(0.004, 0.006, size=n)
    st_rate = rng.choice([2.0, 4.0, 8.0], size=n)
    fault_wheel = np.where(rng.random(n) < 0.2, rng.integers(0, 4, size=n), -1)
    fault_time = np.where(fault_wheel >= 0, rng.uniform(100, 400, size=n), np.nan)
    model = np.array(["clean", "noisy"], dtype=object)[rng.integers(0, 2, size=n)]
    if evil is not None:
        model[0] = evil
    dispersed_values = {f"initial.q_BN[{i}]": q[:, i] for i in range(4)}
    dispersed_values |= {f"initial.w_BN_B_deg_s[{i}]": w[:, i] for i in range(3)}
    for i in range(3):
        for j in range(3):
            dispersed_values[f"spacecraft.inertia_kg_m2[{i}][{j}]"] = inertia if i == j == 0 else (
                np.full(n, 1.0) if i == j else np.zeros(n))
    dispersed_values |= {
        "actuators.wheel[1].torque_max_Nm": tmax, "sensors.star_tracker.rate_hz": st_rate,
        "faults.wheel.wheel": fault_wheel, "faults.wheel.time_s": fault_time, "sensors.gyro.model": model,
    }
    dispersed = list(dispersed_values)
    base_err = 0.05 * np.exp(2.0 * np.abs(w[:, 0]) + 3.0 * (inertia - 1.0)) * rng.lognormal(0, 0.3, size=n)
    base_err[fault_wheel >= 0] *= 4
    rows, traces = [], []
    t = np.linspace(0.0, 600.0, 300)
    for vi, variant in enumerate(("f64", "f32", "fix")):
        scale = (1.0, 1.0 + 1e-6, 1.08)[vi]
        for i in range(n):
            case = i
            failed = (variant, case) in {("fix", 5), ("f32", 17)}
            err = base_err[i] * scale
            settle = math.inf if err > 0.5 else 40.0 + 200 * err
            m = {
                "settling_time_s": settle, "final_error_deg": err, "steady_state_angle_deg": 0.8 * err,
                "steady_state_band_deg[0]": 0.5 * err, "steady_state_band_deg[1]": 0.4 * err,
                "steady_state_band_deg[2]": 0.3 * err, "estimate_error_rms_deg": 0.01 * scale,
                "estimate_error_max_deg": 0.03 * scale, "peak_torque_Nm": tmax[i], "torque_saturation_fraction":
                    min(1.0, 0.1 * abs(w[i, 0])), "peak_wheel_momentum_Nms": 0.02 * abs(w[i]).sum(),
                "wheel_power_mean_W": 0.1 + 0.01 * i / n, "nees_mean": 3.0, "nees_in_bounds_fraction": 0.95,
                "nis_mean": 2.9, "nis_in_bounds_fraction": 0.96, "mode_transitions": 2,
                "fault_steps": int(fault_wheel[i] >= 0) * 100, "final_mode": 3,
            }
            if failed:
                m = {k: math.nan for k in m}
            met = (not failed) and err <= 0.5
            rows.append({
                "case": case, "variant": variant, "seed": 1000 + case, "status": "failed" if failed else "ok",
                "attempts": 2 if failed else 1, "error": "node timeout <after 2 tries>" if failed else "",
                "wall_s": 3.2, **{c: v[i] for c, v in dispersed_values.items()}, **m,
                "requirement_met": met, "passed": met,
            })
            if not failed:
                traces.append(pd.DataFrame({"case": case, "variant": variant, "t_s": t,
                                            "err_deg": 30 * np.exp(-t / 60) + err}))
    df = pd.DataFrame(rows)
    df["faults.wheel.wheel"] = df["faults.wheel.wheel"].astype(int)
    return df, dispersed, pd.concat(traces, ignore_index=True)


PROVENANCE = {"revision": "3f2c1a9d (clean)", "date": "2026-03-14T09:26:53Z", "build": "build/dev (Debug)",
              "scenario": "scenarios/mc_slew.toml", "campaign": {"cases": 60, "seed": 1}}


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    df, dispersed, traces = synthetic_campaign()
    s = stats.summarize(df, dispersed, METRICS)
    cmp = stats.compare_variants(df, METRICS)
    out = tmp_path_factory.mktemp("mc")
    path = report.write_report(out, s, cmp, df, traces, campaign_name="slew <dispersed> & faults",
                               provenance=PROVENANCE)
    return path, path.read_text(encoding="utf-8"), s


def test_writes_report_and_summary_json(written):
    path, html, s = written
    assert path.name == "report.html" and path.is_file()
    assert json.loads((path.parent / "summary.json").read_text()) == json.loads(json.dumps(s))
    assert (path.parent / "summary.json").read_text() == json.dumps(s, indent=2) + "\n"


def test_self_contained(written):
    _, html, _ = written
    assert not re.search(r"https?:", html, re.IGNORECASE)
    assert "<script" not in html.lower() and "<link" not in html.lower() and "href" not in html.lower()
    assert "@import" not in html and "url(" not in html
    srcs = re.findall(r"""\ssrc\s*=\s*["']?([^"'\s>]*)""", html, re.IGNORECASE)
    assert len(srcs) >= 5  # 3 distributions, scatter, traces
    assert all(s.startswith("data:image/png;base64,") for s in srcs), [s[:40] for s in srcs]


def test_every_image_is_a_png(written):
    _, html, _ = written
    imgs = re.findall(r"<img\b[^>]*>", html)
    assert len(imgs) == 5
    for tag in imgs:
        m = re.search(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', tag)
        assert m, tag[:80]
        raw = base64.b64decode(m.group(1), validate=True)
        assert raw[:8] == b"\x89PNG\r\n\x1a\n"
        with Image.open(io.BytesIO(raw)) as im:
            im.verify()
        with Image.open(io.BytesIO(raw)) as im:
            assert im.format == "PNG" and im.size[0] > 300 and im.size[1] > 200
        assert re.search(r'alt="[^"]+"', tag)


def test_provenance_and_headline(written):
    _, html, s = written
    for key, value in PROVENANCE.items():
        assert f">{key}<" in html
    for value in ("3f2c1a9d (clean)", "2026-03-14T09:26:53Z", "build/dev (Debug)", "scenarios/mc_slew.toml"):
        assert value in html
    assert "{&#34;cases&#34;: 60, &#34;seed&#34;: 1}" in html  # a nested value as (escaped) JSON
    ov = s["overall"]
    assert (ov["cases"], ov["failed_runs"]) == (60, 2)
    head = re.search(r'<p class="headline">(.*?)</p>', html, re.S).group(1)
    assert f"{ov['cases']} cases, {ov['completed']} completed" in head
    assert f"{ov['failed_runs']} failed runs" in head and f"{ov['passed']} passed" in head
    assert report.fmt_pct(ov["pass_rate"]) in head
    lo, hi = ov["pass_rate_ci95"]
    assert f"95 % CI {report.fmt_pct(lo)} to {report.fmt_pct(hi)}" in head
    req = ov["requirement"]
    assert not req["demonstrated"] and "not demonstrated" in head
    assert f"It takes {req['cases_needed']} cases without a failure" in head and "299" in head
    assert f"{req['cases_needed_for_observed_failures']} cases" in head


def test_tables_show_percentiles_worst_correlation_and_comparison(written):
    _, html, s = written
    ov = s["overall"]
    worst = ov["worst"][0]
    assert not worst["passed"]
    assert f"<th>{worst['case']}</th>" in html  # a case id of the worst table
    assert report.fmt_num(worst["dispersed"]["initial.w_BN_B_deg_s[0]"], 6) in html
    p95 = s["variants"]["fix"]["metrics"]["final_error_deg"]["p95"]
    assert f"<td>{report.fmt_num(p95)}</td>" in html
    assert "<h3>fix &minus; f64</h3>" in html and "KS p-value" in html
    assert "spacecraft.inertia_kg_m2[0][1] (constant)" in html
    assert "&lt;dispersed&gt; &amp; faults" in html  # the campaign name, escaped
    assert "node timeout &lt;after 2 tries&gt;" in html


def test_autoescape_of_a_dispersed_string(tmp_path):
    df, dispersed, traces = synthetic_campaign(30, seed=4)
    # make the case with the evil string the worst one, so it reaches the worst table
    df.loc[df["case"] == 0, ["final_error_deg", "passed"]] = [50.0, False]
    s = stats.summarize(df, dispersed, METRICS)
    assert s["overall"]["worst"][0]["dispersed"]["sensors.gyro.model"] == EVIL
    html = report.write_report(tmp_path, s, None, df, traces, campaign_name=EVIL,
                               provenance={"revision": EVIL}).read_text()
    assert "<script" not in html and "alert(" in html
    assert "&lt;script&gt;alert(&#34;x&#34;)&lt;/script&gt;" in html
    assert "evil.example" in html and "<img src=http" not in html
    assert "No other variant to compare." in html


def test_units_from_names():
    assert report.unit_of("initial.w_BN_B_deg_s[0]") == "deg/s"
    assert report.unit_of("spacecraft.inertia_kg_m2[2][2]") == "kg m²"
    assert report.unit_of("actuators.wheel[1].torque_max_Nm") == "N m"
    assert report.unit_of("peak_wheel_momentum_Nms") == "N m s"
    assert report.unit_of("sensors.star_tracker.rate_hz") == "Hz"
    assert report.unit_of("faults.wheel.time_s") == "s"
    assert report.unit_of("faults.wheel.wheel") == "index"
    assert report.unit_of("initial.q_BN[3]") == "-"
    assert report.unit_of("steady_state_band_deg[1]") == "deg"
    assert report.unit_of("nees_in_bounds_fraction") == "-"


def test_report_without_traces_or_completed_runs(tmp_path):
    df, dispersed, _ = synthetic_campaign(6, seed=2, evil=None)
    df["status"] = "failed"
    df[METRICS] = math.nan
    df["passed"] = False
    s = stats.summarize(df, dispersed, METRICS)
    html = report.write_report(tmp_path, s, stats.compare_variants(df, METRICS), df, None,
                               campaign_name="all failed", provenance={}).read_text()
    assert "<img" not in html and "No completed run." in html
    assert "No finite value to plot." in html
