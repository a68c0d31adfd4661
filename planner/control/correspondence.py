"""Correspondence between the observed and the target contour (paper III-D).

The controller follows a fixed set of ``M`` feature points: where the rays from the
palm centre at the polar angles ``theta_j = 2 pi j / M`` cross the contour (the
outermost crossing, as the planner's polar association). A feature keeps its ray,
whatever the deformation does along the contour, so its motion between two
observations is defined and the adaptive model can learn from it. The features form a
closed counter-clockwise polygon (angles increase), on which the diminishing-rigidity
arc lengths are measured.

The desired displacement ``e`` that the step aims at comes in two kinds
(:data:`CORRESPONDENCES`, the option ``correspondence`` of the controller):

* ``"closest"`` (default, :func:`closest_point_residuals`): closest points both ways,
  recomputed at every observation as in ICP. The step is then Gauss-Newton on the
  squared closest-point distances, a surrogate of the contour error by which a loop is
  judged (a mean of unsquared distances): it aims at that error, though a step is not
  guaranteed to reduce it;
* ``"polar"`` (:func:`polar_residuals`): feature ``j`` toward the target's crossing of
  the same ray, ``e_j = y_j - x_j``. Where the target has a corner or a concavity away
  from the object's own points (a diamond over a rectangle) the two rays' crossings are
  far apart although the contours are close, and reducing this displacement can leave
  the contour error unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.control.error import FixedContour, SplitPolygon, error_spacing
from planner.convex.reshaping import arc_weights
from planner.geometry import radial_hits


def feature_angles(count: int) -> np.ndarray:
    """Equally spaced polar angles of the feature rays.

    Parameters
    ----------
    count : int
        Number of features ``M >= 8``.

    Returns
    -------
    ndarray, shape (M,)
        ``2 pi j / M``, rad.

    Raises
    ------
    ValueError
        When ``count`` is below 8.
    """
    m = int(count)
    if m < 8:
        raise ValueError(f"the controller needs at least 8 feature rays, received {count!r}")
    return np.arange(m) * (2.0 * np.pi / m)


def polar_features(
    contour: np.ndarray, centre: Any, angles: np.ndarray, previous: np.ndarray | None = None
) -> np.ndarray:
    """Points where the rays from the centre at ``angles`` cross a contour (outermost).

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed counter-clockwise contour, mm.
    centre : array_like, shape (2,)
        Palm centre, mm (the pole of the polar coordinates).
    angles : ndarray, shape (M,)
        Ray directions, rad.
    previous : ndarray, shape (M, 2), optional
        Features of the previous observation, kept where a ray misses the contour (the
        centre outside a strongly deformed contour); without it such a ray raises.

    Returns
    -------
    ndarray, shape (M, 2)
        Feature points, mm.

    Raises
    ------
    ValueError
        When a ray misses the contour and no previous feature can stand in.
    """
    c = np.asarray(centre, dtype=np.float64)
    r = radial_hits(contour, c, angles)
    pts = c + r[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
    miss = ~np.isfinite(r)
    if miss.any():
        if previous is None:
            raise ValueError(
                f"{int(miss.sum())} of {r.size} rays from the palm centre miss the contour: "
                "the centre lies outside the object"
            )
        pts[miss] = previous[miss]
    return pts


CORRESPONDENCES = ("closest", "polar")
"""How the desired displacement ``e`` is formed (:class:`Residuals`):

* ``"polar"``: feature ``j`` moves to the target's crossing of its own ray;
* ``"closest"``: closest points both ways, a Gauss-Newton surrogate of
  :func:`contour_error` (:func:`closest_point_residuals`).
"""


@dataclass(frozen=True)
class Residuals:
    """Desired displacements of points on the feature polygon, for the step's least squares.

    Row ``r`` is the point ``(1 - t_r) x_{a_r} + t_r x_{b_r}`` of the feature polygon,
    which should move by ``displacement[r]``; it stands for the arc length
    ``weights[r]``. Its Jacobian is the same blend of the features' rows
    (:meth:`stack`).

    Attributes
    ----------
    first, second : ndarray of int, shape (R,)
        Feature indices ``a_r`` and ``b_r``.
    t : ndarray, shape (R,)
        Blend in [0, 1].
    displacement : ndarray, shape (R, 2)
        Desired displacement, mm.
    weights : ndarray, shape (R,)
        Arc length each row stands for, mm (they sum to the feature polygon's perimeter).
    """

    first: np.ndarray
    second: np.ndarray
    t: np.ndarray
    displacement: np.ndarray
    weights: np.ndarray

    def stack(self, jacobian: np.ndarray) -> np.ndarray:
        """The rows' Jacobian (2R, 3) from the features' Jacobian (2M, 3).

        Parameters
        ----------
        jacobian : ndarray, shape (2M, 3)
            Rows ``2j`` (x) and ``2j + 1`` (y) of feature ``j``.

        Returns
        -------
        ndarray, shape (2R, 3)
            Rows ``2r`` and ``2r + 1`` of residual point ``r``.
        """
        per = jacobian.reshape(-1, 2, 3)
        t = self.t[:, None, None]
        return ((1.0 - t) * per[self.first] + t * per[self.second]).reshape(-1, 3)


def polar_residuals(features: np.ndarray, goal: np.ndarray) -> Residuals:
    """Each feature toward its ray's target point, weighted by its arc length.

    Parameters
    ----------
    features : ndarray, shape (M, 2)
        Current feature points, mm (:func:`polar_features`).
    goal : ndarray, shape (M, 2)
        The target contour's features on the same rays, mm.

    Returns
    -------
    Residuals
        ``M`` rows, ``e_j = goal_j - x_j``.
    """
    index = np.arange(features.shape[0])
    return Residuals(index, index, np.zeros(index.size), goal - features, arc_weights(features))


def closest_point_residuals(features: np.ndarray, target: np.ndarray) -> Residuals:
    """Closest-point correspondence both ways: a Gauss-Newton surrogate of the contour error.

    :func:`planner.control.contour_error` averages two means: of the distance from each
    point of the contour to the target, and from each point of the target to the
    contour. The residuals are the same two sets of closest-point vectors (the step then
    minimises their weighted squares, not the mean distances themselves):

    * each feature ``x_j`` toward its closest point on the target polygon;
    * each target point ``y_i`` from its closest point on the feature polygon (a blend
      of two neighbouring features), which should move onto it. The target's points
      are its vertices and the points :func:`planner.control.contour_error` adds on its
      long edges (:func:`planner.control.error.error_spacing`), so that a target of a
      few long edges (a 4-vertex diamond) speaks along its edges as in the error.

    Each half weighs its points by arc length, scaled so that each half carries half of
    the feature polygon's perimeter (the two means count equally, as in the error, and
    the step's ridge keeps the meaning it has with :func:`polar_residuals`). The
    correspondences are recomputed at every observation, as in ICP; unlike a fixed ray
    they follow the shape when a target corner or a concavity is not where the
    object's own points are.

    Parameters
    ----------
    features : ndarray, shape (M, 2)
        Current feature points, in order along the contour, mm.
    target : ndarray, shape (N, 2), or FixedContour
        Target contour, mm; a :class:`planner.control.error.FixedContour` of it gives
        the same rows, with what depends on the target alone computed once.

    Returns
    -------
    Residuals
        ``M + N'`` rows, ``N'`` >= ``N`` the target's points.
    """
    x = np.asarray(features, dtype=np.float64)
    fixed = target if isinstance(target, FixedContour) else FixedContour(target)
    y, wy, target_polygon = fixed.subdivided(error_spacing(x, fixed))
    m = x.shape[0]
    wx = arc_weights(x)
    perimeter = float(wx.sum())
    _, to_target, _, _ = target_polygon.nearest(x)
    _, from_target, edge, t = SplitPolygon(x).nearest(y)
    index = np.arange(m)
    return Residuals(
        first=np.concatenate([index, edge]),
        second=np.concatenate([index, (edge + 1) % m]),
        t=np.concatenate([np.zeros(m), t]),
        displacement=np.concatenate([to_target - x, y - from_target]),
        weights=np.concatenate([0.5 * wx, (0.5 * perimeter / float(wy.sum())) * wy]),
    )
