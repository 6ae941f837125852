"""`adcs mc rerun DIR --case K --out D2`: one case of a campaign again, as a full single run (telemetry, plots,
report), and its metrics compared with the case's row of DIR/cases.parquet, bit for bit."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from .. import analysis, runner, telemetry
from . import campaign as cmp
from . import cases as cs
from .exec import McError
from .run import document_text, metric_columns


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    return bool(a == b)


def rerun(campaign_dir: Path, case: int, out: Path, variant: str | None = None,
          build: Path | None = None) -> dict[str, Any]:
    """Run case `case` of the campaign in campaign_dir into out; returns {identical, differences, metrics}."""
    import pandas as pd

    meta_path = campaign_dir / "campaign.json"
    table_path = campaign_dir / "cases.parquet"
    for p in (meta_path, table_path):
        if not p.is_file():
            raise McError(f"{p} missing: not the folder of a finished campaign (adcs mc writes it)")
    meta = json.loads(meta_path.read_text())
    ident = meta["identity"]
    for key, path in (("campaign_text", ident["campaign_file"]), ("scenario_text", ident["scenario"])):
        if not Path(path).is_file() or Path(path).read_text() != ident[key]:
            raise McError(f"{path} changed since the campaign ran (or is gone): its case {case} cannot be rerun")
    v = variant or ident["variants"][0]
    df = pd.read_parquet(table_path)
    sel = df[(df["case"] == case) & (df["variant"] == v)]
    if len(sel) != 1:
        raise McError(f"{table_path} has no row for case {case}, variant {v}")
    row = sel.iloc[0].to_dict()
    c = cmp.load(Path(ident["campaign_file"]), cases=ident["cases"], seed=ident["seed"])
    nominal = meta["nominal_table"]
    the_case = cs.make_case(c, case, nominal)
    out.mkdir(parents=True, exist_ok=True)
    scenario = out / "case.toml"
    scenario.write_text(document_text(cs.case_document(c, the_case, nominal)))
    runner.run_scenario(scenario, out, v, ident["link"], build)  # the full single run: telemetry, plots, report
    # The metrics of the full log (every channel), computed as the campaign computes them from its restricted one.
    s = analysis.series(telemetry.read_log(out / "run.lcmlog"), analysis.run_q_ref(out))
    m = analysis.compute(s)
    got = metric_columns(m)
    got["requirement_met"] = bool(m["requirement_met"])
    diffs = {k: {"campaign": row.get(k), "rerun": val} for k, val in got.items()
             if k in row and not _same(float(row[k]) if isinstance(val, float) else row[k], val)}
    if row.get("status") != "ok":
        diffs["status"] = {"campaign": row.get("status"), "rerun": "ok"}
    result = {"case": case, "variant": v, "seed": int(row["seed"]), "identical": not diffs, "differences": diffs,
              "compared": sorted(k for k in got if k in row), "out": str(out)}
    (out / "rerun.json").write_text(json.dumps(result, indent=2, default=str) + "\n")
    return result
