"""ContourObserver on rendered frames of the kinematic stand-in, fingertips drawn over it.

Six steps of the loop on the demo's Kinect geometry (render + track: about 0.1 s a step).
"""

import dataclasses
from functools import cache

import numpy as np
import pytest

from experiments.scenarios import DEMO_LAYOUT, canonical_tasks
from planner import plan
from planner.control import ShapeController, contour_error
from planner.convex.reshaping import default_stiffness
from planner.geometry import nearest_on_contour
from tests.planner.control.fakes import LinearHand
from vision import ContourObserver, render_scene


@cache
def _heart():
    task = canonical_tasks()["sponge-heart"]
    return task, plan(task).best


def _rendered(hand):
    count = [0]

    def source():
        count[0] += 1
        layout = dataclasses.replace(DEMO_LAYOUT, fingertips=hand.fingertips())
        return render_scene(hand.contour(), None, layout=layout, seed=count[0], layout_seed=0)

    return source


@cache
def _loop(controller="adaptive"):
    task, grasp = _heart()
    hand = LinearHand(task, grasp, default_stiffness(23.0))
    observer = ContourObserver(_rendered(hand), DEMO_LAYOUT.view(), task.initial, record=True)
    result = ShapeController(hand, observer, task, grasp, controller, max_steps=6).run()
    return hand, observer, result


def test_tracked_contour_stays_within_1_5_px_of_the_truth_away_from_the_fingertips():
    hand, observer, result = _loop()
    assert result.steps == 6
    mm_per_px = DEMO_LAYOUT.view().mm_per_px
    # replay the true contours of every step from the commands
    q = np.vstack([np.zeros(3), np.cumsum(result.commands, axis=0)])
    for contour, hidden, travel in zip(result.contours, observer.hidden, q, strict=True):
        truth = hand.x0 + (hand.A @ travel).reshape(-1, 2)
        gap_px = nearest_on_contour(contour, truth)[0] / mm_per_px
        assert gap_px[~hidden].mean() < 1.5
    # the fingertips do hide part of the contour, and the loop knows which
    assert all(h.any() for h in observer.hidden[1:])


def test_hidden_points_keep_a_sensible_estimate_and_the_loop_reduces_the_true_error():
    hand, observer, result = _loop()
    task, _ = _heart()
    truth = hand.contour()
    hidden = observer.hidden[-1]
    gap = nearest_on_contour(result.final_contour[hidden], truth)[0]
    # estimates of the hidden points: last seen, pulled out of the fingers; within 3 mm
    assert gap.mean() < 3.0
    assert contour_error(truth, task.target) < 0.8 * contour_error(task.initial, task.target)
    assert result.reduction > 0.2
    assert len(observer.images) == result.steps + 1
    assert len(observer.contours_px) == result.steps + 1
    assert np.all(result.timings["frame"] > 0)


def test_observer_bad_inputs():
    task, _ = _heart()
    view = DEMO_LAYOUT.view()
    with pytest.raises(ValueError, match="callable"):
        ContourObserver(None, view, task.initial)
    with pytest.raises(ValueError, match="PalmView"):
        ContourObserver(lambda: None, "view", task.initial)
    with pytest.raises(ValueError, match="not a Frame"):
        ContourObserver(lambda: None, view, task.initial)(np.zeros((3, 2)), 11.5)
