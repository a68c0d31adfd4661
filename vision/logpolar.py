"""Log-polar transform about a focal point, for images and point sets (paper III-C, Fig. 5a).

The sampling is OpenCV's ``cv2.warpPolar(..., cv2.WARP_POLAR_LOG)``: the log-polar image
has ``n_theta`` rows (angle) and ``n_rho`` columns (log radius). Sample ``(col, row) =
(rho, i)`` sits at the pixel

    r     = exp(rho * ln(max_radius) / n_rho) - 1
    theta = i * 2 pi / n_theta
    (x, y) = centre + r (cos theta, sin theta)

with ``theta`` measured from +x toward +y in image coordinates (x = column, y = row), so
column 0 is the focal point itself and the last column reaches almost ``max_radius``. An
object around the focal point fills the left of the log-polar image and its contour
separates it from the background on the right. :meth:`LogPolar.pixels_from_logpolar` and
:meth:`LogPolar.logpolar_from_pixels` are exact inverses of each other, so a front found in
the log-polar image maps back to pixels without loss.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["MAX_LOGPOLAR_SAMPLES", "LogPolar"]

TWO_PI = 2.0 * math.pi

#: Most samples ``n_rho * n_theta`` of a log-polar image (a 2048 x 2048 one): the
#: sampling is meant to be coarse, and (100000, 100000) asked OpenCV for 28 GiB.
MAX_LOGPOLAR_SAMPLES = 1 << 22


@dataclass(frozen=True)
class LogPolar:
    """Log-polar sampling of an image about ``centre``.

    Parameters
    ----------
    centre : tuple of float
        Focal point ``(x, y)`` in pixels.
    max_radius : float
        Radius in pixels reached by column ``n_rho`` (greater than 1).
    size : tuple of int
        ``(n_rho, n_theta)``: columns (log radius) and rows (angle) of the log-polar
        image, the ``dsize`` of ``cv2.warpPolar``; ``n_rho >= 2``, ``n_theta >= 3``,
        at most :data:`MAX_LOGPOLAR_SAMPLES` samples in all.
    """

    centre: tuple[float, float]
    max_radius: float
    size: tuple[int, int]

    def __post_init__(self) -> None:
        c = np.asarray(self.centre, dtype=np.float64)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ValueError(f"centre must be a finite (x, y) pair, received {self.centre!r}")
        if not (math.isfinite(self.max_radius) and self.max_radius > 1.0):
            raise ValueError(f"max_radius must be > 1 px, received {self.max_radius!r}")
        n_rho, n_theta = (int(v) for v in self.size)
        if n_rho < 2 or n_theta < 3:
            raise ValueError(f"size must be (n_rho >= 2, n_theta >= 3), received {self.size!r}")
        if n_rho * n_theta > MAX_LOGPOLAR_SAMPLES:
            raise ValueError(
                f"size {self.size!r} asks for {n_rho * n_theta} log-polar samples, more than "
                f"{MAX_LOGPOLAR_SAMPLES} (2048 x 2048): the sampling is meant to be coarse"
            )
        object.__setattr__(self, "centre", (float(c[0]), float(c[1])))
        object.__setattr__(self, "size", (n_rho, n_theta))

    @classmethod
    def covering(
        cls, image_shape: tuple[int, ...], centre: tuple[float, float], size: tuple[int, int]
    ) -> LogPolar:
        """The log-polar sampling about ``centre`` that reaches every pixel of the image.

        Parameters
        ----------
        image_shape : tuple of int
            ``(H, W, ...)`` of the image.
        centre : tuple of float
            Focal point ``(x, y)`` in pixels.
        size : tuple of int
            ``(n_rho, n_theta)``.

        Returns
        -------
        LogPolar
            ``max_radius`` such that the last column, ``n_rho - 1``, lies one pixel
            beyond the farthest corner.
        """
        h, w = int(image_shape[0]), int(image_shape[1])
        cx, cy = float(centre[0]), float(centre[1])
        far = math.hypot(max(cx, w - 1 - cx), max(cy, h - 1 - cy))
        n_rho = int(size[0])
        if n_rho < 2:
            raise ValueError(f"size must be (n_rho >= 2, n_theta >= 3), received {size!r}")
        # radius(n_rho - 1) = max_radius ** ((n_rho - 1) / n_rho) - 1 = far + 1
        return cls(centre=(cx, cy), max_radius=(far + 2.0) ** (n_rho / (n_rho - 1)), size=size)

    @property
    def rho_scale(self) -> float:
        """Columns per unit of ``ln(r + 1)``: ``n_rho / ln(max_radius)``."""
        return self.size[0] / math.log(self.max_radius)

    def radius(self, rho: np.ndarray | float) -> np.ndarray:
        """Pixel radius of a (fractional) log-polar column.

        Parameters
        ----------
        rho : float or ndarray
            Column coordinate.

        Returns
        -------
        ndarray
            ``exp(rho / rho_scale) - 1`` in pixels, same shape as ``rho``.
        """
        return np.expm1(np.asarray(rho, dtype=np.float64) / self.rho_scale)

    def pixels_from_logpolar(self, points: np.ndarray) -> np.ndarray:
        """Log-polar coordinates ``(rho, row)`` to image pixels ``(x, y)``.

        Parameters
        ----------
        points : ndarray, shape (N, 2)
            ``(column, row)`` in the log-polar image (fractional values allowed).

        Returns
        -------
        ndarray, shape (N, 2)
            ``(x, y)`` in pixels.
        """
        p = _check_points(points)
        r = self.radius(p[:, 0])
        theta = p[:, 1] * (TWO_PI / self.size[1])
        return np.column_stack(
            [self.centre[0] + r * np.cos(theta), self.centre[1] + r * np.sin(theta)]
        )

    def logpolar_from_pixels(self, points: np.ndarray) -> np.ndarray:
        """Image pixels ``(x, y)`` to log-polar coordinates ``(rho, row)``.

        Parameters
        ----------
        points : ndarray, shape (N, 2)
            ``(x, y)`` in pixels.

        Returns
        -------
        ndarray, shape (N, 2)
            ``(column, row)`` in the log-polar image, rows in ``[0, n_theta)``.
        """
        p = _check_points(points)
        dx = p[:, 0] - self.centre[0]
        dy = p[:, 1] - self.centre[1]
        rho = self.rho_scale * np.log1p(np.hypot(dx, dy))
        row = np.mod(np.arctan2(dy, dx), TWO_PI) * (self.size[1] / TWO_PI)
        return np.column_stack([rho, np.where(row >= self.size[1], 0.0, row)])

    def warp(self, image: np.ndarray, *, interpolation: int = cv2.INTER_LINEAR) -> np.ndarray:
        """The log-polar image (``cv2.warpPolar`` with ``WARP_POLAR_LOG``).

        Parameters
        ----------
        image : ndarray, shape (H, W) or (H, W, C)
            Input image.
        interpolation : int
            OpenCV interpolation flag.

        Returns
        -------
        ndarray, shape (n_theta, n_rho) or (n_theta, n_rho, C)
            Samples outside the image are 0 (see :meth:`valid_mask`).

        Raises
        ------
        ValueError
            For an empty image or one that is not (H, W) or (H, W, C).
        """
        img = np.asarray(image)
        if img.ndim not in (2, 3) or img.size == 0:
            raise ValueError(
                f"image must be a non-empty (H, W) or (H, W, C) array, received shape {img.shape}"
            )
        flags = interpolation | cv2.WARP_POLAR_LOG | cv2.WARP_FILL_OUTLIERS
        return cv2.warpPolar(img, self.size, self.centre, self.max_radius, flags)

    def valid_mask(self, image_shape: tuple[int, ...]) -> np.ndarray:
        """Which log-polar samples fall inside the image.

        Parameters
        ----------
        image_shape : tuple of int
            ``(H, W, ...)`` of the warped image.

        Returns
        -------
        ndarray of bool, shape (n_theta, n_rho)
            True where the sample's pixel lies within ``[0, W - 1] x [0, H - 1]``.
        """
        n_rho, n_theta = self.size
        r = self.radius(np.arange(n_rho))
        theta = np.arange(n_theta) * (TWO_PI / n_theta)
        x = self.centre[0] + np.cos(theta)[:, None] * r[None, :]
        y = self.centre[1] + np.sin(theta)[:, None] * r[None, :]
        h, w = int(image_shape[0]), int(image_shape[1])
        return (x >= 0.0) & (x <= w - 1.0) & (y >= 0.0) & (y <= h - 1.0)

    def unwarp(
        self,
        logpolar_image: np.ndarray,
        image_shape: tuple[int, ...],
        *,
        box: tuple[int, int, int, int] | None = None,
        interpolation: int = cv2.INTER_NEAREST,
    ) -> np.ndarray:
        """Map a log-polar image back to pixels (the inverse of :meth:`warp`).

        Parameters
        ----------
        logpolar_image : ndarray, shape (n_theta, n_rho) or (n_theta, n_rho, C)
            Image in the log-polar domain (bool is accepted and returned as bool).
        image_shape : tuple of int
            ``(H, W, ...)`` of the Cartesian image.
        box : tuple of int, optional
            ``(x0, y0, x1, y1)``: compute only columns ``x0..x1-1`` and rows ``y0..y1-1``.
        interpolation : int
            ``cv2.INTER_NEAREST`` (default, for masks) or ``cv2.INTER_LINEAR``.

        Returns
        -------
        ndarray, shape (y1 - y0, x1 - x0) or with C channels
            Pixels beyond the last column take the last column's value; rows wrap
            around in angle.
        """
        lp = np.asarray(logpolar_image)
        n_rho, n_theta = self.size
        if lp.shape[:2] != (n_theta, n_rho):
            raise ValueError(
                f"logpolar_image must have shape ({n_theta}, {n_rho}, ...), received {lp.shape}"
            )
        h, w = int(image_shape[0]), int(image_shape[1])
        x0, y0, x1, y1 = (0, 0, w, h) if box is None else (int(v) for v in box)
        is_bool = lp.dtype == bool
        src = lp.astype(np.uint8) if is_bool else lp
        # one wrapped row above and below so that bilinear sampling wraps in angle
        src = np.concatenate([src[-1:], src, src[:1]], axis=0)
        xs = np.arange(x0, x1, dtype=np.float32) - np.float32(self.centre[0])
        ys = np.arange(y0, y1, dtype=np.float32) - np.float32(self.centre[1])
        dx = np.broadcast_to(xs[None, :], (ys.size, xs.size))
        dy = np.broadcast_to(ys[:, None], (ys.size, xs.size))
        mag, ang = cv2.cartToPolar(np.ascontiguousarray(dx), np.ascontiguousarray(dy))
        map_x = np.log1p(mag) * np.float32(self.rho_scale)
        map_y = ang * np.float32(n_theta / TWO_PI) + np.float32(1.0)
        map_x = np.minimum(map_x, np.float32(n_rho - 1))
        out = cv2.remap(src, map_x, map_y, interpolation, borderMode=cv2.BORDER_REPLICATE)
        return out.astype(bool) if is_bool else out


def _check_points(points: np.ndarray) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points must have shape (N, 2), received {p.shape}")
    return p
