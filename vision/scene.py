"""Synthetic RGB-D frames of the experimental setup (paper Fig. 1b), with ground truth.

:func:`render_scene` draws what the Kinect sees above the Barrett hand: a textured,
saturated sponge lying on the grey palm, the three dark fingers, a table with clutter,
and a white card at another depth with the target shape printed on it. The picture goes
through the camera's defects: uneven light (a gradient and vignetting), optical blur,
and Gaussian sensor noise; the depth map has the Kinect's depth-dependent noise, 1 mm
steps and missing readings (NaN). The object and target edges are anti-aliased by exact
area coverage (4 x 4 supersampling), so the ground-truth masks and contours are the true
sub-pixel shapes.

Contours are given in millimetres: the object in the palm frame (image orientation,
origin at ``palm_centre_px`` deprojected to ``object_depth``), the target in its own
frame about its centroid, placed at ``target_centre_px`` on the card at
``target_depth`` and turned by ``target_rotation`` (radians, from +x toward +y).

Deterministic given ``seed``. For speed (the simulated bench renders every control step)
the sensor noise is a window, at a seed-dependent offset, of a fixed bank of Gaussian
samples, and the sponge texture is a fixed tile that moves with the object.
"""

from __future__ import annotations

import colorsys
import math
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np
from scipy.special import ndtri

from planner.contour import check_contour, resample
from vision.camera import KinectCamera
from vision.frame import Frame
from vision.moments import contour_moments, fill_contour

__all__ = [
    "SPONGE_COLOURS",
    "demo_scene",
    "ellipse",
    "random_blob",
    "render_scene",
    "rounded_rectangle",
    "silhouette",
]

#: Saturated sponge colours, BGR.
SPONGE_COLOURS: dict[str, tuple[int, int, int]] = {
    "red": (45, 45, 200),
    "orange": (35, 125, 235),
    "yellow": (40, 200, 225),
    "green": (70, 165, 55),
    "blue": (195, 105, 35),
    "pink": (165, 90, 225),
    "purple": (150, 55, 115),
}
_PALM = (128, 126, 124)
_TABLE = (88, 96, 104)
_FINGER = (58, 58, 62)
_CARD = (222, 226, 226)
_INK = (40, 38, 42)
_FINGER_WIDTH_MM = 23.0
_FINGER_LENGTH_MM = 110.0
_PALM_RADIUS_MM = 70.0
_SUPERSAMPLE = 4

# label values of the depth map
_L_TABLE, _L_PALM, _L_FINGER, _L_CARD, _L_CLUTTER, _L_OBJECT = range(6)


# --------------------------------------------------------------------------- shapes


def ellipse(a: float, b: float, *, angle: float = 0.0, n: int = 256) -> np.ndarray:
    """An ellipse about the origin.

    Parameters
    ----------
    a, b : float
        Semi-axes along the rotated x and y axes (mm or any unit).
    angle : float
        Rotation in radians, from +x toward +y.
    n : int
        Number of points.

    Returns
    -------
    ndarray, shape (n, 2)
        Counter-clockwise contour.
    """
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return _rotate(np.column_stack([a * np.cos(t), b * np.sin(t)]), angle)


def rounded_rectangle(
    width: float, height: float, radius: float, *, angle: float = 0.0, spacing: float = 1.0
) -> np.ndarray:
    """A rectangle with rounded corners about the origin (a kitchen sponge).

    Parameters
    ----------
    width, height : float
        Side lengths along the rotated x and y axes.
    radius : float
        Corner radius, less than half of each side.
    angle : float
        Rotation in radians, from +x toward +y.
    spacing : float
        Distance between consecutive points.

    Returns
    -------
    ndarray, shape (N, 2)
        Counter-clockwise contour.
    """
    if not (0.0 < radius < 0.5 * min(width, height)):
        raise ValueError(f"radius must be in (0, {0.5 * min(width, height)}), received {radius}")
    hx, hy = 0.5 * width - radius, 0.5 * height - radius
    t = np.linspace(0.0, 0.5 * np.pi, 16)
    arcs = []
    for (cx, cy), start in zip([(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)], range(4), strict=True):
        tt = t + start * 0.5 * np.pi
        arcs.append(np.column_stack([cx + radius * np.cos(tt), cy + radius * np.sin(tt)]))
    poly = check_contour(np.concatenate(arcs))
    return _rotate(resample(poly, spacing=spacing), angle)


def random_blob(
    radius: float, *, seed: int = 0, roughness: float = 0.15, harmonics: int = 5, n: int = 256
) -> np.ndarray:
    """A smooth star-shaped blob about the origin (random low Fourier harmonics).

    Parameters
    ----------
    radius : float
        Mean radius.
    seed : int
        Seed of the random harmonics.
    roughness : float
        Relative amplitude of the radius variation (below 0.5 keeps the blob star-shaped).
    harmonics : int
        Highest harmonic used.
    n : int
        Number of points.

    Returns
    -------
    ndarray, shape (n, 2)
        Counter-clockwise contour.
    """
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    k = np.arange(2, harmonics + 1)
    amp = rng.normal(size=(2, k.size)) / k
    amp *= roughness / max(np.abs(amp).sum(), 1e-12)
    r = radius * (1.0 + amp[0] @ np.cos(np.outer(k, t)) + amp[1] @ np.sin(np.outer(k, t)))
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def silhouette(source: str | Path | np.ndarray, size: float, *, angle: float = 0.0) -> np.ndarray:
    """The outer contour of a binary silhouette (e.g. Kimia-99), scaled and centred.

    Parameters
    ----------
    source : str, Path or ndarray
        Path of a binary image (white object on black), or the image itself.
    size : float
        Length of the longer side of the shape's bounding box, in output units (mm).
    angle : float
        Rotation in radians, from +x toward +y, about the centroid.

    Returns
    -------
    ndarray, shape (N, 2)
        Counter-clockwise contour about its centroid, smoothed over the pixel staircase.
    """
    if isinstance(source, (str, Path)):
        path = Path(source)
        image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise ValueError(f"cannot read a silhouette image from {path}")
    else:
        image = np.asarray(source)
        if image.ndim == 3:
            image = image[..., 0]
    mask = (image > 127).astype(np.uint8)
    found, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not found:
        raise ValueError("the silhouette image holds no white object")
    chain = max(found, key=cv2.contourArea)[:, 0, :].astype(np.float64)
    if chain.shape[0] < 8:
        raise ValueError(f"the silhouette is too small ({chain.shape[0]} boundary pixels)")
    # circular smoothing of the pixel chain (sigma 1 pixel) removes the staircase
    k = np.exp(-0.5 * np.arange(-3, 4) ** 2)
    k /= k.sum()
    smooth = sum(w * np.roll(chain, s, axis=0) for s, w in zip(range(-3, 4), k, strict=True))
    c = check_contour(smooth)
    c = c - contour_moments(c).centroid
    extent = float(np.ptp(c, axis=0).max())
    return _rotate(c * (size / extent), angle)


def _rotate(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])


# --------------------------------------------------------------------------- caches


@lru_cache(maxsize=2)
def _noise_bank(n: int) -> np.ndarray:
    return np.random.default_rng(0x5EED).standard_normal(n, dtype=np.float32)


def _noise(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Standard normal samples: a window of the bank at a random offset."""
    n = int(np.prod(shape))
    bank = _noise_bank(max(1 << 22, 2 * n))
    start = int(rng.integers(0, bank.size - n))
    return bank[start : start + n].reshape(shape)


@lru_cache(maxsize=4)
def _noise_bank_int16(n: int, sigma: float) -> np.ndarray:
    return np.rint(sigma * _noise_bank(n)).astype(np.int16)


def _noise_int16(rng: np.random.Generator, shape: tuple[int, ...], sigma: float) -> np.ndarray:
    """Sensor noise in whole grey levels, N(0, sigma^2) rounded, int16."""
    n = int(np.prod(shape))
    bank = _noise_bank_int16(max(1 << 22, 2 * n), float(sigma))
    start = int(rng.integers(0, bank.size - n))
    return bank[start : start + n].reshape(shape)


@lru_cache(maxsize=1)
def _sponge_tile(size: int = 256) -> np.ndarray:
    """Multiplicative sponge texture: pores and a slow variation, mean about 1."""
    rng = np.random.default_rng(0x59)
    fine = cv2.GaussianBlur(rng.standard_normal((size, size)).astype(np.float32), (0, 0), 1.2)
    fine /= fine.std()
    slow = cv2.GaussianBlur(rng.standard_normal((size, size)).astype(np.float32), (0, 0), 8.0)
    slow /= slow.std()
    pores = np.clip(-fine - 1.0, 0.0, 1.0)  # dark where the fine noise dips below -1 sd
    return (1.0 + 0.05 * slow + 0.04 * fine - 0.35 * pores).astype(np.float32)


def _light_field(rng: np.random.Generator, h: int, w: int, strength: float) -> np.ndarray:
    """Uneven light: a gradient in a random direction and vignetting, (H, W, 3) float32.

    The field is smooth, so it is evaluated on a grid 8 times coarser and interpolated.
    """
    hs, ws = max(h // 8, 2), max(w // 8, 2)
    scale = max(h, w)
    y = (np.linspace(0.0, h - 1.0, hs) - 0.5 * (h - 1)) / scale
    x = (np.linspace(0.0, w - 1.0, ws) - 0.5 * (w - 1)) / scale
    direction = rng.uniform(0.0, 2.0 * np.pi)
    gx, gy = x[None, :], y[:, None]
    field = (
        1.0
        + 1.6 * strength * (math.cos(direction) * gx + math.sin(direction) * gy)
        - 0.6 * strength * (gx * gx + gy * gy)
    ).astype(np.float32)
    field = cv2.resize(field, (w, h), interpolation=cv2.INTER_LINEAR)
    return cv2.merge([field, field, field])


# --------------------------------------------------------------------------- drawing


def _coverage(contour_px: np.ndarray, box: tuple[int, int, int, int]) -> np.ndarray:
    """Area fraction of each pixel of ``box`` covered by the polygon, float32."""
    x0, y0, x1, y1 = box
    s = _SUPERSAMPLE
    fine = fill_contour(
        s * (contour_px - np.array([x0, y0], dtype=np.float64)) + 0.5 * (s - 1),
        (s * (y1 - y0), s * (x1 - x0)),
    )
    return cv2.resize(fine.astype(np.float32), (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)


def _box_of(points: np.ndarray, w: int, h: int, pad: int = 2) -> tuple[int, int, int, int] | None:
    x0, y0 = np.floor(points.min(axis=0)).astype(int) - pad
    x1, y1 = np.ceil(points.max(axis=0)).astype(int) + pad + 1
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    if x1 <= x0 or y1 <= y0:
        return None
    return (int(x0), int(y0), int(x1), int(y1))


def _blend(canvas: np.ndarray, box, alpha: np.ndarray, colour: np.ndarray) -> None:
    """Composite ``colour`` over the uint8 canvas inside ``box`` with coverage ``alpha``."""
    x0, y0, x1, y1 = box
    region = canvas[y0:y1, x0:x1].astype(np.float32)
    a = alpha[..., None]
    out = region * (1.0 - a) + a * colour
    canvas[y0:y1, x0:x1] = np.clip(out + 0.5, 0, 255).astype(np.uint8)


def _fixed(points: np.ndarray) -> np.ndarray:
    return np.round(points * 16.0).astype(np.int32).reshape(-1, 1, 2)


def _draw(canvas, labels, points, colour, label, *, closed=True, thickness=-1) -> None:
    pts = _fixed(points)
    if thickness < 0:
        cv2.fillPoly(canvas, [pts], colour, cv2.LINE_AA, 4)
        cv2.fillPoly(labels, [pts], label, cv2.LINE_8, 4)
    else:
        cv2.polylines(canvas, [pts], closed, colour, thickness, cv2.LINE_AA, 4)
        cv2.polylines(labels, [pts], closed, label, thickness, cv2.LINE_8, 4)


def _pole(mask: np.ndarray, box) -> tuple[float, float]:
    """The pixel of a mask farthest from its border (a safe seed)."""
    x0, y0, x1, y1 = box
    sub = np.pad(mask[y0:y1, x0:x1].astype(np.uint8), 1)
    dist = cv2.distanceTransform(sub, cv2.DIST_L2, 5)
    r, c = np.unravel_index(int(np.argmax(dist)), dist.shape)
    return (float(x0 + c - 1), float(y0 + r - 1))


# --------------------------------------------------------------------------- scene


def render_scene(
    object_mm: np.ndarray,
    target_mm: np.ndarray | None = None,
    *,
    camera: KinectCamera | None = None,
    object_depth: float = 600.0,
    palm_depth: float | None = None,
    target_depth: float | None = None,
    palm_centre_px: tuple[float, float] | None = None,
    target_centre_px: tuple[float, float] | None = None,
    target_rotation: float = 0.0,
    target_style: str = "filled",
    colour: str | tuple[int, int, int] = "red",
    seed: int = 0,
    layout_seed: int | None = None,
    noise_sigma: float = 6.0,
    blur: float = 1.0,
    clutter: bool = True,
    light: float = 0.25,
    texture: float = 1.0,
    depth_holes: float = 0.002,
) -> Frame:
    """Render an RGB-D frame of a sponge on the palm and a target card (paper Fig. 1b).

    Parameters
    ----------
    object_mm : array_like, shape (N, 2)
        Object contour in mm, palm frame (x right, y down, origin at the palm centre).
    target_mm : array_like, shape (M, 2), optional
        Target shape in mm, in its own frame (it is centred on its centroid).
    camera : KinectCamera, optional
        Camera model (default Kinect, 640 x 480).
    object_depth : float
        Depth of the sponge's top face, mm.
    palm_depth : float, optional
        Depth of the palm, mm (default 30 mm below the sponge's top face).
    target_depth : float, optional
        Depth of the target card, mm (default 100 mm farther than the object).
    palm_centre_px : tuple of float, optional
        Pixel of the palm centre (default ``(0.4 W, 0.5 H)``).
    target_centre_px : tuple of float, optional
        Pixel where the target's centroid is drawn (default ``(0.82 W, 0.5 H)``).
    target_rotation : float
        Rotation of the drawn target, radians, from +x toward +y.
    target_style : {"filled", "outline"}
        Target printed as a filled dark shape, or as a 3 px dark outline.
    colour : str or tuple of int
        Sponge colour: a key of :data:`SPONGE_COLOURS` or a BGR triple.
    seed : int
        Seed of the sensor noise (colour and depth), and of the layout unless
        ``layout_seed`` is given.
    layout_seed : int, optional
        Seed of the layout: finger spread, clutter and light direction. Keep it fixed
        over a sequence of frames (the control loop) so that only the object and the
        noise change.
    noise_sigma : float
        Standard deviation of the sensor noise, grey levels.
    blur : float
        Standard deviation of the optical blur, pixels (0: none).
    clutter : bool
        Whether to add the fingers and objects on the table.
    light : float
        Strength of the uneven illumination (0: uniform; 0.25: +-25 % across the view).
    texture : float
        Strength of the sponge texture (0: flat colour).
    depth_holes : float
        Fraction of depth pixels without a reading (NaN).

    Returns
    -------
    Frame
        BGR image, depth (mm), seeds, palm centre, and ground-truth masks and contours.
    """
    cam = KinectCamera() if camera is None else camera
    w, h = cam.width, cam.height
    rng = np.random.default_rng([seed, 0])  # sensor noise
    layout = np.random.default_rng([seed if layout_seed is None else layout_seed, 1])
    obj_mm = check_contour(object_mm, name="object_mm")
    if not (math.isfinite(object_depth) and object_depth > 0):
        raise ValueError(f"object_depth must be positive mm, received {object_depth}")
    z_palm = object_depth + 30.0 if palm_depth is None else float(palm_depth)
    z_target = object_depth + 100.0 if target_depth is None else float(target_depth)
    z_table = z_palm + 150.0
    palm_c = (0.4 * w, 0.5 * h) if palm_centre_px is None else tuple(map(float, palm_centre_px))
    sponge = _sponge_colour(colour)
    if target_style not in ("filled", "outline"):
        raise ValueError(f"target_style must be 'filled' or 'outline', received {target_style!r}")

    origin = cam.deproject(np.array([palm_c]), object_depth)[0]
    obj3 = np.column_stack([obj_mm + origin[:2], np.full(len(obj_mm), object_depth)])
    object_px = cam.project(obj3)

    canvas = np.empty((h, w, 3), dtype=np.uint8)
    canvas[:] = _TABLE
    labels = np.zeros((h, w), dtype=np.uint8)
    palm_r = _PALM_RADIUS_MM / cam.mm_per_px(z_palm)
    cv2.circle(
        canvas, _fixed(np.array([palm_c]))[0, 0], int(palm_r * 16), _PALM, -1, cv2.LINE_AA, 4
    )
    cv2.circle(
        labels, _fixed(np.array([palm_c]))[0, 0], int(palm_r * 16), _L_PALM, -1, cv2.LINE_8, 4
    )

    keep_out = [_box_of(object_px, w, h, pad=12)]
    if clutter:
        _draw_fingers(canvas, labels, layout, palm_c, palm_r, cam.mm_per_px(z_palm))

    target_px = None
    if target_mm is not None:
        tgt = check_contour(target_mm, name="target_mm")
        tgt = _rotate(tgt - contour_moments(tgt).centroid, target_rotation)
        tc = (0.82 * w, 0.5 * h) if target_centre_px is None else tuple(target_centre_px)
        t_origin = cam.deproject(np.array([tc]), z_target)[0]
        target_px = cam.project(np.column_stack([tgt + t_origin[:2], np.full(len(tgt), z_target)]))
        lo, hi = target_px.min(axis=0), target_px.max(axis=0)
        pad = 0.15 * float((hi - lo).max()) + 10.0
        card = np.array(
            [
                [lo[0] - pad, lo[1] - pad],
                [hi[0] + pad, lo[1] - pad],
                [hi[0] + pad, hi[1] + pad],
                [lo[0] - pad, hi[1] + pad],
            ]
        )
        _draw(canvas, labels, card, _CARD, _L_CARD)
        keep_out.append(_box_of(card, w, h, pad=6))

    if clutter:
        _draw_clutter(canvas, labels, layout, keep_out, w, h)

    if target_px is not None:
        tbox = _box_of(target_px, w, h)
        if tbox is not None:
            cover = _coverage(target_px, tbox)
            if target_style == "outline":
                inner = _coverage(_offset_polygon(target_px, 3.0), tbox)
                cover = np.clip(cover - inner, 0.0, 1.0)
            _blend(canvas, tbox, cover, np.asarray(_INK, np.float32))

    object_mask = fill_contour(object_px, (h, w))
    obox = _box_of(object_px, w, h)
    if obox is not None:
        x0, y0, x1, y1 = obox
        tile = _sponge_tile()
        anchor = np.round(object_px.mean(axis=0)).astype(int)
        ys = (np.arange(y0, y1) - anchor[1]) % tile.shape[0]
        xs = (np.arange(x0, x1) - anchor[0]) % tile.shape[1]
        tex = 1.0 + np.float32(texture) * (tile[np.ix_(ys, xs)] - 1.0)
        colour_map = tex[..., None] * np.asarray(sponge, np.float32)
        _blend(canvas, obox, _coverage(object_px, obox), colour_map)
        labels[y0:y1, x0:x1][object_mask[y0:y1, x0:x1]] = _L_OBJECT

    rgb = canvas
    if light > 0:
        rgb = cv2.multiply(rgb, _light_field(layout, h, w, light), dtype=cv2.CV_8U)
    if blur > 0:
        rgb = cv2.GaussianBlur(rgb, (0, 0), blur)
    if noise_sigma > 0:
        rgb = cv2.add(rgb, _noise_int16(rng, rgb.shape, noise_sigma), dtype=cv2.CV_8U)

    depth = _depth_map(labels, rng, object_depth, z_palm, z_target, z_table, depth_holes)
    target_mask = None if target_px is None else fill_contour(target_px, (h, w))
    return Frame(
        rgb=rgb,
        depth=depth,
        camera=cam,
        palm_centre_px=palm_c,
        object_seed=_pole(object_mask, obox) if obox is not None and object_mask.any() else None,
        target_seed=(
            _pole(target_mask, tbox) if target_mask is not None and target_mask.any() else None
        ),
        object_mask=object_mask,
        target_mask=target_mask,
        object_px=object_px,
        target_px=target_px,
    )


def demo_scene(seed: int = 0) -> Frame:
    """The demonstration frame: a red kitchen sponge on the palm and a target card.

    Parameters
    ----------
    seed : int
        Seed of the layout and noise.

    Returns
    -------
    Frame
        A 110 x 70 mm rounded sponge at 600 mm, and an elongated blob printed on a card
        150 mm farther, turned by 30 degrees.
    """
    sponge = rounded_rectangle(110.0, 70.0, 14.0, angle=0.3)
    target = random_blob(45.0, seed=3, roughness=0.3) @ np.diag([1.3, 0.8])
    return render_scene(
        sponge,
        target,
        seed=seed,
        object_depth=600.0,
        target_depth=750.0,
        target_rotation=math.radians(30.0),
    )


def _sponge_colour(colour) -> tuple[float, float, float]:
    if isinstance(colour, str):
        if colour not in SPONGE_COLOURS:
            raise ValueError(
                f"unknown colour {colour!r}; use one of {sorted(SPONGE_COLOURS)} or a BGR triple"
            )
        return tuple(float(v) for v in SPONGE_COLOURS[colour])
    c = np.asarray(colour, dtype=np.float64)
    if c.shape != (3,) or np.any(c < 0) or np.any(c > 255):
        raise ValueError(f"colour must be a BGR triple in [0, 255], received {colour!r}")
    return tuple(float(v) for v in c)


def _offset_polygon(points: np.ndarray, distance: float) -> np.ndarray:
    """Move every vertex by ``distance`` along the inward normal (thin outlines)."""
    c = check_contour(points)
    t = np.roll(c, -1, axis=0) - np.roll(c, 1, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    return c + distance * np.column_stack([-t[:, 1], t[:, 0]])


def _draw_fingers(canvas, labels, rng, palm_c, palm_r, mm_per_px) -> None:
    """The three Barrett fingers around the palm: F3 fixed, F1 / F2 at a random spread."""
    width = _FINGER_WIDTH_MM / mm_per_px
    length = _FINGER_LENGTH_MM / mm_per_px
    base = rng.uniform(0.0, 2.0 * np.pi)
    spread = rng.uniform(np.radians(100.0), np.radians(160.0))
    for angle in (base, base + spread, base - spread):
        d = np.array([math.cos(angle), math.sin(angle)])
        n = np.array([-d[1], d[0]])
        start = np.asarray(palm_c) + 0.8 * palm_r * d
        end = start + length * d
        quad = np.array(
            [
                start - 0.5 * width * n,
                end - 0.5 * width * n,
                end + 0.5 * width * n,
                start + 0.5 * width * n,
            ]
        )
        _draw(canvas, labels, quad, _FINGER, _L_FINGER)
        knuckle = start + 0.45 * length * d
        cv2.line(
            canvas,
            tuple(_fixed(knuckle - 0.5 * width * n)[0, 0]),
            tuple(_fixed(knuckle + 0.5 * width * n)[0, 0]),
            (38, 38, 40),
            2,
            cv2.LINE_AA,
            4,
        )


def _draw_clutter(canvas, labels, rng, keep_out, w, h, count: int = 5) -> None:
    """Objects on the table (caps, tools, a cable) away from the object and the card."""
    boxes = [b for b in keep_out if b is not None]

    def free(box) -> bool:
        return all(
            box[2] <= b[0] or box[0] >= b[2] or box[3] <= b[1] or box[1] >= b[3] for b in boxes
        )

    placed = 0
    for _ in range(12 * count):
        if placed == count:
            break
        size = rng.uniform(10.0, 30.0)
        centre = rng.uniform([size, size], [w - size, h - size])
        kind = int(rng.integers(0, 3))
        bgr = colorsys.hsv_to_rgb(rng.uniform(), rng.choice([0.15, 0.8]), rng.uniform(0.3, 0.85))
        colour = tuple(int(255 * v) for v in bgr[::-1])
        if kind == 2:  # a cable: a thick dark curve
            ang = rng.uniform(0.0, 2.0 * np.pi) + rng.uniform(-1.5, 1.5) * np.linspace(0, 1, 24)
            step = 4.0 * size / ang.size
            pts = centre + np.cumsum(step * np.column_stack([np.cos(ang), np.sin(ang)]), axis=0)
            colour, thickness = (30, 30, 32), 5
        else:
            rect = (
                (centre[0], centre[1]),
                (2 * size, 2 * size * rng.uniform(0.3, 1.0)),
                rng.uniform(0.0, 180.0),
            )
            pts = (
                cv2.ellipse2Poly(
                    (int(centre[0]), int(centre[1])),
                    (int(size), int(rect[1][1] / 2)),
                    int(rect[2]),
                    0,
                    360,
                    10,
                ).astype(np.float64)
                if kind == 0
                else cv2.boxPoints(rect).astype(np.float64)
            )
            thickness = -1
        box = _box_of(pts, w, h, pad=4)
        if box is None or not free(box):
            continue
        _draw(canvas, labels, pts, colour, _L_CLUTTER, closed=False, thickness=thickness)
        boxes.append(box)
        placed += 1


def _depth_map(labels, rng, z_object, z_palm, z_target, z_table, holes) -> np.ndarray:
    lut = np.rint(
        np.array([z_table, z_palm, z_palm - 35.0, z_target, z_table - 20.0, z_object])
    ).astype(np.float32)
    depth = lut[labels]
    # Kinect v1 noise sigma_z = 2.85e-3 z^2 (z in metres), taken at the object's depth;
    # readings come in whole millimetres
    sigma = max(round(2.85e-6 * z_object * z_object, 1), 0.1)
    depth += _noise_int16(rng, depth.shape, sigma)
    if holes > 0:
        depth[_noise(rng, depth.shape) > float(ndtri(1.0 - holes))] = np.nan
    return depth
