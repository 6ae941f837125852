"""adcs seeds ([001] chapter 4 reproduction) and the robust gain synthesis: a reduced run end to end.

Tolerances (stated): T4.1 kd = 5 settling within 30 % of the printed 24.17 s; underactuated settling within
25 % of the printed "about 105 s" / "about 80 s" and CNBQ faster than Horri-Palmer; the printed gains pass
the LMI conditions that do not need the omitted values.
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from adcs_harness.paths import BuildNotFoundError, build_dir, repo_root
from adcs_harness.seeds import runs, scenario_io
from adcs_harness.synthesis import anneal, lmi

pytestmark = pytest.mark.req("HAR-04")


def _build() -> Path:
    try:
        b = build_dir()
    except BuildNotFoundError as exc:
        pytest.fail(str(exc))
    if not (b / "sim" / "adcs_sim_node_f64").is_file():
        pytest.fail(f"no sim node in {b}: build target adcs_sim_node_f64")
    return b


@pytest.fixture(scope="module")
def reduced(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    from adcs_harness.seeds.core import run

    out = tmp_path_factory.mktemp("seeds")
    doc = run(out, jobs=2, reduced=True, build=_build(), progress=False)
    return out, doc


def _row(doc: dict, rid: str) -> dict:
    hits = [r for r in doc["rows"] if r["id"] == rid]
    assert len(hits) == 1, f"row {rid} missing or repeated"
    return hits[0]


def test_structure(reduced: tuple[Path, dict]) -> None:
    out, doc = reduced
    on_disk = json.loads((out / "seeds.json").read_text())
    ids = [r["id"] for r in doc["rows"]]
    assert [r["id"] for r in on_disk["rows"]] == ids
    assert len(ids) == len(set(ids))
    for r in on_disk["rows"]:
        assert set(r) >= {"id", "printed", "reproduced", "unit", "settings", "assumption", "ratio"}
        assert r["id"].startswith("001:")
        assert r["assumption"], r["id"]
        if isinstance(r["printed"], float) and isinstance(r["reproduced"], float):
            assert r["ratio"] == pytest.approx(r["reproduced"] / r["printed"])
    for f in ("report.html", "synthesis.json", "synthesis_convergence.png"):
        assert (out / f).is_file(), f
    html = (out / "report.html").read_text()
    assert "001:T4.1:kd=5:settling_s" in html and "24.17" in html


@pytest.mark.req("HAR-04", "DOC-01")
def test_outputs_name_no_absolute_path(reduced: tuple[Path, dict]) -> None:
    """seeds.json, the report and the scenarios name the build relative to the output folder, no machine path."""
    import re

    out, doc = reduced
    build = _build().resolve()
    assert doc["build"] == os.path.relpath(build, out.resolve()) and not Path(doc["build"]).is_absolute()
    absolute = re.compile(r"(?<![\w.~-])/(?:work|home|tmp|root|Users|mnt)/")
    texts = [f for f in out.rglob("*") if f.is_file() and f.suffix in (".json", ".html", ".md", ".toml")]
    assert len(texts) >= 4, [f.name for f in texts]
    bad = []
    for f in texts:
        text = f.read_text(encoding="utf-8")
        for needle in (str(build), str(out.resolve()), str(repo_root())):  # absolute: not the tail of a ../ path
            if re.search(r"(?<![\w.~-])" + re.escape(needle), text):
                bad.append(f"{f.relative_to(out)}: {needle}")
        m = absolute.search(text)
        if m:
            bad.append(f"{f.relative_to(out)}: {text[max(0, m.start() - 40):m.end() + 40]!r}")
    assert not bad, bad


def test_key_values(reduced: tuple[Path, dict]) -> None:
    _, doc = reduced
    r = _row(doc, "001:T4.1:kd=5:settling_s")
    assert r["printed"] == 24.17
    assert r["reproduced"] is not None and abs(r["reproduced"] / 24.17 - 1) < 0.30
    # kd = 1 is the slowest of the sweep, printed and reproduced
    assert _row(doc, "001:T4.1:kd=1:settling_s")["reproduced"] > r["reproduced"]
    hp = _row(doc, "001:S4.4:horri_palmer:settling_s")["reproduced"]
    cn = _row(doc, "001:S4.4:cnbq:settling_s")["reproduced"]
    assert abs(hp / 105.0 - 1) < 0.25 and abs(cn / 80.0 - 1) < 0.25
    assert cn < hp


def test_synthesis_reduced(reduced: tuple[Path, dict]) -> None:
    out, _ = reduced
    syn = json.loads((out / "synthesis.json").read_text())
    for law in ("robust_pd", "robust_pid"):
        ch = syn["chains"][law]
        assert ch["lambda0_feasible"], law
        assert len(ch["steps"]) == anneal.Settings.reduced().iterations + 1
        assert ch["best_iae"] is not None and ch["best_iae"] <= ch["lambda0_iae"] + 1e-12
        assert ch["best_check"]["all"], ch["best_check"]
    pc = syn["printed_check"]
    assert all(v > 0 for v in pc["robust_pd"]["b1_independent"].values())
    assert pc["robust_pid"]["all_but_last_satisfied"] is True


def test_cache_reused_only_when_unchanged(reduced: tuple[Path, dict], tmp_path: Path) -> None:
    out, _ = reduced
    r = runs.Runner(out / "cache", _build(), jobs=1, progress=False)
    base = scenario_io.load("uys1_ua_horri_palmer")
    sc = scenario_io.derive(base, {"simulation.duration_s": 2.0})
    a = r.run([runs.job_from("a", sc)])["a"]
    assert (r.ran, r.reused) == (1, 0)
    r.run([runs.job_from("a", sc)])
    assert (r.ran, r.reused) == (1, 1)
    r.run([runs.job_from("a", scenario_io.derive(sc, {"simulation.duration_s": 3.0}))])
    assert r.ran == 2
    j = runs.job_from("a", sc)
    assert runs.cache_key(j, "x") != runs.cache_key(runs.Job("a", j.toml, "f32"), "x")
    assert runs.cache_key(j, "x") != runs.cache_key(j, "y")  # another build
    assert a.t[-1] == pytest.approx(2.0, abs=0.011)


def test_toml_roundtrip() -> None:
    import tomllib

    for name in ("uys1_pd_ekf", "uys1_perturbed", "uys1_ua_hybrid", "uys1_robust_pid"):
        d = scenario_io.load(name)
        assert tomllib.loads(scenario_io.dumps(d)) == d


def test_lmi_check_detects_violations() -> None:
    lam = lmi.Params(4.0, 40.0, 0.4, 3.0, 1.0)
    res = lmi.synthesise("robust_pd", lam)
    assert res.feasible and res.gains is not None
    assert lmi.check("robust_pd", res.gains, lam)["all"]
    g = res.gains
    bad = lmi.Gains(g.Kp1_diag, g.Kp1_off, 2.0 * g.Kp1_diag, g.Kd1_diag, g.Kd1_off, g.b1, g.b2)  # Kp1 < kp2 I
    c = lmi.check("robust_pd", bad, lam)
    assert not c["satisfied"]["Kp1>kp2 I"] and not c["all"]
    weak = lmi.Gains(g.Kp1_diag, g.Kp1_off, g.kp2, 0.5 * g.Kd1_diag, g.Kd1_off, g.b1, g.b2)
    assert not lmi.check("robust_pd", weak, lam)["all"]  # the gamma bound needs the derivative gain
    assert not lmi.synthesise("robust_pd", lmi.Params(-1.0, 40.0, 0.4, 3.0, 1.0)).feasible
    pid = lmi.synthesise("robust_pid", lam)
    assert pid.feasible and pid.gains is not None and pid.gains.ki > 0
    # gamma_min is the boundary of the last condition
    gm = lmi.gamma_min("robust_pd", g, lam)
    assert gm <= lam.gamma * (1 + 1e-6)
    assert lmi.check("robust_pd", g, lmi.Params(4.0, 40.0, 0.999 * gm, 3.0, 1.0))["satisfied"][
        "R-S'S-W'W/4g^2>=0"] is False


def test_iae_and_annealing_rule() -> None:
    t = np.linspace(0.0, 10.0, 1001)
    qe = np.zeros((t.size, 4))
    qe[:, 0] = 0.1
    qe[:, 2] = -0.2
    qe[:, 3] = 1.0
    assert anneal.iae(t, qe, 5.0, 10.0) == pytest.approx(0.3 * 5.0)
    # A synthetic objective: the search must never report a best worse than lambda(0), and must reject
    # infeasible proposals (non-positive parameters).
    st = anneal.Settings(iterations=15, seed=3)
    res = anneal.anneal("robust_pd", lambda g: abs(math.log(g.b2 / 20.0)), st)
    assert res.lambda0_feasible
    assert res.best_iae <= res.lambda0_iae
    assert all(s.feasible or not s.accepted for s in res.steps[1:])
    assert res.steps[-1].trace_T == pytest.approx(sum(st.lambda0) / 3 * math.exp(-14 / st.decay))


# ---------------------------------------------------------------------------------------------- 2 Hz hypothesis
@pytest.mark.req("SEED-01")
def test_held_pd_map_matches_hand_derivation() -> None:
    from adcs_harness.seeds import sampled

    kp, T = 1.0, 0.5
    # kd = 0: over one period the held command a = -kp theta_0 gives theta_1 = theta_0 + T w_0 - kp T^2/2 theta_0,
    # w_1 = w_0 - kp T theta_0: det = 1 + kp T^2/2 > 1 with complex poles, so |z| = sqrt(1 + kp T^2/2) = 1.0607
    phi0 = sampled.held_pd_transition(kp, 0.0, T)
    np.testing.assert_allclose(phi0, [[1 - kp * T * T / 2, T], [-kp * T, 1.0]], rtol=0, atol=1e-14)
    assert sampled.spectral_radius(kp, 0.0, T) == pytest.approx(math.sqrt(1.0 + kp * T * T / 2.0), abs=1e-12)
    for kp_, kd_, T_ in ((1.0, 2.5, 0.5), (2.0, 1.0, 0.3), (0.5, 7.0, 0.5)):
        phi = sampled.held_pd_transition(kp_, kd_, T_)
        # closed form of the map and of its characteristic polynomial
        np.testing.assert_allclose(phi, [[1 - kp_ * T_**2 / 2, T_ - kd_ * T_**2 / 2], [-kp_ * T_, 1 - kd_ * T_]],
                                   rtol=0, atol=1e-13)
        np.testing.assert_allclose(np.poly(phi), sampled.charpoly(kp_, kd_, T_), rtol=0, atol=1e-13)
        # the PD recomputed every 10 ms on the held sample is the same map (no state in the PD)
        np.testing.assert_allclose(sampled.held_pd_transition(kp_, kd_, T_, substeps=50), phi, rtol=0, atol=1e-12)
    # boundaries: bisection on the spectral radius vs the Jury bounds kp T/2 < kd < 2/T
    for kp_, T_ in ((1.0, 0.5), (2.0, 0.3), (0.3, 0.1)):
        lo, hi = sampled.jury_bounds(kp_, T_)
        a = sampled.analysis(kp_, T_, [1.0])
        assert a["kd_upper_bisection"] == pytest.approx(hi, abs=1e-8)
        assert a["kd_lower_bisection"] == pytest.approx(lo, abs=1e-8)
        assert sampled.spectral_radius(kp_, hi * 0.999, T_) < 1.0 < sampled.spectral_radius(kp_, hi * 1.001, T_)
    assert sampled.jury_bounds(1.0, 0.5) == (0.25, 4.0)
    # bang-bang orbit above the boundary: kd = 6, T = 0.5, kp = 1: a_max (6/4 - 1 + 1/32) = 0.53125 a_max
    assert sampled.limit_cycle_amplitude(1.0, 6.0, 0.5, 0.01) == pytest.approx(0.0053125, abs=1e-15)
    assert sampled.limit_cycle_amplitude(1.0, 3.9, 0.5, 0.01) == 0.0
    with pytest.raises(ValueError):
        sampled.held_pd_transition(1.0, 1.0, 0.0)
    with pytest.raises(ValueError):
        sampled.bisect_boundary(lambda kd: sampled.spectral_radius(1.0, kd, 0.5) - 1.0, 1.0, 2.0)  # no crossing


@pytest.mark.req("SEED-01")
def test_decay_classification_and_blocks() -> None:
    from adcs_harness.seeds import sampled

    t = np.arange(0.0, 500.0, 0.01)
    assert sampled.decays(t, np.exp(-t / 50.0))  # ratio e^-2 per 100 s
    assert sampled.growth_ratio(t, np.exp(-t / 50.0)) == pytest.approx(math.exp(-2.0), rel=1e-3)
    assert not sampled.decays(t, 0.2 * np.sin(math.pi * t))  # steady limit cycle: ratio 1
    assert not sampled.decays(t, 1e-3 * np.exp(t / 300.0) * np.sin(math.pi * t))
    assert sampled.decays(t, 1e-12 * np.sin(math.pi * t))  # rounding-level error counts as decayed
    u = np.repeat(np.arange(6.0), 50)[:, None]
    assert sampled.piecewise_constant_blocks(u, 50) == (0.0, 5)
    assert sampled.piecewise_constant_blocks(np.arange(300.0)[:, None], 50)[0] == 49.0


@pytest.mark.req("SEED-01")
def test_agreement_counts_per_hypothesis() -> None:
    from adcs_harness.seeds import hypotheses as H

    rows = [
        {"id": "001:T4.1:kd=1:settling_s", "printed": 1.0, "agrees": True},
        {"id": "001:T4.1:kd=2:settling_s", "printed": 1.0, "agrees": False},
        {"id": "001:T4.1:kd=1:settling_s|st2hz", "printed": 1.0, "agrees": True},
        {"id": "001:T4.1:kd=2:settling_s|st2hz", "printed": 1.0, "agrees": True},
        {"id": "001:T4.1:kd=1:limit_cycle_pitch_deg|st2hz", "printed": None, "agrees": None},  # not counted
        {"id": "001:T4.2:unstable_from_kd|st2hz", "printed": 7.0, "agrees": False},
        {"id": "001:T4.2:kd=7:stable", "printed": False, "agrees": False},
        {"id": "001:T4.1:kd=1:settling_s|st2hz_noise", "printed": 1.0, "agrees": False},
        {"id": "001:S4.4:cnbq:settling_s", "printed": 80.0, "agrees": True},
        {"id": "001:S4.4:cnbq:settling_s|q4tol1e-4", "printed": 80.0, "agrees": True},
        {"id": "001:S4.3:robust_pd:mean_power_W", "printed": 0.43, "agrees": False},  # table not counted
        {"id": "001:T4.1:kd=3:settling_s", "printed": 1.0, "reproduced": 2.0, "agrees": None},  # no verdict
        {"id": "001:T4.1:kd=4:settling_s|st2hz", "printed": 1.0, "reproduced": None, "agrees": None},  # a miss
    ]
    c = H.agreement_counts(rows)
    per = c["per_table"]
    assert per["base"]["T4.1"] == {"agree": 1, "rows": 2}
    assert per["base"]["T4.2"] == {"agree": 0, "rows": 1}
    assert per["base"]["total"] == {"agree": 2, "rows": 4}
    assert per["st2hz"]["T4.1"] == {"agree": 2, "rows": 3}
    assert per["st2hz"]["T4.2"] == {"agree": 0, "rows": 1}
    assert per["st2hz_noise"]["T4.1"] == {"agree": 0, "rows": 1}
    assert per["q4tol1e-4"]["S4.4"] == {"agree": 1, "rows": 1}
    assert "S4.3" not in per["base"]
    # common rows of T4.1: only kd=1 is in all three hypotheses
    assert c["common"]["T4.1"] == {"base": {"agree": 1, "rows": 1}, "st2hz": {"agree": 1, "rows": 1},
                                   "st2hz_noise": {"agree": 0, "rows": 1}}
    assert "T4.2" not in c["common"]  # no stem shared by two hypotheses there
    v = H.verdict(c, None)
    assert "1/1" in v and "0/1" in v and "tie" in v


@pytest.mark.req("SEED-01", "HAR-04")
def test_st2hz_rows_reduced(reduced: tuple[Path, dict]) -> None:
    from adcs_harness.seeds import hypotheses as H

    out, doc = reduced
    r = _row(doc, "001:T4.1:kd=5:settling_s|st2hz")
    assert r["printed"] == 24.17 and r["reproduced"] is not None
    n = _row(doc, "001:T4.1:kd=5:settling_s|st2hz_noise")
    ex = n["extra"]
    assert ex["n_runs"] == doc["hypotheses"]["n_seeds_st2hz_noise"] == 2
    assert ex["min"] <= n["reproduced"] <= ex["max"] and n["reproduced"] == pytest.approx(np.mean(ex["values"]))
    # noise-free 2 Hz: kd = 1 decays (|z| = 0.79), kd = 5 and 10 hold a limit cycle growing with kd
    lc = {kd: _row(doc, f"001:T4.1:kd={kd}:limit_cycle_pitch_deg|st2hz") for kd in (1, 5, 10)}
    assert lc[1]["reproduced"] < 1e-9 and lc[1]["extra"]["decays"] is True
    assert 0.05 < lc[5]["reproduced"] < lc[10]["reproduced"]
    assert lc[5]["extra"]["decays"] is False and lc[5]["extra"]["growth_ratio_last_100s"] == pytest.approx(1.0, abs=1e-3)
    for kd in (5, 10):  # the simulated orbit is the predicted bang-bang orbit (within 1 %: RK4, wheel dynamics)
        assert lc[kd]["reproduced"] == pytest.approx(lc[kd]["extra"]["predicted_bang_bang_orbit_deg"], rel=0.01)
    # analytic boundary 2/T = 4; the reduced sweep (3.9, 4.1) brackets it
    assert _row(doc, "001:T4.2:unstable_from_kd|st2hz")["reproduced"] == pytest.approx(4.0, abs=1e-8)
    assert _row(doc, "001:T4.2:sim_unstable_from_kd|st2hz")["reproduced"] == 4.1
    sa = doc["sampled_analysis"]
    assert sa["sim_kd_decaying"] == 3.9
    # the plant integrates the free-rotor inertia J - Js (docs/sim.md): the PD's gain is J / (J - Js) larger
    assert sa["plant_gain_pitch"] == pytest.approx(0.1521 / (0.1521 - 4.77e-5), rel=1e-12)
    assert sa["kd_upper_plant"] == pytest.approx(4.0 * (0.1521 - 4.77e-5) / 0.1521, rel=1e-12)
    # in the small-signal regime the simulated decay per 100 s is the map's |z|max^200 (to 1e-6)
    p39 = next(p for p in sa["sweep"] if p["kd"] == 3.9)
    assert p39["growth_ratio_last_100s"] == pytest.approx(p39["growth_ratio_predicted"], rel=1e-6)
    for law in ("horri_palmer", "cnbq"):
        q = _row(doc, f"001:S4.4:{law}:settling_s|q4tol1e-4")
        assert q["reproduced"] >= _row(doc, f"001:S4.4:{law}:settling_s")["reproduced"]  # 1e-4 < 2 % of 0.078
    assert doc["agreement"] == H.agreement_counts(doc["rows"])
    md = (out / "results_table.md").read_text()
    assert "`001:T4.1:kd=5:settling_s\\|st2hz`" in md
    assert (out / "seeds_st2hz_limit_cycle.png").is_file()


@pytest.mark.req("SEED-01")
def test_2hz_held_sample_makes_the_command_piecewise_constant(tmp_path: Path) -> None:
    """The raw estimator holds the 2 Hz sample: the PD torque is constant over each 50-step (0.5 s) block and
    changes at every block start; at 100 Hz it changes within the blocks."""
    from adcs_harness import runner, telemetry
    from adcs_harness.seeds import cases as C
    from adcs_harness.seeds import sampled

    b = _build()
    u = {}
    for rate in (2.0, 100.0):
        sc = C._pd_raw("raw", 3.0, C.Q_PITCH_90, [0.0, 2.0, 0.0], 1.0, 2.5, f"hold_{rate:g}")
        sc = scenario_io.derive(sc, {"sensors.star_tracker.rate_hz": rate})
        p = scenario_io.write(sc, tmp_path / f"hold_{rate:g}.toml")
        runner.execute(p, tmp_path / f"run_{rate:g}", "f64", "inproc", b)
        tl = telemetry.read_log(tmp_path / f"run_{rate:g}" / "run.lcmlog")["ADCS_FSW_TLM"].last_per_step()
        assert tl.columns["step"][0] == 0
        u[rate] = tl.columns["torque_body_Nm"]
    within, changes = sampled.piecewise_constant_blocks(u[2.0], 50)
    assert within == 0.0
    assert changes == u[2.0].shape[0] // 50 - 1
    assert sampled.piecewise_constant_blocks(u[100.0], 50)[0] > 1e-6  # 10 ms samples: the command moves
