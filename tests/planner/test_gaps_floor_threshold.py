"""Whether grasps found at the robust schedule's floor (LOWEST_THRESHOLD = 0) are useful.

At the floor every target point off the object, down to the resampling's error, is a
grasp region, so a grasp found there may put its fingers where the target needs no
motion. A grasp is useful for shape control when at least one of its contacts lies
farther from the target than the planner's own "already matches" tolerance (one
sampling step, :attr:`planner.prepared.PreparedTask.match_tolerance`): a finger then
pushes where the target differs from the object. The distance is measured here by an
independent path (nearest point of the target contour), not the planner's distance map.
"""

from __future__ import annotations

import dataclasses

import pytest

from planner import plan
from planner.exhaustive import plan_exhaustive
from planner.geometry import nearest_on_contour
from planner.heuristic.variants import LOWEST_THRESHOLD
from tests.planner.gaps_tasks import dented_kimia
from tests.planner.test_dented_targets import _dented_tasks


def _pushes_a_dent(task, grasp, prepared) -> bool:
    """Whether a contact of ``grasp`` lies farther than one sampling step from the target."""
    gap = nearest_on_contour(grasp.contacts, task.target)[0]
    return bool(gap.max() > prepared.match_tolerance)


@pytest.mark.parametrize("index", [6, 10, 36, 38])
def test_the_reviewers_dented_targets_plan_a_useful_heuristic_grasp_at_the_floor(index):
    task = _dented_tasks(39)[index]
    result = plan(task)
    assert result.best is not None, result.reason
    assert result.details.threshold == LOWEST_THRESHOLD
    prepared = result.details.prepared
    assert _pushes_a_dent(task, result.best, prepared)
    # the distance map the ranking reads agrees with the independent measure
    gap = nearest_on_contour(result.best.contacts, task.target)[0]
    assert result.best.distance == pytest.approx(gap.sum(), abs=3 * prepared.spacing_initial)


@pytest.mark.parametrize("seed", [104, 119])
def test_the_exhaustive_baseline_pushes_a_dent_on_tasks_planned_at_the_floor(seed):
    task = dented_kimia(seed)
    heuristic = plan(task)
    assert heuristic.details.threshold == LOWEST_THRESHOLD
    result = plan_exhaustive(task, prepared=heuristic.details.prepared)
    assert result.best is not None, result.reason
    assert _pushes_a_dent(task, result.best, heuristic.details.prepared)


@pytest.mark.parametrize("method", ["heuristic", "convex"])
@pytest.mark.parametrize("seed", [104, 119])
def test_a_grasp_planned_at_the_floor_pushes_where_the_target_differs(seed, method):
    # these grasps touched within 0.05 mm of the target (total distance 0.05-0.12 mm)
    # where the exhaustive baseline pushes a 6.5-7.7 mm dent: no grasp is the honest plan
    task = dented_kimia(seed)
    result = plan(task, method=method)
    assert result.details.threshold == LOWEST_THRESHOLD
    assert result.best is None and result.funnel["ranking"] == 0
    assert "none pushes where the target differs" in result.reason
    assert result.failed_stage == "ranking"


def test_only_the_grasps_that_push_nowhere_are_dropped():
    # the order of the others is kept, and tasks whose grasps push are unchanged
    from experiments.scenarios import canonical_tasks
    from planner.pipeline import StageLog, pushing_grasps

    task = canonical_tasks()["sponge-heart"]
    result = plan(task)
    prepared = result.details.prepared
    useless = dataclasses.replace(result.grasps[1], contacts=prepared.target[[0, 120, 240]])
    useless = dataclasses.replace(
        useless, contacts=nearest_on_contour(useless.contacts, task.target)[1]
    )
    mixed = [result.grasps[0], useless, *result.grasps[2:]]
    log = StageLog()
    kept = pushing_grasps(prepared, mixed, log)
    assert kept == [result.grasps[0], *result.grasps[2:]]
    assert log.funnel["ranking"] == len(kept)
