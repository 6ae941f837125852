"""The flight code analysed by the review checks (MISRA, complexity) and where its functions are.

Flight code = what runs on the target: the core (fsw/src), its headers (fsw/inc/adcs, inline functions and
types included by every unit), the compiled-in UYS-1 configuration (fsw/cfg) and the flight half of the table
library (fsw/table/adcs_table_image.c: field information, range check, CRC-32; adcs_cfg_uys1_image.c: the
default image). Not flight code: fsw/table/adcs_table_meta.c and adcs_table_tool.c (host only: names, TOML,
generators), fsw/app (the host LCM node), fsw/target (the PIL port).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import lizard

# Translation units given to cppcheck (headers are analysed through them).
FLIGHT_UNITS: tuple[str, ...] = (
    "fsw/src",
    "fsw/cfg",
    "fsw/table/adcs_table_image.c",
    "fsw/table/adcs_cfg_uys1_image.c",
)
# Every file of the flight code, units and headers (complexity, inline suppressions).
FLIGHT_GLOBS: tuple[str, ...] = (
    "fsw/src/*.c",
    "fsw/inc/adcs/*.h",
    "fsw/cfg/*.c",
    "fsw/cfg/*.h",
    "fsw/table/adcs_table_image.c",
    "fsw/table/adcs_cfg_uys1_image.c",
)
INCLUDE_DIRS: tuple[str, ...] = ("fsw/inc", "fsw/cfg")
VARIANTS: tuple[str, ...] = ("ADCS_REAL_F64", "ADCS_REAL_F32", "ADCS_REAL_FIX")


@dataclass(frozen=True)
class Function:
    """One function as lizard sees it (lines 1-based, inclusive)."""

    file: str
    name: str
    start_line: int
    end_line: int
    ccn: int
    nloc: int
    length: int


def flight_files(root: Path) -> list[str]:
    """Repository-relative paths of every flight file, sorted."""
    found: set[str] = set()
    for pattern in FLIGHT_GLOBS:
        for path in root.glob(pattern):
            if path.is_file():
                found.add(path.relative_to(root).as_posix())
    return sorted(found)


def functions(root: Path, files: list[str] | None = None) -> list[Function]:
    """Every function of the flight files (or of files), in file and line order."""
    out: list[Function] = []
    for rel in files if files is not None else flight_files(root):
        info = lizard.analyze_file(str(root / rel))
        for f in info.function_list:
            out.append(Function(rel, f.name, f.start_line, f.end_line, f.cyclomatic_complexity, f.nloc, f.length))
    return out


class FunctionIndex:
    """Which function a line of a flight file belongs to."""

    def __init__(self, funcs: list[Function]) -> None:
        self._by_file: dict[str, list[Function]] = {}
        for f in funcs:
            self._by_file.setdefault(f.file, []).append(f)

    def at(self, file: str, line: int) -> str | None:
        """Name of the function whose body holds line, None outside every function."""
        for f in self._by_file.get(file, []):
            if f.start_line <= line <= f.end_line:
                return f.name
        return None
