"""The contour error of the project: symmetric mean distance between two contours.

One definition, used by the shape controller (on the observed contour) and by the
simulated workcell (``experiments.sim`` re-exports it, on the true contour).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.convex.reshaping import arc_weights
from planner.geometry import (  # the k-d tree pass of nearest_on_contour, as it is
    _nearest_candidates,
    check_contour,
    duplicate_tolerance,
    edge_terms,
    nearest_of_edges,
    nearest_on_contour,
    nearest_on_contour_brute,
    perimeter,
    subdivide,
    subdivision_pieces,
)
from planner.validation import check_positive

#: The contour error measures points at most this fraction of the longer contour's
#: perimeter apart (:func:`error_spacing`): a polygon of a few long edges (a diamond
#: of 4 vertices) is measured along its edges, not at its corners only. At 1/128 the
#: trapezoid rule is within 0.04 % of a 32 times finer spacing on the canonical tasks'
#: contours (at rest and squeezed on a 6 mm mesh) and on the demo's, and within 0.07 %
#: of a densely sampled diamond against ellipses; contours from vision (points 1-2 mm
#: apart) get no points added (the controller's cost per step stays as it was).
ERROR_SPACING = 1.0 / 128.0


def error_spacing(a: np.ndarray | FixedContour, b: np.ndarray | FixedContour) -> float:
    """Longest edge :func:`contour_error` measures along, for contours ``a`` and ``b``:
    :data:`ERROR_SPACING` times the longer perimeter (2.6 mm on the canonical 100 x 70 mm
    sponge with rounded corners). Either contour may be a :class:`FixedContour`, whose
    perimeter is then not measured again."""

    def length(c: np.ndarray | FixedContour) -> float:
        return c.perimeter if isinstance(c, FixedContour) else perimeter(c)

    return ERROR_SPACING * max(length(a), length(b))


def _edge_lengths(contour: np.ndarray) -> np.ndarray:
    """Length of every edge of a closed contour, the closing edge last (as ``subdivide``)."""
    return np.linalg.norm(np.roll(contour, -1, axis=0) - contour, axis=1)


def _longest_run(flags: np.ndarray) -> int:
    """Longest run of consecutive true values in a cyclic sequence of booleans."""
    if flags.all():
        return int(flags.size)
    f = np.roll(flags, -int(np.argmin(flags)))  # starts with a false value
    falses = np.flatnonzero(~f)
    return int((np.diff(np.append(falses, f.size)) - 1).max())


class SplitPolygon:
    """A closed polygon for closest-point queries, answered as
    :func:`planner.geometry.nearest_on_contour` answers them, bit for bit, in less time.

    ``nearest_on_contour`` proves its k-d tree candidates exact by a bound on the
    polygon's longest edge, and solves the points it cannot prove against every edge.
    One long edge (a tracked contour's straight run along a fingertip, a feature
    polygon's jump across a concavity) fails the proof for almost every point. Here
    those points find their nearest edge on the same polygon with every edge longer than
    the mean edge (perimeter over vertex count) split evenly into pieces no longer than
    that (the same set of points, at most twice the vertices, so the proof holds there);
    that edge and its two neighbours are then measured with the every-edge formula, the
    first of equal distances kept as it keeps the first.

    Repeated vertices (consecutive vertices one point, by the rule
    :func:`planner.geometry.check_contour` drops them by,
    :func:`~planner.geometry.duplicate_tolerance`) make edges of zero length, across
    which edges that share no vertex meet at one point and tie: the window then reaches
    across the longest run of such edges on either side, so that every edge through the
    point is measured. A polygon that touches itself at a vertex (one point at two
    places along it, not consecutive) has its unproven points
    measured against every edge, as ``nearest_on_contour`` measures them. The answers
    are those of ``nearest_on_contour`` unless two edges that meet at no vertex lie at
    distances equal to round-off from a point (a polygon whose vertex lies on another
    edge; a point equally far from two separate edges).

    Parameters
    ----------
    polygon : array_like, shape (N, 2)
        Closed polygon (not validated, as for ``nearest_on_contour``). It is copied (read
        only): writing into the caller's array afterwards does not change the answers.
    """

    def __init__(self, polygon: Any) -> None:
        points = np.array(polygon, dtype=np.float64)  # a copy: what is prepared stays true
        points.setflags(write=False)
        self.polygon = points
        self._window: np.ndarray | None = None  # edge offsets measured; None: every edge
        self._prepared = False  # on the first unproven point

    def _prepare(self) -> None:
        """The window of edges, the split polygon and its owners, the edges as the
        every-edge formula has them."""
        self._prepared = True
        c = self.polygon
        n = c.shape[0]
        tol = duplicate_tolerance(c)
        short = np.all(np.abs(np.roll(c, -1, axis=0) - c) <= tol, axis=1)
        half = 1 + _longest_run(short)
        if 2 * half + 1 >= n or self._touches_itself(short, tol):
            return  # every edge
        self._window = np.arange(-half, half + 1)
        lengths = _edge_lengths(c)
        limit = float(lengths.sum()) / lengths.size  # > 0: some edge is not short
        self._fine = subdivide(c, limit)
        self._owner = np.repeat(np.arange(lengths.size), subdivision_pieces(lengths, limit))
        self._edges = edge_terms(c)

    def _touches_itself(self, short: np.ndarray, tol: float) -> bool:
        """Whether two vertices not joined by a run of ``short`` edges are one point."""
        from scipy.spatial import cKDTree  # as planner.geometry: loaded on first use

        pairs = cKDTree(self.polygon).query_pairs(tol, p=np.inf, output_type="ndarray")
        if pairs.size == 0:
            return False
        group = np.concatenate([[0], np.cumsum(~short[:-1])])  # one label per point run
        if short[-1]:
            group[group == group[-1]] = 0  # the closing edge joins the last run to the first
        return bool(np.any(group[pairs[:, 0]] != group[pairs[:, 1]]))

    def _unproven(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Squared distance, edge and position for points the k-d tree bound leaves open."""
        if not self._prepared:
            self._prepare()
        if self._window is None:
            return nearest_on_contour_brute(pts, self.polygon)
        n = self.polygon.shape[0]
        near = self._owner[nearest_on_contour(pts, self._fine)[2]]
        cand = np.sort((near[:, None] + self._window) % n, axis=1)  # in edge order
        d2, j, t = nearest_of_edges(pts, *(terms[cand] for terms in self._edges))
        return d2, cand[np.arange(pts.shape[0]), j], t

    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Closest point of the polygon to each query point (as ``nearest_on_contour``).

        Parameters
        ----------
        points : ndarray, shape (M, 2)
            Query points.

        Returns
        -------
        distance : ndarray, shape (M,)
            Euclidean distance to the polygon.
        closest : ndarray, shape (M, 2)
            Closest point on the polygon.
        edge : ndarray of int, shape (M,)
            Edge holding it (edge ``i`` runs from vertex ``i`` to ``i + 1``).
        t : ndarray, shape (M,)
            Its position on that edge, in [0, 1].
        """
        c = self.polygon
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        k = min(4, c.shape[0])
        if pts.shape[0] * c.shape[0] <= 4096 or k == c.shape[0]:
            return nearest_on_contour(pts, c)  # every edge tested: nothing to prove
        dist2, edge, tpar, exact = _nearest_candidates(pts, c, k)
        if not exact.all():
            rest = np.flatnonzero(~exact)
            dist2[rest], edge[rest], tpar[rest] = self._unproven(pts[rest])
        closest = c[edge] + tpar[:, None] * (np.roll(c, -1, axis=0) - c)[edge]
        return np.sqrt(dist2), closest, edge, tpar


class FixedContour:
    """A contour measured against again and again (a control loop's target), with what
    depends on it alone computed once: its perimeter, its validated copy, its
    subdivisions with their arc weights, its split polygon for closest points.

    :func:`contour_error`, :func:`error_spacing` and
    :func:`planner.control.correspondence.closest_point_residuals` take one in place of
    the contour's array and give what they give for the array. Its points are a
    read-only copy and what it serves again (the subdivisions' points and weights, the
    split polygons' copies) is read only too, so what is derived from them cannot go
    stale; :meth:`holds` says
    whether it still stands for a given array (the controller prepares a new one when
    its task's target changes).

    Parameters
    ----------
    contour : array_like, shape (N, 2)
        Closed contour, used as given (:meth:`checked` is the validated one).

    Raises
    ------
    ValueError
        When ``contour`` is not an (N, 2) array of numbers.
    """

    #: Subdivisions kept (a loop's spacing changes only with the longer perimeter).
    KEPT = 4

    def __init__(self, contour: Any) -> None:
        try:
            points = np.array(contour, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError("a fixed contour must be an (N, 2) array of numbers") from None
        if points.ndim != 2 or points.shape[1] != 2:
            raise ValueError(f"a fixed contour must have shape (N, 2), received {points.shape}")
        points.setflags(write=False)
        self.points = points
        self.perimeter = perimeter(points)
        self._lengths = _edge_lengths(points)
        #: The contour's polygon, for closest points on it.
        self.polygon = SplitPolygon(points)
        self._checked: FixedContour | None = None
        self._subdivisions: dict[bytes, tuple[np.ndarray, np.ndarray, SplitPolygon]] = {}

    def holds(self, contour: Any) -> bool:
        """Whether ``contour`` has exactly these points (same shape and values)."""
        other = np.asarray(contour)
        return other.shape == self.points.shape and bool(np.array_equal(other, self.points))

    def checked(self) -> FixedContour:
        """The contour validated as :func:`contour_error`'s ``b``
        (:func:`planner.geometry.check_contour`, counter-clockwise), prepared once.

        Raises
        ------
        ValueError
            As :func:`planner.geometry.check_contour` for a malformed contour.
        """
        if self._checked is None:
            clean = check_contour(self.points, name="b")
            same = clean.shape == self.points.shape and np.array_equal(clean, self.points)
            self._checked = self if same else FixedContour._of_checked(clean)
        return self._checked

    @classmethod
    def _of_checked(cls, clean: np.ndarray) -> FixedContour:
        """One for a contour that ``check_contour`` returned (its own :meth:`checked`)."""
        fixed = cls(clean)
        fixed._checked = fixed
        return fixed

    def subdivided(self, max_edge: float) -> tuple[np.ndarray, np.ndarray, SplitPolygon]:
        """:func:`planner.geometry.subdivide` of the contour, its arc weights and polygon.

        Parameters
        ----------
        max_edge : float
            Longest edge wanted (> 0, finite).

        Returns
        -------
        points : ndarray, shape (M, 2), M >= N
            The same array as ``subdivide(points, max_edge)``, read only; computed
            again only when the number of pieces of some edge changes.
        weights : ndarray, shape (M,)
            :func:`planner.convex.reshaping.arc_weights` of ``points``, read only.
        polygon : SplitPolygon
            Of ``points``, for closest points on them.

        Raises
        ------
        ValueError
            When ``max_edge`` is not a positive finite number.
        """
        key = subdivision_pieces(self._lengths, check_positive("max_edge", max_edge)).tobytes()
        found = self._subdivisions.get(key)
        if found is None:
            fine = subdivide(self.points, max_edge)  # the points themselves, unsplit
            weights = arc_weights(fine)
            for served in (fine, weights):  # served again: a caller's write would stay
                served.setflags(write=False)
            found = (fine, weights, SplitPolygon(fine))
            if len(self._subdivisions) >= self.KEPT:
                self._subdivisions.pop(next(iter(self._subdivisions)))
            self._subdivisions[key] = found
        return found


def _mean_distance(weights: np.ndarray, distances: np.ndarray) -> float:
    """Arc-length weighted mean of a contour's distances to another polygon."""
    return float(np.dot(weights, distances) / weights.sum())


def contour_error(a: Any, b: Any) -> float:
    """Symmetric mean distance between two closed contours, mm.

    Each contour is measured to the other contour's polygon (its edges, not only its
    vertices) at its vertices and at points added on its edges longer than
    :func:`error_spacing` (1/128 of the longer perimeter); each mean is weighted by the
    arc length that every point stands for (half of its two edges), so that it is the
    trapezoid rule of the mean over the contour's length, and a polygon of a few long
    edges gives what its densely sampled copy gives (to the rule's accuracy at that
    spacing). The two means are averaged.

    Parameters
    ----------
    a, b : array_like, shape (N, 2) and (M, 2)
        Closed contours in the same units (mm, palm frame). ``b`` may be a
        :class:`FixedContour` (a loop's target): the same value, with what depends on
        ``b`` alone computed once.

    Returns
    -------
    float
        ``(mean_a d(., b) + mean_b d(., a)) / 2``, in the contours' units; 0 for
        identical polygons.

    Raises
    ------
    ValueError
        When either contour is malformed (see :func:`planner.geometry.check_contour`).
    """
    ca = check_contour(a, name="a")
    if isinstance(b, FixedContour):
        fb = b.checked()
    else:
        fb = FixedContour._of_checked(check_contour(b, name="b"))
    h = error_spacing(ca, fb)
    da = subdivide(ca, h)
    db, wb, _ = fb.subdivided(h)
    return 0.5 * (
        _mean_distance(arc_weights(da), fb.polygon.nearest(da)[0])
        + _mean_distance(wb, SplitPolygon(ca).nearest(db)[0])
    )


def error_reduction(e_initial: float, e_final: float) -> float:
    """Fraction of the contour error removed, ``1 - e_final / e_initial``.

    Parameters
    ----------
    e_initial, e_final : float
        Contour errors before and after, mm (``e_initial > 0``).

    Returns
    -------
    float
        1 when the final contour matches the target, 0 when nothing changed, negative
        when the error grew.

    Raises
    ------
    ValueError
        When ``e_initial`` is not positive, ``e_final`` is negative, or either is not a
        finite number (strings, None and booleans are refused).
    """
    e0 = check_positive("e_initial (mm)", e_initial)  # strings, None, booleans refused
    e1 = check_positive("e_final (mm)", e_final, allow_zero=True)
    return 1.0 - e1 / e0
