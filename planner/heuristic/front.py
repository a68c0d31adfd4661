"""Stages 0-3 of the cascade, shared by the heuristic and convex planners (III-D, III-E).

0. grasp regions on the target contour and their initial counterparts (III-D);
1. Algorithm 1 on every triple of regions (Barrett equal-angle constraint);
2. vector closure: ``phi >= 90 deg`` (III-E);
3. curvature: every initial region flatter than a threshold (Fig. 9).

:class:`CascadeFront` runs them with the rules of a variant
(:mod:`planner.heuristic.variants`) as the front of a :class:`planner.pipeline.Pipeline`;
it also runs stage 4 (accurate grasps) for whichever back stages follow.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hand import BarrettHand
from planner.heuristic.accurate import RegionSamples
from planner.heuristic.algorithm1 import Triples
from planner.heuristic.regions import Regions
from planner.heuristic.variants import Variant
from planner.pipeline import Stage, StageFailure, StageLog
from planner.prepared import PreparedTask
from planner.types import GraspArrays, PlanDetails

__all__ = ["CascadeCandidates", "CascadeFront", "no_regions_reason"]

HALF_PI = 0.5 * np.pi


@dataclass(frozen=True)
class CascadeCandidates:
    """What the front stages hand on: the regions and the triples that survive stage 3.

    Attributes
    ----------
    regions : Regions
    triples : Triples
    """

    regions: Regions
    triples: Triples


def no_regions_reason(prep: PreparedTask, regions: Regions) -> str:
    """Why too few regions were found, in words.

    Parameters
    ----------
    prep : PreparedTask
    regions : Regions

    Returns
    -------
    str
    """
    if regions.pull_runs:
        why = (
            "the target lies outside the object (pulling needed) wherever the contours "
            "are far apart"
        )
    else:
        why = "too few points of the target are far from the object"
    return f"{regions.n_primary} push region(s) above the threshold; {why}"


@dataclass(frozen=True)
class CascadeFront:
    """Stages 0-3 (and the accurate stage 4) with one variant's rules.

    Attributes
    ----------
    variant : Variant
        The rules (:data:`planner.heuristic.variants.ROBUST` or ``LITERAL``).
    curvature_turn_deg : float
        Curvature threshold as a corner turning angle.
    """

    variant: Variant
    curvature_turn_deg: float

    def run(
        self,
        prep: PreparedTask,
        hand: BarrettHand,
        threshold: float,
        log: StageLog,
        details: PlanDetails,
    ) -> CascadeCandidates:
        """Regions, Algorithm 1, vector closure and curvature for one threshold (mm).

        Parameters
        ----------
        prep : PreparedTask
        hand : BarrettHand
        threshold : float
            Region distance threshold, mm.
        log : StageLog
            Receives the funnel counts and timings.
        details : PlanDetails
            Receives the regions.

        Returns
        -------
        CascadeCandidates

        Raises
        ------
        StageFailure
            At the stage that leaves no candidate.
        """
        regions = self.variant.find_regions(prep, hand, threshold)
        details.regions = regions
        for stage, n in self.variant.region_counts(regions).items():
            log.count(stage, n)
        log.lap(Stage.REGIONS)
        if regions.n_primary < self.variant.least_primary or len(regions) < 3:
            raise StageFailure(Stage.REGIONS, no_regions_reason(prep, regions))
        triples = self.variant.triples(regions)
        log.count(Stage.TRIPLES, triples.tested)
        self._keep(
            log,
            Stage.ALGORITHM_1,
            triples,
            "no triple of regions satisfies the Barrett equal-angle test",
        )
        triples = self._keep(
            log,
            Stage.VECTOR_CLOSURE,
            triples.subset(triples.phi_max >= HALF_PI),
            "every candidate has phi < 90 deg",
        )
        flat = self.variant.flat_regions(prep, regions, self.curvature_turn_deg)
        triples = self._keep(
            log,
            Stage.CURVATURE,
            triples.subset(flat[triples.f1] & flat[triples.f2] & flat[triples.f3]),
            "every candidate has a region more curved than the threshold",
        )
        return CascadeCandidates(regions, triples)

    @staticmethod
    def _keep(log: StageLog, stage: Stage, triples: Triples, why_none: str) -> Triples:
        log.count(stage, len(triples))
        log.lap(stage)
        if len(triples) == 0:
            raise StageFailure(stage, why_none)
        return triples

    def accurate(
        self,
        prep: PreparedTask,
        candidates: CascadeCandidates,
        triples: Triples,
        hand: BarrettHand,
        samples: RegionSamples,
    ) -> GraspArrays:
        """Stage 4 (accurate grasps) on some of the candidates' triples.

        Parameters
        ----------
        prep : PreparedTask
        candidates : CascadeCandidates
            Supplies the regions.
        triples : Triples
            The triples to evaluate.
        hand : BarrettHand
        samples : RegionSamples
            Region points to try for F3 and F1.

        Returns
        -------
        GraspArrays
        """
        return self.variant.accurate(
            prep, candidates.regions, triples, hand, samples, self.curvature_turn_deg
        )
