"""check_grasp_on_object's refusal of a grasp whose convergence point is a contact, and
the geometry refusals a library caller reaches (resample, best_fit_curvature), which no
test reached."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from experiments.scenarios import canonical_tasks
from planner import PlannerError, plan
from planner.contacts import check_grasp_on_object
from planner.geometry import best_fit_curvature, resample

TASK = canonical_tasks()["round-heart"]


@pytest.fixture(scope="module")
def grasp():
    return plan(TASK).best


def test_a_planned_grasp_is_on_its_object(grasp):
    tol = check_grasp_on_object(TASK, grasp)
    assert tol == pytest.approx(
        np.linalg.norm(np.diff(np.vstack([TASK.initial, TASK.initial[:1]]), axis=0), axis=1).sum()
        / 360
    )


@pytest.mark.parametrize("finger", [0, 1, 2])
def test_a_convergence_point_on_a_contact_has_no_push_direction(grasp, finger):
    bad = dataclasses.replace(grasp, convergence=grasp.contacts[finger].copy())
    with pytest.raises(ValueError, match=r"grasp.convergence must differ from every contact"):
        check_grasp_on_object(TASK, bad)


def test_resample_needs_a_count_or_a_positive_spacing():
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    assert resample(square, spacing=1.0).shape == (40, 2)
    for spacing in (None, 0.0, -1.0, np.nan):
        with pytest.raises(PlannerError, match=r"give n or a positive spacing"):
            resample(square, spacing=spacing)


def test_best_fit_curvature_refuses_a_window_longer_than_the_contour():
    t = np.linspace(0.0, 2 * np.pi, 20, endpoint=False)
    circle = np.column_stack([np.cos(t), np.sin(t)])
    assert best_fit_curvature(circle, 9).shape == (20,)
    for half in (0, 10):
        with pytest.raises(PlannerError, match=r"half_window must be in \[1, 9\]"):
            best_fit_curvature(circle, half)
