"""adcs review on fixture evidence folders (every gate passes, one gate fails, a file missing with no producer, a
file malformed, a stale file, a producer that runs), the package's self-contained page, and the provenance of a
temporary git repository (clean, dirty, not a repository)."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import pytest

from adcs_harness import cli
from adcs_harness.evidence import provenance, review

pytestmark = pytest.mark.req("REVIEW-01")


def _good() -> dict[str, Any]:
    cov = {v: {"line": 99.1, "branch": 96.0, "mcdc": 91.5, "pass": True, "functions": []} for v in ("f64", "f32", "fix")}
    return {
        "coverage.json": {"gates": {"line": 98.0, "branch": 95.0, "mcdc": 90.0}, **cov},
        "fuzz.json": [{"target": "fsw_step_f64", "execs": 120000, "crashes": 0, "seconds": 20.0, "corpus": 40,
                       "regressions": 3, "regressions_pass": True},
                      {"target": "table_load_f32", "execs": 90000, "crashes": 0, "seconds": 20.0}],
        "misra.json": {"cppcheck": "2.10", "findings_unsuppressed": 0, "findings_covered_by_deviations": 12,
                       "deviations": [{"rule": "15.5", "scope": ["fsw/src"], "count": 12, "documented_count": 12,
                                       "inline_suppressions": 0}], "pass": True},
        "complexity.json": {"tool": "lizard 1.26.2", "threshold": 15, "max_ccn": 17, "functions_over_15": 1,
                            "justified": 1, "functions": [], "pass": True},
        "requirements.json": {"total": 3, "traced": 3, "passing": 3, "untraced_requirements": [],
                              "failing_requirements": [], "tests_without_requirement": [], "unknown_ids": [],
                              "matrix": [{"id": "MIS-X-01", "parent": None, "text": "x <b>bold</b>",
                                          "tests": [{"id": "t::a", "status": "pass"}], "children": [],
                                          "status": "pass"}], "pass": True},
        "pil.json": {"instructions_per_step": {"min": 1500, "median": 1870, "max": 2951}, "identical_to_host": True,
                     "targets": {k: {"instructions_per_step": {"min": 1000, "median": med, "max": med + 80},
                                     "stack_worst_bytes": 600, "state_bytes": 2300, "identical_to_host": True}
                                 for k, med in (("f32_cortex-m4f", 1870), ("fix_cortex-m3", 2500),
                                                ("f32_cortex-m3", 5200))}},
        "memory.json": {"f64": {"host": {"stack": 888, "state": 4056, "ram": 4056, "flash": 40000, "heap": "none"}},
                        "f32": {"host": {"stack": 616, "state": 2256, "ram": 2256, "flash": 30000, "heap": "none"},
                                "m4f": {"stack": 600, "ram": 9000, "flash": 60000}}},
        "regression.json": {"moved": [], "scenarios": ["uys1_pd_ekf"], "variants": ["f64"],
                            "requirement_met": {"uys1_pd_ekf": {"f64": True}}},
    }


def _evidence(tmp_path: Path, files: dict[str, Any]) -> Path:
    ev = tmp_path / "evidence"
    ev.mkdir()
    for name, doc in files.items():
        (ev / name).write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return ev


def _review(tmp_path: Path, ev: Path, **kw: Any) -> dict[str, Any]:
    kw.setdefault("run_producers", False)
    kw.setdefault("requirements_doc", tmp_path / "no-requirements.md")  # no open non-compliance
    return review.review(tmp_path / "pkg", ev, tools=tmp_path / "no-tools", **kw)


NC_DOC = """# Requirements

## Open non-compliances

| ID | Gate | Requirement not met | Why | Closed by |
|---|---|---|---|---|
| NC-01 | `stack of one step, fix host [B]` | MIS-MEM-01 | int64 containers | 32-bit formats |

## Derived requirements
"""


def test_an_open_noncompliance_waives_its_failing_gate_only(tmp_path: Path) -> None:
    files = _good()
    files["memory.json"]["fix"] = {"host": {"stack": 1400, "state": 4072, "ram": 4072, "flash": 40000, "heap": "none"}}
    doc_md = tmp_path / "requirements.md"
    doc_md.write_text(NC_DOC)
    doc = _review(tmp_path, _evidence(tmp_path, files), requirements_doc=doc_md)
    gate = next(g for g in doc["gates"] if g["name"] == "stack of one step, fix host [B]")
    assert gate["pass"] is False and gate["value"] == 1400 and gate["waived"] == "NC-01"  # still red, waived
    assert doc["pass"] is True and doc["waived"] == 1 and review.exit_code(doc) == 0
    assert doc["noncompliances"][0]["waives"] == ["stack of one step, fix host [B]"]
    assert "PASS WITH 1 WAIVED GATE(S)" in (tmp_path / "pkg" / "index.html").read_text()
    # another failing gate is not waived by it
    files["coverage.json"]["f32"]["branch"] = 93.25
    other = tmp_path / "other"
    other.mkdir()
    doc = _review(other, _evidence(other, files), requirements_doc=doc_md)
    assert doc["pass"] is False and review.exit_code(doc) == 1


def test_a_noncompliance_whose_gate_passes_fails_the_review(tmp_path: Path) -> None:
    doc_md = tmp_path / "requirements.md"
    doc_md.write_text(NC_DOC)
    files = _good()
    files["memory.json"]["fix"] = {"host": {"stack": 1000, "state": 4072, "ram": 4072, "flash": 40000, "heap": "none"}}
    doc = _review(tmp_path, _evidence(tmp_path, files), requirements_doc=doc_md)
    stale = [g for g in doc["gates"] if g["name"] == "non-compliance NC-01 still open"]
    assert stale and stale[0]["pass"] is False and stale[0]["value"] == "its gate passes"
    assert doc["pass"] is False and review.exit_code(doc) == 1


def test_every_gate_passes_and_the_page_is_self_contained(tmp_path: Path) -> None:
    doc = _review(tmp_path, _evidence(tmp_path, _good()))
    assert review.exit_code(doc) == 0 and doc["pass"] is True
    written = json.loads((tmp_path / "pkg" / "review.json").read_text())
    for key in ("provenance", "coverage", "fuzz", "misra", "requirements", "complexity", "memory", "pil",
                "regression", "montecarlo", "gates", "pass"):
        assert key in written, key
    assert written["requirements"] == {"total": 3, "traced": 3, "passing": 3}
    assert written["coverage"]["fix"] == {"line": 99.1, "branch": 96.0, "mcdc": 91.5}
    assert written["fuzz"][0] == {"target": "fsw_step_f64", "execs": 120000, "crashes": 0, "seconds": 20.0,
                                  "corpus": 40, "regressions": 3, "regressions_pass": True}
    assert written["misra"]["findings_covered_by_deviations"] == 12 and written["montecarlo"] is None
    assert written["complexity"] == {"max_ccn": 17, "functions_over_15": 1, "justified": 1,
                                     "tool": "lizard 1.26.2", "threshold": 15}
    # 9 coverage + 3 fuzz + 2 misra + 4 requirements + 1 complexity + 5 memory gates... every one passing
    names = [g["name"] for g in written["gates"]]
    assert len(names) == len(set(names)) and all(g["pass"] for g in written["gates"])
    assert "coverage fix mcdc [%]" in names and "stack of one step, f32 m4f [B]" in names
    assert "PIL instructions per EKF + PD step, max (f32, Cortex-M4F)" in names
    for k in ("git_revision", "dirty", "compilers", "flags", "date", "host"):
        assert k in written["provenance"], k
    assert set(written["provenance"]["compilers"]) == {"gcc", "clang-19", "arm-none-eabi-gcc"}
    page = (tmp_path / "pkg" / "index.html").read_text()
    assert "ALL GATES PASS" in page and "2951" in page and "x &lt;b&gt;bold&lt;/b&gt;" in page
    assert "http://" not in page and "https://" not in page and "<link" not in page and "<script" not in page
    assert 'src="data:image/png;base64,' in page  # the chart is inline


def test_a_failing_gate_fails_the_review_with_its_number(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    # through the CLI, without the tree's open non-compliances (their waivers are tested on NC_DOC below)
    real = review.review
    monkeypatch.setattr(review, "review",
                        lambda *a, **kw: real(*a, **{**kw, "requirements_doc": tmp_path / "no-requirements.md"}))
    files = _good()
    files["coverage.json"]["f32"]["branch"] = 93.25
    files["memory.json"]["fix"] = {"host": {"stack": 1400, "state": 4056, "ram": 4056, "flash": 50000, "heap": "none"}}
    ev = _evidence(tmp_path, files)
    rc = cli.main(["review", "--out", str(tmp_path / "pkg"), "--evidence", str(ev), "--no-run",
                   "--tools", str(tmp_path / "no-tools")])
    assert rc == 1
    doc = json.loads((tmp_path / "pkg" / "review.json").read_text())
    failed = {g["name"]: g for g in doc["gates"] if not g["pass"]}
    assert set(failed) == {"coverage f32 branch [%]", "stack of one step, fix host [B]"}
    assert failed["coverage f32 branch [%]"]["value"] == 93.25 and failed["coverage f32 branch [%]"]["threshold"] == 95.0
    assert failed["stack of one step, fix host [B]"]["value"] == 1400
    out = capsys.readouterr().out
    assert "FAIL coverage f32 branch [%]: 93.25 (threshold >= 95.0)" in out
    assert "REVIEW FAILS" in (tmp_path / "pkg" / "index.html").read_text()


def test_missing_file_without_its_producer_is_a_failure_not_a_pass(tmp_path: Path) -> None:
    files = _good()
    del files["fuzz.json"]
    doc = _review(tmp_path, _evidence(tmp_path, files), run_producers=True)
    rec = {r["name"]: r for r in doc["producers"]}
    assert rec["fuzz"]["status"] == "missing" and "tools/fuzz does not exist" in rec["fuzz"]["message"]
    assert doc["fuzz"] is None and doc["pass"] is False and review.exit_code(doc) == 3
    gate = [g for g in doc["gates"] if g["name"] == "evidence fuzz.json"]
    assert gate == [{"name": "evidence fuzz.json", "value": "missing", "threshold": "present", "op": "==",
                     "pass": False}]


@pytest.mark.parametrize("name, text, words", [
    ("misra.json", "{not json", ["misra.json", "not valid JSON"]),
    ("misra.json", json.dumps({"findings_unsuppressed": 0, "deviations": []}),
     ["misra.json", "findings_covered_by_deviations"]),
    ("coverage.json", json.dumps({"gates": {"line": 98, "branch": 95, "mcdc": 90}, "f64": {"line": "high"}}),
     ["coverage.json f64", "'line' is 'high', not a number"]),
    ("fuzz.json", json.dumps({"target": "x"}), ["fuzz.json", "list"]),
    ("pil.json", json.dumps({"steps": 3}), ["pil.json", "instructions_per_step"]),
])
def test_malformed_file_gives_a_clear_error(tmp_path: Path, name: str, text: str, words: list[str]) -> None:
    files: dict[str, Any] = _good()
    files[name] = text
    doc = _review(tmp_path, _evidence(tmp_path, files))
    rec = {r["file"]: r for r in doc["producers"]}[name]
    assert rec["status"] == "malformed", rec
    for w in words:
        assert w in rec["message"], (w, rec["message"])
    assert review.exit_code(doc) == 3 and not doc["pass"]


def _git_repo(path: Path) -> Path:
    path.mkdir()
    env = {**os.environ, "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@x", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@x"}
    (path / "a.txt").write_text("one\n")
    for cmd in (["init", "-q"], ["add", "a.txt"], ["commit", "-qm", "first"]):
        subprocess.run(["git", "-C", str(path), *cmd], check=True, env=env, capture_output=True)
    return path


def test_provenance_of_a_clean_and_a_dirty_tree(tmp_path: Path) -> None:
    repo = _git_repo(tmp_path / "repo")
    rev = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    p = provenance.collect(repo)
    assert p["git_revision"] == rev and len(rev) == 40 and p["dirty"] is False and p["commit_time"] > 0
    (repo / "a.txt").write_text("two\n")
    assert provenance.git_state(repo)["dirty"] is True
    (repo / "a.txt").write_text("one\n")
    (repo / "new.txt").write_text("untracked\n")
    st = provenance.git_state(repo)
    assert st["dirty"] is True and st["dirty_files"] == ["new.txt"]
    assert provenance.git_state(tmp_path)["git_revision"] is None  # not a repository: said so, not guessed
    (repo / "build" / "dev").mkdir(parents=True)
    (repo / "build" / "dev" / "CMakeCache.txt").write_text(
        "CMAKE_BUILD_TYPE:STRING=Debug\nCMAKE_C_FLAGS:STRING=-O0 -g\nOTHER:BOOL=ON\n")
    assert provenance.cmake_flags(repo / "build") == {"dev": {"CMAKE_BUILD_TYPE": "Debug", "CMAKE_C_FLAGS": "-O0 -g"}}


def test_stale_evidence_is_produced_again_by_its_tool(tmp_path: Path) -> None:
    repo = _git_repo(tmp_path / "repo")
    ev = _evidence(tmp_path, _good())
    old = (ev / "coverage.json").stat().st_mtime - 10 * 24 * 3600  # well before the commit
    os.utime(ev / "coverage.json", (old, old))
    # without running producers a stale file fails
    doc = review.review(tmp_path / "pkg", ev, root=repo, tools=tmp_path / "no-tools", run_producers=False)
    assert {r["name"]: r["status"] for r in doc["producers"]}["coverage"] == "stale" and review.exit_code(doc) == 3
    # a producer that exists runs (in the repository root) and its fresh file is read
    tools = tmp_path / "tools"
    tools.mkdir()
    fresh = _good()["coverage.json"]
    fresh["fix"]["mcdc"] = 92.5
    (tools / "coverage").write_text("#!/bin/sh\nmkdir -p build/evidence\n"
                                    f"cat > build/evidence/coverage.json <<'EOF'\n{json.dumps(fresh)}\nEOF\n")
    (tools / "coverage").chmod(0o755)
    doc = review.review(tmp_path / "pkg", ev, root=repo, tools=tools, run_producers=True)
    rec = {r["name"]: r for r in doc["producers"]}["coverage"]
    assert rec["status"] == "ran" and rec["returncode"] == 0 and rec["command"] == "tools/coverage"
    assert doc["coverage"]["fix"]["mcdc"] == 92.5 and review.exit_code(doc) == 0
    assert (tmp_path / "pkg" / "logs" / "coverage.log").is_file()


def test_monte_carlo_summary_when_given(tmp_path: Path) -> None:
    ev = _evidence(tmp_path, _good())
    mc = tmp_path / "mc"
    mc.mkdir()
    (mc / "summary.json").write_text(json.dumps({"cases": 300, "completed": 300, "failed_runs": 0, "passed": 299,
                                                 "pass_rate": 299 / 300, "pass_rate_ci95": [0.9816, 0.9999]}))
    doc = _review(tmp_path, ev, mc=mc)
    assert doc["montecarlo"]["cases"] == 300 and doc["montecarlo"]["pass_rate_ci95"] == [0.9816, 0.9999]
    assert review.exit_code(doc) == 0
    doc = _review(tmp_path, ev, mc=tmp_path / "nowhere")
    assert review.exit_code(doc) == 3 and doc["montecarlo"] is None


@pytest.mark.req("MIS-VAR-01")
def test_monte_carlo_variant_comparison_gates(tmp_path: Path) -> None:
    ev = _evidence(tmp_path, _good())
    mc = tmp_path / "mc"
    mc.mkdir()
    head = {"cases": 40, "completed": 80, "failed_runs": 0, "passed": 40, "pass_rate": 1.0, "pass_rate_ci95": [0.9, 1.0]}
    cmp_ok = {"reference": "f64", "variants": {"fix": {"requirement_lost": [],
                                                       "band_ratio": {"limit": 1.5, "n": 40, "max": 1.01}}}}
    (mc / "summary.json").write_text(json.dumps({"overall": head, "variant_comparison": cmp_ok}))
    doc = _review(tmp_path, ev, mc=mc)
    assert review.exit_code(doc) == 0
    assert doc["montecarlo"]["variant_comparison"]["fix"]["band_ratio"]["max"] == 1.01
    cmp_bad = {"reference": "f64", "variants": {"fix": {"requirement_lost": [7],
                                                        "band_ratio": {"limit": 1.5, "n": 40, "max": 1.7}}}}
    (mc / "summary.json").write_text(json.dumps({"overall": head, "variant_comparison": cmp_bad}))
    doc = _review(tmp_path, ev, mc=mc)
    red = [g["name"] for g in doc["gates"] if not g["pass"]]
    assert red == ["Monte Carlo: fix meets the requirement in every case f64 meets it",
                   "Monte Carlo: fix / f64 steady-state band, worst case"]
    assert review.exit_code(doc) != 0
