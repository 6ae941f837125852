"""The Python bindings keep the same contract as the C ones: identical fingerprints, bit-exact round trip."""

from pathlib import Path

import pytest

from adcs_harness import lcmtypes
from adcs_harness.paths import repo_root

pytestmark = pytest.mark.req("LCM-03")


def _golden() -> dict[str, int]:
    rows = (repo_root() / "tests" / "golden" / "lcm_fingerprints.txt").read_text().split("\n")
    return {r.split()[0]: int(r.split()[1], 16) for r in rows if r.strip()}


def test_python_fingerprints_match_golden() -> None:
    adcs = lcmtypes.load()
    golden = _golden()
    names = lcmtypes.TYPE_NAMES + lcmtypes.LINK_TYPE_NAMES
    assert set(golden) == {f"adcs.{n}" for n in names}
    for name in names:
        assert lcmtypes.fingerprint(getattr(adcs, name)) == golden[f"adcs.{name}"], name


def test_star_tracker_roundtrip_is_bit_exact() -> None:
    adcs = lcmtypes.load()
    msg = adcs.star_tracker_t()
    msg.utime, msg.step, msg.sample_utime = 1_000_000, 100, 990_000
    msg.q_BN = [0.1, -0.2, 0.3, 0.9273618495495703]
    msg.w_BN_B = [1e-3, -2e-3, 3.5e-2]
    msg.status = adcs.star_tracker_t.STATUS_VALID
    out = adcs.star_tracker_t.decode(msg.encode())
    assert list(out.q_BN) == msg.q_BN and list(out.w_BN_B) == msg.w_BN_B
    assert (out.utime, out.step, out.sample_utime) == (1_000_000, 100, 990_000)
    with pytest.raises(ValueError):
        adcs.wheel_cmd_t.decode(msg.encode())  # another type's fingerprint is refused


def _load_error(build: Path) -> str:
    """What lcmtypes.load(build) says when it refuses the build, loaded in a fresh interpreter (the package adcs
    of this process is already imported)."""
    import subprocess
    import sys

    code = ("from adcs_harness import lcmtypes\n"
            "from adcs_harness.paths import BuildNotFoundError\n"
            "import pathlib, sys\n"
            "try:\n    lcmtypes.load(pathlib.Path(sys.argv[1]))\n"
            "except BuildNotFoundError as exc:\n    print(exc)\n")
    p = subprocess.run([sys.executable, "-c", code, str(build)], capture_output=True, text=True,
                       env={"PYTHONPATH": str(repo_root() / "harness")}, timeout=60)
    assert p.returncode == 0, p.stderr
    return p.stdout.strip()


@pytest.mark.req("HAR-12")
def test_a_build_of_an_older_contract_is_named_not_a_traceback(tmp_path: Path) -> None:
    """Generated types of another lcmtypes/ version (a type missing): one line naming the folder and the type."""
    pkg = tmp_path / "lcmgen" / "python" / "adcs"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    assert _load_error(tmp_path) == (f"{pkg.parent}: the generated LCM types have no {lcmtypes.TYPE_NAMES[0]} "
                                     "(a build of another version of lcmtypes/): rebuild it, target adcs_lcmtypes_py")


@pytest.mark.req("HAR-12")
def test_a_package_that_does_not_export_a_type_is_named(tmp_path: Path) -> None:
    """A generated package whose __init__.py lost a type's import (the class is then shadowed by its submodule) is
    refused with one line, never handed on to fail later as 'module is not callable'."""
    import shutil

    src = lcmtypes.load().__path__[0]
    pkg = tmp_path / "lcmgen" / "python" / "adcs"
    shutil.copytree(src, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    init = pkg / "__init__.py"
    init.write_text("".join(line for line in init.read_text().splitlines(keepends=True)
                            if "import fsw_sensors_t" not in line))
    assert _load_error(tmp_path) == (f"{pkg.parent}: the generated package adcs does not export the class "
                                     "fsw_sensors_t (an incomplete __init__.py): rebuild it, target adcs_lcmtypes_py")
