"""Barrett BH8-262 geometry: eq. (2) known values, eq. (4)-(8) against root finding."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hand import BarrettHand, HandDriver

HAND = BarrettHand()


def test_convergence_offset_known_values():
    deg = np.radians
    assert HAND.convergence_offset(deg(90.0)) == pytest.approx(0.0, abs=1e-12)
    assert HAND.convergence_offset(deg(120.0)) == pytest.approx(14.434, abs=5e-4)
    assert HAND.convergence_offset(deg(135.0)) == pytest.approx(25.0, abs=1e-9)
    below = HAND.convergence_offset(deg(np.array([10.0, 45.0, 89.0])))
    assert np.all(below < 0.0)
    assert below.shape == (3,)


def test_defaults_and_immutability():
    assert HAND.pivot_offset == 25.0
    assert HAND.finger_width == 23.0
    assert HAND.spread_min == 0.0 and HAND.spread_max == pytest.approx(np.pi)
    assert HAND.mu == pytest.approx(1.0)
    with pytest.raises(AttributeError):
        HAND.pivot_offset = 30.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"pivot_offset": -1.0},
        {"finger_width": 0.0},
        {"spread_min": 2.0, "spread_max": 1.0},
        {"friction_angle": 2.0},
        {"stroke": np.nan},
    ],
)
def test_invalid_hand_parameters_raise(kwargs):
    with pytest.raises(ValueError):
        BarrettHand(**kwargs)


def _random_cases(rng, n):
    theta_c = rng.uniform(-np.pi, np.pi, n)
    r = rng.uniform(30.0, 120.0, n)
    rel = rng.uniform(0.2, np.pi - 0.2, n) * rng.choice([-1.0, 1.0], n)
    theta = theta_c + rel
    return theta_c, np.column_stack([r * np.cos(theta), r * np.sin(theta)])


def test_solve_spread_geometric_consistency_and_root_finding():
    rng = np.random.default_rng(0)
    centre = np.array([3.0, -2.0])
    theta_c, pts = _random_cases(rng, 1000)
    pts = pts + centre
    phi, y = HAND.solve_spread(theta_c, pts, centre)
    valid = np.isfinite(phi)
    assert valid.sum() > 600
    ec = np.column_stack([np.cos(theta_c), np.sin(theta_c)])
    conv = centre + y[:, None] * ec
    w = pts - conv
    # Angle at the convergence point between F3's direction and the point equals phi.
    ang = np.arccos(np.clip(np.sum(w * ec, 1) / np.linalg.norm(w, axis=1), -1, 1))
    assert np.allclose(ang[valid], phi[valid], atol=1e-9)
    # The pivot on the point's side lies on the line from the convergence point to the point,
    # between the two.
    side = np.sign(ec[:, 0] * (pts - centre)[:, 1] - ec[:, 1] * (pts - centre)[:, 0])
    pivots = HAND.pivots(theta_c, centre)
    pivot = np.where((side > 0)[:, None], pivots[:, 1], pivots[:, 0])
    v = pivot - conv
    cross = w[:, 0] * v[:, 1] - w[:, 1] * v[:, 0]
    assert np.allclose(cross[valid] / np.linalg.norm(w[valid], axis=1), 0.0, atol=1e-9)
    assert np.all(np.sum(w * v, 1)[valid] > 0)
    assert np.all(np.linalg.norm(v, axis=1)[valid] < np.linalg.norm(w, axis=1)[valid])
    # Independent root finding agrees with the closed form of eq. (6), also on NaN cases.
    phi_n, y_n = HAND.solve_spread_numeric(theta_c, pts, centre)
    assert np.array_equal(np.isfinite(phi_n), valid)
    assert np.allclose(phi_n[valid], phi[valid], atol=1e-9, rtol=0)
    assert np.allclose(y_n[valid], y[valid], atol=1e-7, rtol=1e-9)


def test_solve_spread_nan_between_path_and_pivot_line():
    # d = 20 mm < 25 mm from F3's path: no spread reaches the point past the pivot.
    phi, y = HAND.solve_spread(0.0, np.array([-40.0, 20.0]))
    assert np.isnan(phi) and np.isnan(y)
    phi, y = HAND.solve_spread(0.0, np.array([50.0, 0.0]))  # on F3's path
    assert np.isnan(phi) and np.isnan(y)
    phi_n, _ = HAND.solve_spread_numeric(0.0, np.array([-40.0, 20.0]))
    assert np.isnan(phi_n[0])


def test_solve_spread_outside_spread_range_is_nan():
    narrow = BarrettHand(spread_min=np.radians(90.0), spread_max=np.radians(150.0))
    # A point ahead of the pivot line gives phi < 90 deg.
    phi, _ = narrow.solve_spread(0.0, np.array([30.0, -60.0]))
    assert np.isnan(phi)
    phi_full, _ = HAND.solve_spread(0.0, np.array([30.0, -60.0]))
    assert phi_full < np.pi / 2


def test_solve_spread_on_pivot_line_is_ninety_degrees():
    phi, y = HAND.solve_spread(
        0.3, 60.0 * np.array([np.cos(0.3 - np.pi / 2), np.sin(0.3 - np.pi / 2)])
    )
    assert phi == pytest.approx(np.pi / 2, abs=1e-12)
    assert y == pytest.approx(0.0, abs=1e-12)


def test_numeric_solver_general_pivot_geometry():
    rng = np.random.default_rng(1)
    a, b = 30.0, -8.0
    theta_c, pts = _random_cases(rng, 200)
    phi, y = HAND.solve_spread_numeric(theta_c, pts, pivot=(a, b))
    ok = np.isfinite(phi)
    assert ok.sum() > 100
    ec = np.column_stack([np.cos(theta_c), np.sin(theta_c)])
    es = np.column_stack([-ec[:, 1], ec[:, 0]])
    side = np.sign(np.sum(pts * es, 1))
    pivot = a * side[:, None] * es + b * ec
    conv = y[:, None] * ec
    w, v = pts - conv, pivot - conv
    cross = (w[:, 0] * v[:, 1] - w[:, 1] * v[:, 0]) / np.linalg.norm(w, axis=1)
    assert np.allclose(cross[ok], 0.0, atol=1e-8)
    ang = np.arccos(np.clip(np.sum(w * ec, 1) / np.linalg.norm(w, axis=1), -1, 1))
    assert np.allclose(ang[ok], phi[ok], atol=1e-9)
    # The closed form of eq. (6) generalised to an axial pivot offset b.
    lateral = np.abs(np.sum(pts * es, 1))
    v1 = -np.sum(pts * ec, 1)
    phi_closed = np.pi / 2 + np.arctan2(v1 + b, lateral - a)
    assert np.allclose(phi[ok], phi_closed[ok], atol=1e-9)


def test_finger_paths_directions_and_convergence():
    theta_c, phi = np.radians(30.0), np.radians(120.0)
    paths = HAND.finger_paths(theta_c, phi, centre=(1.0, 2.0))
    y = HAND.convergence_offset(phi)
    assert np.allclose(paths.convergence, [1.0 + y * np.cos(theta_c), 2.0 + y * np.sin(theta_c)])
    angles = np.arctan2(paths.directions[:, 1], paths.directions[:, 0])
    assert np.allclose(np.cos(angles - [theta_c - phi, theta_c + phi, theta_c]), 1.0)
    assert np.allclose(paths.push, -paths.directions)
    batch = HAND.finger_paths(np.zeros(5), np.full(5, phi))
    assert batch.directions.shape == (5, 3, 2) and batch.convergence.shape == (5, 2)
    # Each F1/F2 path passes through its pivot.
    pivots = HAND.pivots(theta_c, (1.0, 2.0))
    for finger in (0, 1):
        v = pivots[finger] - paths.convergence
        d = paths.directions[finger]
        assert abs(d[0] * v[1] - d[1] * v[0]) < 1e-9 and d @ v > 0


def test_hand_driver_protocol_is_structural():
    class Dummy:
        def configure(self, theta_c, phi):
            self.x = np.zeros(3)

        def move(self, displacements):
            self.x = self.x + displacements

        def positions(self):
            return self.x

        def fingertips(self):
            return np.zeros((3, 2))

    assert isinstance(Dummy(), HandDriver)
    assert not isinstance(object(), HandDriver)


@settings(max_examples=200, deadline=None, derandomize=True, database=None)
@given(
    theta_c=st.floats(-np.pi, np.pi),
    offset=st.floats(0.05, np.pi - 0.05),
    radius=st.floats(30.0, 200.0),
    side=st.sampled_from([-1.0, 1.0]),
)
def test_solve_spread_property_point_on_the_finger_path(theta_c, offset, radius, side):
    ang = theta_c + side * offset
    point = radius * np.array([np.cos(ang), np.sin(ang)])
    phi, y = HAND.solve_spread(theta_c, point)
    lateral = radius * np.sin(offset)
    if lateral <= HAND.pivot_offset + 1e-9:
        assert np.isnan(phi)
        return
    paths = HAND.finger_paths(theta_c, phi)
    u = paths.directions[0 if side < 0 else 1]
    w = point - paths.convergence
    assert abs(u[0] * w[1] - u[1] * w[0]) < 1e-7 * max(1.0, np.linalg.norm(w))
    assert u @ w > 0
    assert y == pytest.approx(HAND.convergence_offset(phi), rel=1e-9, abs=1e-9)
