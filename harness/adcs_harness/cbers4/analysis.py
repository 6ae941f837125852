"""``run_analysis(out)``: both models at the operating point of [000 6.1], every number of [000 6.2-6.9,
Tables 4-5] computed and set beside its printed counterpart, responses, Bode, the C++ sim, discrepancies;
writes ``analysis.json`` (+ response CSVs) and ``report.html`` into `out`."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import sympy as sp

from .. import paths
from . import linear, model_first_principles, model_published, params, printed, responses
from .symbols import RhsFn, jacobians_hp, lambdify_rhs, to_numpy

MODEL_TITLES = {"as_published": "as-published (thesis code, App. B / A)",
                "first_principles": "first-principles (sympy from 5.37, 5.38)"}


@dataclass
class ModelResult:
    key: str
    f: sp.Matrix
    rhs: RhsFn
    A: np.ndarray
    B: np.ndarray
    charpoly: list[float]
    charpoly_raw: list[float]
    poles: np.ndarray
    eig: np.ndarray
    routh: linear.Routh
    G: np.ndarray  # [6, 3, 9] numerator coefficients, s^8 first, over charpoly
    Phi: np.ndarray
    Gamma: np.ndarray
    Phi_expm: np.ndarray
    Gamma_expm: np.ndarray
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def GammaB(self) -> np.ndarray:
        return self.Gamma @ self.B


def symbolic_model(key: str) -> sp.Matrix:
    if key == "as_published":
        return model_published.mathematica_rhs()
    if key == "first_principles":
        return model_first_principles.symbolic_rhs()
    raise ValueError(key)


def analyse_model(key: str, x0: np.ndarray = params.X0, u0: np.ndarray = params.U0) -> ModelResult:
    f = symbolic_model(key)
    jx, ju = jacobians_hp(f, x0, u0)
    A, B = to_numpy(jx), to_numpy(ju)
    lev = linear.leverrier(jx.tolist())
    raw = [float(c) for c in lev.charpoly]
    cp = linear.clean_poly(lev.charpoly)
    G = linear.transfer_numerators(lev, ju.tolist(), np.eye(9)[:6])
    gmax = float(np.abs(G).max())
    G = np.where(np.abs(G) <= 1e-30 * gmax, 0.0, G)
    Phi, Gamma = linear.taylor_phi_gamma(A, params.DT, params.N_TERMS)
    Pe, Ge = linear.expm_phi_gamma(A, params.DT)
    return ModelResult(key, f, lambdify_rhs(f), A, B, cp, raw, linear.poles_from_charpoly(cp),
                       np.linalg.eigvals(A), linear.routh(cp), G, Phi, Gamma, Pe, Ge)


# ----------------------------------------------------------------------------------------------- printed
def compare_matrix(name: str, computed: np.ndarray, table: list[list[str]]) -> list[dict[str, Any]]:
    """Every printed entry beside the computed one (1-based indices as in the thesis)."""
    rows = []
    for i, row in enumerate(table):
        for j, s in enumerate(row):
            v = float(computed[i, j])
            rows.append({"matrix": name, "i": i + 1, "j": j + 1, "printed": s, "computed": v,
                         "match": printed.matches(v, s)})
    return rows


def compare_G(G: np.ndarray) -> list[dict[str, Any]]:
    """Printed numerator terms vs computed. A printed term below 1e-12 (relative to 1) is Scilab round-off
    (ss2tf on floats); it is compared as 'round-off' (the exact coefficient is 0 or ~1e-50)."""
    out = []
    for name, terms in printed.G.items():
        i, j = int(name[1]) - 1, int(name[2]) - 1
        for p, s in terms.items():
            v = float(G[i, j, 8 - p])
            pv = printed.value(s)
            roundoff = abs(pv) < 1e-12
            out.append({"entry": name, "power": p, "printed": s, "computed": v, "roundoff_term": roundoff,
                        "match": (abs(v) < 1e-12) if roundoff else printed.matches(v, s)})
    return out


def printed_comparison(m: ModelResult) -> dict[str, Any]:
    cmp: dict[str, Any] = {
        "A": compare_matrix("A", m.A, printed.A),
        "B": compare_matrix("B", m.B, printed.B),
        "Phi": compare_matrix("Phi", m.Phi, printed.PHI),
        "Gamma": compare_matrix("Gamma", m.Gamma, printed.GAMMA),
        "charpoly": [{"power": 9 - k, "printed": s, "computed": m.charpoly[k], "match": printed.matches(m.charpoly[k], s)}
                     for k, s in enumerate(printed.CHARPOLY)],
        "routh_first_column": [{"row": f"s^{9 - k}", "printed": s, "computed": m.routh.first_column[k],
                                "match": printed.matches(m.routh.first_column[k], s)}
                               for k, s in enumerate(printed.ROUTH_FIRST_COLUMN)],
        "G": compare_G(m.G),
    }
    nz = sorted(m.poles, key=lambda z: (abs(z) == 0, z.real, z.imag))
    cmp["poles"] = [{"computed": [float(z.real), float(z.imag)]} for z in nz]
    cmp["summary"] = {k: {"entries": len(v), "matching": sum(1 for r in v if r["match"])}
                      for k, v in cmp.items() if isinstance(v, list) and v and "match" in v[0]}
    return cmp


# --------------------------------------------------------------------------------------------- responses
def response_set(models: dict[str, ModelResult], t: np.ndarray) -> dict[str, dict[str, np.ndarray]]:
    """Per input: series name -> [n, 9] states (quaternion run: [n, 6] angles + h)."""
    pub, fp = models["as_published"], models["first_principles"]
    scilab = lambdify_rhs(model_published.scilab_rhs())
    A_coded, B_coded = model_published.scilab_linear_as_coded()
    out: dict[str, dict[str, np.ndarray]] = {}
    for inp in params.INPUTS:
        bp = inp.breakpoints
        u = np.array([inp.torque(tk) for tk in t[:-1]])
        r = {
            "pub_nonlinear_scilab": responses.integrate(scilab, params.X0, inp.torque, t, bp),
            "pub_nonlinear_mathematica": responses.integrate(pub.rhs, params.X0, inp.torque, t, bp),
            "pub_linear": responses.integrate(responses.linear_rhs(pub.A, pub.B, params.X0), params.X0,
                                              inp.torque, t, bp),
            "pub_linear_as_coded": responses.integrate(responses.linear_rhs(A_coded, B_coded, params.X0),
                                                       params.X0, inp.torque, t, bp),
            "pub_discrete": linear.discrete_response(pub.Phi, pub.GammaB, params.X0, u),
            "fp_nonlinear": responses.integrate(fp.rhs, params.X0, inp.torque, t, bp),
            "fp_linear": responses.integrate(responses.linear_rhs(fp.A, fp.B, params.X0), params.X0,
                                             inp.torque, t, bp),
            "fp_discrete": linear.discrete_response(fp.Phi, fp.GammaB, params.X0, u),
            "quaternion": responses.euler_from_quat_run(params.X0, inp.torque, t, bp),
        }
        out[inp.key] = r
    return out


def response_summary(resp: dict[str, dict[str, np.ndarray]]) -> dict[str, Any]:
    s: dict[str, Any] = {}
    for key, r in resp.items():
        def ang(name: str) -> np.ndarray:
            return r[name][:, :3]

        s[key] = {
            "final_angles_rad": {n: [float(v) for v in ang(n)[-1]] for n in r},
            "max_abs_diff_rad": {
                "fp_nonlinear_vs_quaternion": _maxdiff(ang("fp_nonlinear"), ang("quaternion")),
                "fp_linear_vs_fp_nonlinear": _maxdiff(ang("fp_linear"), ang("fp_nonlinear")),
                "pub_linear_vs_pub_nonlinear": _maxdiff(ang("pub_linear"), ang("pub_nonlinear_scilab")),
                "pub_nonlinear_vs_fp_nonlinear": _maxdiff(ang("pub_nonlinear_scilab"), ang("fp_nonlinear")),
                "pub_linear_as_coded_vs_pub_linear": _maxdiff(ang("pub_linear_as_coded"), ang("pub_linear")),
                "pub_mathematica_vs_scilab_nonlinear": _maxdiff(ang("pub_nonlinear_mathematica"),
                                                                ang("pub_nonlinear_scilab")),
                "pub_discrete_vs_pub_linear": _maxdiff(ang("pub_discrete"), ang("pub_linear")),
                "fp_discrete_vs_fp_linear": _maxdiff(ang("fp_discrete"), ang("fp_linear")),
            },
            "min_theta_rad": float(r["quaternion"][:, 1].min()),
        }
    return s


def _maxdiff(a: np.ndarray, b: np.ndarray) -> list[float]:
    """max |a - b| per column [psi, theta, phi] plus that of psi + phi (well defined near theta = 0)."""
    d = np.abs(a - b).max(axis=0)
    dsum = float(np.abs((a[:, 0] + a[:, 2]) - (b[:, 0] + b[:, 2])).max())
    return [float(v) for v in d] + [dsum]


# ------------------------------------------------------------------------------------------------- sim
def sim_comparison(models: dict[str, ModelResult], out: Path, build: Path | None = None,
                   horizon: float = params.T_FINAL) -> dict[str, Any]:
    """The C++ sim vs both nonlinear models and the quaternion integration, same (10 ms held) inputs."""
    from . import simcompare

    res: dict[str, Any] = {"inputs": {}, "series": {}}
    scilab = lambdify_rhs(model_published.scilab_rhs())
    for inp in params.INPUTS:
        scen = simcompare.write_inputs(inp, out / "sim")
        sim = simcompare.run(scen, out / "sim" / f"truth_{inp.key}.csv", build)
        keep = sim["t"] <= horizon + 1e-9
        t = sim["t"][keep]
        held = responses.zoh(inp.torque, params.DT)
        bps = tuple(np.arange(1, int(round(horizon / params.DT))) * params.DT)
        fp = responses.integrate(models["first_principles"].rhs, params.X0, held, t, bps)
        pub = responses.integrate(scilab, params.X0, held, t, bps)
        quat = responses.euler_from_quat_run(params.X0, held, t, bps)
        e = sim["euler"][keep]
        h = sim["h_thesis"][keep]
        entry = {
            "scenario": scen.name,
            "max_abs_diff_rad": {"sim_vs_fp_nonlinear": _maxdiff(e, fp[:, :3]),
                                 "sim_vs_quaternion": _maxdiff(e, quat[:, :3]),
                                 "sim_vs_pub_nonlinear": _maxdiff(e, pub[:, :3])},
            "max_abs_diff_h_Nms": {"sim_vs_fp_nonlinear": float(np.abs(h - fp[:, 6:9]).max()),
                                   "sim_vs_pub_nonlinear": float(np.abs(h - pub[:, 6:9]).max())},
            "initial_euler_sim": [float(v) for v in e[0]],
        }
        if inp.key == "constant":
            scen2 = simcompare.write_inputs(inp, out / "sim", locked_inertia=False, tag="_inertia_as_committed")
            sim2 = simcompare.run(scen2, out / "sim" / "truth_constant_inertia_as_committed.csv", build)
            entry["inertia_as_committed_vs_fp_nonlinear"] = _maxdiff(sim2["euler"][keep], fp[:, :3])
        res["inputs"][inp.key] = entry
        res["series"][inp.key] = {"t": t, "sim": e, "fp": fp[:, :3], "pub": pub[:, :3]}
    return res


# ------------------------------------------------------------------------------------------------- bode
def bode_set(models: dict[str, ModelResult]) -> dict[str, Any]:
    f = np.logspace(np.log10(params.BODE_F_HZ[0]), np.log10(params.BODE_F_HZ[1]), 400)
    res: dict[str, Any] = {"f_hz": f}
    for k, m in models.items():
        res[k] = linear.bode(m.A, m.B, f)
    dmag = np.abs(res["as_published"][0] - res["first_principles"][0]).max(axis=-1)
    res["max_mag_diff_db"] = dmag
    return res


# ------------------------------------------------------------------------------------------- derivation
def model_difference() -> list[str]:
    """Rows where the Scilab nonlinear model (Figs 8-10) and the first-principles one differ, simplified."""
    pub = model_published.scilab_rhs()
    fp = model_first_principles.symbolic_rhs()
    rows = []
    for i, name in enumerate(params.STATE_NAMES):
        d = sp.nsimplify(sp.expand(fp[i] - pub[i]), tolerance=1e-12, rational=False)
        d = sp.simplify(d)
        if d != 0:
            rows.append(f"d{name}/dt: first_principles - as_published = {sp.sstr(sp.N(d, 6))}")
    return rows


def run_analysis(out: Path, with_sim: bool = True, build: Path | None = None,
                 progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Everything; writes out/analysis.json, out/responses_<input>.csv, out/report.html (+ PNGs)."""
    from . import discrepancies, report

    say = progress or (lambda _m: None)
    out.mkdir(parents=True, exist_ok=True)
    say("linearizing both models")
    models = {k: analyse_model(k) for k in MODEL_TITLES}
    cmp = {k: printed_comparison(m) for k, m in models.items()}
    A_sc, B_sc = model_published.scilab_linear_matrices()
    pub = models["as_published"]
    Phi11, Gam11 = model_published.mathematica_taylor(pub.A, params.DT, 10)
    checks = {
        "scilab_closed_form_vs_mathematica_jacobian_max_abs": [float(np.abs(A_sc - pub.A).max()),
                                                               float(np.abs(B_sc - pub.B).max())],
        "scilab_nonlinear_jacobian_equals_mathematica": bool(np.allclose(
            to_numpy(jacobians_hp(model_published.scilab_rhs(), params.X0, params.U0)[0]), pub.A,
            rtol=1e-12, atol=0)),
        "taylor_11_terms_vs_10_terms_max_abs": [float(np.abs(Phi11 - pub.Phi).max()),
                                                float(np.abs(Gam11 - pub.Gamma).max())],
        "taylor_vs_expm_max_rel": {k: [float(np.abs(m.Phi - m.Phi_expm).max() / np.abs(m.Phi_expm).max()),
                                       float(np.abs(m.Gamma - m.Gamma_expm).max() / np.abs(m.Gamma_expm).max())]
                                   for k, m in models.items()},
    }
    say("time responses")
    t = np.arange(int(round(params.T_FINAL / params.DT)) + 1) * params.DT
    resp = response_set(models, t)
    rsum = response_summary(resp)
    for key, r in resp.items():
        cols, data = ["t_s"], [t]
        for n, v in r.items():
            cols += [f"{n}_{c}" for c in ("psi", "theta", "phi")]
            data.append(v[:, :3].T)
        np.savetxt(out / f"responses_{key}.csv", np.vstack([t[None, :], *data[1:]]).T, delimiter=",",
                   header=",".join(cols), comments="", fmt="%.12e")
    say("Bode")
    bd = bode_set(models)
    sim: dict[str, Any] | None = None
    sim_error = ""
    if with_sim:
        say("C++ sim")
        try:
            sim = sim_comparison(models, out, build)
        except (paths.BuildNotFoundError, RuntimeError, OSError) as exc:  # no sim build: the report says why
            sim_error = str(exc)
    say("model difference (sympy)")
    diff_rows = model_difference()
    doc: dict[str, Any] = {
        "case": "CBERS-4 [000 6.1]",
        "operating_point": {"x": dict(zip(params.STATE_NAMES, map(float, params.X0))),
                            "u": dict(zip(params.INPUT_NAMES, map(float, params.U0)))},
        "parameters": {"Ix": params.IX, "Iy": params.IY, "Iz": params.IZ, "J": params.JW, "dt": params.DT,
                       "taylor_terms": params.N_TERMS, "bode_f_hz": list(params.BODE_F_HZ)},
        "models": {k: model_json(m, cmp[k]) for k, m in models.items()},
        "printed": printed.as_json(),
        "checks": checks,
        "responses": rsum,
        "bode_max_mag_diff_db": bd["max_mag_diff_db"].tolist(),
        "sim": {k: v for k, v in sim.items() if k != "series"} if sim else {"error": sim_error or "not run"},
        "model_difference": diff_rows,
    }
    doc["discrepancies"] = discrepancies.collect(doc, models)
    (out / "analysis.json").write_text(json.dumps(doc, indent=1, allow_nan=True))
    say("report")
    report.write_report(out, doc, models, resp, bd, sim)
    return doc


def model_json(m: ModelResult, cmp: dict[str, Any]) -> dict[str, Any]:
    return {
        "title": MODEL_TITLES[m.key],
        "A": m.A.tolist(), "B": m.B.tolist(),
        "charpoly": m.charpoly, "charpoly_unrounded": m.charpoly_raw,
        "poles": [[float(z.real), float(z.imag)] for z in m.poles],
        "eig_numpy": [[float(z.real), float(z.imag)] for z in m.eig],
        "routh_first_column": m.routh.first_column,
        "routh_table": m.routh.rows, "routh_notes": m.routh.notes, "routh_sign_changes": m.routh.sign_changes,
        "G_numerators": {f"G{i + 1}{j + 1}": m.G[i, j].tolist() for i in range(6) for j in range(3)},
        "G_note": "numerator coefficients s^8 ... s^0 over charpoly; outputs psi theta phi dpsi dtheta dphi",
        "Phi": m.Phi.tolist(), "Gamma": m.Gamma.tolist(), "GammaB": m.GammaB.tolist(),
        "Phi_expm": m.Phi_expm.tolist(), "Gamma_expm": m.Gamma_expm.tolist(),
        "vs_printed": cmp,
    }
