"""HTML report of a Monte Carlo campaign: one self-contained page (figures embedded as base64 PNG, no
external link, script or file) from the Jinja2 template ``templates/report.html.j2``, and summary.json.

Everything that comes from data (campaign name, provenance, column names, dispersed values, error
messages) reaches the page through Jinja2 with autoescape on: it is shown as text, never as markup.
"""

from __future__ import annotations

import base64
import io
import json
import math
import re
from pathlib import Path
from typing import Any, Mapping, Sequence

import jinja2
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from . import stats

TEMPLATE_DIR = Path(__file__).resolve().parent / "templates"
TEMPLATE = "report.html.j2"
DISTRIBUTION_METRICS: tuple[str, ...] = ("final_error_deg", "steady_state_angle_deg", "settling_time_s")
SCATTER_COLUMNS = 3
DPI = 90

# Unit of a scenario key or metric from its suffix (longest first); a name without one is dimensionless.
_UNIT_SUFFIXES: tuple[tuple[str, str], ...] = (
    ("_deg_s", "deg/s"), ("_rad_s", "rad/s"), ("_kg_m2", "kg m²"), ("_Nms", "N m s"), ("_Nm", "N m"),
    ("_hz", "Hz"), ("_Hz", "Hz"), ("_deg", "deg"), ("_rad", "rad"), ("_s", "s"), ("_W", "W"), ("_m", "m"),
    ("_kg", "kg"), ("_T", "T"), ("_A", "A"), ("_V", "V"),
)
_UNIT_NAMES = {"mode_transitions": "count", "fault_steps": "steps", "final_mode": "mode", "wheel": "index"}


def unit_of(name: str) -> str:
    """Unit of a column from its name: ``initial.w_BN_B_deg_s[0]`` -> "deg/s", ``nees_mean`` -> "-"."""
    leaf = re.sub(r"(\[\d+\])+$", "", name).rsplit(".", 1)[-1]
    if leaf in _UNIT_NAMES:
        return _UNIT_NAMES[leaf]
    for suffix, unit in _UNIT_SUFFIXES:
        if leaf.endswith(suffix):
            return unit
    return "-"


def axis_label(name: str) -> str:
    return f"{name} [{unit_of(name)}]"


# --- formatting (template filters) ----------------------------------------------------------------


def fmt_num(v: Any, digits: int = 4) -> str:
    """A summary value as text: encoded floats ("inf", None) read back, 4 significant digits."""
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, str):  # "inf", "-inf" as encoded, or text
        return v
    x = float(v)
    if math.isnan(x):
        return "–"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.{digits}g}"


def fmt_pct(v: Any) -> str:
    """A fraction as a percentage with 2 decimals ("–" for None)."""
    if v is None:
        return "–"
    return f"{100.0 * float(v):.2f} %"


def fmt_value(v: Any) -> str:
    """A provenance or dispersed value: strings as they are, containers as JSON, numbers via fmt_num."""
    if isinstance(v, str):
        return v
    if isinstance(v, (Mapping, list, tuple)):
        return json.dumps(stats.jsonable(v), sort_keys=True)
    return fmt_num(v, 6)


# --- figures --------------------------------------------------------------------------------------


def _png(fig: Figure) -> str:
    """The figure as a base64 PNG (no metadata: nothing but pixels)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight", metadata={"Software": None})
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _colors(variants: Sequence[str]) -> dict[str, str]:
    return {v: f"C{i % 10}" for i, v in enumerate(variants)}


def _wide_positive(values: np.ndarray) -> bool:
    return values.size > 1 and bool(np.all(values > 0)) and float(values.max() / values.min()) > 100.0


def _distribution_figure(ok: pd.DataFrame, metric: str, variants: Sequence[str],
                         requirement_deg: float) -> dict[str, Any]:
    """CDF and histogram of a metric's finite values per variant; caption says how many were infinite."""
    colors = _colors(variants)
    per: dict[str, tuple[np.ndarray, int, int]] = {}
    for v in variants:
        x = ok.loc[ok["variant"] == v, metric].astype(float).to_numpy()
        x = x[~np.isnan(x)]
        per[v] = (np.sort(x[np.isfinite(x)]), int(np.isinf(x).sum()), int(x.size))
    finite_all = np.concatenate([f for f, _, _ in per.values()]) if per else np.array([])
    infinite = {v: n_inf for v, (_, n_inf, _) in per.items()}
    never = "never settled" if metric == "settling_time_s" else "infinite"
    caption = "Finite values only; " + ", ".join(
        f"{v}: {infinite[v]} of {per[v][2]} completed runs {never}" for v in variants) + "."
    if finite_all.size == 0:
        return {"title": metric, "png": None, "caption": caption + " No finite value to plot."}
    logx = _wide_positive(finite_all)
    if logx:
        bins = np.geomspace(finite_all.min(), finite_all.max(), 41)
    else:
        bins = np.histogram_bin_edges(finite_all, bins=min(40, max(5, int(np.sqrt(finite_all.size)))))
    fig = Figure(figsize=(11, 3.8), layout="constrained")
    ax_cdf, ax_hist = fig.subplots(1, 2)
    for v in variants:
        f, n_inf, n = per[v]
        if n == 0:
            continue
        label = f"{v} (n={n}, {n_inf} {never})"
        # empirical CDF over all completed runs: an infinite value never reaches the plot, so the curve
        # tops out at (n - n_inf) / n
        ax_cdf.step(np.concatenate([f[:1], f]), np.arange(0, f.size + 1) / n, where="post", color=colors[v],
                    label=label)
        ax_hist.hist(f, bins=bins, histtype="step", color=colors[v], label=label)
    unit = unit_of(metric)
    if metric == "final_error_deg" and unit == "deg":
        for ax in (ax_cdf, ax_hist):
            ax.axvline(requirement_deg, color="k", ls="--", lw=1, label=f"{requirement_deg:g} deg requirement")
    for ax in (ax_cdf, ax_hist):
        ax.set_xlabel(axis_label(metric))
        if logx:
            ax.set_xscale("log")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    ax_cdf.set_ylabel("fraction of completed runs [-]")
    ax_cdf.set_ylim(0, 1.02)
    ax_cdf.set_title(f"{metric}: empirical CDF")
    ax_hist.set_ylabel("runs [count]")
    ax_hist.set_title(f"{metric}: histogram")
    return {"title": metric, "png": _png(fig), "caption": caption}


def _scatter_figure(ok: pd.DataFrame, summary: Mapping[str, Any], variants: Sequence[str],
                    requirement_deg: float) -> dict[str, Any] | None:
    """The most influential dispersed columns (largest |rho| with final_error_deg) against it."""
    overall = summary["overall"]
    cols = stats.most_influential(overall, "final_error_deg", SCATTER_COLUMNS)
    if not cols or "final_error_deg" not in ok:
        return None
    colors = _colors(variants)
    fig = Figure(figsize=(4.2 * len(cols), 3.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(cols)))
    y_all = ok["final_error_deg"].astype(float).to_numpy()
    y_fin = y_all[np.isfinite(y_all)]
    for ax, col in zip(axes, cols):
        for v in variants:
            sel = ok["variant"] == v
            ax.scatter(ok.loc[sel, col].astype(float), ok.loc[sel, "final_error_deg"].astype(float), s=10,
                       alpha=0.6, color=colors[v], label=v)
        ax.axhline(requirement_deg, color="k", ls="--", lw=1, label=f"{requirement_deg:g} deg requirement")
        rc = overall["rank_correlation"]["columns"][col]["final_error_deg"]
        ax.set_title(f"{col}\nSpearman rho = {stats.decode_float(rc['rho']):.3f} (n={rc['n']})", fontsize=9)
        ax.set_xlabel(axis_label(col))
        ax.set_ylabel(axis_label("final_error_deg"))
        if _wide_positive(y_fin):
            ax.set_yscale("log")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return {"title": "Most influential dispersed values", "png": _png(fig),
            "caption": "The " + str(len(cols)) + " dispersed columns with the largest |Spearman rho| with "
                       "final_error_deg over the completed runs of every variant: " + ", ".join(cols) + "."}


def _traces_figure(traces: pd.DataFrame | None, worst: Sequence[Mapping[str, Any]],
                   requirement_deg: float) -> dict[str, Any] | None:
    """Error traces of the worst cases overlaid (log y) with the requirement line."""
    if traces is None or traces.empty or not worst:
        return None
    fig = Figure(figsize=(11, 4.5), layout="constrained")
    ax = fig.subplots()
    plotted = 0
    for i, w in enumerate(worst):
        tr = traces[(traces["case"] == w["case"]) & (traces["variant"].astype(str) == w["variant"])]
        if tr.empty:
            continue
        tr = tr.sort_values("t_s")
        err = tr["err_deg"].astype(float).to_numpy()
        ax.plot(tr["t_s"].astype(float), np.where(err > 0, err, np.nan), lw=1, color=f"C{i % 10}",
                label=f"case {w['case']} ({w['variant']}){'' if w['passed'] else ', not passed'}")
        plotted += 1
    if plotted == 0:
        return None
    ax.axhline(requirement_deg, color="k", ls="--", lw=1.2, label=f"{requirement_deg:g} deg requirement")
    ax.set_yscale("log")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("attitude error [deg]")
    ax.set_title(f"Attitude error of the {plotted} worst cases")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=2, loc="upper right")
    return {"title": "Error traces of the worst cases", "png": _png(fig),
            "caption": "Downsampled error traces of the worst cases of the table above (each case once, in "
                       "its worst variant); log scale, zero errors not drawn."}


# --- page -----------------------------------------------------------------------------------------


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)),
        autoescape=True,  # every value from data is escaped, whatever the template's name
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters.update(num=fmt_num, pct=fmt_pct, value=fmt_value)
    return env


def _correlation_table(block: Mapping[str, Any], metric_columns: Sequence[str]) -> dict[str, Any]:
    """Rows sorted by the largest |rho| of the column over every metric; metrics without any rho dropped."""
    cols = block["rank_correlation"]["columns"]
    metrics = [m for m in metric_columns if any(m in row for row in cols.values())]

    def strength(item: tuple[str, Mapping[str, Any]]) -> float:
        rhos = [abs(stats.decode_float(e["rho"])) for e in item[1].values()]
        return -max([r for r in rhos if not math.isnan(r)], default=0.0)

    rows = sorted(cols.items(), key=lambda it: (strength(it), it[0]))
    pairs = [(c, m, e) for c, row in cols.items() for m, e in row.items()]
    pairs.sort(key=lambda p: (-abs(stats.decode_float(p[2]["rho"])) if p[2]["rho"] is not None else 0.0,
                              p[0], p[1]))
    return {"metrics": metrics, "rows": rows, "top": pairs[:15], "skipped": block["rank_correlation"]["skipped"]}


def render_report(summary: Mapping[str, Any], variants_cmp: Mapping[str, Any] | None, df: pd.DataFrame,
                  traces: pd.DataFrame | None, *, campaign_name: str, provenance: Mapping[str, Any],
                  requirement_deg: float = 0.5) -> str:
    """The report page as a string (see :func:`write_report`)."""
    variants = list(summary["variant_names"])
    ok = df[df["status"].astype(str) == "ok"]
    figures_dist = [_distribution_figure(ok, m, variants, requirement_deg) for m in DISTRIBUTION_METRICS if m in ok]
    blocks = [("overall", summary["overall"])] + [(v, summary["variants"][v]) for v in variants]
    return _environment().get_template(TEMPLATE).render(
        campaign_name=campaign_name,
        provenance=list(provenance.items()),
        summary=summary,
        blocks=blocks,
        overall=summary["overall"],
        variants=variants,
        metric_columns=list(summary["metric_columns"]),
        dispersed_columns=list(summary["dispersed_columns"]),
        figures_dist=figures_dist,
        figure_scatter=_scatter_figure(ok, summary, variants, requirement_deg),
        figure_traces=_traces_figure(traces, summary["overall"]["worst"], requirement_deg),
        correlation=_correlation_table(summary["overall"], summary["metric_columns"]),
        cmp=variants_cmp,
        requirement_deg=requirement_deg,
    )


def write_report(out_dir: str | Path, summary: Mapping[str, Any], variants_cmp: Mapping[str, Any] | None,
                 df: pd.DataFrame, traces: pd.DataFrame | None, *, campaign_name: str,
                 provenance: Mapping[str, Any], requirement_deg: float = 0.5) -> Path:
    """Write out_dir/report.html (self-contained) and out_dir/summary.json; return the HTML's path.

    ``summary`` from :func:`stats.summarize`, ``variants_cmp`` from :func:`stats.compare_variants` (None
    for a campaign of one variant), ``df`` the campaign table, ``traces`` (case, variant, t_s, err_deg) or
    None, ``provenance`` any keys (revision, date, build, scenario, ...) shown as they are.
    ``requirement_deg``: the pointing requirement drawn on the error plots.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    page = render_report(summary, variants_cmp, df, traces, campaign_name=campaign_name,
                         provenance=provenance, requirement_deg=requirement_deg)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
