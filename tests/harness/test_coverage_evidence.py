"""The coverage evidence logic (adcs_harness.evidence.coverage) on hand-made tool output: MC/DC decisions and
their pairs from `llvm-cov show --show-mcdc`, the per-function rows and totals, the gate verdict, the listing of
uncovered conditions and the count of excluded lines."""
from __future__ import annotations

from pathlib import Path

import pytest

from adcs_harness.evidence import coverage as cov

pytestmark = pytest.mark.req("VER-COV-01")

SRC = """int f(int a, int b, int c)
{
    if ((a != 0) && (b != 0)) {
        return 1;
    }
    return (c > 2) || (a < 0) ? 2 : 3;
}
"""


def _show(root: Path) -> str:
    # the layout llvm-cov-19 prints for two source files (gutter "|" lines), pairs as it reports them
    return """ROOT/fsw/src/other.c:
    1|       |int g(void) { return 0; }
ROOT/fsw/src/x.c:
    3|       |    if ((a != 0) && (b != 0)) {
  ------------------
  |---> MC/DC Decision Region (3:8) to (3:30)
  |
  |  Number of Conditions: 2
  |     Condition C1 --> (3:9)
  |     Condition C2 --> (3:21)
  |
  |  Executed MC/DC Test Vectors:
  |
  |     C1, C2    Result
  |  1 { F,  -  = F      }
  |  2 { T,  T  = T      }
  |
  |  C1-Pair: covered: (1,2)
  |  C2-Pair: not covered
  |  MC/DC Coverage for Decision: 50.00%
  |
  ------------------
  |---> MC/DC Decision Region (6:12) to (6:30)
  |
  |  Number of Conditions: 2
  |     Condition C1 --> (6:12)
  |     Condition C2 --> (6:23)
  |
  |  C1-Pair: covered: (1,3)
  |  C2-Pair: constant folded
  |  MC/DC Coverage for Decision: 100.00%
""".replace("ROOT", str(root))


def test_parse_mcdc_show(tmp_path: Path) -> None:
    decs = cov.parse_mcdc_show(_show(tmp_path), tmp_path)
    assert [(d.file, d.line) for d in decs] == [("fsw/src/x.c", 3), ("fsw/src/x.c", 6)]
    assert decs[0].conditions == [(3, 9), (3, 21)]
    assert decs[0].covered == [True, False] and decs[0].folded == [False, False]
    assert decs[1].covered == [True, False] and decs[1].folded == [False, True]


def test_variant_report_totals_gate_and_listing(tmp_path: Path) -> None:
    (tmp_path / "fsw" / "src").mkdir(parents=True)
    (tmp_path / "fsw" / "src" / "x.c").write_text(SRC)
    g = {("fsw/src/x.c", "f"): cov.FuncCov("fsw/src/x.c", "f", 1, lines_total=5, lines_covered=5,
                                             branches_total=8, branches_covered=7)}
    m_f = cov.FuncCov("fsw/src/x.c", "f", 1, conditions_total=3, conditions_covered=2)
    m_f.uncovered_conditions.append({"line": 3, "condition": cov._cond_text(
        tmp_path, "fsw/src/x.c", 3, 21, {"line_end": 3, "col_end": 29, "true": 0, "false": 4}),
        "missing": "never true: no independence pair"})
    rep = cov.variant_report(g, {("fsw/src/x.c", "f"): m_f}, {"line": 98.0, "branch": 95.0, "mcdc": 90.0})
    # 7/8 branches = 87.5 % and 2/3 conditions = 66.67 %: both gates fail
    assert (rep["line"], rep["branch"], rep["mcdc"]) == (100.0, 87.5, 66.67)
    assert rep["pass"] is False
    row = rep["functions"][0]
    assert row["uncovered_conditions"][0]["condition"] == "(b != 0)"
    text = cov.uncovered_listing({"f64": rep}, ("f64",))
    assert "fsw/src/x.c:3 f: (b != 0) -- never true: no independence pair" in text
    rep = cov.variant_report(g, {("fsw/src/x.c", "f"): m_f}, {"line": 98.0, "branch": 85.0, "mcdc": 60.0})
    assert rep["pass"] is True


def test_excluded_lines_are_counted_with_their_reason(tmp_path: Path) -> None:
    (tmp_path / "fsw" / "src").mkdir(parents=True)
    (tmp_path / "fsw" / "src" / "y.c").write_text("int a;\nint b; /* GCOVR_EXCL_LINE: unreachable, see above */\n")
    assert cov.excluded_lines(tmp_path) == [
        {"file": "fsw/src/y.c", "line": 2, "reason": "unreachable, see above"}]
