"""The bounded step QP: the exact path against cvxpy + Clarabel, known answers, bounds."""

import numpy as np
import pytest

from planner.control.step import StepQP, normal_equations, solve_step_fast, step_bounds
from planner.convex.reshaping import arc_weights


def _instance(rng):
    m = int(rng.integers(8, 60))
    angles = np.arange(m) * 2 * np.pi / m
    features = np.column_stack([np.cos(angles), np.sin(angles)]) * rng.uniform(20, 60)
    jac = rng.normal(size=(2 * m, 3)) * rng.uniform(0.01, 1.0)
    if rng.random() < 0.3:  # two fingers acting alike: nearly singular Gram matrix
        jac[:, 1] = jac[:, 0] + 1e-4 * rng.normal(size=2 * m)
    e = rng.normal(size=(m, 2)) * rng.uniform(0.5, 10)
    hessian, rhs = normal_equations(
        jac, e, arc_weights(features), rng.uniform(0.1, 1), rng.uniform(1e-3, 1)
    )
    travel = rng.uniform(0, 20, 3)
    travel[rng.random(3) < 0.25] = 20.0
    travel[rng.random(3) < 0.25] = 0.0
    lo, hi = step_bounds(travel, 20.0, rng.uniform(0.2, 4), retract=bool(rng.random() < 0.5))
    return hessian, rhs, lo, hi


def test_fast_and_cvxpy_steps_agree_on_random_instances():
    rng = np.random.default_rng(0)
    qp = StepQP()
    worst = 0.0
    for _ in range(150):
        hessian, rhs, lo, hi = _instance(rng)
        fast = solve_step_fast(hessian, rhs, lo, hi)
        ref = qp.solve(hessian, rhs, lo, hi)
        worst = max(worst, float(np.abs(fast - ref).max()))
    assert worst < 1e-6


def test_fast_step_is_optimal_against_a_dense_grid():
    rng = np.random.default_rng(1)
    for _ in range(20):
        hessian, rhs, lo, hi = _instance(rng)
        best = solve_step_fast(hessian, rhs, lo, hi)
        axes = [np.linspace(a, b, 15) for a, b in zip(lo, hi, strict=True)]
        grid = np.stack(np.meshgrid(*axes), axis=-1).reshape(-1, 3)
        value = np.einsum("ni,ij,nj->n", grid, hessian, grid) - 2 * grid @ rhs
        assert best @ hessian @ best - 2 * best @ rhs <= value.min() + 1e-9


def test_interior_step_is_the_unconstrained_solution():
    hessian = np.array([[2.0, 0.3, 0.0], [0.3, 1.0, 0.1], [0.0, 0.1, 1.5]])
    step = np.array([0.4, 0.7, 0.2])
    lo, hi = np.zeros(3), np.full(3, 2.0)
    assert np.allclose(solve_step_fast(hessian, hessian @ step, lo, hi), step, atol=1e-12)
    assert np.allclose(StepQP().solve(hessian, hessian @ step, lo, hi), step, atol=1e-8)


def test_step_bounds_keep_travel_in_stroke_and_fingers_on_contact():
    lo, hi = step_bounds(np.array([0.0, 19.0, 20.0]), 20.0, 2.0)
    assert np.array_equal(lo, np.zeros(3))
    assert np.allclose(hi, [2.0, 1.0, 0.0])
    lo, hi = step_bounds(np.array([0.5, 10.0, 20.0]), 20.0, 2.0, retract=True)
    assert np.allclose(lo, [-0.5, -2.0, -2.0])
    # a finger at its stroke may only stay (or retract): a pushing step is clipped
    step = solve_step_fast(
        np.eye(3), np.array([5.0, 5.0, 5.0]), *step_bounds(np.array([0.0, 0.0, 20.0]), 20.0, 2.0)
    )
    assert np.allclose(step, [2.0, 2.0, 0.0])


def test_no_retraction_when_the_error_asks_for_pulling():
    step = solve_step_fast(np.eye(3), np.array([-1.0, -3.0, 0.5]), np.zeros(3), np.full(3, 2.0))
    assert np.allclose(step, [0.0, 0.0, 0.5])


def test_cvxpy_step_refuses_a_singular_hessian():
    with pytest.raises(ValueError, match="positive definite"):
        StepQP().solve(np.zeros((3, 3)), np.ones(3), np.zeros(3), np.ones(3))


def test_importing_the_controllers_does_not_load_cvxpy():
    import subprocess
    import sys

    code = (
        "import sys, planner.control, vision.observer; "
        "from planner.control import ShapeController; "
        "sys.exit(1 if 'cvxpy' in sys.modules else 0)"
    )
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
