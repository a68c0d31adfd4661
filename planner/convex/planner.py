"""The convex planner: the cascade's accurate grasps, filtered and ranked by convex programs.

The candidates are those of the heuristic cascade up to its accurate-grasps stage
(:class:`planner.heuristic.front.CascadeFront`, composed into the same
:class:`planner.pipeline.Pipeline` as the heuristic's). Then,
in place of the paper's friction-angle test and lexicographic ranking
(:func:`planner.convex.evaluate_candidates`):

* the free-force SOCP says whether the contacts admit force closure at all;
* the finger-path-restricted program says whether the forces the Barrett hand applies
  (each finger pushing along its path toward the convergence point) hold the object:
  only those grasps are kept, so every returned grasp is one the hand can hold;
* the diminishing-rigidity QP gives the achievable fraction of the reshaping, combined
  with the hand's force-closure margin into the score that ranks the grasps (the rule
  is documented in :mod:`planner.convex.evaluate`).

Each grasp's ``extras`` holds ``free_margin``, ``hand_margin``, ``fraction`` and
``delta`` (the finger displacements, mm); ``score`` is the combined score.
"""

from __future__ import annotations

from dataclasses import dataclass

from hand import BarrettHand
from planner.convex.evaluate import DEFAULT_MARGIN_WEIGHT, EVALUATION_METHODS, evaluate_candidates
from planner.heuristic.accurate import NO_ACCURATE, RegionSamples, triple_batches
from planner.heuristic.front import CascadeCandidates, CascadeFront
from planner.heuristic.options import HeuristicOptions
from planner.heuristic.ranking import build_in_order, ranking_reason, unique_grasps
from planner.heuristic.search import cascade_thresholds
from planner.heuristic.variants import variant_named
from planner.pipeline import Pipeline, Stage, StageFailure, StageLog
from planner.prepared import PreparedTask
from planner.types import Grasp, GraspArrays, PlanDetails, PlanResult, Task
from planner.validation import check_choice, check_positive

__all__ = ["ConvexEvaluationStages", "ConvexOptions", "convex_pipeline", "plan_convex"]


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
        Weight of the normalised hand margin in the score (see
        :mod:`planner.convex.evaluate`).
    evaluation : {"fast", "solver"}
        ``"fast"``: closed forms and the exact active-set QP; ``"solver"``: cvxpy with
        Clarabel throughout (slow, for cross-checks).
    """

    samples_per_region: int = 3
    margin_weight: float = DEFAULT_MARGIN_WEIGHT
    evaluation: str = "fast"

    def __post_init__(self) -> None:
        super().__post_init__()
        check_choice("evaluation", self.evaluation, EVALUATION_METHODS)
        check_positive("margin_weight", self.margin_weight, allow_zero=True)


@dataclass(frozen=True)
class ConvexEvaluationStages:
    """The convex planner's back stages: every accurate grasp, evaluated by convex
    programs (force closure free and with the hand's pushes, achievable fraction) and
    ranked by the combined score.

    The accurate stage runs in batches of triples of at most
    :data:`planner.heuristic.accurate.MAX_PAIRS` candidate pairs
    (:func:`planner.heuristic.accurate.triple_batches`) and the evaluation
    :data:`planner.convex.evaluate.EVALUATION_CHUNK` candidates at a time, so memory
    stays bounded at large ``points`` and ``samples_per_region``
    (the time still grows with the number of accurate grasps, about 4x per doubling of
    both).

    Attributes
    ----------
    front : CascadeFront
        Runs the accurate stage with the variant's rules.
    options : ConvexOptions
    """

    front: CascadeFront
    options: ConvexOptions

    def run(
        self,
        prep: PreparedTask,
        hand: BarrettHand,
        candidates: CascadeCandidates,
        log: StageLog,
        details: PlanDetails,
    ) -> list[Grasp]:
        """Ranked grasps the hand can hold.

        Parameters
        ----------
        prep : PreparedTask
        hand : BarrettHand
        candidates : CascadeCandidates
        log : StageLog
        details : PlanDetails
            Receives the evaluation and the candidates evaluated.

        Returns
        -------
        list of Grasp

        Raises
        ------
        StageFailure
            At accurate grasps, force closure (hand) or ranking when none survives.
        """
        opt = self.options
        samples = RegionSamples.build(prep, candidates.regions, opt.samples_per_region)
        triples = candidates.triples
        arrays = unique_grasps(
            GraspArrays.concatenate(
                [
                    self.front.accurate(prep, candidates, triples.subset(batch), hand, samples)
                    for batch in triple_batches(triples, samples)
                ]
            )
        )
        log.count(Stage.ACCURATE_GRASPS, len(arrays))
        log.lap(Stage.ACCURATE_GRASPS)
        if len(arrays) == 0:
            raise StageFailure(Stage.ACCURATE_GRASPS, NO_ACCURATE)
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
        details.evaluation = ev
        details.candidates = arrays
        log.count(Stage.FORCE_CLOSURE_FREE, int(ev.free_feasible.sum()))
        log.count(Stage.FORCE_CLOSURE_HAND, int(ev.hand_feasible.sum()))
        log.lap(Stage.CONVEX_EVALUATION)  # ev.timings splits it into its parts
        if not ev.hand_feasible.any():
            why = (
                "the contacts admit force closure but the hand's own pushes do not hold them"
                if ev.free_feasible.any()
                else "no candidate's contacts admit force closure"
            )
            raise StageFailure(Stage.FORCE_CLOSURE_HAND, why)
        extras = {
            "free_margin": ev.free_margin,
            "hand_margin": ev.hand_margin,
            "fraction": ev.fraction,
            "delta": ev.delta,
        }
        order = ev.order()
        grasps, _ = build_in_order(
            prep, arrays, hand, order, max_grasps=opt.max_grasps, score=ev.score, extras=extras
        )
        log.count(Stage.RANKING, len(grasps))
        log.lap(Stage.RANKING)
        if not grasps:
            raise StageFailure(Stage.RANKING, ranking_reason(prep, arrays.subset(order)))
        return grasps


def convex_pipeline(opt: ConvexOptions) -> Pipeline:
    """The convex planner as a pipeline: the cascade's front, then the convex evaluation.

    Parameters
    ----------
    opt : ConvexOptions

    Returns
    -------
    Pipeline
    """
    front = CascadeFront(variant_named(opt.variant), opt.curvature_turn_deg)
    return Pipeline(
        method="convex",
        front=front,
        back=ConvexEvaluationStages(front, opt),
        thresholds=cascade_thresholds(opt),
        variant=opt.variant,
        points=opt.points,
    )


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
        Same types, funnel and timings as the heuristic planner; ``details.evaluation``
        holds the :class:`planner.convex.evaluate.ConvexEvaluation` of every accurate
        grasp and ``details.candidates`` the grasps themselves.
    """
    hand = hand or BarrettHand()
    opt = options or ConvexOptions()
    return convex_pipeline(opt).run(task, hand, prepared)
