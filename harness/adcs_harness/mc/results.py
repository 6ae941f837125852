"""From the journal of a campaign to its tables, statistics and report (each file written under a temporary
name and renamed when complete, so a folder never holds a half-written result that looks current)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from . import campaign as cmp

BASE_COLUMNS = ("case", "variant", "seed", "status", "attempts", "error", "wall_s")
TRACE_COLUMNS = ("trace_t_s", "trace_err_deg")
TAIL_COLUMNS = ("requirement_met", "passed")


def _replace(path: Path, write: Any) -> None:
    tmp = path.with_name(path.name + ".part")
    write(tmp)
    os.replace(tmp, path)


def frames(rows: list[dict[str, Any]], dispersed: list[str]) -> tuple[Any, Any, list[str]]:
    """(cases DataFrame, traces DataFrame, metric column names) from the journal's rows."""
    import pandas as pd

    df = pd.DataFrame(rows)
    known = set(BASE_COLUMNS) | set(TRACE_COLUMNS) | set(TAIL_COLUMNS) | set(dispersed)
    metrics = [c for c in df.columns if c not in known]
    for c in list(BASE_COLUMNS) + list(dispersed) + metrics + list(TAIL_COLUMNS):
        if c not in df.columns:
            df[c] = None
    # None from the journal (NaN / inf are not JSON) back to floats for the metric columns
    for c in metrics:
        if not pd.api.types.is_numeric_dtype(df[c]) and not pd.api.types.is_bool_dtype(df[c]):
            df[c] = pd.to_numeric(df[c].astype(object).replace({"inf": float("inf"), "-inf": float("-inf")}),
                                  errors="coerce")
    traces = []
    for r in rows:
        for t, e in zip(r.get("trace_t_s") or [], r.get("trace_err_deg") or []):
            traces.append({"case": r["case"], "variant": r["variant"], "t_s": t, "err_deg": e})
    tr = pd.DataFrame(traces, columns=["case", "variant", "t_s", "err_deg"])
    cases = df[list(BASE_COLUMNS) + list(dispersed) + metrics + list(TAIL_COLUMNS)]
    cases = cases.sort_values(["case", "variant"], kind="stable").reset_index(drop=True)
    return cases, tr, metrics


def finish(out: Path, c: cmp.Campaign, opts: Any, rows: list[dict[str, Any]], nominal: dict[str, Any],
           prov: dict[str, Any], wall_s: float) -> dict[str, Any]:
    from . import cases as cs
    from . import report, stats

    dispersed = list(cs.make_case(c, 0, nominal).columns)
    df, traces, metrics = frames(rows, dispersed)
    _replace(out / "cases.parquet", lambda p: df.to_parquet(p, engine="pyarrow", index=False))
    _replace(out / "traces.parquet", lambda p: traces.to_parquet(p, engine="pyarrow", index=False))
    summary = stats.summarize(df, dispersed, metrics, requirement=opts.requirement)
    variants = stats.compare_variants(df, metrics) if len(opts.variants) > 1 else {}
    summary["campaign"] = {"file": str(c.path), "scenario": str(c.scenario), "cases": c.cases, "seed": c.seed,
                           "variants": list(opts.variants), "link": opts.link,
                           "dispersions": [{"key": d.key, "dist": d.dist, **d.params} for d in c.dispersions]}
    summary["variant_comparison"] = variants
    summary["execution"] = {"executor": opts.executor, "scheduler": opts.scheduler, "workers": opts.workers,
                            "wall_s": wall_s, "timeout_s": opts.timeout_s}
    summary["provenance"] = prov
    page = report.render_report(summary, variants or None, df, traces, campaign_name=c.path.stem, provenance=prov)
    _replace(out / "report.html", lambda p: p.write_text(page))
    _replace(out / "summary.json", lambda p: p.write_text(
        json.dumps(stats.jsonable(summary), indent=2, allow_nan=False) + "\n"))
    return summary
