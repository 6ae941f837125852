"""Access to the lcm-gen Python bindings of lcmtypes/ (package ``adcs`` in the build tree)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from types import ModuleType

from .paths import BuildNotFoundError, lcmgen_python_dir

TYPE_NAMES = (
    "fsw_table_status_t",
    "fsw_table_t",
    "fsw_telemetry_t",
    "gyro_t",
    "run_control_t",
    "star_tracker_t",
    "truth_t",
    "wheel_cmd_t",
    "wheel_tach_t",
)
# Types of the lockstep link only, never logged (one message per step each way, docs/icd.md): they nest the types
# above, so the vectorised log decoder (lcmdecode) has no layout for them.
LINK_TYPE_NAMES = (
    "fsw_answer_t",
    "fsw_sensors_t",
)

# Channel names of the interface contract (docs/icd.md).
CHANNELS = {
    "ADCS_STAR_TRACKER": "star_tracker_t",
    "ADCS_WHEEL_TACH": "wheel_tach_t",
    "ADCS_GYRO": "gyro_t",
    "ADCS_WHEEL_CMD": "wheel_cmd_t",
    "ADCS_FSW_TLM": "fsw_telemetry_t",
    "ADCS_TRUTH": "truth_t",
    "ADCS_RUN_CONTROL": "run_control_t",
    "ADCS_FSW_TABLE": "fsw_table_t",
    "ADCS_FSW_TABLE_STATUS": "fsw_table_status_t",
}


def load(build: Path | None = None) -> ModuleType:
    """Import and return the generated ``adcs`` package, with every type of TYPE_NAMES and LINK_TYPE_NAMES loaded."""
    path = str(lcmgen_python_dir(build))
    if path not in sys.path:
        sys.path.insert(0, path)
    pkg = importlib.import_module("adcs")
    for name in TYPE_NAMES + LINK_TYPE_NAMES:
        try:
            importlib.import_module(f"adcs.{name}")
        except ModuleNotFoundError:  # a build tree of an older contract than this harness
            raise BuildNotFoundError(f"{path}: the generated LCM types have no {name} (a build of another version of "
                                     "lcmtypes/): rebuild it, target adcs_lcmtypes_py") from None
        if not isinstance(getattr(pkg, name), type):  # the package's __init__.py lacks the type's import
            raise BuildNotFoundError(f"{path}: the generated package adcs does not export the class {name} (an "
                                     "incomplete __init__.py): rebuild it, target adcs_lcmtypes_py")
    return pkg


def fingerprint(lcm_class: type) -> int:
    """The 64-bit fingerprint lcm-gen computed for a type (the version of its contract)."""
    raw = lcm_class._get_packed_fingerprint()  # 8 bytes, big endian
    return int.from_bytes(raw, "big")
