"""Requirements traced to test cases and to the results of a test run (docs/requirements.md, docs/review.md).

The tags are read from the test sources (the conventions of docs/requirements.md):

- CMocka ``ADCS_REQUIREMENT("ID, ID");`` inside a case; the cases are those a runner registers with
  ``cmocka_unit_test*(...)``; a file under tests/fsw gives one runner per numeric variant (``<file>_<variant>``);
- GoogleTest ``RecordProperty("req", "ID, ID");`` inside ``TEST(Suite, Name)``; the case is ``Suite.Name``;
- pytest ``@pytest.mark.req("ID", ...)`` on a test, a class, or ``pytestmark`` of the module; the case is the
  node id (``tests/harness/test_x.py::test_y``, with its parameters when the results have them);
- a plain ctest command: the labels ``REQ:ID`` of the entry (``ctest --show-only=json-v1``).

The results are JUnit XML files in a results folder (default build/dev/evidence/junit): ``cmocka/<runner>.xml``
(CMOCKA_MESSAGE_OUTPUT=XML), ``pytest/*.xml`` (--junitxml), ``ctest/*.xml`` (ctest --output-junit) and
optionally ``gtest/*.xml`` (--gtest_output=xml:). A tagged case with no result is "missing"; a skipped case is
never a pass.
"""

from __future__ import annotations

import argparse
import ast
import json
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

from ..paths import repo_root

ID_RE = re.compile(r"^[A-Z][A-Z0-9]*(?:-[A-Z0-9]+)*-\d+$")
VARIANTS_DEFAULT = ("f64", "f32", "fix")
STATUS_ORDER = {"fail": 3, "pass": 2, "skip": 1, "missing": 0}


class TraceInputError(ValueError):
    """An input of the trace (requirements document, a results file) cannot be read; the message names it."""


@dataclass
class Requirement:
    id: str
    text: str
    parent: str | None
    section: str


@dataclass
class TestCase:
    id: str
    kind: str  # cmocka | gtest | pytest | ctest
    reqs: list[str]
    source: str  # file (relative to the repository) the tags come from
    status: str = "missing"
    message: str = ""


@dataclass
class SourceTags:
    """Tags found in the test sources; ``cases`` are the test cases the sources register."""

    cases: dict[str, TestCase] = field(default_factory=dict)
    pytest_functions: dict[str, TestCase] = field(default_factory=dict)  # base node id -> case template


# ----------------------------------------------------------------------------------------------------------
# requirements document

def _cells(line: str) -> list[str]:
    body = line.strip()
    if body.startswith("|"):
        body = body[1:]
    if body.endswith("|") and not body.endswith("\\|"):
        body = body[:-1]
    return [c.strip() for c in re.split(r"(?<!\\)\|", body)]


def parse_requirements(path: Path) -> dict[str, Requirement]:
    """Every table row of the document whose first column is an ID (columns found by their header)."""
    if not path.is_file():
        raise TraceInputError(f"{path}: requirements document not found")
    lines = path.read_text(encoding="utf-8").splitlines()
    reqs: dict[str, Requirement] = {}
    cols: dict[str, int] | None = None
    section = ""
    for i, line in enumerate(lines):
        if line.startswith("#"):
            section = line.lstrip("#").strip()
            cols = None
            continue
        if not line.startswith("|"):
            cols = None
            continue
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if re.match(r"^\|\s*:?-{3,}", nxt):  # header row
            names = [c.lower() for c in _cells(line)]
            cols = {}
            for k, n in enumerate(names):
                if n in ("id", "tag"):
                    cols["id"] = k
                elif n == "requirement":
                    cols["text"] = k
                elif n == "parent":
                    cols["parent"] = k
            if "id" not in cols or "text" not in cols:
                cols = None
            continue
        if cols is None or re.match(r"^\|\s*:?-{3,}", line):
            continue
        cells = _cells(line)
        rid = cells[cols["id"]] if cols["id"] < len(cells) else ""
        if not ID_RE.match(rid):
            continue
        if rid in reqs:
            raise TraceInputError(f"{path}:{i + 1}: requirement {rid} defined twice")
        text = cells[cols["text"]] if cols["text"] < len(cells) else ""
        parent = None
        if "parent" in cols and cols["parent"] < len(cells):
            p = cells[cols["parent"]].strip("` ")
            parent = p if ID_RE.match(p) else None
        reqs[rid] = Requirement(rid, text.replace("\\|", "|"), parent, section)
    if not reqs:
        raise TraceInputError(f"{path}: no requirement table (columns ID, Requirement[, Tests, Parent])")
    return reqs


# ----------------------------------------------------------------------------------------------------------
# tags in the sources

def _split_ids(text: str) -> list[str]:
    return [t.strip() for t in re.split(r"[,\s]+", text) if t.strip()]


def _c_bodies(src: str, head: re.Pattern[str]) -> Iterable[tuple[re.Match[str], str]]:
    """(match of the head, body text) of each brace-delimited definition after a head match."""
    for m in head.finditer(src):
        depth, k = 0, m.end() - 1
        while k < len(src):
            ch = src[k]
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
                if depth == 0:
                    break
            elif ch == '"':  # skip a string literal (braces inside strings)
                k += 1
                while k < len(src) and src[k] != '"':
                    k += 2 if src[k] == "\\" else 1
            k += 1
        yield m, src[m.end():k]


_CMOCKA_FN = re.compile(r"^(?:static\s+)?void\s+(\w+)\s*\(\s*void\s*\*\*\s*\w*\s*\)\s*\{", re.M)
_CMOCKA_REG = re.compile(r"cmocka_unit_test\w*\s*\(\s*(\w+)")
_CMOCKA_TAG = re.compile(r'ADCS_REQUIREMENT\s*\(\s*"([^"]*)"\s*\)')
_GTEST_FN = re.compile(r"^TEST(?:_F)?\(\s*(\w+)\s*,\s*(\w+)\s*\)\s*\{", re.M)
_GTEST_TAG = re.compile(r'RecordProperty\s*\(\s*"req"\s*,\s*"([^"]*)"\s*\)')


def cmocka_cases(path: Path, rel: str, variants: Iterable[str], runners_seen: frozenset[str] = frozenset()
                 ) -> list[TestCase]:
    """The cases of one CMocka source. A file under tests/fsw is one runner per variant; another file is too when
    the build defines its per-variant runners (runners_seen: the executables of the ctest entries labelled cmocka;
    e.g. tests/lcm/test_app_codec.c), else it is one runner. With the build's list, only the variants it builds
    count (the fixed-point primitives: fix only); a runner it builds without results has its cases "missing"."""
    src = path.read_text(encoding="utf-8")
    registered = _CMOCKA_REG.findall(src)
    if not registered:
        return []
    tags: dict[str, list[str]] = {}
    for m, body in _c_bodies(src, _CMOCKA_FN):
        ids = [i for t in _CMOCKA_TAG.findall(body) for i in _split_ids(t)]
        tags.setdefault(m.group(1), [])
        tags[m.group(1)] += [i for i in ids if i not in tags[m.group(1)]]
    variants = tuple(variants)
    per_variant = (path.parent.name == "fsw") or any(f"{path.stem}_{v}" in runners_seen for v in variants)
    runners = [f"{path.stem}_{v}" for v in variants] if per_variant else [path.stem]
    built = [r for r in runners if r in runners_seen]
    if per_variant and built:
        runners = built  # a runner the build defines for some variants only (the fixed-point primitives: fix)
    return [TestCase(f"{r}::{case}", "cmocka", list(tags.get(case, [])), rel)
            for r in runners for case in registered]


def gtest_cases(path: Path, rel: str) -> list[TestCase]:
    src = path.read_text(encoding="utf-8")
    out = []
    for m, body in _c_bodies(src, _GTEST_FN):
        ids = [i for t in _GTEST_TAG.findall(body) for i in _split_ids(t)]
        out.append(TestCase(f"{m.group(1)}.{m.group(2)}", "gtest", ids, rel))
    return out


def _mark_ids(node: ast.expr) -> list[str]:
    """IDs of pytest.mark.req(...) calls in a decorator or pytestmark value (a call or a list of calls)."""
    calls = node.elts if isinstance(node, (ast.List, ast.Tuple)) else [node]
    ids: list[str] = []
    for c in calls:
        if (isinstance(c, ast.Call) and isinstance(c.func, ast.Attribute) and c.func.attr == "req"
                and isinstance(c.func.value, ast.Attribute) and c.func.value.attr == "mark"):
            for a in c.args:
                if isinstance(a, ast.Constant) and isinstance(a.value, str):
                    ids += _split_ids(a.value)
    return ids


def _pytestmark(body: list[ast.stmt]) -> list[str]:
    ids: list[str] = []
    for st in body:
        if isinstance(st, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "pytestmark" for t in st.targets):
            ids += _mark_ids(st.value)
    return ids


def pytest_cases(path: Path, rel: str) -> list[TestCase]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    module = _pytestmark(tree.body)
    out = []

    def fn_ids(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> list[str]:
        return [i for d in fn.decorator_list for i in _mark_ids(d)]

    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name.startswith("test"):
            out.append(TestCase(f"{rel}::{node.name}", "pytest", _dedup(module + fn_ids(node)), rel))
        elif isinstance(node, ast.ClassDef) and node.name.startswith("Test"):
            cls = module + [i for d in node.decorator_list for i in _mark_ids(d)] + _pytestmark(node.body)
            for sub in node.body:
                if isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef)) and sub.name.startswith("test"):
                    out.append(TestCase(f"{rel}::{node.name}::{sub.name}", "pytest",
                                        _dedup(cls + fn_ids(sub)), rel))
    return out


def _dedup(ids: list[str]) -> list[str]:
    return list(dict.fromkeys(ids))


def scan_sources(root: Path, variants: Iterable[str] = VARIANTS_DEFAULT,
                 runners_seen: frozenset[str] = frozenset()) -> SourceTags:
    """Every test case the test sources define, with its tags (runners_seen: the CMocka runners with results)."""
    tags = SourceTags()
    tests = root / "tests"
    variants = tuple(variants)
    for p in sorted(tests.rglob("*.c")):
        if "common" in p.relative_to(tests).parts:
            continue
        for c in cmocka_cases(p, str(p.relative_to(root)), variants, runners_seen):
            tags.cases[c.id] = c
    for p in sorted(tests.rglob("test_*.cpp")):
        for c in gtest_cases(p, str(p.relative_to(root))):
            tags.cases[c.id] = c
    for p in sorted(tests.rglob("test_*.py")):
        for c in pytest_cases(p, str(p.relative_to(root))):
            tags.pytest_functions[c.id] = c
    return tags


# ----------------------------------------------------------------------------------------------------------
# ctest entries (labels) and results

def ctest_entries(build: Path | None, results: Path) -> list[dict[str, Any]]:
    """ctest's own description of its entries: results/ctest-tests.json if present, else ctest --show-only."""
    saved = results / "ctest-tests.json"
    if saved.is_file():
        text = saved.read_text(encoding="utf-8")
    elif build is not None and (build / "CTestTestfile.cmake").is_file():
        r = subprocess.run(["ctest", "--show-only=json-v1", "--test-dir", str(build)], capture_output=True,
                           text=True, check=False)
        if r.returncode != 0:
            raise TraceInputError(f"ctest --show-only=json-v1 --test-dir {build} failed: {r.stderr.strip()}")
        text = r.stdout
    else:
        return []
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise TraceInputError(f"ctest test list: not JSON ({exc})") from exc
    out = []
    for t in doc.get("tests", []):
        props = {p["name"]: p["value"] for p in t.get("properties", [])}
        labels = props.get("LABELS", [])
        cmd = t.get("command") or []
        out.append({"name": t["name"], "labels": labels if isinstance(labels, list) else [labels],
                    "setup": "FIXTURES_SETUP" in props, "exe": Path(cmd[0]).name if cmd else ""})
    return out


def _read_xml(path: Path) -> ET.Element:
    text = path.read_text(encoding="utf-8", errors="replace")
    # CMocka appends one document per group to the same file: wrap them under one root.
    text = re.sub(r"<\?xml[^>]*\?>", "", text)
    try:
        return ET.fromstring(f"<adcs-results>{text}</adcs-results>")
    except ET.ParseError as exc:
        raise TraceInputError(f"{path}: malformed JUnit XML ({exc})") from exc


def _junit_status(tc: ET.Element) -> tuple[str, str]:
    for tag in ("failure", "error"):
        e = tc.find(tag)
        if e is not None:
            return "fail", (e.get("message") or (e.text or "")).strip()[:500]
    if tc.find("skipped") is not None:
        e = tc.find("skipped")
        return "skip", ((e.get("message") if e is not None else "") or "").strip()
    st = tc.get("status")  # ctest: run | fail | notrun | disabled
    if st is not None and st != "run":
        return ("fail" if st == "fail" else "skip"), st
    return "pass", ""


def _merge(old: tuple[str, str] | None, new: tuple[str, str]) -> tuple[str, str]:
    """Several results for one case (two runs): a failure wins, then a pass, then a skip."""
    if old is None or STATUS_ORDER[new[0]] > STATUS_ORDER[old[0]]:
        return new
    return old


def read_results(results: Path, pytest_files: dict[str, str]) -> dict[str, tuple[str, str]]:
    """Test case id -> (status, message) from every JUnit file of the results folder."""
    out: dict[str, tuple[str, str]] = {}

    def put(key: str, val: tuple[str, str]) -> None:
        out[key] = _merge(out.get(key), val)

    for p in sorted((results / "cmocka").glob("*.xml")):
        for tc in _read_xml(p).iter("testcase"):
            put(f"{p.stem}::{tc.get('name')}", _junit_status(tc))
    for p in sorted((results / "pytest").glob("*.xml")):
        for tc in _read_xml(p).iter("testcase"):
            put(pytest_node_id(tc.get("classname") or "", tc.get("name") or "", pytest_files),
                _junit_status(tc))
    for p in sorted((results / "gtest").glob("*.xml")):
        for tc in _read_xml(p).iter("testcase"):
            suite = tc.get("classname") or ""
            if tc.get("result") == "skipped" or tc.get("status") == "notrun":
                put(f"{suite}.{tc.get('name')}", ("skip", ""))
            else:
                put(f"{suite}.{tc.get('name')}", _junit_status(tc))
    for p in sorted((results / "ctest").glob("*.xml")):
        for tc in _read_xml(p).iter("testcase"):
            put(f"ctest:{tc.get('name')}", _junit_status(tc))
    return out


def pytest_node_id(classname: str, name: str, pytest_files: dict[str, str]) -> str:
    """pytest's JUnit classname (dotted, relative to its rootdir) and name back to a node id of the repository."""
    parts = classname.split(".") if classname else []
    for k in range(len(parts), 0, -1):
        cand = "/".join(parts[:k]) + ".py"
        hit = cand if cand in pytest_files.values() else None
        if hit is None:  # rootdir was below the repository: find the file by its tail
            tails = sorted({f for f in pytest_files.values() if f.endswith("/" + cand) or f == cand})
            hit = tails[0] if len(tails) == 1 else None
        if hit is not None:
            return "::".join([hit, *parts[k:], name])
    return "::".join([classname.replace(".", "/") + ".py", name]) if classname else name


# ----------------------------------------------------------------------------------------------------------
# the trace

def collect_cases(root: Path, results: Path, build: Path | None,
                  variants: Iterable[str] = VARIANTS_DEFAULT, also: Iterable[Path] = ()) -> list[TestCase]:
    """Every test case (from the sources, the ctest entries of build and of the other build trees `also`, and the
    results) with its tags and status."""
    entries = ctest_entries(build, results)
    for extra in also:  # e.g. the fuzz preset's tree: its regression replays are ctest entries there
        entries += ctest_entries(extra, extra / "evidence" / "no-saved-list")
    runners_seen = frozenset(e["exe"] for e in entries if "cmocka" in e["labels"] and e.get("exe"))
    src = scan_sources(root, variants, runners_seen)
    pytest_files = {k: c.source for k, c in src.pytest_functions.items()}
    res = read_results(results, pytest_files)
    cases: dict[str, TestCase] = dict(src.cases)

    # pytest: a function gives one case per result (parameters), or one "missing" case without any.
    for base, c in src.pytest_functions.items():
        hits = [k for k in res if k == base or (k.startswith(base + "[") and k.endswith("]"))]
        for k in hits or [base]:
            cases[k] = TestCase(k, "pytest", list(c.reqs), c.source)
    # ctest: plain commands are test cases (tags: labels REQ:ID); CMocka runners and pytest entries hold
    # cases of their own; GoogleTest entries are the gtest cases (status from ctest when no gtest XML).
    gtest_ids = {k for k, c in cases.items() if c.kind == "gtest"}
    for e in entries:
        name, labels = e["name"], e["labels"]
        if e["setup"] or "cmocka" in labels or "pytest" in labels or name in gtest_ids:
            continue
        reqs = [lab[4:] for lab in labels if lab.startswith("REQ:")]
        # a benchmark that asserts nothing prints figures: a measurement, not a test case
        kind = "measurement" if "bench" in labels and not reqs else "ctest"
        cases[f"ctest:{name}"] = TestCase(name, kind, reqs, "ctest")
    for k, c in cases.items():
        key = k if c.kind != "gtest" else c.id
        hit = res.get(key) or (res.get(f"ctest:{c.id}") if c.kind == "gtest" else None)
        if hit is not None:
            c.status, c.message = hit
    # results of cases no source defines (a renamed test, a stale file): listed, untagged
    known = set(cases) | {f"ctest:{c.id}" for c in cases.values() if c.kind == "gtest"}
    for k, (st, msg) in res.items():
        if k in known or k.startswith("ctest:"):
            continue  # ctest entries: the test list above says which ones are test cases
        cid = k[6:] if k.startswith("ctest:") else k
        cases[k] = TestCase(cid, "result", [], "results", st, msg)
    return sorted(cases.values(), key=lambda c: c.id)


def trace(reqs: dict[str, Requirement], cases: list[TestCase]) -> dict[str, Any]:
    """The matrix and its verdict (the keys of build/evidence/requirements.json)."""
    by_req: dict[str, list[TestCase]] = {r: [] for r in reqs}
    unknown: dict[str, list[str]] = {}
    for c in cases:
        for r in c.reqs:
            if r in by_req:
                by_req[r].append(c)
            else:
                unknown.setdefault(r, []).append(c.id)
    children: dict[str, list[str]] = {r: [] for r in reqs}
    bad_parents = []
    for r in reqs.values():
        if r.parent is not None:
            if r.parent in children:
                children[r.parent].append(r.id)
            else:
                bad_parents.append(r.id)
                unknown.setdefault(r.parent, []).append(f"parent of {r.id}")

    status: dict[str, str] = {}

    def evaluate(rid: str, seen: tuple[str, ...] = ()) -> str:
        if rid in status:
            return status[rid]
        if rid in seen:  # a parent cycle in the document
            return "fail"
        sts = [c.status for c in by_req[rid]]
        kids = [evaluate(k, seen + (rid,)) for k in children[rid]]
        if not sts and not kids:
            st = "untraced"
        elif "fail" in sts or any(k != "pass" for k in kids):
            st = "fail"
        elif sts and "pass" not in sts:
            st = "fail"  # tagged cases, none passed (skipped or missing)
        else:
            st = "pass"
        status[rid] = st
        return st

    for rid in reqs:
        evaluate(rid)
    matrix = [{"id": r.id, "parent": r.parent, "text": r.text, "section": r.section,
               "tests": [{"id": c.id, "status": c.status} for c in by_req[r.id]],
               "children": children[r.id], "status": status[r.id]} for r in reqs.values()]
    untraced = [r for r in reqs if status[r] == "untraced"]
    failing = [r for r in reqs if status[r] == "fail"]
    measurements = [c.id for c in cases if c.kind == "measurement"]
    cases = [c for c in cases if c.kind != "measurement"]
    without = [c.id for c in cases if not c.reqs]
    doc: dict[str, Any] = {
        "total": len(reqs),
        "traced": len(reqs) - len(untraced),
        "passing": sum(1 for r in reqs if status[r] == "pass"),
        "untraced_requirements": untraced,
        "failing_requirements": failing,
        "tests_without_requirement": without,
        "unknown_ids": sorted(unknown),
        "unknown_id_uses": {k: v for k, v in sorted(unknown.items())},
        "test_cases": len(cases),
        "test_cases_passing": sum(1 for c in cases if c.status == "pass"),
        "failing_tests": [{"id": c.id, "message": c.message} for c in cases if c.status == "fail"],
        "measurements": measurements,
        "matrix": matrix,
    }
    doc["pass"] = not (untraced or failing or without or unknown)
    return doc


# ----------------------------------------------------------------------------------------------------------
# outputs

def _compact(ids: list[str]) -> list[str]:
    """CMocka cases of every variant in one: test_adcs_ekf_{f64,f32,fix}::test_x."""
    groups: dict[str, list[str]] = {}
    order: list[str] = []
    for i in ids:
        m = re.match(r"^(\w+?)_(f64|f32|fix)::(\w+)$", i)
        key = f"{m.group(1)}_{{}}::{m.group(3)}" if m else i
        if key not in groups:
            groups[key] = []
            order.append(key)
        if m:
            groups[key].append(m.group(2))
    out = []
    for k in order:
        v = sorted(groups[k], key=lambda x: VARIANTS_DEFAULT.index(x))
        out.append(k.replace("{}", v[0] if len(v) == 1 else "{" + ",".join(v) + "}") if v else k)
    return out


def markdown(doc: dict[str, Any]) -> str:
    lines = ["# Requirements trace", "",
             f"{doc['total']} requirements, {doc['traced']} traced, {doc['passing']} passing; "
             f"{doc['test_cases']} test cases, {doc['test_cases_passing']} passing. Verdict: "
             f"{'PASS' if doc['pass'] else 'FAIL'}.", ""]
    for title, key in (("Untraced requirements", "untraced_requirements"),
                       ("Failing requirements", "failing_requirements"),
                       ("Test cases naming no requirement", "tests_without_requirement"),
                       ("Unknown requirement IDs in tags", "unknown_ids")):
        if doc[key]:
            lines += [f"**{title}:** " + ", ".join(f"`{x}`" for x in doc[key]), ""]
    lines += ["| ID | Parent | Status | Requirement | Test cases (status) |", "|---|---|---|---|---|"]
    for m in doc["matrix"]:
        tests = ", ".join(f"`{t['id']}` {t['status']}" for t in m["tests"]) or "—"
        if m["children"]:
            tests += "; derived: " + ", ".join(m["children"])
        text = m["text"].replace("|", "\\|")
        lines.append(f"| {m['id']} | {m['parent'] or '—'} | {m['status']} | {text} | {tests} |")
    return "\n".join(lines) + "\n"


def html(doc: dict[str, Any]) -> str:
    import jinja2

    tpl = jinja2.Environment(autoescape=True).from_string(
        """<!doctype html><html><head><meta charset="utf-8"><title>Requirements trace</title><style>
body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 6px;
vertical-align:top;font-size:13px}.pass{background:#d9f2d9}.fail{background:#f7d4d4}.untraced{background:#f7ecc4}
.skip,.missing{background:#eee}code{font-size:12px}</style></head><body><h1>Requirements trace</h1>
<p>{{d.total}} requirements, {{d.traced}} traced, {{d.passing}} passing; {{d.test_cases}} test cases,
{{d.test_cases_passing}} passing. Verdict: <b>{{ 'PASS' if d['pass'] else 'FAIL' }}</b></p>
{% for t,k in lists %}{% if d[k] %}<p><b>{{t}}:</b> {{ d[k]|join(', ') }}</p>{% endif %}{% endfor %}
<table><tr><th>ID</th><th>Parent</th><th>Status</th><th>Requirement</th><th>Test cases</th></tr>
{% for m in d.matrix %}<tr><td>{{m.id}}</td><td>{{m.parent or '—'}}</td><td class="{{m.status}}">{{m.status}}</td>
<td>{{m.text}}</td><td>{% for t in m.tests %}<span class="{{t.status}}"><code>{{t.id}}</code> {{t.status}}</span><br>
{% endfor %}{% if m.children %}derived: {{ m.children|join(', ') }}{% endif %}</td></tr>{% endfor %}</table>
</body></html>""")
    return tpl.render(d=doc, lists=[("Untraced requirements", "untraced_requirements"),
                                    ("Failing requirements", "failing_requirements"),
                                    ("Test cases naming no requirement", "tests_without_requirement"),
                                    ("Unknown requirement IDs", "unknown_ids")])


def update_doc(path: Path, cases: list[TestCase]) -> int:
    """Rewrite the Tests column of the requirements document from the tags; returns the rows changed."""
    by_req: dict[str, list[str]] = {}
    for c in cases:
        if c.kind == "result":
            continue
        base = re.sub(r"\[.*\]$", "", c.id)  # one entry per parametrised pytest function
        for r in c.reqs:
            lst = by_req.setdefault(r, [])
            if base not in lst:
                lst.append(base)
    lines = path.read_text(encoding="utf-8").splitlines()
    cols: dict[str, int] | None = None
    changed = 0
    for i, line in enumerate(lines):
        if not line.startswith("|"):
            cols = None
            continue
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if re.match(r"^\|\s*:?-{3,}", nxt):
            names = [c.lower() for c in _cells(line)]
            cols = {n: k for k, n in enumerate(names)}
            cols = cols if ("id" in cols or "tag" in cols) and "tests" in cols and "requirement" in cols else None
            continue
        if cols is None:
            continue
        cells = _cells(line)
        idc = cols.get("id", cols.get("tag", 0))
        if idc >= len(cells) or not ID_RE.match(cells[idc]):
            continue
        while len(cells) <= cols["tests"]:
            cells.append("")
        new = ", ".join(f"`{t}`" for t in _compact(by_req.get(cells[idc], []))) or "—"
        if cells[cols["tests"]] != new:
            cells[cols["tests"]] = new
            lines[i] = "| " + " | ".join(cells) + " |"
            changed += 1
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return changed


def run(root: Path, results: Path, build: Path | None, out_dir: Path,
        variants: Iterable[str] = VARIANTS_DEFAULT, also: Iterable[Path] = ()) -> dict[str, Any]:
    """Trace, and write requirements.json / .md / .html into out_dir."""
    reqs = parse_requirements(root / "docs" / "requirements.md")
    cases = collect_cases(root, results, build, variants, also)
    doc = trace(reqs, cases)
    doc["results"] = str(results)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "requirements.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    (out_dir / "requirements.md").write_text(markdown(doc), encoding="utf-8")
    (out_dir / "requirements.html").write_text(html(doc), encoding="utf-8")
    return doc


def _variants(build: Path | None) -> tuple[str, ...]:
    cache = build / "CMakeCache.txt" if build else None
    if cache and cache.is_file():
        m = re.search(r"^ADCS_VARIANTS:\w+=(.*)$", cache.read_text(encoding="utf-8", errors="replace"), re.M)
        if m:
            return tuple(v for v in m.group(1).split(";") if v)
    return VARIANTS_DEFAULT


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="tools/trace",
        description="Requirements traced to test cases and to a test run's JUnit results; writes "
                    "requirements.json, .md and .html. Exit 0: every requirement has a passing test and every "
                    "test case names a known requirement; 1: the trace fails; 2: an input cannot be read.")
    ap.add_argument("--results", type=Path, help="JUnit folder (default BUILD/evidence/junit)")
    ap.add_argument("--build", type=Path, default=repo_root() / "build" / "dev",
                    help="build tree whose ctest entries are traced (default build/dev)")
    ap.add_argument("--also-build", type=Path, action="append", default=None,
                    help="another build tree whose ctest entries are test cases too (repeatable; default: "
                         "build/fuzz when it is configured, the fuzz regressions; their results must be in --results)")
    ap.add_argument("--out", type=Path, default=repo_root() / "build" / "evidence", help="default build/evidence")
    ap.add_argument("--update-doc", action="store_true",
                    help="rewrite the Tests column of docs/requirements.md from the tags, then trace")
    ap.add_argument("--root", type=Path, default=None, help=argparse.SUPPRESS)  # tests: another source tree
    args = ap.parse_args(argv)
    root = args.root or repo_root()
    if args.root is not None and args.build == repo_root() / "build" / "dev":
        args.build = root / "build" / "dev"
    if args.root is not None and args.out == repo_root() / "build" / "evidence":
        args.out = root / "build" / "evidence"
    build = args.build if args.build and args.build.is_dir() else None
    results = args.results or (args.build / "evidence" / "junit")
    also = args.also_build
    if also is None:
        fuzz = root / "build" / "fuzz"
        also = [fuzz] if (fuzz / "CTestTestfile.cmake").is_file() else []
    try:
        if args.update_doc:
            cases = collect_cases(root, results, build, _variants(build), also)
            n = update_doc(root / "docs" / "requirements.md", cases)
            print(f"trace: docs/requirements.md: {n} rows of the Tests column rewritten")
        doc = run(root, results, build, args.out, _variants(build), also)
    except TraceInputError as exc:
        print(f"trace: error: {exc}", file=sys.stderr)
        return 2
    print(f"trace: {doc['total']} requirements, {doc['traced']} traced, {doc['passing']} passing; "
          f"{doc['test_cases']} test cases, {doc['test_cases_passing']} passing -> {args.out / 'requirements.json'}")
    for key, what in (("untraced_requirements", "no test"), ("failing_requirements", "no passing test"),
                      ("tests_without_requirement", "test case naming no requirement"),
                      ("unknown_ids", "unknown requirement ID")):
        if doc[key]:
            items = doc[key]
            more = f" (+{len(items) - 20} more)" if len(items) > 20 else ""
            print(f"  {what}: {', '.join(items[:20])}{more}")
    for f in doc["failing_tests"][:20]:
        print(f"  FAILED {f['id']}: {f['message'][:200]}")
    return 0 if doc["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
