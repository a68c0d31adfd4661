"""Values the reviewer's fuzzing found accepted that must be refused, and a misleading reason.

Each test names the bad input; each fails on the code before its fix (the threshold and
the contour dtype were accepted, a grasp of another object was simulated, and a
fingertip-sized object was said to be only too curved).
"""

import numpy as np
import pytest

from experiments.scenarios import canonical_tasks
from experiments.sim import Workcell
from hand import BarrettHand
from planner import PlannerError, Task, plan
from planner.heuristic import HeuristicOptions
from vision import ellipse

FINGER = BarrettHand().finger_width


@pytest.mark.parametrize("threshold", [-5.0, 0.0, -1e-9, np.nan, np.inf, "3", True])
def test_region_threshold_must_be_a_positive_distance(threshold):
    with pytest.raises(PlannerError, match=r"threshold.*received"):
        HeuristicOptions(threshold=threshold)
    with pytest.raises(PlannerError, match=r"threshold.*received"):
        plan(canonical_tasks()["round-heart"], threshold=threshold)


def test_region_threshold_keeps_its_default_and_positive_values():
    assert HeuristicOptions().threshold is None
    assert HeuristicOptions(threshold=4).threshold == 4.0
    assert isinstance(HeuristicOptions(threshold=np.float32(2.5)).threshold, float)
    result = plan(canonical_tasks()["round-heart"], threshold=5.0)
    assert result.details.threshold == 5.0


@pytest.mark.parametrize(
    "contour",
    [
        np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=bool),  # a unit square as bools
        np.array([["0", "0"], ["9", "0"], ["9", "9"], ["0", "9"]]),  # digits as text
        np.array([[0, 0], [9, 0], [9, 9], [0, 9]], dtype="datetime64[s]"),
    ],
)
def test_non_numeric_contour_dtypes_are_refused(contour):
    square = np.array([[0.0, 0.0], [9.0, 0.0], [9.0, 9.0], [0.0, 9.0]])
    with pytest.raises(PlannerError, match=r"initial .*numeric.*received"):
        Task(contour, square)
    with pytest.raises(PlannerError, match=r"target .*numeric.*received"):
        Task(square, contour)


def test_non_numeric_centre_is_refused():
    with pytest.raises(PlannerError, match="centre"):
        Task(ellipse(40.0, 30.0), ellipse(30.0, 40.0), centre=np.array([True, False]))


def test_integer_contours_are_still_accepted():
    square = np.array([[0, 0], [9, 0], [9, 9], [0, 9]], dtype=np.int32)
    task = Task(square, square.astype(np.uint16))
    assert task.initial.dtype == np.float64 and task.target.dtype == np.float64


@pytest.mark.parametrize("method", ["heuristic", "exhaustive", "convex"])
@pytest.mark.parametrize("size", [(5.0, 4.0), (4.0, 3.0), (10.0, 8.0)])
def test_object_smaller_than_a_fingertip_is_said_to_be(method, size):
    a, b = size
    result = plan(Task(ellipse(a, b), ellipse(0.8 * a, 0.75 * b)), method=method)
    assert result.best is None
    assert result.reason.startswith(f"{result.failed_stage}: ")
    assert "smaller than a fingertip" in result.reason
    assert f"{2 * a:.1f} mm across" in result.reason and f"{FINGER:.1f} mm" in result.reason


def test_objects_larger_than_a_fingertip_get_no_size_note():
    # 24 x 20 mm: wider than a fingertip, still no grasp; and the canonical tasks
    result = plan(Task(ellipse(12.0, 10.0), ellipse(9.0, 7.0)))
    assert result.best is None and "fingertip" not in result.reason
    for task in canonical_tasks().values():
        assert plan(task).best is not None


def test_workcell_refuses_the_grasp_of_another_object():
    tasks = canonical_tasks()
    grasp = plan(tasks["round-heart"]).best
    with pytest.raises(ValueError, match=r"grasp.*contour.*F\d.*mm"):
        Workcell(tasks["sponge-heart"], grasp)
    # the same object toward another target: the grasp lies on it, so it is accepted
    Workcell(tasks["cross-ellipse"], grasp, mesh_size=8.0)


def test_workcell_refuses_a_grasp_moved_off_its_object():
    task = canonical_tasks()["square-squeeze"]
    grasp = plan(task).best
    moved = Task(task.initial, task.target).transformed(translation=(3.0, 0.0))
    with pytest.raises(ValueError, match="grasp"):
        Workcell(moved, grasp)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda h: h.solve_spread(0.3, (10.0, 10.0, 1.0)), r"point.*received"),
        (lambda h: h.solve_spread(np.zeros(3), np.ones((4, 2))), r"theta_c.*broadcast"),
        (lambda h: h.solve_spread(0.3, (40.0, 10.0), centre=(np.nan, 0.0)), r"centre.*received"),
        (lambda h: h.pivots(0.3, centre=(1.0, 2.0, 3.0)), r"centre.*received"),
        (lambda h: h.finger_paths(0.3, 2.0, centre="origin"), r"centre.*received"),
        (lambda h: BarrettHand(stroke="5"), r"stroke.*received"),
        (lambda h: BarrettHand(finger_width=True), r"finger_width.*received"),
    ],
)
def test_hand_refuses_malformed_points_centres_and_settings(call, match):
    with pytest.raises(ValueError, match=match):
        call(BarrettHand())
