"""The controller step's prepared target and split polygons give the plain computation.

:class:`planner.control.error.FixedContour` (the target prepared once per loop) and
:class:`planner.control.error.SplitPolygon` (closest points with long edges split) must
give what :func:`planner.geometry.nearest_on_contour`, ``subdivide`` and the plain
arrays give, to the bit: the closed loop amplifies round-off (features placed on the
fingertip mask's boundary), so anything less would change its commands.
"""

import dataclasses
from functools import cache

import numpy as np
import pytest

from experiments.scenarios import canonical_tasks
from planner import plan
from planner.control import ShapeController, contour_error
from planner.control.correspondence import closest_point_residuals
from planner.control.error import ERROR_SPACING, FixedContour, SplitPolygon
from planner.convex.reshaping import arc_weights, default_stiffness
from planner.geometry import (
    check_contour,
    nearest_on_contour,
    nearest_on_contour_brute,
    perimeter,
    subdivide,
)
from tests.planner.control.fakes import LinearHand


def _blob(rng, n, radius=40.0, gaps=0):
    """A star-shaped counter-clockwise polygon of ``n`` vertices, ``gaps`` runs of
    vertices removed (long edges, as a tracked contour along a fingertip has)."""
    theta = np.sort(rng.uniform(0.0, 2.0 * np.pi, n))
    r = radius * (1.0 + 0.25 * np.sin(3.0 * theta + rng.uniform(0, 6))) + rng.normal(0, 0.3, n)
    pts = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
    keep = np.ones(n, dtype=bool)
    for start in rng.choice(n - 12, size=gaps, replace=False):
        keep[start : start + int(rng.integers(4, 12))] = False
    return pts[keep]


def _plain_error(a, b):
    """The contour error as it was computed before the step cache: the geometry
    functions on the validated, subdivided arrays (no FixedContour, no SplitPolygon)."""
    ca, cb = check_contour(a, name="a"), check_contour(b, name="b")
    h = ERROR_SPACING * max(perimeter(ca), perimeter(cb))

    def mean_to(points, polygon):
        w = arc_weights(points)
        return float(np.dot(w, nearest_on_contour(points, polygon)[0]) / w.sum())

    return 0.5 * (mean_to(subdivide(ca, h), cb) + mean_to(subdivide(cb, h), ca))


def _plain_residuals(features, target):
    """The closest-point residuals from the geometry functions and plain arrays."""
    x, y = np.asarray(features, float), np.asarray(target, float)
    y = subdivide(y, ERROR_SPACING * max(perimeter(x), perimeter(y)))
    m = x.shape[0]
    wx, wy = arc_weights(x), arc_weights(y)
    _, to_target, _, _ = nearest_on_contour(x, y)
    _, from_target, edge, t = nearest_on_contour(y, x)
    index = np.arange(m)
    return {
        "first": np.concatenate([index, edge]),
        "second": np.concatenate([index, (edge + 1) % m]),
        "t": np.concatenate([np.zeros(m), t]),
        "displacement": np.concatenate([to_target - x, y - from_target]),
        "weights": np.concatenate([0.5 * wx, (0.5 * float(wx.sum()) / float(wy.sum())) * wy]),
    }


def _assert_same_answers(got, want):
    """Two closest-point answers (distance, closest, edge, t) equal to the bit."""
    for g, w, name in zip(got, want, ("distance", "closest", "edge", "t"), strict=True):
        np.testing.assert_array_equal(g, w, err_msg=name)


def _assert_residuals_equal(res, plain):
    for name, value in plain.items():
        np.testing.assert_array_equal(getattr(res, name), value, err_msg=name)


@pytest.mark.parametrize("seed", range(12))
def test_split_polygon_answers_as_nearest_on_contour_to_the_bit(seed):
    rng = np.random.default_rng(seed)
    polygon = _blob(rng, int(rng.integers(60, 400)), gaps=int(rng.integers(0, 4)))
    queries = np.vstack(
        [
            polygon + rng.normal(0.0, 3.0, polygon.shape),  # near the polygon
            rng.uniform(-70.0, 70.0, (150, 2)),  # anywhere, inside and out
            polygon[rng.integers(0, len(polygon), 10)],  # on its vertices
        ]
    )
    got = SplitPolygon(polygon).nearest(queries)
    _assert_same_answers(got, nearest_on_contour(queries, polygon))
    # and the distances are the true ones (every edge tested)
    np.testing.assert_allclose(got[0] ** 2, nearest_on_contour_brute(queries, polygon)[0], 0, 1e-9)


def test_split_polygon_on_long_edges_leaves_few_points_to_every_edge(monkeypatch):
    """The case it is for: with a long edge, the k-d tree bound fails for most points;
    they are measured on three edges each, not on every edge."""
    rng = np.random.default_rng(3)
    polygon = _blob(rng, 300, gaps=3)
    queries = polygon + rng.normal(0.0, 2.0, polygon.shape)
    import planner.geometry as geometry

    seen = []
    brute = geometry.nearest_on_contour_brute
    monkeypatch.setattr(
        geometry, "nearest_on_contour_brute", lambda p, c: seen.append(len(p)) or brute(p, c)
    )
    want = geometry.nearest_on_contour(queries, polygon)
    assert sum(seen) > len(queries) // 2  # the plain query solves most against every edge
    seen.clear()
    got = SplitPolygon(polygon).nearest(queries)
    assert sum(seen) < len(queries) // 10
    _assert_same_answers(got, want)


def test_split_polygon_small_and_uniform_polygons():
    """Few vertices (every edge tested) and equal edges (nothing to split) as plain."""
    rng = np.random.default_rng(1)
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    angle = np.arange(64) / 64 * 2 * np.pi
    circle = np.column_stack([np.cos(angle), np.sin(angle)])
    for polygon in (square, 30.0 * circle):
        q = rng.uniform(-40.0, 40.0, (200, 2))
        _assert_same_answers(SplitPolygon(polygon).nearest(q), nearest_on_contour(q, polygon))


def test_split_polygon_with_a_repeated_vertex_reported():
    """The review's case: the k-d tree pass on the split polygon finds the zero-length
    edge (30, t = 0) of a repeated vertex; the every-edge search takes the edge before
    it (29, t = 1), at the same distance."""
    theta = np.sort(np.random.default_rng(1).uniform(0.0, 2.0 * np.pi, 60))
    polygon = 40.0 * np.column_stack([np.cos(theta), np.sin(theta)])
    polygon = np.insert(polygon, 30, polygon[30], axis=0)
    queries = polygon[30] + np.random.default_rng(2).normal(0.0, 3.0, (400, 2))
    want = nearest_on_contour(queries, polygon)
    assert np.any((want[2] == 29) & (want[3] == 1.0))  # the tie the window missed
    _assert_same_answers(SplitPolygon(polygon).nearest(queries), want)


def _repeat_vertices(rng, polygon, count):
    """``polygon`` with ``count`` of its vertices repeated 1 to 3 times in place (the
    closing vertex among the candidates: a zero-length closing edge)."""
    at = rng.choice(len(polygon), size=count, replace=False)
    times = np.ones(len(polygon), dtype=np.intp)
    times[at] += rng.integers(1, 4, size=count)
    return np.repeat(polygon, times, axis=0), (np.cumsum(times) - times)[at]


@pytest.mark.parametrize("seed", range(16))
def test_split_polygon_with_repeated_vertices_answers_as_nearest_on_contour(seed):
    rng = np.random.default_rng(500 + seed)
    polygon = _blob(rng, int(rng.integers(40, 300)), gaps=int(rng.integers(0, 4)))
    polygon, repeated = _repeat_vertices(rng, polygon, int(rng.integers(1, 8)))
    if seed % 4 == 0:
        polygon = np.vstack([polygon, polygon[:1]])  # the first point again, at the end
        repeated = np.append(repeated, 0)
    queries = np.vstack(
        [
            polygon[np.repeat(repeated, 60)] + rng.normal(0.0, 3.0, (60 * repeated.size, 2)),
            polygon + rng.normal(0.0, 3.0, polygon.shape),
            polygon[repeated],  # on the repeated vertices themselves
            rng.uniform(-70.0, 70.0, (100, 2)),
        ]
    )
    _assert_same_answers(
        SplitPolygon(polygon).nearest(queries), nearest_on_contour(queries, polygon)
    )


@pytest.mark.parametrize("seed", range(8))
def test_split_polygon_touching_itself_at_a_vertex_answers_as_nearest_on_contour(seed):
    """Two thin spikes from one point, along x and along y (the point at two places
    along the polygon, not consecutive): four edges that share no vertex index meet
    there, and it is the closest point of the polygon for the points beside it,
    between the spikes' backs (with the three-edge window alone, each of these differs)."""
    rng = np.random.default_rng(900 + seed)

    def spike():  # along +x from the origin, 20 mm, counter-clockwise
        s = np.sort(rng.uniform(0.2, 19.8, int(rng.integers(4, 20))))
        w = 0.15 * s * (20.0 - s) / 20.0
        return np.vstack([np.column_stack([s, -w]), [[20.0, 0.0]], np.column_stack([s, w])[::-1]])

    along_y = spike()[:, ::-1] * [-1.0, 1.0]
    polygon = np.vstack([[[0.0, 0.0]], spike(), [[0.0, 0.0]], along_y])
    queries = np.vstack([rng.normal(-2.0, 2.0, (400, 2)), rng.uniform(-5.0, 22.0, (100, 2))])
    _assert_same_answers(
        SplitPolygon(polygon).nearest(queries), nearest_on_contour(queries, polygon)
    )


def test_split_polygon_answers_for_the_polygon_it_was_given():
    """A caller writing into its array afterwards changes nothing: before the first
    query (the split polygon not built yet) or after it."""
    rng = np.random.default_rng(21)
    polygon = _blob(rng, 240, gaps=3)
    queries = polygon + rng.normal(0.0, 3.0, polygon.shape)
    want = nearest_on_contour(queries, polygon.copy())
    for query_first in (False, True):
        given = polygon.copy()
        split = SplitPolygon(given)
        if query_first:
            _assert_same_answers(split.nearest(queries), want)
        given *= 0.5
        _assert_same_answers(split.nearest(queries), want)
        with pytest.raises(ValueError):
            split.polygon[0, 0] = 1.0


def test_fixed_contour_serves_read_only_subdivisions():
    rng = np.random.default_rng(23)
    target = _blob(rng, 60, gaps=2)
    fixed = FixedContour(target)
    for h in (1.0, 1000.0):  # split, and every edge as it is (the points themselves)
        points, weights, _ = fixed.subdivided(h)
        for served in (points, weights):
            with pytest.raises(ValueError):
                served[:] = 0.0
        again = fixed.subdivided(h)
        assert again[0] is points
        np.testing.assert_array_equal(again[0], subdivide(target, h))
        np.testing.assert_array_equal(again[1], arc_weights(subdivide(target, h)))


@pytest.mark.parametrize("seed", range(10))
def test_fixed_target_gives_the_plain_error_and_residuals(seed):
    rng = np.random.default_rng(100 + seed)
    target = _blob(rng, int(rng.integers(30, 300)), radius=38.0, gaps=int(rng.integers(0, 3)))
    if seed == 1:  # a few long edges: the target is subdivided
        target = np.array([[45.0, 0.0], [0.0, 30.0], [-45.0, 0.0], [0.0, -30.0]])
    if seed % 3 == 0:
        target = target[::-1]  # clockwise: the error's validated copy turns it
    fixed = FixedContour(target)
    for _ in range(3):  # the same prepared target serves several observations
        contour = _blob(rng, 360, gaps=int(rng.integers(0, 3)))
        features = _blob(rng, 180, gaps=int(rng.integers(0, 3)))
        assert contour_error(contour, fixed) == _plain_error(contour, target)
        assert contour_error(contour, target) == _plain_error(contour, target)
        _assert_residuals_equal(
            closest_point_residuals(features, fixed), _plain_residuals(features, target)
        )


def test_subdivisions_are_those_of_subdivide_and_kept_per_piece_count():
    rng = np.random.default_rng(7)
    target = _blob(rng, 40, gaps=2)
    fixed = FixedContour(target)
    first = fixed.subdivided(2.0)
    np.testing.assert_array_equal(first[0], subdivide(target, 2.0))
    np.testing.assert_array_equal(first[1], arc_weights(subdivide(target, 2.0)))
    lengths = np.linalg.norm(np.roll(target, -1, axis=0) - target, axis=1)
    same_pieces = float(np.max(lengths / np.ceil(lengths / 2.0)))  # least h with those pieces
    assert same_pieces < 2.0
    assert fixed.subdivided(same_pieces) is first  # the same pieces: served again
    for h in (1.0, 0.5, 3.0, 5.0, 0.25):
        got = fixed.subdivided(h)
        np.testing.assert_array_equal(got[0], subdivide(target, h))
        np.testing.assert_array_equal(got[1], arc_weights(got[0]))
    assert len(fixed._subdivisions) <= FixedContour.KEPT


def test_a_changed_target_is_not_served_from_the_cache():
    rng = np.random.default_rng(11)
    target = _blob(rng, 200)
    fixed = FixedContour(target)
    features = _blob(rng, 180)
    before = closest_point_residuals(features, fixed)
    target[:20] *= 1.1  # the caller's array changes in place
    assert not fixed.holds(target)
    assert fixed.holds(fixed.points)
    with pytest.raises(ValueError):
        fixed.points[0, 0] = 1.0  # the prepared copy cannot change under its caches
    _assert_residuals_equal(
        closest_point_residuals(features, FixedContour(target)), _plain_residuals(features, target)
    )
    assert not np.array_equal(
        closest_point_residuals(features, FixedContour(target)).displacement, before.displacement
    )


@cache
def _heart():
    task = canonical_tasks()["sponge-heart"]
    return task, plan(task).best


def test_the_controller_prepares_a_new_target_when_its_task_changes():
    task, grasp = _heart()
    hand = LinearHand(task, grasp, default_stiffness(23.0))
    ctrl = ShapeController(hand, hand.observer, task, grasp)
    first = ctrl.fixed_target()
    assert ctrl.fixed_target() is first  # once per loop
    ctrl.task = dataclasses.replace(task, target=1.02 * task.target)
    second = ctrl.fixed_target()
    assert second is not first and second.holds(ctrl.task.target)
    contour = hand.contour()
    assert contour_error(contour, second) == _plain_error(contour, ctrl.task.target)
    assert contour_error(contour, second) != contour_error(contour, first)


@pytest.mark.parametrize("controller", ["diminishing-rigidity", "adaptive"])
def test_the_loop_errors_and_steps_are_the_plain_computations(controller, monkeypatch):
    """Every observed error is contour_error of the observed contour and the target's
    array, and every step's residuals those of the plain arrays."""
    import planner.control.controller as module

    task, grasp = _heart()
    hand = LinearHand(task, grasp, default_stiffness(23.0), rigid=0.2)
    checked = []
    fast = module.closest_point_residuals

    def spy(features, target):
        res = fast(features, target)
        _assert_residuals_equal(res, _plain_residuals(features, task.target))
        checked.append(isinstance(target, FixedContour))
        return res

    monkeypatch.setattr(module, "closest_point_residuals", spy)
    result = ShapeController(hand, hand.observer, task, grasp, controller=controller).run()
    assert result.steps >= 3 and len(checked) >= 3 and all(checked)
    plain = [_plain_error(c, task.target) for c in result.contours]
    np.testing.assert_array_equal(result.errors, plain)


def test_bad_fixed_contours_and_spacings_are_refused():
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        FixedContour(np.zeros((5, 3)))
    with pytest.raises(ValueError, match="array of numbers"):
        FixedContour([["a", "b"]])
    bowtie = np.array([[0.0, 0.0], [10.0, 10.0], [10.0, 0.0], [0.0, 10.0]])
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    with pytest.raises(ValueError, match="b has zero area") as plain:
        contour_error(square, bowtie)
    with pytest.raises(ValueError, match="b has zero area") as fixed:
        contour_error(square, FixedContour(bowtie))
    assert str(plain.value) == str(fixed.value)
    for bad in (0.0, -1.0, np.inf, np.nan, True, "2"):
        with pytest.raises(ValueError, match="max_edge"):
            FixedContour(square).subdivided(bad)
