"""docs/harness.md describes every subcommand and every long option of the ``adcs`` parser, so it cannot go
stale silently: an option added to the CLI without a line in the doc fails here.

The parser is taken from the CLI itself (``cli.build_parser()`` when the module has one, else the parser that
``cli.main`` builds, caught when it parses), so the check follows the CLI as it is, not a copy of it.
"""

from __future__ import annotations

import argparse
import re
from typing import Any

import pytest

from adcs_harness import cli
from adcs_harness.paths import repo_root

pytestmark = pytest.mark.req("DOC-02")

DOC = repo_root() / "docs" / "harness.md"


class _Caught(Exception):
    def __init__(self, parser: argparse.ArgumentParser) -> None:
        super().__init__("parser caught")
        self.parser = parser


def adcs_parser(monkeypatch: pytest.MonkeyPatch) -> argparse.ArgumentParser:
    build = getattr(cli, "build_parser", None)
    if callable(build):
        parser = build()
        assert isinstance(parser, argparse.ArgumentParser)
        return parser

    def catch(self: argparse.ArgumentParser, *args: Any, **kwargs: Any) -> Any:
        raise _Caught(self)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", catch)
    monkeypatch.setattr(argparse.ArgumentParser, "parse_known_args", catch)
    with pytest.raises(_Caught) as info:
        cli.main(["run", "x.toml"])
    return info.value.parser


def subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]  # noqa: SLF001 (argparse API)
    assert len(subs) == 1, "the adcs parser has one set of subcommands"
    return dict(subs[0].choices)


def long_options(parser: argparse.ArgumentParser) -> list[str]:
    """The long options a user sees in --help (suppressed ones are internal)."""
    return [o for a in parser._actions if a.help != argparse.SUPPRESS  # noqa: SLF001
            for o in a.option_strings if o.startswith("--")]


def doc_name(cmd: str) -> str:
    """`mc-rerun` is how the CLI spells `adcs mc rerun` internally; the doc uses the spelling users type."""
    return "mc rerun" if cmd == "mc-rerun" else cmd


def sections(text: str) -> dict[str, str]:
    """The text under each ``### `adcs CMD` `` heading, up to the next heading."""
    out: dict[str, str] = {}
    parts = re.split(r"^(#{2,3} .*)$", text, flags=re.M)
    for head, body in zip(parts[1::2], parts[2::2]):
        m = re.fullmatch(r"### `adcs ([a-z][a-z -]*)`", head.strip())
        if m:
            out[m.group(1)] = body
    return out


def global_section(text: str) -> str:
    m = re.search(r"^## Global options$(.*?)^## ", text, flags=re.M | re.S)
    assert m, "docs/harness.md has a '## Global options' section"
    return m.group(1)


def test_every_subcommand_has_its_section_listing_each_of_its_options(monkeypatch: pytest.MonkeyPatch) -> None:
    text = DOC.read_text(encoding="utf-8")
    parser = adcs_parser(monkeypatch)
    subs = subcommands(parser)
    shared = set(long_options(parser))  # global options a subcommand may accept too: the Global options section
    secs = sections(text)
    # not vacuous: the CLI has its commands and each has options
    assert {"run", "compare", "replay", "mc", "review"} <= set(subs)
    checked = 0
    missing: list[str] = []
    for cmd, sp in subs.items():
        name = doc_name(cmd)
        if name not in secs:
            missing.append(f"adcs {name}: no '### `adcs {name}`' section")
            continue
        for opt in long_options(sp):
            if opt == "--help" or opt in shared:
                continue
            checked += 1
            if not re.search(re.escape(opt) + r"(?![\w-])", secs[name]):
                missing.append(f"adcs {name} {opt}")
    assert not missing, "docs/harness.md does not describe: " + "; ".join(missing)
    assert checked >= 30, f"only {checked} options checked: the parser was not read"


def test_every_global_option_is_in_the_global_section(monkeypatch: pytest.MonkeyPatch) -> None:
    text = DOC.read_text(encoding="utf-8")
    opts = long_options(adcs_parser(monkeypatch))
    assert "--help" in opts
    section = global_section(text)
    missing = [o for o in opts if not re.search(re.escape(o) + r"(?![\w-])", section)]
    assert not missing, f"docs/harness.md, Global options, does not describe: {', '.join(missing)}"


def test_the_exit_code_table_is_the_one_of_errors_py() -> None:
    from adcs_harness import errors

    codes = {k: v for k, v in vars(errors).items() if k.startswith("EXIT_") and isinstance(v, int)}
    assert {"EXIT_OK", "EXIT_USAGE", "EXIT_INTERRUPTED"} <= set(codes)
    text = DOC.read_text(encoding="utf-8")
    m = re.search(r"^## Exit codes$(.*?)^## ", text, flags=re.M | re.S)
    assert m, "docs/harness.md has an '## Exit codes' section"
    rows = dict(re.findall(r"^\| (\d+) \| `(EXIT_[A-Z_]+)` \|", m.group(1), flags=re.M))
    assert {name: int(code) for code, name in rows.items()} == codes


def test_the_section_finder_sees_a_missing_option() -> None:
    """The check itself can fail: an option outside its command's section does not count."""
    text = "## Commands\n\n### `adcs run`\n`--out DIR`\n\n### `adcs compare`\n`--variant`\n## Next\n"
    secs = sections(text)
    assert set(secs) == {"run", "compare"}
    assert "--variant" not in secs["run"] and "--out" in secs["run"]
