"""Diminishing-rigidity Jacobian, Broyden update, correspondence, masking, contour error."""

import numpy as np
import pytest

from planner.control import Adaptive, DiminishingRigidity, contour_error, error_reduction
from planner.control.correspondence import (
    closest_point_residuals,
    feature_angles,
    polar_features,
    polar_residuals,
)
from planner.control.jacobian import broyden_update, contacts_on_contour, dr_jacobian
from planner.control.occlusion import hidden_by_fingertips, mask_fingertips
from planner.control.step import normal_equations
from planner.convex.reshaping import default_stiffness
from planner.geometry import nearest_on_contour, resample
from vision.scene import ellipse, rounded_rectangle


def _circle(radius, n, phase=0.0):
    t = phase + np.arange(n) * 2 * np.pi / n
    return radius * np.column_stack([np.cos(t), np.sin(t)])


# --------------------------------------------------------------------------- Jacobian


def test_dr_jacobian_known_answer_on_a_circle():
    k = default_stiffness(23.0)
    features = _circle(40.0, 720)
    contacts = features[[0, 240, 480]]
    push = -contacts / 40.0
    jac = dr_jacobian(features, contacts, push, k)
    assert jac.shape == (1440, 3)
    # at its own contact a finger moves the contour point by its full push
    assert np.allclose(jac[0:2, 0], push[0])
    # a quarter turn away (arc 20 pi mm) the influence is exp(-k 20 pi)
    j = 180
    chord = np.linalg.norm(np.diff(features[:2], axis=0))
    assert np.allclose(jac[2 * j : 2 * j + 2, 0], np.exp(-k * j * chord) * push[0], rtol=1e-12)
    # the influence halves one finger width along the contour
    step = int(round(23.0 / chord))
    ratio = np.linalg.norm(jac[2 * step : 2 * step + 2, 0])
    assert ratio == pytest.approx(np.exp(-k * step * chord))


def test_contacts_are_the_contour_points_nearest_to_the_fingertips():
    contour = _circle(30.0, 360)
    tips = np.array([[41.5, 0.0], [0.0, -41.5], [-41.5, 0.0]])
    assert np.allclose(contacts_on_contour(contour, tips), tips * 30.0 / 41.5, atol=1e-2)


def test_broyden_gain_one_reproduces_the_observed_motion_and_keeps_the_rest():
    rng = np.random.default_rng(2)
    jac = rng.normal(size=(20, 3))
    dq = rng.normal(size=3)
    dy = rng.normal(size=(10, 2))
    new = broyden_update(jac, dy, dq, gain=1.0)
    assert np.allclose(new @ dq, dy.reshape(-1))
    ortho = np.cross(dq, rng.normal(size=3))
    assert np.allclose(new @ ortho, jac @ ortho)
    half = broyden_update(jac, dy, dq, gain=0.5)
    assert np.allclose(half @ dq, 0.5 * (jac @ dq + dy.reshape(-1)))


def test_broyden_leaves_hidden_features_alone():
    rng = np.random.default_rng(3)
    jac = rng.normal(size=(8, 3))
    seen = np.array([True, False, True, False])
    new = broyden_update(jac, rng.normal(size=(4, 2)), np.ones(3), 1.0, seen)
    assert np.array_equal(new[[2, 3, 6, 7]], jac[[2, 3, 6, 7]])
    assert not np.allclose(new[[0, 1, 4, 5]], jac[[0, 1, 4, 5]])


def test_broyden_converges_to_a_linear_world_on_the_excited_directions():
    rng = np.random.default_rng(4)
    truth = rng.normal(size=(30, 3))
    model = Adaptive(0.03, gain=1.0)
    model.model = truth + rng.normal(size=(30, 3))
    for _ in range(200):
        dq = rng.normal(size=3)
        model.observe((truth @ dq).reshape(-1, 2), dq, np.ones(15, bool))
    assert np.abs(model.model - truth).max() < 1e-6


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"gain": 0.0}, "gain"),
        ({"gain": 1.5}, "gain"),
        ({"command": np.zeros(3)}, "non-zero"),
        ({"command": np.ones(2)}, "command must be"),
    ],
)
def test_broyden_bad_inputs(kwargs, match):
    args = {"jacobian": np.ones((4, 3)), "motion": np.ones((2, 2)), "command": np.ones(3)}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        broyden_update(**args)


def test_fixed_model_recomputes_on_the_current_contour_and_adaptive_keeps_its_own():
    k = 0.03
    features = _circle(40.0, 90)
    contacts = features[[0, 30, 60]]
    push = -contacts / 40.0
    dr, ad = DiminishingRigidity(k), Adaptive(k)
    first = ad.jacobian(features, contacts, push)
    assert np.array_equal(first, dr.jacobian(features, contacts, push))
    ad.observe(np.ones((90, 2)), np.ones(3), np.ones(90, bool))
    moved = features * 0.9
    assert not np.allclose(ad.jacobian(moved, contacts * 0.9, push), first)
    assert np.allclose(
        dr.jacobian(moved, contacts * 0.9, push), dr_jacobian(moved, contacts * 0.9, push, k)
    )


# --------------------------------------------------------------------------- correspondence


def test_polar_features_of_a_circle_lie_on_their_rays_at_the_radius():
    angles = feature_angles(36)
    pts = polar_features(_circle(25.0, 1000, 0.001), (0.0, 0.0), angles)
    r = np.hypot(*pts.T)
    assert np.allclose(r, 25.0, atol=0.02)
    assert np.allclose(np.arctan2(pts[:, 1], pts[:, 0]) % (2 * np.pi), angles, atol=1e-12)


def test_features_keep_their_rays_while_the_shape_changes():
    angles = feature_angles(90)
    centre = np.array([2.0, -1.0])
    for shape in (ellipse(40, 25), rounded_rectangle(90, 60, 6), ellipse(30, 45, angle=0.4)):
        pts = polar_features(shape, centre, angles)
        d = pts - centre
        assert np.allclose(np.arctan2(d[:, 1], d[:, 0]) % (2 * np.pi), angles, atol=1e-9)
        # every feature lies on the contour
        from planner.geometry import nearest_on_contour

        assert nearest_on_contour(pts, shape)[0].max() < 1e-9


def test_polar_features_without_a_crossing():
    angles = feature_angles(12)
    off = _circle(5.0, 64) + [50.0, 0.0]
    with pytest.raises(ValueError, match="centre lies outside"):
        polar_features(off, (0.0, 0.0), angles)
    prev = np.full((12, 2), 7.0)
    out = polar_features(off, (0.0, 0.0), angles, previous=prev)
    assert np.all(np.isfinite(out))
    assert np.array_equal(out[3], prev[3])
    with pytest.raises(ValueError, match="at least 8"):
        feature_angles(4)


def test_closest_point_residuals_between_concentric_circles_point_inward():
    features, target = _circle(40.0, 180), _circle(30.0, 500, 0.003)
    res = closest_point_residuals(features, target)
    assert res.displacement.shape == (680, 2) and res.weights.shape == (680,)
    radial = -np.concatenate([features / 40.0, target / 30.0])
    along = np.sum(res.displacement * radial, axis=1)
    assert np.allclose(along, 10.0, atol=0.07)  # 10 mm less the polygons' sagittas
    cross = res.displacement[:, 0] * radial[:, 1] - res.displacement[:, 1] * radial[:, 0]
    # off radial by at most the half-angle of the other polygon's edges
    assert np.abs(cross[:180]).max() <= 10.0 * np.sin(np.pi / 500)
    assert np.abs(cross[180:]).max() <= 10.0 * np.sin(np.pi / 180)
    perimeter = np.sum(np.linalg.norm(np.diff(features, axis=0, append=features[:1]), axis=1))
    assert res.weights[:180].sum() == pytest.approx(0.5 * perimeter)
    assert res.weights[180:].sum() == pytest.approx(0.5 * perimeter)


def test_residual_points_plus_their_displacements_land_on_the_target():
    rng = np.random.default_rng(4)
    features = resample(ellipse(45.0, 28.0, angle=rng.uniform(0, np.pi)), 120)
    target = resample(rounded_rectangle(60.0, 40.0, 6.0), 333)
    res = closest_point_residuals(features, target)
    # a "Jacobian" whose one column is the features' coordinates blends them like the rows
    coords = np.repeat(features.reshape(-1, 1), 3, axis=1)
    points = res.stack(coords)[:, 0].reshape(-1, 2)
    assert np.allclose(points[:120], features)
    landed = points + res.displacement
    assert np.allclose(landed[120:], target, atol=1e-9)  # each target vertex is reached
    assert nearest_on_contour(landed[:120], target)[0].max() < 1e-9
    # a feature's polar residual is its own ray's target point
    angles = feature_angles(120)
    on_rays = polar_features(features, (0.0, 0.0), angles)
    goal = polar_features(target, (0.0, 0.0), angles)
    polar = polar_residuals(on_rays, goal)
    assert np.allclose(on_rays + polar.displacement, goal)


def test_closest_point_steps_recover_a_translation_as_icp_does():
    """Gauss-Newton on the closest-point residuals with a translating 'hand' (two
    fingers, each moving every point along one axis) converges onto a shifted copy."""
    shape = resample(rounded_rectangle(70.0, 44.0, 9.0), 200)
    target = shape + np.array([3.0, -2.0])
    jac = np.zeros((400, 3))
    jac[0::2, 0], jac[1::2, 1] = 1.0, 1.0
    x = shape.copy()
    start = contour_error(x, target)
    for _ in range(40):
        res = closest_point_residuals(x, target)
        hessian, rhs = normal_equations(res.stack(jac), res.displacement, res.weights, 1.0, 1e-6)
        step = np.linalg.solve(hessian, rhs)
        x = x + step[:2]
    assert start > 2.0 and contour_error(x, target) < 0.02


# --------------------------------------------------------------------------- occlusion


def test_hidden_points_are_those_near_a_fingertip():
    pts = np.array([[0.0, 0.0], [12.0, 0.0], [13.0, 0.0], [14.0, 0.0], [30.0, 0.0]])
    hidden = hidden_by_fingertips(pts, np.array([[0.0, 0.0]]), 11.5, 2.0)
    assert hidden.tolist() == [True, True, True, False, False]


def test_masking_keeps_the_last_estimate_and_moves_it_out_of_the_finger():
    angles = feature_angles(72)
    previous = polar_features(_circle(40.0, 720), (0, 0), angles)
    # the new view: the finger at +x dents the tracked contour around its disc
    tip = np.array([[48.0, 0.0]])
    new = previous * 0.99
    out, hidden = mask_fingertips(new, previous, (0, 0), angles, tip, 11.5, 4.0)
    assert hidden[0] and hidden[1] and not hidden[36]
    # visible features take the new view
    assert np.array_equal(out[~hidden], new[~hidden])
    # the finger advanced past the old boundary at 0 rad: the estimate sits at the disc's edge
    assert np.allclose(out[0], [48.0 - 11.5, 0.0])
    # a hidden feature outside the disc keeps its previous estimate
    far = np.flatnonzero(hidden & (np.hypot(*(previous - tip).T) > 11.5))
    assert far.size and np.allclose(out[far], previous[far])
    first, _ = mask_fingertips(new, None, (0, 0), angles, tip, 11.5, 4.0)
    assert np.array_equal(first, new)


def test_masking_follows_the_object_out_after_a_finger_moves_back():
    # one ray along +x; the estimate was made with the finger pushed in (tip at 36.1 mm)
    angles = np.array([0.0])
    previous = np.array([[24.6, 0.0]])
    # the finger retracted to 42.5 mm (its disc starts at 31 mm) and the camera sees the
    # object up to the disc's edge: the pixels from 24.6 to 29 mm are visible object
    tip = np.array([[42.5, 0.0]])
    out, hidden = mask_fingertips(np.array([[31.0, 0.0]]), previous, (0, 0), angles, tip, 11.5, 2.0)
    assert hidden[0] and np.allclose(out[0], [31.0, 0.0])
    # a crossing farther out than the disc's entry (the tracker ran into the finger) is
    # cut back to the entry: the object cannot lie under the fingertip
    out, _ = mask_fingertips(np.array([[33.0, 0.0]]), previous, (0, 0), angles, tip, 11.5, 2.0)
    assert np.allclose(out[0], [31.0, 0.0])
    # a crossing short of the last estimate (the finger's blurred edge) keeps the estimate
    tip = np.array([[37.0, 0.0]])  # disc from 25.5 mm, hidden from 23.5 mm
    out, hidden = mask_fingertips(np.array([[24.0, 0.0]]), previous, (0, 0), angles, tip, 11.5, 2.0)
    assert hidden[0] and np.allclose(out[0], [24.6, 0.0])
    # the object shrank beside a finger whose disc the ray misses: the old estimate at
    # 44 mm lies where the camera sees background, beyond the hidden zone about the
    # crossing (it leaves the 13.5 mm zone at 35 + sqrt(13.5^2 - 12^2) mm)
    tip = np.array([[35.0, 12.0]])
    out, hidden = mask_fingertips(
        np.array([[33.0, 0.0]]), np.array([[44.0, 0.0]]), (0, 0), angles, tip, 11.5, 2.0
    )
    assert hidden[0] and np.allclose(out[0], [35.0 + np.sqrt(13.5**2 - 12.0**2), 0.0])


# --------------------------------------------------------------------------- error


def test_contour_error_known_answers():
    a = _circle(30.0, 2000)
    assert contour_error(a, a) == 0.0
    assert contour_error(a, _circle(33.0, 1500, 0.3)) == pytest.approx(3.0, abs=1e-3)
    square = np.array([[0, 0], [10, 0], [10, 10], [0, 10.0]])
    shifted = square + [1.0, 0.0]
    # each square's boundary to the other's: on a 40 mm perimeter, 20 mm lie 1 mm off on
    # average (two sides at 1 mm: 20 mm; the other two sides at 0 to 1 mm: mean 0)
    expected = (10 * 1.0 + 10 * 1.0 + 10 * 0.0 + 10 * 0.0) / 40.0 + 0.0
    assert contour_error(square, shifted) == pytest.approx(expected + 0.0, abs=0.06)


def test_contour_error_is_symmetric_and_does_not_depend_on_sampling():
    a = rounded_rectangle(100, 70, 5)
    b = ellipse(44, 40)
    assert contour_error(a, b) == pytest.approx(contour_error(b, a), rel=1e-12)
    sparse = contour_error(resample(a, 200), resample(b, 150))
    dense = contour_error(resample(a, 3000), resample(b, 100))
    assert sparse == pytest.approx(dense, rel=2e-3)


def test_error_reduction_and_bad_inputs():
    assert error_reduction(4.0, 1.0) == 0.75
    with pytest.raises(ValueError, match="e_initial"):
        error_reduction(0.0, 1.0)
    with pytest.raises(ValueError, match="e_final"):
        error_reduction(1.0, float("nan"))
    with pytest.raises(ValueError):
        contour_error(np.zeros((2, 2)), _circle(1.0, 10))
