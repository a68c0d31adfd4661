"""The heuristic planner of the paper (III-D to III-F): the cascade's front stages, then
stages 4-6 by branch and bound.

Stages, from the cheapest to the dearest, each removing candidates:

0-3. regions, Algorithm 1, vector closure, curvature
     (:class:`planner.heuristic.front.CascadeFront`);
4. accurate grasps: for every F3 direction in F3's region and every point of F1's
   region, ``phi`` and ``y(phi)`` from eq. (4)-(8); F2's path, seen from the convergence
   point, must fall inside F2's region, where it gives F2's contact;
5. friction cones: ``beta < alpha`` at the three contacts, with the normal of the
   region's best-fit line and the force toward the convergence point (Fig. 10); then
   force closure by the hand's own pushes
   (:func:`planner.heuristic.ranking.held_by_hand`, the exhaustive baseline's and the
   convex planner's rule: vector closure ``phi >= 90 deg`` is only necessary);
6. ranking (III-F, :mod:`planner.heuristic.ranking`).

Stages 4 and 5 run by branch and bound (:class:`BranchAndBound`): triples are evaluated
in order of an upper bound on their total distance, and the remaining ones are skipped
once none can beat or tie the best grasp found (``details.pruned_triples``). The best
grasp is exact for the sampled search; the runners-up are the best among the evaluated
triples. The two variants, literal and robust, are described in
:mod:`planner.heuristic.variants`; ``shapegrasp bench planner`` reports how often each
finds a grasp and how close it comes to the exhaustive baseline.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hand import BarrettHand
from planner.heuristic.accurate import NO_ACCURATE, RegionSamples
from planner.heuristic.algorithm1 import Triples
from planner.heuristic.front import CascadeCandidates, CascadeFront
from planner.heuristic.options import HeuristicOptions
from planner.heuristic.ranking import NOT_HELD, held_by_hand, rank_and_build, ranking_reason
from planner.heuristic.variants import variant_named
from planner.pipeline import Pipeline, Stage, StageFailure, StageLog
from planner.prepared import PreparedTask
from planner.types import Grasp, GraspArrays, PlanDetails, PlanResult, Task

__all__ = [
    "BATCH_TRIPLES",
    "BranchAndBound",
    "cascade_pipeline",
    "cascade_thresholds",
    "plan_heuristic",
]

BATCH_TRIPLES = 32


@dataclass
class _Search:
    """State of one branch-and-bound run: the triples in bound order and what survived."""

    front: CascadeFront
    prep: PreparedTask
    hand: BarrettHand
    candidates: CascadeCandidates
    log: StageLog
    bound: np.ndarray
    order: np.ndarray
    samples: RegionSamples
    stable: list[GraspArrays] = field(default_factory=list)
    pos: int = 0

    def evaluate(self, chosen: Triples, samples: RegionSamples, stage: Stage) -> None:
        """Stages 4-5 on ``chosen``, then the hand-holds test (:func:`held_by_hand`); the
        survivors join ``stable``."""
        arrays = self.front.accurate(self.prep, self.candidates, chosen, self.hand, samples)
        main = stage is Stage.FRICTION_CONES
        if main:
            self.log.count(Stage.ACCURATE_GRASPS, len(arrays), add=True)
            self.log.lap(Stage.ACCURATE_GRASPS)
        arrays = arrays.subset(np.all(arrays.beta < self.hand.friction_angle, axis=1))
        if main:
            self.log.count(Stage.FRICTION_CONES, len(arrays), add=True)
            self.log.lap(Stage.FRICTION_CONES)
            stage = Stage.FORCE_CLOSURE_HAND
        arrays = arrays.subset(held_by_hand(arrays, self.hand))
        self.log.count(stage, len(arrays), add=True)
        self.log.lap(stage)
        if len(arrays):
            self.stable.append(arrays)

    def next_batch(self) -> None:
        """Evaluate the next :data:`BATCH_TRIPLES` triples in bound order."""
        chosen = self.candidates.triples.subset(self.order[self.pos : self.pos + BATCH_TRIPLES])
        self.evaluate(chosen, self.samples, Stage.FRICTION_CONES)
        self.pos += BATCH_TRIPLES

    def rest(self) -> None:
        """Evaluate every triple the bound pruned."""
        self.evaluate(
            self.candidates.triples.subset(self.order[self.pos :]),
            self.samples,
            Stage.FRICTION_CONES,
        )
        self.pos = self.order.size


@dataclass(frozen=True)
class BranchAndBound:
    """Stages 4-6 of the heuristic: accurate grasps and friction cones by branch and bound
    on the ranking's primary key, an optional refinement, and the ranking.

    Attributes
    ----------
    front : CascadeFront
        Runs the accurate stage with the variant's rules.
    samples_per_region : int
        F3 directions sampled per region in the accurate stage.
    refine : int
        Best triples searched again with every point of F3's region.
    max_grasps : int
        Grasps returned at most.
    """

    front: CascadeFront
    samples_per_region: int
    refine: int
    max_grasps: int

    def run(
        self,
        prep: PreparedTask,
        hand: BarrettHand,
        candidates: CascadeCandidates,
        log: StageLog,
        details: PlanDetails,
    ) -> list[Grasp]:
        """Ranked grasps from the surviving triples.

        Parameters
        ----------
        prep : PreparedTask
        hand : BarrettHand
        candidates : CascadeCandidates
        log : StageLog
        details : PlanDetails
            Receives the number of pruned triples.

        Returns
        -------
        list of Grasp

        Raises
        ------
        StageFailure
            At accurate grasps, friction cones, force closure (hand) or ranking when none
            survives.
        """
        search = self._search(prep, hand, candidates, log)
        self._branch_and_bound(search)
        if search.stable and self.refine:
            self._refinement(search)
        grasps = self._rank(search)
        if not grasps and search.pos < search.order.size:
            # Every path found was blocked by the contour: evaluate the pruned triples too.
            search.rest()
            grasps = self._rank(search)
        log.lap(Stage.RANKING)
        details.pruned_triples = int(max(0, search.order.size - search.pos))
        if log.funnel[Stage.ACCURATE_GRASPS] == 0:
            raise StageFailure(Stage.ACCURATE_GRASPS, NO_ACCURATE)
        if log.funnel[Stage.FRICTION_CONES] == 0:
            raise StageFailure(Stage.FRICTION_CONES, "every grasp has a contact with beta >= alpha")
        if log.funnel[Stage.FORCE_CLOSURE_HAND] == 0:
            raise StageFailure(Stage.FORCE_CLOSURE_HAND, NOT_HELD)
        log.count(Stage.RANKING, len(grasps))
        if not grasps:
            stable = GraspArrays.concatenate(search.stable)
            raise StageFailure(Stage.RANKING, ranking_reason(prep, stable))
        return grasps

    def _search(
        self, prep: PreparedTask, hand: BarrettHand, candidates: CascadeCandidates, log: StageLog
    ) -> _Search:
        # The bound of a triple: the sum of its regions' largest initial-to-target distances.
        regions, triples = candidates.regions, candidates.triples
        peak = np.array([prep.distance_initial[idx].max() for idx in regions.initial_idx])
        bound = peak[triples.f1] + peak[triples.f2] + peak[triples.f3]
        log.count(Stage.ACCURATE_GRASPS, 0)
        log.count(Stage.FRICTION_CONES, 0)
        log.count(Stage.FORCE_CLOSURE_HAND, 0)
        return _Search(
            front=self.front,
            prep=prep,
            hand=hand,
            candidates=candidates,
            log=log,
            bound=bound,
            order=np.argsort(-bound, kind="stable"),
            samples=RegionSamples.build(prep, regions, self.samples_per_region),
        )

    @staticmethod
    def _branch_and_bound(search: _Search) -> None:
        """Triples in bound order until none left can beat or tie the best stable grasp."""
        resolution = search.prep.spacing_initial
        best_level = -np.inf
        while (
            search.pos < search.order.size
            and np.floor(search.bound[search.order[search.pos]] / resolution) >= best_level
        ):
            search.next_batch()
            if search.stable:
                level = float(np.floor(search.stable[-1].distance / resolution).max())
                best_level = max(best_level, level)

    def _refinement(self, search: _Search) -> None:
        """Coarse to fine: every point of F3's region for the best triples (F1's region is
        already sampled finely)."""
        pool = GraspArrays.concatenate(search.stable)
        best: list[tuple[int, ...]] = []
        for i in np.argsort(-pool.distance, kind="stable"):
            key = tuple(int(r) for r in pool.regions[i])
            if key not in best:
                best.append(key)
                if len(best) == self.refine:
                    break
        triples = search.candidates.triples
        keys = [tuple(k) for k in np.column_stack([triples.f1, triples.f2, triples.f3]).tolist()]
        pick = np.flatnonzero([k in best for k in keys])
        search.log.count(Stage.REFINEMENT, 0)
        samples = search.samples
        dense = RegionSamples(f3=samples.full, f1=samples.f1, full=samples.full)
        search.evaluate(triples.subset(pick), dense, Stage.REFINEMENT)

    def _rank(self, search: _Search) -> list[Grasp]:
        if not search.stable:
            return []
        pool = GraspArrays.concatenate(search.stable)
        return rank_and_build(search.prep, pool, search.hand, max_grasps=self.max_grasps)[0]


def cascade_thresholds(opt: HeuristicOptions):
    """The threshold schedule of the options: the fixed threshold, or the variant's.

    Parameters
    ----------
    opt : HeuristicOptions
        Or any options with ``threshold`` and ``variant`` fields.

    Returns
    -------
    callable
        ``thresholds(prep) -> list of float`` (mm).
    """
    variant = variant_named(opt.variant)
    if opt.threshold is not None:
        fixed = [float(opt.threshold)]
        return lambda prep: fixed
    return lambda prep: variant.thresholds(prep.distance_target)


def cascade_pipeline(opt: HeuristicOptions) -> Pipeline:
    """The heuristic planner as a pipeline: the cascade's front, then branch and bound.

    Parameters
    ----------
    opt : HeuristicOptions

    Returns
    -------
    Pipeline
    """
    front = CascadeFront(variant_named(opt.variant), opt.curvature_turn_deg)
    back = BranchAndBound(front, opt.samples_per_region, opt.refine, opt.max_grasps)
    return Pipeline(
        method="heuristic",
        front=front,
        back=back,
        thresholds=cascade_thresholds(opt),
        variant=opt.variant,
        points=opt.points,
    )


def plan_heuristic(
    task: Task,
    hand: BarrettHand | None = None,
    options: HeuristicOptions | None = None,
    *,
    prepared: PreparedTask | None = None,
) -> PlanResult:
    """Select grasps with the heuristic cascade of the paper.

    In the robust variant, when nothing survives with the paper's threshold (the mean
    distance), the cascade is run again with lowered thresholds
    (:mod:`planner.heuristic.variants`): a task whose far-apart stretches cannot all be
    reached by the Barrett geometry still gets the best grasp among the next-farthest
    ones, down to a threshold of 0 (every target point off the object; a target with a
    few local dents often needs it). ``details.threshold`` tells which threshold gave
    the result: 0 there, though a user-given ``options.threshold`` must be > 0.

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
        failed stage and reason when no grasp survives. ``details`` holds the prepared
        task and regions.
    """
    hand = hand or BarrettHand()
    opt = options or HeuristicOptions()
    return cascade_pipeline(opt).run(task, hand, prepared)
