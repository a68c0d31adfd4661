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

import numpy as np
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
    assert "pulling" not in result.reason  # the exhaustive baseline pushes its dent
    assert result.failed_stage == "ranking"


def test_only_the_grasps_that_push_nowhere_are_dropped_and_before_the_cut():
    # the convex planner ranked non-pushing grasps first on this task: with the filter
    # after the max_grasps cut, max_grasps=1 and 2 returned no grasp though 2 push
    task = _dented_tasks(39)[6]
    full = plan(task, method="convex", max_grasps=50)
    assert full.best is not None
    for most in (1, 2, 3):
        result = plan(task, method="convex", max_grasps=most)
        assert len(result.grasps) == min(most, len(full.grasps))
        assert [g.contacts.tolist() for g in result.grasps] == [
            g.contacts.tolist() for g in full.grasps[:most]
        ]
        for g in result.grasps:
            assert _pushes_a_dent(task, g, result.details.prepared)


def test_pushes_target_against_an_independent_measure():
    from experiments.scenarios import canonical_tasks
    from planner.heuristic.ranking import (
        PATHS_BLOCKED,
        PUSHES_BLOCKED,
        pushes_target,
        ranking_reason,
    )
    from planner.types import GraspArrays

    task = canonical_tasks()["sponge-heart"]
    result = plan(task)
    prepared = result.details.prepared
    on_target = nearest_on_contour(prepared.target[[0, 120, 240]], task.target)[1]
    contacts = np.stack([result.best.contacts, on_target])
    gaps = nearest_on_contour(contacts.reshape(-1, 2), task.target)[0].reshape(2, 3)
    assert (gaps.max(axis=1) > prepared.match_tolerance).tolist() == [True, False]
    k = len(contacts)
    arrays = GraspArrays(
        theta_c=np.zeros(k),
        phi=np.zeros(k),
        convergence=np.zeros((k, 2)),
        contacts=contacts,
        normals=np.zeros((k, 3, 2)),
        beta=np.zeros((k, 3)),
        distance=np.zeros(k),
        curvature=np.zeros(k),
        centre_offset=np.zeros(k),
        regions=np.zeros((k, 3), dtype=int),
    )
    assert pushes_target(prepared, arrays).tolist() == [True, False]
    assert pushes_target(prepared, arrays.subset(np.zeros(k, dtype=bool))).size == 0
    # why nothing was built from them: some push (all blocked, then), none, or all
    assert ranking_reason(prepared, arrays) == PUSHES_BLOCKED
    assert ranking_reason(prepared, arrays.subset([1])).startswith("every grasp left")
    assert ranking_reason(prepared, arrays.subset([0])) == PATHS_BLOCKED


def test_a_target_that_differs_only_outside_says_it_asks_for_pulling():
    # a disc whose target bulges outward at 90 deg: the sampled grasps touch only where
    # the target matches, and the only difference asks for pulling
    from planner import Task

    t = np.linspace(0.0, 2 * np.pi, 240, endpoint=False)
    d = np.angle(np.exp(1j * (t - np.pi / 2)))
    disc = 40.0 * np.column_stack([np.cos(t), np.sin(t)])
    bulge = disc * (1.0 + 0.2 * np.exp(-((d / 0.3) ** 2)))[:, None]
    result = plan_exhaustive(Task(disc, bulge))
    assert result.best is None
    assert "none pushes where the target differs" in result.reason
    assert "asks for pulling" in result.reason
