"""ShapeController refuses, when built, an observer that cannot take (fingertips, radius)."""

import functools

import numpy as np
import pytest

from planner.control import ShapeController
from tests.planner.control.fakes import LinearHand
from tests.planner.control.test_controller import K, _heart


def _hand():
    task, grasp = _heart()
    return task, grasp, LinearHand(task, grasp, K)


def test_a_frame_source_in_the_observer_place_is_refused_at_construction():
    task, grasp, hand = _hand()

    def render():  # a frame source: Workcell.render, a camera's grab
        return None

    # before: accepted, then TypeError inside run() at the first observation
    with pytest.raises(ValueError, match=r"render\(\) cannot.*vision.ContourObserver"):
        ShapeController(hand, render, task, grasp)
    with pytest.raises(ValueError, match="cannot"):
        ShapeController(hand, lambda tips: task.initial, task, grasp)
    with pytest.raises(ValueError, match="must be callable"):
        ShapeController(hand, task.initial, task, grasp)


def test_observers_that_take_two_arguments_in_any_form_are_accepted():
    task, grasp, hand = _hand()

    class Observer:
        def __call__(self, fingertips, radius, *, extra=None):
            return hand.observer(fingertips, radius)

    class Static:  # inspect reports (radius) for the instance: refused before
        @staticmethod
        def __call__(fingertips, radius):
            return hand.observer(fingertips, radius)

    class ClassCall:
        @classmethod
        def __call__(cls, fingertips, radius):
            return hand.observer(fingertips, radius)

    def anything(*args, **kwargs):
        return hand.observer(*args)

    for observer in (
        hand.observer,
        Observer(),
        Static(),
        ClassCall(),
        anything,
        functools.partial(lambda scale, tips, radius: hand.observer(tips, radius), 1.0),
    ):
        result = ShapeController(hand, observer, task, grasp, max_steps=2).run()
        assert np.isfinite(result.errors).all()
