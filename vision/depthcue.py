"""Depth as a cue of the level set's data term (paper III-B: the object lies above the palm).

A Kinect frame comes with a depth image (mm, registered to the colour image). Where the
colour of the object and of the palm are close, their depths are not: the sponge's top
face is nearer the camera than the palm by its thickness. :class:`DepthCue` models the
depth of each region by a small one-dimensional Gaussian mixture and adds the log ratio
of the two to the colour speed.

Real depth has holes: no reading (0 in a Kinect image, NaN in a :class:`vision.Frame`)
on shiny, transparent, dark or steep surfaces and along object edges. Such a pixel is
*unknown*: its depth term is 0, so colour alone decides there; it is never taken as near
or far, and it never enters a depth model.

Defaults: 2 components per region, a variance floor of 4 mm^2 (2 mm, twice the Kinect's
noise at 0.6 m), a cap of 6 nats on the depth log ratio.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vision.appearance import GaussianMixture

__all__ = [
    "MAX_DEPTH_MM",
    "MIN_DEPTH_MM",
    "DepthCue",
    "behind_seed",
    "check_depth",
    "check_depth_values",
    "known_depth",
]

#: Largest depth accepted, mm: the Kinect v1 reads to about 8 m (a 16-bit PNG could
#: hold 65.5 m, a ``.npy`` anything).
MAX_DEPTH_MM = 10_000.0

#: A depth map whose readings have a median nearer than this, mm, is refused as one in
#: metres: a Kinect reads from about 500 mm, and a depth map in metres reads about 1.
MIN_DEPTH_MM = 100.0


def check_depth_values(
    depth: np.ndarray, name: str = "depth", *, negative_is_hole: bool = True
) -> None:
    """Refuse depth values no sensor gives: infinite, beyond :data:`MAX_DEPTH_MM`, negative.

    The one range rule of every depth input: :func:`check_depth` (detection, tracking,
    task definition), :func:`vision.io.read_depth` and :func:`vision.io.save_frame`.

    Parameters
    ----------
    depth : ndarray
        Depth values, mm (NaN and 0 = no reading).
    name : str
        Name used in error messages.
    negative_is_hole : bool
        Whether a negative depth is taken as no reading (an in-memory map, as
        :func:`check_depth` documents) or refused (a file: read back, it would have
        been a reading; a negative depth became 65531 mm in a 16-bit PNG).

    Raises
    ------
    ValueError
        For infinite values (a NaN, or 0, marks a missing reading), finite depths above
        :data:`MAX_DEPTH_MM`, or negative ones unless ``negative_is_hole``.
    """
    arr = np.asarray(depth)
    if arr.dtype.kind == "f":
        if np.isinf(arr).any():
            raise ValueError(f"{name} holds infinite values (mark a missing reading with NaN or 0)")
        finite = arr[np.isfinite(arr)]
    else:
        finite = arr.ravel()
    if finite.size == 0:
        return
    top, bottom = float(finite.max()), float(finite.min())
    if top > MAX_DEPTH_MM:
        raise ValueError(
            f"{name} holds depths up to {top:.6g} mm, beyond the sensor's range (at most "
            f"{MAX_DEPTH_MM:.0f} mm)"
        )
    if bottom < 0 and not negative_is_hole:
        raise ValueError(
            f"{name} must not be negative (mm, NaN or 0 = no reading), received values "
            f"down to {bottom:.4g} mm"
        )


def _check_not_metres(depth_mm: np.ndarray, name: str) -> None:
    """Refuse readings (finite, > 0) whose median is nearer than :data:`MIN_DEPTH_MM`."""
    readings = depth_mm[np.isfinite(depth_mm) & (depth_mm > 0)]
    if readings.size == 0:
        return
    z = float(np.median(readings))
    if z < MIN_DEPTH_MM:
        raise ValueError(
            f"{name} reads {z:.3g} (median), nearer than {MIN_DEPTH_MM:g} mm (a Kinect reads "
            f"from about 500 mm): depth maps are in mm; is this one in metres?"
        )


def check_depth(depth: np.ndarray, shape: tuple[int, ...], *, name: str = "depth") -> np.ndarray:
    """Validate a depth image and return it with the holes as NaN.

    Parameters
    ----------
    depth : array_like, shape (H, W)
        Depth in mm, registered to the colour image; 0, negative or NaN = no reading.
        Integer (a Kinect's uint16) or float, at most :data:`MAX_DEPTH_MM`; the median
        of the readings must be at least :data:`MIN_DEPTH_MM` (a map in metres is
        refused, not taken for one with no object above the palm).
    shape : tuple of int
        ``(H, W, ...)`` of the colour image.
    name : str
        Name used in error messages.

    Returns
    -------
    ndarray, shape (H, W), float32
        Depth in mm, NaN where there is no reading.

    Raises
    ------
    ValueError
        For another shape, a non-numeric array, infinite values, depths above
        :data:`MAX_DEPTH_MM`, or readings whose median is nearer than
        :data:`MIN_DEPTH_MM` (a depth map in metres).
    """
    arr = np.asarray(depth)
    if not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)):
        raise ValueError(f"{name} must be numeric (mm), received dtype {arr.dtype}")
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[..., 0]
    if arr.shape != tuple(shape[:2]):
        raise ValueError(
            f"{name} must have the colour image's shape {tuple(shape[:2])}, received {arr.shape}"
        )
    check_depth_values(arr, name)
    out = arr.astype(np.float32)
    out[~(out > 0)] = np.nan
    _check_not_metres(out, name)
    return out


def known_depth(depth: np.ndarray) -> np.ndarray:
    """Pixels with a depth reading.

    Parameters
    ----------
    depth : ndarray, shape (H, W)
        Depth from :func:`check_depth` (NaN = no reading).

    Returns
    -------
    ndarray of bool, shape (H, W)
    """
    return np.isfinite(depth)


def behind_seed(
    depth: np.ndarray, seed_xy: tuple[float, float], *, step: float = 12.0, radius: int = 3
) -> np.ndarray:
    """Pixels whose reading lies clearly farther from the camera than the seed's surface.

    The object lies above the palm: what reads more than ``step`` mm deeper than the
    surface under the seed (the median of the readings within ``radius`` px of it) is
    not the object. Pixels without a reading are never marked.

    Parameters
    ----------
    depth : ndarray, shape (H, W)
        Depth from :func:`check_depth`, mm.
    seed_xy : tuple of float
        The seed ``(x, y)``, px.
    step : float
        Least depth step below the object's surface, mm (12 mm: a third of a kitchen
        sponge's thickness, five times the Kinect's noise at 0.6 m).
    radius : int
        Half-size of the window about the seed, px; it grows (up to 8 times) until it
        holds a reading.

    Returns
    -------
    ndarray of bool, shape (H, W)
        All False when there is no reading near the seed.
    """
    d = np.asarray(depth, dtype=np.float32)
    h, w = d.shape
    x, y = int(round(seed_xy[0])), int(round(seed_xy[1]))
    for r in radius * (1 << np.arange(4)):
        patch = d[max(y - r, 0) : y + r + 1, max(x - r, 0) : x + r + 1]
        readings = patch[np.isfinite(patch)]
        if readings.size:
            return np.nan_to_num(d, nan=-np.inf) > float(np.median(readings)) + step
    return np.zeros((h, w), dtype=bool)


@dataclass(frozen=True)
class DepthCue:
    """Depth models of the object and its surroundings.

    Attributes
    ----------
    inside, outside : GaussianMixture
        One-dimensional mixtures of depth, mm.
    cap : float
        The depth log ratio is clipped to ``[-cap, cap]`` nats.
    """

    inside: GaussianMixture
    outside: GaussianMixture
    cap: float = 6.0

    @classmethod
    def fit(
        cls,
        depth: np.ndarray,
        inside: np.ndarray,
        outside: np.ndarray,
        *,
        n_components: int = 2,
        variance_floor: float = 4.0,
        cap: float = 6.0,
    ) -> DepthCue | None:
        """Fit the two depth models on the known pixels of two masks.

        Parameters
        ----------
        depth : ndarray, shape (H, W)
            Depth from :func:`check_depth`, mm.
        inside, outside : ndarray of bool, shape (H, W)
            The object's and the surroundings' pixels.
        n_components : int
            Components per region.
        variance_floor : float
            Added to each variance, mm^2.
        cap : float
            Clip of the log ratio, nats.

        Returns
        -------
        DepthCue or None
            None when either region has fewer than 10 pixels with a reading (no cue).
        """
        known = known_depth(depth)
        d_in = depth[np.asarray(inside, bool) & known]
        d_out = depth[np.asarray(outside, bool) & known]
        if d_in.size < 10 or d_out.size < 10:
            return None
        opts = dict(n_components=n_components, variance_floor=variance_floor)
        return cls(
            GaussianMixture.fit(d_in[:, None], seed=3, **opts),
            GaussianMixture.fit(d_out[:, None], seed=4, **opts),
            float(cap),
        )

    def updated(
        self,
        depth: np.ndarray,
        inside: np.ndarray,
        outside: np.ndarray,
        rate: float,
        *,
        variance_floor: float = 4.0,
    ) -> DepthCue:
        """The models moved a fraction ``rate`` toward a refit on a new frame.

        Parameters
        ----------
        depth : ndarray, shape (H, W)
            The new frame's depth, mm (NaN = no reading).
        inside, outside : ndarray of bool, shape (H, W)
            The object's and the surroundings' pixels.
        rate : float
            In ``[0, 1]``.
        variance_floor : float
            Added to each variance, mm^2.

        Returns
        -------
        DepthCue
            Unchanged where a region has fewer than 10 readings.
        """
        known = known_depth(depth)
        models = []
        for old, mask, seed in ((self.inside, inside, 3), (self.outside, outside, 4)):
            d = depth[np.asarray(mask, bool) & known]
            if d.size < 10:
                models.append(old)
                continue
            fresh = old.refit(d[:, None], seed=seed, variance_floor=variance_floor)
            models.append(old.blend(fresh, rate))
        return DepthCue(models[0], models[1], self.cap)

    def log_ratio(self, depth: np.ndarray) -> np.ndarray:
        """Depth term of the speed: ``log p_in(z) - log p_out(z)``, 0 where unknown.

        Parameters
        ----------
        depth : ndarray, shape (H, W)
            Depth from :func:`check_depth`, mm.

        Returns
        -------
        ndarray, shape (H, W), float32
            Nats, clipped to ``[-cap, cap]``; exactly 0 at the holes.
        """
        d = np.asarray(depth, dtype=np.float32)
        out = np.zeros(d.shape, dtype=np.float32)
        known = known_depth(d)
        z = d[known][:, None]
        ratio = self.inside.log_likelihood(z) - self.outside.log_likelihood(z)
        out[known] = np.clip(ratio, -self.cap, self.cap)
        return out
