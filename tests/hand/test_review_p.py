"""Regression tests of the hand defects found by the second fuzzing review (review_p)."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.scenarios import heart, rounded_rectangle
from hand import BarrettHand
from hand.barrett import MU_MAX
from planner import Task, plan
from planner.convex.forceclosure import MU_MAX as PLANNER_MU_MAX

# --------------------------------------------------------------------------- defect 5


@pytest.mark.parametrize("degrees", [89.5, 89.99])
def test_p5_a_friction_angle_above_atan_mu_max_is_refused_by_the_hand(degrees):
    # accepted before, then plan(method="exhaustive" or "convex") failed on "mu ... 114.58"
    with pytest.raises(ValueError, match=r"^friction_angle must be at most atan\(MU_MAX\)"):
        BarrettHand(friction_angle=np.radians(degrees))


def test_p5_the_bound_is_the_planners_and_the_hand_at_the_bound_plans():
    assert MU_MAX == PLANNER_MU_MAX == 100.0
    hand = BarrettHand(friction_angle=float(np.arctan(MU_MAX)))
    assert hand.mu == MU_MAX  # tan(atan(100)) rounds to 100.00000000000004
    task = Task(rounded_rectangle(100.0, 70.0, 5.0), heart(88.0))
    coarse = {"theta_step_deg": 4.0, "phi_step_deg": 4.0}
    for method, extra in (("exhaustive", coarse), ("convex", {})):
        assert plan(task, hand=hand, method=method, **extra).best is not None
