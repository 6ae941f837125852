"""adcs seeds ([001] chapter 4 reproduction) and the robust gain synthesis: a reduced run end to end.

Tolerances (stated): T4.1 kd = 5 settling within 30 % of the printed 24.17 s; underactuated settling within
25 % of the printed "about 105 s" / "about 80 s" and CNBQ faster than Horri-Palmer; the printed gains pass
the LMI conditions that do not need the omitted values.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from adcs_harness.paths import BuildNotFoundError, build_dir, repo_root
from adcs_harness.seeds import runs, scenario_io

sys.path.insert(0, str(repo_root() / "tools"))
from synthesis import anneal, lmi  # noqa: E402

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
