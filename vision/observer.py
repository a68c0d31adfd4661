"""The shape controller's eye: contours tracked in camera frames, in mm, fingertips masked.

:class:`ContourObserver` is the observer that :class:`planner.control.ShapeController`
calls at every step (``observer(fingertips, radius) -> contour``). It

1. takes the latest frame from a frame source (a camera, or a simulated workcell's
   ``render``);
2. tracks the object's contour with :func:`vision.track_contour`, started from the
   contour of the previous frame;
3. converts it to millimetres in the palm frame through the view's pinhole mapping
   (:class:`vision.PalmView`, eq. (3));
4. samples it on fixed polar rays about the palm centre and masks the fingertips
   (:func:`planner.control.occlusion.mask_fingertips`): rays whose crossing lies near a
   fingertip that the hand reports keep their last good estimate, moved out of the
   fingertip's disc where the finger has advanced past it.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from planner.control.correspondence import feature_angles, polar_features
from planner.control.occlusion import mask_fingertips
from planner.geometry import check_contour
from planner.validation import check_array, check_positive
from vision.camera import PalmView
from vision.frame import Frame
from vision.segment import track_contour


class ContourObserver:
    """Observer of the object's contour in the palm frame (see module docstring).

    Parameters
    ----------
    source : callable
        ``source() -> vision.Frame``: the latest frame.
    view : vision.PalmView
        Pixel <-> palm-frame mapping of the frames (camera, palm centre pixel, depth of
        the object's top face).
    initial_mm : array_like, shape (N, 2)
        The object's contour before the loop, mm, palm frame (the task's initial
        contour, as vision measured it): where tracking starts.
    centre : array_like, shape (2,)
        Palm centre in the palm frame, mm (the pole of the polar rays).
    rays : int
        Number of polar rays the returned contour is sampled on (360: 1 deg apart).
    margin : float
        Clearance around a fingertip within which the contour counts as hidden, mm
        (2 mm: about two pixels at 600 mm, the blurred edge of the finger).
    record : bool
        Whether to keep every frame's image (for the loop's animation).
    track_options : dict, optional
        Keywords of :func:`vision.track_contour`.

    Attributes
    ----------
    contours_px : list of ndarray
        The raw tracked contour of every frame, pixels.
    hidden : list of ndarray of bool
        Per frame, the rays hidden by the fingertips.
    images : list of ndarray
        The frames' BGR images (only with ``record``).
    frame_seconds : float
        Time the last call spent waiting for the frame source (a renderer's or a
        camera's time, not the observer's); the controller reports it apart.
    """

    def __init__(
        self,
        source: Callable[[], Frame],
        view: PalmView,
        initial_mm: Any,
        *,
        centre: Any = (0.0, 0.0),
        rays: int = 360,
        margin: float = 2.0,
        record: bool = False,
        track_options: dict[str, Any] | None = None,
    ) -> None:
        if not callable(source):
            raise ValueError("source must be callable: source() -> vision.Frame")
        if not isinstance(view, PalmView):
            raise ValueError(f"view must be a vision.PalmView, received {type(view).__name__}")
        if not (np.isfinite(margin) and margin >= 0):
            raise ValueError(f"margin must be >= 0 mm, received {margin!r}")
        self.source = source
        self.view = view
        self.centre = np.asarray(centre, dtype=np.float64)
        self.angles = feature_angles(rays)
        self.margin = float(margin)
        self.record = bool(record)
        self.track_options = _check_track_options(track_options)
        self._px = view.pixels_from_palm(check_contour(initial_mm, name="initial_mm"))
        self._estimate: np.ndarray | None = None
        self.contours_px: list[np.ndarray] = []
        self.hidden: list[np.ndarray] = []
        self.images: list[np.ndarray] = []
        self.frame_seconds = 0.0

    def __call__(self, fingertips: np.ndarray, radius: float) -> np.ndarray:
        """Observe the contour in the latest frame.

        Parameters
        ----------
        fingertips : ndarray, shape (3, 2)
            Fingertip centres reported by the hand, mm, palm frame.
        radius : float
            Fingertip radius, mm.

        Returns
        -------
        ndarray, shape (rays, 2)
            The contour's crossings of the polar rays, mm, palm frame, counter-clockwise;
            hidden rays hold their last good estimate.

        Raises
        ------
        ValueError
            For fingertips not finite (K, 2) or a radius not > 0, when the source gives
            no frame, or when tracking loses the object.
        """
        tips = check_array("fingertips", fingertips, ("K", 2))
        r = check_positive("radius", radius)
        start = time.perf_counter()
        frame = self.source()
        self.frame_seconds = time.perf_counter() - start
        if not isinstance(frame, Frame):
            raise ValueError(f"the frame source returned {type(frame).__name__}, not a Frame")
        px = track_contour(frame.rgb, self._px, **self.track_options)
        self._px = px
        points = polar_features(
            self.view.palm_from_pixels(px), self.centre, self.angles, self._estimate
        )
        estimate, hidden = mask_fingertips(
            points,
            self._estimate,
            self.centre,
            self.angles,
            tips,
            r,
            self.margin,
        )
        self._estimate = estimate
        self.contours_px.append(px)
        self.hidden.append(hidden)
        if self.record:
            self.images.append(frame.rgb)
        return estimate.copy()


#: track_contour's parameters the observer sets itself (every frame's image and contour).
_OWN_TRACK_ARGUMENTS = ("image", "previous", "return_details")


def _check_track_options(options) -> dict[str, Any]:
    """``track_options`` as a dict of :func:`vision.track_contour` keywords, refused at
    construction (not at the first frame) when a key is not one of them."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"track_options must be a dict, received {type(options).__name__}")
    known = set(inspect.signature(track_contour).parameters) - set(_OWN_TRACK_ARGUMENTS)
    unknown = sorted(set(options) - known)
    if unknown:
        raise ValueError(
            f"track_options {unknown} are not keywords of vision.track_contour "
            f"(known: {', '.join(sorted(known))})"
        )
    return dict(options)
