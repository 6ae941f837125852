"""Cyclomatic complexity and length of every flight-code function (lizard), against docs/deviations.md.

Every function must have CCN <= 15 (threshold) or be listed, with its CCN, in the complexity table of
docs/deviations.md; every function longer than 60 lines (Power of Ten rule 4, lizard's length: first to last
line) must be listed in its rule-4 table. Fails on an unlisted function, a listed CCN or length that differs
from the measured one, or a listed function that no longer needs it. Writes build/evidence/complexity.json.

Command line: python -m adcs_harness.evidence.complexity [--root DIR] (tools/complexity).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

from adcs_harness.evidence.flight import Function, functions
from adcs_harness.evidence.mdtable import table_after
from adcs_harness.paths import repo_root

THRESHOLD = 15
MAX_LINES = 60
CCN_MARKER = "<!-- complexity-deviations -->"
LENGTH_MARKER = "<!-- length-deviations -->"


@dataclass(frozen=True)
class Listed:
    """One row of a justification table: `file:function`, the figure it states, why."""

    place: str
    value: int
    why: str


def parse_listed(text: str, marker: str) -> dict[str, Listed]:
    """Rows | `file:function` | value | why | of the table that follows marker (empty if the marker is absent)."""
    rows: dict[str, Listed] = {}
    for cells in table_after(text, marker) or []:
        m = re.match(r"^`([^`]+)`$", cells[0])
        if m and len(cells) >= 3 and cells[1].isdigit():
            rows[m.group(1)] = Listed(m.group(1), int(cells[1]), cells[2])
    return rows
    started = False
    for line in text.split(marker, 1)[1].splitlines():
        s = line.strip()
        if not s.startswith("|"):
            if started:
                break
            continue
        started = True
        cells = [c.strip() for c in s.strip("|").split("|")]
        m = re.match(r"^`([^`]+)`$", cells[0])
        if m and len(cells) >= 3 and cells[1].isdigit():
            rows[m.group(1)] = Listed(m.group(1), int(cells[1]), cells[2])
    return rows


# Power of Ten rule 5: what counts as an assertion here, a runtime check that refuses or flags (NULL guards,
# finiteness and range checks, validation requirements, fault flags, error statuses, table rules).
_CHECK = re.compile(r"== NULL|!= NULL|adcs_req|adcs_isfinite|adcs_v3_isfinite|adcs_quat_isfinite|adcs_in_range|"
                    r"adcs_cov_in_range|ADCS_FAULT_|ADCS_E_(?:PARAM|INPUT|NUMERIC|STATE|NULL)|adcs_fin_ok|RULE_")


def assertion_density(root: Path, funcs: list[Function]) -> tuple[float, float, int]:
    """Checks per function over every function, per public (adcs_*) function of the units, and the number of
    functions with at least two (the rule asks for two per function on average)."""
    text: dict[str, list[str]] = {}
    counts: list[tuple[int, Function]] = []
    for f in funcs:
        lines = text.setdefault(f.file, (root / f.file).read_text().splitlines())
        counts.append((sum(len(_CHECK.findall(x)) for x in lines[f.start_line - 1 : f.end_line]), f))
    pub = [n for n, f in counts if f.name.startswith("adcs_") and f.file.endswith(".c")]
    total = sum(n for n, _ in counts)
    return (total / max(1, len(counts)), sum(pub) / max(1, len(pub)), sum(1 for n, _ in counts if n >= 2))


def place(f: Function) -> str:
    return f"{f.file}:{f.name}"


def evaluate(funcs: list[Function], ccn_listed: dict[str, Listed], len_listed: dict[str, Listed],
             tool: str) -> tuple[dict[str, object], list[str]]:
    """The evidence and the errors (empty when the check passes)."""
    errors: list[str] = []
    rows = []
    over = 0
    justified = 0
    seen = set()
    for f in funcs:
        p = place(f)
        seen.add(p)
        just = None
        if f.ccn > THRESHOLD:
            over += 1
            row = ccn_listed.get(p)
            if row is None:
                errors.append(f"{p}: CCN {f.ccn} > {THRESHOLD}, not justified in docs/deviations.md")
            elif row.value != f.ccn:
                errors.append(f"{p}: CCN {f.ccn}, docs/deviations.md says {row.value}")
            else:
                justified += 1
                just = row.why
        elif p in ccn_listed:
            errors.append(f"{p}: CCN {f.ccn} <= {THRESHOLD}, remove it from the complexity table")
        if f.length > MAX_LINES:
            row = len_listed.get(p)
            if row is None:
                errors.append(f"{p}: {f.length} lines > {MAX_LINES} (Power of Ten rule 4), not listed")
            elif row.value != f.length:
                errors.append(f"{p}: {f.length} lines, docs/deviations.md says {row.value}")
        elif p in len_listed:
            errors.append(f"{p}: {f.length} lines <= {MAX_LINES}, remove it from the rule-4 table")
        rows.append({"file": f.file, "function": f.name, "ccn": f.ccn, "nloc": f.nloc, "justification": just})
    for p in sorted((set(ccn_listed) | set(len_listed)) - seen):
        errors.append(f"{p}: listed in docs/deviations.md but not found")
    ev = {
        "tool": tool,
        "threshold": THRESHOLD,
        "max_ccn": max((f.ccn for f in funcs), default=0),
        "functions_over_15": over,
        "justified": justified,
        "functions": rows,
        "pass": not errors,
    }
    return ev, errors


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="complexity", description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, help="repository root (default: the checkout found as adcs finds it: "
                    "$ADCS_ROOT, the one holding this package, or a parent of the working folder)")
    args = ap.parse_args(argv)
    root = (args.root or repo_root()).resolve()
    funcs = functions(root)
    doc = (root / "docs" / "deviations.md").read_text()
    ev, errors = evaluate(funcs, parse_listed(doc, CCN_MARKER), parse_listed(doc, LENGTH_MARKER),
                          f"lizard {version('lizard')}")
    out = root / "build" / "evidence" / "complexity.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(ev, indent=2) + "\n")
    worst = sorted(funcs, key=lambda f: (-f.ccn, place(f)))[:5]
    print("highest CCN: " + ", ".join(f"{place(f)} {f.ccn}" for f in worst))
    longest = sorted(funcs, key=lambda f: (-f.length, place(f)))[:3]
    print("longest: " + ", ".join(f"{place(f)} {f.length} lines" for f in longest))
    per_fn, per_api, two = assertion_density(root, funcs)
    print(f"runtime checks (Power of Ten rule 5): {per_fn:.2f} per function, {per_api:.2f} per public function "
          f"of the units, {two} of {len(funcs)} functions with two or more")
    for e in errors:
        print(f"complexity: {e}", file=sys.stderr)
    print(f"{ev['tool']}, {len(funcs)} functions, max CCN {ev['max_ccn']}, {ev['functions_over_15']} over "
          f"{THRESHOLD} ({ev['justified']} justified): {'PASS' if ev['pass'] else 'FAIL'} ({out.relative_to(root)})")
    return 0 if ev["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
