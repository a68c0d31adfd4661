"""Contour geometry shared by every planner.

A contour is a float64 array of shape (N, 2) whose rows are (x, y) points of a closed,
simple, counter-clockwise polygon; the first point is not repeated at the end. Units are
whatever the caller uses (mm in the palm frame for the planners). Polar angles are in
radians, measured from +x, counter-clockwise, about a given centre.

The functions here are pure and vectorised with numpy; none imports cv2 or matplotlib.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from planner.validation import PlannerError, as_real_array

__all__ = [
    "DUPLICATE_TOLERANCE",
    "MAX_COORDINATE",
    "TWO_PI",
    "anchor_index",
    "angle_in_interval",
    "arc_distance",
    "arc_lengths",
    "best_fit_curvature",
    "cartesian_from_polar",
    "cast_finger_paths",
    "cast_rays",
    "check_contour",
    "check_magnitude",
    "contains",
    "duplicate_tolerance",
    "edge_terms",
    "first_self_intersection",
    "fit_line",
    "inward_normals",
    "nearest_on_contour",
    "nearest_of_edges",
    "nearest_on_contour_brute",
    "perimeter",
    "polar_from_cartesian",
    "radial_hits",
    "resample",
    "rotate",
    "rotation_matrix",
    "select_angle_interval",
    "signed_area",
    "signed_distance",
    "subdivide",
    "subdivision_pieces",
    "tangents",
    "wrap_angle",
]

TWO_PI = 2.0 * np.pi
_CHUNK = 1 << 21  # pairs per block in the pairwise (points x segments) kernels


# --------------------------------------------------------------------------- rotation


def rotation_matrix(angle: float) -> np.ndarray:
    """The 2D rotation by ``angle`` radians, counter-clockwise (from +x toward +y).

    Parameters
    ----------
    angle : float
        Rotation angle, rad.

    Returns
    -------
    ndarray, shape (2, 2)
        ``[[cos, -sin], [sin, cos]]``; a column vector ``v`` turns to ``R @ v``.
    """
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def rotate(points: np.ndarray, angle: float, centre: Any = None) -> np.ndarray:
    """Points turned by ``angle`` radians (from +x toward +y) about ``centre``.

    Parameters
    ----------
    points : ndarray, shape (N, 2)
        Points (rows ``(x, y)``), any unit.
    angle : float
        Rotation angle, rad.
    centre : array_like, shape (2,), optional
        Centre of the rotation (default the origin).

    Returns
    -------
    ndarray, shape (N, 2)
    """
    rot_t = rotation_matrix(angle).T
    if centre is None:
        return np.asarray(points, dtype=np.float64) @ rot_t
    c = np.asarray(centre, dtype=np.float64)
    return (np.asarray(points, dtype=np.float64) - c) @ rot_t + c


# --------------------------------------------------------------------------- validation


#: Largest absolute coordinate of a contour or palm centre, mm (100 km). Squared
#: distances and areas lose digits as the coordinates grow: a task moved 1e8 mm from the
#: origin plans the moved grasp to 1e-8 mm, but at 1e10 mm the heuristic lost its grasp
#: and at 5e11 mm the object's area read zero, long before anything overflows (near 1e154
#: mm). Larger values are refused in one line.
MAX_COORDINATE = 1e8

#: Two consecutive points of a contour are one point when no coordinate differs by more
#: than this fraction of the contour's largest coordinate magnitude (at least 1):
#: :func:`check_contour` drops such repeats (:func:`duplicate_tolerance`).
DUPLICATE_TOLERANCE = 1e-12


def duplicate_tolerance(points: np.ndarray) -> float:
    """The largest coordinate difference of two points of ``points`` that are one point:
    :data:`DUPLICATE_TOLERANCE` times the largest coordinate magnitude, at least 1.

    Parameters
    ----------
    points : ndarray, shape (N, 2)
        Finite coordinates.

    Returns
    -------
    float
    """
    return DUPLICATE_TOLERANCE * max(1.0, float(np.abs(points).max()))


def check_magnitude(
    name: str,
    arr: np.ndarray,
    *,
    unit: str = "mm",
    context: str = "the planner computes with: are the coordinates in mm?",
) -> None:
    """Refuse finite coordinates larger than :data:`MAX_COORDINATE` in one line.

    Parameters
    ----------
    name : str
        Name of the argument, for the message.
    arr : ndarray
        Finite coordinates, mm (or ``unit``).
    unit : str
        The coordinates' unit in the message ("px" for a pixel contour; "" where the
        caller's contours come in either unit).
    context : str
        The message's end, after the bound: what computes with the coordinates, and
        what to check.

    Raises
    ------
    PlannerError
        When some ``|coordinate| > MAX_COORDINATE``.
    """
    largest = float(np.abs(arr).max()) if arr.size else 0.0
    if largest > MAX_COORDINATE:
        u = f" {unit}" if unit else ""
        raise PlannerError(
            f"{name} has a coordinate of {largest:.3g}{u}, beyond the "
            f"{MAX_COORDINATE:.0e}{u} {context}"
        )


def signed_area(contour: np.ndarray) -> float:
    """Signed area of a closed polygon by the shoelace formula.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Polygon vertices.

    Returns
    -------
    float
        Positive for counter-clockwise vertices, negative for clockwise (units squared).
    """
    x, y = contour[:, 0], contour[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def check_contour(contour: Any, *, name: str = "contour") -> np.ndarray:
    """Validate a closed contour and return a clean counter-clockwise copy.

    Accepts (N, 2) arrays and OpenCV's (N, 1, 2) layout. A repeated closing point and
    consecutive duplicate points are dropped.

    Parameters
    ----------
    contour : array_like, shape (N, 2) or (N, 1, 2)
        Closed polygon, rows (x, y).
    name : str
        Name used in error messages.

    Returns
    -------
    ndarray, shape (M, 2), float64
        The contour, counter-clockwise, without duplicate points, ``M >= 3``.

    Raises
    ------
    ValueError
        When the input is not numeric, has the wrong shape, holds NaN or infinite
        values or coordinates beyond :data:`MAX_COORDINATE` (``1e8`` mm), has fewer
        than 3 distinct points, zero area, or intersects itself.
    """
    arr = as_real_array(f"{name} (an (N, 2) array)", contour, copy=True)
    if arr.ndim == 3 and arr.shape[1] == 1 and arr.shape[2] == 2:
        arr = arr[:, 0, :]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise PlannerError(f"{name} must have shape (N, 2), received {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise PlannerError(f"{name} holds NaN or infinite coordinates")
    check_magnitude(name, arr)
    if arr.shape[0] > 1:
        step = np.diff(np.vstack([arr, arr[:1]]), axis=0)
        keep = np.any(np.abs(step) > duplicate_tolerance(arr), axis=1)
        arr = arr[keep] if keep.any() else arr[:1]
    if arr.shape[0] < 3:
        raise PlannerError(f"{name} needs at least 3 distinct points, received {arr.shape[0]}")
    area = signed_area(arr)
    extent = float(np.ptp(arr, axis=0).max())
    if abs(area) <= 1e-9 * extent * extent:
        raise PlannerError(
            f"{name} has zero area (collinear points, or a self-intersecting figure whose "
            "lobes cancel)"
        )
    if area < 0.0:
        arr = arr[::-1].copy()
    pair = first_self_intersection(arr)
    if pair is not None:
        raise PlannerError(f"{name} intersects itself: segments {pair[0]} and {pair[1]} cross")
    return np.ascontiguousarray(arr)


def first_self_intersection(contour: np.ndarray) -> tuple[int, int] | None:
    """Find two non-adjacent edges of a closed polygon that touch or cross.

    Sweep over edges sorted by their smallest x, so that only edges whose x-ranges
    overlap are tested (near-linear for ordinary contours).

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Polygon vertices; edge ``i`` joins vertex ``i`` to ``i + 1`` (mod N).

    Returns
    -------
    tuple of int or None
        Indices ``(i, j)`` of two crossing edges, or None when the polygon is simple.
    """
    n = contour.shape[0]
    a = contour
    b = np.roll(contour, -1, axis=0)
    xmin = np.minimum(a[:, 0], b[:, 0])
    xmax = np.maximum(a[:, 0], b[:, 0])
    order = np.argsort(xmin, kind="stable")
    xs = xmin[order]
    stop = np.searchsorted(xs, xmax[order], side="right")
    counts = stop - np.arange(n) - 1
    counts = np.maximum(counts, 0)
    if int(counts.sum()) == 0:
        return None
    ymin = np.minimum(a[:, 1], b[:, 1])
    ymax = np.maximum(a[:, 1], b[:, 1])
    # Candidate pairs in blocks of sorted edges, so memory stays bounded.
    ends = np.cumsum(counts)
    lo = 0
    while lo < n:
        hi = int(np.searchsorted(ends, ends[lo] - counts[lo] + _CHUNK, side="right"))
        hi = min(n, max(hi, lo + 1))
        c = counts[lo:hi]
        first = np.repeat(np.arange(lo, hi), c)
        offsets = np.arange(first.size) - np.repeat(np.cumsum(c) - c, c)
        i = order[first]
        j = order[first + 1 + offsets]
        gap = np.abs(i - j)
        keep = (gap != 1) & (gap != n - 1) & (ymin[i] <= ymax[j]) & (ymin[j] <= ymax[i])
        i, j = i[keep], j[keep]
        if i.size:
            hit = _segments_intersect(a[i], b[i], a[j], b[j])
            if np.any(hit):
                k = int(np.argmax(hit))
                return (int(min(i[k], j[k])), int(max(i[k], j[k])))
        lo = hi
    return None


def _segments_intersect(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray):
    """Closed-segment intersection test for arrays of segment pairs (K, 2)."""

    def orient(a, b, c):
        return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])

    scale = max(1.0, float(np.abs(p1).max()))
    eps = 1e-12 * scale * scale
    d1 = orient(q1, q2, p1)
    d2 = orient(q1, q2, p2)
    d3 = orient(p1, p2, q1)
    d4 = orient(p1, p2, q2)
    proper = ((d1 > eps) & (d2 < -eps) | (d1 < -eps) & (d2 > eps)) & (
        (d3 > eps) & (d4 < -eps) | (d3 < -eps) & (d4 > eps)
    )

    def on_segment(a, b, c, d):
        return (
            (np.abs(d) <= eps)
            & (np.minimum(a[:, 0], b[:, 0]) <= c[:, 0])
            & (c[:, 0] <= np.maximum(a[:, 0], b[:, 0]))
            & (np.minimum(a[:, 1], b[:, 1]) <= c[:, 1])
            & (c[:, 1] <= np.maximum(a[:, 1], b[:, 1]))
        )

    touch = (
        on_segment(q1, q2, p1, d1)
        | on_segment(q1, q2, p2, d2)
        | on_segment(p1, p2, q1, d3)
        | on_segment(p1, p2, q2, d4)
    )
    return proper | touch


# --------------------------------------------------------------------------- arc length


def arc_lengths(contour: np.ndarray) -> np.ndarray:
    """Cumulative arc length at each vertex, starting at 0.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed contour.

    Returns
    -------
    ndarray, shape (N,)
        Arc length from vertex 0 to vertex i along the contour.
    """
    seg = np.linalg.norm(np.diff(contour, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def perimeter(contour: np.ndarray) -> float:
    """Total arc length of a closed contour (closing edge included).

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed contour.

    Returns
    -------
    float
        Perimeter in the contour's units.
    """
    closed = np.vstack([contour, contour[:1]])
    return float(np.linalg.norm(np.diff(closed, axis=0), axis=1).sum())


def resample(
    contour: np.ndarray, n: int | None = None, *, spacing: float | None = None
) -> np.ndarray:
    """Resample a closed contour to points equally spaced by arc length.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed contour.
    n : int, optional
        Number of output points (at least 3).
    spacing : float, optional
        Target arc length between output points; used when ``n`` is None.

    Returns
    -------
    ndarray, shape (n, 2)
        Points at arc lengths ``0, L/n, 2L/n, ...`` starting from vertex 0.
    """
    closed = np.vstack([contour, contour[:1]])
    s = arc_lengths(closed)
    total = s[-1]
    if n is None:
        if spacing is None or not spacing > 0:
            raise PlannerError(f"give n or a positive spacing, received spacing={spacing!r}")
        n = max(3, int(round(total / spacing)))
    if int(n) < 3:
        raise PlannerError(f"n must be at least 3, received {n}")
    t = np.arange(int(n)) * (total / int(n))
    x = np.interp(t, s, closed[:, 0])
    y = np.interp(t, s, closed[:, 1])
    return np.column_stack([x, y])


def subdivide(contour: np.ndarray, max_edge: float) -> np.ndarray:
    """The closed contour with evenly spaced points added on every edge longer than
    ``max_edge``, so that no edge is longer; every vertex is kept, in order (a contour
    whose edges are all short enough is returned unchanged).

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed contour.
    max_edge : float
        Longest edge wanted, in the contour's units (> 0, finite).

    Returns
    -------
    ndarray, shape (M, 2), M >= N
        An edge of length ``l`` becomes ``ceil(l / max_edge)`` equal pieces.

    Raises
    ------
    PlannerError
        When ``max_edge`` is not a positive finite number.
    """
    if isinstance(max_edge, bool) or not (
        isinstance(max_edge, numbers.Real) and 0 < max_edge < np.inf
    ):
        raise PlannerError(f"max_edge must be a positive finite number, received {max_edge!r}")
    c = np.asarray(contour, dtype=np.float64)
    edge = np.roll(c, -1, axis=0) - c
    pieces = subdivision_pieces(np.linalg.norm(edge, axis=1), max_edge)
    if np.all(pieces == 1):
        return c
    owner = np.repeat(np.arange(len(c)), pieces)
    step = np.arange(owner.size) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    return c[owner] + (step / pieces[owner])[:, None] * edge[owner]


def subdivision_pieces(lengths: np.ndarray, max_edge: float) -> np.ndarray:
    """Pieces :func:`subdivide` splits edges of these lengths into: ``ceil(l / max_edge)``,
    at least 1.

    Parameters
    ----------
    lengths : ndarray, shape (N,)
        Edge lengths.
    max_edge : float
        Longest edge wanted (> 0; not checked here, :func:`subdivide` checks it).

    Returns
    -------
    ndarray of int, shape (N,)
    """
    return np.maximum(1, np.ceil(lengths / max_edge)).astype(np.intp)


def anchor_index(contour: np.ndarray, centre: Any = (0.0, 0.0)) -> int:
    """The vertex a resampling starts from, chosen independently of the start vertex.

    The vertex farthest from ``centre``; among vertices within a relative ``1e-9`` of
    that distance (symmetric shapes), the one of smallest polar angle in ``[0, 2 pi)``.
    The choice depends only on the set of vertices and the centre, so a contour whose
    start index is shifted, or whose point order is reversed, gives the same vertex; it
    moves with the contour under rotation, translation and scaling about the centre
    (except between tied vertices).

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed contour.
    centre : array_like, shape (2,)
        Reference point (the palm centre for the planners).

    Returns
    -------
    int
        Index of the anchor vertex in ``contour``.
    """
    r, theta = polar_from_cartesian(contour, centre)
    tied = np.flatnonzero(r >= r.max() * (1.0 - 1e-9))
    return int(tied[np.argmin(theta[tied])])


def arc_distance(s_a: np.ndarray, s_b: np.ndarray, total: float) -> np.ndarray:
    """Shortest distance along a closed contour between arc-length positions.

    Parameters
    ----------
    s_a, s_b : ndarray
        Arc-length positions (broadcastable).
    total : float
        Perimeter of the contour.

    Returns
    -------
    ndarray
        ``min(|s_a - s_b| mod total, total - that)``.
    """
    d = np.mod(np.abs(np.asarray(s_a) - np.asarray(s_b)), total)
    return np.minimum(d, total - d)


# --------------------------------------------------------------------------- polar


def polar_from_cartesian(
    points: np.ndarray, centre: Any = (0.0, 0.0)
) -> tuple[np.ndarray, np.ndarray]:
    """Polar coordinates of points about a centre.

    Parameters
    ----------
    points : ndarray, shape (N, 2)
        Points (x, y).
    centre : array_like, shape (2,)
        Pole.

    Returns
    -------
    r : ndarray, shape (N,)
        Distance to the centre.
    theta : ndarray, shape (N,)
        Polar angle in [0, 2 pi), from +x, counter-clockwise.
    """
    d = np.asarray(points, dtype=np.float64) - np.asarray(centre, dtype=np.float64)
    r = np.hypot(d[..., 0], d[..., 1])
    theta = np.mod(np.arctan2(d[..., 1], d[..., 0]), TWO_PI)
    return r, theta


def cartesian_from_polar(r: np.ndarray, theta: np.ndarray, centre: Any = (0.0, 0.0)):
    """Points from polar coordinates about a centre (inverse of polar_from_cartesian).

    Parameters
    ----------
    r, theta : ndarray, shape (N,)
        Radius and polar angle (rad).
    centre : array_like, shape (2,)
        Pole.

    Returns
    -------
    ndarray, shape (N, 2)
        Points (x, y).
    """
    c = np.asarray(centre, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    theta = np.asarray(theta, dtype=np.float64)
    return np.stack([c[0] + r * np.cos(theta), c[1] + r * np.sin(theta)], axis=-1)


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Wrap angles to (-pi, pi].

    Parameters
    ----------
    angle : ndarray
        Angles in radians.

    Returns
    -------
    ndarray
        Equivalent angles in (-pi, pi].
    """
    a = np.mod(np.asarray(angle, dtype=np.float64) + np.pi, TWO_PI) - np.pi
    return np.where(a == -np.pi, np.pi, a)


def angle_in_interval(theta: np.ndarray, start: Any, width: Any) -> np.ndarray:
    """Whether angles lie in the counter-clockwise interval [start, start + width].

    Parameters
    ----------
    theta : ndarray
        Angles in radians.
    start, width : float or ndarray
        Interval start and non-negative width in radians (broadcastable).

    Returns
    -------
    ndarray of bool
    """
    return np.mod(np.asarray(theta) - np.asarray(start), TWO_PI) <= np.asarray(width)


def select_angle_interval(
    contour: np.ndarray, centre: Any, start: float, width: float
) -> np.ndarray:
    """Indices of contour points whose polar angle lies in [start, start + width].

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Contour points.
    centre : array_like, shape (2,)
        Pole of the polar coordinates.
    start, width : float
        Counter-clockwise interval in radians.

    Returns
    -------
    ndarray of int
        Indices in contour order.
    """
    _, theta = polar_from_cartesian(contour, centre)
    return np.flatnonzero(angle_in_interval(theta, start, width))


# --------------------------------------------------------------------------- normals, lines


def tangents(contour: np.ndarray) -> np.ndarray:
    """Unit tangents by central differences of the neighbours (counter-clockwise).

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed counter-clockwise contour.

    Returns
    -------
    ndarray, shape (N, 2)
        Unit tangent at each point.
    """
    t = np.roll(contour, -1, axis=0) - np.roll(contour, 1, axis=0)
    return t / np.linalg.norm(t, axis=1, keepdims=True)


def inward_normals(contour: np.ndarray) -> np.ndarray:
    """Unit normals pointing into a counter-clockwise contour.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed counter-clockwise contour.

    Returns
    -------
    ndarray, shape (N, 2)
        The tangent rotated by +90 degrees (the interior is on the left).
    """
    t = tangents(contour)
    return np.column_stack([-t[:, 1], t[:, 0]])


def fit_line(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Total-least-squares straight line through each set of points.

    Parameters
    ----------
    points : ndarray, shape (..., K, 2)
        One or more point sets (K >= 2).

    Returns
    -------
    centroid : ndarray, shape (..., 2)
        Mean point, on the line.
    direction : ndarray, shape (..., 2)
        Unit direction of the line (principal axis of the scatter).
    mean_distance : ndarray, shape (...)
        Mean distance of the points to the line (the curvature of Fig. 9).
    """
    pts = np.asarray(points, dtype=np.float64)
    x, y = pts[..., 0], pts[..., 1]
    cx, cy = x.mean(axis=-1), y.mean(axis=-1)
    dx, dy = x - cx[..., None], y - cy[..., None]
    sxx = (dx * dx).mean(axis=-1)
    syy = (dy * dy).mean(axis=-1)
    sxy = (dx * dy).mean(axis=-1)
    angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    ux, uy = np.cos(angle), np.sin(angle)
    dist = np.abs(dy * ux[..., None] - dx * uy[..., None]).mean(axis=-1)
    return np.stack([cx, cy], axis=-1), np.stack([ux, uy], axis=-1), dist


def best_fit_curvature(contour: np.ndarray, half_window: int) -> np.ndarray:
    """Curvature by best-fit straight line at every point (paper Fig. 9).

    The curvature at ``P_i`` is the mean distance of ``P_{i-k} .. P_{i+k}`` to their
    total-least-squares line.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed contour, preferably equally spaced.
    half_window : int
        ``k``, at least 1 and less than N / 2.

    Returns
    -------
    ndarray, shape (N,)
        Mean point-to-line distance, in the contour's units (0 on a straight edge).
    """
    n = contour.shape[0]
    k = int(half_window)
    if k < 1 or 2 * k + 1 > n:
        raise PlannerError(f"half_window must be in [1, {(n - 1) // 2}], received {half_window}")
    idx = (np.arange(n)[:, None] + np.arange(-k, k + 1)[None, :]) % n
    return fit_line(contour[idx])[2]


# --------------------------------------------------------------------------- distances


def nearest_on_contour_brute(
    pts: np.ndarray, contour: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact nearest edge of ``contour`` for each point: every pair, in blocks.

    The reference that :func:`nearest_on_contour` falls back to for small inputs and is
    checked against; O(M N) time.

    Parameters
    ----------
    pts : ndarray, shape (M, 2)
        Query points.
    contour : ndarray, shape (N, 2)
        Closed contour.

    Returns
    -------
    dist2 : ndarray, shape (M,)
        Squared distance to the nearest edge.
    edge : ndarray of int, shape (M,)
        Index of that edge (from vertex ``edge`` to ``edge + 1``).
    t : ndarray, shape (M,)
        Position of the nearest point along the edge, in [0, 1].
    """
    ax, ay, ex, ey, inv = edge_terms(contour)
    m, n = pts.shape[0], ax.size
    dist2 = np.empty(m)
    edge = np.empty(m, dtype=np.int64)
    tpar = np.empty(m)
    rows = max(1, _CHUNK // max(n, 1))
    for lo in range(0, m, rows):
        hi = min(m, lo + rows)
        dist2[lo:hi], edge[lo:hi], tpar[lo:hi] = nearest_of_edges(
            pts[lo:hi], ax, ay, ex, ey, inv
        )
    return dist2, edge, tpar


def edge_terms(contour: np.ndarray) -> tuple[np.ndarray, ...]:
    """The edges of a closed contour as :func:`nearest_of_edges` takes them.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed contour.

    Returns
    -------
    ax, ay, ex, ey, inv : ndarray, shape (N,)
        Each edge's start, its vector (edge ``i`` from vertex ``i`` to ``i + 1``) and the
        inverse of its squared length (1 for an edge of length 0).
    """
    ax, ay = contour[:, 0], contour[:, 1]
    ex = np.roll(ax, -1) - ax
    ey = np.roll(ay, -1) - ay
    ee = ex * ex + ey * ey
    return ax, ay, ex, ey, 1.0 / np.where(ee > 0, ee, 1.0)


def nearest_of_edges(
    pts: np.ndarray,
    ax: np.ndarray,
    ay: np.ndarray,
    ex: np.ndarray,
    ey: np.ndarray,
    inv: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest of a set of edges for each point: the every-edge formula of
    :func:`nearest_on_contour_brute` (the first of equal distances kept).

    Parameters
    ----------
    pts : ndarray, shape (M, 2)
        Query points.
    ax, ay, ex, ey, inv : ndarray, shape (E,) or (M, E)
        Each edge's start, its vector and the inverse of its squared length (1 for an
        edge of length 0): the same edges for every point, or a row of edges per point.

    Returns
    -------
    dist2 : ndarray, shape (M,)
        Squared distance to the nearest of the edges.
    column : ndarray of int, shape (M,)
        Its column among the edges given.
    t : ndarray, shape (M,)
        Position of the nearest point along it, in [0, 1].
    """
    px = pts[:, 0, None] - ax
    py = pts[:, 1, None] - ay
    t = np.clip((px * ex + py * ey) * inv, 0.0, 1.0)
    dx = px - t * ex
    dy = py - t * ey
    d2 = dx * dx + dy * dy
    j = np.argmin(d2, axis=1)
    r = np.arange(pts.shape[0])
    return d2[r, j], j, t[r, j]


def _nearest_candidates(pts: np.ndarray, contour: np.ndarray, k: int):
    """Nearest edge among the edges next to the k nearest vertices, and an exactness flag.

    The result is exact for a point when its k-th nearest vertex is farther than
    ``sqrt(d**2 + (L/2)**2)``, with ``d`` the found distance and ``L`` the longest edge:
    the point of a closer edge nearest to the query lies within ``L/2`` of one of that
    edge's endpoints, which would then be among the k nearest vertices.
    """
    n = contour.shape[0]
    from scipy.spatial import cKDTree  # loaded on first use: import planner stays cheap

    vd, vi = cKDTree(contour).query(pts, k=k)
    cand = np.concatenate([vi, (vi - 1) % n], axis=1)
    nxt = (cand + 1) % n
    ax, ay = contour[cand, 0], contour[cand, 1]
    ex, ey = contour[nxt, 0] - ax, contour[nxt, 1] - ay
    px, py = pts[:, 0, None] - ax, pts[:, 1, None] - ay
    ee = ex * ex + ey * ey
    t = np.clip((px * ex + py * ey) / np.where(ee > 0, ee, 1.0), 0.0, 1.0)
    dx, dy = px - t * ex, py - t * ey
    d2 = dx * dx + dy * dy
    j = np.argmin(d2, axis=1)
    r = np.arange(pts.shape[0])
    edges = np.roll(contour, -1, axis=0) - contour
    half_edge = 0.5 * float(np.sqrt(np.max(np.einsum("nd,nd->n", edges, edges))))
    exact = vd[:, -1] ** 2 > d2[r, j] + half_edge**2
    return d2[r, j], cand[r, j], t[r, j], exact


def nearest_on_contour(points: np.ndarray, contour: np.ndarray):
    """Nearest point of a closed contour (as a polygon) to each query point.

    Exact: candidate edges come from a k-d tree of the vertices, and points for which
    the candidates cannot be proven to hold the nearest edge are solved by testing
    every edge.

    Parameters
    ----------
    points : ndarray, shape (M, 2)
        Query points.
    contour : ndarray, shape (N, 2)
        Closed contour; its edges are the segments between consecutive vertices.

    Returns
    -------
    distance : ndarray, shape (M,)
        Euclidean distance to the contour.
    closest : ndarray, shape (M, 2)
        Closest point on the contour.
    edge : ndarray of int, shape (M,)
        Index of the edge holding the closest point (edge i runs from vertex i to i+1).
    t : ndarray, shape (M,)
        Position of the closest point on its edge, in [0, 1].
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    n = contour.shape[0]
    k = min(4, n)
    if pts.shape[0] * n <= 4096 or k == n:
        dist2, edge, tpar = nearest_on_contour_brute(pts, contour)
    else:
        dist2, edge, tpar, exact = _nearest_candidates(pts, contour, k)
        if not exact.all():
            rest = np.flatnonzero(~exact)
            dist2[rest], edge[rest], tpar[rest] = nearest_on_contour_brute(pts[rest], contour)
    e = np.roll(contour, -1, axis=0) - contour
    closest = contour[edge] + tpar[:, None] * e[edge]
    return np.sqrt(dist2), closest, edge, tpar


def radial_hits(contour: np.ndarray, centre: Any, theta: np.ndarray) -> np.ndarray:
    """Distance from a centre to the outermost crossing of the contour along each angle.

    Fast path for contours that are star-shaped about the centre (polar angle strictly
    increasing along the contour, the case the paper's polar association assumes): the
    edge spanning each angle is found by binary search. Other contours fall back to
    :func:`cast_rays`. Both are exact for the polygon.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed counter-clockwise contour.
    centre : array_like, shape (2,)
        Origin of the rays.
    theta : ndarray, shape (M,)
        Ray directions, rad.

    Returns
    -------
    ndarray, shape (M,)
        Radius of the outermost crossing, NaN where a ray misses the contour.
    """
    c = np.asarray(centre, dtype=np.float64)
    th = np.mod(np.asarray(theta, dtype=np.float64).reshape(-1), TWO_PI)
    d = contour - c
    ang = np.arctan2(d[:, 1], d[:, 0])
    step = wrap_angle(np.diff(np.concatenate([ang, ang[:1]])))
    u = np.column_stack([np.cos(th), np.sin(th)])
    if np.all(step > 0) and abs(step.sum() - TWO_PI) < 1e-9:
        start = int(np.argmin(np.mod(ang, TWO_PI)))
        order = (np.arange(contour.shape[0]) + start) % contour.shape[0]
        a_sorted = np.mod(ang[order], TWO_PI)
        pos = np.searchsorted(a_sorted, th, side="right") - 1
        i = order[pos % order.size]
        p = contour[i] - c
        e = contour[(i + 1) % contour.shape[0]] - contour[i]
        denom = u[:, 0] * e[:, 1] - u[:, 1] * e[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            r = (p[:, 0] * e[:, 1] - p[:, 1] * e[:, 0]) / denom
        return np.where(np.isfinite(r) & (r >= 0), r, np.nan)
    return cast_rays(np.broadcast_to(c, u.shape), u, contour)[1]


def contains(contour: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Whether points lie strictly inside a closed polygon (crossing-number rule).

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed polygon.
    points : ndarray, shape (M, 2)
        Query points.

    Returns
    -------
    ndarray of bool, shape (M,)
    """
    pts = np.asarray(points, dtype=np.float64)
    a = contour
    b = np.roll(contour, -1, axis=0)
    out = np.zeros(pts.shape[0], dtype=bool)
    rows = max(1, _CHUNK // max(a.shape[0], 1))
    for lo in range(0, pts.shape[0], rows):
        p = pts[lo : lo + rows, None, :]
        ay, by = a[None, :, 1], b[None, :, 1]
        straddle = (ay > p[..., 1]) != (by > p[..., 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = a[None, :, 0] + (p[..., 1] - ay) * (b[None, :, 0] - a[None, :, 0]) / (by - ay)
        crossings = straddle & (p[..., 0] < x_cross)
        out[lo : lo + rows] = (np.count_nonzero(crossings, axis=1) % 2) == 1
    return out


def signed_distance(points: np.ndarray, contour: np.ndarray) -> np.ndarray:
    """Signed distance from points to a closed contour: negative inside, positive outside.

    Parameters
    ----------
    points : ndarray, shape (M, 2)
        Query points.
    contour : ndarray, shape (N, 2)
        Closed contour.

    Returns
    -------
    ndarray, shape (M,)
        Distance to the nearest contour point, with the sign of the side.
    """
    dist = nearest_on_contour(points, contour)[0]
    return np.where(contains(contour, points), -dist, dist)


def cast_rays(
    origins: np.ndarray, directions: np.ndarray, contour: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Outermost intersection of rays with a closed contour.

    A finger closing along a ray toward its origin meets the contour first at the
    intersection farthest from the origin; that point is returned.

    Parameters
    ----------
    origins : ndarray, shape (K, 2)
        Ray origins (the convergence point).
    directions : ndarray, shape (K, 2)
        Ray directions (need not be unit).
    contour : ndarray, shape (N, 2)
        Closed contour.

    Returns
    -------
    points : ndarray, shape (K, 2)
        Intersection points, NaN where a ray misses the contour.
    t : ndarray, shape (K,)
        Ray parameter of the hit (distance when ``directions`` are unit), NaN on a miss.
    edge : ndarray of int, shape (K,)
        Index of the edge hit, -1 on a miss.
    """
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 2)
    u = np.asarray(directions, dtype=np.float64).reshape(-1, 2)
    ax, ay = contour[:, 0], contour[:, 1]
    ex = np.roll(ax, -1) - ax
    ey = np.roll(ay, -1) - ay
    k, n = o.shape[0], ax.size
    best_t = np.full(k, -np.inf)
    best_edge = np.full(k, -1, dtype=np.int64)
    rows = max(1, _CHUNK // max(n, 1))
    for lo in range(0, k, rows):
        hi = min(k, lo + rows)
        ux, uy = u[lo:hi, 0, None], u[lo:hi, 1, None]
        wx = ax - o[lo:hi, 0, None]
        wy = ay - o[lo:hi, 1, None]
        denom = ux * ey - uy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / denom
            t = (wx * ey - wy * ex) * inv
            s = (wx * uy - wy * ux) * inv
        valid = (s >= -1e-12) & (s <= 1.0 + 1e-12) & (t >= 0)
        t = np.where(valid, t, -np.inf)
        j = np.argmax(t, axis=1)
        best_t[lo:hi] = t[np.arange(hi - lo), j]
        best_edge[lo:hi] = j
    hit = np.isfinite(best_t)
    t_out = np.where(hit, best_t, np.nan)
    points = o + t_out[:, None] * u
    best_edge[~hit] = -1
    return points, t_out, best_edge


def cast_finger_paths(
    convergence: np.ndarray, directions: np.ndarray, contour: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Where the three finger paths of K grasps meet a contour (outermost hits).

    Parameters
    ----------
    convergence : ndarray, shape (K, 2)
        Convergence point of each grasp, the origin of its three paths.
    directions : ndarray, shape (K, 3, 2)
        Directions of the paths F1, F2, F3, away from the convergence point.
    contour : ndarray, shape (N, 2)
        Closed contour.

    Returns
    -------
    points : ndarray, shape (K, 3, 2)
        Outermost intersection of each path (:func:`cast_rays`), NaN on a miss.
    edge : ndarray of int, shape (K, 3)
        Edge hit, -1 on a miss.
    """
    conv = np.asarray(convergence, dtype=np.float64).reshape(-1, 2)
    k = conv.shape[0]
    origins = np.repeat(conv, 3, axis=0)
    pts, _, edge = cast_rays(origins, np.asarray(directions).reshape(-1, 2), contour)
    return pts.reshape(k, 3, 2), edge.reshape(k, 3)
