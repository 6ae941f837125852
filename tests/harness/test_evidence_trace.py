"""adcs_harness.evidence.trace: tags parsed from test sources of every kind, joined with JUnit results written by
hand (CMocka, pytest, ctest), the statuses and the verdict; and the repository's own tags are all known."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from adcs_harness.evidence import trace
from adcs_harness.paths import repo_root

pytestmark = pytest.mark.req("TRACE-01")

REQS = """# Requirements

## Mission

| ID | Requirement | Tests | Parent |
|---|---|---|---|
| MIS-A-01 | The mission does A. | | — |
| MIS-B-01 | The mission does B. | | — |

## Derived

| ID | Requirement | Tests | Parent |
|---|---|---|---|
| FSW-A-01 | Core does A1 \\| with a pipe. | | MIS-A-01 |
| FSW-A-02 | Core does A2. | | MIS-A-01 |
| FSW-B-01 | Core does B1 (row written with three cells, no parent). | |
| SIM-C-01 | Sim does C. | | MIS-B-01 |
"""

CMOCKA_SRC = """#include <cmocka.h>
static void helper(int x) { (void)x; }
static void test_one(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-A-01, FSW-A-02");
    const char *s = "{ not a brace }";
    (void)s;
}
static void test_two(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-B-01");
}
static void test_untagged(void **state) { (void)state; }
int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_one), cmocka_unit_test(test_two), cmocka_unit_test_setup_teardown(test_untagged, 0, 0),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
"""

GTEST_SRC = """#include <gtest/gtest.h>
TEST(Suite, Tagged) {
  RecordProperty("req", "SIM-C-01");
  EXPECT_EQ(1, 1);
}
TEST(Suite, UnknownTag) {
  RecordProperty("req", "SIM-Z-09");
}
"""

PYTEST_SRC = '''import pytest

pytestmark = pytest.mark.req("MIS-B-01")


@pytest.mark.parametrize("x", [1, 2])
@pytest.mark.req("SIM-C-01")
def test_param(x):
    assert x


def test_module_only():
    pass


class TestGroup:
    def test_in_class(self):
        pass
'''


def _cmocka_xml(cases: dict[str, str]) -> str:
    body = []
    for name, st in cases.items():
        inner = {"pass": "", "skip": "<skipped/>", "fail": "<failure><![CDATA[x != 1]]></failure>"}[st]
        body.append(f'<testcase name="{name}" time="0.000" >{inner}</testcase>')
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n<testsuites><testsuite name="tests" tests="3">'
            + "".join(body) + "</testsuite></testsuites>\n")


def _tree(tmp_path: Path) -> tuple[Path, Path]:
    root = tmp_path / "repo"
    (root / "docs").mkdir(parents=True)
    (root / "docs" / "requirements.md").write_text(REQS)
    for d in ("tests/fsw", "tests/sim", "tests/harness", "tests/common"):
        (root / d).mkdir(parents=True)
    (root / "tests/fsw/test_adcs_x.c").write_text(CMOCKA_SRC)
    (root / "tests/common/helper.c").write_text(CMOCKA_SRC.replace("test_one", "test_never"))  # not a runner
    (root / "tests/sim/test_s.cpp").write_text(GTEST_SRC)
    (root / "tests/harness/test_p.py").write_text(PYTEST_SRC)
    res = root / "build" / "dev" / "evidence" / "junit"
    for d in ("cmocka", "pytest", "ctest"):
        (res / d).mkdir(parents=True)
    (res / "cmocka" / "test_adcs_x_f64.xml").write_text(
        _cmocka_xml({"test_one": "pass", "test_two": "pass", "test_untagged": "pass"}))
    (res / "cmocka" / "test_adcs_x_f32.xml").write_text(
        _cmocka_xml({"test_one": "fail", "test_two": "skip", "test_untagged": "pass"}))
    # fix variant: no results at all (runner crashed) -> its cases are "missing"
    (res / "pytest" / "harness.xml").write_text(
        '<?xml version="1.0"?><testsuites><testsuite name="pytest">'
        '<testcase classname="tests.harness.test_p" name="test_param[1]"/>'
        '<testcase classname="tests.harness.test_p" name="test_param[2]"><skipped message="no build"/></testcase>'
        '<testcase classname="test_p" name="test_module_only"/>'  # rootdir below the repository
        '<testcase classname="tests.harness.test_p.TestGroup" name="test_in_class"/>'
        "</testsuite></testsuites>")
    (res / "ctest" / "dev.xml").write_text(
        '<?xml version="1.0"?><testsuite name="x">'
        '<testcase name="plain_check" classname="plain_check" status="run"/>'
        '<testcase name="plain_untagged" classname="plain_untagged" status="run"/>'
        '<testcase name="Suite.Tagged" classname="Suite.Tagged" status="run"/>'
        '<testcase name="Suite.UnknownTag" classname="Suite.UnknownTag" status="fail"><failure message="x"/></testcase>'
        '<testcase name="bench_figures" classname="bench_figures" status="run"/>'
        '<testcase name="py_container" classname="py_container" status="run"/>'
        "</testsuite>")
    entries = {"tests": [
        {"name": "plain_check", "properties": [{"name": "LABELS", "value": ["static", "REQ:MIS-A-01"]}]},
        {"name": "plain_untagged", "properties": [{"name": "LABELS", "value": ["static"]}]},
        {"name": "bench_figures", "properties": [{"name": "LABELS", "value": ["bench"]}]},
        {"name": "py_container", "properties": [{"name": "LABELS", "value": ["pytest"]}]},
        {"name": "test_adcs_x_f64", "properties": [{"name": "LABELS", "value": ["fsw", "cmocka"]}]},
        {"name": "clean", "properties": [{"name": "FIXTURES_SETUP", "value": ["junit"]}]},
        {"name": "Suite.Tagged", "properties": [{"name": "LABELS", "value": ["sim"]}]},
        {"name": "Suite.UnknownTag", "properties": [{"name": "LABELS", "value": ["sim"]}]},
    ]}
    (res / "ctest-tests.json").write_text(json.dumps(entries))
    return root, res


def test_requirements_table_columns_by_header_and_escaped_pipes(tmp_path: Path) -> None:
    p = tmp_path / "r.md"
    p.write_text(REQS)
    reqs = trace.parse_requirements(p)
    assert list(reqs) == ["MIS-A-01", "MIS-B-01", "FSW-A-01", "FSW-A-02", "FSW-B-01", "SIM-C-01"]
    assert reqs["FSW-A-01"].parent == "MIS-A-01" and reqs["FSW-A-01"].text == "Core does A1 | with a pipe."
    assert reqs["MIS-A-01"].parent is None and reqs["FSW-B-01"].parent is None
    assert reqs["SIM-C-01"].section == "Derived"
    p.write_text(REQS + "| FSW-A-01 | again | | MIS-A-01 |\n")
    with pytest.raises(trace.TraceInputError, match="FSW-A-01 defined twice"):
        trace.parse_requirements(p)
    p.write_text("# nothing here\n")
    with pytest.raises(trace.TraceInputError, match="no requirement table"):
        trace.parse_requirements(p)


def test_trace_joins_tags_and_results(tmp_path: Path) -> None:
    root, res = _tree(tmp_path)
    doc = trace.run(root, res, None, tmp_path / "out", ("f64", "f32", "fix"))
    status = {t["id"]: t["status"] for m in doc["matrix"] for t in m["tests"]}
    # CMocka: one case per runner and variant; fail, skip and missing are kept apart.
    assert status["test_adcs_x_f64::test_one"] == "pass"
    assert status["test_adcs_x_f32::test_one"] == "fail"
    assert status["test_adcs_x_f32::test_two"] == "skip"
    assert status["test_adcs_x_fix::test_one"] == "missing"
    assert not any(k.startswith("helper") or "test_never" in k for k in status)
    # pytest: parameters from the results, module mark + function mark, a class, rootdir below the repository.
    assert status["tests/harness/test_p.py::test_param[1]"] == "pass"
    assert status["tests/harness/test_p.py::test_param[2]"] == "skip"
    assert status["tests/harness/test_p.py::test_module_only"] == "pass"
    assert status["tests/harness/test_p.py::TestGroup::test_in_class"] == "pass"
    # gtest status from ctest; a plain ctest entry tagged by its REQ: label.
    assert status["Suite.Tagged"] == "pass" and "Suite.UnknownTag" not in status  # its only tag is unknown
    assert status["plain_check"] == "pass"
    by_id = {m["id"]: m for m in doc["matrix"]}
    assert {t["id"] for t in by_id["SIM-C-01"]["tests"]} == {
        "Suite.Tagged", "tests/harness/test_p.py::test_param[1]", "tests/harness/test_p.py::test_param[2]"}
    # FSW-A-01: one pass, one fail -> fail; FSW-B-01: pass in f64 only (skip, missing elsewhere) -> pass.
    assert by_id["FSW-A-01"]["status"] == "fail" and by_id["FSW-B-01"]["status"] == "pass"
    # A mission requirement passes only when its own tests and every derived one pass.
    assert by_id["MIS-A-01"]["children"] == ["FSW-A-01", "FSW-A-02"] and by_id["MIS-A-01"]["status"] == "fail"
    assert by_id["MIS-B-01"]["status"] == "pass"
    assert doc["total"] == 6 and doc["traced"] == 6 and doc["passing"] == 3
    assert doc["failing_requirements"] == ["MIS-A-01", "FSW-A-01", "FSW-A-02"]
    assert doc["untraced_requirements"] == []
    assert doc["unknown_ids"] == ["SIM-Z-09"]
    assert sorted(doc["tests_without_requirement"]) == [
        "plain_untagged", "test_adcs_x_f32::test_untagged", "test_adcs_x_f64::test_untagged",
        "test_adcs_x_fix::test_untagged"]
    assert doc["measurements"] == ["bench_figures"] and doc["pass"] is False
    assert {f["id"] for f in doc["failing_tests"]} == {"test_adcs_x_f32::test_one", "Suite.UnknownTag"}
    written = json.loads((tmp_path / "out" / "requirements.json").read_text())
    assert written["total"] == 6 and written["pass"] is False
    assert "| FSW-A-01 | MIS-A-01 | fail |" in (tmp_path / "out" / "requirements.md").read_text()
    assert "<table>" in (tmp_path / "out" / "requirements.html").read_text()


def test_only_skips_is_not_a_pass_and_untagged_requirement_is_untraced(tmp_path: Path) -> None:
    reqs = {r.id: r for r in [trace.Requirement("X-01", "x", None, ""), trace.Requirement("X-02", "y", None, "")]}
    cases = [trace.TestCase("a::b", "cmocka", ["X-01"], "s", "skip"),
             trace.TestCase("a::c", "cmocka", ["X-01"], "s", "missing")]
    doc = trace.trace(reqs, cases)
    assert doc["failing_requirements"] == ["X-01"] and doc["untraced_requirements"] == ["X-02"]
    assert doc["traced"] == 1 and doc["passing"] == 0 and doc["pass"] is False
    cases.append(trace.TestCase("a::d", "cmocka", ["X-01", "X-02"], "s", "pass"))
    doc = trace.trace(reqs, cases)
    assert doc["passing"] == 2 and doc["pass"] is True


def test_cli_exit_codes_and_doc_update(tmp_path: Path) -> None:
    root, res = _tree(tmp_path)
    assert trace.main(["--root", str(root), "--results", str(res)]) == 1
    assert (root / "build" / "evidence" / "requirements.json").is_file()
    (res / "pytest" / "harness.xml").write_text("<testsuites><testsuite>")  # torn file
    assert trace.main(["--root", str(root), "--results", str(res)]) == 2
    (res / "pytest" / "harness.xml").unlink()
    assert trace.main(["--root", str(root), "--results", str(res), "--update-doc"]) == 1
    text = (root / "docs" / "requirements.md").read_text()
    assert "| FSW-A-01 | Core does A1 \\| with a pipe. | `test_adcs_x_{f64,f32,fix}::test_one` | MIS-A-01 |" in text
    assert "`tests/harness/test_p.py::test_param`, `Suite.Tagged`" in text or \
        "`Suite.Tagged`, `tests/harness/test_p.py::test_param`" in text
    assert "| FSW-B-01 | Core does B1 (row written with three cells, no parent). | `test_adcs_x_{f64,f32,fix}::test_two` |" in text


def test_every_test_case_of_the_repository_names_a_known_requirement() -> None:
    root = repo_root()
    reqs = trace.parse_requirements(root / "docs" / "requirements.md")
    src = trace.scan_sources(root)
    cases = list(src.cases.values()) + list(src.pytest_functions.values())
    assert len(cases) > 300
    untagged = [c.id for c in cases if not c.reqs]
    unknown = sorted({f"{r} ({c.id})" for c in cases for r in c.reqs if r not in reqs})
    assert untagged == [] and unknown == []
    # every derived requirement points at a mission requirement
    mission = {r for r in reqs if r.startswith("MIS-")}
    assert [r.id for r in reqs.values() if not r.id.startswith("MIS-") and r.parent not in mission] == []
