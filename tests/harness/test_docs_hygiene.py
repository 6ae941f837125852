"""The repository's text stands alone: no tracker labels or words about tickets, no words about how the work
was divided up, no machine paths, no reference to a file outside the repository, in the docs, the README, the
help texts and printed strings of the harness and the tools, and the comments of the flight code and the sim.

Every tracked file (``git ls-files``) that is text is scanned. The docs (``*.md``) are held to every rule; in
code the words that are also programming terms ("helper" for a small function, "session" for a POSIX process
session) are flagged only in the phrases that mean people or work. This file itself is not scanned: it spells
out the patterns.
"""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from adcs_harness.paths import repo_root

ROOT = repo_root()
SELF = Path(__file__).resolve().relative_to(ROOT).as_posix()


@dataclass(frozen=True)
class Rule:
    name: str
    pattern: re.Pattern[str]
    docs_only: bool = False  # applies to *.md only
    code_only: bool = False  # applies to everything but *.md


def _rx(text: str) -> re.Pattern[str]:
    return re.compile(text, re.IGNORECASE)


RULES = [
    Rule("tracker label", _rx(r"\[T\d+(?:\.\d+)+\]|\bissues?\b|\btickets?\b|\bPR ?#\d+")),
    Rule("work-division word", _rx(r"\bsessions?\b")),
    Rule("work-division word", _rx(r"\blead\b(?!\s+to\b)|\bleads\b(?!\s+to\b)")),
    Rule("work-division word", _rx(r"\bhelpers?\b"), docs_only=True),
    Rule("work-division word", _rx(r"\b(?:other|another|each|every|the\s+(?:docs|cli|runs|report))\s+helpers?\b"
                                  r"|\bhelpers?\s+sessions?\b"), code_only=True),
    Rule("machine path", re.compile(r"(?<![\w.~-])/(?:work|home|tmp|root|Users|mnt)/")),
    Rule("file outside the repository", re.compile(
        r"\.\./shared\b|\bshared/(?:seeds|SPEC|STYLE|hooks)\b|\bSPEC\.md\b|\bSTYLE\.md\b|\b00[01]_[0-9a-f]{16}\b")),
    Rule("link out of the docs folder", re.compile(r"\]\(\.\./"), docs_only=True),
]

# (path regex, line regex): a legitimate use. Short on purpose; each entry says why.
ALLOW: list[tuple[re.Pattern[str], re.Pattern[str]]] = [
    # POSIX process sessions: subprocess's start_new_session and the docstrings that describe it
    (re.compile(r"\.py$"), re.compile(r"start_new_session|new_session|setsid|its own session")),
]


def tracked_text_files() -> dict[str, str]:
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as exc:
        pytest.fail(f"git ls-files failed in {ROOT.name}: {exc}; this test scans the tracked files")
    files: dict[str, str] = {}
    for name in out.decode().split("\0"):
        if not name or name == SELF:
            continue
        path = ROOT / name
        if not path.is_file():
            continue  # deleted in the work tree, not yet committed
        data = path.read_bytes()
        if b"\0" in data[:8192]:
            continue  # binary
        try:
            files[name] = data.decode("utf-8")
        except UnicodeDecodeError:
            continue
    return files


def findings(name: str, text: str) -> list[str]:
    is_doc = name.endswith(".md")
    out = []
    for no, line in enumerate(text.splitlines(), 1):
        for rule in RULES:
            if (rule.docs_only and not is_doc) or (rule.code_only and is_doc):
                continue
            m = rule.pattern.search(line)
            if m is None:
                continue
            if any(p.search(name) and lp.search(line) for p, lp in ALLOW):
                continue
            out.append(f"{name}:{no}: {rule.name} '{m.group(0)}': {line.strip()[:120]}")
    return out


@pytest.mark.req("DOC-01")
def test_tracked_files_name_no_tracker_work_division_machine_path_or_outside_file() -> None:
    files = tracked_text_files()
    # not vacuous: the whole tree was read, the docs, the README, the harness, the tools and the flight code
    assert len(files) > 300, f"only {len(files)} tracked text files scanned"
    docs = [n for n in files if n.startswith("docs/") and n.endswith(".md")]
    assert len(docs) >= 20 and "README.md" in files
    for must in ("harness/adcs_harness/cli.py", "tools/test", "fsw/src/adcs_fsw.c", "sim/src/plant.cpp"):
        assert must in files, must
    bad = [f for name, text in sorted(files.items()) for f in findings(name, text)]
    assert not bad, f"{len(bad)} finding(s):\n" + "\n".join(bad)


@pytest.mark.req("DOC-01")
def test_the_rules_find_each_kind_and_the_allow_list_is_narrow() -> None:
    """The scan can fail: one line of each kind is found, and the allowed POSIX sense passes only in code."""
    bad_lines = {
        "docs/x.md": ["see issue 18", "as the [T2.3] asked", "measured while other sessions ran",
                      "the lead merges", "the pointer helpers", "written to /tmp/out", "from ../shared/SPEC.md",
                      "see [x](../README.md)", "seeds/001_09bb90ecf5ddec8e.txt"],
        "harness/adcs_harness/x.py": ["# the docs helper adds it", "print('/home/u/build')",
                                      "'''Run in a new session of the lead'''"],
    }
    for name, lines in bad_lines.items():
        for line in lines:
            assert findings(name, line), (name, line)
    good = {
        "harness/adcs_harness/x.py": ["Popen(cmd, start_new_session=True)", "'''Run cmd in its own session'''",
                                      "# small vector helpers", "x = tempfile.mkdtemp()"],
        "docs/x.md": ["this would lead to a limit cycle", "the sim sends its table", "`build/site/index.html`",
                      "[References](models.md#references)"],
        "fsw/src/x.c": ["/* Shared helpers for the tests */"],
    }
    for name, lines in good.items():
        for line in lines:
            assert not findings(name, line), (name, line)
    # the allow-list does not reach the docs
    assert findings("docs/x.md", "Run cmd in its own session")


def _first_citation_paragraph(text: str) -> tuple[int, str] | None:
    m = re.search(r"\[00[01][ \]]", text)
    if m is None:
        return None
    end = text.find("\n\n", m.end())
    nxt = text.find("\n\n", end + 2) if end >= 0 else -1
    return m.start(), text[: nxt if nxt >= 0 else len(text)]


@pytest.mark.req("DOC-03")
def test_every_doc_citing_the_sources_says_what_they_are_and_links_the_references() -> None:
    docs_dir = ROOT / "docs"
    generated = {"table-reference.md"}  # written by adcs_table_tool from the registry (its own header)
    checked = []
    for p in sorted(docs_dir.glob("*.md")):
        if p.name in generated or p.name == "models.md":
            continue
        text = p.read_text(encoding="utf-8")
        first = _first_citation_paragraph(text)
        if first is None:
            continue
        checked.append(p.name)
        # the link stands before the first citation or in its paragraph or the next one
        assert "models.md#references" in first[1], f"docs/{p.name}: cites [000]/[001] without the References link"
    assert len(checked) >= 10, checked
    models = (docs_dir / "models.md").read_text(encoding="utf-8")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for name, text in (("docs/models.md", models), ("README.md", readme)):
        refs = text.split("\n## References\n", 1)
        assert len(refs) == 2, f"{name}: no '## References' section"
        body = " ".join(refs[1].split())  # the lines are wrapped
        for needle in ("**[001]**", "Chaurais", "Dissertação de Mestrado", "Universidade de Brasília", "2013",
                       "PGEA.DM-522/2013", "**[000]**", "Murakami", "PME 3380", "Universidade de São Paulo",
                       "2021"):
            assert needle in body, f"{name}: References lack {needle!r}"
    first = _first_citation_paragraph(readme)
    assert first is not None and "#references" in first[1]


@pytest.mark.req("DOC-01")
def test_seeds_names_its_build_relative_to_the_output_folder(tmp_path: Path) -> None:
    from adcs_harness.seeds.core import path_from

    out = tmp_path / "out" / "seeds"
    build = tmp_path / "build" / "release"
    out.mkdir(parents=True)
    build.mkdir(parents=True)
    assert path_from(out, build) == "../../build/release"
    assert path_from(out, out / "cache") == "cache"
    # a relative output folder is taken from the working directory, as the CLI takes it
    assert path_from(Path("."), Path(".")) == "."
