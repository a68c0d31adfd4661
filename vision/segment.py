"""Contour detection and tracking by the fast level set in the log-polar domain (paper III-C).

:func:`detect_contour` follows the paper: the image is sampled in log-polar coordinates
about the user's seed at a very low rate, so that the object fills the left of a small
image and its contour runs from top to bottom; the fast level set (:mod:`vision.levelset`)
started from a vertical front finds the object's extent there. The input is cropped to
that extent (with a margin) and the level set runs again on the full-resolution crop,
started from the coarse interior mapped back to pixels. Where that finds no object (or
a region that does not hold the seed), both stages run once more from a second front, at
each ray's strongest contrast across :data:`FRONT_SPAN_PX` pixels instead of between
neighbouring samples: a shape thinner than the far samples (a silhouette printed on a
card, limbs a few pixels across) is found there rather than the card's edge, while a
region the first front finds, a spot under the seed or a logo on a sponge included, is
kept as it is. :func:`track_contour` runs the
same full-resolution level set started from the previous contour, for the control loop.

Both end with a sub-pixel step: along the outward normal of the pixel boundary, the edge
is placed where the colour, projected on the direction that separates the inside and
outside colour models, crosses the midpoint of the local inside and outside means (the
half-way point of a blurred step edge).

Colour statistics are taken on intensity and two opponent channels (linear in the camera's
values), where a saturated sponge and a grey palm differ even when their grey levels
match; the speed is the Fisher discriminant of the inside and outside colour models.

Region models (``region_model``):

- ``"gaussian"`` (the default): the paper's, one Gaussian colour model per region, the
  Fisher speed above, in both stages; tracking re-segments the previous contour's
  neighbourhood. On rendered scenes it is as accurate as the mixture and three to four
  times faster, and the task definition and the experiments rest on it. Given a
  ``depth`` image, detection reads it for one check only: a region whose seed's part is
  enclosed by another colour at an edge all round, with the rest lying behind it (a grey
  sponge on the grey palm, which one Gaussian of both explains better than the table),
  is split and the part returned (:func:`_nested_part`); the colour model is unchanged;
- ``"mixture"``: the same two stages, then the level set runs again, in up to three
  rounds (and a second one at full resolution while the first moves the contour by a
  pixel or more), with the log ratio of colour-and-texture Gaussian mixtures refitted each round
  on the interior and a ring around it (:mod:`vision.appearance`), plus the depth cue
  where a ``depth`` image is given (:mod:`vision.depthcue`; the pixels clearly behind the
  seed's surface are first cut away, holes are unknown). On a crop of more than
  :data:`MIXTURE_REDUCE_PIXELS` pixels the single-Gaussian stage and the rounds before
  the last run on the frame reduced by an integer factor, the last at full resolution;
  the mixture speed is evaluated only where the curve goes
  (:func:`vision.mixture.refine_region`). Tracking keeps the mixtures from
  detection, updated slowly, moves the contour within a band around the previous one
  (after a Lucas-Kanade motion prediction), pulls it toward the previous contour (shape
  prior) and ignores the pixels the caller marks as hidden (:mod:`vision.mixture`).
  Where the coarse stage's colours separate by less than ``min_separation`` (a
  textured scene: the single Gaussians overlap), the mixture model does not give up
  there: it runs, and its result counts as an object when it holds the seed and the
  mixtures of its deep interior and of a ring around it tell held-out pixels apart as
  well as two Gaussians ``min_separation`` standard deviations apart would
  (:func:`vision.mixture.region_evidence`); noise fails that test.

A previous contour given to :func:`track_contour` may touch itself at one-pixel necks,
as ``cv2.findContours`` chains do: it is repaired (:func:`vision.repair.repair_contour`).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.special import ndtr

from planner.geometry import signed_area
from planner.validation import check_flags, check_positive
from vision.appearance import appearance_features, check_region_model, colour_features
from vision.camera import check_pixel
from vision.depthcue import behind_seed, check_depth, known_depth
from vision.levelset import (
    _CROSS,
    LevelSetResult,
    RegionModel,
    discriminant,
    fast_level_set,
    region_models,
)
from vision.logpolar import LogPolar
from vision.mixture import (
    TrackingOptions,
    TrackState,
    check_occluders,
    component_at,
    expand_mask,
    reduce_frame,
    refine_region,
    region_evidence,
    seed_pixel,
    track_region,
)
from vision.moments import fill_contour
from vision.repair import join_components, repair_contour, simple_polygon

__all__ = [
    "DetectionDetails",
    "check_image",
    "colour_features",
    "detect_contour",
    "track_contour",
]


@dataclass(frozen=True)
class DetectionDetails:
    """Intermediate products of :func:`detect_contour` (for figures and diagnostics).

    Attributes
    ----------
    logpolar : LogPolar or None
        The coarse log-polar sampling about the seed (None when tracking).
    logpolar_image : ndarray or None, shape (n_theta, n_rho, 3)
        The coarse log-polar image, BGR uint8.
    coarse : LevelSetResult or None
        The level set in the log-polar domain; ``coarse.lin`` is the found front.
    front_px : ndarray or None, shape (K, 2)
        That front (``Lin``) mapped back to pixels.
    box : tuple of int
        Crop ``(x0, y0, x1, y1)`` in pixels processed at full resolution.
    fine : LevelSetResult
        The level set on the crop (coordinates relative to ``box``).
    pixel_contour : ndarray, shape (M, 2)
        Contour of the level set's interior before the sub-pixel step, pixels.
    """

    logpolar: LogPolar | None
    logpolar_image: np.ndarray | None
    coarse: LevelSetResult | None
    front_px: np.ndarray | None
    box: tuple[int, int, int, int]
    fine: LevelSetResult
    pixel_contour: np.ndarray


# --------------------------------------------------------------------------- input


def check_image(image: np.ndarray, *, name: str = "image") -> np.ndarray:
    """Validate a camera image and return it as BGR uint8.

    Parameters
    ----------
    image : array_like, shape (H, W, 3), (H, W, 1) or (H, W)
        BGR colour or grey image, uint8; grey images are expanded to three equal
        channels (the level set then separates by brightness only).
    name : str
        Name used in error messages.

    Returns
    -------
    ndarray, shape (H, W, 3), uint8, C-contiguous

    Raises
    ------
    ValueError
        For another dtype, another number of channels, or fewer than 3 x 3 pixels.
    """
    arr = np.asarray(image)
    if arr.dtype != np.uint8:
        raise ValueError(f"{name} must be uint8 (8-bit BGR), received dtype {arr.dtype}")
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[:, :, 0]
    if arr.ndim == 2:
        if min(arr.shape) < 3:
            raise ValueError(f"{name} must be at least 3 x 3 pixels, received {arr.shape}")
        return cv2.cvtColor(np.ascontiguousarray(arr), cv2.COLOR_GRAY2BGR)
    if arr.ndim != 3 or arr.shape[2] != 3:
        raise ValueError(
            f"{name} must have shape (H, W, 3) (BGR) or (H, W) (grey), received {arr.shape}"
        )
    if min(arr.shape[:2]) < 3:
        raise ValueError(f"{name} must be at least 3 x 3 pixels, received {arr.shape[:2]}")
    return np.ascontiguousarray(arr)


def _check_seed(seed_xy, shape: tuple[int, ...]) -> tuple[float, float]:
    seed = check_pixel(seed_xy, "seed_xy")
    h, w = shape[:2]
    if not (0.0 <= seed[0] <= w - 1 and 0.0 <= seed[1] <= h - 1):
        raise ValueError(
            f"seed_xy ({seed[0]:g}, {seed[1]:g}) lies outside the image (x in [0, {w - 1}], "
            f"y in [0, {h - 1}])"
        )
    return float(seed[0]), float(seed[1])


# --------------------------------------------------------------------------- detection


def detect_contour(
    image: np.ndarray,
    seed_xy: tuple[float, float],
    *,
    coarse_size: tuple[int, int] = (64, 64),
    margin: float = 0.15,
    min_separation: float = 2.0,
    subpixel: bool = True,
    return_details: bool = False,
    region_model: str = "gaussian",
    depth: np.ndarray | None = None,
    state: TrackState | None = None,
    outline: bool = False,
) -> np.ndarray | tuple[np.ndarray, DetectionDetails]:
    """Find the contour of the object under a seed point (paper III-C, Fig. 5a).

    Parameters
    ----------
    image : ndarray, shape (H, W, 3) or (H, W), uint8
        BGR (or grey) camera image.
    seed_xy : tuple of float
        A pixel ``(x, y)`` on the object, the focal point of the log-polar transform.
    coarse_size : tuple of int
        ``(n_rho, n_theta)`` of the coarse log-polar image.
    margin : float
        Margin added around the coarse extent (the outer edges of the coarse interior's
        samples) before cropping, as a fraction of its size, plus 2 px; the crop grows
        on its own if the full-resolution level set reaches its edge.
    min_separation : float
        Least distance between the inside and outside mean colours, in pooled standard
        deviations, for an object to count as found (the coarse stage; with the
        single-Gaussian model the full-resolution stage too). With the mixture model, a
        coarse stage below it is not the end: the mixture's result counts as found when
        it holds the seed and its held-out balanced accuracy
        (:func:`vision.mixture.region_evidence`) reaches
        ``Phi(min_separation / 2)``, what two Gaussians of equal spread that far apart
        give (0.84 for 2): a textured object whose mean colour is its surroundings'.
    subpixel : bool
        Whether to refine the pixel boundary to sub-pixel edges.
    return_details : bool
        Whether to return :class:`DetectionDetails` as well.
    region_model : {"gaussian", "mixture"}
        The paper's single Gaussian per region (default: on rendered scenes it is as
        accurate and three to four times faster, and the task definition and the
        experiments rest on it) or the mixture of colour and texture, for real
        photographs, multi-coloured objects and depth (see the module docstring).
    depth : ndarray, shape (H, W), optional
        Depth registered to the image, mm; 0 or NaN = no reading (unknown). The
        mixture model's depth cue. With the single Gaussian (whose colour model stays
        the paper's) it is read only where the region found holds an object on a
        support, a grey sponge on the grey palm: the seed's part, enclosed by another
        colour at an edge all round, is taken for the object when the rest lies behind
        it. Without depth that region is returned whole (a label printed on a sponge
        looks the same in colour).
    state : vision.mixture.TrackState, optional
        Filled with the mixture model's appearance (and depth) models, for
        :func:`track_contour` to start from. Mixture model only.
    outline : bool
        Single-Gaussian model: the shape is drawn as a closed line (a target printed as
        an outline, the paper's setup) and the seed lies inside it. A closed ring of
        background-coloured pixels around the seed inside the region found then bounds
        the shape (see :func:`_enclosed_part`); without it, a logo drawn on a sponge
        does not cut the sponge. A filled shape is found as without it.

    Returns
    -------
    contour : ndarray, shape (N, 2)
        Closed contour in pixels ``(x, y)``, counter-clockwise (positive shoelace area
        on ``(x, y)``), first point not repeated.
    details : DetectionDetails
        Only when ``return_details`` is True.

    Raises
    ------
    ValueError
        For a malformed image, a seed outside it or an option out of range; when no
        object separates from its surroundings at the seed, or the region found reaches
        all four borders of the image (it is the scene, with no surroundings to tell it
        from); and (single-Gaussian model)
        when the region found does not hold the seed or the seed lies on a structure of
        the background's colour spanning :data:`SEED_STRUCTURE_SHARE` or more of it (a
        shape too thin for the coarse stage, whose surroundings were found instead).
        These are raised when both fronts (see the module docstring) failed, with
        the first one's message.
    """
    img = check_image(image)
    seed = _check_seed(seed_xy, img.shape)
    mixture = check_region_model(region_model) == "mixture"
    _check_options(margin=margin, min_separation=min_separation)
    coarse_size = _check_coarse_size(coarse_size)
    _check_state(state)
    _check_mixture_only(mixture, state=state)
    check_flags(outline=outline, subpixel=subpixel, return_details=return_details)
    if outline and mixture:
        raise ValueError("outline=True is for region_model='gaussian' (a target printed as a line)")
    if outline and depth is not None:
        raise ValueError(
            "outline=True takes no depth: a target printed on a card is found by colour "
            "(depth is read for an object on a support)"
        )
    depth_mm = None if depth is None else check_depth(depth, img.shape)
    h, w = img.shape[:2]
    lp = LogPolar.covering(img.shape, seed, coarse_size)
    n_rho, n_theta = lp.size
    lp_img = lp.warp(img)
    valid = lp.valid_mask(img.shape)
    lp_feats = colour_features(lp_img)
    stages = (img, seed, lp, lp_feats, valid, min_separation, margin, mixture, depth_mm, state)
    try:
        coarse, box, fine, contour, pixel = _detect_from(
            _front_column(lp, lp_feats, valid), *stages, outline=outline, subpixel=subpixel
        )
    except ValueError as first:
        # a shape thinner than the coarse samples near the seed: its edge blurs over
        # several columns there, while far out one column spans a whole edge (a card's);
        # start again from each ray's strongest contrast across a fixed pixel span
        column = _front_column(lp, lp_feats, valid, span_px=FRONT_SPAN_PX)
        try:
            coarse, box, fine, contour, pixel = _detect_from(
                column, *stages, outline=outline, subpixel=subpixel
            )
            # a rescue for a thin shape in the scene: one along the border is the scene
            if reaches_border(contour, img.shape):
                raise ValueError("the second front's region reaches the image border")
        except ValueError:
            raise first from None
    if not return_details:
        return contour
    front_px = lp.pixels_from_logpolar(coarse.lin.astype(np.float64))
    return contour, DetectionDetails(lp, lp_img, coarse, front_px, box, fine, pixel)


def track_contour(
    image: np.ndarray,
    previous: np.ndarray,
    *,
    margin: float = 12.0,
    min_separation: float = 2.0,
    subpixel: bool = True,
    return_details: bool = False,
    region_model: str = "gaussian",
    depth: np.ndarray | None = None,
    occluders=None,
    state: TrackState | None = None,
    band: float | None = None,
    shape_weight: float = 3.0,
    update_rate: float = 0.1,
    predict_motion: bool = True,
) -> np.ndarray | tuple[np.ndarray, DetectionDetails]:
    """Follow an object's contour from the previous frame (shape-control loop).

    Parameters
    ----------
    image : ndarray, shape (H, W, 3) or (H, W), uint8
        The new BGR (or grey) frame.
    previous : array_like, shape (M, 2) or (M, 1, 2)
        The contour in the previous frame, pixels; a ``cv2.findContours`` chain (int32,
        self-contact at one-pixel necks) is repaired, not refused.
    margin : float
        Single-Gaussian model: pixels added around the previous contour's bounding box;
        the crop grows on its own when the object leaves it. A region whose area grew
        or shrank by more than :data:`TRACK_AREA_FACTOR` is reported lost (the fresh
        colour models of each frame otherwise take what replaced a vanished object, the
        palm, or shrink to a speck).
    min_separation : float
        Single-Gaussian model: least distance between the inside and outside mean
        colours, in pooled standard deviations, for the object to count as still there.
    subpixel : bool
        Whether to refine the pixel boundary to sub-pixel edges.
    return_details : bool
        Whether to return :class:`DetectionDetails` as well.
    region_model : {"gaussian", "mixture"}
        The paper's re-segmentation with one Gaussian per region (default) or the
        tracking of :mod:`vision.mixture`, which keeps the object on real video and
        under occluding fingers. The options below are the mixture model's
        (``depth``, ``occluders`` and ``state`` are refused with the other).
    depth : ndarray, shape (H, W), optional
        Depth registered to the image, mm; 0 or NaN = no reading (unknown).
    occluders : ndarray of bool (H, W) or array_like (K, 3), optional
        Pixels the caller knows are hidden (the fingertips), as a mask or as discs
        ``(x, y, radius)`` in pixels: they carry no data, the shape prior holds the
        contour there, and they never enter the models.
    state : vision.mixture.TrackState, optional
        The appearance models kept between frames (from :func:`detect_contour`'s
        ``state``, or fitted on the first call); updated in place. Without it, each call
        fits fresh models on the previous contour.
    band : float, optional
        Most the contour moves per frame, px (default 15 % of the square root of the
        previous area, at least 4 px), around the previous contour moved by the motion
        prediction.
    shape_weight : float
        Shape prior: the evidence, in nats, a pixel at the band's edge needs to change
        sides.
    update_rate : float
        Fraction of the way the appearance models move toward each new frame, [0, 1].
    predict_motion : bool
        Whether to move the previous contour by the median Lucas-Kanade flow of the
        corners inside it before the band is placed. The flow needs the previous frame,
        which only a ``state`` keeps: without one there is no prediction, and an object
        that moved farther than ``band`` is cut at the band (pass a :class:`TrackState`
        from frame to frame).

        These four are the mixture model's (:class:`vision.mixture.TrackingOptions`);
        they are checked with either model, and ``band`` given with the single Gaussian
        is refused rather than ignored.

    Returns
    -------
    contour : ndarray, shape (N, 2)
        Closed counter-clockwise contour in pixels.
    details : DetectionDetails
        Only when ``return_details`` is True.

    Raises
    ------
    ValueError
        For a malformed image, contour, depth, occluders or option, a contour outside
        the image, or when the object is lost. A contour that reaches the image's border
        is returned along it (an animal at the frame's edge on video); the shape-control
        loop's :class:`vision.observer.ContourObserver` refuses it (the sponge left the
        view).
    """
    img = check_image(image)
    prev = repair_contour(previous, name="previous")
    mixture = check_region_model(region_model) == "mixture"
    _check_options(margin=margin, min_separation=min_separation)
    _check_state(state)
    _check_mixture_only(mixture, depth=depth, occluders=occluders, state=state, band=band)
    check_flags(subpixel=subpixel, return_details=return_details, predict_motion=predict_motion)
    options = TrackingOptions(  # checked with either model, used by the mixture's
        band=band, shape_weight=shape_weight, update_rate=update_rate, predict_motion=predict_motion
    )
    occluders = check_occluders(occluders, img.shape)
    h, w = img.shape[:2]
    x0, y0 = prev.min(axis=0) - margin
    x1, y1 = prev.max(axis=0) + margin + 1
    if x1 < 0 or y1 < 0 or x0 > w - 1 or y0 > h - 1:
        raise ValueError(f"previous contour lies outside the {w} x {h} image")
    if mixture:
        depth_mm = None if depth is None else check_depth(depth, img.shape)
        prev_mask = fill_contour(prev, (h, w))
        if not prev_mask.any():
            raise ValueError("previous contour covers no pixel of the image")
        inside, box, feats, fine = track_region(
            img,
            prev_mask,
            TrackState() if state is None else state,
            options,
            depth=depth_mm,
            occluders=occluders,
        )
        # strips wider than twice the sub-pixel step's reach (3 px): it cannot cross them
        mask = join_components(inside, width=7)
        if mask.sum() < 0.1 * prev_mask.sum():
            raise ValueError("the tracked object was lost: the level set all but vanished")
    else:
        box = _clip_box((x0, y0, x1, y1), w, h)
        initial = fill_contour(prev - np.array(box[:2], dtype=np.float64), _box_shape(box))
        if not initial.any():
            raise ValueError("previous contour covers no pixel of the image")
        fine, grown, feats = _fine_level_set(img, initial, box)
        offset = np.array(grown[:2], dtype=np.float64)
        before = fill_contour(prev - offset, _box_shape(grown))
        mask = _select_overlap(fine.inside, before)
        if fine.separation < min_separation:
            raise ValueError(
                f"the tracked object was lost: its colour no longer separates from the "
                f"background (separation {fine.separation:.2f})"
            )
        _check_tracked_area(mask, before)
        box = grown
    if not mask.any():
        raise ValueError("the tracked object was lost: the level set vanished")
    contour, pixel = _contour_from_mask(feats, mask, box, fine, subpixel, img.shape)
    if not return_details:
        return contour
    return contour, DetectionDetails(None, None, None, None, box, fine, pixel)


#: Most factor by which the single-Gaussian tracker's region may grow or shrink in one
#: frame (:func:`_check_tracked_area`).
TRACK_AREA_FACTOR = 1.5


def _check_tracked_area(mask, before) -> None:
    """Raise when the single-Gaussian tracker's region grew or shrank by more than
    :data:`TRACK_AREA_FACTOR` from the previous interior ``before``. The
    re-segmentation fits fresh colour models every frame, so when the object goes (taken
    away, or a grey frame that hides its colour) it takes what replaces it, the palm
    (1.85 times the sponge's area), or shrinks to a speck. An object pushed by the
    fingers changes its area by a few per cent a frame; on three DAVIS sequences the
    animals' true areas change by 0.92-1.07 times a frame, and this tracker's regions by
    0.75-1.35 where it follows them."""
    area, was = float(np.count_nonzero(mask)), float(np.count_nonzero(before))
    if was > 0 and not was / TRACK_AREA_FACTOR <= area <= was * TRACK_AREA_FACTOR:
        raise ValueError(
            f"the tracked object was lost: the region found has {area / was:.2f} times "
            f"the previous area (outside 1/{TRACK_AREA_FACTOR:g} to {TRACK_AREA_FACTOR:g}: "
            f"the object went and the background took its place, or it vanished)"
        )


#: A background-coloured structure under the seed that spans at least this share of the
#: found region's extent is a shape of its own, not a spot on the region (see
#: :func:`_check_seed_colour`).
SEED_STRUCTURE_SHARE = 0.2


def _background_side(feats, fine: LevelSetResult) -> np.ndarray | None:
    """Pixels of the crop whose colour lies on the background's side of the midpoint
    between the two final colour models (None without models)."""
    inside, outside = fine.inside_model, fine.outside_model
    if inside is None or outside is None:
        return None
    projection, direction = _fisher_projection(feats, inside, outside)
    return projection < direction @ (0.5 * (inside.mean + outside.mean)).astype(np.float32)


def _check_holds_seed(mask: np.ndarray, local: tuple[float, float], seed) -> None:
    """Raise unless the region (crop coordinates; ``local`` is the seed there) holds a
    pixel of the seed's 3 x 3: one that does not surrounds what the seed is on (the card
    around a printed shape the level set left out) or lies beside it."""
    x, y = seed_pixel(local, mask.shape)
    if not mask[max(y - 1, 0) : y + 2, max(x - 1, 0) : x + 2].any():
        raise ValueError(
            f"no object found at the seed ({seed[0]:g}, {seed[1]:g}): the region found "
            f"does not hold the seed (is the object too thin for the coarse stage, or the "
            f"seed on a small patch unlike the region around it?)"
        )


#: Squared Mahalanobis distance beyond which a pixel's colour is unlike a region's
#: Gaussian: the 99.9 % point of chi-square with 3 degrees of freedom (the features).
UNLIKE_CHI2 = 16.27


def _unlike(feats: np.ndarray, model: RegionModel) -> np.ndarray:
    """Pixels of ``feats`` (h, w, 3) unlike the Gaussian ``model``: squared Mahalanobis
    distance above :data:`UNLIKE_CHI2`."""
    chol = np.linalg.cholesky(np.linalg.inv(model.cov))  # inv(cov) = L L^T
    whiten = np.hstack([chol.T, -(chol.T @ model.mean)[:, None]]).astype(np.float32)
    z = cv2.transform(np.ascontiguousarray(feats, dtype=np.float32), whiten)
    return (z * z).sum(axis=2) > UNLIKE_CHI2


def _extent(mask: np.ndarray) -> int:
    """A non-empty mask's larger bounding-box side, px."""
    _, _, w, h = cv2.boundingRect(mask.astype(np.uint8))
    return max(w, h)


def _check_seed_colour(dark, mask, box, seed, *, feats=None, model=None) -> None:
    """Raise when the seed lies on a structure unlike the region found that is a shape
    of its own: the region holds the seed but is what surrounds the object the seed is
    on (a shape too small or thin for the coarse stage, on a card or a palm).

    ``dark`` marks the crop's pixels on the background's side (:func:`_background_side`)
    and ``mask`` the region; with the crop's ``feats`` and the region's Gaussian
    ``model``, the pixels unlike that Gaussian count too (:func:`_unlike`: a purple
    shape on a grey palm lies on the palm's side of the two models, yet is no palm).
    The seed's structure is the 8-connected part of those pixels within the region that
    holds the seed (or the largest one in its 3 x 3 pixels); a spot (a pore, a stain, a
    printed dot: under :data:`SEED_STRUCTURE_SHARE` of the region's extent) is part of
    the region and passes.
    """
    if dark is None:
        return
    x, y = seed_pixel((round(seed[0]) - box[0], round(seed[1]) - box[1]), mask.shape)
    rows = slice(max(y - 1, 0), y + 2)
    cols = slice(max(x - 1, 0), x + 2)
    near = dark & mask
    if model is not None and feats is not None and mask[rows, cols].any():
        if _unlike(feats[rows, cols], model)[mask[rows, cols]].mean() > 0.5:
            near = near | (_unlike(feats, model) & mask)  # the seed is unlike the region
    patch = near[rows, cols]
    if patch.mean() <= 0.5:  # the seed's own pixels mostly look like the region
        return
    n, labels, stats, _ = cv2.connectedComponentsWithStats(near.astype(np.uint8), connectivity=8)
    under = labels[rows, cols]
    label = np.bincount(under[under > 0]).argmax()
    extent = max(stats[label, cv2.CC_STAT_WIDTH], stats[label, cv2.CC_STAT_HEIGHT])
    region = _extent(mask)
    if extent >= SEED_STRUCTURE_SHARE * region:
        raise ValueError(
            f"no object found at the seed ({seed[0]:g}, {seed[1]:g}): the seed lies on a "
            f"structure of the background's colour or unlike the region, {extent} px "
            f"across, inside the region found ({region} px across), which does not look "
            f"like it; is the object too small or thin for the coarse stage?"
        )


def _check_mixture_only(mixture: bool, **options) -> None:
    """The paper's single-Gaussian model takes no depth, occluders or state: refuse them
    rather than ignore them."""
    given = [name for name, value in options.items() if value is not None]
    if given and not mixture:
        verb = "needs" if len(given) == 1 else "need"
        why = {
            "depth": "tracks by colour only (only detect_contour reads depth with it, to "
            "check an object on a support)",
            "occluders": "has no way to leave the fingertips' discs out of its regions",
            "band": "moves the contour without a motion band",
            "state": "fits fresh colour models on every frame and keeps none",
        }
        raise ValueError(
            f"{', '.join(given)} {verb} region_model='mixture' (the paper's single-Gaussian "
            f"model " + "; it ".join(why[name] for name in given) + ")"
        )


def _check_options(*, margin: float, min_separation: float) -> None:
    """``margin`` finite and >= 0 (px or a fraction), ``min_separation`` finite and > 0
    (0 would take any region, a uniform image's included, as an object)."""
    check_positive("margin", margin, allow_zero=True)
    check_positive("min_separation", min_separation)


def _check_coarse_size(size) -> tuple[int, int]:
    """``(n_rho, n_theta)`` as two integers, at least (2, 3)."""
    try:
        n_rho, n_theta = size
        ok = not isinstance(size, (str, bytes)) and all(  # "64" would unpack to (6, 4)
            isinstance(v, numbers.Real) and not isinstance(v, bool) and float(v) == int(v)
            for v in (n_rho, n_theta)
        )
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok or int(n_rho) < 2 or int(n_theta) < 3:
        raise ValueError(
            f"coarse_size must be two integers (n_rho >= 2, n_theta >= 3), received {size!r}"
        )
    return (int(n_rho), int(n_theta))


def _check_state(state) -> None:
    if state is not None and not isinstance(state, TrackState):
        raise ValueError(
            f"state must be a vision.mixture.TrackState, received {type(state).__name__}"
        )


#: The mixture model's first stages run on a crop reduced to at most about this many
#: pixels (an integer factor ``ceil(sqrt(pixels / MIXTURE_REDUCE_PIXELS))``).
MIXTURE_REDUCE_PIXELS = 40_000


def _detect_mixture(img, initial, box, seed, depth_mm, state, evidence=None):
    """The mixture model's detection from the coarse stage's interior ``initial`` (crop
    ``box``): the paper's single-Gaussian level set, then :func:`refine_region`.

    A crop of more than :data:`MIXTURE_REDUCE_PIXELS` pixels is reduced by the least
    integer factor that brings it to that size for the single-Gaussian level set and
    the refinement rounds before the last (the stages that move the contour far); the
    last round runs at full resolution.

    ``evidence``: None, or ``(min_separation, separation)`` when the coarse stage's
    colours separated by less than ``min_separation``; the result must then hold the
    seed and reach the held-out accuracy ``Phi(min_separation / 2)``
    (:func:`region_evidence`, guard of the level set's reach on the reduced frame,
    ``2 factor + 1`` px).
    """
    h, w = img.shape[:2]
    area = (box[2] - box[0]) * (box[3] - box[1])
    factor = max(1, math.ceil(math.sqrt(area / MIXTURE_REDUCE_PIXELS))) if min(h, w) >= 32 else 1
    full = np.zeros((h, w), dtype=bool)
    full[box[1] : box[3], box[0] : box[2]] = initial
    small = None  # the reduced frame, shared with the refinement's reduced rounds
    if factor > 1:
        small, start, small_seed, _ = reduce_frame(img, full, seed, None, factor)
        sbox = _clip_box([v / factor for v in box], small.shape[1], small.shape[0])
        fine, sbox, _ = _fine_level_set(small, start[sbox[1] : sbox[3], sbox[0] : sbox[2]], sbox)
        found = component_at(
            fine.inside, (small_seed[0] - sbox[0], small_seed[1] - sbox[1]), connectivity=8
        )
        full = expand_mask(found, sbox, small.shape[:2], factor, (h, w)) if found.any() else found
    else:
        fine, box, _ = _fine_level_set(img, initial, box)
        found = component_at(fine.inside, (seed[0] - box[0], seed[1] - box[1]), connectivity=8)
        full = np.zeros((h, w), dtype=bool)
        full[box[1] : box[3], box[0] : box[2]] = found
    if not full.any():
        raise ValueError(
            f"no object found at the seed ({seed[0]:g}, {seed[1]:g}): the single-Gaussian "
            f"level set lost it"
        )
    if depth_mm is not None:
        cut = full & ~behind_seed(depth_mm, seed)
        part = component_at(cut, seed, connectivity=8)
        full = part if part.any() else full
    inside, box, feats, fine, found = refine_region(
        img,
        full,
        seed,
        depth=depth_mm,
        factor=factor,
        reduced_image=small,
        keep_frame=state is not None,
    )
    if evidence is not None:
        _check_mixture_evidence(img, inside, box, feats, seed, factor, *evidence)
    if state is not None:
        state.appearance, state.depth = found.appearance, found.depth
        state.previous_grey, state.frames = found.previous_grey, 0
    return inside, box, feats, fine


def _check_mixture_evidence(img, inside, box, colour, seed, factor, least, separation):
    """Raise unless the mixture's region (crop ``box``) holds the seed and reaches the
    held-out accuracy ``Phi(least / 2)`` (:func:`region_evidence`; guard ``2 factor +
    1`` px, the level set's reach on the reduced frame)."""
    weak = (
        f"no object found around the seed: inside and outside colours differ by "
        f"{separation:.2f} pooled standard deviations (< {least})"
    )
    sx, sy = seed_pixel((round(seed[0]) - box[0], round(seed[1]) - box[1]), inside.shape)
    if not inside[sy, sx]:  # what the level set holds is not what the user pointed at
        raise ValueError(f"{weak} and the mixture's region left the seed")
    crop = img[box[1] : box[3], box[0] : box[2]]
    accuracy = region_evidence(
        appearance_features(crop, colour=colour), inside, guard=2 * factor + 1
    )
    least_accuracy = float(ndtr(least / 2.0))
    if accuracy < least_accuracy:
        raise ValueError(
            f"{weak} and their mixtures tell {100 * accuracy:.0f} % of held-out pixels "
            f"apart (< {100 * least_accuracy:.0f} %)"
        )


# --------------------------------------------------------------------------- stages


def reaches_border(contour_px: np.ndarray, shape: tuple[int, ...]) -> bool:
    """Whether a contour comes within 0.25 px of the border of an image of ``shape``
    (H, W, ...), or beyond it: there its edge would be the border's. A shape whose pixels
    reach column 0 has its sub-pixel edge at 0 or less, one with a column of background
    before the border near 0.5.

    Parameters
    ----------
    contour_px : ndarray, shape (N, 2)
        Non-empty contour, pixels ``(x, y)``.
    shape : tuple of int
        ``(H, W, ...)`` of the image.

    Returns
    -------
    bool
    """
    return any(_borders_reached(contour_px, shape))


def _spans_frame(contour_px: np.ndarray, shape: tuple[int, ...]) -> bool:
    """Whether a contour reaches all four borders of the image (as in
    :func:`reaches_border`): a region that fills the frame that far is the scene, not an
    object (one cut by three borders still has surroundings on one side)."""
    return all(_borders_reached(contour_px, shape))


def _borders_reached(contour_px: np.ndarray, shape: tuple[int, ...]) -> tuple[bool, ...]:
    """Left, top, right, bottom: whether the contour comes within 0.25 px of each."""
    h, w = shape[:2]
    lo, hi = contour_px.min(axis=0), contour_px.max(axis=0)
    return (bool(lo[0] < 0.25), bool(lo[1] < 0.25), bool(hi[0] > w - 1.25), bool(hi[1] > h - 1.25))


def _detect_from(
    column,
    img,
    seed,
    lp,
    lp_feats,
    valid,
    min_separation,
    margin,
    mixture,
    depth_mm,
    state,
    *,
    outline,
    subpixel,
):
    """Both stages of :func:`detect_contour` from a first front at log-polar ``column``:
    the coarse level set, the crop, the full-resolution level set (or the mixture's
    detection) and the contour. Returns ``(coarse, box, fine, contour, pixel_contour)``;
    raises ``ValueError`` when no object is found."""
    h, w = img.shape[:2]
    n_rho, n_theta = lp.size
    front = np.zeros((n_theta, n_rho), dtype=bool)
    # vertical initial front at the object's extent: object left, background right
    front[:, :column] = True
    coarse = fast_level_set(
        lp_feats,
        front & valid,
        valid=valid,
        periodic_rows=True,
        inside_left=True,
        max_iter=4 * n_rho,
    )
    weak = _check_found(coarse, min_separation, lp, "around the seed", weak_ok=mixture, valid=valid)
    inside = coarse.inside
    rows, cols = np.nonzero(inside)
    # outer edge of every inside sample: half a row either side, one column beyond
    corners = np.concatenate(
        [
            np.column_stack([cols + 1.0, rows - 0.5]),
            np.column_stack([cols + 1.0, rows + 0.5]),
        ]
    )
    ext = lp.pixels_from_logpolar(corners)
    x0, y0 = ext.min(axis=0)
    x1, y1 = ext.max(axis=0)
    pad = margin * max(x1 - x0, y1 - y0) + 2.0
    box = _clip_box((x0 - pad, y0 - pad, x1 + pad + 1, y1 + pad + 1), w, h)
    initial = lp.unwarp(inside, img.shape, box=box)
    if mixture:
        evidence = (min_separation, coarse.separation) if weak else None
        mask, box, feats, fine = _detect_mixture(img, initial, box, seed, depth_mm, state, evidence)
        _check_holds_seed(mask, (seed[0] - box[0], seed[1] - box[1]), seed)
    else:
        fine, box, feats = _fine_level_set(img, initial, box)
        local = (seed[0] - box[0], seed[1] - box[1])
        dark = _background_side(feats, fine)
        mask = component_at(fine.inside, local, connectivity=8)
        if outline:
            mask, box, feats, dark = _outline_shape(img, feats, fine, dark, mask, box, local)
            local = (seed[0] - box[0], seed[1] - box[1])
        if not mask.any() or fine.separation < min_separation:
            raise ValueError(
                f"no object found at the seed ({seed[0]:g}, {seed[1]:g}): the full-resolution "
                f"level set lost it (colour separation {fine.separation:.2f})"
            )
        _check_holds_seed(mask, local, seed)
        _check_seed_colour(dark, mask, box, seed, feats=feats, model=fine.inside_model)
        nested = None
        if not outline and depth_mm is not None:
            nested = _nested_part(
                feats,
                mask,
                local,
                min_separation,
                depth_mm[box[1] : box[3], box[0] : box[2]],
            )
        if nested is not None:  # a region that passed, holding the object: the object
            mask, fine = nested
    contour, pixel = _contour_from_mask(feats, mask, box, fine, subpixel, img.shape)
    if _spans_frame(contour, img.shape):
        raise ValueError(
            f"no object found at the seed ({seed[0]:g}, {seed[1]:g}): the region around it "
            f"reaches all four borders of the image, so there are no surroundings to tell "
            f"it from"
        )
    return coarse, box, fine, contour, pixel


def _nearer_first(x: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Whether each feature vector of ``x`` (..., C) lies nearer ``centres[0]`` than
    ``centres[1]`` (Euclidean): on the first's side of the plane half-way between."""
    normal = (centres[1] - centres[0]).astype(np.float32)
    offset = np.float32(0.5 * (centres[1] @ centres[1] - centres[0] @ centres[0]))
    return np.ascontiguousarray(x, dtype=np.float32) @ normal <= offset


#: Least share of the region's area the seed's part takes for :func:`_nested_part` to
#: take it for an object on a support: a palm around a sponge is of the sponge's size
#: (the demo's sponge is half of the palm disc), while a spot, a stain or a highlight on
#: an object the seed may fall on is a small part of it (a dark pore blob 20 px across
#: on a 60 x 80 px sponge: 6 %).
NESTED_SHARE = 0.25

#: Least depth step, mm, between the medians of the readings of the rest of a region and
#: of the seed's part for :func:`_nested_part` to take the part for an object on a
#: support: a label printed on a sponge lies at 0 mm, a sponge cloth on the palm 6 mm
#: up; a median over hundreds of readings varies by a fraction of one reading's noise
#: (about 2.4 mm for a Kinect at 0.6 m).
NESTED_DEPTH_STEP = 3.0

#: Most pixels :func:`_nested_part` fits its two colours on.
NESTED_SAMPLES = 1000


def _nested_part(feats, mask, local, min_separation, depth):
    """The seed's part of the region, when the region is two regions, one around the
    other (a grey sponge on a grey palm lighter than the table: the single Gaussian of
    the sponge and the palm together explains them better than the table's); None
    otherwise.

    The region's colours are split in two (2-means from the colour at the seed, the
    median of its 5 x 5 pixels, and the mean of the half of the region farthest from
    it; fitted on at most :data:`NESTED_SAMPLES` of its pixels, evenly spaced). The
    seed's part is the seed's 8-connected component of its colour, with what it
    encloses (the pores and spots of the other colour). It counts as an object inside
    the region when:

    - it spans :data:`SEED_STRUCTURE_SHARE` or more of the region's extent and
      :data:`NESTED_SHARE` or more of its area (a pore, a highlight or a stain is less
      and stays part of the region), and is under 90 % of its area;
    - the rest of the region surrounds it: 90 % or more of its border lies
      :data:`FRONT_SPAN_PX` or more in from the region's edge (a sponge of two colours
      side by side, or half in a shadow, has the seed's part on the region's edge),
      leaving out the stretches where the part meets something outside the region that
      stands as high as it (less than :data:`NESTED_DEPTH_STEP` behind it within
      :data:`FRONT_SPAN_PX`: a finger touching the sponge on the palm);
    - the two parts' colours separate by ``min_separation``;
    - they meet at an edge all round, not in shading or a pattern: at 90 % of the
      part's border, its pixels and the rest's within ``FRONT_SPAN_PX`` differ by half
      the two parts' contrast;
    - the depth map (``depth``, the crop's, mm, NaN unknown) says the rest lies behind
      the part: the median of the rest's readings is :data:`NESTED_DEPTH_STEP` or more
      deeper than the median of the part's (10 or more readings each). Colour cannot
      tell a sponge on a palm from a label printed on a sponge (an enclosed patch of
      another shade with an edge all round, a quarter of it); depth can, as the label
      lies at the sponge's depth.

    The level set then runs again within the region from that part, the rest of the
    region as its outside, and its result must separate by ``min_separation`` too.
    :func:`_detect_from` asks for it (with the paper's single Gaussian, not for
    outlines, and only when the caller gives depth) for a region that passed every
    other check.

    Returns ``(mask, fine)``: the part and that level set.
    """
    n = int(np.count_nonzero(mask))
    if n < 4 * MIN_OBJECT_PIXELS:
        return None
    x = feats[mask][:: max(1, n // NESTED_SAMPLES)].astype(np.float64)
    px, py = seed_pixel(local, mask.shape)
    win = feats[max(py - 2, 0) : py + 3, max(px - 2, 0) : px + 3][
        mask[max(py - 2, 0) : py + 3, max(px - 2, 0) : px + 3]
    ]
    if len(win) == 0:
        return None
    centres = np.stack([np.median(win, axis=0), np.zeros(x.shape[1])])
    dist = np.abs(x - centres[0]).sum(axis=1)
    centres[1] = x[dist >= np.median(dist)].mean(axis=0)
    for _ in range(5):  # Lloyd's iterations; the seed's colour is centre 0
        near = _nearer_first(x, centres)
        if near.all() or not near.any():
            return None
        centres = np.stack([x[near].mean(axis=0), x[~near].mean(axis=0)])
    own = _nearer_first(feats, centres) & mask
    part = _fill_holes(component_at(own, local, connectivity=8)) & mask
    m = int(np.count_nonzero(part))
    if m < NESTED_SHARE * n or m >= 0.9 * n:
        return None
    if _extent(part) < SEED_STRUCTURE_SHARE * _extent(mask):
        return None
    rest = mask & ~part
    # on a support: the rest lies behind the part (a label on a sponge lies at its depth)
    known = known_depth(depth)
    if np.count_nonzero(known & rest) < 10 or np.count_nonzero(known & part) < 10:
        return None
    part_depth = float(np.median(depth[part & known]))
    lift = float(np.median(depth[rest & known])) - part_depth
    if lift < NESTED_DEPTH_STEP:
        return None
    # surrounded: its border lies in the region beyond the region's mixed edge pixels
    # (FRONT_SPAN_PX, a blurred edge's width, in from it). Where the part's border meets
    # the region's edge beside something outside the region that stands as high as the
    # part (a Barrett finger on the palm touching the sponge: no depth behind the part
    # within FRONT_SPAN_PX), that stretch is no outer edge of the region and is left out
    # of the count; a second colour side by side meets the surroundings behind it.
    span = 2 * round(FRONT_SPAN_PX) + 1
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (span, span))
    border = cv2.dilate(part.astype(np.uint8), _CROSS).astype(bool) & ~part
    core = cv2.erode(mask.astype(np.uint8), disc).astype(bool)
    beyond = np.where(~mask & known, depth, np.inf).astype(np.float32)
    standing = (cv2.erode(beyond, disc) < part_depth + NESTED_DEPTH_STEP) & border & ~core
    if np.count_nonzero(border & core) < 0.9 * np.count_nonzero(border & ~standing):
        return None  # on the region's edge: one object of two colours
    if region_models(feats, part, mask)[2] < min_separation:
        return None
    # an edge all round, not shading or a pattern: at 90 % of the part's border, the
    # part's and the rest's pixels within FRONT_SPAN_PX differ by half the two parts'
    # contrast along the line between their means (a sponge lit brighter at its middle
    # changes gradually; a patch of a painted vase or a fold of a shirt meets other
    # colours on some sides)
    step = feats[part].mean(axis=0) - feats[rest].mean(axis=0)
    contrast = float(np.linalg.norm(step))
    proj = feats.astype(np.float32) @ (step / max(contrast, 1e-9)).astype(np.float32)
    box_size = (span, span)
    inside = part.astype(np.float32)
    outside = rest.astype(np.float32)
    n_in = cv2.boxFilter(inside, -1, box_size, normalize=False)
    n_out = cv2.boxFilter(outside, -1, box_size, normalize=False)
    s_in = cv2.boxFilter(proj * inside, -1, box_size, normalize=False)
    s_out = cv2.boxFilter(proj * outside, -1, box_size, normalize=False)
    at = border & mask
    ok = (n_in[at] > 0) & (n_out[at] > 0)
    across = np.where(
        ok, s_in[at] / np.maximum(n_in[at], 1) - s_out[at] / np.maximum(n_out[at], 1), 0
    )
    if np.count_nonzero(across >= 0.5 * contrast) < 0.9 * np.count_nonzero(at):
        return None
    inner = fast_level_set(feats, part, valid=mask, max_iter=400)
    found = component_at(inner.inside, local, connectivity=8)
    if not found.any() or inner.separation < min_separation:
        return None
    return found, inner


#: Pixel span over which the coarse stage's second try measures each ray's contrast
#: (:func:`_front_column`): a blurred printed edge (a few pixels) fits in it.
FRONT_SPAN_PX = 3.0


def _front_column(
    lp: LogPolar, feats: np.ndarray, valid: np.ndarray, *, span_px: float | None = None
) -> int:
    """Column of the coarse stage's first front, scaled to the object's extent.

    Along each ray (row) of the log-polar image, the strongest change of colour between
    neighbouring samples, beyond 3 px from the seed, marks where the object most likely
    ends; the front starts at the median of those columns over the rays, so that it
    lies near the object's boundary whatever the object's size (a fixed column would
    put it at a fixed distance from the seed). Samples next to the image's border
    (interpolated with the outside) are left out.

    With ``span_px``, the change is measured between each sample and the first one at
    least ``span_px`` pixels farther out (the next one, where samples lie farther apart)
    and placed half-way between them. Near the seed, where samples are closer than a
    pixel, an edge then counts with its whole contrast instead of a slice of it: the
    edges of a shape thinner than the samples far out are found rather than the edge of
    what surrounds it (a card under a printed shape). :func:`detect_contour` uses it
    when the first front found no object.
    """
    f = cv2.GaussianBlur(feats, (3, 3), 0)
    n_rho = f.shape[1]
    cols = np.arange(n_rho)
    if span_px is None:
        ahead = np.minimum(cols + 1, n_rho - 1)
    else:
        r = lp.radius(cols.astype(np.float64))
        ahead = np.searchsorted(r, r + span_px, side="left")
        ahead = np.clip(np.maximum(ahead, cols + 1), 0, n_rho - 1)
    step = np.sqrt(((f[:, ahead] - f) ** 2).sum(axis=2))
    # both ends away from the border, and no sample between them off the image
    near = valid.copy()
    near[:, 1:] &= valid[:, :-1]
    near[:, :-1] &= valid[:, 1:]
    off = np.cumsum(~valid, axis=1)
    step[~(near & near[:, ahead] & (off[:, ahead] == off))] = 0.0
    step[:, ahead == cols] = 0.0
    first = max(2, int(math.ceil(lp.rho_scale * math.log1p(3.0))))
    step[:, :first] = 0.0
    best = np.argmax(step, axis=1)
    if span_px is None:
        return int(np.median(best)) + 1
    mid = lp.rho_scale * np.log1p(0.5 * (lp.radius(best) + lp.radius(ahead[best])))
    return int(round(float(np.median(mid)))) + 1


def _check_found(
    result: LevelSetResult,
    min_separation: float,
    lp: LogPolar,
    where: str,
    weak_ok: bool = False,
    valid: np.ndarray | None = None,
) -> bool:
    """Raise unless the coarse stage found an object; True when its colours separate by
    less than ``min_separation`` and ``weak_ok`` lets that pass (the mixture model tests
    its own result then). ``valid``: the log-polar samples inside the image (a seed at
    a corner has three quarters of its rays outside; those say nothing)."""
    weak = result.separation < min_separation
    if weak and not weak_ok:
        n_rho, n_theta = lp.size
        raise ValueError(
            f"no object found {where}: inside and outside colours differ by "
            f"{result.separation:.2f} pooled standard deviations (< {min_separation}) in "
            f"the coarse log-polar image ({n_rho} x {n_theta} samples about the seed): a "
            f"low-contrast object, or one too thin or too far from star-shaped about the "
            f"seed for those samples"
        )
    # the samples at the focal point itself (radius below 1.5 px) must stay inside
    n_centre = max(1, int(math.floor(lp.rho_scale * math.log1p(1.5))))
    centre = result.inside[:, :n_centre]
    if valid is not None and valid[:, :n_centre].any():
        centre = centre[valid[:, :n_centre]]
    if centre.mean() < 0.5:
        raise ValueError(f"no object found {where}: the seed lies on the background")
    if not result.inside.any() or result.inside[:, -1].all():
        raise ValueError(f"no object boundary found {where}")
    return weak


def _box_shape(box: tuple[int, int, int, int]) -> tuple[int, int]:
    return (box[3] - box[1], box[2] - box[0])


def _clip_box(box, w: int, h: int) -> tuple[int, int, int, int]:
    x0 = int(max(0, math.floor(box[0])))
    y0 = int(max(0, math.floor(box[1])))
    x1 = int(min(w, math.ceil(box[2])))
    y1 = int(min(h, math.ceil(box[3])))
    return (x0, y0, max(x1, x0 + 1), max(y1, y0 + 1))


def _fine_level_set(
    img: np.ndarray,
    initial: np.ndarray,
    box: tuple[int, int, int, int],
    *,
    max_grow: int = 3,
    edge: int = 3,
) -> tuple[LevelSetResult, tuple[int, int, int, int], np.ndarray]:
    """Level set on the crop; the crop grows while the interior nears one of its cut edges.

    Returns the result, the final crop and the crop's colour features.
    """
    h, w = img.shape[:2]
    grows = 0
    while True:
        x0, y0, x1, y1 = box
        feats = colour_features(img[y0:y1, x0:x1])
        result = fast_level_set(feats, initial, max_iter=400)
        ins = result.inside
        near_cut = (
            (x0 > 0 and ins[:, :edge].any())
            or (y0 > 0 and ins[:edge, :].any())
            or (x1 < w and ins[:, -edge:].any())
            or (y1 < h and ins[-edge:, :].any())
        )
        if not near_cut or grows == max_grow:
            return result, box, feats
        grows += 1
        grow = max(x1 - x0, y1 - y0) // 2 + 1
        new = _clip_box((x0 - grow, y0 - grow, x1 + grow, y1 + grow), w, h)
        initial = np.zeros(_box_shape(new), dtype=bool)
        initial[y0 - new[1] : y1 - new[1], x0 - new[0] : x1 - new[0]] = ins
        box = new


def _outline_shape(img, feats, fine, dark, mask, box, local):
    """The shape of a target printed on a card (``detect_contour(..., outline=True)``),
    from the region the level set found around the seed (crop ``box``).

    - The region holds a closed line of the background's colour around the seed (the
      level set started from the whole card): the shape inside it
      (:func:`_enclosed_part`).
    - The region is what such a line encloses (the level set stopped at the line from
      inside): the region with its line (:func:`_ringed_region`). The line's thin parts
      (a limb narrower than two line widths, whose inside the smoothing closed) are
      then inside the shape too.
    - Otherwise (a filled shape, or a region without a line) the region as it is.

    Returns ``(mask, box, feats, dark)``, the crop possibly grown to hold the line.
    """
    shape = _enclosed_part(dark, mask, local)
    if shape is not mask:
        return shape, box, feats, dark
    line = _line_side(feats, dark, mask)  # no closed line on the background's side: ink?
    shape = _enclosed_part(line, mask, local)
    if shape is not mask:
        return shape, box, feats, dark
    ringed = _ringed_region(img, fine, mask, box, feats, dark)
    if ringed is not None:
        return ringed
    crop = img[box[1] : box[3], box[0] : box[2]]
    _check_beside_print(line, mask, cv2.cvtColor(crop, cv2.COLOR_BGR2GRAY))
    return mask, box, feats, dark


def _check_beside_print(dark, mask, grey) -> None:
    """Raise when the region is paper holding a printed shape of its own, in it or as a
    hole (a part of the background's colour, darker than the region, spanning
    :data:`SEED_STRUCTURE_SHARE` or more of its extent) that the seed is not on: the
    seed lies on the card beside the target, and the region is the card. A region
    darker than what it holds is the print itself (a filled shape with a hole)."""
    if dark is None or not mask.any():
        return
    inked = dark & _fill_holes(mask)  # in it, or a hole of it
    if not inked.any() or grey[mask & ~inked].mean() <= grey[inked].mean():
        return
    n, labels, stats, _ = cv2.connectedComponentsWithStats(inked.astype(np.uint8), connectivity=8)
    if n <= 1:
        return
    extent = int(np.max(np.maximum(stats[1:, cv2.CC_STAT_WIDTH], stats[1:, cv2.CC_STAT_HEIGHT])))
    region = _extent(mask)
    if extent >= SEED_STRUCTURE_SHARE * region:
        raise ValueError(
            f"no target found at the seed: the region found ({region} px across) is the "
            f"card holding a printed shape ({extent} px across) that does not close around "
            f"the seed: the seed lies beside a printed shape, or inside a line too faint or "
            f"broken to close"
        )


def _ringed_region(img, fine, mask, box, feats, dark, *, max_grow: int = 4):
    """The region (crop ``box``, whose colour features and background-side map are
    ``feats`` and ``dark``) with the closed line that bounds it, when it is the inside
    of a target printed as an outline; None otherwise.

    The line: the pixels of the background's colour (:func:`_background_side`) within
    2 px of the region, with their 8-connected parts. It counts as a printed outline
    when it encloses the region, is darker than the region (ink on paper), stays off
    the crop's edges by 7 px (the crop doubles, up to ``max_grow`` times, while it
    does not; a line reaching the image's border is the background itself) and has,
    beyond it, the region's colour again (the card around the line): mostly not on the
    background's side next to it, and mostly not unlike the Gaussian of the region 2 px
    in from its edge (:func:`_unlike`) 3-6 px out, past the line's blurred edge (a light
    filled print on a dark card has the table there).
    The shape is then the region, the line and everything the line encloses.
    """
    h, w = img.shape[:2]
    full = np.zeros((h, w), dtype=bool)
    full[box[1] : box[3], box[0] : box[2]] = mask
    for grows in range(max_grow + 1):
        x0, y0, x1, y1 = box
        crop = img[y0:y1, x0:x1]
        if grows:  # the grown crop's
            feats = colour_features(crop)
            dark = _background_side(feats, fine)
        region = full[y0:y1, x0:x1]
        if dark is None or not region.any():
            return None
        # the line's parts within 2 px of the region (its edge pixels are mixed)
        near = cv2.dilate(region.astype(np.uint8), _DISC5).astype(bool) & ~region
        if not (near & dark).any():
            return None
        _, labels = cv2.connectedComponents(dark.astype(np.uint8), connectivity=8)
        ring = np.isin(labels, np.unique(labels[near & dark]))
        if not _fill_holes(ring)[region].all():
            return None  # the line does not close around the region
        grey = cv2.cvtColor(crop, cv2.COLOR_BGR2GRAY)
        if grey[region].mean() <= grey[ring].mean():
            return None  # the region is the darker: a filled shape, not paper in ink
        e = 7  # room for the paper 3-6 px beyond the line (below)
        if ring[:e].any() or ring[-e:].any() or ring[:, :e].any() or ring[:, -e:].any():
            if box == (0, 0, w, h):
                return None
            grow = max(x1 - x0, y1 - y0) // 2 + 1
            box = _clip_box((x0 - grow, y0 - grow, x1 + grow, y1 + grow), w, h)
            continue
        shape = _fill_holes(region | ring)
        outer = cv2.dilate(shape.astype(np.uint8), _CROSS).astype(bool) & ~shape
        if (outer & dark).sum() > 0.5 * outer.sum():
            return None  # beyond the line, not the card again
        # the paper beyond the line, past its blurred edge, is the region's own colour
        # (a light print on a dark card has the table beyond the card, unlike it)
        grown = shape.astype(np.uint8)
        past = cv2.dilate(grown, _DISC13).astype(bool) & ~cv2.dilate(grown, _DISC7).astype(bool)
        if past.any():
            if _unlike(feats[past][:, None, :], _own_model(feats, region)).mean() > 0.5:
                return None
        return shape, box, feats, dark
    return None


def _own_model(feats: np.ndarray, region: np.ndarray) -> RegionModel:
    """The Gaussian of the region's own colour, robust to what the region holds.

    Fitted 2 px in from the region's edge (its edge pixels are mixed with what lies
    beyond), or on all of it when that leaves under 10 pixels, by the reweighted
    minimum covariance determinant (Rousseeuw and Van Driessen 1999): three C-steps
    (refit on the half of the pixels nearest the fit), the covariance scaled to be
    consistent at the normal (median squared distance over chi-square's median, 3
    degrees of freedom), and a last fit on the pixels within :data:`UNLIKE_CHI2`
    of that. What the region holds (a blurred line printed on a card, a quarter of its
    pixels) then does not widen the Gaussian of the card's colour, as it widens the
    plain fit.
    """
    core = cv2.erode(region.astype(np.uint8), _DISC5).astype(bool)
    core = core if np.count_nonzero(core) >= 10 else region
    x = feats[core].astype(np.float64)
    if len(x) < 20:
        return region_models(feats, core, np.ones_like(core))[0]
    floor = np.eye(x.shape[1])  # the level set's variance floor, 1 grey level squared
    mean, cov = x.mean(axis=0), np.cov(x, rowvar=False) + floor
    for step in range(4):
        d = x - mean
        d2 = np.einsum("ij,jk,ik->i", d, np.linalg.inv(cov), d)
        if step == 3:
            scale = np.median(d2) / _CHI2_MEDIAN_3
            if scale > 0:  # else over half the pixels are one value (a noise-free print):
                cov = cov * scale  # the floored fit stands; scaled, it was singular
                d2 = np.einsum("ij,jk,ik->i", d, np.linalg.inv(cov), d)
            kept = x[d2 <= UNLIKE_CHI2]
        else:
            kept = x[d2 <= np.median(d2)]
        if len(kept) < 10:
            break
        mean, cov = kept.mean(axis=0), np.cov(kept, rowvar=False) + floor
    return RegionModel(mean=mean, cov=cov, count=len(kept))


#: Median of chi-square with 3 degrees of freedom: the squared Mahalanobis distance
#: half of a 3-D normal's samples lie within.
_CHI2_MEDIAN_3 = 2.365974


def _line_side(feats: np.ndarray, dark: np.ndarray | None, mask: np.ndarray):
    """The pixels that can be a printed line inside the region ``mask``: those on the
    background's side (``dark``, :func:`_background_side`) and those more than 2 px in
    from its edge (whose pixels are mixed with what lies beyond) unlike the region's
    own colour (:func:`_own_model`, :func:`_unlike`). A line in coloured ink, or one so
    thin or blurred that its pixels are a mixture of ink and paper, is unlike the paper
    without being nearer the background."""
    if not mask.any():
        return dark
    inner = cv2.erode(mask.astype(np.uint8), _DISC5).astype(bool)
    paper = _own_model(feats, mask)
    unlike = _unlike(feats, paper) & inner
    if np.count_nonzero(unlike) >= 10:
        # the ink: the half of those pixels farthest from the paper's colour (the line's
        # core; its blurred skirt is nearer the paper); the line ends half-way between
        x = feats[unlike].astype(np.float64)
        far = np.linalg.norm(x - paper.mean, axis=1)
        ink = x[far >= np.median(far)].mean(axis=0)
        nearer = np.linalg.norm(feats - ink, axis=2) < np.linalg.norm(feats - paper.mean, axis=2)
        unlike &= nearer
    return unlike if dark is None else dark | unlike


_DISC5 = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))
_DISC7 = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7))
_DISC13 = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (13, 13))


def _fill_holes(mask: np.ndarray) -> np.ndarray:
    """``mask`` with everything it encloses (not 4-connected to the crop's frame)."""
    filled = np.zeros((mask.shape[0] + 2, mask.shape[1] + 2), np.uint8)
    filled[1:-1, 1:-1] = mask
    cv2.floodFill(filled, None, (0, 0), 2)  # the background from the frame's corner
    return filled[1:-1, 1:-1] != 2


def _enclosed_part(dark, mask, seed) -> np.ndarray:
    """The shape inside a closed outline that the region holds around the seed, or the
    region itself (``detect_contour(..., outline=True)``: a target printed as a line).

    The fast level set moves only its boundary, so a thin closed outline inside the
    region it started from (a target printed as an outline on a card, as in the paper's
    setup, when the coarse stage's samples stepped over the line) is never looked at.
    ``dark`` marks the pixels on the background's side (:func:`_background_side`); when
    the seed's part of the region without them is bounded, on 90 % or more of its
    border, by such pixels (a closed ring of them) and is under 90 % of the region, the
    shape is that part with its ring (the outline's outer edge, where a printed outline's
    shape ends). Otherwise the region is returned as it is. A closed line drawn on an
    object (a logo on a sponge) looks the same, which is why only the caller, who knows
    the shape is an outline, asks for this.
    """
    if dark is None or not mask.any():
        return mask
    dark = mask & dark
    if not dark.any():
        return mask
    part = component_at(mask & ~dark, seed, connectivity=8)
    if not part.any() or part.sum() >= 0.9 * mask.sum():
        return mask
    border = cv2.dilate(part.astype(np.uint8), _CROSS).astype(bool) & ~part
    if (border & dark).sum() < 0.9 * border.sum():
        return mask
    n, labels = cv2.connectedComponents(dark.astype(np.uint8), connectivity=8)
    ring = np.isin(labels, np.unique(labels[border & dark]))
    return _fill_holes(part | ring)  # the ring with everything it encloses


def _select_overlap(inside: np.ndarray, previous: np.ndarray) -> np.ndarray:
    """The connected component that overlaps the previous interior most."""
    n, labels = cv2.connectedComponents(inside.astype(np.uint8), connectivity=4)
    if n <= 1:
        return np.zeros_like(inside)
    overlap = np.bincount(labels[previous], minlength=n)[1:]
    if overlap.max() == 0:
        overlap = np.bincount(labels.ravel(), minlength=n)[1:]
    return labels == 1 + int(np.argmax(overlap))


# --------------------------------------------------------------------------- contour


def _pixel_contour(mask: np.ndarray) -> np.ndarray:
    """Outer boundary of a mask through its boundary pixel centres, CCW, (N, 2)."""
    found, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    chain = max(found, key=len)[:, 0, :].astype(np.float64)
    if chain.shape[0] >= 3 and signed_area(chain) < 0:
        chain = chain[::-1].copy()
    return chain


#: Fewest pixels of an object found: the fast level set's smoothing window (3 x 3 px,
#: ``smooth_radius`` 1), below which a region is not one its smoothing cycle keeps but
#: a speck (a few pixels inside a thin printed outline).
MIN_OBJECT_PIXELS = 9


def _contour_from_mask(
    feats: np.ndarray,
    mask: np.ndarray,
    box: tuple[int, int, int, int],
    fine: LevelSetResult,
    subpixel: bool,
    shape: tuple[int, ...],
) -> tuple[np.ndarray, np.ndarray]:
    """Pixel chain and (sub-pixel) contour of ``mask``, kept inside an image of ``shape``."""
    offset = np.array(box[:2], dtype=np.float64)
    chain = _pixel_contour(mask)
    n = int(np.count_nonzero(mask))
    if n < MIN_OBJECT_PIXELS or chain.shape[0] < 3 or abs(signed_area(chain)) < 1.0:
        raise ValueError(
            f"the object found is too small for a contour ({n} pixels; the level set "
            f"resolves {MIN_OBJECT_PIXELS} or more, its smoothing window)"
        )
    pixel = chain + offset
    if not subpixel:
        return simple_polygon(pixel), pixel
    refined = _subpixel_edges(feats, mask, chain, fine.inside_model, fine.outside_model)
    # an object touching the border: its edge cannot be found outside the image
    inside = np.clip(refined + offset, 0.0, np.array([shape[1], shape[0]], np.float64) - 1.0)
    return simple_polygon(inside), pixel


def _fisher_projection(
    feats: np.ndarray, inside: RegionModel, outside: RegionModel
) -> tuple[np.ndarray, np.ndarray]:
    """The crop's colour projected on the Fisher direction of the two models, shape
    (H, W), float32, and that direction (float32): one matrix product over the whole
    crop (its rounding may depend on the product's length, so callers take it whole)."""
    direction = discriminant(inside, outside)[0].astype(np.float32)
    return (feats.reshape(-1, feats.shape[2]) @ direction).reshape(feats.shape[:2]), direction


def _edge_field(
    feats: np.ndarray,
    mask: np.ndarray,
    inside: RegionModel,
    outside: RegionModel,
    local_sigma: float,
    guard: int,
    window: tuple[int, int, int, int] | None = None,
) -> np.ndarray:
    """Colour projected on the Fisher direction, minus the local half-way level.

    The half-way level is the mean of the local inside and outside means (Gaussian
    windows of ``local_sigma`` px), taken on pixels at least ``guard`` px off the
    level set's boundary so that the blurred edge itself does not bias them. Positive
    on the object's side of the edge, zero on the edge. With ``window`` ``(x0, y0, x1,
    y1)``, only that part of the crop is returned (the projection is taken on the whole
    crop all the same: one matrix product, whose rounding may depend on its length).
    """
    f, direction = _fisher_projection(feats, inside, outside)
    if window is not None:
        x0, y0, x1, y1 = window
        f, mask = f[y0:y1, x0:x1], mask[y0:y1, x0:x1]
    kernel = np.ones((3, 3), np.uint8)
    inner = cv2.erode(mask.astype(np.uint8), kernel, iterations=guard).astype(np.float32)
    outer = cv2.erode((~mask).astype(np.uint8), kernel, iterations=guard, borderValue=1)
    outer = outer.astype(np.float32)
    means = []
    for band, fallback in ((inner, inside.mean), (outer, outside.mean)):
        weight = cv2.GaussianBlur(band, (0, 0), local_sigma)
        total = cv2.GaussianBlur(f * band, (0, 0), local_sigma)
        level = np.float32(direction @ fallback)
        means.append(np.where(weight > 1e-3, total / np.maximum(weight, 1e-3), level))
    return (f - 0.5 * (means[0] + means[1])).astype(np.float32)


def _edge_window(
    chain: np.ndarray, shape: tuple[int, int], local_sigma: float, guard: int, reach: float
) -> tuple[int, int, int, int]:
    """Window ``(x0, y0, x1, y1)`` of the crop that the sub-pixel step's samples depend on.

    The samples lie within ``reach + 0.5`` px of the chain's pixels (and their bilinear
    neighbours one more); each value there is a Gaussian blur (OpenCV's window: radius
    ``round(4 local_sigma)``) of bands eroded ``guard`` times by a 3 x 3 kernel. Beyond
    that margin (plus one pixel) the crop cannot change them; where the window meets the
    crop's edge, the crop's own border rules apply, as before. Its left column is a
    multiple of 16: the blur's vector loops then group the columns as on the whole crop
    (their last, partial group may round differently), so that a window reaching the
    crop's right edge gives the same values there too.
    """
    h, w = shape
    margin = int(math.ceil(reach)) + 2 + int(round(4.0 * local_sigma)) + guard + 1
    x0 = max(int(chain[:, 0].min()) - margin, 0) // 16 * 16
    y0 = max(int(chain[:, 1].min()) - margin, 0)
    x1 = min(int(chain[:, 0].max()) + margin + 1, w)
    y1 = min(int(chain[:, 1].max()) + margin + 1, h)
    return x0, y0, x1, y1


def _subpixel_edges(
    feats: np.ndarray,
    mask: np.ndarray,
    chain: np.ndarray,
    inside: RegionModel,
    outside: RegionModel,
    *,
    local_sigma: float = 3.0,
    guard: int = 2,
    reach: float = 3.0,
    step: float = 0.25,
) -> np.ndarray:
    """Move each boundary pixel centre along its outward normal to the half-way edge.

    Returns the edge points, (N, 2) crop pixels; where no edge is found within ``reach``
    px, the point is put on the pixel boundary (half a pixel out).

    The edge field is computed on the chain's bounding box grown by what its samples
    read (the reach, the Gaussian window's radius and the guard's erosion), not on the
    whole crop: the same values at every sample (:func:`_edge_window`).
    """
    wx0, wy0, wx1, wy1 = _edge_window(chain, mask.shape, local_sigma, guard, reach)
    g = _edge_field(feats, mask, inside, outside, local_sigma, guard, (wx0, wy0, wx1, wy1))
    # outward normals of the counter-clockwise chain (interior on the left)
    tangent = np.roll(chain, -2, axis=0) - np.roll(chain, 2, axis=0)
    norm = np.linalg.norm(tangent, axis=1, keepdims=True)
    tangent = tangent / np.where(norm > 0, norm, 1.0)
    normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])
    s = np.arange(-reach + 0.5, reach + 0.5 + step / 2, step)
    # in float32 first, then shifted to the window by whole pixels (exact)
    px = (chain[:, 0:1] + s[None, :] * normal[:, 0:1]).astype(np.float32) - np.float32(wx0)
    py = (chain[:, 1:2] + s[None, :] * normal[:, 1:2]).astype(np.float32) - np.float32(wy0)
    vals = cv2.remap(g, px, py, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    # inside-to-outside crossings (g from >= 0 to < 0); keep the one nearest the pixel edge
    cross = (vals[:, :-1] >= 0) & (vals[:, 1:] < 0)
    cost = np.where(cross, np.abs(0.5 * (s[:-1] + s[1:]) - 0.5)[None, :], np.inf)
    k = np.argmin(cost, axis=1)
    rows = np.arange(chain.shape[0])
    v0, v1 = vals[rows, k], vals[rows, k + 1]
    frac = v0 / np.where(v0 - v1 > 0, v0 - v1, 1.0)
    offset = np.where(np.isfinite(cost[rows, k]), s[k] + frac * step, 0.5)
    edges = chain + offset[:, None] * normal
    # light [1, 2, 1] smoothing of the edge points along the contour (noise)
    return 0.25 * (np.roll(edges, 1, axis=0) + 2.0 * edges + np.roll(edges, -1, axis=0))
