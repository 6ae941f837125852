"""The MISRA record and complexity checkers (adcs_harness.evidence): parsing of cppcheck's XML, of the
suppression comments and of the tables of docs/deviations.md, and the comparison rules that make them fail."""

from __future__ import annotations

from pathlib import Path

import pytest

from adcs_harness.evidence import complexity, misra
from adcs_harness.evidence.flight import Function, FunctionIndex

DOC = """# x
<!-- misra-deviations -->
| Rule | Count | Scope | Why |
|---|---|---|---|
| 15.5 (single exit) | 3 | `fsw/src/a.c:f` (2), `fsw/src/a.c:g` | guard |
| 2.5 (unused macro) | 1 | `fsw/inc/adcs/a.h` | interface |

after the table
"""

FUNCS = [Function("fsw/src/a.c", "f", 1, 10, 3, 8, 10), Function("fsw/src/a.c", "g", 12, 20, 2, 7, 9)]


def _f(rule: str, file: str, line: int) -> misra.Finding:
    return misra.Finding(rule, file, line)


@pytest.mark.req("FSW-STD-01")
def test_doc_table_rows_counts_and_scopes() -> None:
    rows = misra.parse_doc_table(DOC)
    assert set(rows) == {"15.5", "2.5"}
    assert rows["15.5"].count == 3
    assert rows["15.5"].scope == {"fsw/src/a.c:f": 2, "fsw/src/a.c:g": 1}
    assert rows["2.5"].scope == {"fsw/inc/adcs/a.h": 1}
    with pytest.raises(ValueError):
        misra.parse_doc_table("| 15.5 | 1 | `x` | y |")


@pytest.mark.req("FSW-STD-01")
def test_parse_xml_rule_file_line(tmp_path: Path) -> None:
    xml = f"""<?xml version="1.0"?><results version="2"><cppcheck version="2.10"/><errors>
<error id="misra-c2012-15.5" severity="style" msg="m"><location file="{tmp_path}/fsw/src/a.c" line="7" column="5"/></error>
<error id="knownConditionTrueFalse" severity="style" msg="k"><location file="fsw/src/a.c" line="3" column="1"/></error>
<error id="missingIncludeSystem" severity="information" msg="i"/>
</errors></results>"""
    got = misra.parse_xml(xml, tmp_path)
    assert got == {_f("15.5", "fsw/src/a.c", 7), _f("knownConditionTrueFalse", "fsw/src/a.c", 3)}


@pytest.mark.req("FSW-STD-01")
def test_suppression_comment_targets(tmp_path: Path) -> None:
    src = tmp_path / "fsw" / "src" / "a.c"
    src.parent.mkdir(parents=True)
    src.write_text("int f(void)\n{\n    /* cppcheck-suppress misra-c2012-15.5 ; why */\n\n    return 1;\n"
                   "    return 2; /* cppcheck-suppress misra-c2012-15.5 */\n}\n")
    got = misra.suppression_comments(tmp_path, ["fsw/src/a.c"])
    assert got == [("15.5", "fsw/src/a.c", 5), ("15.5", "fsw/src/a.c", 6)]


@pytest.mark.req("FSW-STD-01")
def test_compare_passes_when_everything_matches() -> None:
    covered = [_f("15.5", "fsw/src/a.c", 3), _f("15.5", "fsw/src/a.c", 5), _f("15.5", "fsw/src/a.c", 14),
               _f("2.5", "fsw/inc/adcs/a.h", 9)]
    comments = [(f.rule, f.file, f.line) for f in covered]
    rec = misra.compare([], covered, comments, misra.parse_doc_table(DOC), FunctionIndex(FUNCS), "2.10")
    assert rec.errors == []
    ev = rec.evidence()
    assert ev["pass"] is True and ev["findings_unsuppressed"] == 0
    assert ev["findings_covered_by_deviations"] == len(covered)
    d155 = next(d for d in ev["deviations"] if d["rule"] == "15.5")
    assert d155 == {"rule": "15.5", "scope": ["fsw/src/a.c:f", "fsw/src/a.c:g"], "count": 3, "documented_count": 3,
                    "inline_suppressions": 3}


@pytest.mark.req("FSW-STD-01")
def test_compare_fails_on_each_mismatch() -> None:
    doc = misra.parse_doc_table(DOC)
    idx = FunctionIndex(FUNCS)
    base = [_f("15.5", "fsw/src/a.c", 3), _f("15.5", "fsw/src/a.c", 5), _f("15.5", "fsw/src/a.c", 14),
            _f("2.5", "fsw/inc/adcs/a.h", 9)]
    ok_comments = [(f.rule, f.file, f.line) for f in base]
    # an unsuppressed finding
    rec = misra.compare([_f("10.1", "fsw/src/a.c", 4)], base, ok_comments, doc, idx)
    assert any("unsuppressed finding: fsw/src/a.c:4: 10.1" in e for e in rec.errors)
    # a count that differs: one 15.5 more in g than documented
    extra = base + [_f("15.5", "fsw/src/a.c", 15)]
    rec = misra.compare([], extra, ok_comments + [("15.5", "fsw/src/a.c", 15)], doc, idx)
    assert any("rule 15.5: 4 suppressed findings, the document says 3" in e for e in rec.errors)
    assert any("fsw/src/a.c:g: 2 suppressed findings, the document says 1" in e for e in rec.errors)
    # a suppression of a rule the document does not list
    rec = misra.compare([], base + [_f("9.3", "fsw/src/a.c", 6)], ok_comments + [("9.3", "fsw/src/a.c", 6)], doc, idx)
    assert any("rule 9.3" in e and "no row" in e for e in rec.errors)
    # a suppression comment that covers nothing
    rec = misra.compare([], base, ok_comments + [("15.5", "fsw/src/a.c", 8)], doc, idx)
    assert any("suppression covers no finding: fsw/src/a.c:8" in e for e in rec.errors)
    assert rec.evidence()["pass"] is False


@pytest.mark.req("FSW-STD-02")
def test_complexity_justification_rules() -> None:
    funcs = [Function("fsw/src/a.c", "big", 1, 70, 16, 55, 70), Function("fsw/src/a.c", "small", 71, 80, 4, 9, 10)]
    ev, errors = complexity.evaluate(funcs, {}, {}, "lizard 1.26.2")
    assert ev["pass"] is False and ev["max_ccn"] == 16 and ev["functions_over_15"] == 1 and ev["justified"] == 0
    assert any("CCN 16 > 15" in e for e in errors) and any("70 lines > 60" in e for e in errors)
    doc = ("<!-- complexity-deviations -->\n| Function | CCN | Why |\n|---|---|---|\n| `fsw/src/a.c:big` | 16 | why |\n\n"
           "<!-- length-deviations -->\n| Function | Lines | Why |\n|---|---|---|\n| `fsw/src/a.c:big` | 70 | why |\n")
    ccn = complexity.parse_listed(doc, complexity.CCN_MARKER)
    length = complexity.parse_listed(doc, complexity.LENGTH_MARKER)
    ev, errors = complexity.evaluate(funcs, ccn, length, "lizard 1.26.2")
    assert errors == [] and ev["pass"] is True and ev["justified"] == 1
    assert ev["functions"][0] == {"file": "fsw/src/a.c", "function": "big", "ccn": 16, "nloc": 55,
                                  "justification": "why"}
    # a stale row (the function is now within the threshold) fails too
    ev, errors = complexity.evaluate(funcs[1:], ccn, {}, "lizard 1.26.2")
    assert any("not found" in e for e in errors)
