"""Provenance of a review package: which source, built by which compilers with which flags, when, where."""

from __future__ import annotations

import datetime as dt
import platform
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

COMPILERS = ("gcc", "clang-19", "arm-none-eabi-gcc")
PRESETS = ("dev", "release", "sanitize", "coverage")
_FLAG_KEYS = re.compile(r"^(CMAKE_BUILD_TYPE|CMAKE_C_COMPILER|CMAKE_C_FLAGS(?:_[A-Z]+)?|ADCS_SANITIZE|ADCS_COVERAGE|"
                        r"ADCS_VARIANTS):[A-Z]+=(.*)$", re.M)


def _git(root: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, check=False)


def git_state(root: Path) -> dict[str, Any]:
    """HEAD revision, its commit time, and whether tracked or untracked files differ from it."""
    rev = _git(root, "rev-parse", "HEAD")
    if rev.returncode != 0:
        return {"git_revision": None, "dirty": None, "commit_time": None,
                "git_error": rev.stderr.strip() or "not a git repository"}
    status = _git(root, "status", "--porcelain", "--untracked-files=normal")
    when = _git(root, "log", "-1", "--format=%ct", "HEAD")
    return {"git_revision": rev.stdout.strip(), "dirty": bool(status.stdout.strip()),
            "dirty_files": [ln[3:] for ln in status.stdout.splitlines()][:50],
            "commit_time": int(when.stdout.strip()) if when.returncode == 0 and when.stdout.strip() else None}


def compiler_version(exe: str) -> str | None:
    """First line of `exe --version`, or None when the compiler is not installed."""
    path = shutil.which(exe)
    if path is None:
        return None
    r = subprocess.run([path, "--version"], capture_output=True, text=True, check=False)
    first = (r.stdout or r.stderr).splitlines()
    return first[0].strip() if first else None


def cmake_flags(build_root: Path) -> dict[str, dict[str, str]]:
    """The C compiler and flags of each configured preset (its CMakeCache.txt); presets not configured are absent."""
    out: dict[str, dict[str, str]] = {}
    for preset in PRESETS:
        cache = build_root / preset / "CMakeCache.txt"
        if cache.is_file():
            text = cache.read_text(encoding="utf-8", errors="replace")
            out[preset] = {m.group(1): m.group(2) for m in _FLAG_KEYS.finditer(text)}
    return out


_CC_KEYS = re.compile(r'^set\((CMAKE_C_COMPILER_ID|CMAKE_C_COMPILER_VERSION) "(.*)"\)$', re.M)


def build_tree(build: Path) -> dict[str, str | None]:
    """Build type and C compiler of one configured build tree: CMAKE_BUILD_TYPE and CMAKE_C_COMPILER of its
    CMakeCache.txt, the compiler id and version CMake detected (CMakeFiles/<cmake version>/CMakeCCompiler.cmake).
    A value the tree does not hold is None."""
    out: dict[str, str | None] = {"build_dir": str(build), "build_type": None, "c_compiler": None,
                                  "c_compiler_id": None, "c_compiler_version": None}
    cache = build / "CMakeCache.txt"
    if cache.is_file():
        flags = {m.group(1): m.group(2) for m in _FLAG_KEYS.finditer(cache.read_text(encoding="utf-8",
                                                                                       errors="replace"))}
        out["build_type"] = flags.get("CMAKE_BUILD_TYPE") or None
        out["c_compiler"] = flags.get("CMAKE_C_COMPILER") or None
    for f in sorted((build / "CMakeFiles").glob("*/CMakeCCompiler.cmake")):
        found = {m.group(1): m.group(2) for m in _CC_KEYS.finditer(f.read_text(encoding="utf-8", errors="replace"))}
        out["c_compiler_id"] = found.get("CMAKE_C_COMPILER_ID") or None
        out["c_compiler_version"] = found.get("CMAKE_C_COMPILER_VERSION") or None
    return out


def collect(root: Path, build_root: Path | None = None) -> dict[str, Any]:
    """The provenance block of review.json."""
    g = git_state(root)
    return {
        **g,
        "compilers": {c: compiler_version(c) for c in COMPILERS},
        "flags": cmake_flags(build_root or root / "build"),
        "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
        "host": {"name": platform.node(), "system": platform.platform(), "machine": platform.machine(),
                 "python": platform.python_version()},
    }
