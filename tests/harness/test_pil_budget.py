"""The budgets benchmark's arithmetic (harness/adcs_harness/pil_budget.py): ratios of the median instructions, each
goal met or not, the printed table, and the review gates made from them (hand-made figures)."""

from __future__ import annotations

from typing import Any

import pytest

from adcs_harness import pil_budget
from adcs_harness.evidence import review

pytestmark = pytest.mark.req("PIL-07")


def _img(median: float, stack: int, state: int, same: bool = True) -> dict[str, Any]:
    scen = {"instructions_per_step": {"steps": 500, "min": 100, "median": median, "max": median + 10, "mean": median},
            "update_steps": {"steps": 467, "min": 100, "median": median, "max": median + 10, "mean": median},
            "propagation_steps": {"steps": 33, "min": 100, "median": median - 50, "max": median, "mean": median - 50},
            "stack_worst_bytes": stack}
    return {"instructions_per_step": scen["instructions_per_step"], "ekf": scen, "mekf": scen,
            "stack_worst_bytes": stack, "static_ram_bytes": 30000, "flash_bytes": 100000, "state_bytes": state,
            "identical_to_host": same}


def test_ratios_and_goals_from_the_medians() -> None:
    # fix 3000, f32 soft 8000, f32 M4F 1800: 3000/8000 = 0.375 <= 0.5, 3000/1800 = 1.667 > 1.5, 1800 <= 2000.
    targets = {"f32_cortex-m4f": _img(1800, 432, 2280), "fix_cortex-m3": _img(3000, 1100, 4080),
               "f32_cortex-m3": _img(8000, 648, 2280)}
    ratios, rows = pil_budget.goals(targets)
    assert ratios == {"fix_cortex-m3/f32_cortex-m3": 0.375, "fix_cortex-m3/f32_cortex-m4f": round(3000 / 1800, 3)}
    met = {r["name"]: (r["value"], r["met"]) for r in rows}
    assert met["median instructions fix_cortex-m3 / f32_cortex-m3 (soft-float)"] == (0.375, True)
    assert met["median instructions fix_cortex-m3 / f32_cortex-m4f"] == (1.667, False)
    assert met["median instructions per step f32_cortex-m4f"] == (1800, True)
    assert met["worst stack of one step fix_cortex-m3 [B]"] == (1100, False)  # over 1024
    assert met["worst stack of one step f32_cortex-m3 [B]"] == (648, True)
    assert met["state sizeof(adcs_fsw_state_t) fix_cortex-m3 [B]"] == (4080, True)  # 4080 <= 4096
    assert len(rows) == 3 + 2 * len(targets)


def test_a_missing_image_is_a_goal_not_met() -> None:
    _, rows = pil_budget.goals({"f32_cortex-m4f": _img(1800, 432, 2280)})
    ratio_rows = [r for r in rows if "/" in r["name"]]
    assert len(ratio_rows) == 2 and all(r["value"] is None and not r["met"] for r in ratio_rows)


def test_table_prints_every_image_and_verdict() -> None:
    targets = {"f32_cortex-m4f": _img(2917, 432, 2280), "fix_cortex-m3": _img(97210, 1352, 4080),
               "f32_cortex-m3": _img(49545.5, 648, 2280)}
    ratios, rows = pil_budget.goals(targets)
    text = pil_budget.table({"targets": targets, "ratios": ratios, "goals": rows})
    assert "49545.5" in text and "97210" in text
    assert "fix_cortex-m3 / f32_cortex-m3 (soft-float): 1.96 (goal <= 0.5): NOT met" in text
    assert "worst stack of one step f32_cortex-m4f [B]: 432 (goal <= 1024): met" in text


def test_review_gates_follow_the_goals() -> None:
    targets = {"f32_cortex-m4f": _img(1800, 432, 2280), "fix_cortex-m3": _img(3000, 900, 4080, same=False),
               "f32_cortex-m3": _img(8000, 648, 2280)}
    doc = {"instructions_per_step": {"min": 1000, "median": 1800, "max": 1900}, "identical_to_host": True,
           "targets": targets}
    _, gates = review.read_pil(doc)
    by = {g["name"]: g["pass"] for g in gates}
    assert by["PIL median instructions fix_cortex-m3 / f32_cortex-m4f"] is False
    assert by["PIL median instructions fix_cortex-m3 / f32_cortex-m3 (soft-float)"] is True
    assert by["PIL outputs bit-identical to the host fix core, fix_cortex-m3"] is False
    with pytest.raises(review.EvidenceError, match="'targets' missing"):
        review.read_pil({"instructions_per_step": {"min": 1, "median": 2, "max": 3}})
