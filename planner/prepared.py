"""Per-task geometry computed once and shared by every planner.

Both contours of a :class:`~planner.types.Task` are resampled to points equally spaced by
arc length, starting from the vertex of :func:`planner.geometry.anchor_index` (the vertex
farthest from the palm centre), so that the start index and the point order of the input
change nothing; and the maps that the heuristic cascade, the exhaustive baseline and the
convex planner all read are computed once: the initial-to-target distance projected on
the target contour (paper III-D, Fig. 6), the same distance on the initial contour, the
push/pull side of every point in polar coordinates about the palm centre, and the
finger-width best-fit lines (normals and curvature, Fig. 9) around every point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hand import BarrettHand
from planner.geometry import (
    anchor_index,
    arc_lengths,
    fit_line,
    nearest_on_contour,
    perimeter,
    polar_from_cartesian,
    radial_hits,
    resample,
)
from planner.types import Task
from planner.validation import check_count

__all__ = [
    "MAX_POINTS",
    "LineFits",
    "PreparedTask",
    "anchored_resample",
    "prepare_task",
    "window_line_fits",
]

#: Most points on a resampled contour: the paper uses 360; the cascade's region search
#: grows with the square of this, so 10**7 would run for hours.
MAX_POINTS = 5000


def anchored_resample(contour: np.ndarray, centre: np.ndarray, points: int) -> np.ndarray:
    """Resample a contour to ``points`` equally spaced points from its anchor vertex.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed counter-clockwise contour, mm.
    centre : ndarray, shape (2,)
        Palm centre, mm (the anchor is the vertex farthest from it,
        :func:`planner.geometry.anchor_index`).
    points : int
        Number of output points.

    Returns
    -------
    ndarray, shape (points, 2)
        The same points whatever the start index of ``contour``.
    """
    start = anchor_index(contour, centre)
    return resample(np.roll(contour, -start, axis=0), points)


@dataclass(frozen=True)
class LineFits:
    """Best-fit straight lines of finger-width windows centred on every contour point.

    Attributes
    ----------
    normals : ndarray, shape (N, 2)
        Inward unit normals of the lines (perpendicular to the line, on the side of the
        contour's own inward normal).
    curvature : ndarray, shape (N,)
        Mean point-to-line distance of each window, mm (Fig. 9).
    half_window : int
        Points on each side of the centre point in a window.
    """

    normals: np.ndarray
    curvature: np.ndarray
    half_window: int


@dataclass(frozen=True)
class PreparedTask:
    """Resampled contours and the maps derived from them (see module docstring).

    Attributes
    ----------
    task : Task
        The task as given.
    initial, target : ndarray, shape (N, 2), (M, 2)
        Resampled contours, mm, counter-clockwise.
    spacing_initial, spacing_target : float
        Arc length between consecutive points, mm.
    s_initial : ndarray, shape (N,)
        Arc-length position of each initial point, mm.
    perimeter_initial : float
        Perimeter of the initial contour, mm.
    distance_target : ndarray, shape (M,)
        Distance from each target point to the initial contour, mm (Fig. 6).
    distance_initial : ndarray, shape (N,)
        Distance from each initial point to the target contour, mm.
    pull_target : ndarray of bool, shape (M,)
        Target points farther from the palm centre than the initial contour at the same
        polar angle (pulling would be needed there).
    theta_initial, theta_target : ndarray
        Polar angles about the palm centre, rad in [0, 2 pi).
    rays_initial : ndarray, shape (N, 2)
        Unit vectors ``(cos, sin)(theta_initial)``.
    lines_initial : LineFits
        Finger-width best-fit lines around every initial point (those of the target are
        computed where needed by :meth:`target_lines`).
    finger_width : float
        Window arc length of the line fits, mm.
    """

    task: Task
    initial: np.ndarray
    target: np.ndarray
    spacing_initial: float
    spacing_target: float
    s_initial: np.ndarray
    perimeter_initial: float
    distance_target: np.ndarray
    distance_initial: np.ndarray
    pull_target: np.ndarray
    theta_initial: np.ndarray
    theta_target: np.ndarray
    rays_initial: np.ndarray
    lines_initial: LineFits
    finger_width: float

    @property
    def centre(self) -> np.ndarray:
        """Palm centre, mm."""
        return self.task.centre

    def target_lines(self, at: np.ndarray) -> LineFits:
        """Finger-width best-fit lines of the target contour centred on points ``at``."""
        return window_line_fits(self.target, self.spacing_target, self.finger_width, at)

    def pull_initial(self) -> np.ndarray:
        """Initial points nearer to the palm centre than the target at their polar angle.

        Returns
        -------
        ndarray of bool, shape (N,)
            True where pushing cannot reach the target (pulling would be needed).
        """
        return _pull_flags(self.initial, self.target, self.centre, points_outside=False)

    @property
    def largest_gap(self) -> float:
        """Largest distance between the two contours, both ways, mm.

        The larger of the farthest target point from the initial contour and the
        farthest initial point from the target contour (the Hausdorff distance of the
        resampled contours): a target that lies along only part of the object (a strip
        to be shortened) has a small gap one way and a large one the other.
        """
        return float(max(self.distance_target.max(), self.distance_initial.max()))

    @property
    def match_tolerance(self) -> float:
        """One sampling step, the larger of the two contours', mm: gaps below it are not
        resolved by the resampled contours."""
        return float(max(self.spacing_initial, self.spacing_target))

    def already_matches(self) -> bool:
        """Whether the target already matches the object (nothing to reshape).

        True when no target point is farther from the initial contour, and no initial
        point farther from the target contour, than :attr:`match_tolerance`.

        Returns
        -------
        bool
        """
        return self.largest_gap <= self.match_tolerance


def window_line_fits(
    contour: np.ndarray, spacing: float, width: float, at: np.ndarray | None = None
) -> LineFits:
    """Best-fit lines of windows of arc length ``width`` centred on contour points.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed counter-clockwise contour with equally spaced points.
    spacing : float
        Arc length between points, mm.
    width : float
        Window arc length (the finger width), mm.
    at : ndarray of int, optional
        Centre points of the windows (every point if None).

    Returns
    -------
    LineFits
        Inward normals, curvature (mean distance to the line) and the half window, one
        row per centre point.
    """
    n = contour.shape[0]
    k = int(np.clip(round(0.5 * width / spacing), 1, (n - 1) // 2))
    centres = np.arange(n) if at is None else np.asarray(at, dtype=np.int64).reshape(-1)
    idx = (centres[:, None] + np.arange(-k, k + 1)[None, :]) % n
    _, direction, curvature = fit_line(contour[idx])
    normals = np.column_stack([-direction[:, 1], direction[:, 0]])
    chord = contour[idx[:, -1]] - contour[idx[:, 0]]
    inward = np.column_stack([-chord[:, 1], chord[:, 0]])
    flip = np.einsum("ij,ij->i", normals, inward) < 0.0
    normals[flip] *= -1.0
    return LineFits(normals=normals, curvature=curvature, half_window=k)


def _pull_flags(
    points: np.ndarray, other: np.ndarray, centre: np.ndarray, points_outside: bool
) -> np.ndarray:
    """Compare each point's radius with ``other``'s outermost radius at the same angle.

    Where the ray from the centre misses ``other``, pushing cannot reach it: the point is
    flagged (as pulling needed) in both directions.
    """
    r, theta = polar_from_cartesian(points, centre)
    missed = np.inf if not points_outside else 0.0
    r_other = np.nan_to_num(radial_hits(other, centre, theta), nan=missed)
    return r > r_other if points_outside else r < r_other


def prepare_task(task: Task, hand: BarrettHand | None = None, *, points: int = 360) -> PreparedTask:
    """Resample a task and compute the maps shared by the planners.

    Parameters
    ----------
    task : Task
        Initial and target contours in mm and the palm centre.
    hand : BarrettHand, optional
        Supplies the finger width of the line-fit windows (default hand if None).
    points : int
        Number of equally spaced points on each resampled contour (24 to
        :data:`MAX_POINTS`).

    Returns
    -------
    PreparedTask
    """
    hand = hand or BarrettHand()
    check_count("points", points, 24, most=MAX_POINTS)
    initial = anchored_resample(task.initial, task.centre, int(points))
    target = anchored_resample(task.target, task.centre, int(points))
    per_i = perimeter(initial)
    per_t = perimeter(target)
    sp_i = per_i / initial.shape[0]
    sp_t = per_t / target.shape[0]
    centre = task.centre
    theta_i = polar_from_cartesian(initial, centre)[1]
    dist_t = nearest_on_contour(target, initial)[0]
    dist_i = nearest_on_contour(initial, target)[0]
    return PreparedTask(
        task=task,
        initial=initial,
        target=target,
        spacing_initial=sp_i,
        spacing_target=sp_t,
        s_initial=arc_lengths(initial),
        perimeter_initial=per_i,
        distance_target=dist_t,
        distance_initial=dist_i,
        pull_target=_pull_flags(target, initial, centre, points_outside=True),
        theta_initial=theta_i,
        theta_target=polar_from_cartesian(target, centre)[1],
        rays_initial=np.column_stack([np.cos(theta_i), np.sin(theta_i)]),
        lines_initial=window_line_fits(initial, sp_i, hand.finger_width),
        finger_width=hand.finger_width,
    )
