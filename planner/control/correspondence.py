"""Correspondence between the observed and the target contour (paper III-D).

The controller follows a fixed set of ``M`` feature points: where the rays from the
palm centre at the polar angles ``theta_j = 2 pi j / M`` cross the contour (the
outermost crossing, as the planner's polar association). The target point of feature
``j`` is the target contour's crossing of the same ray, so the desired displacement is
``e_j = y_j - x_j``, and it stays defined while the shape changes: a feature keeps its
ray, whatever the deformation does along the contour. The features form a closed
counter-clockwise polygon (angles increase), on which the diminishing-rigidity arc
lengths are measured.
"""

from __future__ import annotations

from typing import Any

import numpy as np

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
