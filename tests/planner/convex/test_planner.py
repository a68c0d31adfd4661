"""plan(method="convex"): the cascade's candidates filtered and ranked by convex programs."""

import numpy as np
import pytest

from experiments.scenarios import canonical_tasks, ellipse
from hand import BarrettHand
from planner import Task, force_closure, plan
from planner.geometry import nearest_on_contour
from tests.helpers import lp_force_closure

HAND = BarrettHand()
TASKS = canonical_tasks()


@pytest.mark.parametrize("name", ["sponge-heart", "cross-ellipse"])
def test_convex_grasps_are_held_by_the_hand(name):
    task = TASKS[name]
    result = plan(task, method="convex")
    assert result.method == "convex" and result.best is not None, result.reason
    scores = [g.score for g in result.grasps]
    assert scores == sorted(scores, reverse=True)
    for g in result.grasps:
        assert g.phi >= np.pi / 2
        assert np.all(nearest_on_contour(g.contacts, task.initial)[0] <= 0.5)
        assert g.extras["hand_margin"] > 0 and g.extras["free_margin"] >= g.extras["hand_margin"]
        assert 0.0 <= g.extras["fraction"] <= 1.0
        assert np.all((g.extras["delta"] >= -1e-9) & (g.extras["delta"] <= HAND.stroke + 1e-9))
        # The pushes lie inside the friction cones, and the contacts are force closure by
        # the independent LP and by the restricted SOCP through the public entry point.
        assert np.all(g.beta < HAND.friction_angle)
        assert lp_force_closure(g.contacts, g.normals, HAND.mu)
        held = force_closure(g.contacts, g.normals, HAND.mu, directions=g.push_directions)
        assert held.feasible and held.margin > 0 and held.status == "optimal"


def test_convex_funnel_reports_both_force_closure_tests():
    result = plan(TASKS["round-heart"], method="convex")
    funnel = result.funnel
    assert funnel["force closure (free)"] <= funnel["accurate grasps"]
    assert funnel["force closure (hand)"] <= funnel["force closure (free)"]
    assert "convex evaluation" in result.timings
    ev = result.details.evaluation
    assert len(ev) == funnel["accurate grasps"]


def test_convex_planner_reports_no_grasp_when_pulling_is_needed():
    obj = ellipse(40.0, 30.0)
    result = plan(Task(obj, 1.3 * obj), method="convex")
    assert result.best is None and "pull" in result.reason


def test_convex_solver_path_agrees_with_fast_path():
    task = TASKS["cross-ellipse"]
    fast = plan(task, method="convex").details.evaluation
    slow = plan(task, method="convex", evaluation="solver").details.evaluation
    assert np.array_equal(fast.hand_feasible, slow.hand_feasible)
    assert np.allclose(fast.fraction, slow.fraction, atol=1e-4)
