"""Refusals of the force-closure entry points that no test reached: push directions of
another shape than the contacts, an empty batch of a malformed shape or method, and a
Clarabel string setting given as a number."""

from __future__ import annotations

import numpy as np
import pytest

from planner import force_closure
from planner.convex.forceclosure import ForceClosureError, force_closure_batch

POINTS = np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 8.0]])
NORMALS = np.array([[0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])


def test_push_directions_must_have_the_shape_of_the_contacts():
    with pytest.raises(ForceClosureError, match=r"directions must have the shape of points"):
        force_closure(POINTS, NORMALS, 1.0, directions=NORMALS[:2])


def test_an_empty_batch_is_still_checked():
    assert force_closure_batch(np.zeros((0, 3, 2)), np.zeros((0, 3, 2)), 1.0).feasible.shape == (0,)
    with pytest.raises(ForceClosureError, match=r"points must have shape \(K, m, d\)"):
        force_closure_batch(np.zeros((0, 3)), np.zeros((0, 3)), 1.0)
    with pytest.raises(ForceClosureError, match=r"method must be one of"):
        force_closure_batch(np.zeros((0, 3, 2)), np.zeros((0, 3, 2)), 1.0, method="nope")


def test_a_string_setting_of_clarabel_must_be_a_string():
    with pytest.raises(ForceClosureError, match=r"direct_solve_method'\] must be a string"):
        force_closure(
            POINTS, NORMALS, 1.0, method="socp", solver_options={"direct_solve_method": 3}
        )
