"""tools/stack_report.py: the deepest call path and the recursion check, on call graphs written by hand in
GCC's -fcallgraph-info=su format (node titles: "file:name" for static functions, "name" otherwise)."""

import importlib.util
import pathlib

import pytest

from adcs_harness.paths import repo_root

pytestmark = pytest.mark.req("HAR-06")

spec = importlib.util.spec_from_file_location("stack_report", repo_root() / "tools" / "stack_report.py")
assert spec is not None and spec.loader is not None
stack_report = importlib.util.module_from_spec(spec)
spec.loader.exec_module(stack_report)


def node(title: str, size: int | None) -> str:
    label = title.rsplit(":", 1)[-1] + "\\na.c:1:1" + (f"\\n{size} bytes (static)" if size is not None else "")
    return f'node: {{ title: "{title}" label: "{label}" }}'


def edge(a: str, b: str) -> str:
    return f'edge: {{ sourcename: "{a}" targetname: "{b}" label: "a.c:2:3" }}'


def write(tmp: pathlib.Path, lines: list[str]) -> pathlib.Path:
    (tmp / "a.c.ci").write_text('graph: { title: "a.c"\n' + "\n".join(lines) + "\n}\n")
    return tmp


def test_deepest_path_takes_the_largest_branch_and_skips_outside_calls(tmp_path: pathlib.Path) -> None:
    # step(100) -> est(300) -> fuse(250) = 650 beats step -> ctl(400) -> wheels(100) = 600; sinf is outside.
    d = write(tmp_path, [node("adcs_fsw_step", 100), node("a.c:est", 300), node("fuse", 250), node("a.c:ctl", 400),
                         node("wheels", 100), node("sinf", None),
                         edge("adcs_fsw_step", "a.c:est"), edge("a.c:est", "fuse"), edge("adcs_fsw_step", "a.c:ctl"),
                         edge("a.c:ctl", "wheels"), edge("wheels", "sinf")])
    frames, calls = stack_report.parse_ci(d)
    size, path, outside = stack_report.deepest("adcs_fsw_step", frames, calls)
    assert size == 650
    assert path == ["adcs_fsw_step", "a.c:est", "fuse"]
    assert outside == {"sinf"}


def test_recursion_is_reported(tmp_path: pathlib.Path) -> None:
    d = write(tmp_path, [node("adcs_fsw_step", 10), node("a.c:f", 20), node("a.c:g", 30),
                         edge("adcs_fsw_step", "a.c:f"), edge("a.c:f", "a.c:g"), edge("a.c:g", "a.c:f")])
    frames, calls = stack_report.parse_ci(d)
    with pytest.raises(stack_report.Recursion, match="a.c:f -> a.c:g -> a.c:f"):
        stack_report.deepest("adcs_fsw_step", frames, calls)
    assert stack_report.print_bound("t", d) == 1
