"""Targets that are the object with a few local dents (review_d, defect 3).

Their distance maps are skewed (most target points lie on the object), so the robust
schedule's lowered thresholds reach 0 (``mean - sigma`` < 0). Before bf3dd81 the schedule
went on to those thresholds and found held, reachable grasps; bf3dd81 dropped them and
the heuristic and convex planners returned no grasp. The schedule now ends at 0
(:data:`planner.heuristic.variants.LOWEST_THRESHOLD`), which gives the same grasps.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from experiments.scenarios import kimia_contour, kimia_names
from hand import BarrettHand
from planner import GraspArrays, PlannerError, Task, plan
from planner.heuristic.options import HeuristicOptions
from planner.heuristic.ranking import held_by_hand
from planner.heuristic.variants import LOWEST_THRESHOLD, ROBUST
from planner.pipeline import within_reach
from planner.prepared import prepare_task
from vision import random_blob


def _dented_tasks(count: int) -> list[Task | None]:
    """The random pushable tasks of the review (seed 11): a blob or Kimia object of
    radius 30-110 mm, its target the object with 2-4 Gaussian dents, both shifted by a
    random offset; None where the dented target intersects itself."""
    rng = np.random.default_rng(11)
    names = kimia_names()
    tasks: list[Task | None] = []
    for i in range(count):
        r = float(rng.uniform(30, 110))
        if i % 2:
            obj = random_blob(r, seed=i, roughness=0.1)
        else:
            obj = kimia_contour(names[(7 * i) % len(names)], 2 * r)
        c = obj.mean(0)
        rad = obj - c
        ang = np.arctan2(rad[:, 1], rad[:, 0])
        k = rng.integers(2, 5)
        dent = sum(
            rng.uniform(3, 0.15 * r) * np.exp(-(np.angle(np.exp(1j * (ang - a))) ** 2) / 0.15)
            for a in rng.uniform(0, 2 * np.pi, k)
        )
        tgt = c + rad * (1 - dent / np.maximum(np.linalg.norm(rad, axis=1), 1e-9))[:, None]
        off = rng.normal(0, 15, 2)
        try:
            tasks.append(Task(obj + off, tgt + off))
        except PlannerError:
            tasks.append(None)
    return tasks


@pytest.fixture(scope="module")
def dented():
    return _dented_tasks(39)


def _arrays(grasp) -> GraspArrays:
    """One grasp as a one-row GraspArrays (Grasp carries every field of it)."""
    return GraspArrays(
        **{f.name: np.asarray(getattr(grasp, f.name))[None] for f in fields(GraspArrays)}
    )


# heuristic: tasks 6, 10, 36, 38 were lost at bf3dd81; convex: the same and task 12
@pytest.mark.parametrize(
    ("index", "methods"),
    [
        (6, ("heuristic", "convex")),
        (10, ("heuristic", "convex")),
        (12, ("convex",)),
        (36, ("heuristic", "convex")),
        (38, ("heuristic", "convex")),
    ],
)
def test_a_dented_target_plans_a_held_reachable_grasp_at_the_lowest_threshold(
    dented, index, methods
):
    task, hand = dented[index], BarrettHand()
    for method in methods:
        result = plan(task, method=method)
        assert result.best is not None, (method, result.reason)
        details = result.details
        distance = details.prepared.distance_target
        assert distance.mean() - distance.std() < 0.0  # the schedule reached its floor
        schedule = ROBUST.thresholds(distance)
        assert details.threshold == schedule[-1] == LOWEST_THRESHOLD  # the one used
        assert details.attempt == len(schedule) - 1 >= 1
        assert details.regions.threshold == details.threshold
        for grasp in result.grasps:
            assert held_by_hand(_arrays(grasp), hand)[0], method
            assert within_reach(grasp.contacts[None], task.centre, hand, np.array([grasp.theta_c]))[
                0
            ], method
            assert grasp.phi > np.radians(90.0)


def test_the_schedule_ends_at_zero_and_a_lower_threshold_selects_the_same_regions(dented):
    hand = BarrettHand()
    reached = 0
    for task in dented:
        if task is None:
            continue
        prep = prepare_task(task, hand)
        distance = prep.distance_target
        schedule = ROBUST.thresholds(distance)
        assert schedule[0] == pytest.approx(distance.mean())
        assert all(a > b for a, b in zip(schedule, schedule[1:], strict=False))
        assert all(t > LOWEST_THRESHOLD for t in schedule[:-1]) and schedule[-1] >= 0.0
        if distance.mean() - distance.std() > 0.0:
            assert schedule == pytest.approx(
                [distance.mean() - k * distance.std() for k in (0.0, 0.5, 1.0)]
            )
            continue
        reached += 1
        assert schedule[-1] == LOWEST_THRESHOLD
        # below 0, only target points lying exactly on the object could be added
        at_zero = ROBUST.find_regions(prep, hand, 0.0)
        below = ROBUST.find_regions(prep, hand, float(distance.mean() - distance.std()))
        if distance.min() > 0.0:
            assert at_zero.n_primary == below.n_primary and len(at_zero) == len(below)
            assert all(
                np.array_equal(a, b)
                for a, b in zip(at_zero.target_idx, below.target_idx, strict=True)
            )
    assert reached >= 10


def test_a_user_threshold_of_zero_is_still_refused():
    with pytest.raises(ValueError, match="threshold"):
        HeuristicOptions(threshold=0.0)
    with pytest.raises(ValueError, match="threshold"):
        HeuristicOptions(threshold=-0.4)
