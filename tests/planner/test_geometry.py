"""Contour geometry on shapes with known answers, and check_contour's rejections."""

import numpy as np
import pytest

from planner import geometry as C


def circle(r=10.0, n=360, centre=(0.0, 0.0)):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([centre[0] + r * np.cos(t), centre[1] + r * np.sin(t)])


def square(side=4.0):
    return np.array([[0, 0], [side, 0], [side, side], [0, side]], dtype=float)


def test_check_contour_orients_ccw_and_drops_duplicates():
    sq = square()
    cw = np.vstack([sq[::-1], sq[3:4]])  # clockwise with a repeated closing point
    out = C.check_contour(cw)
    assert out.shape == (4, 2) and out.dtype == np.float64
    assert C.signed_area(out) == pytest.approx(16.0)
    cv = sq.astype(np.int32)[:, None, :]  # OpenCV layout
    assert C.check_contour(cv).shape == (4, 2)


@pytest.mark.parametrize(
    "bad, match",
    [
        (np.zeros((5, 3)), r"shape \(N, 2\)"),
        (np.array([[0, 0], [1, 1]], float), "at least 3"),
        (np.array([[0, 0], [1, 1], [0, 0], [1, 1]], float), "at least 3|zero area"),
        (np.array([[0, 0], [1, 1], [2, 2]], float), "zero area"),
        (np.array([[0, 0], [1, np.nan], [2, 0]], float), "NaN"),
        (np.array([[0, 0], [3, 3], [3, 0], [0, 2]], float), "intersects itself"),
        ("not a contour", "numeric"),
        (np.empty((0, 2)), "at least 3"),
    ],
)
def test_check_contour_rejects(bad, match):
    with pytest.raises(ValueError, match=match):
        C.check_contour(bad)


def test_self_intersection_of_figure_eight_found():
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    eight = np.column_stack([np.sin(t), np.sin(t) * np.cos(t) * np.where(np.sin(t) > 0, 2.0, 1.0)])
    with pytest.raises(ValueError, match="intersects itself"):
        C.check_contour(eight)
    assert C.first_self_intersection(circle()) is None


def test_square_arc_length_and_resample():
    sq = C.check_contour(square(4.0))
    assert C.perimeter(sq) == pytest.approx(16.0)
    assert np.allclose(C.arc_lengths(sq), [0, 4, 8, 12])
    pts = C.resample(sq, 16)
    assert pts.shape == (16, 2)
    assert np.allclose(np.linalg.norm(np.diff(np.vstack([pts, pts[:1]]), axis=0), axis=1), 1.0)
    assert len(C.resample(sq, spacing=0.5)) == 32
    with pytest.raises(ValueError):
        C.resample(sq, 2)


def test_circle_polar_normals_and_curvature():
    r = 10.0
    circ = C.check_contour(circle(r, 720, centre=(2.0, -1.0)))
    rad, theta = C.polar_from_cartesian(circ, (2.0, -1.0))
    assert np.allclose(rad, r)
    assert np.all((theta >= 0) & (theta < 2 * np.pi))
    back = C.cartesian_from_polar(rad, theta, (2.0, -1.0))
    assert np.allclose(back, circ)
    normals = C.inward_normals(circ)
    expected = -(circ - [2.0, -1.0]) / r
    assert np.allclose(normals, expected, atol=1e-4)
    # On a symmetric arc the best-fit line is perpendicular to the middle radius, through
    # the mean of R cos(t): the curvature is the mean of |R cos t_j - mean|; for small
    # half-angles a it tends to 2 R a^2 / (9 sqrt 3).
    k = 20
    curv = C.best_fit_curvature(circ, k)
    t = np.arange(-k, k + 1) * (2 * np.pi / 720)
    exact = np.mean(np.abs(r * np.cos(t) - np.mean(r * np.cos(t))))
    assert np.allclose(curv, exact, rtol=1e-9)
    assert exact == pytest.approx(2 * r * t[-1] ** 2 / (9 * np.sqrt(3)), rel=0.06)
    # The same arc length on a circle twice as big has half the curvature; a line has none.
    assert C.best_fit_curvature(circle(2 * r, 1440), k).mean() == pytest.approx(
        curv.mean() / 2, rel=0.01
    )
    line = np.column_stack([np.linspace(0, 10, 11), np.zeros(11)])
    assert C.fit_line(line)[2] == pytest.approx(0.0, abs=1e-12)


def test_distances_to_square():
    sq = C.check_contour(square(4.0))
    pts = np.array([[2.0, 2.0], [6.0, 2.0], [2.0, -1.0], [5.0, 5.0]])
    dist, closest, _, _ = C.nearest_on_contour(pts, sq)
    assert np.allclose(dist, [2.0, 2.0, 1.0, np.sqrt(2)])
    assert np.allclose(closest[1], [4.0, 2.0])
    sd = C.signed_distance(pts, sq)
    assert np.allclose(sd, [-2.0, 2.0, 1.0, np.sqrt(2)])
    assert list(C.contains(sq, pts)) == [True, False, False, False]


def test_angle_intervals_wrap_around():
    circ = C.check_contour(circle(5.0, 36))
    idx = C.select_angle_interval(circ, (0, 0), np.radians(350.0), np.radians(20.0))
    _, theta = C.polar_from_cartesian(circ[idx])
    deg = np.degrees(theta)
    assert len(idx) == 3 and np.all((deg >= 349.9) | (deg <= 10.1))
    assert C.wrap_angle(3 * np.pi) == pytest.approx(np.pi)
    assert C.arc_distance(1.0, 9.0, 10.0) == pytest.approx(2.0)


def test_cast_rays_outermost_hit():
    sq = C.check_contour(square(4.0) - 2.0)
    pts, t, edge = C.cast_rays(np.zeros((3, 2)), np.array([[1.0, 0], [0, 1.0], [1.0, 1.0]]), sq)
    assert np.allclose(pts, [[2, 0], [0, 2], [2, 2]])
    assert np.allclose(t, [2, 2, 2])
    assert np.all(edge >= 0)
    miss = C.cast_rays(np.array([[10.0, 10.0]]), np.array([[1.0, 0.0]]), sq)
    assert np.isnan(miss[0]).all() and miss[2][0] == -1
    # From inside a concave U shape the ray meets the outer wall, not the inner one.
    u = C.check_contour(
        np.array([[0, 0], [6, 0], [6, 4], [4, 4], [4, 1], [2, 1], [2, 4], [0, 4]], float)
    )
    hit = C.cast_rays(np.array([[3.0, 0.5]]), np.array([[0.0, 1.0]]), u)[0]
    assert np.allclose(hit, [[3.0, 1.0]])
    hit = C.cast_rays(np.array([[1.0, 0.5]]), np.array([[1.0, 0.0]]), u)[0]
    assert np.allclose(hit, [[6.0, 0.5]])


def test_nearest_on_contour_matches_brute_force():
    from planner.geometry import nearest_on_contour_brute as _nearest_brute

    rng = np.random.default_rng(3)
    for _ in range(20):
        t = np.sort(rng.uniform(0, 2 * np.pi, 300))
        r = 30 + 10 * np.sin(3 * t + rng.uniform(0, 6)) + rng.uniform(0, 2, t.size)
        contour = C.check_contour(np.column_stack([r * np.cos(t), r * np.sin(t)]))
        points = rng.uniform(-60, 60, (500, 2))
        dist, closest, edge, tpar = C.nearest_on_contour(points, contour)
        d2, edge_b, _ = _nearest_brute(points, contour)
        assert np.allclose(dist, np.sqrt(d2), atol=1e-12)
        assert np.allclose(np.linalg.norm(points - closest, axis=1), dist, atol=1e-9)
