"""report.html of ``adcs seeds``: the printed and reproduced numbers side by side, a sentence per difference."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .. import report
from . import cases as C
from . import runs

GROUPS = [
    ("T4.1", "[001 Table 4.1] first PD simulation: 90 deg pitch, kp = 1, kd = 1..10"),
    ("T4.2", "[001 Table 4.2] second PD simulation: 2 deg/s pitch rate"),
    ("T4.3", "[001 Table 4.3] third PD simulation: 90 deg + 2 deg/s pitch"),
    ("T4.4", "[001 Table 4.4] fourth PD simulation: 45 deg + 2 deg/s on every axis"),
    ("S4.1.5", "[001 4.1] fifth PD simulation: kp sweep with kd = 2.5 kp"),
    ("T4.5", "[001 Table 4.5] sixth PD simulation: 180 deg + 2 deg/s pitch"),
    ("S4.2", "[001 4.2] EKF vs raw star-tracker measurements"),
    ("S4.3:nominal", "[001 4.3] robust controllers, first (nominal) simulation"),
    ("S4.3:perturbed", "[001 4.3] robust controllers, second (perturbed) simulation: power and steady error"),
    ("S4.4", "[001 4.4] underactuated control (z wheel failed): settling times"),
    ("S4.3:synthesis", "[001 3.3.2, 4.3, 4.4] gain synthesis: gains found vs printed"),
]


def _group(rid: str) -> str:
    parts = rid.split(":")
    if parts[1] == "S4.3":
        if parts[2] == "synthesis":
            return "S4.3:synthesis"
        if parts[2] in ("nominal",):
            return "S4.3:nominal"
        return "S4.3:perturbed"
    return parts[1]


def _fmt(v: Any) -> Any:
    if v is None:
        return "—"
    return v


def _plot_settling(doc: dict[str, Any], out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    for grp in ("T4.1", "T4.2", "T4.3", "T4.4"):
        pts: dict[str, list[tuple[float, Any, Any]]] = {}
        for r in doc["rows"]:
            stem, _, hyp = r["id"].partition("|")
            if stem.startswith(f"001:{grp}:kd=") and stem.endswith(":settling_s"):
                kd = float(stem.split(":")[2].split("=")[1])
                pts.setdefault(hyp, []).append((kd, r["printed"], r["reproduced"]))
        if not pts.get(""):
            continue
        fig, ax = plt.subplots(figsize=(6, 3.2))
        base = sorted(pts[""])
        ax.plot([p[0] for p in base], [p[1] for p in base], "o-", label="printed [001]")
        for hyp, style, lab in (("", "s--", "reproduced, star tracker 10 ms"),
                                ("st2hz", "^:", "reproduced, 2 Hz held, noise-free"),
                                ("st2hz_noise", "v:", "reproduced, 2 Hz held, noise (seed mean)")):
            pp = sorted(pts.get(hyp, []))
            if pp:
                ax.plot([p[0] for p in pp], [np.nan if p[2] is None else p[2] for p in pp], style, label=lab)
        ax.set_xlabel("kd")
        ax.set_ylabel("settling time [s]")
        ax.set_title(f"[001 {grp.replace('T', 'Table ')}]")
        ax.legend(fontsize=7)
        fig.tight_layout()
        n = f"seeds_{grp.replace('.', '_')}.png"
        fig.savefig(out / n, dpi=90)
        plt.close(fig)
        names.append(n)
    return names


def _plot_series(S: dict[str, runs.Series], keys: list[tuple[str, str]], what: str, out: Path, name: str,
                 title: str, t_range: tuple[float, float] | None = None) -> str | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    have = [(k, lab) for k, lab in keys if k in S]
    if not have:
        return None
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for k, lab in have:
        s = S[k]
        sel = np.ones_like(s.t, dtype=bool) if t_range is None else (s.t >= t_range[0]) & (s.t <= t_range[1])
        y = s.qe[:, 3] if what == "q4" else s.angle_deg
        ax.plot(s.t[sel], y[sel], lw=0.8, label=lab)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("q4 (true error)" if what == "q4" else "error angle [deg]")
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / name, dpi=90)
    plt.close(fig)
    return name


LIMIT_CYCLE_KEYS = [("T4.2:kd=3|st2hz", "kd = 3"), ("S2HZ:sweep:kd=4.1", "kd = 4.1"), ("T4.2:kd=5|st2hz", "kd = 5"),
                    ("T4.2:kd=7|st2hz", "kd = 7"), ("T4.2:kd=10|st2hz", "kd = 10")]
LIMIT_CYCLE_KEYS_REDUCED = [("T4.1:kd=1|st2hz", "kd = 1"), ("T4.1:kd=5|st2hz", "kd = 5"),
                            ("T4.1:kd=10|st2hz", "kd = 10")]


def plot_limit_cycle(S: dict[str, runs.Series], out: Path, name: str = "seeds_st2hz_limit_cycle.png") -> str | None:
    """Pitch error vs time of noise-free 2 Hz runs: the transient and the last 5 s (the steady limit cycle)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = [k for k in LIMIT_CYCLE_KEYS if k[0] in S] or [k for k in LIMIT_CYCLE_KEYS_REDUCED if k[0] in S]
    if not keys:
        return None
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(10, 3.6))
    for k, lab in keys:
        s = S[k]
        pitch = s.axes_deg[:, 1]
        sel = s.t <= 60.0
        a0.plot(s.t[sel], pitch[sel], lw=0.8, label=lab)
        sel = s.t >= float(s.t[-1]) - 5.0
        a1.plot(s.t[sel], pitch[sel], lw=0.8, label=lab)
    for a, ttl in ((a0, "transient"), (a1, "last 5 s: steady limit cycle above kd = 4")):
        a.set_xlabel("t [s]")
        a.set_ylabel("pitch error 2 q_e,2 q_e,4 [deg]")
        a.set_title(ttl, fontsize=9)
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle("star tracker 2 Hz, sample held, PD kp = 1, noise-free (Table 4.2 start: 2 deg/s pitch)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(out / name, dpi=90)
    plt.close(fig)
    return name


def hypothesis_section(doc: dict[str, Any], S: dict[str, runs.Series], out: Path) -> report.Section:
    """Agreement counts per hypothesis and table (computed from the rows), the verdict, the stability sweep."""
    ag = doc["agreement"]
    lab = doc["hypotheses"]["labels"]
    head = ["table"] + [f"{lab[h]}: agree / printed rows" for h in lab]
    tabs = sorted({t for d in ag["per_table"].values() for t in d if t != "total"})
    trows = []
    for t in tabs + ["total"]:
        row: list[Any] = [t]
        for h in lab:
            v = ag["per_table"].get(h, {}).get(t)
            row.append("—" if v is None else f"{v['agree']} / {v['rows']}")
        trows.append(row)
    for t, d in ag["common"].items():
        trows.append([f"{t}, common rows"] + [("—" if h not in d else f"{d[h]['agree']} / {d[h]['rows']}")
                                             for h in lab])
    sa = doc["sampled_analysis"]
    sweep = "; ".join(f"kd {p['kd']:g}: {'decays' if p['decays'] else 'does not decay'} (ratio "
                      f"{_md(p['growth_ratio_last_100s'])}, |z| {p['spectral_radius']:.4g}, amplitude "
                      f"{p['pitch_amplitude_last_100s_deg']:.3g} deg)" for p in sa.get("sweep", []))
    figs = [n for n in (plot_limit_cycle(S, out),) if n]
    return report.Section(
        "Hypotheses: 10 ms vs 2 Hz held star-tracker samples; 2 % vs 1e-4 q4 criterion",
        text=(doc["hypotheses"]["verdict"] + " Agreement counts below are computed from the rows of this report "
              "(rows with a printed value and a verdict; 'common rows' = the row stems every hypothesis of the "
              f"table has). Noise ensemble: {doc['hypotheses']['n_seeds_st2hz_noise']} seeds. Simulated sweep "
              f"(noise-free, 0 deg + 2 deg/s pitch, ratio = max |pitch| over the last 100 s / the 100 s before): "
              f"{sweep}."),
        table=(head, trows), figures=figs)


def markdown_results(doc: dict[str, Any]) -> str:
    """The results table of docs/seeds.md, generated from seeds.json."""
    ag = doc["agreement"]["per_table"]
    lab = doc["hypotheses"]["labels"]
    per = _per_hyp(doc)
    n_agree = sum(a for a, _ in per.values())
    n_rows = sum(n for _, n in per.values())
    out = [f"Agreement rule: value rows agree within {100 * doc['agree_tolerance']:.0f} %; bounds and claims as "
           f"stated; a printed row with nothing reproduced (a run that does not settle) counts as a miss. "
           f"{n_agree} of {n_rows} printed rows agree (" +
           ", ".join(f"{_esc(lab[h])}: {a} of {n}" for h, (a, n) in per.items()) +
           "); the rest are explained.", "",
           "Printed rows reproduced within tolerance, per hypothesis (computed by `adcs seeds`):", "",
           "| table | " + " | ".join(_esc(lab[h]) for h in lab) + " |", "|---|" + "---|" * len(lab)]
    tabs = sorted({t for d in ag.values() for t in d if t != "total"})
    for t in tabs + ["total"]:
        cells = [("—" if ag.get(h, {}).get(t) is None else f"{ag[h][t]['agree']} / {ag[h][t]['rows']}") for h in lab]
        out.append(f"| {t} | " + " | ".join(cells) + " |")
    for t, d in doc["agreement"]["common"].items():
        cells = [("—" if h not in d else f"{d[h]['agree']} / {d[h]['rows']}") for h in lab]
        out.append(f"| {t}, rows every hypothesis has | " + " | ".join(cells) + " |")
    out += ["", _esc(doc["hypotheses"]["verdict"]), "",
            "| id | printed | reproduced | ratio | agrees | difference explained |", "|---|---|---|---|---|---|"]
    for r in doc["rows"]:
        out.append(f"| `{_esc(r['id'])}` | {_md(r['printed'])} | {_md(r['reproduced'])} | {_md(r['ratio'])} | "
                   f"{_md(r['agrees'])} | {_esc(r['explanation'])} |")
    return "\n".join(out) + "\n"


def _per_hyp(doc: dict[str, Any]) -> dict[str, tuple[int, int]]:
    """Printed rows and how many agree, per hypothesis, over every table (the counting rule of
    hypotheses.agreement_counts)."""
    from .hypotheses import hypothesis_of

    out: dict[str, tuple[int, int]] = {}
    for r in doc["rows"]:
        if r["printed"] is None or (r["agrees"] is None and r["reproduced"] is not None):
            continue
        a, n = out.get(hypothesis_of(r["id"]), (0, 0))
        out[hypothesis_of(r["id"])] = (a + int(bool(r["agrees"])), n + 1)
    return out


def _esc(text: str) -> str:
    """A Markdown table cell: '|' escaped so it does not split the cell."""
    return text.replace("|", "\\|")


def _md(v: Any) -> str:
    if v is None:
        return "None"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def write(out: Path, doc: dict[str, Any], cs: dict[str, C.Case], S: dict[str, runs.Series],
          syn: dict[str, Any] | None) -> Path:
    rows = doc["rows"]
    rt = doc["runtime_s"]
    secs = [report.Section("Run", rows=[
        ("source", doc["source"]), ("reduced set", doc["reduced"]), ("build (relative to this folder)", doc["build"]),
        ("cases run", doc["runs"]["cases"]), ("runs executed / reused from cache",
                                               f"{doc['runs']['ran']} / {doc['runs']['reused']}"),
        ("parallel jobs", doc["runs"]["jobs"]),
        ("wall time total / runs / synthesis [s]", f"{rt['total']:.1f} / {rt['runs']:.1f} / {rt['synthesis']:.1f}"),
        ("raw-measurement estimator", f"{doc['raw_estimator']}: {doc['raw_estimator_note']}"),
        ("agreement rule", f"value rows agree within {100 * doc['agree_tolerance']:.0f} %; bounds and claims "
                           "as stated; 'approx' rows are the thesis's 'about' figures"),
    ], text="Printed values are transcribed from the thesis (data); every reproduced value is computed from the "
            "runs of this report. Scenarios of every run: scenarios/ next to this report.")]
    figs = _plot_settling(doc, out)
    if "agreement" in doc:
        secs.append(hypothesis_section(doc, S, out))
        (out / "results_table.md").write_text(markdown_results(doc))
    for grp, title in GROUPS:
        sel = [r for r in rows if _group(r["id"]) == grp]
        if not sel:
            continue
        table = (["id", "printed", "reproduced", "unit", "ratio", "kind", "agrees", "difference explained"],
                 [[r["id"], _fmt(r["printed"]), _fmt(r["reproduced"]), r["unit"], _fmt(r["ratio"]), r["kind"],
                   _fmt(r["agrees"]), r["explanation"]] for r in sel])
        ass = sorted({a.strip() for r in sel for a in r["assumption"].split(";")})
        f = [n for n in figs if n == f"seeds_{grp.replace('.', '_')}.png"]
        if grp == "S4.4":
            for n in (_plot_series(S, [("S4.4:sim1:horri_palmer", "Horri-Palmer, sim 1"),
                                       ("S4.4:sim1:cnbq", "CNBQ, sim 1"),
                                       ("S4.4:sim2:horri_palmer", "Horri-Palmer, sim 2 (noisy)"),
                                       ("S4.4:sim2:cnbq", "CNBQ, sim 2 (noisy)"),
                                       ("S4.4:sim3:hybrid", "hybrid, sim 3 (noisy)")], "q4", out, "seeds_S4_4_q4.png",
                                   "q4 of the true error (cf. [001 Figs 4.15, 4.18, 4.19])", (0.0, 200.0)),):
                if n:
                    f.append(n)
        if grp == "S4.2":
            n = _plot_series(S, [("S4.2:raw", "raw measurements"), ("S4.2:ekf", "EKF")], "angle", out,
                             "seeds_S4_2.png", "steady-state error angle (cf. [001 Fig 4.2])", (200.0, 1000.0))
            if n:
                f.append(n)
        secs.append(report.Section(title, text="Assumptions: " + " | ".join(ass), table=table, figures=f))
    if syn is not None:
        chk = syn["printed_check"]
        pd, pid = chk["robust_pd"], chk["robust_pid"]
        text = (
            "LMI check of the printed gains. PD-type [001 4.3]: b1, gamma, sigma_eta, sigma_omega are not printed. "
            f"The b1-free conditions (3.13) and 2 kp2 I > Kp1 > kp2 I hold (min eigenvalues "
            f"{', '.join(f'{k} {v:.4g}' for k, v in pd['b1_independent'].items())}); F > 0 and R > 0 hold for b1 in "
            f"{_fmt(pd['b1_feasible_range'])} (scanned 1e-3..1e3); the last condition of (3.15) then holds for "
            f"gamma >= {_fmt(pd['gamma_min_sigma0'])} with sigmas -> 0, and gamma >= "
            f"{_fmt(pd['gamma_min_sigma_lambda0'])} with the sigmas of lambda(0) (sigma_eta = 3, sigma_omega = 1). "
            f"PID-type [001 4.4]: gamma and the sigmas are not printed; with the printed b1, b2, k_i every other "
            f"condition of (3.13), (3.21), (3.22) holds: {pid['all_but_last_satisfied']}; the last holds for "
            f"gamma >= {pid['gamma_min_sigma0']:.4g} (sigmas -> 0) or {pid['gamma_min_sigma_lambda0']:.4g} "
            "(sigmas of lambda(0)). So the printed gains are consistent with the LMIs; which gamma the thesis "
            "reached cannot be checked.")
        trows = []
        for law, ch in syn["chains"].items():
            trows.append([law, ch["lambda0_feasible"], _fmt(ch["lambda0_iae"]), _fmt(ch["best_iae"]),
                          ", ".join(f"{x:.4g}" for x in (ch["best_lambda"] or [])), ch["runs"]["ran"],
                          ch["runs"]["reused"], ch.get("best_check", {}).get("all")])
        secs.append(report.Section(
            "Gain synthesis: simulated annealing [001 3.3.2.4, Table 4.6]", text=text,
            table=(["law", "lambda(0) feasible", "IAE at lambda(0)", "best IAE", "best (b1, b2, gamma, s_eta, s_w)",
                    "runs", "reused", "found gains satisfy LMIs"], trows),
            figures=["synthesis_convergence.png"]))
    path = report.write_html(out / "report.html", "adcs seeds: [001] chapter 4 reproduced", secs)
    return path

