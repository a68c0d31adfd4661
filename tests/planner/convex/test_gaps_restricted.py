"""Paths of the hand-restricted closed form that no test reached, each checked against
the HiGHS LP (an independent path): frictionless pushes (mu = 0), and grasps of other
than three planar contacts, which the fast method hands to the per-grasp LP."""

from __future__ import annotations

import numpy as np

from hand import BarrettHand
from planner.convex.forceclosure import MARGIN_TOL, OPTIMAL, force_closure_batch
from tests.planner.convex.test_forceclosure import barrett_grasps


def _agree(fast, lp) -> None:
    """The fast batch matches the LP batch (statuses, margins, clear verdicts, parts)."""
    assert np.array_equal(fast.status, lp.status)
    ok = lp.status == OPTIMAL
    assert np.allclose(fast.margin[ok], lp.margin[ok], atol=1e-8)
    clear = ~(np.abs(lp.margin) <= 1e-6)
    assert np.array_equal(fast.feasible[clear], lp.feasible[clear])
    assert np.allclose(fast.vector_margin, lp.vector_margin, atol=1e-8)


def test_frictionless_pushes_never_hold_a_barrett_grasp():
    points, normals, push, _ = barrett_grasps(np.random.default_rng(5), 400)
    # tilted normals: any tangential push component slips without friction
    tilted = force_closure_batch(points, normals, 0.0, directions=push)
    _agree(tilted, force_closure_batch(points, normals, 0.0, directions=push, method="lp"))
    assert not tilted.feasible.any()
    # normals along the pushes: no slip, but three forces through one point (the
    # convergence point) resist no torque without friction (grasp matrix of rank 2)
    along = force_closure_batch(points, push, 0.0, directions=push)
    _agree(along, force_closure_batch(points, push, 0.0, directions=push, method="lp"))
    assert along.fallback == 0 and not along.feasible.any()
    assert np.all(along.rank == 2)
    # the least friction makes them held exactly where the pushes balance
    grip = force_closure_batch(points, push, 1e-3, directions=push)
    assert np.array_equal(grip.feasible, grip.vector_margin > MARGIN_TOL)
    assert 0 < grip.feasible.sum() < len(points)


def _four_contact_grasps(rng: np.random.Generator, k: int):
    """Barrett grasps with a fourth finger opposite F3, every push through the
    convergence point; normals tilted from the pushes by N(0, 0.3) rad."""
    hand = BarrettHand()
    paths = hand.finger_paths(rng.uniform(0, 2 * np.pi, k), rng.uniform(1.2, 2.9, k))
    away = np.concatenate([paths.directions, -paths.directions[:, 2:3]], axis=1)
    points = paths.convergence[:, None, :] + rng.uniform(20.0, 60.0, (k, 4, 1)) * away
    push = -away
    tilt = rng.normal(0.0, 0.3, (k, 4))
    c, s = np.cos(tilt), np.sin(tilt)
    normals = np.stack(
        [c * push[..., 0] - s * push[..., 1], s * push[..., 0] + c * push[..., 1]], axis=-1
    )
    return points, normals, push


def test_four_contacts_go_to_the_per_grasp_lp():
    points, normals, push = _four_contact_grasps(np.random.default_rng(8), 120)
    fast = force_closure_batch(points, normals, 0.7, directions=push)
    assert fast.fallback == len(points)  # no closed form for four contacts
    _agree(fast, force_closure_batch(points, normals, 0.7, directions=push, method="lp"))
    assert fast.magnitudes.shape == (len(points), 4)
    assert 0 < fast.feasible.sum() < len(points)
