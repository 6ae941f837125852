"""HTML reports: one self-contained page (figures embedded as base64 PNG data URIs) from the Jinja2 template
``templates/report.html.j2``: sections of key/value tables, tables, free text and figures, and for a run
(`write_report`) its provenance at the top.

Everything that comes from data reaches the page through Jinja2 with autoescape on: it is shown as text, never
as markup. The PNG files stay next to the page for users who want them; the page does not need them.
"""

from __future__ import annotations

import base64
import datetime as dt
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import jinja2

from . import __version__, analysis, fswtable, rundir
from .evidence import provenance as prov
from .paths import BuildNotFoundError, build_dir, repo_root

TEMPLATE_DIR = Path(__file__).resolve().parent / "templates"
TEMPLATE = "report.html.j2"
FSW_TABLE = fswtable.FILE_NAME


def fmt(value: Any) -> str:
    """Human format of a number or value: 4 significant digits, inf shown as 'not settled'."""
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        if math.isinf(value):
            return "not settled" if value > 0 else "-inf"
        if math.isnan(value):
            return "NaN"
        return f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(fmt(v) for v in value) + "]"
    return str(value)


@dataclass
class Section:
    title: str
    text: str = ""
    rows: list[tuple[str, Any]] = field(default_factory=list)
    table: tuple[Sequence[str], Sequence[Sequence[Any]]] | None = None  # (header, rows)
    figures: list[str] = field(default_factory=list)  # PNG file names relative to the report


def data_uri(png: Path) -> str:
    """A PNG file as a data: URI; FileNotFoundError naming the file when it is missing."""
    data = png.read_bytes()
    if not data.startswith(b"\x89PNG\r\n\x1a\n"):
        raise ValueError(f"{png}: not a PNG file")
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)), autoescape=True,
                             undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    env.filters["fmt"] = fmt
    return env


def render_html(title: str, sections: Sequence[Section], base: Path,
                provenance: Sequence[tuple[str, Any]] = ()) -> str:
    """The page as a string; figure names are read from `base` (the report's folder) and embedded."""
    secs = [{"title": s.title, "text": s.text, "rows": s.rows, "table": s.table,
             "images": [(f, data_uri(base / f)) for f in s.figures]} for s in sections]
    return _environment().get_template(TEMPLATE).render(title=title, sections=secs, provenance=list(provenance))


def write_html(path: Path, title: str, sections: Sequence[Section],
               provenance: Sequence[tuple[str, Any]] = ()) -> Path:
    """Write a self-contained HTML page (the figures, PNG files next to it, embedded as data URIs)."""
    return rundir.write_atomic(path, render_html(title, sections, path.parent, provenance))  # never half a page


# --- the report of one run -----------------------------------------------------------------------------------


def sha256(path: Path) -> str | None:
    """SHA-256 of a file (hex), None when it does not exist."""
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except FileNotFoundError:
        return None


def run_provenance(out_dir: Path, m: dict[str, Any], build: Path | None = None) -> list[tuple[str, Any]]:
    """Where a run's numbers come from, as (label, value) rows: the source revision (git, dirty flag), the build
    tree the run used (build type, C compiler; `build` or the one `adcs run` finds: $ADCS_BUILD_DIR,
    build/release, build/dev), variant, link (and PIL target), the SHA-256 of the scenario files, the CRC-32 of
    the FSW table, the date (UTC) and the harness version. Git and the build come from
    adcs_harness.evidence.provenance (the review package's provenance)."""
    g = prov.git_state(repo_root())
    try:
        b = prov.build_tree(build or build_dir())
    except BuildNotFoundError as exc:
        b = {"build_dir": f"not found ({exc})", "build_type": None, "c_compiler": None, "c_compiler_id": None,
             "c_compiler_version": None}
    ident = fswtable.load(out_dir / FSW_TABLE).get("id", {}) if (out_dir / FSW_TABLE).is_file() else {}
    source = m.get("scenario_source")
    compiler = " ".join(str(x) for x in (b["c_compiler_id"], b["c_compiler_version"]) if x) or "unknown"
    link = str(m.get("link", "?")) + (f" (target {m['pil_target']})" if m.get("pil_target") else "")
    dirty = g.get("dirty")
    return [
        ("git revision", g.get("git_revision") or f"unknown ({g.get('git_error', '?')})"),
        ("working tree", "unknown" if dirty is None else
         ("dirty: " + ", ".join(g.get("dirty_files", [])[:10]) if dirty else "clean")),
        ("build tree", b["build_dir"]),
        ("build type (CMAKE_BUILD_TYPE)", b["build_type"] or "unknown"),
        ("C compiler", f"{compiler} ({b['c_compiler'] or '?'})"),
        ("variant", m.get("variant")),
        ("link", link),
        ("scenario", f"{source} sha256 {sha256(Path(source)) if source else None}"),
        ("resolved scenario", f"{out_dir / 'scenario.resolved.toml'} sha256 "
                              f"{sha256(out_dir / 'scenario.resolved.toml')}"),
        ("FSW table CRC-32", f"{ident.get('crc32', '?')} (layout {ident.get('layout_version', '?')}, version "
                             f"{ident.get('version', '?')})"),
        ("date (UTC)", dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")),
        ("harness version", __version__),
    ]


def _verdict_text(m: dict[str, Any]) -> str:
    if m.get("verdict") == "foreign traffic":
        return (f"{m['link_foreign_messages']} message(s) of another run or out of sequence were refused on the link: "
                "someone else published on the run's channels, so the run is not a pass whatever its numbers "
                "(docs/security.md).")
    return f"Pointing requirement ({m.get('requirement_deg')} deg) met: {m.get('requirement_met')}; the link was clean."


def _link_text(m: dict[str, Any]) -> str:
    a = m.get("link_anomalies")
    if not a:
        return "No link counters in this run's summary."

    def nz(d: dict[str, int]) -> str:
        return ", ".join(f"{k} {v}" for k, v in d.items() if v) or "none"
    return (f"Every message carries the run nonce run_id and its step; refused by the sim: {nz(a['sim'])}; by the "
            f"FSW (from {a['fsw_source']}): {nz(a['fsw'])}. Foreign: DROP_RUN_ID and DROP_SEQUENCE.")


def _config_text(out_dir: Path, m: dict[str, Any]) -> str:
    """The table the FSW ran: the [id] of fsw_table.toml, and the overrides the scenario was resolved with."""
    ident = fswtable.load(out_dir / FSW_TABLE).get("id", {})
    overrides = ", ".join(m.get("overrides", [])) or "none"
    return (f"Resolved table {FSW_TABLE}: layout {ident.get('layout_version', '?')}, version "
            f"{ident.get('version', '?')}, CRC-32 {ident.get('crc32', '?')}; overrides (--set): {overrides}.")


def _rows(m: dict[str, Any], keys: Sequence[str]) -> list[tuple[str, Any]]:
    return [(k, m[k]) for k in keys if k in m]


def write_report(out_dir: Path, m: dict[str, Any], figs: list[str],
                 events: Sequence[analysis.Event] | None = None, build: Path | None = None) -> Path:
    """Write out_dir/report.html of a run: provenance, verdict, metrics, the event timeline, the figures `figs`
    (PNG files in out_dir, embedded), the PIL and reference-model sections when the run has them. events: the
    run's mode / fault timeline (analysis.events; None: read it from the run's log)."""
    out_dir = Path(out_dir)
    if events is None:
        events = _run_events(out_dir)
    compare_path = out_dir / "compare.json"
    shown = set(figs)
    ev_rows = [(f"{e.t_s:.2f}", e.kind, e.what, e.detail) for e in events]
    limit = 200  # a flag toggling every step would make the table as long as the run: the plot shows them all
    sections = [
        Section(f"Verdict: {m.get('verdict', 'n/a')}", text=_verdict_text(m)),
        Section("Run", rows=_rows(m, ("scenario", "scenario_source", "scenario_file", "variant", "link", "steps",
                                      "wall_s", "steps_per_s", "retries", "link_drops", "steps_off_table",
                                      "table_reloads"))
                + [("overrides (--set)", ", ".join(m.get("overrides", [])) or "none")]),
        Section("Link integrity", text=_link_text(m),
                rows=_rows(m, ("run_id", "link_clean", "link_foreign_messages", "fsw_link_drops"))),
        Section("Pointing", text=m["settling_criterion"] + "; steady state over the window shown.",
                rows=_rows(m, ("requirement_met", "settling_time_s", "steady_state_window_s", "steady_state_band_deg",
                               "steady_state_angle_deg", "final_error_deg", "estimate_error_rms_deg",
                               "estimate_error_max_deg")),
                figures=[f for f in ("attitude_error.png", "estimate_error.png") if f in shown]),
        Section("Estimator consistency", text=m.get("consistency_band", ""),
                rows=_rows(m, ("nees_mean", "nees_in_bounds_fraction", "nees_window_in_bounds_fraction", "nis_mean",
                               "nis_in_bounds_fraction", "nis_window_in_bounds_fraction")),
                figures=[f for f in ("consistency.png",) if f in shown]),
        Section("Actuators", text="torque_at_limit_fraction: steps with a wheel's commanded torque at its limit, "
                                  "|u| >= u_max (1 - 1e-6), measured from the command; torque_clip_flag_fraction: "
                                  "steps the FSW raised FAULT_TORQUE_SAT.",
                rows=_rows(m, ("peak_wheel_momentum_Nms", "peak_torque_Nm", "torque_at_limit_fraction",
                               "torque_at_limit_fraction_per_wheel", "torque_clip_flag_fraction",
                               "wheel_power_mean_W", "wheel_power_max_W")),
                figures=[f for f in ("wheels.png", "body_rate.png") if f in shown]),
        Section("Modes, faults and FDIR events",
                text=f"{len(ev_rows)} event(s): every mode transition with its REASON_* code and every step where "
                     "fault flags were raised or cleared"
                     + (f" (the first {limit} shown)." if len(ev_rows) > limit else "."),
                rows=_rows(m, ("mode_transitions", "final_mode", "fault_steps")),
                table=(("t [s]", "kind", "what", "reason / cleared"), ev_rows[:limit]) if ev_rows else None,
                figures=[f for f in ("modes.png",) if f in shown]),
        Section("FSW configuration", text=_config_text(out_dir, m)),
    ]
    from . import pil  # pil builds its sections with this module's Section

    sections += pil.report_sections(out_dir)
    if compare_path.is_file():
        c = json.loads(compare_path.read_text())

        def tol(t: Any) -> str:
            return t if isinstance(t, str) else ", ".join(
                f"{k} {v:.1e}" for k, v in t.items() if isinstance(v, (int, float)))

        rows = [(name, o["max_abs"], o["max_rel"], tol(o["tolerance"]), o["first_exceed_step"])
                for name, o in c["outputs"].items()]
        sections.append(Section(f"Reference-model comparison: {c['verdict']}",
                                table=(("output", "max abs", "max rel", "tolerance", "first exceed"), rows)))
    listed = {f for s in sections for f in s.figures}
    extra = [f for f in figs if f not in listed]
    if extra:
        sections.append(Section("Other figures", figures=extra))
    return write_html(out_dir / "report.html", f"ADCS run: {m['scenario']} ({m['variant']}, {m['link']})",
                      sections, _kept_provenance(out_dir, m, build))


PROVENANCE = "provenance.json"


def _kept_provenance(out_dir: Path, m: dict[str, Any], build: Path | None) -> list[tuple[str, Any]]:
    """The run's provenance as first written (out_dir/provenance.json, right after the run), so that a report
    written again later (`adcs report`, `adcs compare`) keeps the revision and build the run had; taken anew
    when the folder holds another run (another run_id) or none."""
    path = out_dir / PROVENANCE
    if path.is_file():
        try:
            doc = json.loads(path.read_text())
            if doc.get("run_id") == m.get("run_id") and isinstance(doc.get("rows"), list):
                return [(str(k), v) for k, v in doc["rows"]]
        except (json.JSONDecodeError, ValueError, TypeError):
            pass  # unreadable: taken anew below
    rows = run_provenance(out_dir, m, build)
    rundir.write_atomic(path, json.dumps({"run_id": m.get("run_id"), "rows": rows}, indent=1) + "\n")
    return rows


def _run_events(out_dir: Path) -> list[analysis.Event]:
    from . import telemetry

    s = analysis.series(telemetry.read_log(out_dir / "run.lcmlog"), analysis.run_q_ref(out_dir))
    return analysis.events(s)
