"""Invariances of every planner (issue 12), within one sampling step of the contour.

* Rotating and translating the task and the palm centre moves the best grasp rigidly.
  The exhaustive baseline samples F3's direction on a fixed 1 deg (here 3 deg) grid in
  the palm frame, so it is turned by a multiple of its step (a symmetry of its grid);
  the heuristic and convex planners by an arbitrary angle.
* Scaling the task uniformly about the palm centre, with the hand scaled by the same
  factor (pivot offset, finger width, stroke), scales the best grasp.
* The start index and the point order of both contours change nothing.

The tasks are the sponge-heart and seeded random blobs (no symmetric task: a symmetric
object has several equally good grasps, and a rotation may pick another copy).
"""

from __future__ import annotations

import numpy as np
import pytest

from experiments.bench_robustness import random_task
from experiments.scenarios import canonical_tasks
from hand import BarrettHand
from planner import Task, plan
from planner.geometry import rotation_matrix

METHODS = ("heuristic", "exhaustive", "convex")
COARSE = {"exhaustive": {"theta_step_deg": 3.0, "phi_step_deg": 3.0}}


def invariance_tasks() -> list[Task]:
    tasks = [canonical_tasks()["sponge-heart"]]
    seeds = (1, 8, 12)  # the first random tasks with a grasp by every method
    tasks += [random_task(np.random.default_rng([2026, s])) for s in seeds]
    return tasks


TASKS = invariance_tasks()


def solve(task: Task, method: str, hand: BarrettHand | None = None):
    result = plan(task, hand=hand, method=method, **COARSE.get(method, {}))
    assert result.best is not None, result.reason
    return result.best, result.details.prepared.spacing_initial


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("index", range(len(TASKS)))
def test_rigid_motion_moves_the_grasp_rigidly(method, index):
    task = TASKS[index]
    best, step = solve(task, method)
    angle = np.radians(30.0 if method == "exhaustive" else 41.3)
    shift = np.array([17.0, -9.5])
    moved, _ = solve(task.transformed(angle, shift), method)
    rot = rotation_matrix(angle)
    np.testing.assert_allclose(moved.contacts, best.contacts @ rot.T + shift, atol=step)
    np.testing.assert_allclose(moved.convergence, rot @ best.convergence + shift, atol=step)
    assert moved.phi == pytest.approx(best.phi, abs=np.radians(1.0))
    assert moved.distance == pytest.approx(best.distance, abs=3 * step)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("index", range(len(TASKS)))
def test_uniform_scaling_with_the_hand_scales_the_grasp(method, index):
    task = TASKS[index]
    best, step = solve(task, method)
    s = 1.7
    default = BarrettHand()
    hand = BarrettHand(
        pivot_offset=s * default.pivot_offset,
        finger_width=s * default.finger_width,
        stroke=s * default.stroke,
    )
    c = task.centre
    scaled = Task(c + s * (task.initial - c), c + s * (task.target - c), centre=c)
    big, _ = solve(scaled, method, hand)
    np.testing.assert_allclose(big.contacts, c + s * (best.contacts - c), atol=s * step)
    assert big.phi == pytest.approx(best.phi, abs=np.radians(1.0))
    assert big.distance == pytest.approx(s * best.distance, abs=3 * s * step)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("index", range(1, len(TASKS)))
def test_start_index_and_point_order_change_nothing(method, index):
    task = TASKS[index]
    best, step = solve(task, method)
    n, m = len(task.initial), len(task.target)
    for variant in (
        Task(np.roll(task.initial, n // 3, axis=0), np.roll(task.target, -5, axis=0), task.centre),
        Task(task.initial[::-1], np.roll(task.target[::-1], m // 2, axis=0), task.centre),
    ):
        other, _ = solve(variant, method)
        np.testing.assert_allclose(other.contacts, best.contacts, atol=step)
        assert other.distance == pytest.approx(best.distance, abs=step)
