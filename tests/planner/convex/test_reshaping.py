"""Grasp ranking QP: known preferences, bounds, agreement with scipy's lsq_linear."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from planner.convex.reshaping import (
    arc_weights,
    box_least_squares,
    contact_arc_positions,
    contour_quadrature,
    default_stiffness,
    desired_displacement,
    diminishing_rigidity_jacobian,
    rank_grasps,
)
from planner.geometry import arc_lengths, perimeter

THETA = np.linspace(0.0, 2.0 * np.pi, 360, endpoint=False)
DENTS = np.radians([90.0, 210.0, 330.0])


def circle(radius=50.0, n=360):
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([radius * np.cos(t), radius * np.sin(t)])


def dented(depth=12.0, radius=50.0):
    """A circle pushed in around three polar angles (where the fingers should push)."""
    gap = np.angle(np.exp(1j * (THETA[:, None] - DENTS[None, :])))
    r = radius - depth * np.exp(-((gap / 0.25) ** 2)).sum(axis=1)
    return np.column_stack([r * np.cos(THETA), r * np.sin(THETA)])


def grasp_at(angles_deg, radius=50.0):
    a = np.radians(angles_deg)
    contacts = np.column_stack([radius * np.cos(a), radius * np.sin(a)])
    return contacts, -contacts / radius


def random_candidates(rng, contour, k):
    idx = rng.integers(0, contour.shape[0], (k, 3))
    frac = rng.random((k, 3, 1))
    nxt = contour[(idx + 1) % contour.shape[0]]
    contacts = (1 - frac) * contour[idx] + frac * nxt  # on the contour's edges
    push = rng.normal(size=(k, 3, 2))
    return contacts, push / np.linalg.norm(push, axis=-1, keepdims=True)


@pytest.mark.parametrize("method", ["fast", "qp", "lsq"])
def test_fingers_where_the_target_needs_pushing_score_higher(method):
    initial, target = circle(), dented()
    on_dents = grasp_at([210.0, 330.0, 90.0])
    between = grasp_at([150.0, 30.0, 270.0])
    contacts = np.stack([on_dents[0], between[0]])
    push = np.stack([on_dents[1], between[1]])
    res = rank_grasps(initial, target, (0.0, 0.0), contacts, push, method=method)
    assert res.status == "optimal"
    assert res.fraction[0] > 0.5 > 0.1 > res.fraction[1]
    assert np.all(res.delta[0] > 5.0)  # each finger pushes its dent in


def test_delta_respects_the_stroke_and_cannot_pull():
    initial = circle()
    deep = circle(radius=20.0)  # needs 30 mm of push everywhere
    contacts, push = grasp_at([90.0, 210.0, 330.0])
    res = rank_grasps(initial, deep, (0.0, 0.0), contacts[None], push[None], stroke=20.0)
    assert np.allclose(res.delta, 20.0)
    wide = circle(radius=70.0)  # would need pulling: nothing helps
    res = rank_grasps(initial, wide, (0.0, 0.0), contacts[None], push[None])
    assert np.allclose(res.delta, 0.0) and res.fraction[0] == pytest.approx(0.0, abs=1e-12)
    rng = np.random.default_rng(1)
    c, u = random_candidates(rng, initial, 300)
    res = rank_grasps(initial, dented(), (0.0, 0.0), c, u, stroke=7.5)
    assert np.all(res.delta >= 0.0) and np.all(res.delta <= 7.5)
    assert np.any(res.delta == 7.5) and np.any(res.delta == 0.0)
    assert np.all((res.fraction >= 0.0) & (res.fraction <= 1.0))


def test_matches_scipy_lsq_linear_on_the_explicit_jacobian():
    initial, target = circle(n=240), dented()
    rng = np.random.default_rng(4)
    c, u = random_candidates(rng, initial, 25)
    k, stroke = default_stiffness(23.0), 20.0
    reg = 1e-3 / k
    res = rank_grasps(initial, target, (0.0, 0.0), c, u, quadrature=None, stroke=stroke)
    jac = diminishing_rigidity_jacobian(initial, c, u, k)
    e = desired_displacement(initial, target, (0.0, 0.0)).reshape(-1)
    sw = np.repeat(np.sqrt(arc_weights(initial)), 2)
    for i in range(c.shape[0]):
        a = np.vstack([sw[:, None] * jac[i], np.sqrt(reg) * np.eye(3)])
        b = np.concatenate([sw * e, np.zeros(3)])
        ref = lsq_linear(a, b, bounds=(0.0, stroke), method="trf", tol=1e-13).x
        assert np.allclose(res.delta[i], ref, atol=1e-6)
        resid = np.sum((sw * (jac[i] @ ref - e)) ** 2)
        assert res.fraction[i] == pytest.approx(1.0 - resid / np.sum((sw * e) ** 2), abs=1e-9)


def test_fast_qp_and_lsq_paths_agree():
    initial, target = circle(), dented()
    rng = np.random.default_rng(9)
    c, u = random_candidates(rng, initial, 400)
    fast = rank_grasps(initial, target, (0.0, 0.0), c, u)
    qp = rank_grasps(initial, target, (0.0, 0.0), c, u, method="qp")
    lsq = rank_grasps(initial, target, (0.0, 0.0), c[:80], u[:80], method="lsq")
    assert qp.status == "optimal"
    assert np.allclose(fast.delta[:80], lsq.delta, atol=1e-7)
    assert np.allclose(fast.fraction, qp.fraction, atol=1e-6)
    assert np.allclose(fast.delta, qp.delta, atol=1e-2)  # flat objectives: delta less precise


def test_box_least_squares_is_exact_on_random_problems():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(500, 6, 3)) * rng.uniform(0.1, 3.0, (500, 1, 3))
    b = rng.normal(size=(500, 6)) * 4.0
    gram = np.swapaxes(a, 1, 2) @ a
    rhs = np.einsum("kmi,km->ki", a, b)
    for reg in (0.0, 0.05):
        got = box_least_squares(gram, rhs, 1.5, reg)
        for i in range(0, 500, 5):
            aa = np.vstack([a[i], np.sqrt(reg) * np.eye(3)])
            bb = np.concatenate([b[i], np.zeros(3)])
            ref = lsq_linear(aa, bb, bounds=(0.0, 1.5), method="bvls", tol=1e-12).x
            assert np.allclose(got[i], ref, atol=1e-8)


def test_jacobian_is_the_push_at_the_contact_and_decays_along_the_contour():
    contour = circle()
    contacts, push = grasp_at([0.0, 120.0, 240.0])
    k = default_stiffness(23.0)
    jac = diminishing_rigidity_jacobian(contour, contacts, push, k)
    assert jac.shape == (720, 3)
    assert np.allclose(jac[0:2, 0], push[0])  # point 0 is F1's contact
    s = arc_lengths(contour)
    gap = np.minimum(s, perimeter(contour) - s)
    assert np.allclose(np.hypot(jac[0::2, 0], jac[1::2, 0]), np.exp(-k * gap))
    assert np.exp(-k * 23.0) == pytest.approx(0.5)  # halves one finger width away
    batched = diminishing_rigidity_jacobian(contour, contacts[None], push[None], k)
    assert np.allclose(batched[0], jac)


def test_desired_displacement_is_radial_between_concentric_circles():
    # every ray passes through a target vertex: none may slip between two edges
    e = desired_displacement(circle(50.0), circle(40.0, n=720), (0.0, 0.0))
    radial = -circle(1.0)
    assert np.allclose(e, 10.0 * radial, atol=0.01)


def test_contact_arc_positions_on_and_off_the_contour():
    contour = circle(n=100)
    s = arc_lengths(contour)
    mid = 0.5 * (contour[10] + contour[11])
    pos = contact_arc_positions(contour, np.stack([contour[3], mid, 1.2 * contour[40]]))
    assert pos[0] == pytest.approx(s[3])
    assert pos[1] == pytest.approx(0.5 * (s[10] + s[11]))
    assert pos[2] == pytest.approx(s[40], abs=1e-9)


def test_quadrature_weights_sum_to_the_perimeter():
    contour = dented()
    for n in (None, 64):
        quad = contour_quadrature(contour, n)
        assert quad.weights.sum() == pytest.approx(perimeter(contour))


def test_nothing_to_do_scores_one_and_empty_batches():
    initial = circle()
    contacts, push = grasp_at([0.0, 120.0, 240.0])
    res = rank_grasps(initial, initial, (0.0, 0.0), contacts[None], push[None])
    assert res.energy == pytest.approx(0.0, abs=1e-9) and res.fraction[0] == 1.0
    res = rank_grasps(initial, dented(), (0.0, 0.0), np.zeros((0, 3, 2)), np.zeros((0, 3, 2)))
    assert res.delta.shape == (0, 3) and res.fraction.shape == (0,) and res.energy > 0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"stroke": 0.0}, "stroke"),
        ({"k": -1.0}, "k must be"),
        ({"reg": -1.0}, "reg must be"),
        ({"method": "cg"}, "method"),
        ({"quadrature": 2}, "quadrature"),
    ],
)
def test_bad_parameters_raise(kwargs, message):
    contacts, push = grasp_at([0.0, 120.0, 240.0])
    with pytest.raises(ValueError, match=message):
        rank_grasps(circle(), dented(), (0.0, 0.0), contacts[None], push[None], **kwargs)


def test_bad_candidate_arrays_raise():
    contacts, push = grasp_at([0.0, 120.0, 240.0])
    with pytest.raises(ValueError, match=r"\(K, 3, 2\)"):
        rank_grasps(circle(), dented(), (0.0, 0.0), contacts, push)
    with pytest.raises(ValueError, match="non-zero"):
        rank_grasps(circle(), dented(), (0.0, 0.0), contacts[None], 0.0 * push[None])
