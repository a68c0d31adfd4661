"""Image moments of filled contours: area, centroid and main axis (paper III-C, ref. [20]).

The moments of the binary image of a filled contour are those of the polygon itself
(Green's theorem), which ``cv2.moments`` computes exactly from the contour points; the
same function gives the moments of a binary mask. The main axis is the direction of the
largest second central moment, ``theta = atan2(2 mu11, mu20 - mu02) / 2``, an angle in
``(-pi/2, pi/2]`` from +x toward +y in the contour's own coordinates; it is defined only
up to a half turn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from planner.geometry import check_contour

__all__ = ["ShapeMoments", "contour_moments", "fill_contour", "mask_moments"]


@dataclass(frozen=True)
class ShapeMoments:
    """Area, centroid and main axis of a filled shape.

    Attributes
    ----------
    area : float
        Area (``m00``), in squared units of the input.
    centroid : ndarray, shape (2,)
        ``(m10 / m00, m01 / m00)``.
    angle : float
        Main axis in radians, in ``(-pi/2, pi/2]``, measured from +x toward +y.
    major, minor : float
        Standard deviations of the shape along and across the main axis.
    """

    area: float
    centroid: np.ndarray
    angle: float
    major: float
    minor: float

    @property
    def elongation(self) -> float:
        """``major / minor`` (1 for a disc; the main axis is ill-defined near 1)."""
        return self.major / self.minor if self.minor > 0 else math.inf


def _from_cv_moments(m: dict, name: str) -> ShapeMoments:
    if not m["m00"] > 0:
        raise ValueError(f"{name} has zero area, its moments are undefined")
    mu20, mu02, mu11 = m["mu20"] / m["m00"], m["mu02"] / m["m00"], m["mu11"] / m["m00"]
    angle = 0.5 * math.atan2(2.0 * mu11, mu20 - mu02)
    if angle <= -math.pi / 2:
        angle += math.pi
    half_trace = 0.5 * (mu20 + mu02)
    spread = math.hypot(0.5 * (mu20 - mu02), mu11)
    return ShapeMoments(
        area=float(m["m00"]),
        centroid=np.array([m["m10"] / m["m00"], m["m01"] / m["m00"]]),
        angle=angle,
        major=math.sqrt(max(half_trace + spread, 0.0)),
        minor=math.sqrt(max(half_trace - spread, 0.0)),
    )


def contour_moments(contour: np.ndarray) -> ShapeMoments:
    """Moments of a filled contour, from ``cv2.moments`` of the polygon.

    Parameters
    ----------
    contour : array_like, shape (N, 2)
        Closed contour (any units: pixels or mm); the winding does not matter.

    Returns
    -------
    ShapeMoments
        Area, centroid and main axis of the filled polygon, in the contour's units.
    """
    c = check_contour(contour)
    origin = c.mean(axis=0)
    m = cv2.moments((c - origin).astype(np.float32))
    out = _from_cv_moments(m, "contour")
    return ShapeMoments(out.area, out.centroid + origin, out.angle, out.major, out.minor)


def mask_moments(mask: np.ndarray) -> ShapeMoments:
    """Moments of a binary image (``cv2.moments`` with ``binaryImage=True``).

    Parameters
    ----------
    mask : ndarray of bool, shape (H, W)
        Filled shape.

    Returns
    -------
    ShapeMoments
        Area in pixels, centroid ``(x, y)`` in pixels, main axis.
    """
    arr = np.asarray(mask)
    if arr.ndim != 2:
        raise ValueError(f"mask must have shape (H, W), received {arr.shape}")
    return _from_cv_moments(cv2.moments(arr.astype(np.uint8), binaryImage=True), "mask")


def fill_contour(contour: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """Binary image of a filled contour: the pixels whose centre lies inside it.

    Pixel ``(x, y)`` has its centre at integer coordinates; the even-odd crossing rule is
    that of :func:`planner.geometry.contains`, so sub-pixel contours rasterise without
    the half-pixel growth of ``cv2.fillPoly``.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed contour in pixels, ``(x, y) = (column, row)``; may leave the image.
    shape : tuple of int
        ``(H, W, ...)`` of the output.

    Returns
    -------
    ndarray of bool, shape (H, W)
    """
    c = np.asarray(contour, dtype=np.float64)
    if c.ndim != 2 or c.shape[1] != 2 or c.shape[0] < 3 or not np.all(np.isfinite(c)):
        raise ValueError(f"contour must be a finite (N >= 3, 2) array, received {c.shape}")
    h, w = int(shape[0]), int(shape[1])
    out = np.zeros((h, w), dtype=bool)
    # only the columns the contour spans can be inside; to its left the parity is even
    x0 = int(min(max(math.floor(c[:, 0].min()), 0), w))
    x1 = int(min(max(math.ceil(c[:, 0].max()) + 1, 0), w))
    if x1 <= x0:
        return out
    a, b = c, np.roll(c, -1, axis=0)
    lo = np.ceil(np.minimum(a[:, 1], b[:, 1]))
    hi = np.ceil(np.maximum(a[:, 1], b[:, 1]))  # rows k with min <= k < max are crossed
    lo = np.clip(lo, 0, h).astype(np.int64)
    hi = np.clip(hi, 0, h).astype(np.int64)
    counts = hi - lo
    total = int(counts.sum())
    if total == 0:
        return out
    y0, y1 = int(lo.min()), int(hi.max())
    toggles = np.zeros((y1 - y0, x1 - x0 + 1), dtype=np.uint8)
    edge = np.repeat(np.arange(c.shape[0]), counts)
    rows = lo[edge] + (np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts))
    ea, eb = a[edge], b[edge]
    x = ea[:, 0] + (rows - ea[:, 1]) * (eb[:, 0] - ea[:, 0]) / (eb[:, 1] - ea[:, 1])
    cols = np.clip(np.floor(x).astype(np.int64) + 1, x0, x1) - x0
    np.add.at(toggles, (rows - y0, cols), 1)  # counts mod 256 keep their parity
    out[y0:y1, x0:x1] = np.bitwise_xor.accumulate(toggles[:, :-1] & 1, axis=1).view(bool)
    return out
