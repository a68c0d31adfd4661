"""No grasp beyond the Barrett hand's reach (fuzz review, defect B)."""

import numpy as np
import pytest

from experiments.scenarios import heart, rounded_rectangle
from hand import BarrettHand
from planner import METHODS, Stage, Task, plan


def _task(scale: float) -> Task:
    return Task(initial=rounded_rectangle(100, 70, 5) * scale, target=heart(88) * scale)


def test_reach_is_the_pivot_offset_plus_the_finger_length():
    hand = BarrettHand()
    assert hand.reach == pytest.approx(25.0 + 50.0 + 70.0 + 50.0)
    assert BarrettHand(pivot_offset=10.0, finger_length=60.0).reach == pytest.approx(70.0)


@pytest.mark.parametrize("method", METHODS)
def test_an_object_in_metres_read_as_mm_is_out_of_reach(method):
    # the reviewer's case: contacts 35-50 m from the palm before the fix
    result = plan(_task(1000.0), method=method)
    assert result.best is None
    assert result.failed_stage == Stage.PREPARE
    assert result.reason.startswith("prepare: the object is beyond the hand's reach")
    assert "35000.1 mm from the palm centre" in result.reason
    assert "195.0 mm" in result.reason


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("finger_length", [170.0, 40.0])
def test_every_contact_is_within_reach(method, finger_length):
    hand = BarrettHand(finger_length=finger_length)
    result = plan(_task(1.0), hand=hand, method=method)
    assert result.best is not None, result.reason
    for grasp in result.grasps:
        reach = np.linalg.norm(grasp.contacts - result.details.prepared.centre, axis=1)
        assert np.all(reach <= hand.reach)
        bases = np.vstack([hand.pivots(grasp.theta_c), [[0.0, 0.0]]])  # F1, F2, F3's base
        assert np.all(np.linalg.norm(grasp.contacts - bases, axis=1) <= finger_length)


@pytest.mark.parametrize("method", METHODS)
def test_the_short_hand_loses_the_grasps_the_long_one_has(method):
    # with the BH8-262 the best grasp of this task touches 58 mm from the palm centre; a
    # hand with 20 mm fingers (45 mm reach) finds none and says why: F3, whose finger
    # starts at the palm centre, reaches no point of the object (35 mm away at least)
    long = plan(_task(1.0), method=method).best
    assert np.linalg.norm(long.contacts, axis=1).max() > 55.0
    short = plan(_task(1.0), hand=BarrettHand(finger_length=20.0), method=method)
    assert short.best is None and short.failed_stage is Stage.PREPARE
    assert "F3 cannot reach the object" in short.reason
    assert "35.0 mm from the palm centre" in short.reason and "20.0 mm finger" in short.reason


def test_an_object_far_from_the_palm_is_out_of_reach():
    near = _task(1.0)
    task = Task(initial=near.initial, target=near.target, centre=(-400.0, 0.0))
    result = plan(task, method="exhaustive")
    assert result.best is None and "beyond the hand's reach" in result.reason
