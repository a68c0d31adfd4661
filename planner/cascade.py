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
from planner.accurate import NO_ACCURATE, RegionSamples, accurate_grasps
from planner.candidates import Triples, interval_triples, literal_triples
from planner.contour import fit_line
from planner.prepared import PreparedTask, prepare_task
from planner.regions import Regions, find_regions
from planner.selection import (
    GraspArrays,
    rank_and_build,
)
from planner.stagelog import StageLog
from planner.task import PlanResult, Task

VARIANTS = ("robust", "literal")
MAX_TURN_DEG = 120.0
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
        sampled with ``planner.accurate.F1_SAMPLES_PER_F3`` times as many points (every point of a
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
        limit = window_curvature_limit(prep, opt.curvature_turn_deg)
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
        arrays = arrays.subset(
            np.all(curvature <= window_curvature_limit(prep, opt.curvature_turn_deg), axis=1)
        )
    return arrays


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
