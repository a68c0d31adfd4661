"""Force closure: known answers, agreement of every path, monotonicity, statuses."""

from __future__ import annotations

import numpy as np
import pytest

from hand import BarrettHand
from planner.convex.forceclosure import (
    INACCURATE,
    INFEASIBLE,
    MARGIN_TOL,
    OPTIMAL,
    ForceClosureError,
    build_force_closure,
    characteristic_length,
    contact_frames,
    force_closure,
    force_closure_batch,
    grasp_matrix,
    grasp_matrix_rank,
    solve_force_closure,
)

ALL_SINGLE = ("socp", "lp", "fast")
ALPHA = np.pi / 4  # mu = 1


def unit(angle):
    angle = np.asarray(angle, dtype=np.float64)
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def random_grasps(rng: np.random.Generator, k: int) -> tuple[np.ndarray, np.ndarray]:
    """K planar 3-contact grasps: contacts on rings, inward normals perturbed (a mix of
    closure and non-closure), a tenth with uniformly random normals."""
    ang = rng.uniform(0.0, 2.0 * np.pi, (k, 3))
    rad = rng.uniform(5.0, 60.0, (k, 3, 1))
    centre = rng.uniform(-30.0, 30.0, (k, 1, 2))
    points = centre + rad * unit(ang)
    normal_angle = ang + np.pi + rng.normal(0.0, 0.6, (k, 3))
    wild = rng.random(k) < 0.1
    normal_angle[wild] = rng.uniform(0.0, 2.0 * np.pi, (int(wild.sum()), 3))
    return points, unit(normal_angle)


def degenerate_grasps() -> tuple[np.ndarray, np.ndarray]:
    """Equal parallel normals (infeasible), coincident contacts (rank 2), a squeeze."""
    pts = np.array(
        [
            [[0.0, 0.0], [10.0, 0.0], [20.0, 5.0]],
            [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]],
            [[-10.0, 0.0], [10.0, 0.0], [0.0, 0.0]],
        ]
    )
    nrm = np.array(
        [
            [[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]],
            unit(np.radians([90.0, 210.0, 330.0])),
            [[0.0, 1.0], [0.0, 1.0], [0.0, -1.0]],
        ]
    )
    return pts, nrm


def barrett_grasps(rng: np.random.Generator, k: int):
    """Random Barrett grasps: contacts along the finger paths, normals near the pushes."""
    hand = BarrettHand()
    theta = rng.uniform(0.0, 2.0 * np.pi, k)
    phi = rng.uniform(np.radians(60.0), np.radians(175.0), k)
    paths = hand.finger_paths(theta, phi)
    reach = rng.uniform(20.0, 60.0, (k, 3, 1))
    points = paths.convergence[:, None, :] + reach * paths.directions
    push = paths.push
    tilt = rng.normal(0.0, 0.5, (k, 3))
    c, s = np.cos(tilt), np.sin(tilt)
    normals = np.stack(
        [c * push[..., 0] - s * push[..., 1], s * push[..., 0] + c * push[..., 1]], axis=-1
    )
    return points, normals, push, phi


# --------------------------------------------------------------------------- known answers


@pytest.mark.parametrize("method", ALL_SINGLE)
@pytest.mark.parametrize(
    "tilt1, tilt2", [(0.0, 0.0), (0.3, 0.3), (0.7, 0.1), (0.1, 0.75), (0.8, 0.8), (1.0, 0.2)]
)
def test_two_antipodal_contacts_closure_iff_cone_exceeds_misalignment(method, tilt1, tilt2):
    mu = np.tan(ALPHA)
    points = np.array([[-20.0, 0.0], [20.0, 0.0]])
    normals = np.array([[np.cos(tilt1), np.sin(tilt1)], [-np.cos(tilt2), np.sin(tilt2)]])
    res = force_closure(points, normals, mu, method=method)
    assert res.status == OPTIMAL
    assert res.feasible == (max(tilt1, tilt2) < ALPHA)
    # balanced forces lie on the line through the contacts: f1 = s e_x = -f2
    expected = min(np.cos(t) - np.sin(t) / mu for t in (tilt1, tilt2)) / (
        np.cos(tilt1) + np.cos(tilt2)
    )
    assert res.margin == pytest.approx(expected, abs=1e-7)


@pytest.mark.parametrize("method", ALL_SINGLE)
@pytest.mark.parametrize("mu", [1e-3, 0.1, 1.0, 5.0])
def test_three_contacts_at_120_degrees_closure_for_any_positive_mu(method, mu):
    ang = np.radians([90.0, 210.0, 330.0])
    points = 35.0 * unit(ang)
    res = force_closure(points, -unit(ang), mu, method=method)
    assert res.feasible and res.status == OPTIMAL and res.rank == 3
    assert res.margin == pytest.approx(1.0 / 3.0, abs=1e-7)  # equal pure normal forces


@pytest.mark.parametrize("method", ALL_SINGLE)
def test_three_contacts_at_120_degrees_without_friction_not_closure(method):
    ang = np.radians([90.0, 210.0, 330.0])
    res = force_closure(35.0 * unit(ang), -unit(ang), 0.0, method=method)
    # the balanced normal forces exist, but frictionless normals cannot resist a torque
    assert res.margin == pytest.approx(1.0 / 3.0, abs=1e-7)
    assert res.rank == 2 and not res.feasible


@pytest.mark.parametrize("method", ALL_SINGLE)
def test_parallel_normals_not_closure(method):
    points = np.array([[0.0, 0.0], [15.0, 0.0], [30.0, 4.0]])
    normals = np.tile([0.0, 1.0], (3, 1))
    res = force_closure(points, normals, 1.0, method=method)
    assert not res.feasible
    assert res.status == INFEASIBLE and res.margin == -np.inf


@pytest.mark.parametrize("method", ALL_SINGLE)
@pytest.mark.parametrize("x_top, closure", [(0.0, True), (5.0, True), (15.0, False)])
def test_collinear_contacts_squeezing_a_thin_plate(method, x_top, closure):
    # two contacts below a plate at x = -10, 10 and one above: closure iff the upper one
    # lies between the lower ones (torque balance with positive normal forces)
    points = np.array([[-10.0, 0.0], [10.0, 0.0], [x_top, 0.0]])
    normals = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, -1.0]])
    res = force_closure(points, normals, 0.5, method=method)
    assert res.status == OPTIMAL and res.feasible == closure


@pytest.mark.parametrize("method", ALL_SINGLE)
def test_collinear_contacts_without_friction_not_closure(method):
    points = np.array([[-10.0, 0.0], [10.0, 0.0], [0.0, 0.0]])
    normals = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, -1.0]])
    assert not force_closure(points, normals, 0.0, method=method).feasible


@pytest.mark.parametrize("method", ALL_SINGLE)
def test_coincident_contacts_have_rank_two(method):
    res = force_closure(
        np.zeros((3, 2)), unit(np.radians([90.0, 210.0, 330.0])), 1.0, method=method
    )
    assert res.margin == pytest.approx(1.0 / 3.0, abs=1e-7)  # balanced, inside the cones
    assert res.rank == 2 and not res.feasible  # but no torque about the common point


def test_zero_friction_never_closure_with_three_planar_contacts():
    points, normals = random_grasps(np.random.default_rng(7), 500)
    for method in ("fast", "block"):
        assert not force_closure_batch(points, normals, 0.0, method=method).feasible.any()
    lp = force_closure_batch(points[:100], normals[:100], 0.0, method="lp")
    assert not lp.feasible.any()


def test_spatial_contacts_same_program():
    ang = np.radians([90.0, 210.0, 330.0])
    ring = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(3)])
    res = force_closure(40.0 * ring, -ring, 0.5)
    assert res.feasible and res.rank == 6 and res.margin == pytest.approx(1 / 3, abs=1e-7)
    # two antipodal point contacts cannot resist a torque about the line through them
    pair = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    res = force_closure(20.0 * pair, -pair, 0.5)
    assert res.margin > 0.0 and res.rank == 5 and not res.feasible


def test_forces_of_every_path_are_balanced_normalised_and_inside_the_cones():
    points, normals = random_grasps(np.random.default_rng(3), 40)
    mu = 0.8
    for method in ("fast", "block", "lp"):
        batch = force_closure_batch(points, normals, mu, method=method)
        ok = batch.status == OPTIMAL
        f, n = batch.forces[ok], normals[ok]
        fr = contact_frames(points[ok], n)
        torque = np.einsum("kmc,kmc->k", fr.torque[:, :, 0, :], f)
        fn = np.einsum("kmc,kmc->km", f, n)
        ft = np.abs(np.einsum("kmc,kmc->km", f, fr.tangents[:, :, 0, :]))
        t = batch.margin[ok][:, None]
        assert np.allclose(f.sum(axis=1), 0.0, atol=1e-6)
        assert np.allclose(torque, 0.0, atol=1e-6)
        assert np.allclose(fn.sum(axis=1), 1.0, atol=1e-6)
        assert np.all(ft <= mu * (fn - t) + 1e-6) and np.all(fn >= t - 1e-6)


def test_margin_invariant_to_rigid_motion_and_scale():
    points, normals = random_grasps(np.random.default_rng(5), 200)
    rot = np.array([[np.cos(0.7), -np.sin(0.7)], [np.sin(0.7), np.cos(0.7)]])
    moved = 1000.0 * points @ rot.T + np.array([300.0, -40.0])
    base = force_closure_batch(points, normals, 0.6)
    other = force_closure_batch(moved, normals @ rot.T, 0.6)
    finite = np.isfinite(base.margin)
    assert np.allclose(base.margin[finite], other.margin[finite], atol=1e-9)
    assert np.array_equal(base.feasible, other.feasible)
    assert np.allclose(characteristic_length(moved), 1000.0 * characteristic_length(points))
    prob = build_force_closure(3)
    for i in range(5):
        a = solve_force_closure(prob, points[i], normals[i], 0.6)
        b = solve_force_closure(prob, moved[i], normals[i] @ rot.T, 0.6)
        if np.isfinite(a.margin):
            assert a.margin == pytest.approx(b.margin, abs=1e-6)


# --------------------------------------------------------------------------- agreement


def test_all_paths_agree_on_5000_random_grasps_and_margin_is_monotone_in_mu():
    """Fast path, block SOCP and the independent HiGHS edge LP on all 5,000 grasps; the
    per-grasp cvxpy SOCP (DPP re-solve, plus a few fresh problems) on a seeded subset of
    300 to keep the runtime reasonable. Feasibility must agree wherever the LP margin is
    not within 1e-6 of zero; margins agree to solver accuracy."""
    rng = np.random.default_rng(2024)
    mus = (0.2, 0.5, 0.8, 1.0, 1.5)
    single = build_force_closure(3)
    checked = 0
    for j, mu in enumerate(mus):
        points, normals = random_grasps(rng, 1000)
        if j == 0:
            dp, dn = degenerate_grasps()
            points[:3], normals[:3] = dp, dn
        fast = force_closure_batch(points, normals, mu, method="fast")
        block = force_closure_batch(points, normals, mu, method="block")
        lp = force_closure_batch(points, normals, mu, method="lp")
        clear = ~(np.abs(lp.margin) <= 1e-6)
        assert np.all((lp.status == OPTIMAL) | (lp.status == INFEASIBLE))
        assert np.array_equal(fast.status, lp.status)
        assert np.array_equal(fast.feasible[clear], lp.feasible[clear])
        assert np.array_equal(block.feasible[clear], lp.feasible[clear])
        ok = lp.status == OPTIMAL
        scale = np.maximum(1.0, np.abs(lp.margin[ok]))
        assert np.all(np.abs(fast.margin[ok] - lp.margin[ok]) <= 1e-7 * scale)
        assert np.all(np.abs(block.margin[ok] - lp.margin[ok]) <= 1e-5 * scale)
        assert np.all(np.isneginf(fast.margin[~ok]) & np.isneginf(block.margin[~ok]))
        subset = rng.choice(1000, 60, replace=False)
        for i in subset:
            res = solve_force_closure(single, points[i], normals[i], mu)
            assert res.status == lp.status[i]
            if clear[i]:
                assert res.feasible == lp.feasible[i]
            if ok[i]:
                assert res.margin == pytest.approx(
                    lp.margin[i], abs=1e-5 * max(1, abs(lp.margin[i]))
                )
            checked += 1
        for i in subset[:4]:
            fresh = force_closure(points[i], normals[i], mu, method="socp")
            assert fresh.feasible == fast.feasible[i] or not clear[i]
        # monotone in mu: fast path on all grasps, SOCP on a subset
        previous = fast.margin
        for bigger in (mu * 1.5, mu * 3.0):
            grown = force_closure_batch(points, normals, bigger).margin
            assert np.all(grown >= previous - 1e-9)
            previous = grown
        for i in subset[:20]:
            margins = [
                solve_force_closure(single, points[i], normals[i], m).margin
                for m in (0.5 * mu, mu, 2.0 * mu)
            ]
            assert margins[0] <= margins[1] + 1e-6 and margins[1] <= margins[2] + 1e-6
    assert checked == 300


@pytest.mark.parametrize("m", [2, 4])
def test_closed_form_for_other_contact_counts_matches_the_lp(m):
    rng = np.random.default_rng(m)
    ang = rng.uniform(0.0, 2.0 * np.pi, (300, m))
    points = rng.uniform(10.0, 40.0, (300, m, 1)) * unit(ang)
    normals = unit(ang + np.pi + rng.normal(0.0, 0.5, (300, m)))
    fast = force_closure_batch(points, normals, 0.7)
    lp = force_closure_batch(points, normals, 0.7, method="lp")
    assert np.array_equal(fast.status, lp.status)
    ok = lp.status == OPTIMAL
    assert np.allclose(fast.margin[ok], lp.margin[ok], atol=1e-8)
    clear = ~(np.abs(lp.margin) <= 1e-6)
    assert np.array_equal(fast.feasible[clear], lp.feasible[clear])
    assert 0 < fast.feasible.sum() < 300


def test_fast_path_handles_degenerate_grasps_by_fallback():
    points, normals = degenerate_grasps()
    batch = force_closure_batch(points, normals, 1.0)
    assert batch.fallback == 2  # parallel normals and coincident contacts
    assert list(batch.status) == [INFEASIBLE, OPTIMAL, OPTIMAL]
    assert list(batch.feasible) == [False, False, True]


# --------------------------------------------------------------------------- hand-restricted


def test_hand_restricted_paths_agree_and_imply_free_closure():
    points, normals, push, phi = barrett_grasps(np.random.default_rng(11), 2000)
    mu = 1.0
    fast = force_closure_batch(points, normals, mu, directions=push)
    lp = force_closure_batch(points, normals, mu, directions=push, method="lp")
    free = force_closure_batch(points, normals, mu)
    assert fast.fallback == 0 and 0.2 < fast.feasible.mean() < 0.8
    clear = ~(np.abs(lp.margin) <= 1e-6)
    assert np.array_equal(fast.feasible[clear], lp.feasible[clear])
    ok = lp.status == OPTIMAL
    assert np.allclose(fast.margin[ok], lp.margin[ok], atol=1e-8)
    assert np.all(np.isneginf(fast.margin[~ok]))
    # both parts: LP in the magnitudes and the cone test
    parts = (fast.vector_margin > MARGIN_TOL) & fast.cone_ok.all(axis=1)
    assert np.array_equal(fast.feasible, parts)
    assert np.array_equal(fast.cone_ok, fast.beta < np.arctan(mu))
    # what the hand can hold is force closure; its margin is at most the free one
    assert np.all(free.feasible[fast.feasible])
    assert np.all(fast.margin <= free.margin + 1e-9)
    # vector closure of the paper (III-E): phi >= 90 deg
    assert np.all(fast.vector_margin[phi < np.pi / 2 - 1e-6] <= 0.0)
    assert np.all(fast.vector_margin[phi > np.pi / 2 + 1e-6] > 0.0)
    dpp = force_closure_batch(points[:150], normals[:150], mu, directions=push[:150], method="dpp")
    fin = np.isfinite(lp.margin[:150])
    assert np.array_equal(dpp.status, lp.status[:150])
    assert np.allclose(dpp.margin[fin], lp.margin[:150][fin], atol=1e-6)
    assert np.array_equal(dpp.feasible[clear[:150]], lp.feasible[:150][clear[:150]])


def test_hand_pushing_along_the_normals_holds_a_symmetric_grasp():
    hand = BarrettHand()
    paths = hand.finger_paths(0.3, np.radians(120.0))
    points = paths.convergence + 30.0 * paths.directions
    for method in ALL_SINGLE:
        res = force_closure(points, paths.push, 1.0, directions=paths.push, method=method)
        assert res.feasible and res.cone_ok.all()
        assert np.allclose(res.beta, 0.0, atol=1e-7)
        assert res.vector_margin == pytest.approx(1.0 / 3.0, abs=1e-7)
        assert np.allclose(res.magnitudes, 1.0 / 3.0, atol=1e-6)


def test_hand_with_paths_that_do_not_meet_cannot_balance():
    points = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 20.0]])
    pushes = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])
    for method in ALL_SINGLE:
        res = force_closure(points, pushes, 1.0, directions=pushes, method=method)
        assert res.status == INFEASIBLE and not res.feasible and res.cone_ok.all()


def test_hand_push_outside_the_cone_is_rejected_even_with_vector_closure():
    hand = BarrettHand()
    paths = hand.finger_paths(0.0, np.radians(120.0))
    points = paths.convergence + 30.0 * paths.directions
    normals = paths.push.copy()
    normals[2] = unit(np.arctan2(normals[2, 1], normals[2, 0]) + np.radians(50.0))
    res = force_closure(points, normals, 1.0, directions=paths.push, method="fast")
    assert res.vector_margin > 0.1 and not res.cone_ok[2] and not res.feasible
    assert res.beta[2] == pytest.approx(np.radians(50.0))


# --------------------------------------------------------------------------- statuses, errors


def test_solve_stopped_early_is_inaccurate_not_closure():
    ang = np.radians([90.0, 210.0, 330.0])
    points, normals = 35.0 * unit(ang), -unit(ang)
    early = {"max_iter": 1}
    res = force_closure(points, normals, 1.0, solver_options=early)
    assert res.status == INACCURATE and not res.feasible
    prob = build_force_closure(3)
    res = solve_force_closure(prob, points, normals, 1.0, solver_options=early)
    assert res.status == INACCURATE and not res.feasible
    batch = force_closure_batch(
        points[None], normals[None], 1.0, method="block", solver_options=early
    )
    assert batch.status[0] == INACCURATE and not batch.feasible[0]


def test_max_iter_does_not_stick_to_later_solves():
    # cvxpy's cached Clarabel solver keeps old settings unless warm starts are off
    ang = np.radians([90.0, 210.0, 330.0])
    points, normals = 35.0 * unit(ang), -unit(ang)
    prob = build_force_closure(3)
    solve_force_closure(prob, points, normals, 1.0, solver_options={"max_iter": 1})
    res = solve_force_closure(prob, points, normals, 1.0)
    assert res.status == OPTIMAL and res.feasible


@pytest.mark.parametrize(
    "points, normals, mu, message",
    [
        (np.zeros((3,)), np.zeros((3,)), 1.0, "shape"),
        (np.zeros((1, 2)), np.ones((1, 2)), 1.0, "m >= 2"),
        (np.zeros((3, 2)), np.ones((2, 2)), 1.0, "shape of points"),
        (np.full((3, 2), np.nan), np.ones((3, 2)), 1.0, "NaN"),
        (np.zeros((3, 2)), np.zeros((3, 2)), 1.0, "non-zero"),
        (np.zeros((3, 2)), np.ones((3, 2)), -0.1, "mu must be"),
        (np.zeros((3, 2)), np.ones((3, 2)), float("nan"), "mu must be"),
    ],
)
def test_malformed_input_raises(points, normals, mu, message):
    with pytest.raises(ValueError, match=message):
        force_closure(points, normals, mu)


def test_unsupported_requests_raise():
    pts, nrm = np.zeros((3, 2)), np.ones((3, 2))
    with pytest.raises(ForceClosureError, match="method"):
        force_closure(pts, nrm, 1.0, method="simplex")
    with pytest.raises(ForceClosureError, match="planar"):
        force_closure_batch(np.zeros((1, 3, 3)), np.ones((1, 3, 3)), 1.0, method="fast")
    with pytest.raises(ForceClosureError, match="block"):
        force_closure_batch(pts[None], nrm[None], 1.0, directions=nrm[None], method="block")
    with pytest.raises(ForceClosureError, match="expects"):
        solve_force_closure(build_force_closure(4), pts, nrm, 1.0)


def test_empty_batch():
    for method in ("fast", "block", "dpp", "lp"):
        batch = force_closure_batch(np.zeros((0, 3, 2)), np.zeros((0, 3, 2)), 1.0, method=method)
        assert len(batch) == 0 and batch.margin.shape == (0,) and batch.forces.shape == (0, 3, 2)
    batch = force_closure_batch(
        np.zeros((0, 3, 2)), np.zeros((0, 3, 2)), 1.0, directions=np.zeros((0, 3, 2))
    )
    assert batch.cone_ok.shape == (0, 3)


def test_grasp_matrix_columns_and_rank():
    ang = np.radians([90.0, 210.0, 330.0])
    points, normals = 35.0 * unit(ang), -unit(ang)
    g = grasp_matrix(points, normals, 1.0)
    assert g.shape == (3, 6)
    assert np.allclose(g[:2, 0], normals[0]) and g[2, 0] == pytest.approx(0.0, abs=1e-12)
    assert grasp_matrix(points, normals, 0.0).shape == (3, 3)
    assert grasp_matrix_rank(points, normals, 1.0) == 3
    assert grasp_matrix_rank(points, normals, 0.0) == 2
