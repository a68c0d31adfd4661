"""The exhaustive baseline's spread range refusal, which no test reached."""

from __future__ import annotations

import pytest

from experiments.scenarios import canonical_tasks
from planner import PlannerError, plan
from planner.exhaustive import ExhaustiveOptions


@pytest.mark.parametrize(
    ("low", "high"), [(100.0, 90.0), (-1.0, 90.0), (90.0, 180.5), (181.0, 182.0)]
)
def test_a_spread_range_outside_zero_to_180_or_reversed_is_refused(low, high):
    with pytest.raises(PlannerError, match=r"need 0 <= phi_min_deg <= phi_max_deg <= 180"):
        ExhaustiveOptions(phi_min_deg=low, phi_max_deg=high)


def test_plan_passes_the_refusal_on():
    task = canonical_tasks()["round-heart"]
    with pytest.raises(PlannerError, match=r"^need 0 <= phi_min_deg .* received \[95, 92\]"):
        plan(task, method="exhaustive", phi_min_deg=95, phi_max_deg=92)


def test_the_whole_range_and_a_single_spread_are_accepted():
    assert ExhaustiveOptions(phi_min_deg=0.0, phi_max_deg=180.0).phi_max_deg == 180.0
    assert ExhaustiveOptions(phi_min_deg=90.0, phi_max_deg=90.0).phi_min_deg == 90.0
