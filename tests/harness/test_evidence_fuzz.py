"""The fuzzing campaign's crash account: a CI log alone must be enough to reproduce a crash."""
from __future__ import annotations

import pytest

from adcs_harness.evidence import fuzz

pytestmark = pytest.mark.req("REVIEW-01")

_PROGRESS = "INFO: Seed: 2718281828\n" + "\n".join(f"#{i}\tNEW    cov: 3797 ft: {21000 + i} corp: {i}/79Kb exec/s: 199" for i in range(200))
_CRASH = """
FUZZ INVARIANT VIOLATED tests/fuzz/fuzz_fsw_step.c:321: isfinite(out.torque_wheel_Nm[j])
  step 7 wheel 1: nan
==4242== ERROR: libFuzzer: deadly signal
    #0 0x55 in __sanitizer_print_stack_trace
SUMMARY: libFuzzer: deadly signal
MS: 2 ChangeBit-CopyPart-; base unit: 0123456789abcdef
0x0,0x1,0xff,
artifact_prefix='/ci/build/fuzz/artifacts/fsw_step_fix/'; Test unit written to /ci/build/fuzz/artifacts/fsw_step_fix/crash-abc
Base64: AAH/
"""


def test_crash_excerpt_starts_at_the_invariant_and_keeps_the_input() -> None:
    text = fuzz.crash_excerpt(_PROGRESS + _CRASH)
    lines = text.splitlines()
    assert lines[0] == "INFO: Seed: 2718281828"  # the seed first: with the input it reproduces the run
    assert lines[1].startswith("FUZZ INVARIANT VIOLATED tests/fuzz/fuzz_fsw_step.c:321")
    assert "Base64: AAH/" in lines and any("Test unit written to" in ln for ln in lines)
    assert not any(ln.startswith("#") for ln in lines)  # no fuzzing progress before the crash


def test_crash_excerpt_is_bounded_but_keeps_base64_past_the_bound() -> None:
    long_report = _CRASH.replace("    #0 0x55 in __sanitizer_print_stack_trace",
                                 "\n".join(f"    #{i} 0x55 in frame_{i}" for i in range(500)))
    lines = fuzz.crash_excerpt(_PROGRESS + long_report, max_lines=20).splitlines()
    assert len(lines) == 23  # the seed, 20 lines of the report, then the artifact line and its Base64
    assert lines[-1] == "Base64: AAH/" and "Test unit written to" in lines[-2]


def test_crash_excerpt_without_a_marker_is_the_tail() -> None:
    lines = fuzz.crash_excerpt(_PROGRESS, max_lines=5).splitlines()
    assert lines == ["INFO: Seed: 2718281828", *_PROGRESS.splitlines()[-5:]]


def test_seed_is_checked() -> None:
    assert fuzz.main(["--seed", "0", "--seconds", "1"]) == 2
    assert fuzz.main(["--seed", str(2**31), "--seconds", "1"]) == 2
