"""Real-life effects of the rendered scenes (issue 13): what a real sponge on a palm shows.

:func:`vision.render_scene` draws them when its :class:`vision.SceneLayout` asks:

- a **scouring layer** (``scouring``): a green pad laminated along one long side of the
  sponge, covering that fraction of its width across the minor axis, with a coarser
  fibre texture: a two-coloured object;
- **strong pores** (``pores``): large dark pores (blobs of about 2 px) on top of the
  sponge's fine texture, up to 60 % darker at strength 1;
- a **specular highlight** (``specular``): a Gaussian spot of the light source's white on
  the sponge, off its centre toward the top left, a tenth of the sponge's size wide;
- a **finger's shadow** (``shadow``): a soft-edged strip one finger wide coming in from
  the right over the palm and a third of the sponge, darkening both by that fraction;
- a **palm colour** (``palm_colour``): e.g. one close to the sponge's, which only depth
  separates.

Each effect is off at 0 (or None), and then the renderer's output is unchanged.
"""

from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

__all__ = [
    "SCOURING_COLOUR",
    "check_strength",
    "finger_shadow",
    "pore_darkening",
    "scouring_weight",
    "specular_weight",
]

#: Colour of the scouring pad, BGR: a dark green.
SCOURING_COLOUR: tuple[int, int, int] = (45, 135, 40)
_SHADOW_BLUR_PX = 2.5


def check_strength(name: str, value: object, *, closed: bool) -> float:
    """An effect's strength or share: a real number in ``[0, 1]`` (``[0, 1)`` if not closed).

    Parameters
    ----------
    name : str
        Name of the parameter, for the message.
    value : object
        The value received.
    closed : bool
        Whether 1 is accepted (a shadow taking all the light, or a scouring layer over
        the whole sponge, would leave nothing of it to see).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        For a value that is not a real number (booleans and strings included), NaN, or
        outside the range.
    """
    real = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )
    x = float(value) if real else math.nan
    if not (0.0 <= x and (x <= 1.0 if closed else x < 1.0)):
        raise ValueError(f"{name} must be in [0, 1{']' if closed else ')'}, received {value!r}")
    return x


def _principal_axes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centroid, major and minor unit axes of a point set (its vertices' covariance)."""
    centre = points.mean(axis=0)
    _, vecs = np.linalg.eigh(np.cov((points - centre).T))
    return centre, vecs[:, 1], vecs[:, 0]


def _pixel_grid(box: tuple[int, int, int, int]) -> tuple[np.ndarray, np.ndarray]:
    x0, y0, x1, y1 = box
    return np.meshgrid(np.arange(x0, x1, dtype=np.float32), np.arange(y0, y1, dtype=np.float32))


def scouring_weight(
    object_px: np.ndarray, box: tuple[int, int, int, int], fraction: float
) -> np.ndarray:
    """Where the scouring layer covers the sponge: 1 on it, 0 off it, a 1-px ramp between.

    Parameters
    ----------
    object_px : ndarray, shape (N, 2)
        The sponge's contour, pixels.
    box : tuple of int
        ``(x0, y0, x1, y1)`` of the pixels to evaluate.
    fraction : float
        Share of the sponge's width across its minor axis that the layer covers,
        ``[0, 1)``.

    Returns
    -------
    ndarray, shape (y1 - y0, x1 - x0), float32

    Raises
    ------
    ValueError
        For a ``fraction`` outside ``[0, 1)`` (:func:`check_strength`).
    """
    fraction = check_strength("fraction", fraction, closed=False)
    centre, _, minor = _principal_axes(object_px)
    proj = (object_px - centre) @ minor
    edge = proj.max() - fraction * (proj.max() - proj.min())
    xs, ys = _pixel_grid(box)
    p = (xs - centre[0]) * minor[0] + (ys - centre[1]) * minor[1]
    return np.clip(p - np.float32(edge) + 0.5, 0.0, 1.0).astype(np.float32)


@lru_cache(maxsize=1)
def _pore_tile(size: int = 256) -> np.ndarray:
    """Large pores, in [0, 1]: blobs where a 2-px smoothed noise dips below -0.8 sd."""
    rng = np.random.default_rng(0x90E)
    noise = cv2.GaussianBlur(rng.standard_normal((size, size)).astype(np.float32), (0, 0), 2.0)
    noise /= noise.std()
    return np.clip(-noise - 0.8, 0.0, 1.0).astype(np.float32)


def pore_darkening(
    box: tuple[int, int, int, int], anchor: np.ndarray, strength: float
) -> np.ndarray:
    """Multiplicative factor of the strong pores over ``box`` (moves with the sponge).

    Parameters
    ----------
    box : tuple of int
        ``(x0, y0, x1, y1)``.
    anchor : ndarray, shape (2,)
        Integer pixel the pore pattern is fixed to (the sponge's mean point).
    strength : float
        0 (no pores) to 1 (pores up to 60 % darker).

    Returns
    -------
    ndarray, shape (y1 - y0, x1 - x0), float32
        In ``[0.4, 1]``.

    Raises
    ------
    ValueError
        For a ``strength`` outside ``[0, 1]`` (:func:`check_strength`).
    """
    strength = check_strength("strength", strength, closed=True)
    x0, y0, x1, y1 = box
    tile = _pore_tile()
    ys = (np.arange(y0, y1) - int(anchor[1]) + 31) % tile.shape[0]
    xs = (np.arange(x0, x1) - int(anchor[0]) + 17) % tile.shape[1]
    return (1.0 - 0.6 * np.float32(strength) * tile[np.ix_(ys, xs)]).astype(np.float32)


def specular_weight(
    object_px: np.ndarray, box: tuple[int, int, int, int], strength: float
) -> np.ndarray:
    """Blend weight of the specular highlight toward white over ``box``.

    Parameters
    ----------
    object_px : ndarray, shape (N, 2)
        The sponge's contour, pixels.
    box : tuple of int
        ``(x0, y0, x1, y1)``.
    strength : float
        Peak weight, ``[0, 1]``.

    Returns
    -------
    ndarray, shape (y1 - y0, x1 - x0), float32
        ``strength * exp(-r^2 / (2 s^2))`` about a point a quarter of the sponge's
        extent up and left of its centre, ``s`` a tenth of its extent.

    Raises
    ------
    ValueError
        For a ``strength`` outside ``[0, 1]`` (:func:`check_strength`).
    """
    strength = check_strength("strength", strength, closed=True)
    centre = object_px.mean(axis=0)
    extent = float(np.ptp(object_px, axis=0).min())
    spot = centre - 0.25 * extent / math.sqrt(2.0)
    sigma = 0.1 * extent
    xs, ys = _pixel_grid(box)
    r2 = (xs - spot[0]) ** 2 + (ys - spot[1]) ** 2
    return (np.float32(strength) * np.exp(-r2 / np.float32(2.0 * sigma * sigma))).astype(np.float32)


def finger_shadow(
    shape: tuple[int, int], object_px: np.ndarray, finger_px: float, strength: float
) -> np.ndarray:
    """Multiplicative darkening of a finger's shadow over the whole frame.

    Parameters
    ----------
    shape : tuple of int
        ``(H, W)`` of the frame.
    object_px : ndarray, shape (N, 2)
        The sponge's contour, pixels.
    finger_px : float
        Width of the finger, pixels.
    strength : float
        Fraction of the light the shadow takes, ``[0, 1)``.

    Returns
    -------
    ndarray, shape (H, W), float32
        1 outside the shadow, ``1 - strength`` inside, blurred edges (2.5 px).

    Raises
    ------
    ValueError
        For a ``strength`` outside ``[0, 1)`` (:func:`check_strength`), or a finger
        width that is not a finite number of pixels > 0.
    """
    strength = check_strength("strength", strength, closed=False)
    if not (
        isinstance(finger_px, (int, float, np.integer, np.floating))
        and math.isfinite(finger_px)
        and finger_px > 0
    ):
        raise ValueError(f"finger_px must be a finite width > 0 (pixels), received {finger_px!r}")
    h, w = shape
    lo, hi = object_px.min(axis=0), object_px.max(axis=0)
    cy = 0.5 * (lo[1] + hi[1]) - 0.15 * (hi[1] - lo[1])
    x_in = hi[0] - (hi[0] - lo[0]) / 3.0
    x_out = hi[0] + 4.0 * finger_px
    mask = np.zeros((h, w), np.float32)
    pts = np.array(
        [
            [x_in, cy - finger_px / 2],
            [x_out, cy - finger_px / 2],
            [x_out, cy + finger_px / 2],
            [x_in, cy + finger_px / 2],
        ]
    )
    cv2.fillPoly(mask, [np.round(pts * 16).astype(np.int32)], 1.0, cv2.LINE_AA, 4)
    cv2.circle(
        mask,
        (int(round(x_in * 16)), int(round(cy * 16))),
        int(round(finger_px * 8)),
        1.0,
        -1,
        cv2.LINE_AA,
        4,
    )
    mask = cv2.GaussianBlur(mask, (0, 0), _SHADOW_BLUR_PX)
    return (1.0 - np.float32(strength) * mask).astype(np.float32)
