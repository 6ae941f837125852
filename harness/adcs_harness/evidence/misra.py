"""MISRA C:2012 record of the flight code: cppcheck + MISRA addon with no global suppression, every deviation
an inline suppression recorded in docs/deviations.md, and the counts checked against that table.

cppcheck runs twice per numeric variant: without --inline-suppr (every finding) and with it (what is left).
A finding is one (rule, file, line) over the three variants. The difference of the two runs is what the
inline suppressions cover; it must match the machine-readable table of docs/deviations.md rule by rule and
scope by scope (file:function, or the file for findings outside a function). The check fails when a finding
is left unsuppressed, when a suppression comment covers no finding or a rule or place the document does not
list, or when a count differs. Writes build/evidence/misra.json.

Command line: ``python -m adcs_harness.evidence.misra [--root DIR] [--table]`` (tools/static_check).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from adcs_harness.evidence.flight import FLIGHT_UNITS, INCLUDE_DIRS, VARIANTS, FunctionIndex, flight_files, functions
from adcs_harness.evidence.mdtable import table_after
from adcs_harness.paths import repo_root

TABLE_MARKER = "<!-- misra-deviations -->"
_MISRA_ID = re.compile(r"^misra-c2012-(\d+\.\d+)$")
_SUPPRESS = re.compile(r"cppcheck-suppress\s+([A-Za-z0-9_.\-]+)")
_SCOPE = re.compile(r"`([^`]+)`(?:\s*\((\d+)\))?")


@dataclass(frozen=True)
class Finding:
    """One cppcheck finding: rule ("15.5" for MISRA, else cppcheck's id), repository-relative file, line."""

    rule: str
    file: str
    line: int
    message: str = field(default="", compare=False)


@dataclass
class DocRow:
    """One row of the deviation table: rule, its count and its scope (place -> count)."""

    rule: str
    count: int
    scope: dict[str, int]


def rule_of(cppcheck_id: str) -> str:
    """'misra-c2012-15.5' -> '15.5'; any other id stays as it is."""
    m = _MISRA_ID.match(cppcheck_id)
    return m.group(1) if m else cppcheck_id


def cppcheck_version(exe: str = "cppcheck") -> str:
    """'2.10' from 'Cppcheck 2.10'."""
    out = subprocess.run([exe, "--version"], capture_output=True, text=True, check=True).stdout
    return out.strip().split()[-1]


def parse_xml(text: str, root: Path) -> set[Finding]:
    """Findings of a cppcheck --xml --xml-version=2 report (paths made repository-relative)."""
    found: set[Finding] = set()
    for err in ET.fromstring(text).iter("error"):
        ident = err.get("id", "")
        if ident in ("missingIncludeSystem", "checkersReport"):
            continue
        locs = err.findall("location")
        if not locs:
            found.add(Finding(rule_of(ident), "", 0, err.get("msg", "")))
            continue
        loc = locs[-1]  # the primary location is the last one
        path = Path(loc.get("file", ""))
        rel = path.resolve().relative_to(root).as_posix() if path.is_absolute() else path.as_posix()
        found.add(Finding(rule_of(ident), rel, int(loc.get("line", "0")), err.get("msg", "")))
    return found


# The fixed-point layer is compiled in the fix variant only (adcs_real.h includes the header for ADCS_REAL_FIX,
# the unit is empty otherwise). The addon reads every #define of a file, also those of a block the variant's
# preprocessor skips, and reports them as unused (2.5): in f64 / f32 such findings in these files are dropped.
FIX_ONLY_FILES: tuple[str, ...] = ("fsw/inc/adcs/adcs_real_fix.h", "fsw/src/adcs_real_fix.c")


def applicable(f: Finding, define: str) -> bool:
    """False for a finding of a skipped preprocessor block (2.5 in the fixed-point files outside fix)."""
    return not (define != "ADCS_REAL_FIX" and f.rule == "2.5" and f.file in FIX_ONLY_FILES)


def run_cppcheck(root: Path, define: str, inline_suppr: bool, exe: str = "cppcheck") -> set[Finding]:
    """One cppcheck run over the flight units for one variant; no suppression list, ever."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "report.xml"
        cmd = [exe, "-q", "--std=c99", "--enable=warning,style,portability", "--addon=misra", "--xml",
               "--xml-version=2", f"--output-file={out}", f"-D{define}"]
        cmd += ["--inline-suppr"] if inline_suppr else []
        for inc in INCLUDE_DIRS:
            cmd += ["-I", inc]
        cmd += list(FLIGHT_UNITS)
        proc = subprocess.run(cmd, cwd=root, capture_output=True, text=True)
        if proc.returncode != 0 or not out.is_file():
            raise RuntimeError(f"cppcheck failed ({define}): {proc.stderr.strip()}")
        return {f for f in parse_xml(out.read_text(), root) if applicable(f, define)}


def place(idx: FunctionIndex, file: str, line: int) -> str:
    """Scope entry of a line: 'file:function', or 'file' outside functions."""
    fn = idx.at(file, line)
    return f"{file}:{fn}" if fn else file


def suppression_comments(root: Path, files: list[str]) -> list[tuple[str, str, int]]:
    """(rule, file, target line) of every inline suppression comment: the comment's own line when it follows
    code, else the next line that is neither blank nor a comment (cppcheck's rule)."""
    out: list[tuple[str, str, int]] = []
    for rel in files:
        lines = (root / rel).read_text().splitlines()
        for k, text in enumerate(lines):
            for m in _SUPPRESS.finditer(text):
                before = text[: text.find("cppcheck-suppress")].strip()
                own_line = before in ("//", "/*", "")
                target = k + 1
                if own_line:
                    target = k + 2
                    while target <= len(lines):
                        nxt = lines[target - 1].strip()
                        if nxt and not nxt.startswith(("//", "/*", "*")):
                            break
                        target += 1
                out.append((rule_of(m.group(1)), rel, target))
    return out


def parse_doc_table(text: str) -> dict[str, DocRow]:
    """The deviation table that follows TABLE_MARKER: | Rule | Count | Scope | Why |, one row per rule."""
    table = table_after(text, TABLE_MARKER)
    if table is None:
        raise ValueError(f"docs/deviations.md: no {TABLE_MARKER} before the deviation table")
    rows: dict[str, DocRow] = {}
    for cells in table:
        m = re.match(r"^(\d+\.\d+)", cells[0])
        if not m or len(cells) < 4:
            continue  # header or separator
        scope = {e.group(1): int(e.group(2) or 1) for e in _SCOPE.finditer(cells[2])}
        rows[m.group(1)] = DocRow(m.group(1), int(cells[1]), scope)
    return rows


@dataclass
class Record:
    """Result of the whole check."""

    version: str
    unsuppressed: list[Finding]
    covered: dict[str, Counter[str]]           # rule -> place -> findings the suppressions cover
    comments: dict[str, Counter[str]]          # rule -> place -> suppression comments
    documented: dict[str, DocRow]
    errors: list[str]

    @property
    def passed(self) -> bool:
        return not self.errors

    def evidence(self) -> dict[str, object]:
        rules = sorted(set(self.covered) | set(self.documented) | set(self.comments), key=_rule_key)
        devs = []
        for r in rules:
            doc = self.documented.get(r)
            devs.append({
                "rule": r,
                "scope": sorted(self.covered.get(r, Counter())),
                "count": sum(self.covered.get(r, Counter()).values()),
                "documented_count": doc.count if doc else 0,
                "inline_suppressions": sum(self.comments.get(r, Counter()).values()),
            })
        return {
            "cppcheck": self.version,
            "findings_unsuppressed": len(self.unsuppressed),
            "findings_covered_by_deviations": sum(sum(c.values()) for c in self.covered.values()),
            "deviations": devs,
            "pass": self.passed,
        }


def _rule_key(rule: str) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in rule.split("."))
    except ValueError:
        return (999,)


def compare(unsuppressed: list[Finding], covered_f: list[Finding], comments: list[tuple[str, str, int]],
            documented: dict[str, DocRow], idx: FunctionIndex, version: str = "") -> Record:
    """Compare the measured findings and suppression comments with the document; errors say what differs."""
    errors: list[str] = []
    for f in unsuppressed:
        errors.append(f"unsuppressed finding: {f.file}:{f.line}: {f.rule} {f.message}".rstrip())
    covered: dict[str, Counter[str]] = {}
    for f in covered_f:
        covered.setdefault(f.rule, Counter())[place(idx, f.file, f.line)] += 1
    by_comment: dict[str, Counter[str]] = {}
    covered_at = {(f.rule, f.file, f.line) for f in covered_f}
    for rule, file, line in comments:
        by_comment.setdefault(rule, Counter())[place(idx, file, line)] += 1
        if (rule, file, line) not in covered_at:
            errors.append(f"suppression covers no finding: {file}:{line}: {rule}")
    for rule in sorted(set(covered) | set(by_comment) | set(documented), key=_rule_key):
        got = covered.get(rule, Counter())
        doc = documented.get(rule)
        if doc is None:
            errors.append(f"rule {rule}: {sum(got.values())} suppressed findings, no row in docs/deviations.md")
            continue
        if sum(got.values()) != doc.count:
            errors.append(f"rule {rule}: {sum(got.values())} suppressed findings, the document says {doc.count}")
        if sum(doc.scope.values()) != doc.count:
            errors.append(f"rule {rule}: the scope entries add up to {sum(doc.scope.values())}, count {doc.count}")
        for p in sorted(set(got) | set(doc.scope)):
            if got.get(p, 0) != doc.scope.get(p, 0):
                errors.append(f"rule {rule}: {p}: {got.get(p, 0)} suppressed findings, the document says "
                              f"{doc.scope.get(p, 0)}")
        n_comments = sum(by_comment.get(rule, Counter()).values())
        if n_comments != sum(got.values()):
            errors.append(f"rule {rule}: {n_comments} suppression comments for {sum(got.values())} findings")
    return Record(version, unsuppressed, covered, by_comment, documented, errors)


def check(root: Path, exe: str = "cppcheck") -> Record:
    """Run cppcheck for every variant with and without the inline suppressions and compare with the document."""
    every: set[Finding] = set()
    left: set[Finding] = set()
    for define in VARIANTS:
        every |= run_cppcheck(root, define, False, exe)
        left |= run_cppcheck(root, define, True, exe)
    files = flight_files(root)
    idx = FunctionIndex(functions(root, files))
    covered = sorted(every - left, key=lambda f: (f.file, f.line, f.rule))
    documented = parse_doc_table((root / "docs" / "deviations.md").read_text())
    unsuppressed = sorted(left, key=lambda f: (f.file, f.line, f.rule))
    return compare(unsuppressed, covered, suppression_comments(root, files), documented, idx,
                   cppcheck_version(exe))


def table_rows(rec: Record) -> str:
    """The measured Rule / Count / Scope cells, to paste into the document after a change (reasons kept)."""
    lines = []
    for r in sorted(rec.covered, key=_rule_key):
        scope = ", ".join(f"`{p}` ({n})" if n != 1 else f"`{p}`" for p, n in sorted(rec.covered[r].items()))
        lines.append(f"| {r} | {sum(rec.covered[r].values())} | {scope} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="misra", description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, help="repository root (default: the checkout found as adcs finds it: "
                    "$ADCS_ROOT, the one holding this package, or a parent of the working folder)")
    ap.add_argument("--cppcheck", default="cppcheck", help="cppcheck executable")
    ap.add_argument("--table", action="store_true", help="also print the measured table cells")
    args = ap.parse_args(argv)
    root = (args.root or repo_root()).resolve()
    if shutil.which(args.cppcheck) is None:
        print("static_check: cppcheck not installed (run tools/bootstrap)", file=sys.stderr)
        return 2
    rec = check(root, args.cppcheck)
    ev = rec.evidence()
    out = root / "build" / "evidence" / "misra.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(ev, indent=2) + "\n")
    for d in ev["deviations"]:  # type: ignore[union-attr]
        print(f"MISRA {d['rule']}: {d['count']} findings covered by {d['inline_suppressions']} inline "
              f"suppressions, documented {d['documented_count']}")
    if args.table:
        print(table_rows(rec))
    for e in rec.errors:
        print(f"static_check: {e}", file=sys.stderr)
    print(f"cppcheck {rec.version} + MISRA addon, {', '.join(VARIANTS)}: {ev['findings_unsuppressed']} "
          f"unsuppressed, {ev['findings_covered_by_deviations']} covered by deviations: "
          f"{'PASS' if rec.passed else 'FAIL'} ({out.relative_to(root)})")
    return 0 if rec.passed else 1


if __name__ == "__main__":
    sys.exit(main())
