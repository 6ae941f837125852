"""Statistics of a Monte Carlo campaign (adcs_harness.mc.stats) on synthetic campaigns with known answers."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from adcs_harness.mc import stats

pytestmark = pytest.mark.req("MC-13")

METRICS = ["final_error_deg", "settling_time_s", "peak_torque_Nm", "mode_transitions"]
DISPERSED = ["initial.w_BN_B_deg_s[0]", "spacecraft.inertia_kg_m2[0][0]", "sensors.star_tracker.rate_hz",
             "faults.wheel.time_s", "sensors.gyro.model"]


def campaign(n: int = 20, variants: tuple[str, ...] = ("f64",), *, passed=None, failed=()) -> pd.DataFrame:
    """n cases (ids 100..100+n-1) per variant: final error (i+1) * 0.1 deg for the i-th case, settling
    10 (i+1) s except the last case (never settles), a dispersed column equal to the case's final error
    cubed (so rho = 1), a constant column, a column with NaN, a string column. ``failed``: (case, variant)
    runs that could not complete (their metrics are set to 1e9, not NaN, to see they are left out)."""
    rows = []
    for v in variants:
        for i in range(n):
            case = 100 + i
            err = (i + 1) * 0.1
            ok = (case, v) not in failed
            p = (err <= 1.5) if passed is None else passed(case, v)
            rows.append({
                "case": case, "variant": v, "seed": 7000 + i, "status": "ok" if ok else "failed",
                "attempts": 1 if ok else 2, "error": "" if ok else "sim node crashed", "wall_s": 1.0,
                "initial.w_BN_B_deg_s[0]": err**3,
                "spacecraft.inertia_kg_m2[0][0]": 0.25,
                "sensors.star_tracker.rate_hz": float(i % 3),
                "faults.wheel.time_s": math.nan if i % 2 else 50.0 + i,
                "sensors.gyro.model": "noisy" if i % 2 else "clean",
                "final_error_deg": err if ok else 1e9,
                "settling_time_s": (math.inf if i == n - 1 else 10.0 * (i + 1)) if ok else 1e9,
                "peak_torque_Nm": 0.01 if ok else 1e9,
                "mode_transitions": 2,
                "requirement_met": bool(p) and ok,
                "passed": bool(p) and ok,
            })
    return pd.DataFrame(rows)


# --- intervals and sample sizes -------------------------------------------------------------------


@pytest.mark.parametrize("k,n,lo,hi", [
    (9, 10, 0.5550, 0.9975),
    (0, 10, 0.0, 0.3085),
    (10, 10, 0.6915, 1.0),
    (5, 10, 0.1871, 0.8129),
])
def test_clopper_pearson_tabulated(k, n, lo, hi):
    got = stats.clopper_pearson(k, n)
    assert got == pytest.approx((lo, hi), abs=5e-5)


def test_clopper_pearson_edges():
    assert stats.clopper_pearson(0, 0) == (0.0, 1.0)
    lo99, hi99 = stats.clopper_pearson(9, 10, 0.99)
    lo95, hi95 = stats.clopper_pearson(9, 10, 0.95)
    assert lo99 < lo95 and hi99 > hi95
    for bad in [(11, 10), (-1, 10), (1, -1)]:
        with pytest.raises(ValueError):
            stats.clopper_pearson(*bad)
    with pytest.raises(ValueError):
        stats.clopper_pearson(1, 2, 1.0)


def test_one_sided_bound_is_two_sided_at_2c_minus_1():
    assert stats.cp_lower_bound(9, 10, 0.975) == pytest.approx(stats.clopper_pearson(9, 10, 0.95)[0], rel=1e-12)
    assert stats.cp_lower_bound(10, 10, 0.95) == pytest.approx(0.05 ** (1 / 10), rel=1e-12)
    assert stats.cp_lower_bound(0, 0) == 0.0


def test_cases_needed_known_values():
    assert stats.cases_needed(0.99, 0.95) == 299
    assert stats.cases_needed(0.99, 0.95, failures=1) == 473
    assert stats.cases_needed(0.9, 0.9) == 22
    assert stats.cases_needed(0.999, 0.95) == 2995


@pytest.mark.parametrize("r,c", [(0.9, 0.5), (0.95, 0.9), (0.99, 0.99), (0.9973, 0.95), (0.5, 0.999)])
def test_cases_needed_zero_failures_closed_form(r, c):
    assert stats.cases_needed(r, c) == math.ceil(math.log(1 - c) / math.log(r))


@pytest.mark.parametrize("f", [0, 1, 2, 5, 20])
def test_cases_needed_is_the_smallest(f):
    n = stats.cases_needed(0.99, 0.9, failures=f)
    assert stats.cp_lower_bound(n - f, n, 0.9) >= 0.99
    assert stats.cp_lower_bound(n - 1 - f, n - 1, 0.9) < 0.99
    if f:
        assert n > stats.cases_needed(0.99, 0.9, failures=f - 1)


def test_cases_needed_refuses_bad_input_and_untestable_claims():
    for args in [(1.0, 0.95), (0.99, 1.0), (0.0, 0.5), (0.99, 0.95, -1), (0.99, 0.95, 1.5)]:
        with pytest.raises(ValueError):
            stats.cases_needed(*args)
    with pytest.raises(ValueError, match="more than"):
        stats.cases_needed(1 - 1e-12, 0.95)


# --- summarize ------------------------------------------------------------------------------------


def test_summary_counts_and_pass_rate():
    df = campaign(20, ("f64", "fix"), failed={(119, "f64"), (105, "fix")})
    s = stats.summarize(df, DISPERSED, METRICS)
    f64 = s["variants"]["f64"]
    # errors 0.1..2.0, passed when <= 1.5: cases 100..114 pass; 119 failed in f64
    assert (f64["cases"], f64["runs"], f64["completed"], f64["failed_runs"], f64["passed"]) == (20, 20, 19, 1, 15)
    assert f64["pass_rate"] == pytest.approx(15 / 19)
    assert f64["pass_rate_ci95"] == pytest.approx(list(stats.clopper_pearson(15, 19)))
    fix = s["variants"]["fix"]
    assert (fix["completed"], fix["failed_runs"], fix["passed"]) == (19, 1, 14)
    assert fix["failed"] == [{"case": 105, "variant": "fix", "seed": 7005, "attempts": 2, "error": "sim node crashed"}]
    # overall: the cases are the trials; a case completed (passed) when every variant's run did
    ov = s["overall"]
    assert (ov["cases"], ov["runs"], ov["runs_completed"], ov["failed_runs"]) == (20, 40, 38, 2)
    assert (ov["completed"], ov["passed"]) == (18, 14)
    assert ov["pass_rate"] == pytest.approx(14 / 18)
    assert s["variant_names"] == ["f64", "fix"]


def test_summary_percentiles_known_and_failed_runs_left_out():
    df = campaign(20, failed={(107, "f64")})  # its metrics are 1e9: they must not show
    s = stats.summarize(df, DISPERSED, METRICS)
    m = s["variants"]["f64"]["metrics"]
    # final errors 0.1..2.0 without 0.8 (19 values); inverted_cdf: the ceil(p n)-th smallest
    errs = sorted(round((i + 1) * 0.1, 10) for i in range(20) if i != 7)
    fe = m["final_error_deg"]
    assert fe["n"] == 19 and fe["infinite"] == 0
    assert fe["p50"] == pytest.approx(errs[math.ceil(0.50 * 19) - 1])
    assert fe["p95"] == pytest.approx(errs[math.ceil(0.95 * 19) - 1])
    assert fe["p99"] == pytest.approx(2.0) and fe["max"] == pytest.approx(2.0)
    assert m["peak_torque_Nm"]["max"] == pytest.approx(0.01)
    # settling: the last case never settles: inf kept (encoded "inf"), not NaN
    st = m["settling_time_s"]
    # 10..190 without 80, then inf: p95 is the ceil(0.95 * 19) = 19th smallest, p50 the 10th
    assert st["infinite"] == 1 and st["max"] == "inf" and st["p99"] == "inf" and st["p95"] == "inf"
    assert st["p50"] == 110.0


def test_summary_percentiles_match_numpy_inverted_cdf():
    rng = np.random.default_rng(3)
    df = campaign(57)
    df["peak_torque_Nm"] = rng.lognormal(size=len(df))
    m = stats.summarize(df, DISPERSED, METRICS)["variants"]["f64"]["metrics"]["peak_torque_Nm"]
    want = np.percentile(df["peak_torque_Nm"], [50, 95, 99], method="inverted_cdf")
    assert [m["p50"], m["p95"], m["p99"]] == pytest.approx(list(want))
    assert m["max"] == pytest.approx(df["peak_torque_Nm"].max())


def test_summary_worst_not_passed_first_then_final_error():
    # case 103 fails its requirement with a small error; it must come before every passing case
    df = campaign(20, passed=lambda case, v: case not in (103,) and case < 115, failed={(119, "f64")})
    w = stats.summarize(df, DISPERSED, METRICS)["variants"]["f64"]["worst"]
    assert len(w) == 10
    assert [r["case"] for r in w] == [118, 117, 116, 115, 103, 114, 113, 112, 111, 110]
    assert [r["passed"] for r in w] == [False] * 5 + [True] * 5
    first = w[0]
    assert first["seed"] == 7018 and first["variant"] == "f64"
    assert first["metrics"]["final_error_deg"] == pytest.approx(1.9)
    assert set(first["dispersed"]) == set(DISPERSED)
    assert first["dispersed"]["sensors.gyro.model"] == "clean"
    assert first["dispersed"]["faults.wheel.time_s"] == pytest.approx(68.0)
    assert w[1]["dispersed"]["faults.wheel.time_s"] is None  # NaN = no fault -> null


def test_summary_worst_overall_keeps_each_case_once():
    df = campaign(12, ("f64", "f32", "fix"))
    df.loc[(df["variant"] == "fix") & (df["case"] == 100), ["final_error_deg", "passed"]] = [9.0, False]
    w = stats.summarize(df, DISPERSED, METRICS)["overall"]["worst"]
    cases = [r["case"] for r in w]
    assert len(cases) == len(set(cases)) == 10
    assert (w[0]["case"], w[0]["variant"]) == (100, "fix")


def test_summary_rank_correlation():
    df = campaign(30)
    rc = stats.summarize(df, DISPERSED, METRICS)["variants"]["f64"]["rank_correlation"]
    perfect = rc["columns"]["initial.w_BN_B_deg_s[0]"]["final_error_deg"]
    assert perfect["rho"] == pytest.approx(1.0) and perfect["p_value"] < 1e-10 and perfect["n"] == 30
    # settling is inf for the last case: ranks still give rho 1 with the cube of the final error
    assert rc["columns"]["initial.w_BN_B_deg_s[0]"]["settling_time_s"]["rho"] == pytest.approx(1.0)
    assert rc["skipped"] == {"spacecraft.inertia_kg_m2[0][0]": "constant", "sensors.gyro.model": "not numeric"}
    # NaN-aware: the fault time has values for even i only, pairs with NaN left out
    assert rc["columns"]["faults.wheel.time_s"]["final_error_deg"]["n"] == 15
    assert rc["columns"]["faults.wheel.time_s"]["final_error_deg"]["rho"] == pytest.approx(1.0)
    # a constant metric gives no pair
    assert "mode_transitions" not in rc["columns"]["initial.w_BN_B_deg_s[0]"]
    assert stats.most_influential(stats.summarize(df, DISPERSED, METRICS)["overall"], k=2) == [
        "faults.wheel.time_s", "initial.w_BN_B_deg_s[0]"]


def test_spearman_matches_scipy_on_noise():
    from scipy.stats import spearmanr

    rng = np.random.default_rng(11)
    df = campaign(40)
    df["sensors.star_tracker.rate_hz"] = rng.normal(size=len(df))
    rc = stats.summarize(df, DISPERSED, METRICS)["variants"]["f64"]["rank_correlation"]
    got = rc["columns"]["sensors.star_tracker.rate_hz"]["final_error_deg"]
    want = spearmanr(df["sensors.star_tracker.rate_hz"], df["final_error_deg"])
    assert got["rho"] == pytest.approx(want.statistic) and got["p_value"] == pytest.approx(want.pvalue)


def test_summary_is_strict_json_with_encoded_non_finite():
    df = campaign(10, ("f64", "f32"), failed={(100, "f32")})
    df.loc[df["status"] == "failed", METRICS] = math.nan
    s = stats.summarize(df, DISPERSED, METRICS)
    text = json.dumps(s, allow_nan=False)
    back = json.loads(text)
    assert back["variants"]["f64"]["metrics"]["settling_time_s"]["max"] == "inf"
    assert stats.decode_float("inf") == math.inf and math.isnan(stats.decode_float(None))
    assert s["non_finite"] == stats.NON_FINITE_ENCODING and s["percentile_method"] == "inverted_cdf"


def test_summary_with_nothing_completed():
    df = campaign(4, failed={(c, "f64") for c in range(100, 104)})
    b = stats.summarize(df, DISPERSED, METRICS)["variants"]["f64"]
    assert b["completed"] == 0 and b["pass_rate"] is None and b["pass_rate_ci95"] == [0.0, 1.0]
    assert b["metrics"]["final_error_deg"] == {"n": 0, "infinite": 0, "p50": None, "p95": None, "p99": None,
                                               "max": None}
    assert b["worst"] == [] and not b["requirement"]["demonstrated"]
    assert not stats.pass_rate_meets(b, 0.5) and not stats.pass_rate_meets(b, 0.5, 0.9)


def test_summary_refuses_missing_columns_and_duplicates():
    df = campaign(5)
    with pytest.raises(KeyError, match="nope"):
        stats.summarize(df, ["nope"], METRICS)
    with pytest.raises(ValueError, match="duplicate"):
        stats.summarize(pd.concat([df, df.iloc[:1]]), DISPERSED, METRICS)


# --- the requirement ------------------------------------------------------------------------------


def all_pass(n: int, failures: int = 0) -> pd.DataFrame:
    return pd.DataFrame({
        "case": np.arange(n), "variant": "f64", "seed": np.arange(n), "status": "ok",
        "final_error_deg": 0.1, "passed": np.arange(n) >= failures,
    })


@pytest.mark.parametrize("n,failures,demonstrated", [(299, 0, True), (298, 0, False), (473, 1, True),
                                                     (472, 1, False)])
def test_requirement_demonstrated_at_the_boundary(n, failures, demonstrated):
    req = stats.summarize(all_pass(n, failures), [], ["final_error_deg"])["overall"]["requirement"]
    assert req["demonstrated"] is demonstrated
    assert req["reliability"] == 0.99 and req["confidence"] == 0.95
    assert req["cases_needed"] == 299
    assert req["observed_failures"] == failures
    assert req["cases_needed_for_observed_failures"] == (299, 473)[failures]
    assert req["more_passing_cases_needed"] == max(0, (299, 473)[failures] - n)
    assert (req["lower_bound"] >= 0.99) is demonstrated


def test_requirement_other_level():
    req = stats.summarize(all_pass(22), [], ["final_error_deg"], requirement=(0.9, 0.9))["overall"]["requirement"]
    assert req["demonstrated"] and req["cases_needed"] == 22


def test_pass_rate_meets():
    s = stats.summarize(all_pass(100, failures=3), [], ["final_error_deg"])  # 97 of 100
    assert stats.pass_rate_meets(s, 0.97) and not stats.pass_rate_meets(s, 0.971)
    lo = stats.cp_lower_bound(97, 100, 0.9)
    assert stats.pass_rate_meets(s, lo, conf=0.9) and not stats.pass_rate_meets(s, lo + 1e-6, conf=0.9)
    assert not stats.pass_rate_meets(s, 0.97, conf=0.5)  # the bound is below the observed rate
    assert stats.pass_rate_meets(s["variants"]["f64"], 0.9, conf=0.95)
    s299 = stats.summarize(all_pass(299), [], ["final_error_deg"])
    assert stats.pass_rate_meets(s299, 0.99, conf=0.95) == s299["overall"]["requirement"]["demonstrated"] is True


# --- compare_variants -----------------------------------------------------------------------------


def test_compare_identical_variants():
    df = campaign(25, ("f64", "f32", "fix"))
    c = stats.compare_variants(df, METRICS)
    assert c["reference"] == "f64" and list(c["variants"]) == ["f32", "fix"]
    for v in ("f32", "fix"):
        assert c["variants"][v]["cases_paired"] == 25 and c["variants"][v]["pass_disagreements"] == []
        for m in METRICS:
            e = c["variants"][v]["metrics"][m]
            assert (e["mean_diff"], e["max_abs_diff"], e["p95_abs_diff"]) == (0.0, 0.0, 0.0), m
            assert e["ks_statistic"] == 0.0 and e["ks_p_value"] == pytest.approx(1.0), m
    json.dumps(c, allow_nan=False)


def test_compare_shifted_variant_detected():
    rng = np.random.default_rng(5)
    df = campaign(200, ("f64", "fix"), failed={(150, "fix")})
    base = rng.normal(0.3, 0.05, size=200)
    df.loc[df["variant"] == "f64", "final_error_deg"] = base
    df.loc[df["variant"] == "fix", "final_error_deg"] = base + 0.04
    df.loc[(df["variant"] == "fix") & (df["case"] == 150), "final_error_deg"] = math.nan
    df.loc[(df["variant"] == "fix") & (df["case"] == 110), "passed"] = False
    c = stats.compare_variants(df, METRICS)["variants"]["fix"]
    assert c["cases_paired"] == 199 and c["pass_disagreements"] == [110]
    e = c["metrics"]["final_error_deg"]
    assert e["n_paired"] == 199 and e["n_reference"] == 200 and e["n_variant"] == 199
    assert e["mean_diff"] == pytest.approx(0.04) and e["max_abs_diff"] == pytest.approx(0.04)
    assert e["p95_abs_diff"] == pytest.approx(0.04)
    assert e["ks_statistic"] > 0.2 and e["ks_p_value"] < 1e-4
    # never settled in both runs of a case: the difference is 0, not NaN
    st = c["metrics"]["settling_time_s"]
    assert st["max_abs_diff"] == 0.0 and st["ks_p_value"] == pytest.approx(1.0)


def test_compare_one_side_never_settles():
    df = campaign(10, ("f64", "f32"))
    df.loc[(df["variant"] == "f32") & (df["case"] == 100), "settling_time_s"] = math.inf
    df.loc[(df["variant"] == "f32") & (df["case"] == 101), "settling_time_s"] = 25.0  # 20 in f64
    e = stats.compare_variants(df, METRICS)["variants"]["f32"]["metrics"]["settling_time_s"]
    # case 109 never settles in either (diff 0), case 100 in f32 only: counted apart, not an inf mean
    assert e["n_infinite_one_side"] == 1 and e["n_paired"] == 9
    assert e["max_abs_diff"] == 5.0 and e["mean_diff"] == pytest.approx(5.0 / 9)
    assert e["ks_statistic"] == pytest.approx(0.2)  # 10 vs 10 values, 2 moved


def test_compare_needs_the_reference():
    with pytest.raises(ValueError, match="reference"):
        stats.compare_variants(campaign(5, ("f32",)), METRICS)
    assert stats.compare_variants(campaign(5, ("f32",)), METRICS, reference="f32")["variants"] == {}


def test_compare_band_ratio_and_requirement_lost():
    df = campaign(20, ("f64", "fix"))
    band = np.linspace(0.01, 0.2, 20)
    df["steady_state_angle_deg"] = np.concatenate([band, band * 1.2])
    # case 105: the fix band is 3x the f64 band; case 103: f64 passes, fix does not; case 119 in f64: 0 band
    df.loc[(df["variant"] == "fix") & (df["case"] == 105), "steady_state_angle_deg"] = band[5] * 3.0
    df.loc[(df["variant"] == "fix") & (df["case"] == 103), "passed"] = False
    df.loc[(df["variant"] == "f64") & (df["case"] == 119), "steady_state_angle_deg"] = 0.0
    c = stats.compare_variants(df, [*METRICS, "steady_state_angle_deg"])["variants"]["fix"]
    assert c["requirement_lost"] == [103] and 103 in c["pass_disagreements"]
    r = c["band_ratio"]
    assert r["n"] == 19 and r["n_left_out"] == 1 and r["limit"] == 1.5
    assert r["median"] == pytest.approx(1.2) and r["max"] == pytest.approx(3.0)
    assert r["cases_over_limit"] == [105]
    json.dumps(c, allow_nan=False)
    # a variant that passes where the reference fails has lost nothing
    df.loc[(df["variant"] == "f64") & (df["case"] == 103), "passed"] = False
    assert stats.compare_variants(df, METRICS)["variants"]["fix"]["requirement_lost"] == []
