"""CBERS-4 [000]: as-published model vs the printed numbers, first-principles model vs its own nonlinear
equations and a quaternion integration, Taylor Phi/Gamma vs the matrix exponential, analysis.json."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from adcs_harness.cbers4 import analysis, attitude, linear, model_published, params, printed, responses

pytestmark = pytest.mark.req("HAR-05")


@pytest.fixture(scope="module")
def pub() -> analysis.ModelResult:
    return analysis.analyse_model("as_published")


@pytest.fixture(scope="module")
def fp() -> analysis.ModelResult:
    return analysis.analyse_model("first_principles")


def test_printed_digit_matching_is_strict() -> None:
    assert printed.matches(1.0462, "1.05") and printed.matches(-6.9036e-4, "-6.90e-4")
    assert not printed.matches(1.0449, "1.05") and not printed.matches(-6.906e-4, "-6.90e-4")
    assert printed.matches(0.0, "0") and not printed.matches(1e-30, "0")
    assert printed.sig_digits("4.98258e-5") == 6 and printed.sig_digits("0.01") == 1


@pytest.mark.parametrize("name", ["A", "B"])
def test_as_published_reproduces_printed_A_B(pub: analysis.ModelResult, name: str) -> None:
    table = printed.A if name == "A" else printed.B
    m = pub.A if name == "A" else pub.B
    bad = [(i + 1, j + 1, s, m[i, j]) for i, row in enumerate(table) for j, s in enumerate(row)
           if not printed.matches(float(m[i, j]), s)]
    assert bad == [], f"[000 {'6.2' if name == 'A' else '6.3'}] entries not reproduced: {bad}"


def test_scilab_closed_form_equals_mathematica_jacobian(pub: analysis.ModelResult) -> None:
    A, B = model_published.scilab_linear_matrices()
    np.testing.assert_allclose(A, pub.A, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(B, pub.B, rtol=1e-12, atol=1e-18)


def test_as_published_charpoly_poles_routh(pub: analysis.ModelResult) -> None:
    assert all(printed.matches(c, s) for c, s in zip(pub.charpoly, printed.CHARPOLY)), pub.charpoly
    nz = sorted((z for z in pub.poles if z != 0), key=lambda z: z.imag)
    assert len(nz) == 2 and sum(1 for z in pub.poles if z == 0) == 7
    assert printed.matches(nz[1].real, "-5.081e-7") and printed.matches(nz[1].imag, "2.036e-3")
    assert all(printed.matches(c, s) for c, s in zip(pub.routh.first_column, printed.ROUTH_FIRST_COLUMN))
    assert pub.routh.sign_changes == 0


def test_first_principles_differs_where_the_thesis_does(pub: analysis.ModelResult, fp: analysis.ModelResult) -> None:
    """Only row 5 (theta'') of A and b51 differ; the physical nutation pair is undamped."""
    diff = np.argwhere(~np.isclose(pub.A, fp.A, rtol=1e-9, atol=0))
    assert {tuple(d) for d in diff} == {(4, 3), (4, 4), (4, 5)}
    assert {tuple(d) for d in np.argwhere(~np.isclose(pub.B, fp.B, rtol=1e-9, atol=0))} == {(4, 0)}
    h = params.X0[6:9]
    I = np.array([params.IX, params.IY, params.IZ])
    wn = np.sqrt(h[0] ** 2 / (I[1] * I[2]) + h[1] ** 2 / (I[0] * I[2]) + h[2] ** 2 / (I[0] * I[1]))
    nz = [z for z in fp.poles if z != 0]
    assert len(nz) == 2
    for z in nz:
        assert abs(z.real) < 1e-15 and abs(abs(z.imag) - wn) < 1e-12 * wn


def _fd_jacobian(rhs, x0: np.ndarray, u0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """4th-order central differences (Richardson), step 1e-3 of the coordinate (>= 1e-6)."""
    def col(fun, v: np.ndarray, k: int) -> np.ndarray:
        h = 1e-3 * max(abs(v[k]), 1e-3)

        def at(d: float) -> np.ndarray:
            w = v.copy()
            w[k] += d
            return fun(w)

        return (8 * (at(h) - at(-h)) - (at(2 * h) - at(-2 * h))) / (12 * h)

    A = np.column_stack([col(lambda x: rhs(x, u0), x0.copy(), k) for k in range(9)])
    B = np.column_stack([col(lambda u: rhs(x0, u), u0.copy(), k) for k in range(3)])
    return A, B


@pytest.mark.parametrize("point", ["thesis", "generic"])
def test_first_principles_linearization_matches_finite_differences(fp: analysis.ModelResult, point: str) -> None:
    if point == "thesis":
        x0, u0, A, B = params.X0, params.U0, fp.A, fp.B
    else:  # a generic point (non-zero rates, torques, angles) exercises every term of the rhs
        x0 = np.array([0.3, 0.7, -0.4, 0.02, -0.01, 0.03, 12.0, -8.0, 5.0])
        u0 = np.array([1.0, -2.0, 0.5])
        jx, ju = analysis.jacobians_hp(fp.f, x0, u0)
        A, B = analysis.to_numpy(jx), analysis.to_numpy(ju)
    Afd, Bfd = _fd_jacobian(fp.rhs, x0, u0)
    for an, nu in ((A, Afd), (B, Bfd)):
        scale = np.abs(an).max(axis=1, keepdims=True)  # per-row scale for entries that are ~0
        err = np.abs(nu - an)
        assert np.all(err <= 1e-6 * np.maximum(np.abs(an), 1e-6 * scale) + 1e-300), err.max()


def test_first_principles_euler_model_matches_quaternion_integration(fp: analysis.ModelResult) -> None:
    t = np.arange(51) * 0.01
    inp = params.input_by_key("impulse")
    e = responses.integrate(fp.rhs, params.X0, inp.torque, t, inp.breakpoints)
    q = responses.euler_from_quat_run(params.X0, inp.torque, t, inp.breakpoints)
    assert np.abs(e[:, 1] - q[:, 1]).max() < 1e-11
    assert np.abs((e[:, 0] + e[:, 2]) - (q[:, 0] + q[:, 2])).max() < 1e-10
    assert np.abs(e[:, 6:9] - q[:, 3:6]).max() < 1e-9
    # the as-published nonlinear model (Scilab diff_eq) does not: the nutation term
    pub = analysis.lambdify_rhs(model_published.scilab_rhs())
    p = responses.integrate(pub, params.X0, inp.torque, t, inp.breakpoints)
    assert np.abs(p[:, 1] - q[:, 1]).max() > 1e-5


def test_quaternion_euler_roundtrip() -> None:
    for ang in ([0.0, 1e-3, 1e-3], [0.4, 1.2, -2.0], [-2.5, 0.05, 3.0]):
        A = attitude.euler313_matrix(*ang)
        q = attitude.matrix_to_quat(A)
        np.testing.assert_allclose(attitude.attitude_matrix(q), A, atol=1e-14)
        np.testing.assert_allclose(attitude.euler313_from_matrix(A), ang, atol=1e-9)


@pytest.mark.parametrize("key", ["as_published", "first_principles"])
def test_taylor_phi_gamma_agree_with_expm(pub: analysis.ModelResult, fp: analysis.ModelResult, key: str) -> None:
    m = pub if key == "as_published" else fp
    P, G = linear.taylor_phi_gamma(m.A, params.DT, params.N_TERMS)
    Pe, Ge = linear.expm_phi_gamma(m.A, params.DT)
    np.testing.assert_allclose(P, Pe, rtol=0, atol=1e-14 * np.abs(Pe).max())
    np.testing.assert_allclose(G, Ge, rtol=0, atol=1e-14 * np.abs(Ge).max())
    # a larger step and a short series must visibly disagree (the comparison can fail)
    P2, _ = linear.taylor_phi_gamma(m.A, 1.0, 2)
    Pe2, _ = linear.expm_phi_gamma(m.A, 1.0)
    assert np.abs(P2 - Pe2).max() > 1e-3


def test_analysis_json_complete(tmp_path: Path) -> None:
    analysis.run_analysis(tmp_path, with_sim=False)
    doc = json.loads((tmp_path / "analysis.json").read_text())
    for key in ("as_published", "first_principles"):
        m = doc["models"][key]
        assert np.array(m["A"]).shape == (9, 9) and np.array(m["B"]).shape == (9, 3)
        assert len(m["charpoly"]) == 10 and m["charpoly"][0] == 1.0
        assert len(m["poles"]) == 9 and all(len(p) == 2 for p in m["poles"])
        for k in ("Phi", "Gamma"):
            assert np.array(m[k]).shape == (9, 9) and np.all(np.isfinite(m[k]))
        assert np.array(m["GammaB"]).shape == (9, 3)
        assert len(m["routh_first_column"]) == 10
        assert set(m["G_numerators"]) == {f"G{i}{j}" for i in range(1, 7) for j in range(1, 4)}
    for k in ("A", "B", "charpoly", "poles", "routh_first_column", "Phi", "Gamma", "G"):
        assert k in doc["printed"]
    assert len(doc["discrepancies"]) >= 10
    assert all(set(d) >= {"what", "where", "consequence"} and d["consequence"] for d in doc["discrepancies"])
    assert any("a36" in d["what"] for d in doc["discrepancies"])
    assert set(doc["responses"]) == {i.key for i in params.INPUTS}
    html = (tmp_path / "report.html").read_text()
    assert "Discrepancies" in html and "bode_11.png" in html and (tmp_path / "bode_33.png").is_file()
