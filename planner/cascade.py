"""The heuristic grasp-selection cascade of the paper (III-D to III-F).

Stages, from the cheapest to the dearest, each removing candidates:

0. grasp regions on the target contour and their initial counterparts (III-D);
1. Algorithm 1 on every triple of regions (Barrett equal-angle constraint);
2. vector closure: ``phi >= 90 deg`` (III-E);
3. curvature: every initial region flatter than a threshold (Fig. 9);
4. accurate grasps: for every F3 direction in F3's region and every point of F1's
   region, ``phi`` and ``y(phi)`` from eq. (4)-(8); F2's path, seen from the convergence
   point, must fall inside F2's region, where it gives F2's contact;
5. friction cones: ``beta < alpha`` at the three contacts, with the normal of the
   region's best-fit line and the force toward the convergence point (Fig. 10);
6. ranking (III-F, :mod:`planner.selection`).

Stages 4 and 5 run by branch and bound: triples are evaluated in order of an upper
bound on their total distance, and the remaining ones are skipped once none can beat
or tie the best grasp found (``details["pruned triples"]``). The best grasp is exact
for the sampled search; the runners-up are the best among the evaluated triples.

Two variants. ``"literal"`` is the paper as written: disjoint finger-width sub-regions,
Algorithm 1 on their central angles with ``tau`` = half the largest range, curvature and
normals of each region's best-fit line. It finds nothing on many tasks where grasps
exist, because region centres rarely satisfy the equal-angle test. ``"robust"``
(default) differs where the literal reading is too coarse:

* sub-regions are finger-width windows every half finger width (a finger may sit
  anywhere along a region);
* besides the grasp regions, support regions (finger-width windows over the rest of the
  push-only target contour) may hold one of the three fingers: the Barrett equal-angle
  constraint often leaves no triple of far-apart regions, while two fingers on them and
  the third one holding elsewhere reshape almost as much (the exhaustive baseline's best
  grasps are mostly of that kind);
* Algorithm 1 accepts a triple when fingers placed anywhere inside the regions' angular
  intervals satisfy the equal-angle constraint (:func:`planner.candidates.interval_triples`);
* the curvature stage keeps regions that hold a flat finger-width stretch, and after the
  accurate stage each contact's own finger-width stretch (centred on the contact) must
  be flatter than the threshold; its best-fit line gives the normal for the friction
  test, as in the exhaustive baseline;
* when nothing survives with the paper's threshold, the threshold is lowered
  (see :func:`plan_heuristic`).

``shapegrasp bench planner`` reports how often each variant finds a grasp and how close
it comes to the exhaustive baseline.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

from hand import BarrettHand
from planner.candidates import Triples, interval_triples, literal_triples
from planner.contour import fit_line
from planner.prepared import PreparedTask, prepare_task
from planner.regions import Regions, find_regions
from planner.selection import (
    GraspArrays,
    friction_angles,
    interpolate_on_contour,
    rank_and_build,
    separated,
)
from planner.stagelog import StageLog
from planner.task import PlanResult, Task

VARIANTS = ("robust", "literal")
MAX_TURN_DEG = 120.0
F1_SAMPLES_PER_F3 = 3
BATCH_TRIPLES = 32
HALF_PI = 0.5 * np.pi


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


@dataclass(frozen=True)
class HeuristicOptions:
    """Settings of the heuristic cascade (defaults from the paper where it fixes them).

    Attributes
    ----------
    variant : {"robust", "literal"}
        See the module docstring.
    points : int
        Points on each resampled contour.
    samples_per_region : int
        F3 directions sampled in F3's region in the accurate stage: evenly spaced
        points of the region plus its point farthest from the target. F1's region is
        sampled with ``F1_SAMPLES_PER_F3`` times as many points (every point of a
        finger-width region at the default resolution).
    curvature_turn_deg : float
        Curvature threshold, expressed as the turning angle of a corner: a region is
        rejected when its best-fit-line curvature exceeds that of a corner turning by
        this many degrees at the middle of a window of the same arc length
        (:func:`corner_curvature_ratio`). 60 deg rejects the corners of a rectangular
        sponge (90 deg) and arcs tighter than about half a finger width in radius,
        and keeps gently curved sides; the paper's threshold was set empirically.
    threshold : float or None
        Region distance threshold in mm; the mean distance (paper III-D) if None.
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
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, received {self.variant!r}")
        check_count("samples_per_region", self.samples_per_region, 1)
        check_count("points", self.points, 24)
        check_count("max_grasps", self.max_grasps, 1)
        check_count("refine", self.refine, 0)
        check_turn(self.curvature_turn_deg)
        if self.threshold is not None and not np.isfinite(self.threshold):
            raise ValueError(f"threshold must be finite mm or None, received {self.threshold!r}")


def check_count(name: str, value: object, least: int) -> int:
    """Validate an integer option; raise ValueError saying expected vs received."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        raise ValueError(f"{name} must be an integer >= {least}, received {value!r}")
    return int(value)


def check_turn(turn_deg: object) -> float:
    """Validate the curvature threshold's corner angle, degrees in (0, MAX_TURN_DEG].

    Above ``MAX_TURN_DEG`` the curvature of a corner decreases again (a hairpin fits a
    line well), so a larger angle would not mean a looser threshold.
    """
    try:
        value = float(turn_deg)
    except (TypeError, ValueError):
        raise ValueError(f"curvature_turn_deg must be a number, received {turn_deg!r}") from None
    if not (0.0 < value <= MAX_TURN_DEG):
        raise ValueError(
            f"curvature_turn_deg must be in (0, {MAX_TURN_DEG:g}] degrees, received {turn_deg!r}"
        )
    return value


def region_arc_length(prep: PreparedTask, regions: Regions) -> np.ndarray:
    """Arc length of each initial region, mm, shape (R,)."""
    return np.array([max(1, idx.size - 1) * prep.spacing_initial for idx in regions.initial_idx])


def _padded(index_lists: list[np.ndarray]) -> np.ndarray:
    """Index lists as one (R, L) array padded with -1."""
    size = max((r.size for r in index_lists), default=0)
    out = np.full((len(index_lists), size), -1, dtype=np.int64)
    for i, r in enumerate(index_lists):
        out[i, : r.size] = r
    return out


def _sampled(full: np.ndarray, width: int, peak: np.ndarray) -> np.ndarray:
    """Each row of a padded index array sampled to ``width`` evenly spaced entries plus
    the entry where ``peak`` (a per-point score) is largest; shorter rows kept whole."""
    count = (full >= 0).sum(axis=1)
    if full.shape[1] <= width:
        return full
    even = np.rint(np.linspace(0.0, 1.0, width)[None, :] * (count[:, None] - 1)).astype(int)
    score = np.where(full >= 0, peak[np.maximum(full, 0)], -np.inf)
    cols = np.column_stack([even, np.argmax(score, axis=1)])
    rows = np.take_along_axis(full, cols, axis=1)
    short = count <= width
    rows[short] = -1
    rows[short, :width] = full[short, :width]
    return rows


@dataclass(frozen=True)
class RegionSamples:
    """Initial-contour points of every region as (R, L) index arrays padded with -1.

    Attributes
    ----------
    f3 : ndarray of int
        F3 candidates: ``samples`` evenly spaced points plus the region's point farthest
        from the target.
    f1 : ndarray of int
        F1 candidates: the same with ``F1_SAMPLES_PER_F3`` times as many points.
    full : ndarray of int
        Every point, in contour order (F2's polyline).
    """

    f3: np.ndarray
    f1: np.ndarray
    full: np.ndarray

    @classmethod
    def build(cls, prep: PreparedTask, regions: Regions, samples: int | None) -> RegionSamples:
        """Sample every region once for the accurate stage (every point if None)."""
        peak = prep.distance_initial
        full = _padded(regions.initial_idx)
        if samples is None:
            return cls(f3=full, f1=full, full=full)
        return cls(
            f3=_sampled(full, samples, peak),
            f1=_sampled(full, F1_SAMPLES_PER_F3 * samples, peak),
            full=full,
        )


def accurate_grasps(
    prep: PreparedTask,
    regions: Regions,
    triples: Triples,
    hand: BarrettHand,
    samples: int | RegionSamples,
    *,
    contact_lines: bool = False,
) -> tuple[GraspArrays, np.ndarray]:
    """Stage 4: exact spread, convergence point and contacts inside each triple's regions.

    For each triple, every sampled initial point of F3's region gives ``theta_c`` (its
    polar angle about the palm centre; F3's contact is that point) and every point of
    F1's region lying clockwise of F3 gives ``phi`` and ``y(phi)`` by
    :meth:`hand.BarrettHand.solve_spread`. F2's direction ``theta_c + phi`` from the
    convergence point must lie inside the polar interval, about the convergence point,
    of F2's region; F2's contact is the outermost intersection of its path with that
    region. Grasps with ``phi < 90 deg`` fail vector closure and are dropped.

    Parameters
    ----------
    prep : PreparedTask
    regions : Regions
    triples : Triples
    hand : BarrettHand
    samples : int or RegionSamples
        F3 directions sampled evenly in F3's region, plus the region's point farthest
        from the target; F1's region is sampled the same way with
        ``F1_SAMPLES_PER_F3 * samples`` points (every point of a finger-width region).
        A :class:`RegionSamples` built once may be passed instead.
    contact_lines : bool
        False (the paper): normals and curvature from the best-fit line of each region.
        True: from the finger-width stretch centred on each contact, as the exhaustive
        baseline evaluates them.

    Returns
    -------
    arrays : GraspArrays
        With ``beta``, ``normals`` and total ``curvature`` from the chosen lines.
    curvature : ndarray, shape (K, 3)
        Curvature of each finger's line, mm.
    """
    if not isinstance(samples, RegionSamples):
        samples = RegionSamples.build(prep, regions, samples)
    sampled, dense, full = samples.f3, samples.f1, samples.full
    pts = prep.initial
    centre = prep.centre
    k = len(triples)
    s3, s1 = sampled.shape[1], dense.shape[1]
    i3 = np.broadcast_to(sampled[triples.f3][:, :, None], (k, s3, s1))
    i1 = np.broadcast_to(dense[triples.f1][:, None, :], (k, s3, s1))
    tri = np.broadcast_to(np.arange(k)[:, None, None], (k, s3, s1))
    # F1 must lie clockwise of F3's direction (cross(e_c, p1 - centre) < 0).
    ray = prep.rays_initial
    rel = pts - centre
    cross = ray[i3, 0] * rel[i1, 1] - ray[i3, 1] * rel[i1, 0]
    ok = (i3 >= 0) & (i1 >= 0) & (cross < 0.0)
    i3, i1, tri = i3[ok], i1[ok], tri[ok]
    theta_c = prep.theta_initial[i3]
    p1 = pts[i1]
    phi, y = hand.solve_spread(theta_c, p1, centre)
    ok = np.isfinite(phi) & (phi >= HALF_PI) & (phi < np.pi - 1e-9)
    tri, i3, i1, theta_c, phi, y, p1 = (a[ok] for a in (tri, i3, i1, theta_c, phi, y, p1))
    p3 = pts[i3]
    conv = centre + y[:, None] * ray[i3]
    # F2: its direction from the convergence point must cross F2's region.
    reg2 = triples.f2[tri]
    ang2 = theta_c + phi
    u2 = np.column_stack([np.cos(ang2), np.sin(ang2)])
    p2, edge2, t2 = _ray_polyline(conv, u2, pts, full, reg2)
    sel = np.arange(p2.shape[0])
    hit = np.isfinite(p2[:, 0])
    if hit.any():
        # Two fingertips cannot touch the contour closer than a finger width apart.
        trio = np.stack([p1[hit], p2[hit], pts[i3[hit]]], axis=1)
        hit[np.flatnonzero(hit)[~separated(trio, hand.finger_width)]] = False
    sel, p2, edge2, t2 = sel[hit], p2[hit], edge2[hit], t2[hit]
    tri, i3, i1, theta_c, phi, conv, p3, p1 = (
        a[sel] for a in (tri, i3, i1, theta_c, phi, conv, p3, p1)
    )
    f1, f2, f3 = triples.f1[tri], triples.f2[tri], triples.f3[tri]
    contacts = np.stack([p1, p2, p3], axis=1)
    if contact_lines:
        n = pts.shape[0]
        vertex = np.column_stack([i1, np.where(t2 < 0.5, edge2, (edge2 + 1) % n), i3])
        normals = prep.lines_initial.normals[vertex]
        curvature = prep.lines_initial.curvature[vertex]
    else:
        regs = np.column_stack([f1, f2, f3])
        normals = regions.normals[regs]
        curvature = regions.curvature[regs]
    dist = prep.distance_initial
    distance = dist[i1] + interpolate_on_contour(dist, edge2, t2) + dist[i3]
    centres = np.stack(
        [regions.centre_points[f1], regions.centre_points[f2], regions.centre_points[f3]], axis=1
    )
    arrays = GraspArrays(
        theta_c=np.mod(theta_c, 2.0 * np.pi),
        phi=phi,
        convergence=conv,
        contacts=contacts,
        normals=normals,
        beta=friction_angles(contacts, normals, conv),
        distance=distance,
        curvature=curvature.sum(axis=1),
        centre_offset=np.linalg.norm(contacts - centres, axis=-1).mean(axis=1),
        regions=np.column_stack([f1, f2, f3]),
    )
    return arrays, curvature


def _ray_polyline(
    origins: np.ndarray,
    directions: np.ndarray,
    pts: np.ndarray,
    rows: np.ndarray,
    which: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Crossing of each ray with its own open polyline ``pts[rows[which[k]]]``.

    ``rows`` holds one polyline of contour indices per row, padded with -1.

    The polyline runs counter-clockwise as seen from the ray's origin, so
    ``cross(u, p - origin)`` is <= 0 at its first point and > 0 at its last one when the
    ray passes through it; a crossing segment is found by bisection on that sign (the
    polyline's own order), and the crossing must lie in front of the origin.

    Returns the points (K, 2) (NaN on a miss), the contour edge index (K,) of the hit
    (edge i joins contour vertices i and i + 1) and the position on that edge (K,).
    """
    k = origins.shape[0]
    n = pts.shape[0]
    points = np.full((k, 2), np.nan)
    edge = np.zeros(k, dtype=np.int64)
    pos = np.zeros(k)
    if k == 0 or rows.shape[1] < 2:
        return points, edge, pos
    width = rows.shape[1]
    flat = rows.reshape(-1)
    base = which * width
    last = (rows >= 0).sum(axis=1)[which] - 1
    px, py = pts[:, 0], pts[:, 1]
    ox, oy = origins[:, 0], origins[:, 1]
    ux, uy = directions[:, 0], directions[:, 1]

    def cross(v, rows_k):
        return ux[rows_k] * (py[v] - oy[rows_k]) - uy[rows_k] * (px[v] - ox[rows_k])

    every = np.arange(k)
    first_v = flat[base]
    last_v = flat[base + np.maximum(last, 0)]
    found = np.flatnonzero(
        (last > 0) & (cross(first_v, every) <= 0.0) & (cross(last_v, every) > 0.0)
    )
    lo = np.zeros(found.size, dtype=np.int64)
    hi = last[found]
    fb = base[found]
    while True:
        open_ = hi - lo > 1
        if not open_.any():
            break
        mid = (lo + hi) // 2
        right = cross(flat[fb + mid], found) <= 0.0
        lo = np.where(open_ & right, mid, lo)
        hi = np.where(open_ & ~right, mid, hi)
    va, vb = flat[fb + lo], flat[fb + hi]
    c0, c1 = cross(va, found), cross(vb, found)
    s = c0 / (c0 - c1)
    hx = px[va] + s * (px[vb] - px[va])
    hy = py[va] + s * (py[vb] - py[va])
    ahead = (hx - ox[found]) * ux[found] + (hy - oy[found]) * uy[found] > 0.0
    hit = found[ahead]
    points[hit, 0] = hx[ahead]
    points[hit, 1] = hy[ahead]
    # Consecutive region points are consecutive contour vertices.
    edge[hit] = va[ahead] % n
    pos[hit] = s[ahead]
    return points, edge, pos


def plan_heuristic(
    task: Task,
    hand: BarrettHand | None = None,
    options: HeuristicOptions | None = None,
    *,
    prepared: PreparedTask | None = None,
) -> PlanResult:
    """Select grasps with the heuristic cascade of the paper.

    In the robust variant, when nothing survives with the paper's threshold (the mean
    distance), the cascade is run again with the threshold lowered to ``mean - sigma/2``
    and then ``mean - sigma`` (sigma the standard deviation of the distance map, Fig. 6b):
    a task whose far-apart stretches cannot all be reached by the Barrett geometry still
    gets the best grasp among the next-farthest ones. ``details["threshold"]`` tells which
    threshold gave the result.

    Parameters
    ----------
    task : Task
        Initial and target contours (mm) and the palm centre.
    hand : BarrettHand, optional
        The hand (BH8-262 defaults if None).
    options : HeuristicOptions, optional
        Cascade settings.
    prepared : PreparedTask, optional
        Geometry already computed by :func:`planner.prepared.prepare_task` for this task.

    Returns
    -------
    PlanResult
        Ranked grasps, the funnel of candidates after each stage, stage timings, and the
        reason when no grasp survives. ``details`` holds the prepared task and regions.
    """
    hand = hand or BarrettHand()
    opt = options or HeuristicOptions()
    return run_thresholds(task, hand, opt, prepared, _cascade)


def threshold_schedule(prep: PreparedTask, opt: HeuristicOptions) -> list[float]:
    """Region thresholds tried in turn, mm: the paper's mean, then (robust) lower ones."""
    dist = prep.distance_target
    if opt.threshold is not None:
        return [float(opt.threshold)]
    if opt.variant == "robust":
        return [float(dist.mean() - k * dist.std()) for k in (0.0, 0.5, 1.0)]
    return [float(dist.mean())]


def run_thresholds(
    task: Task,
    hand: BarrettHand,
    opt: HeuristicOptions,
    prepared: PreparedTask | None,
    stages: Callable[[PreparedTask, BarrettHand, HeuristicOptions, float], PlanResult],
) -> PlanResult:
    """Prepare the task and run ``stages`` with each threshold until a grasp is found.

    Parameters
    ----------
    task : Task
    hand : BarrettHand
    opt : HeuristicOptions
        Or any options with the same threshold fields.
    prepared : PreparedTask or None
        Geometry already computed for this task.
    stages : callable
        ``stages(prep, hand, opt, threshold) -> PlanResult``.

    Returns
    -------
    PlanResult
        The first result with a grasp, or the last one with both reasons.
    """
    start = time.perf_counter()
    prep = prepared if prepared is not None else prepare_task(task, hand, points=opt.points)
    prepare_time = time.perf_counter() - start
    thresholds = threshold_schedule(prep, opt)
    first_reason = None
    for attempt, threshold in enumerate(thresholds):
        result = stages(prep, hand, opt, threshold)
        result.timings = {"prepare": prepare_time, **result.timings}
        result.details["threshold"] = threshold
        result.details["attempt"] = attempt
        if result.best is not None:
            return result
        first_reason = first_reason or result.reason
    if len(thresholds) > 1 and result.reason != first_reason:
        result.reason = f"{first_reason} (also with lowered thresholds: {result.reason})"
    elif len(thresholds) > 1:
        result.reason = f"{first_reason} (also with lowered thresholds)"
    hint = off_centre_hint(prep)
    if hint:
        result.reason = f"{result.reason}; {hint}"
    return result


def off_centre_hint(prep: PreparedTask) -> str | None:
    """A note when the palm centre is far from the object's centre, else None.

    The polar association of III-D assumes the object roughly centred on the palm
    (paper III-A); far from that, the cascade can miss grasps that exist.
    """
    d = prep.initial - prep.centre
    rms = float(np.sqrt((d**2).sum(axis=1).mean()))
    offset = float(np.linalg.norm(prep.initial.mean(axis=0) - prep.centre))
    if offset <= 0.25 * rms:
        return None
    return (
        f"the palm centre is {offset:.1f} mm from the object's centre, and the polar "
        "association assumes the object centred on the palm: method='exhaustive' does not"
    )


def front_stages(
    prep: PreparedTask, hand: BarrettHand, opt: HeuristicOptions, threshold: float, log: StageLog
) -> tuple[Regions, Triples | None, str | None]:
    """Stages 0-3 of the cascade: regions, Algorithm 1, vector closure, curvature.

    Parameters
    ----------
    prep : PreparedTask
    hand : BarrettHand
    opt : HeuristicOptions
    threshold : float
        Region distance threshold, mm.
    log : StageLog
        Receives the funnel counts and timings.

    Returns
    -------
    regions : Regions
    triples : Triples or None
        The triples that survive stage 3, None when none does.
    reason : str or None
        Which stage removed the last candidate, and why.
    """
    robust = opt.variant == "robust"
    regions = find_regions(
        prep,
        hand.finger_width,
        subdivision="overlapping" if robust else "disjoint",
        threshold=threshold,
        support=robust,
        region_lines=not robust,
    )
    log.count("regions", regions.n_primary)
    if robust:
        log.count("support regions", len(regions) - regions.n_primary)
    log.lap("regions")
    if regions.n_primary < (2 if robust else 3) or len(regions) < 3:
        far = float(prep.distance_target.max())
        if far <= prep.spacing_target:
            why = f"the target already matches the object (largest gap {far:.2f} mm)"
        elif regions.pull_runs:
            why = (
                "the target lies outside the object (pulling needed) wherever the contours "
                "are far apart"
            )
        else:
            why = "too few points of the target are far from the object"
        return (
            regions,
            None,
            f"regions: {regions.n_primary} push region(s) above the threshold; {why}",
        )
    if robust:
        triples = interval_triples(regions.mid, regions.width)
        prim = regions.primary
        triples = triples.subset(
            prim[triples.f1].astype(int) + prim[triples.f2] + prim[triples.f3] >= 2
        )
    else:
        triples = literal_triples(regions.mid, regions.width)
    log.count("triples", triples.tested)
    log.count("algorithm 1", len(triples))
    log.lap("algorithm 1")
    if len(triples) == 0:
        return (
            regions,
            None,
            "algorithm 1: no triple of regions satisfies the Barrett equal-angle test",
        )
    triples = triples.subset(triples.phi_max >= HALF_PI)
    log.count("vector closure", len(triples))
    log.lap("vector closure")
    if len(triples) == 0:
        return regions, None, "vector closure: every candidate has phi < 90 deg"
    if robust:
        # A finger may sit anywhere in its region: keep regions with a flat stretch;
        # each contact's own finger-width stretch is tested after the accurate stage.
        limit = window_curvature_limit(prep, opt)
        curv = prep.lines_initial.curvature
        flat = np.array([curv[i].min() <= limit for i in regions.initial_idx])
    else:
        ratio = corner_curvature_ratio(opt.curvature_turn_deg)
        flat = regions.curvature <= ratio * region_arc_length(prep, regions)
    triples = triples.subset(flat[triples.f1] & flat[triples.f2] & flat[triples.f3])
    log.count("curvature", len(triples))
    log.lap("curvature")
    if len(triples) == 0:
        return (
            regions,
            None,
            "curvature: every candidate has a region more curved than the threshold",
        )
    return regions, triples, None


def window_curvature_limit(prep: PreparedTask, opt: HeuristicOptions) -> float:
    """Curvature threshold, mm, for the finger-width stretch centred on a contact."""
    window = 2 * prep.lines_initial.half_window * prep.spacing_initial
    return corner_curvature_ratio(opt.curvature_turn_deg) * window


def contact_grasps(
    prep: PreparedTask,
    regions: Regions,
    triples: Triples,
    hand: BarrettHand,
    opt: HeuristicOptions,
    samples: RegionSamples,
) -> GraspArrays:
    """Stage 4 (accurate grasps) for the variant's curvature and normal rules.

    In the robust variant the finger-width stretch centred on each contact must also
    pass the curvature threshold.
    """
    robust = opt.variant == "robust"
    arrays, curvature = accurate_grasps(prep, regions, triples, hand, samples, contact_lines=robust)
    if robust:
        arrays = arrays.subset(np.all(curvature <= window_curvature_limit(prep, opt), axis=1))
    return arrays


NO_ACCURATE = "accurate grasps: no F3 direction and F1 point puts F2's path inside F2's region"


def _cascade(
    prep: PreparedTask, hand: BarrettHand, opt: HeuristicOptions, threshold: float
) -> PlanResult:
    """Stages 0-6 of the cascade with one region threshold (mm)."""
    log = StageLog()
    regions, triples, reason = front_stages(prep, hand, opt, threshold, log)
    details = {"prepared": prep, "regions": regions, "variant": opt.variant}

    def finish(reason: str | None, grasps=()) -> PlanResult:
        return log.result("heuristic", details, reason, grasps)

    if triples is None:
        return finish(reason)
    # Stages 4-5 by branch and bound on the ranking's primary key: triples are taken in
    # order of an upper bound on their total distance (the sum of their regions'
    # largest initial-to-target distances) until no remaining triple can beat or tie
    # the best stable grasp found.
    peak = np.array([prep.distance_initial[idx].max() for idx in regions.initial_idx])
    samples = RegionSamples.build(prep, regions, opt.samples_per_region)
    bound = peak[triples.f1] + peak[triples.f2] + peak[triples.f3]
    order = np.argsort(-bound, kind="stable")
    resolution = prep.spacing_initial
    stable: list[GraspArrays] = []
    log.count("accurate grasps", 0)
    log.count("friction cones", 0)

    def evaluate(chosen: Triples, chosen_samples: RegionSamples, refine: bool = False) -> None:
        arrays = contact_grasps(prep, regions, chosen, hand, opt, chosen_samples)
        if not refine:
            log.count("accurate grasps", len(arrays), add=True)
            log.lap("accurate grasps")
        arrays = arrays.subset(np.all(arrays.beta < hand.friction_angle, axis=1))
        stage = "refinement" if refine else "friction cones"
        log.count(stage, len(arrays), add=True)
        log.lap(stage)
        if len(arrays):
            stable.append(arrays)

    best_level = -np.inf
    pos = 0
    while pos < order.size and np.floor(bound[order[pos]] / resolution) >= best_level:
        evaluate(triples.subset(order[pos : pos + BATCH_TRIPLES]), samples)
        pos += BATCH_TRIPLES
        if stable:
            best_level = max(best_level, float(np.floor(stable[-1].distance / resolution).max()))
    if stable and opt.refine:
        # Coarse to fine: every point of F3's region for the best triples (F1's region
        # is already sampled finely).
        pool = GraspArrays.concatenate(stable)
        best: list[tuple[int, ...]] = []
        for i in np.argsort(-pool.distance, kind="stable"):
            key = tuple(int(r) for r in pool.regions[i])
            if key not in best:
                best.append(key)
                if len(best) == opt.refine:
                    break
        keys = [tuple(k) for k in np.column_stack([triples.f1, triples.f2, triples.f3]).tolist()]
        pick = np.flatnonzero([k in best for k in keys])
        log.count("refinement", 0)
        dense = RegionSamples(f3=samples.full, f1=samples.f1, full=samples.full)
        evaluate(triples.subset(pick), dense, refine=True)
    grasps: list = []
    if stable:
        grasps, _ = rank_and_build(
            prep, GraspArrays.concatenate(stable), hand, max_grasps=opt.max_grasps
        )
    if not grasps and pos < order.size:
        # Every path found was blocked by the contour: evaluate the pruned triples too.
        evaluate(triples.subset(order[pos:]), samples)
        pos = order.size
        if stable:
            grasps, _ = rank_and_build(
                prep, GraspArrays.concatenate(stable), hand, max_grasps=opt.max_grasps
            )
    log.lap("ranking")
    details["pruned triples"] = int(max(0, order.size - pos))
    if log.funnel["accurate grasps"] == 0:
        return finish(NO_ACCURATE)
    if log.funnel["friction cones"] == 0:
        return finish("friction cones: every grasp has a contact with beta >= alpha")
    log.count("ranking", len(grasps))
    if not grasps:
        return finish("ranking: every finger path meets the contour before its contact")
    return finish(None, grasps)
