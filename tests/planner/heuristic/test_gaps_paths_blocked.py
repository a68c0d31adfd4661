"""The heuristic's fallback when every finger path found is blocked by the contour.

The branch and bound stops once no remaining triple can beat the best held grasp
(:class:`planner.heuristic.search.BranchAndBound`). When the ranking then drops every
held grasp because a finger closing along its path meets the contour before its contact
(a contact inside a concavity), the pruned triples are evaluated too; when they give
nothing either, the run fails at the ranking with :data:`PATHS_BLOCKED`. Both happen on
concave Kimia objects whose targets have local dents (about one seeded task in 4000);
the two below were found by that search.
"""

from __future__ import annotations

import numpy as np
import pytest

from planner import Stage, Task, plan
from planner.geometry import cast_finger_paths
from planner.heuristic import search
from planner.heuristic.ranking import PATHS_BLOCKED
from planner.heuristic.variants import ROBUST
from planner.prepared import prepare_task
from tests.planner.gaps_tasks import dented_kimia


def _schedule(task: Task) -> list[float]:
    return ROBUST.thresholds(prepare_task(task).distance_target)


@pytest.fixture
def rest_calls(monkeypatch):
    """Record (triples evaluated, triples in all, held batches) at each fallback."""
    calls = []
    original = search._Search.rest

    def spy(self):
        calls.append((self.pos, self.order.size, len(self.stable)))
        original(self)

    monkeypatch.setattr(search._Search, "rest", spy)
    return calls


def test_the_pruned_triples_give_the_grasp_when_every_held_one_is_blocked(rest_calls):
    task = dented_kimia(17962)
    result = plan(task, threshold=_schedule(task)[1])
    assert result.best is not None, result.reason
    # the fallback ran once, after a branch and bound that had held grasps and had
    # pruned triples, and left none pruned
    assert len(rest_calls) == 1
    evaluated, total, held = rest_calls[0]
    assert held > 0 and evaluated < total
    assert result.details.pruned_triples == 0
    # every returned grasp's fingers meet the contour first at their contacts
    for g in result.grasps:
        away = -g.push_directions[None]  # from the convergence point toward each finger
        hits, edge = cast_finger_paths(g.convergence[None], away, task.initial)
        assert np.all(edge >= 0)
        assert np.linalg.norm(hits[0] - g.contacts, axis=1).max() < 0.5


def test_every_path_blocked_fails_at_the_ranking_with_paths_blocked(rest_calls):
    task = dented_kimia(3835)
    result = plan(task, threshold=_schedule(task)[0])
    assert result.best is None
    assert result.failed_stage is Stage.RANKING
    assert result.reason.startswith(f"{Stage.RANKING}: {PATHS_BLOCKED}")
    funnel = result.funnel
    assert funnel[Stage.FORCE_CLOSURE_HAND] > 0 and funnel[Stage.RANKING] == 0
    assert len(rest_calls) == 1 and result.details.pruned_triples == 0
    # the same task plans with the next threshold of the schedule (the default run)
    assert plan(task).best is not None


@pytest.mark.parametrize("method", ["heuristic", "convex"])
def test_blocked_paths_at_the_last_threshold_end_the_schedule_with_paths_blocked(method):
    # the convex planner ranks the cascade's accurate grasps and drops blocked paths too
    task = dented_kimia(16142)
    result = plan(task, method=method)
    assert result.best is None
    assert result.failed_stage is Stage.RANKING
    assert result.details.attempt == len(_schedule(task)) - 1
    assert f"(also with lowered thresholds: {Stage.RANKING}: {PATHS_BLOCKED})" in result.reason
    assert result.funnel[Stage.FORCE_CLOSURE_HAND] > 0 and result.funnel[Stage.RANKING] == 0
