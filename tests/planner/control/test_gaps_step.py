"""The cvxpy step's refusal when Clarabel returns no solution, which no test reached."""

from __future__ import annotations

import numpy as np
import pytest

import planner.convex.forceclosure as forceclosure
from planner.control.step import StepQP, solve_step_fast

H = np.diag([2.0, 3.0, 4.0])
G = np.array([5.0, -3.0, 1.0])
LO, HI = -np.ones(3), np.ones(3)


def test_the_cvxpy_step_matches_the_exact_one_on_a_known_box_problem():
    # separable: the minimiser of d^T H d - 2 g^T d is clip(g / diag(H)) = (1, -1, 0.25)
    exact = np.array([1.0, -1.0, 0.25])
    assert np.allclose(solve_step_fast(H, G, LO, HI), exact, atol=1e-12)
    assert np.allclose(StepQP().solve(H, G, LO, HI), exact, atol=1e-6)


@pytest.mark.parametrize("status", ["infeasible", "solver_error"])
def test_no_solution_from_clarabel_is_one_value_error_with_its_status(monkeypatch, status):
    monkeypatch.setattr(
        forceclosure, "solve_clarabel", lambda problem, options: (status, f"raw {status}", 0.0)
    )
    with pytest.raises(ValueError, match=rf"^Clarabel found no step \(raw {status}\)$"):
        StepQP().solve(H, G, LO, HI)
