"""The harness as a package: a wheel built offline (the pinned backend, no build isolation) holds every module and
template git tracks, declares ranges that hold the lock's pins, installs into a fresh venv, and its `adcs` runs
from outside the checkout; building and installing leave the checkout as it was."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest
from packaging.requirements import Requirement

from adcs_harness import __version__, paths

pytestmark = pytest.mark.req("HAR-13")

ROOT = paths.repo_root()


def _git(*args: str) -> str:
    p = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    return p.stdout


def _lock_pins() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "tools" / "requirements.lock").read_text().splitlines():
        spec = line.split("#", 1)[0].strip()
        if "==" in spec:
            name, ver = spec.split("==")
            pins[name.strip().lower().replace("_", "-")] = ver.strip()
    return pins


def _tree_state() -> tuple[str, list[str]]:
    """git status (untracked files too) and the entries of harness/ (an egg-info there is git-ignored)."""
    return (_git("status", "--porcelain", "--untracked-files=all"),
            sorted(p.name for p in (ROOT / "harness").iterdir()))


def _clean_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "ADCS_ROOT", "VIRTUAL_ENV")}


def test_wheel_installs_and_runs_outside_the_checkout(tmp_path: Path) -> None:
    before = _tree_state()
    dist = tmp_path / "dist"
    p = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
                        "--disable-pip-version-check", "-q", str(ROOT / "harness"), "-w", str(dist)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    wheels = list(dist.glob("adcs_harness-*.whl"))
    assert [w.name for w in wheels] == [f"adcs_harness-{__version__}-py3-none-any.whl"], wheels
    with zipfile.ZipFile(wheels[0]) as z:
        names = set(z.namelist())
        meta = Parser().parsestr(z.read(f"adcs_harness-{__version__}.dist-info/METADATA").decode())
        entry = z.read(f"adcs_harness-{__version__}.dist-info/entry_points.txt").decode()
    tracked = [f.removeprefix("harness/") for f in _git("ls-files", "harness/adcs_harness").split()]
    assert any(f.endswith(".j2") for f in tracked) and any("/mc/" in f for f in tracked)
    missing = [f for f in tracked if f not in names]
    assert missing == [], missing
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]
    assert "adcs = adcs_harness.cli:main" in entry
    assert meta["Requires-Python"] == ">=3.11"
    # every declared range holds the version the lock pins (the lock is what CI installs)
    pins, checked = _lock_pins(), []
    for text in meta.get_all("Requires-Dist") or []:
        req = Requirement(text)
        name = req.name.lower().replace("_", "-")
        if name in pins and not (req.marker and "extra" in str(req.marker) and name == "pytest"):
            assert req.specifier.contains(pins[name]), (text, pins[name])
            checked.append(name)
    for name in ("numpy", "scipy", "matplotlib", "lcm", "tqdm", "tomli-w", "pandas", "jinja2", "pyarrow",
                 "distributed"):
        assert name in checked, name

    # a fresh venv, the wheel alone (--no-deps); its dependencies come from this venv through a .pth file
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    p = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-index",
                        "--disable-pip-version-check", "-q", str(wheels[0])], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    (site / "project-deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    env = _clean_env()

    def run(*argv: str, cwd: Path = outside, **extra: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(list(argv), cwd=cwd, env={**env, **extra}, capture_output=True, text=True, timeout=120)

    where = run(str(py), "-c", "import adcs_harness; print(adcs_harness.__file__)")
    assert where.returncode == 0 and where.stdout.startswith(str(site)), where  # the installed copy, not the checkout
    v = run(str(venv / "bin" / "adcs"), "--version")
    assert (v.returncode, v.stdout) == (0, f"adcs {__version__}\n"), v  # no checkout around: no git revision
    rev = _git("rev-parse", "--short", "HEAD").strip()
    v = run(str(venv / "bin" / "adcs"), "--version", ADCS_ROOT=str(ROOT))
    assert v.returncode == 0 and v.stdout.startswith(f"adcs {__version__} (git {rev}"), v
    h = run(str(py), "-m", "adcs_harness", "--help")
    assert h.returncode == 0 and "exit codes" in h.stdout and "usage: adcs" in h.stdout, h
    # the installed harness finds the checkout it drives from a working folder inside it, else says what to do
    probe = "from adcs_harness import paths; print(paths.repo_root())"
    r = run(str(py), "-c", probe, cwd=ROOT / "docs")
    assert r.returncode == 0 and r.stdout.strip() == str(ROOT), r
    r = run(str(venv / "bin" / "adcs"), "review", "--out", str(tmp_path / "pkg"), "--no-run")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "no ADCS checkout found" in r.stderr \
        and "ADCS_ROOT" in r.stderr, r
    assert _tree_state() == before  # nothing built or left in the checkout (no harness/build/, no egg-info)
