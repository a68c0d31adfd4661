"""The convex planner: the cascade's accurate grasps, filtered and ranked by convex programs.

The candidates are those of the heuristic cascade up to its accurate-grasps stage
(:func:`planner.cascade.front_stages`, :func:`planner.cascade.contact_grasps`). Then,
in place of the paper's friction-angle test and lexicographic ranking
(:func:`planner.convex.evaluate_candidates`):

* the free-force SOCP says whether the contacts admit force closure at all;
* the finger-path-restricted program says whether the forces the Barrett hand applies
  (each finger pushing along its path toward the convergence point) hold the object:
  only those grasps are kept, so every returned grasp is one the hand can hold;
* the diminishing-rigidity QP gives the achievable fraction of the reshaping, combined
  with the hand's force-closure margin into the score that ranks the grasps (the rule
  is documented in :mod:`planner.convex`).

Each grasp's ``extras`` holds ``free_margin``, ``hand_margin``, ``fraction`` and
``delta`` (the finger displacements, mm); ``score`` is the combined score.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hand import BarrettHand
from planner.accurate import NO_ACCURATE, RegionSamples
from planner.cascade import HeuristicOptions, contact_grasps, front_stages, run_thresholds
from planner.convex import DEFAULT_MARGIN_WEIGHT, EVALUATION_METHODS, evaluate_candidates
from planner.prepared import PreparedTask
from planner.selection import build_in_order, unique_grasps
from planner.stagelog import StageLog
from planner.task import PlanResult, Task


@dataclass(frozen=True)
class ConvexOptions(HeuristicOptions):
    """Settings of the convex planner: the cascade's, plus the convex evaluation's.

    The accurate stage samples 3 F3 directions per region (the cascade's 6): a convex
    evaluation costs about 30 us per candidate against well under 1 us for the friction
    test, and the achievable fraction of the best grasp changes by at most 0.03 on the
    canonical tasks (``shapegrasp bench convex``).

    Attributes
    ----------
    samples_per_region : int
        F3 directions sampled per region in the accurate stage.
    margin_weight : float
        Weight of the normalised hand margin in the score (see :mod:`planner.convex`).
    evaluation : {"fast", "solver"}
        ``"fast"``: closed forms and the exact active-set QP; ``"solver"``: cvxpy with
        Clarabel throughout (slow, for cross-checks).
    """

    samples_per_region: int = 3
    margin_weight: float = DEFAULT_MARGIN_WEIGHT
    evaluation: str = "fast"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.evaluation not in EVALUATION_METHODS:
            raise ValueError(
                f"evaluation must be one of {EVALUATION_METHODS}, received {self.evaluation!r}"
            )
        if not (np.isfinite(self.margin_weight) and self.margin_weight >= 0):
            raise ValueError(f"margin_weight must be >= 0, received {self.margin_weight!r}")


def plan_convex(
    task: Task,
    hand: BarrettHand | None = None,
    options: ConvexOptions | None = None,
    *,
    prepared: PreparedTask | None = None,
) -> PlanResult:
    """Select grasps with convex force-closure and ranking programs.

    Parameters
    ----------
    task : Task
    hand : BarrettHand, optional
    options : ConvexOptions, optional
    prepared : PreparedTask, optional
        Geometry already computed for this task.

    Returns
    -------
    PlanResult
        Same types, funnel and timings as the heuristic planner; ``details["evaluation"]``
        holds the :class:`planner.convex.ConvexEvaluation` of every accurate grasp and
        ``details["candidates"]`` the grasps themselves.
    """
    hand = hand or BarrettHand()
    opt = options or ConvexOptions()
    return run_thresholds(task, hand, opt, prepared, _stages)


def _stages(
    prep: PreparedTask, hand: BarrettHand, opt: ConvexOptions, threshold: float
) -> PlanResult:
    log = StageLog()
    regions, triples, reason = front_stages(prep, hand, opt, threshold, log)
    details = {"prepared": prep, "regions": regions, "variant": opt.variant}

    def finish(reason: str | None, grasps=()) -> PlanResult:
        return log.result("convex", details, reason, grasps)

    if triples is None:
        return finish(reason)
    samples = RegionSamples.build(prep, regions, opt.samples_per_region)
    arrays = unique_grasps(contact_grasps(prep, regions, triples, hand, opt, samples))
    log.count("accurate grasps", len(arrays))
    log.lap("accurate grasps")
    if len(arrays) == 0:
        return finish(NO_ACCURATE)
    ev = evaluate_candidates(
        prep.initial,
        prep.target,
        prep.centre,
        arrays.contacts,
        arrays.normals,
        arrays.convergence,
        hand=hand,
        margin_weight=opt.margin_weight,
        method=opt.evaluation,
    )
    details["evaluation"] = ev
    details["candidates"] = arrays
    log.count("force closure (free)", int(ev.free_feasible.sum()))
    log.count("force closure (hand)", int(ev.hand_feasible.sum()))
    log.lap("convex evaluation")  # ev.timings splits it into its parts
    if not ev.hand_feasible.any():
        why = (
            "the contacts admit force closure but the hand's own pushes do not hold them"
            if ev.free_feasible.any()
            else "no candidate's contacts admit force closure"
        )
        return finish(f"force closure (hand): {why}")
    extras = {
        "free_margin": ev.free_margin,
        "hand_margin": ev.hand_margin,
        "fraction": ev.fraction,
        "delta": ev.delta,
    }
    grasps, _ = build_in_order(
        prep, arrays, hand, ev.order(), max_grasps=opt.max_grasps, score=ev.score, extras=extras
    )
    log.count("ranking", len(grasps))
    log.lap("ranking")
    if not grasps:
        return finish("ranking: every finger path meets the contour before its contact")
    return finish(None, grasps)
