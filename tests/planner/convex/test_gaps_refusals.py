"""Refusals of the convex reshaping and evaluation entry points that no test reached.

``default_stiffness("23")`` or ``default_stiffness(None)`` ended in numpy's TypeError
(``ufunc 'isfinite' not supported``) and ``default_stiffness(True)`` returned ln 2;
each is now a PlannerError naming the argument.
"""

from __future__ import annotations

import numpy as np
import pytest

from experiments.scenarios import canonical_tasks
from planner import PlannerError, plan
from planner.convex.evaluate import evaluate_candidates
from planner.convex.reshaping import (
    build_ranking_qp,
    default_stiffness,
    diminishing_rigidity_jacobian,
    rank_grasps,
)

TASK = canonical_tasks()["round-heart"]


def test_default_stiffness_halves_the_influence_one_finger_width_away():
    k = default_stiffness(23.0)
    assert np.exp(-k * 23.0) == pytest.approx(0.5)
    assert default_stiffness(np.float32(10.0)) == pytest.approx(np.log(2.0) / 10.0)


@pytest.mark.parametrize("width", ["23", None, True, 0.0, -4.0, np.nan, np.inf, np.ones(2)])
def test_default_stiffness_refuses_a_width_that_is_not_a_positive_number(width):
    with pytest.raises(PlannerError, match=r"^finger_width \(mm\) must be"):
        default_stiffness(width)


@pytest.fixture(scope="module")
def grasp():
    return plan(TASK).best


def test_the_jacobian_refuses_contacts_and_pushes_of_other_shapes(grasp):
    points = TASK.initial[:50]
    with pytest.raises(PlannerError, match=r"contacts and push must both have shape"):
        diminishing_rigidity_jacobian(points, grasp.contacts[:2], grasp.push_directions[:2], 0.03)
    with pytest.raises(PlannerError, match=r"contacts and push must both have shape"):
        diminishing_rigidity_jacobian(points, grasp.contacts, grasp.push_directions[None], 0.03)


def test_the_ranking_qp_needs_a_candidate():
    with pytest.raises(PlannerError, match=r"n_candidates must be >= 1, received 0"):
        build_ranking_qp(0)


def test_rank_grasps_refuses_pushes_that_do_not_match_the_contacts(grasp):
    contacts = grasp.contacts[None]
    push = np.repeat(grasp.push_directions[None], 2, axis=0)
    with pytest.raises(PlannerError, match=r"contacts and push must both have shape \(K, 3, 2\)"):
        rank_grasps(TASK.initial, TASK.target, TASK.centre, contacts, push)


def test_evaluation_refuses_a_convergence_point_that_is_not_finite(grasp):
    conv = np.array([[np.nan, 0.0]])
    with pytest.raises(PlannerError, match=r"convergence holds NaN or infinite values"):
        evaluate_candidates(
            TASK.initial, TASK.target, TASK.centre, grasp.contacts[None], grasp.normals[None], conv
        )
