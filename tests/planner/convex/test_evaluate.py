"""Convex evaluation of candidate grasps: both force-closure variants, ranking, score."""

from __future__ import annotations

import numpy as np
import pytest

from hand import BarrettHand
from planner.convex.evaluate import combined_score, evaluate_candidates, push_directions
from planner.convex.forceclosure import force_closure
from planner.geometry import cast_rays, inward_normals

THETA = np.linspace(0.0, 2.0 * np.pi, 360, endpoint=False)


def task_contours():
    """A three-lobed initial contour and a target dented at three polar angles."""
    r = 50.0 + 8.0 * np.cos(3.0 * THETA)
    gap = np.angle(np.exp(1j * (THETA[:, None] - np.radians([90.0, 210.0, 330.0]))))
    dent = np.exp(-((gap / 0.25) ** 2)).sum(axis=1)
    initial = np.column_stack([r * np.cos(THETA), 1.2 * r * np.sin(THETA)])
    target = np.column_stack(
        [(r - 12 * dent) * np.cos(THETA), 1.2 * (r - 12 * dent) * np.sin(THETA)]
    )
    return initial, target


def barrett_candidates(initial, k, seed=0):
    """Barrett grasps whose finger paths all meet the initial contour."""
    rng = np.random.default_rng(seed)
    hand = BarrettHand()
    theta = rng.uniform(0.0, 2.0 * np.pi, 3 * k)
    phi = rng.uniform(np.radians(80.0), np.radians(170.0), 3 * k)
    paths = hand.finger_paths(theta, phi)
    origins = np.repeat(paths.convergence, 3, axis=0)
    pts, _, edge = cast_rays(origins, paths.directions.reshape(-1, 2), initial)
    pts, edge = pts.reshape(-1, 3, 2), edge.reshape(-1, 3)
    ok = np.flatnonzero(np.all(edge >= 0, axis=1))[:k]
    return pts[ok], inward_normals(initial)[edge[ok]], paths.convergence[ok]


def test_evaluation_of_barrett_candidates():
    initial, target = task_contours()
    contacts, normals, conv = barrett_candidates(initial, 400)
    ev = evaluate_candidates(initial, target, (0.0, 0.0), contacts, normals, conv)
    assert len(ev) == 400
    for name in ("free_margin", "hand_margin", "vector_margin", "fraction", "score"):
        assert getattr(ev, name).shape == (400,)
    assert ev.delta.shape == ev.cone_ok.shape == ev.beta.shape == ev.magnitudes.shape == (400, 3)
    # the hand can hold only force-closure grasps, with a smaller margin
    assert np.all(ev.free_feasible[ev.hand_feasible])
    assert np.all(ev.hand_margin <= ev.free_margin + 1e-9)
    assert 0 < ev.hand_feasible.sum() < 400
    held = ev.hand_feasible
    assert np.array_equal(
        held, (ev.vector_margin > 1e-7) & ev.cone_ok.all(axis=1) & ev.free_feasible
    )
    assert np.all(np.isneginf(ev.score[~held]))
    expected = ev.fraction[held] + 0.1 * 3.0 * ev.hand_margin[held]
    assert np.allclose(ev.score[held], expected)
    order = ev.order()
    assert set(order) == set(np.flatnonzero(held))
    assert np.all(np.diff(ev.score[order]) <= 0.0)
    assert np.all((ev.delta >= 0) & (ev.delta <= BarrettHand().stroke))
    assert set(ev.timings) == {"force_closure", "hand", "ranking", "total"}
    # each candidate agrees with the single-grasp entry point
    for i in order[:3]:
        one = force_closure(contacts[i], normals[i], 1.0, directions=ev.push[i])
        assert one.feasible and one.margin == pytest.approx(ev.hand_margin[i], abs=1e-6)


def test_fast_and_solver_evaluations_agree():
    initial, target = task_contours()
    contacts, normals, conv = barrett_candidates(initial, 60, seed=3)
    fast = evaluate_candidates(initial, target, (0.0, 0.0), contacts, normals, conv)
    slow = evaluate_candidates(
        initial, target, (0.0, 0.0), contacts, normals, conv, method="solver"
    )
    assert np.allclose(fast.free_margin, slow.free_margin, atol=1e-5)
    fin = np.isfinite(fast.hand_margin)
    assert np.array_equal(fin, np.isfinite(slow.hand_margin))
    assert np.allclose(fast.hand_margin[fin], slow.hand_margin[fin], atol=1e-5)
    clear = np.abs(fast.hand_margin) > 1e-6
    assert np.array_equal(fast.hand_feasible[clear], slow.hand_feasible[clear])
    assert np.allclose(fast.fraction, slow.fraction, atol=1e-6)


def test_margin_weight_changes_the_order_only_through_the_margin():
    initial, target = task_contours()
    contacts, normals, conv = barrett_candidates(initial, 200, seed=5)
    base = evaluate_candidates(
        initial, target, (0.0, 0.0), contacts, normals, conv, margin_weight=0.0
    )
    held = base.hand_feasible
    assert np.allclose(base.score[held], base.fraction[held])
    top = base.order()[0]
    assert base.fraction[top] == pytest.approx(base.fraction[held].max())


def test_combined_score_rule():
    score = combined_score(
        np.array([0.5, 0.5, 0.9]), np.array([0.3, 0.1, 0.2]), np.array([True, True, False]), 0.1
    )
    assert np.allclose(score[:2], [0.59, 0.53]) and score[2] == -np.inf


def test_no_candidates():
    initial, target = task_contours()
    empty = np.zeros((0, 3, 2))
    ev = evaluate_candidates(initial, target, (0.0, 0.0), empty, empty, np.zeros((0, 2)))
    assert len(ev) == 0 and ev.order().size == 0 and ev.delta.shape == (0, 3)


def test_push_directions_point_to_the_convergence_point():
    contacts = np.array([[[10.0, 0.0], [0.0, 10.0], [-10.0, -10.0]]])
    push = push_directions(contacts, np.zeros((1, 2)))
    assert np.allclose(push[0], -contacts[0] / np.linalg.norm(contacts[0], axis=1)[:, None])
    with pytest.raises(ValueError, match="coincides"):
        push_directions(contacts, np.array([[10.0, 0.0]]))


def test_bad_arguments_raise():
    initial, target = task_contours()
    contacts, normals, conv = barrett_candidates(initial, 5)
    with pytest.raises(ValueError, match="method"):
        evaluate_candidates(initial, target, (0, 0), contacts, normals, conv, method="exact")
    with pytest.raises(ValueError, match="margin_weight"):
        evaluate_candidates(initial, target, (0, 0), contacts, normals, conv, margin_weight=-1.0)
    with pytest.raises(ValueError, match=r"\(K, 2\)"):
        evaluate_candidates(initial, target, (0, 0), contacts, normals, conv[:2])
