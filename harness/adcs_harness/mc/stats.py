"""Statistics of a Monte Carlo campaign: pass rate with exact intervals, the cases a reliability claim
needs, metric percentiles, the worst cases, sensitivities and the float/fixed comparison as distributions.

Input: the campaign's DataFrame, one row per (case, variant), with the columns ``case``, ``variant``,
``seed``, ``status`` ("ok" or "failed"), ``passed`` and ``requirement_met``, one column per dispersed
value and one per metric (NaN for failed runs; ``settling_time_s`` is inf when the run never settles).

Conventions of every dict returned here (they are JSON-serialisable with ``allow_nan=False``):

* non-finite floats: NaN (no value, e.g. a percentile over no run) -> ``None`` (JSON null), +inf ->
  the string ``"inf"``, -inf -> ``"-inf"``; :func:`decode_float` reads them back.
* percentiles: ``numpy.percentile(..., method="inverted_cdf")`` (Hyndman & Fan type 1, the inverse of the
  empirical CDF): every percentile is an observed value, ``p95 = x`` reads "at least 95 % of the completed
  runs have a value <= x", and an infinite value (never settled) stays inf where an interpolating method
  would return NaN or a made-up finite number.
* a failed run (the simulation could not complete after its retry) is not a pass and not a failure of
  the requirement: it is counted in ``failed_runs`` and left out of ``completed``, the pass rate and every
  metric statistic.
* reliability claims use the one-sided Clopper-Pearson lower bound (:func:`cp_lower_bound`), so that
  ``demonstrated``, :func:`cases_needed` and :func:`pass_rate_meets` agree with each other: 299 passes in
  299 completed cases demonstrate 0.99 at 95 % confidence.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Final, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
from scipy import stats as sps

PERCENTILES: tuple[int, ...] = (50, 95, 99)
PERCENTILE_METHOD: Final = "inverted_cdf"
VARIANT_ORDER: tuple[str, ...] = ("f64", "f32", "fix")
WORST_COUNT = 10
FAILED_LISTED_MAX = 100
MAX_CASES = 10**9  # cases_needed gives up beyond this (a reliability this close to 1 is not testable)

NON_FINITE_ENCODING = 'NaN -> null, +inf -> "inf", -inf -> "-inf"'


# --- encoding -------------------------------------------------------------------------------------


def encode_float(x: float) -> float | str | None:
    """A float as it is stored in the summary: NaN -> None, +inf -> "inf", -inf -> "-inf"."""
    x = float(x)
    if math.isnan(x):
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def decode_float(v: Any) -> float:
    """The inverse of :func:`encode_float` (None -> NaN, "inf" -> inf, "-inf" -> -inf, numbers as float)."""
    if v is None:
        return math.nan
    if isinstance(v, str):
        if v in ("inf", "-inf"):
            return float(v)
        raise ValueError(f"not an encoded float: {v!r}")
    return float(v)


def jsonable(v: Any) -> Any:
    """A scalar of a DataFrame (numpy, pandas or Python) as a JSON value with the encoding above."""
    if v is None or v is pd.NA or v is pd.NaT:
        return None
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return encode_float(float(v))
    if isinstance(v, str):
        return str(v)  # np.str_ too
    if isinstance(v, Mapping):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [jsonable(x) for x in v]
    return str(v)


# --- intervals and sample sizes -------------------------------------------------------------------


def _check_counts(k: int, n: int) -> None:
    if int(k) != k or int(n) != n or n < 0 or not 0 <= k <= n:
        raise ValueError(f"need integers 0 <= k <= n, got k={k}, n={n}")


def _check_prob(name: str, p: float) -> None:
    if not 0.0 < p < 1.0:
        raise ValueError(f"{name} must be in (0, 1), got {p}")


def clopper_pearson(k: int, n: int, conf: float = 0.95) -> tuple[float, float]:
    """Two-sided exact (Clopper-Pearson) interval of a proportion: k successes in n trials.

    ``scipy.stats.binomtest(k, n).proportion_ci(conf, method="exact")``; n = 0 gives (0.0, 1.0).
    """
    _check_counts(k, n)
    _check_prob("conf", conf)
    if n == 0:
        return (0.0, 1.0)
    ci = sps.binomtest(int(k), int(n)).proportion_ci(confidence_level=conf, method="exact")
    return (float(ci.low), float(ci.high))


def cp_lower_bound(k: int, n: int, conf: float = 0.95) -> float:
    """One-sided exact lower bound of a proportion at confidence conf (0.0 for n = 0).

    ``scipy.stats.binomtest(k, n, alternative="greater").proportion_ci(conf)``: the lower end of the
    two-sided interval at confidence 2 conf - 1. The true proportion is >= this with confidence conf.
    """
    _check_counts(k, n)
    _check_prob("conf", conf)
    if n == 0 or k == 0:
        return 0.0
    ci = sps.binomtest(int(k), int(n), alternative="greater").proportion_ci(confidence_level=conf, method="exact")
    return float(ci.low)


def cases_needed(reliability: float, confidence: float, failures: int = 0) -> int:
    """Smallest n such that at most ``failures`` failures in n cases demonstrate ``reliability``.

    "Demonstrate": the one-sided Clopper-Pearson lower bound of the pass rate, (n - failures) passes in
    n, at ``confidence`` is >= ``reliability``. For 0 failures this is n = ceil(ln(1 - C) / ln(R))
    (299 for R = 0.99, C = 0.95); one failure takes 473.

    The search terminates: with the failures fixed, the bound is the ``1 - C`` quantile of
    Beta(n - f, f + 1), which increases strictly with n and tends to 1 > R. So doubling n from the
    0-failure size reaches a bound >= R after finitely many steps (at most log2(MAX_CASES) of them: past
    MAX_CASES it raises ValueError), and the bisection between the last two sizes halves a finite
    interval on each step while keeping bound(lo) < R <= bound(hi).
    """
    _check_prob("reliability", reliability)
    _check_prob("confidence", confidence)
    if int(failures) != failures or failures < 0:
        raise ValueError(f"failures must be an integer >= 0, got {failures}")
    f = int(failures)

    def demonstrates(n: int) -> bool:
        return n > f and cp_lower_bound(n - f, n, confidence) >= reliability

    lo = f  # f failures in f cases: bound 0 < R
    hi = max(f + 1, math.ceil(math.log1p(-confidence) / math.log(reliability)))
    while not demonstrates(hi):
        lo = hi
        hi *= 2
        if hi > MAX_CASES:
            raise ValueError(
                f"more than {MAX_CASES} cases would be needed for {reliability} at {confidence} "
                f"with {f} failures"
            )
    while hi - lo > 1:  # bound(lo) < R <= bound(hi)
        mid = (lo + hi) // 2
        if demonstrates(mid):
            hi = mid
        else:
            lo = mid
    return hi


# --- per-block statistics -------------------------------------------------------------------------


def _variants(df: pd.DataFrame) -> list[str]:
    present = [str(v) for v in pd.unique(df["variant"])]
    known = [v for v in VARIANT_ORDER if v in present]
    return known + sorted(v for v in present if v not in VARIANT_ORDER)


def _prepare(df: pd.DataFrame, columns: Iterable[str]) -> pd.DataFrame:
    needed = ["case", "variant", "seed", "status", "passed", *columns]
    missing = [c for c in dict.fromkeys(needed) if c not in df.columns]
    if missing:
        raise KeyError(f"campaign DataFrame lacks columns {missing}")
    dup = df.duplicated(["case", "variant"])
    if dup.any():
        first = df.loc[dup, ["case", "variant"]].iloc[0].tolist()
        raise ValueError(f"{int(dup.sum())} duplicate (case, variant) rows, e.g. {first}")
    out = df.copy()
    out["variant"] = out["variant"].astype(str)
    out["_ok"] = out["status"].astype(str) == "ok"
    # A pass needs a completed run; a missing passed flag is no pass.
    out["_passed"] = out["_ok"] & out["passed"].fillna(False).astype(bool)
    return out


def _numeric(s: pd.Series) -> np.ndarray | None:
    """The column as float values (bools as 0/1), or None when it is not numeric."""
    if pd.api.types.is_bool_dtype(s):
        return s.astype(float).to_numpy()
    if pd.api.types.is_numeric_dtype(s):
        return s.astype(float).to_numpy()
    return None


def _percentiles(values: np.ndarray) -> dict[str, Any]:
    v = values[~np.isnan(values)]
    out: dict[str, Any] = {"n": int(v.size), "infinite": int(np.isinf(v).sum())}
    if v.size == 0:
        out.update({f"p{p}": None for p in PERCENTILES})
        out["max"] = None
        return out
    qs = np.percentile(v, PERCENTILES, method=PERCENTILE_METHOD)
    out.update({f"p{p}": encode_float(q) for p, q in zip(PERCENTILES, qs)})
    out["max"] = encode_float(np.max(v))
    return out


def _metric_stats(ok: pd.DataFrame, metric_columns: Sequence[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for m in metric_columns:
        v = _numeric(ok[m])
        if v is None:
            raise TypeError(f"metric column {m!r} is not numeric (dtype {ok[m].dtype})")
        out[m] = _percentiles(v)
    return out


def _worst(ok: pd.DataFrame, dispersed_columns: Sequence[str], metric_columns: Sequence[str],
           *, one_per_case: bool) -> list[dict[str, Any]]:
    """Completed runs that did not pass first, then by final_error_deg, largest first (NaN first)."""
    if ok.empty:
        return []
    key = pd.DataFrame({
        "passed": ok["_passed"].astype(bool),
        "err": ok["final_error_deg"].astype(float).fillna(np.inf) if "final_error_deg" in ok else 0.0,
        "case": ok["case"],
    }, index=ok.index)
    order = key.sort_values(["passed", "err", "case"], ascending=[True, False, True], kind="stable").index
    rows = ok.loc[order]
    if one_per_case:
        rows = rows.drop_duplicates("case", keep="first")
    out = []
    for _, r in rows.head(WORST_COUNT).iterrows():
        out.append({
            "case": jsonable(r["case"]),
            "variant": str(r["variant"]),
            "seed": jsonable(r["seed"]),
            "passed": bool(r["_passed"]),
            "requirement_met": jsonable(r["requirement_met"]) if "requirement_met" in r else None,
            "metrics": {m: jsonable(r[m]) for m in metric_columns},
            "dispersed": {c: jsonable(r[c]) for c in dispersed_columns},
        })
    return out


def _rank_correlation(ok: pd.DataFrame, dispersed_columns: Sequence[str],
                      metric_columns: Sequence[str]) -> dict[str, Any]:
    """Spearman rho of every (dispersed column, metric) over completed runs, pairs with a NaN left out.

    Skipped (with the reason): non-numeric columns, columns constant or without values over the completed
    runs; a pair is left out when fewer than 3 complete pairs remain or either side is constant on them.
    """
    skipped: dict[str, str] = {}
    columns: dict[str, dict[str, Any]] = {}
    metric_values = {m: _numeric(ok[m]) for m in metric_columns}
    for c in dispersed_columns:
        x = _numeric(ok[c])
        if x is None:
            skipped[c] = "not numeric"
            continue
        xf = x[~np.isnan(x)]
        if xf.size == 0:
            skipped[c] = "no values"
            continue
        if np.all(xf == xf[0]):
            skipped[c] = "constant"
            continue
        row: dict[str, Any] = {}
        for m in metric_columns:
            y = metric_values[m]
            assert y is not None
            sel = ~np.isnan(x) & ~np.isnan(y)
            xs, ys = x[sel], y[sel]
            if xs.size < 3 or np.all(xs == xs[0]) or np.all(ys == ys[0]):
                continue
            res = sps.spearmanr(xs, ys)
            row[m] = {"rho": encode_float(res.statistic), "p_value": encode_float(res.pvalue), "n": int(xs.size)}
        columns[c] = row
    return {"method": "scipy.stats.spearmanr over completed runs, pairs with NaN omitted",
            "columns": columns, "skipped": skipped}


def _requirement(passed: int, completed: int, reliability: float, confidence: float) -> dict[str, Any]:
    failures = completed - passed
    lower = cp_lower_bound(passed, completed, confidence)
    try:
        needed_f: int | None = cases_needed(reliability, confidence, failures)
    except ValueError:  # more than MAX_CASES: no campaign could demonstrate it with these failures
        needed_f = None
    return {
        "reliability": reliability,
        "confidence": confidence,
        "lower_bound": lower,
        "demonstrated": bool(completed > 0 and lower >= reliability),
        "cases_needed": cases_needed(reliability, confidence, 0),
        "observed_failures": failures,
        "cases_needed_for_observed_failures": needed_f,
        "more_passing_cases_needed": None if needed_f is None else max(0, needed_f - completed),
    }


def _block(rows: pd.DataFrame, dispersed_columns: Sequence[str], metric_columns: Sequence[str],
           requirement: tuple[float, float], *, cases: int, completed: int, passed: int,
           one_per_case: bool) -> dict[str, Any]:
    ok = rows[rows["_ok"]]
    failed = rows[~rows["_ok"]].sort_values(["case", "variant"])
    lo, hi = clopper_pearson(passed, completed, 0.95)
    return {
        "cases": cases,
        "runs": int(len(rows)),
        "runs_completed": int(len(ok)),
        "completed": completed,
        "failed_runs": int(len(failed)),
        "passed": passed,
        "pass_rate": (passed / completed) if completed else None,
        "pass_rate_ci95": [lo, hi],
        "metrics": _metric_stats(ok, metric_columns),
        "worst": _worst(ok, dispersed_columns, metric_columns, one_per_case=one_per_case),
        "failed": [
            {"case": jsonable(r["case"]), "variant": str(r["variant"]), "seed": jsonable(r["seed"]),
             "attempts": jsonable(r["attempts"]) if "attempts" in r else None,
             "error": str(r["error"]) if "error" in r and not pd.isna(r["error"]) else ""}
            for _, r in failed.head(FAILED_LISTED_MAX).iterrows()
        ],
        "rank_correlation": _rank_correlation(ok, dispersed_columns, metric_columns),
        "requirement": _requirement(passed, completed, *requirement),
    }


def summarize(df: pd.DataFrame, dispersed_columns: Sequence[str], metric_columns: Sequence[str], *,
              requirement: tuple[float, float] = (0.99, 0.95)) -> dict[str, Any]:
    """Statistics of a campaign per variant and overall (JSON-serialisable; encoding in the module doc).

    Returns ``{"variants": {name: block}, "overall": block, "variant_names", "dispersed_columns",
    "metric_columns", "percentile_method", "non_finite"}``. A block has:

    * ``cases`` (distinct case ids planned), ``runs``, ``runs_completed``, ``completed``, ``failed_runs``,
      ``passed``, ``pass_rate`` (passed / completed, None when nothing completed) and ``pass_rate_ci95``
      (two-sided Clopper-Pearson over the completed);
    * ``metrics``: per metric ``n`` (non-NaN values over completed runs), ``infinite``, ``p50``, ``p95``,
      ``p99``, ``max``;
    * ``worst``: up to 10 completed runs, those that did not pass first, then by final_error_deg largest
      first, each with case, variant, seed, passed, requirement_met, its metrics and every dispersed value;
      ``failed``: the failed runs (case, variant, seed, attempts, error; the first 100);
    * ``rank_correlation``: see :func:`_rank_correlation`;
    * ``requirement``: reliability, confidence, the one-sided lower bound, ``demonstrated``,
      ``cases_needed`` (0 failures), ``observed_failures``, ``cases_needed_for_observed_failures`` and
      ``more_passing_cases_needed`` (completed cases still to add, all passing, to demonstrate it).

    In a variant's block the trials are that variant's runs. In ``overall`` the trials are the cases,
    since the variants of a case share its dispersion and are not independent trials: a case is
    completed when every one of its runs completed and passed when every one passed; ``runs_completed``,
    ``failed_runs``, the metric percentiles and the rank correlations pool the runs of every variant, and
    ``worst`` keeps each case once (its worst variant).
    """
    reliability, confidence = requirement
    _check_prob("reliability", reliability)
    _check_prob("confidence", confidence)
    d = _prepare(df, [*dispersed_columns, *metric_columns])
    variants: dict[str, Any] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=sps.ConstantInputWarning)
        for v in _variants(d):
            rows = d[d["variant"] == v]
            variants[v] = _block(rows, dispersed_columns, metric_columns, requirement,
                                 cases=int(rows["case"].nunique()), completed=int(rows["_ok"].sum()),
                                 passed=int(rows["_passed"].sum()), one_per_case=False)
        per_case = d.groupby("case").agg(ok=("_ok", "all"), passed=("_passed", "all"))
        overall = _block(d, dispersed_columns, metric_columns, requirement, cases=int(len(per_case)),
                         completed=int(per_case["ok"].sum()), passed=int(per_case["passed"].sum()),
                         one_per_case=True)
    return {
        "variant_names": list(variants),
        "dispersed_columns": list(dispersed_columns),
        "metric_columns": list(metric_columns),
        "percentile_method": PERCENTILE_METHOD,
        "non_finite": NON_FINITE_ENCODING,
        "variants": variants,
        "overall": overall,
    }


def most_influential(block: Mapping[str, Any], metric: str = "final_error_deg", k: int = 3) -> list[str]:
    """The k dispersed columns of a summary block with the largest |rho| with ``metric`` (ties by name)."""
    scored = []
    for col, row in block["rank_correlation"]["columns"].items():
        rho = decode_float(row[metric]["rho"]) if metric in row else math.nan
        if not math.isnan(rho):
            scored.append((-abs(rho), col))
    return [c for _, c in sorted(scored)[:k]]


# --- the variants against the reference -----------------------------------------------------------


def _diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a - b, 0 where they are equal (two runs that both never settled differ by 0, not NaN)."""
    with np.errstate(invalid="ignore"):
        return np.where(a == b, 0.0, a - b)


def compare_variants(df: pd.DataFrame, metric_columns: Sequence[str], reference: str = "f64") -> dict[str, Any]:
    """Each variant against the reference, per metric, as paired differences and as distributions.

    Returns ``{"reference", "variants": {name: {"cases_paired", "pass_disagreements", "metrics": {m:
    {...}}}}}`` (encoding as in the module doc). Per metric:

    * paired: over the cases completed in both runs, diff = variant - reference (0 where equal, so two
      runs that both never settled differ by 0): ``mean_diff``, ``max_abs_diff``, ``p95_abs_diff``
      (inverted_cdf percentile) over ``n_paired`` pairs; a pair with a NaN is left out, and a pair
      infinite on one side only (settled in one variant, not in the other) is counted in
      ``n_infinite_one_side`` instead of making every statistic inf;
    * distributions: ``scipy.stats.ks_2samp`` of the completed runs' values of each variant (NaN left
      out): ``ks_statistic``, ``ks_p_value``, ``n_reference``, ``n_variant``; None when a side is empty.

    ``pass_disagreements`` lists the cases completed in both whose passed flags differ.
    """
    d = _prepare(df, metric_columns)
    names = _variants(d)
    if reference not in names:
        raise ValueError(f"reference variant {reference!r} not in the campaign (variants: {names})")
    ok = d[d["_ok"]]
    ref = ok[ok["variant"] == reference].set_index("case")
    out: dict[str, Any] = {"reference": reference, "variants": {}}
    for v in names:
        if v == reference:
            continue
        var = ok[ok["variant"] == v].set_index("case")
        common = ref.index.intersection(var.index).sort_values()
        r, w = ref.loc[common], var.loc[common]
        disagree = common[(r["_passed"].to_numpy() != w["_passed"].to_numpy())]
        metrics: dict[str, Any] = {}
        for m in metric_columns:
            a, b = _numeric(w[m]), _numeric(r[m])
            if a is None or b is None:
                raise TypeError(f"metric column {m!r} is not numeric")
            sel = ~np.isnan(a) & ~np.isnan(b)
            diff = _diff(a[sel], b[sel])
            mismatch = np.isinf(diff)  # infinite on one side only (e.g. settled in one variant only)
            diff = diff[~mismatch]
            entry: dict[str, Any] = {"n_paired": int(diff.size), "n_infinite_one_side": int(mismatch.sum())}
            if diff.size:
                absd = np.abs(diff)
                with np.errstate(invalid="ignore"):
                    mean = float(np.mean(diff))
                entry.update({
                    "mean_diff": encode_float(mean),
                    "max_abs_diff": encode_float(np.max(absd)),
                    "p95_abs_diff": encode_float(np.percentile(absd, 95, method=PERCENTILE_METHOD)),
                })
            else:
                entry.update({"mean_diff": None, "max_abs_diff": None, "p95_abs_diff": None})
            xa = _numeric(var[m])
            xb = _numeric(ref[m])
            assert xa is not None and xb is not None
            xa, xb = xa[~np.isnan(xa)], xb[~np.isnan(xb)]
            entry["n_reference"], entry["n_variant"] = int(xb.size), int(xa.size)
            if xa.size and xb.size:
                ks = sps.ks_2samp(xa, xb)
                entry["ks_statistic"] = encode_float(ks.statistic)
                entry["ks_p_value"] = encode_float(ks.pvalue)
            else:
                entry["ks_statistic"] = entry["ks_p_value"] = None
            metrics[m] = entry
        lost = common[(r["_passed"].to_numpy() & ~w["_passed"].to_numpy())]
        out["variants"][v] = {
            "cases_paired": int(len(common)),
            "pass_disagreements": [jsonable(c) for c in disagree],
            "requirement_lost": [jsonable(c) for c in lost],
            "metrics": metrics,
        }
        if BAND_METRIC in r.columns and BAND_METRIC in w.columns:
            out["variants"][v]["band_ratio"] = band_ratio(_numeric(w[BAND_METRIC]), _numeric(r[BAND_METRIC]),
                                                          common)
    return out


BAND_METRIC = "steady_state_angle_deg"
BAND_RATIO_LIMIT = 1.5  # a variant's steady-state band against the reference's, case by case


def band_ratio(variant: np.ndarray | None, reference: np.ndarray | None, cases: Sequence[Any],
               limit: float = BAND_RATIO_LIMIT) -> dict[str, Any]:
    """Paired ratio variant band / reference band over the cases of both (a pair with a non-finite value or a
    zero reference band is left out and counted): median, p95 (inverted_cdf), max, and the cases above limit."""
    if variant is None or reference is None:
        raise TypeError(f"metric column {BAND_METRIC!r} is not numeric")
    ok = np.isfinite(variant) & np.isfinite(reference) & (reference > 0.0)
    ratio = variant[ok] / reference[ok]
    idx = np.asarray(list(cases), dtype=object)[ok]
    out: dict[str, Any] = {"limit": limit, "n": int(ratio.size), "n_left_out": int((~ok).sum())}
    if ratio.size:
        out.update({"median": encode_float(float(np.median(ratio))),
                    "p95": encode_float(float(np.percentile(ratio, 95, method=PERCENTILE_METHOD))),
                    "max": encode_float(float(np.max(ratio))),
                    "cases_over_limit": [jsonable(c) for c in idx[ratio > limit]]})
    else:
        out.update({"median": None, "p95": None, "max": None, "cases_over_limit": []})
    return out


# --- a pass-rate check on a summary ---------------------------------------------------------------


def pass_rate_meets(summary: Mapping[str, Any], p: float, conf: float | None = None) -> bool:
    """Whether the pass rate of a summary meets p.

    ``summary`` is the result of :func:`summarize` (its ``overall`` block is used) or one of its blocks
    (e.g. ``summary["variants"]["fix"]``).

    * ``conf`` None: the observed pass rate (passed / completed) >= p; False when nothing completed.
    * ``conf`` given: the one-sided Clopper-Pearson lower bound at confidence ``conf`` >= p, i.e. the
      campaign demonstrates a pass probability of at least p with confidence conf (as ``demonstrated``
      and :func:`cases_needed`); False when nothing completed.
    """
    block = summary["overall"] if "overall" in summary else summary
    passed, completed = int(block["passed"]), int(block["completed"])
    if completed == 0:
        return False
    if conf is None:
        return passed / completed >= p
    return cp_lower_bound(passed, completed, conf) >= p
