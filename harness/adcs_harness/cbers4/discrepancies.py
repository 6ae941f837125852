"""Every discrepancy found: printed typos, code lines that differ from the text, modelling differences;
each with where it is and its consequence (numbers in the consequences are computed, from `doc`)."""

from __future__ import annotations

from typing import Any

import numpy as np


def _g(v: float) -> str:
    return f"{v:.4g}"


def _poles_txt(p: list[list[float]]) -> str:
    nz = [z for z in p if z != [0.0, 0.0]]
    nzero = len(p) - len(nz)
    parts = [f"{_g(r)}{'+' if i >= 0 else '-'}{_g(abs(i))}j" for r, i in nz]
    return ", ".join(parts) + f" and 0 (x{nzero})"


def collect(doc: dict[str, Any], models: dict[str, Any]) -> list[dict[str, str]]:
    pub, fp = doc["models"]["as_published"], doc["models"]["first_principles"]
    A_p, A_f = np.array(pub["A"]), np.array(fp["A"])
    B_p, B_f = np.array(pub["B"]), np.array(fp["B"])
    out: list[dict[str, str]] = []

    def add(kind: str, what: str, where: str, consequence: str) -> None:
        out.append({"kind": kind, "what": what, "where": where, "consequence": consequence})

    rs = doc["responses"]
    cst = rs["constant"]["max_abs_diff_rad"]
    add("modelling",
        "Nutation equation: the T_x/delta_x term is -delta_x sin^2(phi)/(I_x cos(phi)) (= -sin(phi) tan(phi) "
        "delta_x/I_x) where inverting 5.37 (dtheta = w_x cos(phi) - w_y sin(phi)) gives +cos(phi) delta_x/I_x. "
        "Every other term of the thesis's ddpsi, ddtheta, ddphi follows from 5.37/5.38 (sympy: "
        + "; ".join(doc["model_difference"]) + ")",
        "[000 5.40] theta'' (T_x sin(phi) tan(phi) and h_y ... sin(phi) tan(phi) terms, h_z bracket), "
        "App. B line 17, App. A line 183; hence a54, a55, a56, b51 of 5.43",
        f"A row 5 and b51: a54 {_g(A_p[4, 3])} -> {_g(A_f[4, 3])}, a55 {_g(A_p[4, 4])} -> {_g(A_f[4, 4])}, "
        f"a56 {_g(A_p[4, 5])} -> {_g(A_f[4, 5])}, b51 {_g(B_p[4, 0])} -> {_g(B_f[4, 0])}. "
        f"P(s): s^8 coefficient {_g(pub['charpoly'][1])} -> {_g(fp['charpoly'][1])} (the rate block's trace "
        f"vanishes: the gyrostat linearized about rest is conservative), s^7 {_g(pub['charpoly'][2])} -> "
        f"{_g(fp['charpoly'][2])}. Poles {_poles_txt(pub['poles'])} -> {_poles_txt(fp['poles'])}: the "
        "printed damped pair (Table 4 'estavel') is an artefact, the physical nutation pair is undamped at "
        "sqrt(hx^2/(Iy Iz) + hy^2/(Ix Iz) + hz^2/(Ix Iy)). Transfer entries G_2j, G_5j (theta), Routh rows, "
        f"Phi/Gamma rows 5 and the nonlinear responses change: constant input, max |psi| difference "
        f"{_g(cst['pub_nonlinear_vs_fp_nonlinear'][0])} rad, |theta| {_g(cst['pub_nonlinear_vs_fp_nonlinear'][1])}"
        f" rad over 2 s (Figs 8-10 show the published nonlinear model).")
    add("code vs text",
        "Mathematica ddphi: '(1 - Cos phi)(Ix - Iy)/Iz w_x w_y' and no cos(phi)(Iz - Ix)/Iy w_x (...) term, where "
        "Scilab and 5.40 have -cos(phi)(Iz-Ix)/Iy w_x (dpsi cot(theta) cos(theta) + dphi cot(theta)) + "
        "(Ix-Iy)/Iz w_x w_y",
        "App. B line 18 vs App. A line 185 and [000 5.40] phi''",
        "Terms quadratic in the rates: no effect on A, B (Jacobians of both codes equal: "
        f"{doc['checks']['scilab_nonlinear_jacobian_equals_mathematica']}); the Mathematica nonlinear model is "
        "not used for figures (Mathematica vs Scilab nonlinear, constant input: max |dpsi| "
        f"{_g(cst['pub_mathematica_vs_scilab_nonlinear'][0])} rad).")
    add("code bug",
        "diff_eq_linear row 6 uses a36 (= 1) in place of a66",
        "App. A line 290 'a36*(dphi - dhip)'",
        f"The linear curves of Figs 8-10 integrate A with A(6,6) = 1 instead of {_g(A_p[5, 5])}: constant input, "
        f"max |psi| (as coded - as printed A) {_g(cst['pub_linear_as_coded_vs_pub_linear'][0])} rad, |phi| "
        f"{_g(cst['pub_linear_as_coded_vs_pub_linear'][2])} rad in 2 s. A, B, P, poles, G, Phi, Gamma are "
        "unaffected (they come from the Mathematica code).")
    add("code vs text",
        "Scilab transition step deltat = (t_final - t_inicial)/iteration = 0.002 s, and t = linspace(0, 2, 1000) "
        "spaces the outputs 2/999 s; the text and Mathematica use 0.01 s. The discrete solution x is computed "
        "but never plotted (y is overwritten each pass)",
        "App. A lines 15-17, 316-339 vs [000 6.4] and App. B line 54",
        "None on the printed Phi, Gamma (they match dt = 0.01 s); the Scilab discrete solution is not the one "
        "of 6.10 at 0.01 s. Here Phi, Gamma use 0.01 s.")
    tt = doc["checks"]["taylor_11_terms_vs_10_terms_max_abs"]
    add("code vs text",
        "Taylor series length: the text sums i = 0..N-1 with N = 10 (10 terms); both codes sum k = 0..10 "
        "(11 terms)",
        "[000 6.6, 6.7] vs App. B lines 56-60, App. A lines 322-325",
        f"Negligible: max |Phi_11 - Phi_10| {_g(tt[0])}, |Gamma_11 - Gamma_10| {_g(tt[1])}.")
    # printed typos, found by comparing every printed entry with the as-published computation
    for name in ("A", "B", "Phi", "Gamma", "charpoly", "routh_first_column"):
        for r in pub["vs_printed"][name]:
            if not r["match"]:
                where = {"A": "6.2", "B": "6.3", "Phi": "6.8", "Gamma": "6.9", "charpoly": "6.4",
                         "routh_first_column": "Table 5"}[name]
                idx = f"({r['i']},{r['j']})" if "i" in r else f"[{r.get('power', r.get('row'))}]"
                add("printed typo" if name in ("Phi", "Gamma", "A", "B") else "printed rounding",
                    f"{name}{idx} printed {r['printed']}, the thesis's own code gives {_g(r['computed'])}",
                    f"[000 {where}]",
                    _typo_consequence(name, r))
    for r in pub["vs_printed"]["G"]:
        if not r["match"]:
            add("printed typo", f"{r['entry']} coefficient of s^{r['power']} printed {r['printed']}, computed "
                f"{_g(r['computed'])}", "[000 6.3, G_ij]",
                "Sign/digit of the printed transfer entry only; the Bode diagrams (from the state space) "
                "are not affected.")
    nro = sum(1 for r in pub["vs_printed"]["G"] if r["roundoff_term"])
    add("printed round-off",
        f"{nro} printed numerator terms of size 1e-23..1e-15 (e.g. G11: 1.36e-15 s^8) are floating-point residue "
        "of Scilab's ss2tf; the exact numerators (50-digit Faddeev-LeVerrier) have 0 there",
        "[000 6.3 G_ij]", "None on the responses; they would make G_ij look like 8th-order numerators.")
    add("printed round-off",
        "Table 4 lists a pole -9.407e-18 and 6 zero poles: the rate block [a44..a66] is singular exactly "
        "(delta = h x w has rank 2), so 0 is a 7-fold pole; -9.4e-18 is Mathematica round-off on floats",
        "[000 Table 4]",
        "None on the conclusion (marginal stability); the zero is not 'estavel' (stable) as printed.")
    add("interpretation",
        "Routh table: P has zero trailing coefficients, rows s^6..s^0 are zero rows; the thesis replaced each by "
        "the derivative of the auxiliary polynomial of the row above (reproduced exactly). A zero row means roots "
        "symmetric about the origin (here s = 0 and, for the first-principles P = s^7 (s^2 + w^2), the "
        "imaginary pair), so 'no sign change' does not prove the absence of imaginary-axis roots",
        "[000 Table 5]",
        "First-principles: the s^8 row is already zero (P has no s^8 term); first column "
        + ", ".join(_g(v) for v in fp["routh_first_column"]) + "; no sign change, marginally stable.")
    add("modelling",
        "Operating point theta = 1e-3 rad is 1 mrad from the 3-1-3 singularity (det M = -sin(theta)): the "
        "csc(theta) ~ 1000 factors dominate A, and psi, phi individually swing by radians in 2 s while "
        "psi + phi (and the attitude) move by milliradians",
        "[000 6.1], Figs 8-10",
        "The linear model's validity region is tiny in psi and phi; comparisons here also use psi + phi and a "
        "quaternion integration (first-principles Euler model vs quaternion: max |d(psi+phi)| "
        f"{_g(cst['fp_nonlinear_vs_quaternion'][3])} rad, constant input).")
    add("modelling",
        "Wheel momentum and inertia: in 5.38 h is the rotor momentum relative to the body (dh = T - J dw) and "
        "I_x the body inertia without the rotors' axial inertia; the C++ sim's h is the rotor's inertial "
        "momentum and its scenario inertia the locked-rotor total",
        "[000 5.38] vs docs/sim.md",
        "Sim runs use inertia I + J and h_thesis = h_sim - J w; with the committed scenario's inertia (I) "
        "the constant-input attitude differs by "
        + (_g(doc["sim"]["inputs"]["constant"]["inertia_as_committed_vs_fp_nonlinear"][3])
           if "inputs" in doc["sim"] else "(sim not run)") + " rad in psi + phi.")
    add("transcription",
        "Listing artefacts: 'hip'/'dhip' for phip/dphip and 'dpsio' (line 116) vs 'dpsi0' (line 192)",
        "App. A lines 116, 192, 211-290", "Read as phip, dphip, dpsi0; no effect.")
    add("text typo",
        "5.39: 'dpsi ddtheta cos(theta) sin(phi)' for dpsi dtheta, 'h_y dpsi cos(theta) + dphi' without "
        "parentheses, 'dpsi (sin(theta) sin(phi) + dtheta cos(phi))'; 5.40: '(dpsi sin(theta) sin(phi) - "
        "dtheta cos(phi))' in theta'' (code: +), '- dtheta^2 sin(2 phi)' in dh_z (w_x w_y gives "
        "- dtheta^2 sin(2 phi)/2)",
        "[000 5.39, 5.40]", "Text only: the code has the correct expressions (w_x w_y etc.); no number changes.")
    return out


def _typo_consequence(name: str, r: dict[str, Any]) -> str:
    if name in ("Phi", "Gamma"):
        return ("Printed matrix only (a step x_i = Phi x_(i-1) + Gamma B u_(i-1) taken with the printed "
                "value would be wrong); the code's matrix is right.")
    if name in ("charpoly", "routh_first_column"):
        return "Rounding of the printed value; no consequence."
    return "Printed matrix only."
