"""Regression tests of the hand defects found by the second fuzzing review (review_p)."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.scenarios import heart, rounded_rectangle
from hand import BarrettHand
from hand.barrett import MU_MAX
from planner import Task, plan
from planner.convex.forceclosure import MU_MAX as PLANNER_MU_MAX

# --------------------------------------------------------------------------- defect 5


@pytest.mark.parametrize("degrees", [89.5, 89.99])
def test_p5_a_friction_angle_above_atan_mu_max_is_refused_by_the_hand(degrees):
    # accepted before, then plan(method="exhaustive" or "convex") failed on "mu ... 114.58"
    with pytest.raises(ValueError, match=r"^friction_angle must be at most atan\(MU_MAX\)"):
        BarrettHand(friction_angle=np.radians(degrees))


def test_p5_the_bound_is_the_planners_and_the_hand_at_the_bound_plans():
    assert MU_MAX == PLANNER_MU_MAX == 100.0
    hand = BarrettHand(friction_angle=float(np.arctan(MU_MAX)))
    assert hand.mu == MU_MAX  # tan(atan(100)) rounds to 100.00000000000004
    task = Task(rounded_rectangle(100.0, 70.0, 5.0), heart(88.0))
    coarse = {"theta_step_deg": 4.0, "phi_step_deg": 4.0}
    for method, extra in (("exhaustive", coarse), ("convex", {})):
        assert plan(task, hand=hand, method=method, **extra).best is not None


# --------------------------------------------------------------------------- defect 7

HAND = BarrettHand()


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        ((0.0, [np.nan, 2.0]), {}, r"^point must be finite"),
        (("a", [1.0, 2.0]), {}, r"^theta_c must be real numbers, received 'a'"),
        ((True, [1.0, 2.0]), {}, r"^theta_c must be real numbers"),
        ((np.zeros(3), np.zeros((2, 2))), {}, r"^theta_c of shape \(3,\) does not broadcast"),
        ((0.0, np.zeros((2, 2, 2))), {}, r"^theta_c must have shape \(K,\)"),
        ((0.0, [-40.0, 60.0]), {"grid": 1}, r"^grid must be an integer >= 2, received 1"),
        ((0.0, [-40.0, 60.0]), {"grid": 0}, r"^grid must be an integer >= 2"),
        ((0.0, [-40.0, 60.0]), {"grid": 7.0}, r"^grid must be an integer >= 2"),
        ((0.0, [-40.0, 60.0]), {"xtol": 0.0}, r"^xtol must be a number > 0"),
        ((0.0, [-40.0, 60.0]), {"pivot": (25.0,)}, r"^pivot must be an \(a, b\) pair"),
        ((0.0, [-40.0, 60.0]), {"pivot": ("a", 0.0)}, r"^pivot must be real numbers"),
        ((0.0, [-40.0, 60.0], (np.nan, 0.0)), {}, r"^centre must be a finite"),
    ],
)
def test_p7_solve_spread_numeric_checks_its_input_like_solve_spread(args, kwargs, message):
    with pytest.raises(ValueError, match=message):
        HAND.solve_spread_numeric(*args, **kwargs)


def test_p7_solve_spread_numeric_still_matches_the_closed_form():
    rng = np.random.default_rng(7)
    theta = rng.uniform(0.0, 2.0 * np.pi, 40)
    points = rng.uniform(-120.0, 120.0, (40, 2))
    phi, y = HAND.solve_spread(theta, points)
    for grid in (2, 721):
        phi_n, y_n = HAND.solve_spread_numeric(theta, points, grid=grid)
        both = np.isfinite(phi) & np.isfinite(phi_n)
        assert both.sum() >= 10
        assert np.allclose(phi_n[both], phi[both], atol=1e-9)
        assert np.allclose(y_n[both], y[both], atol=1e-6)
    assert np.array_equal(np.isnan(HAND.solve_spread_numeric(theta, points)[0]), np.isnan(phi))


def test_p7_parallel_paths_have_no_convergence_point():
    # phi = 0 and pi are in the spread range; tan of the rounded pi/2 gave -+4.08e17 mm
    assert HAND.convergence_offset(np.pi) == np.inf
    assert HAND.convergence_offset(0.0) == -np.inf
    offsets = HAND.convergence_offset(np.array([0.0, np.pi / 2, 2.0, np.pi]))
    assert offsets[0] == -np.inf and offsets[1] == 0.0 and offsets[3] == np.inf
    assert offsets[2] == pytest.approx(25.0 * np.tan(2.0 - np.pi / 2))
    paths = HAND.finger_paths(np.zeros(3), np.array([0.0, 2.0, np.pi]))
    assert np.all(np.isnan(paths.convergence[[0, 2]]))
    assert np.allclose(paths.convergence[1], [25.0 * np.tan(2.0 - np.pi / 2), 0.0])
    assert np.allclose(paths.directions[2], [[-1.0, 0.0], [-1.0, 0.0], [1.0, 0.0]])
