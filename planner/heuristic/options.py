"""Settings of the heuristic cascade and the curvature threshold they express (Fig. 9)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from planner.geometry import fit_line
from planner.prepared import MAX_POINTS, PreparedTask
from planner.validation import PlannerError, check_choice, check_count, check_positive

__all__ = [
    "MAX_TURN_DEG",
    "VARIANTS",
    "HeuristicOptions",
    "check_turn",
    "corner_curvature_ratio",
    "window_curvature_limit",
]

VARIANTS = ("robust", "literal")
MAX_TURN_DEG = 120.0


@cache
def corner_curvature_ratio(turn_deg: float) -> float:
    """Best-fit-line curvature of a corner, per unit window length.

    A window of length ``L`` made of two straight legs of ``L / 2`` meeting at a corner
    that turns the contour by ``turn_deg`` degrees has the curvature of Fig. 9 equal to
    ``ratio * L``.

    Parameters
    ----------
    turn_deg : float
        Turning angle of the corner, degrees.

    Returns
    -------
    float
        Curvature divided by the window length (0.063 for 60 deg, 0.089 for 90 deg).
    """
    t = np.linspace(0.0, 0.5, 501)
    a = np.radians(turn_deg)
    pts = np.vstack(
        [
            np.column_stack([-t[::-1], 0 * t]),
            np.column_stack([t[1:] * np.cos(a), t[1:] * np.sin(a)]),
        ]
    )
    return float(fit_line(pts)[2])


def check_turn(turn_deg: object) -> float:
    """Validate the curvature threshold's corner angle, degrees in (0, MAX_TURN_DEG].

    Above ``MAX_TURN_DEG`` the curvature of a corner decreases again (a hairpin fits a
    line well), so a larger angle would not mean a looser threshold.

    Parameters
    ----------
    turn_deg : object
        The value received.

    Returns
    -------
    float

    Raises
    ------
    PlannerError
        When it is not a number in (0, MAX_TURN_DEG].
    """
    value = check_positive("curvature_turn_deg", turn_deg)
    if value > MAX_TURN_DEG:
        raise PlannerError(
            f"curvature_turn_deg must be in (0, {MAX_TURN_DEG:g}] degrees, received {turn_deg!r}"
        )
    return value


def window_curvature_limit(prep: PreparedTask, turn_deg: float) -> float:
    """Curvature threshold, mm, for the finger-width stretch centred on a contact.

    Parameters
    ----------
    prep : PreparedTask
        Supplies the stretch length (the line-fit window of ``prep.lines_initial``).
    turn_deg : float
        The threshold as a corner turning angle (:func:`corner_curvature_ratio`).

    Returns
    -------
    float
    """
    window = 2 * prep.lines_initial.half_window * prep.spacing_initial
    return corner_curvature_ratio(turn_deg) * window


@dataclass(frozen=True)
class HeuristicOptions:
    """Settings of the heuristic cascade (defaults from the paper where it fixes them).

    Attributes
    ----------
    variant : {"robust", "literal"}
        See :mod:`planner.heuristic.variants`.
    points : int
        Points on each resampled contour.
    samples_per_region : int
        F3 directions sampled in F3's region in the accurate stage: evenly spaced
        points of the region plus its point farthest from the target. F1's region is
        sampled with ``planner.heuristic.accurate.F1_SAMPLES_PER_F3`` times as many
        points (every point of a finger-width region at the default resolution).
    curvature_turn_deg : float
        Curvature threshold, expressed as the turning angle of a corner: a region is
        rejected when its best-fit-line curvature exceeds that of a corner turning by
        this many degrees at the middle of a window of the same arc length
        (:func:`corner_curvature_ratio`). 60 deg rejects the corners of a rectangular
        sponge (90 deg) and arcs tighter than about half a finger width in radius,
        and keeps gently curved sides; the paper's threshold was set empirically.
    threshold : float or None
        Region distance threshold in mm, > 0: target points farther than this from the
        initial contour make the grasp regions (paper III-D), and only this threshold is
        tried. None: the variant's schedule, from the paper's mean distance; the robust
        one lowers it down to 0 when nothing is found
        (:meth:`planner.heuristic.variants.RobustVariant.thresholds`), so
        ``details.threshold`` may be 0 although 0 is refused here.
    max_grasps : int
        Grasps returned at most.
    refine : int
        After the sampled search, the triples of this many best grasps are searched
        again with every point of F3's region (0 disables the refinement).
    """

    variant: str = "robust"
    points: int = 360
    samples_per_region: int = 6
    curvature_turn_deg: float = 60.0
    threshold: float | None = None
    max_grasps: int = 10
    refine: int = 3

    def __post_init__(self) -> None:
        check_choice("variant", self.variant, VARIANTS)
        check_count("samples_per_region", self.samples_per_region, 1, most=MAX_POINTS)
        check_count("points", self.points, 24, most=MAX_POINTS)
        check_count("max_grasps", self.max_grasps, 1)
        check_count("refine", self.refine, 0, most=100)
        check_turn(self.curvature_turn_deg)
        if self.threshold is not None:
            # a distance between contours: at or below 0 every target point would be
            # "far", leaving no support region and the paper's regions meaningless
            value = check_positive("threshold (region distance, mm, or None)", self.threshold)
            object.__setattr__(self, "threshold", value)
