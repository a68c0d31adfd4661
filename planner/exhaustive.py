"""The exhaustive-sampling baseline: the "simple approach" of the paper's introduction.

Every F3 direction ``theta_c`` (1 deg steps) and every spread ``phi`` from 90 to 180 deg
(1 deg steps) is a candidate grasp. Its three finger paths are cast from the convergence
point ``centre + y(phi) (cos, sin)(theta_c)`` onto the initial contour; each finger's
contact is the first point its path meets. Each sampled grasp is then evaluated with the
criteria of the heuristic cascade: curvature of the finger-width stretch around each
contact (same threshold), friction angle against the normal of that stretch's best-fit
line (``beta < alpha``), no contact where the target lies farther from the palm centre
than the object or where the finger's ray from the palm centre misses the target (the
fingers can only push, as the cascade's region elimination), force closure by the hand's
own pushes (as the convex planner: at ``phi = 90`` deg F1 and F2 push head-on and nothing
opposes F3), and the same distance-first ranking (:mod:`planner.heuristic.ranking`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hand import BarrettHand
from planner.geometry import cast_finger_paths
from planner.heuristic.options import check_turn, window_curvature_limit
from planner.heuristic.ranking import (
    NOT_HELD,
    friction_angles,
    held_by_hand,
    interpolate_on_contour,
    rank_and_build,
    ranking_reason,
    separated,
)
from planner.pipeline import (
    Stage,
    StageFailure,
    StageLog,
    check_reach,
    check_work_to_do,
    with_size_note,
    within_reach,
)
from planner.prepared import MAX_POINTS, PreparedTask, prepare_task
from planner.types import GraspArrays, PlanDetails, PlanResult, Task
from planner.validation import PlannerError, check_count, check_positive, check_real

__all__ = ["MAX_SAMPLES", "ExhaustiveOptions", "plan_exhaustive", "sample_grasps"]

#: Most sampled grasps (F3 directions x spreads): the default 1 deg steps give 32,760,
#: 0.5 deg steps 130,320; at MAX_POINTS points a plan at the bound takes minutes.
MAX_SAMPLES = 200_000

_EMPTY = {
    Stage.SAMPLED_GRASPS: "no sampled finger path meets the initial contour",
    Stage.PUSH_ONLY: "every sampled grasp has a contact where the target lies outside the "
    "object (pulling needed), or where the ray from the palm centre misses the target (a "
    "target that does not surround the palm centre: the planners compare the contours "
    "along rays from it)",
    Stage.VECTOR_CLOSURE: "every sampled grasp has phi < 90 deg",
    Stage.CURVATURE: "every sampled grasp has a contact on a stretch more curved than the "
    "threshold",
    Stage.FRICTION_CONES: "no sampled grasp has every beta < alpha",
    Stage.FORCE_CLOSURE_HAND: NOT_HELD,
}


@dataclass(frozen=True)
class ExhaustiveOptions:
    """Settings of the exhaustive baseline.

    Attributes
    ----------
    theta_step_deg, phi_step_deg : float
        Sampling steps of F3's direction and of the spread, degrees: finite numbers
        > 0, ``theta_step_deg`` under 180 (more than two directions) and
        ``phi_step_deg`` at most the sampled spread range when it is not one value (at
        most :data:`MAX_SAMPLES` samples in all).
    phi_min_deg, phi_max_deg : float
        Spread range sampled, degrees (vector closure needs phi >= 90).
    points : int
        Points on each resampled contour (24 to :data:`planner.prepared.MAX_POINTS`).
    curvature_turn_deg : float
        Curvature threshold as a corner turning angle (as the cascade).
    max_grasps : int
        Grasps returned at most.
    """

    theta_step_deg: float = 1.0
    phi_step_deg: float = 1.0
    phi_min_deg: float = 90.0
    phi_max_deg: float = 180.0
    points: int = 360
    curvature_turn_deg: float = 60.0
    max_grasps: int = 10

    def __post_init__(self) -> None:
        check_count("points", self.points, 24, most=MAX_POINTS)
        check_count("max_grasps", self.max_grasps, 1)
        check_turn(self.curvature_turn_deg)
        theta_step = check_positive("theta_step_deg", self.theta_step_deg)
        phi_step = check_positive("phi_step_deg", self.phi_step_deg)
        phi_min = check_real("phi_min_deg", self.phi_min_deg)
        phi_max = check_real("phi_max_deg", self.phi_max_deg)
        if not (0.0 <= phi_min <= phi_max <= 180.0):
            raise PlannerError(
                f"need 0 <= phi_min_deg <= phi_max_deg <= 180, received "
                f"[{self.phi_min_deg}, {self.phi_max_deg}]"
            )
        if theta_step >= 180.0:
            raise PlannerError(
                f"theta_step_deg must be under 180 deg, so that more than two F3 directions "
                f"are sampled, received {self.theta_step_deg}"
            )
        if phi_max > phi_min and phi_step > phi_max - phi_min:
            raise PlannerError(
                f"phi_step_deg must be at most phi_max_deg - phi_min_deg = {phi_max - phi_min:g}"
                f" deg, so that more than one spread is sampled, received {self.phi_step_deg}"
            )
        samples = (360.0 / self.theta_step_deg) * (
            (self.phi_max_deg - self.phi_min_deg) / self.phi_step_deg + 1.0
        )
        if samples > MAX_SAMPLES:
            raise PlannerError(
                f"theta_step_deg={self.theta_step_deg} and phi_step_deg={self.phi_step_deg} "
                f"give {samples:.3g} sampled grasps, more than {MAX_SAMPLES}: use larger steps"
            )


def sample_grasps(
    prep: PreparedTask, hand: BarrettHand, options: ExhaustiveOptions
) -> tuple[GraspArrays, np.ndarray]:
    """Cast the finger paths of every sampled (theta_c, phi) onto the initial contour.

    Spreads outside the hand's range are not sampled; grasps whose paths miss the
    contour, whose fingertips would be closer than a finger width, or with a contact
    beyond its finger's reach (:func:`planner.pipeline.within_reach`), are dropped.

    Parameters
    ----------
    prep : PreparedTask
    hand : BarrettHand
    options : ExhaustiveOptions

    Returns
    -------
    arrays : GraspArrays
        Grasps whose three paths all meet the initial contour.
    curvature_ok : ndarray of bool, shape (K,)
        Whether every contact's finger-width stretch is flatter than the threshold.
    push_ok : ndarray of bool, shape (K,)
        Whether no contact lies where the target is farther from the palm centre than
        the object (the fingers can only push).
    """
    theta = np.radians(np.arange(0.0, 360.0, options.theta_step_deg))
    phis = np.radians(
        np.arange(options.phi_min_deg, options.phi_max_deg + 1e-9, options.phi_step_deg)
    )
    phis = phis[(phis >= hand.spread_min) & (phis <= hand.spread_max)]
    th, ph = (a.ravel() for a in np.meshgrid(theta, phis, indexing="ij"))
    y = np.asarray(hand.convergence_offset(ph))
    finite = np.isfinite(y) & (np.abs(y) < 1e6)
    th, ph = th[finite], ph[finite]
    paths = hand.finger_paths(th, ph, prep.centre)
    pts, edge = cast_finger_paths(paths.convergence, paths.directions, prep.initial)
    hit = np.all(edge >= 0, axis=1)
    hit[hit] = separated(pts[hit], hand.finger_width)
    hit[hit] = within_reach(pts[hit], prep.centre, hand, th[hit])
    th, ph, pts, edge = th[hit], ph[hit], pts[hit], edge[hit]
    conv = paths.convergence[hit]
    n = prep.initial.shape[0]
    a = prep.initial[edge]
    b = prep.initial[(edge + 1) % n]
    seg = b - a
    t = np.clip(
        np.einsum("kfd,kfd->kf", pts - a, seg) / np.einsum("kfd,kfd->kf", seg, seg), 0.0, 1.0
    )
    vertex = np.where(t < 0.5, edge, (edge + 1) % n)
    lines = prep.lines_initial
    normals = lines.normals[vertex]
    curvature = lines.curvature[vertex]
    limit = window_curvature_limit(prep, options.curvature_turn_deg)
    distance = interpolate_on_contour(prep.distance_initial, edge, t).sum(axis=1)
    arrays = GraspArrays(
        theta_c=th,
        phi=ph,
        convergence=conv,
        contacts=pts,
        normals=normals,
        beta=friction_angles(pts, normals, conv),
        distance=distance,
        curvature=curvature.sum(axis=1),
        centre_offset=np.zeros(th.size),
        regions=np.full((th.size, 3), -1, dtype=np.int64),
    )
    push = np.all(~prep.pull_initial()[vertex], axis=1)
    return arrays, np.all(curvature <= limit, axis=1), push


def plan_exhaustive(
    task: Task,
    hand: BarrettHand | None = None,
    options: ExhaustiveOptions | None = None,
    *,
    prepared: PreparedTask | None = None,
) -> PlanResult:
    """Select grasps by sampling every F3 direction and spread and evaluating each.

    Parameters
    ----------
    task : Task
    hand : BarrettHand, optional
    options : ExhaustiveOptions, optional
    prepared : PreparedTask, optional
        Geometry already computed for this task.

    Returns
    -------
    PlanResult
        Same types, funnel and timings as the heuristic cascade.
    """
    hand = hand or BarrettHand()
    opt = options or ExhaustiveOptions()
    log = StageLog()
    prep = prepared if prepared is not None else prepare_task(task, hand, points=opt.points)
    log.lap(Stage.PREPARE)
    details = PlanDetails(prepared=prep)
    try:
        grasps = _sample_and_rank(prep, hand, opt, log)
    except StageFailure as failure:
        return with_size_note(log.result("exhaustive", details, failure), prep, hand)
    return log.result("exhaustive", details, None, grasps)


def _sample_and_rank(
    prep: PreparedTask, hand: BarrettHand, opt: ExhaustiveOptions, log: StageLog
) -> list:
    """Sampling, the cascade's filters on every sample, and the ranking."""
    check_reach(prep, hand)
    check_work_to_do(prep)
    arrays, flat, push = sample_grasps(prep, hand, opt)
    log.count(Stage.SAMPLED_GRASPS, len(arrays))
    log.lap(Stage.SAMPLING)
    arrays, flat = arrays.subset(push), flat[push]
    log.count(Stage.PUSH_ONLY, len(arrays))
    closure = arrays.phi >= 0.5 * np.pi
    arrays, flat = arrays.subset(closure), flat[closure]
    log.count(Stage.VECTOR_CLOSURE, len(arrays))
    arrays = arrays.subset(flat)
    log.count(Stage.CURVATURE, len(arrays))
    log.lap(Stage.CURVATURE)
    arrays = arrays.subset(np.all(arrays.beta < hand.friction_angle, axis=1))
    log.count(Stage.FRICTION_CONES, len(arrays))
    log.lap(Stage.FRICTION_CONES)
    arrays = arrays.subset(held_by_hand(arrays, hand))
    log.count(Stage.FORCE_CLOSURE_HAND, len(arrays))
    log.lap(Stage.FORCE_CLOSURE_HAND)
    if len(arrays) == 0:
        stage = next(name for name, n in log.funnel.items() if n == 0)
        log.lap(Stage.RANKING)
        raise StageFailure(stage, _EMPTY[stage])
    grasps, _ = rank_and_build(prep, arrays, hand, max_grasps=opt.max_grasps)
    log.count(Stage.RANKING, len(grasps))
    log.lap(Stage.RANKING)
    if not grasps:
        raise StageFailure(Stage.RANKING, ranking_reason(prep, arrays, "no sampled grasp survived"))
    return grasps
