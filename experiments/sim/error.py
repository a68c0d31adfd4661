"""The contour error of the project: symmetric mean distance between two contours."""

from __future__ import annotations

import math

import numpy as np

from planner.geometry import check_contour, nearest_on_contour

__all__ = ["contour_error", "error_reduction"]


def contour_error(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric mean distance between two closed contours, mm.

    Each contour's points are measured to the other contour's polyline (its closed
    polygon, not only its vertices); the two means are averaged.

    Parameters
    ----------
    a, b : array_like, shape (N, 2) and (M, 2)
        Closed contours, mm.

    Returns
    -------
    float
        ``(mean_i d(a_i, B) + mean_j d(b_j, A)) / 2``, mm; 0 for identical contours.
    """
    ca = check_contour(a, name="a")
    cb = check_contour(b, name="b")
    da = nearest_on_contour(ca, cb)[0]
    db = nearest_on_contour(cb, ca)[0]
    return 0.5 * (float(da.mean()) + float(db.mean()))


def error_reduction(e_initial: float, e_final: float) -> float:
    """Relative error reduction ``1 - e_final / e_initial``.

    Parameters
    ----------
    e_initial, e_final : float
        Contour errors (mm) before and after; ``e_initial`` positive.

    Returns
    -------
    float
        1 for a perfect result, 0 for no change, negative when the error grew.
    """
    if not (math.isfinite(e_initial) and e_initial > 0.0):
        raise ValueError(f"e_initial must be a positive error in mm, received {e_initial}")
    if not (math.isfinite(e_final) and e_final >= 0.0):
        raise ValueError(f"e_final must be a non-negative error in mm, received {e_final}")
    return 1.0 - e_final / e_initial
