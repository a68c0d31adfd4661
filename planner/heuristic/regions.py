"""Grasp regions (paper III-D, Fig. 6 and Fig. 7).

On the target contour, the points whose distance to the initial contour exceeds the
mean of that distance form contiguous regions. Regions (or their parts) where the target
lies farther from the palm centre than the initial contour would need pulling and are
eliminated. What is left is split into sub-regions matching the finger width, and each
sub-region is associated with the initial contour by the same interval of polar angles
about the palm centre (Fig. 7c).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.geometry import angle_in_interval, fit_line, wrap_angle
from planner.prepared import PreparedTask
from planner.validation import check_choice

__all__ = [
    "MAX_REGIONS",
    "MAX_SUPPORT",
    "SUBDIVISIONS",
    "Regions",
    "angular_interval",
    "circular_runs",
    "find_regions",
    "subdivide",
]


SUBDIVISIONS = ("disjoint", "overlapping")
MAX_REGIONS = 32  # grasp regions at most: the triples grow as its cube
MAX_SUPPORT = 16  # support regions at most


@dataclass(frozen=True)
class Regions:
    """Sub-regions of the target contour and their associated initial regions.

    Attributes
    ----------
    threshold : float
        Distance threshold, mm (the mean of the target distance map by default).
    pull_runs : list of ndarray
        Target-point indices of the parts eliminated because pulling would be needed.
    target_idx : list of ndarray
        Target-point indices of each sub-region.
    initial_idx : list of ndarray
        Initial-point indices of each associated initial region.
    start, width : ndarray, shape (R,)
        Counter-clockwise polar-angle interval of each sub-region about the palm centre,
        rad.
    mid : ndarray, shape (R,)
        Central angle of each sub-region, rad (the theta_i of Algorithm 1).
    normals : ndarray, shape (R, 2)
        Inward unit normal of the best-fit line through each initial region (III-E).
    curvature : ndarray, shape (R,)
        Best-fit-line curvature of each initial region, mm (Fig. 9).
    centre_points : ndarray, shape (R, 2)
        Central point of each initial region, mm.
    primary : ndarray of bool, shape (R,)
        True for grasp regions (above the threshold), False for support regions.
    """

    threshold: float
    pull_runs: list[np.ndarray]
    target_idx: list[np.ndarray]
    initial_idx: list[np.ndarray]
    start: np.ndarray
    width: np.ndarray
    mid: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray
    centre_points: np.ndarray
    primary: np.ndarray

    def __len__(self) -> int:
        return len(self.target_idx)

    @property
    def n_primary(self) -> int:
        """Number of grasp regions (support regions excluded)."""
        return int(self.primary.sum())


def circular_runs(mask: np.ndarray) -> list[np.ndarray]:
    """Maximal runs of True in a circular boolean array.

    Parameters
    ----------
    mask : ndarray of bool, shape (N,)
        Flags along a closed contour.

    Returns
    -------
    list of ndarray of int
        Indices of each run in contour order; a run crossing index 0 is kept whole.
    """
    n = mask.size
    if n == 0 or not mask.any():
        return []
    if mask.all():
        return [np.arange(n)]
    shift = int(np.argmin(mask))  # a False position: start the scan right after it
    rolled = np.roll(mask, -shift)
    edges = np.diff(np.concatenate([[0], rolled.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1)
    return [(np.arange(a, b) + shift) % n for a, b in zip(starts, stops, strict=True)]


def subdivide(
    run: np.ndarray, points_per_finger: int, mode: str, stride: int | None = None
) -> list[np.ndarray]:
    """Split a run of contour indices into finger-width sub-regions.

    Parameters
    ----------
    run : ndarray of int
        Contiguous indices.
    points_per_finger : int
        Number of points covering one finger width.
    mode : {"disjoint", "overlapping"}
        ``"disjoint"``: consecutive pieces of about one finger width, the paper's
        literal reading. ``"overlapping"``: finger-width windows every half finger width,
        so that a finger may sit anywhere along the run.

    stride : int, optional
        Points between the starts of overlapping windows (half a finger width if None).

    Returns
    -------
    list of ndarray of int
    """
    check_choice("mode", mode, SUBDIVISIONS)
    n = run.size
    w = max(1, int(points_per_finger))
    if n <= w:
        return [run]
    if mode == "disjoint":
        pieces = max(1, int(round(n / w)))
        bounds = np.linspace(0, n, pieces + 1).round().astype(int)
        return [run[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]
    stride = max(1, w // 2) if stride is None else max(1, int(stride))
    starts = list(range(0, n - w + 1, stride))
    if starts[-1] != n - w:
        starts.append(n - w)
    return [run[a : a + w] for a in starts]


def angular_interval(theta: np.ndarray) -> tuple[float, float]:
    """Smallest counter-clockwise interval holding angles ordered along a contour.

    Parameters
    ----------
    theta : ndarray, shape (K,)
        Polar angles, rad, in contour order.

    Returns
    -------
    start, width : float
        Interval start in [0, 2 pi) and its width, rad.
    """
    rel = np.cumsum(np.concatenate([[0.0], wrap_angle(np.diff(theta))]))
    lo, hi = float(rel.min()), float(rel.max())
    return float(np.mod(theta[0] + lo, 2.0 * np.pi)), hi - lo


def _associate(prep: PreparedTask, inside: np.ndarray, mid: float) -> np.ndarray:
    """Initial-contour points flagged ``inside`` the polar interval: the outermost run."""
    idx = np.flatnonzero(inside)
    if idx.size and idx[-1] - idx[0] + 1 == idx.size:
        return idx  # one run that does not cross index 0 (the usual case)
    runs = circular_runs(inside)
    if not runs:
        gap = np.abs(wrap_angle(prep.theta_initial - mid))
        return np.array([int(np.argmin(gap))])
    if len(runs) == 1:
        return runs[0]
    d = prep.initial - prep.centre
    radius = [float(np.hypot(d[r, 0], d[r, 1]).mean()) for r in runs]
    return runs[int(np.argmax(radius))]


def _windows(
    runs: list[np.ndarray], cap: int, per_finger: int, subdivision: str, dist: np.ndarray
) -> list[np.ndarray]:
    """Finger-width windows over runs of target points, at most ``cap`` of them.

    Half-finger-width steps, or longer ones so that at most ``cap`` windows result (a run
    of n points gives at most (n - w) / stride + 2 windows); should there still be more,
    the ``cap`` farthest from the initial contour (``dist``) are kept.
    """
    total = sum(max(0, r.size - per_finger) for r in runs)
    slots = cap - 2 * len(runs)
    stride = max(per_finger // 2, -(-total // slots) if slots > 0 else total + 1)
    out = [w for r in runs for w in subdivide(r, per_finger, subdivision, stride)]
    if len(out) > cap:
        far = np.argsort([-dist[w].mean() for w in out], kind="stable")[:cap]
        out = [out[i] for i in sorted(far)]
    return out


def _angular_extents(
    prep: PreparedTask, target_idx: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Start and width (rad) of each target region's polar interval about the palm centre.

    A region spans at least the angle of one contour step (a one-point region would
    otherwise have no width and fail every equal-angle test).
    """
    r = len(target_idx)
    start = np.empty(r)
    width = np.empty(r)
    radius = np.hypot(*(prep.target - prep.centre).T)
    for i, idx in enumerate(target_idx):
        start[i], width[i] = angular_interval(prep.theta_target[idx])
        least = min(prep.spacing_target / max(radius[idx].mean(), 1e-9), 0.5 * np.pi)
        if width[i] < least:
            start[i] -= 0.5 * (least - width[i])
            width[i] = least
    return start, width


def _region_line(
    prep: PreparedTask, ini: np.ndarray, region_lines: bool
) -> tuple[np.ndarray, float]:
    """Inward normal and curvature of an initial region: of its own best-fit line, or
    (``region_lines`` False, or a one-point region) of the stretch at its middle point."""
    if region_lines and ini.size >= 2:
        _, direction, curvature = fit_line(prep.initial[ini])
        normal = np.array([-direction[1], direction[0]])
        if normal @ prep.lines_initial.normals[ini[ini.size // 2]] < 0.0:
            normal = -normal
        return normal, float(curvature)
    middle = ini[ini.size // 2]
    return prep.lines_initial.normals[middle], float(prep.lines_initial.curvature[middle])


def find_regions(
    prep: PreparedTask,
    finger_width: float,
    *,
    subdivision: str = "overlapping",
    threshold: float | None = None,
    support: bool = False,
    region_lines: bool = True,
) -> Regions:
    """Grasp regions on the target contour and their initial counterparts (III-D).

    Parameters
    ----------
    prep : PreparedTask
        Resampled task with its distance maps.
    finger_width : float
        Arc length of a sub-region, mm.
    subdivision : {"overlapping", "disjoint"}
        How runs are split into finger-width sub-regions (see :func:`subdivide`).
    threshold : float, optional
        Distance threshold in mm; the mean of the target distance map if None.
    support : bool
        Also return support regions: finger-width windows over the rest of the
        push-only target contour (at or below the threshold), listed after the grasp
        regions with ``primary`` False. A Barrett grasp often needs one finger away from
        the far-apart stretches to satisfy the equal-angle constraint.

    Returns
    -------
    Regions
        Possibly empty (``len == 0``) when no target point is both above the threshold
        and reachable by pushing.
    """
    check_choice("subdivision", subdivision, SUBDIVISIONS)
    dist = prep.distance_target
    thr = float(dist.mean()) if threshold is None else float(threshold)
    above = dist > thr
    pull_runs = circular_runs(above & prep.pull_target)
    push_runs = circular_runs(above & ~prep.pull_target)
    per_finger = max(1, int(round(finger_width / prep.spacing_target)))
    target_idx = _windows(push_runs, MAX_REGIONS, per_finger, subdivision, dist)
    n_primary = len(target_idx)
    if support and n_primary:
        rest = circular_runs(~above & ~prep.pull_target)
        target_idx += _windows(rest, MAX_SUPPORT, per_finger, subdivision, dist)
    start, width = _angular_extents(prep, target_idx)
    r = len(target_idx)
    inside = angle_in_interval(prep.theta_initial[None, :], start[:, None], width[:, None])
    initial_idx: list[np.ndarray] = []
    normals = np.empty((r, 2))
    curvature = np.empty(r)
    centre_points = np.empty((r, 2))
    for i in range(r):
        ini = _associate(prep, inside[i], start[i] + 0.5 * width[i])
        initial_idx.append(ini)
        normals[i], curvature[i] = _region_line(prep, ini, region_lines)
        pts = prep.initial[ini]
        centre_points[i] = pts[pts.shape[0] // 2]
    return Regions(
        threshold=thr,
        pull_runs=pull_runs,
        target_idx=target_idx,
        initial_idx=initial_idx,
        start=np.mod(start, 2.0 * np.pi),
        width=width,
        mid=np.mod(start + 0.5 * width, 2.0 * np.pi),
        normals=normals,
        curvature=curvature,
        centre_points=centre_points,
        primary=np.arange(r) < n_primary,
    )
