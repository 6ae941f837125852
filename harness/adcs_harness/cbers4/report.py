"""report.html of ``adcs analyze cbers4``: printed vs as-published vs first-principles, plots, discrepancies."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..report import Section, write_html  # noqa: E402
from . import params  # noqa: E402

ANG = ["psi (precessao)", "theta (nutacao)", "phi (rotacao propria)"]


def _entry_table(doc: dict[str, Any], name: str) -> tuple[list[str], list[list[Any]]]:
    pub = doc["models"]["as_published"]["vs_printed"][name]
    fp = doc["models"]["first_principles"]["vs_printed"][name]
    rows = []
    for a, b in zip(pub, fp):
        if a["printed"] == "0" and a["computed"] == 0.0 and b["computed"] == 0.0:
            continue
        rows.append([f"{name}({a['i']},{a['j']})", a["printed"], a["computed"], "yes" if a["match"] else "NO",
                     b["computed"], "yes" if b["match"] else "no"])
    return (["entry", "printed [000]", "as-published", "matches", "first-principles", "matches"], rows)


def _fig_responses(out: Path, key: str, r: dict[str, np.ndarray], t: np.ndarray) -> str:
    fig, axs = plt.subplots(4, 1, figsize=(9, 11), sharex=True)
    styles = [("pub_nonlinear_scilab", "as-published nonlinear (Scilab diff_eq)", "C0", "-"),
              ("pub_linear_as_coded", "as-published linear as coded (a36 for a66)", "C0", ":"),
              ("pub_linear", "as-published linear (printed A, B)", "C0", "--"),
              ("fp_nonlinear", "first-principles nonlinear", "C3", "-"),
              ("fp_linear", "first-principles linear", "C3", "--"),
              ("quaternion", "quaternion / body rates (check)", "k", "none")]
    for k in range(4):
        ax = axs[k]
        for n, lab, c, ls in styles:
            y = r[n][:, k] if k < 3 else r[n][:, 0] + r[n][:, 2]
            if ls == "none":
                ax.plot(t[::10], y[::10], "k.", ms=4, label=lab)
            else:
                ax.plot(t, y, color=c, ls=ls, lw=1.3, label=lab)
        ax.set_ylabel((ANG + ["psi + phi"])[k] + " [rad]")
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=7, loc="best")
    axs[-1].set_xlabel("t [s]")
    inp = params.input_by_key(key)
    fig.suptitle(f"CBERS-4, input '{inp.label}' {('(' + inp.figure + ' of [000])') if inp.figure else ''}")
    fig.tight_layout()
    name = f"responses_{key}.png"
    fig.savefig(out / name, dpi=90)
    plt.close(fig)
    return name


def _fig_bode(out: Path, bd: dict[str, Any], i: int, j: int) -> str:
    f = bd["f_hz"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for k, c, lab in (("as_published", "C0", "as-published"), ("first_principles", "C3", "first-principles")):
        mag, ph = bd[k]
        a1.semilogx(f, mag[i, j], color=c, label=lab)
        a2.semilogx(f, ph[i, j], color=c)
    a1.set_ylabel("magnitude [dB]")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("f [Hz]")
    a1.legend(fontsize=8)
    for a in (a1, a2):
        a.grid(alpha=0.3, which="both")
    fig.suptitle(f"Bode {ANG[i].split()[0]} / T{'xyz'[j]} (Fig. {11 + 3 * i + j} of [000])")
    fig.tight_layout()
    name = f"bode_{i + 1}{j + 1}.png"
    fig.savefig(out / name, dpi=80)
    plt.close(fig)
    return name


def _fig_sim(out: Path, key: str, s: dict[str, np.ndarray]) -> str:
    fig, axs = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    t = s["t"]
    for n, lab, style in (("sim", "C++ sim (quaternion, RK4 1 ms)", "k."), ("fp", "first-principles nonlinear", "C3-"),
                          ("pub", "as-published nonlinear", "C0-")):
        y = s[n]
        if style == "k.":
            axs[0].plot(t[::5], (y[:, 0] + y[:, 2])[::5], style, ms=4, label=lab)
            axs[1].plot(t[::5], y[::5, 1], style, ms=4)
        else:
            axs[0].plot(t, y[:, 0] + y[:, 2], style, label=lab)
            axs[1].plot(t, y[:, 1], style)
    axs[0].set_ylabel("psi + phi [rad]")
    axs[1].set_ylabel("theta [rad]")
    axs[1].set_xlabel("t [s]")
    axs[0].legend(fontsize=8)
    for a in axs:
        a.grid(alpha=0.3)
    fig.suptitle(f"C++ sim vs models, input '{params.input_by_key(key).label}' (10 ms held)")
    fig.tight_layout()
    name = f"sim_{key}.png"
    fig.savefig(out / name, dpi=80)
    plt.close(fig)
    return name


def write_report(out: Path, doc: dict[str, Any], models: dict[str, Any], resp: dict[str, Any],
                 bd: dict[str, Any], sim: dict[str, Any] | None) -> Path:
    pub, fp = doc["models"]["as_published"], doc["models"]["first_principles"]
    secs: list[Section] = []
    secs.append(Section(
        "Scope",
        "Printed values are transcribed from [000] (data); every other number is computed by "
        "adcs_harness.cbers4. as-published = the thesis's own Mathematica code (App. B) for A, B and the "
        "linear analysis, its Scilab diff_eq (App. A) for the nonlinear responses; first-principles = sympy "
        "derivation from 5.37 and 5.38. Operating point [000 6.1]: psi = 0, theta = phi = 1e-3 rad, rates 0, "
        "h = 10 N m s, T = 0. Assumptions: Phi, Gamma with N = 10 terms as the text (the codes use 11, "
        "difference in checks); dt = 0.01 s; polynomial algebra in 50 digits, coefficients below 1e-30 "
        "relative set to 0."))
    summ = [[k, v["entries"], v["matching"], fp["vs_printed"]["summary"][k]["matching"]]
            for k, v in pub["vs_printed"]["summary"].items()]
    secs.append(Section("Agreement with the printed numbers (count of printed entries reproduced to the "
                        "printed digits)", table=(["item", "printed entries", "as-published", "first-principles"],
                                                  summ)))
    for name, ref in (("A", "6.2"), ("B", "6.3")):
        secs.append(Section(f"{name} [000 {ref}] (non-zero entries)", table=_entry_table(doc, name)))
    cp = [[f"s^{9 - k}", pr, a, b] for k, (pr, a, b) in
          enumerate(zip(doc["printed"]["charpoly_printed"], pub["charpoly"], fp["charpoly"]))]
    secs.append(Section("Characteristic polynomial [000 6.4]",
                        table=(["term", "printed", "as-published", "first-principles"], cp)))
    pr_poles = [f"{r['re']} {'+' if not r['im'].startswith('-') else ''}{r['im']}j x{r['multiplicity']}"
                for r in doc["printed"]["poles_table"]]
    npole = max(len(pub["poles"]), len(pr_poles))
    prow = [[k + 1, pr_poles[k] if k < len(pr_poles) else "",
             f"{pub['poles'][k][0]:.4g} {pub['poles'][k][1]:+.4g}j" if k < len(pub["poles"]) else "",
             f"{fp['poles'][k][0]:.4g} {fp['poles'][k][1]:+.4g}j" if k < len(fp["poles"]) else ""]
            for k in range(npole)]
    secs.append(Section("Poles [000 Table 4]", "Computed from the 50-digit characteristic polynomial "
                        "(numpy eig of the double A gives the same non-zero poles and ~1e-15 noise for the zeros).",
                        table=(["#", "printed", "as-published", "first-principles"], prow)))
    rt = [[f"s^{9 - k}", pr, a, b] for k, (pr, a, b) in
          enumerate(zip(doc["printed"]["routh_first_column_printed"], pub["routh_first_column"],
                        fp["routh_first_column"]))]
    secs.append(Section("Routh table, first column [000 Table 5]",
                        "Zero rows replaced by the derivative of the auxiliary polynomial. as-published: "
                        + "; ".join(pub["routh_notes"]) + ". first-principles: " + "; ".join(fp["routh_notes"]),
                        table=(["row", "printed", "as-published", "first-principles"], rt)))
    gro = []
    gfp = {f"{r['entry']}s{r['power']}": r for r in fp["vs_printed"]["G"]}
    for r in pub["vs_printed"]["G"]:
        f2 = gfp[f"{r['entry']}s{r['power']}"]
        gro.append([f"{r['entry']} s^{r['power']}", r["printed"] + (" (round-off)" if r["roundoff_term"] else ""),
                    r["computed"], "yes" if r["match"] else "NO", f2["computed"]])
    secs.append(Section("Transfer matrix numerators over P(s) [000 6.3 G_ij]",
                        "G_ij = output i (psi, theta, phi, dpsi, dtheta, dphi) / torque j; the full computed "
                        "numerators are in analysis.json (models.*.G_numerators).",
                        table=(["term", "printed", "as-published", "matches", "first-principles"], gro)))
    for name, ref in (("Phi", "6.8"), ("Gamma", "6.9")):
        secs.append(Section(f"{name} (dt = 0.01 s, 10 Taylor terms) [000 {ref}]", table=_entry_table(doc, name)))
    gb = [[f"GammaB({i + 1},{j + 1})", pub["GammaB"][i][j], fp["GammaB"][i][j]] for i in range(9) for j in range(3)
          if pub["GammaB"][i][j] != 0.0 or fp["GammaB"][i][j] != 0.0]
    secs.append(Section("Discrete input matrix Gamma B (not printed in [000])",
                        table=(["entry", "as-published", "first-principles"], gb)))
    ch = doc["checks"]
    secs.append(Section("Checks", rows=[
        ("Scilab closed-form a_ij, b_ij vs Mathematica Jacobian (max abs A, B)",
         ch["scilab_closed_form_vs_mathematica_jacobian_max_abs"]),
        ("Jacobian of Scilab diff_eq = Jacobian of Mathematica code", ch["scilab_nonlinear_jacobian_equals_mathematica"]),
        ("Taylor 11 terms (codes) vs 10 (text), max abs Phi, Gamma", ch["taylor_11_terms_vs_10_terms_max_abs"]),
        ("Taylor vs expm, as-published (max rel Phi, Gamma)", ch["taylor_vs_expm_max_rel"]["as_published"]),
        ("Taylor vs expm, first-principles", ch["taylor_vs_expm_max_rel"]["first_principles"]),
    ]))
    t = np.arange(int(round(params.T_FINAL / params.DT)) + 1) * params.DT
    figs = [_fig_responses(out, k, r, t) for k, r in resp.items()]
    rrows = []
    for k, s in doc["responses"].items():
        d = s["max_abs_diff_rad"]
        rrows.append([k, d["pub_linear_vs_pub_nonlinear"][3], d["fp_linear_vs_fp_nonlinear"][3],
                      d["pub_nonlinear_vs_fp_nonlinear"][3], d["fp_nonlinear_vs_quaternion"][3],
                      d["pub_linear_as_coded_vs_pub_linear"][3], s["min_theta_rad"]])
    secs.append(Section("Responses over 2 s, linear vs nonlinear [000 Figs 8-10]",
                        "Max |difference| of psi + phi [rad] (per-angle values in analysis.json). The thesis's "
                        "Figs 8-10 correspond to 'as-published nonlinear' and 'as-published linear as coded'.",
                        table=(["input", "pub lin vs nonlin", "fp lin vs nonlin", "pub vs fp nonlin",
                                "fp Euler vs quaternion", "a36 bug effect", "min theta"], rrows), figures=figs))
    bfig = [_fig_bode(out, bd, i, j) for i in range(3) for j in range(3)]
    dm = np.array(doc["bode_max_mag_diff_db"])
    secs.append(Section("Bode, 0.01-100 Hz [000 Figs 11-19] (python-control, from the state space)",
                        "Max |magnitude difference| as-published vs first-principles [dB], rows psi theta phi, "
                        "columns Tx Ty Tz: " + "; ".join(", ".join(f"{v:.3g}" for v in r) for r in dm),
                        figures=bfig))
    if sim:
        srows = []
        for k, v in sim["inputs"].items():
            d = v["max_abs_diff_rad"]
            srows.append([k, d["sim_vs_fp_nonlinear"][3], d["sim_vs_fp_nonlinear"][1], d["sim_vs_quaternion"][3],
                          d["sim_vs_pub_nonlinear"][3], d["sim_vs_pub_nonlinear"][1],
                          v["max_abs_diff_h_Nms"]["sim_vs_fp_nonlinear"]])
        secs.append(Section(
            "C++ sim (adcs_sim_openloop) vs both models",
            "Same inputs as torque tables held for 10 ms (models integrated with the same held input); scenario "
            "inertia I + J and h_thesis = h_sim - J w (see discrepancies). The sim integrates quaternion and body "
            "rates of the physical gyrostat: it agrees with the first-principles model to the RK4 (1 ms) error, "
            "and differs from the as-published model by the nutation-equation term.",
            table=(["input", "sim vs fp: psi+phi", "theta", "sim vs quaternion: psi+phi", "sim vs pub: psi+phi",
                    "theta", "h (fp) [N m s]"], srows),
            figures=[_fig_sim(out, k, s) for k, s in sim["series"].items()]))
    else:
        secs.append(Section("C++ sim", f"not run: {doc['sim'].get('error', '')}"))
    secs.append(Section("Discrepancies found (what, where, consequence)",
                        table=(["kind", "what", "where", "consequence"],
                               [[d["kind"], d["what"], d["where"], d["consequence"]] for d in doc["discrepancies"]])))
    return write_html(out / "report.html", "CBERS-4 thesis [000] reproduced: linearization, stability, "
                      "transfer matrix, Phi/Gamma, responses, Bode", secs)
