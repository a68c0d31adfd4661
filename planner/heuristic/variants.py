"""The two readings of the cascade, as strategy objects of one interface.

:data:`LITERAL` is the paper as written: disjoint finger-width sub-regions, Algorithm 1
on their central angles with ``tau`` = half the largest range, curvature and normals of
each region's best-fit line. It finds nothing on many tasks where grasps exist, because
region centres rarely satisfy the equal-angle test. :data:`ROBUST` (the default)
differs where the literal reading is too coarse:

* sub-regions are finger-width windows every half finger width (a finger may sit
  anywhere along a region);
* besides the grasp regions, support regions (finger-width windows over the rest of the
  push-only target contour) may hold one of the three fingers: the Barrett equal-angle
  constraint often leaves no triple of far-apart regions, while two fingers on them and
  the third one holding elsewhere reshape almost as much (the exhaustive baseline's best
  grasps are mostly of that kind);
* Algorithm 1 accepts a triple when fingers placed anywhere inside the regions' angular
  intervals satisfy the equal-angle constraint
  (:func:`planner.heuristic.algorithm1.interval_triples`);
* the curvature stage keeps regions that hold a flat finger-width stretch, and after the
  accurate stage each contact's own finger-width stretch (centred on the contact) must
  be flatter than the threshold; its best-fit line gives the normal for the friction
  test, as in the exhaustive baseline;
* when nothing survives with the paper's threshold, the threshold is lowered to
  ``mean - sigma/2`` and then ``mean - sigma`` (sigma the standard deviation of the
  distance map, Fig. 6b), floored at 0 (:data:`LOWEST_THRESHOLD`), where the schedule
  stops. The grasp regions are the target points farther than the threshold from the
  object (III-D); the distance map is never negative, so at 0 they are every target
  point off the object, down to those off by the resampling's error alone (on a
  target with one dent, nearly the whole contour), and a threshold below 0 would add
  only the points lying exactly on the object. A skewed distance map (a few local
  dents on an otherwise matching target) often gets there, and its grasps are found
  there: the Barrett equal-angle constraint rarely fits the dents alone. A grasp
  found there whose contacts all lie where the target needs no motion is dropped
  (:func:`planner.heuristic.ranking.pushes_target`); before the floor, the same
  schedule went below 0 with the same result. ``details.threshold`` reports the
  threshold used (0 in that case). A user-given threshold must still be
  > 0 (:class:`planner.heuristic.options.HeuristicOptions`).

Each variant holds its subdivision, triple finding, curvature and normal rules and its
threshold schedule; :class:`planner.heuristic.front.CascadeFront` runs whichever it is
given.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from hand import BarrettHand
from planner.heuristic.accurate import RegionSamples, accurate_grasps
from planner.heuristic.algorithm1 import Triples, interval_triples, literal_triples
from planner.heuristic.options import corner_curvature_ratio, window_curvature_limit
from planner.heuristic.regions import Regions, find_regions
from planner.pipeline import Stage
from planner.prepared import PreparedTask
from planner.types import GraspArrays
from planner.validation import check_choice

__all__ = [
    "LITERAL",
    "LOWEST_THRESHOLD",
    "ROBUST",
    "LiteralVariant",
    "RobustVariant",
    "Variant",
    "variant_named",
]


#: The robust schedule's lowest region threshold, mm: every target point off the initial
#: contour, by the resampling's error included, is then a grasp region (a threshold below
#: it would add only the points lying exactly on the object).
LOWEST_THRESHOLD = 0.0


def region_arc_length(prep: PreparedTask, regions: Regions) -> np.ndarray:
    """Arc length of each initial region, mm, shape (R,).

    Parameters
    ----------
    prep : PreparedTask
    regions : Regions

    Returns
    -------
    ndarray, shape (R,)
    """
    return np.array([max(1, idx.size - 1) * prep.spacing_initial for idx in regions.initial_idx])


@dataclass(frozen=True)
class Variant(ABC):
    """The rules that tell one reading of the cascade from another (one interface).

    Attributes
    ----------
    name : str
        ``"robust"`` or ``"literal"``.
    least_primary : int
        Grasp regions needed for the cascade to go on.
    subdivision, support, region_lines : str, bool, bool
        Arguments of :func:`planner.heuristic.regions.find_regions`.
    contact_lines : bool
        Normals from each contact's own stretch (True) or from its region's line
        (:func:`planner.heuristic.accurate.accurate_grasps`).
    """

    name: str
    least_primary: int
    subdivision: str
    support: bool
    region_lines: bool
    contact_lines: bool

    def find_regions(self, prep: PreparedTask, hand: BarrettHand, threshold: float) -> Regions:
        """Grasp (and support) regions of one finger width for one threshold (mm)."""
        return find_regions(
            prep,
            hand.finger_width,
            subdivision=self.subdivision,
            threshold=threshold,
            support=self.support,
            region_lines=self.region_lines,
        )

    def accurate(
        self,
        prep: PreparedTask,
        regions: Regions,
        triples: Triples,
        hand: BarrettHand,
        samples: RegionSamples,
        turn_deg: float,
    ) -> GraspArrays:
        """Stage 4 with the variant's normals, then its rule on each contact's stretch."""
        arrays, curvature = accurate_grasps(
            prep, regions, triples, hand, samples, contact_lines=self.contact_lines
        )
        return arrays.subset(self.flat_contacts(prep, curvature, turn_deg))

    @abstractmethod
    def region_counts(self, regions: Regions) -> dict[Stage, int]:
        """The funnel entries of the regions stage."""

    @abstractmethod
    def triples(self, regions: Regions) -> Triples:
        """Triples of regions that pass Algorithm 1."""

    @abstractmethod
    def flat_regions(self, prep: PreparedTask, regions: Regions, turn_deg: float) -> np.ndarray:
        """Boolean (R,): the regions the curvature stage keeps."""

    @abstractmethod
    def flat_contacts(self, prep: PreparedTask, curvature: np.ndarray, turn_deg: float):
        """Boolean (K,) or a slice: the accurate grasps whose contacts are flat enough,
        given each contact's line curvature (K, 3), mm."""

    @abstractmethod
    def thresholds(self, distance: np.ndarray) -> list[float]:
        """Region thresholds (mm) tried in turn, from the target's distance map."""


@dataclass(frozen=True)
class LiteralVariant(Variant):
    """The paper as written (see the module docstring): disjoint finger-width regions
    with their own best-fit lines."""

    name: str = "literal"
    least_primary: int = 3
    subdivision: str = "disjoint"
    support: bool = False
    region_lines: bool = True
    contact_lines: bool = False

    def region_counts(self, regions: Regions) -> dict[Stage, int]:
        """Only grasp regions."""
        return {Stage.REGIONS: regions.n_primary}

    def triples(self, regions: Regions) -> Triples:
        """Algorithm 1 on the regions' central angles."""
        return literal_triples(regions.mid, regions.width)

    def flat_regions(self, prep: PreparedTask, regions: Regions, turn_deg: float) -> np.ndarray:
        """Each region's best-fit line flatter than a corner over the same arc length."""
        ratio = corner_curvature_ratio(turn_deg)
        return regions.curvature <= ratio * region_arc_length(prep, regions)

    def flat_contacts(self, prep: PreparedTask, curvature: np.ndarray, turn_deg: float):
        """Every accurate grasp: the regions passed the curvature stage as a whole."""
        return slice(None)

    def thresholds(self, distance: np.ndarray) -> list[float]:
        """The paper's mean distance only."""
        return [float(distance.mean())]


@dataclass(frozen=True)
class RobustVariant(Variant):
    """The default reading (see the module docstring): overlapping finger-width windows
    plus support regions, normals of each contact's own stretch."""

    name: str = "robust"
    least_primary: int = 2
    subdivision: str = "overlapping"
    support: bool = True
    region_lines: bool = False
    contact_lines: bool = True

    def region_counts(self, regions: Regions) -> dict[Stage, int]:
        """Grasp regions and support regions."""
        return {
            Stage.REGIONS: regions.n_primary,
            Stage.SUPPORT_REGIONS: len(regions) - regions.n_primary,
        }

    def triples(self, regions: Regions) -> Triples:
        """Interval Algorithm 1, with at least two fingers on grasp regions."""
        triples = interval_triples(regions.mid, regions.width)
        prim = regions.primary
        return triples.subset(
            prim[triples.f1].astype(int) + prim[triples.f2] + prim[triples.f3] >= 2
        )

    def flat_regions(self, prep: PreparedTask, regions: Regions, turn_deg: float) -> np.ndarray:
        """Regions holding a flat finger-width stretch somewhere (a finger may sit anywhere
        in its region; each contact's own stretch is tested after the accurate stage)."""
        limit = window_curvature_limit(prep, turn_deg)
        curv = prep.lines_initial.curvature
        return np.array([curv[i].min() <= limit for i in regions.initial_idx])

    def flat_contacts(self, prep: PreparedTask, curvature: np.ndarray, turn_deg: float):
        """Grasps whose three contacts each sit on a stretch flatter than the threshold."""
        return np.all(curvature <= window_curvature_limit(prep, turn_deg), axis=1)

    def thresholds(self, distance: np.ndarray) -> list[float]:
        """The mean distance, then ``mean - sigma/2`` and ``mean - sigma``, floored at
        :data:`LOWEST_THRESHOLD` (0) and ending with the first that reaches it (the
        distance map is >= 0: a lower one would add only the points on the object).

        Parameters
        ----------
        distance : ndarray, shape (M,)
            Distance of each target point to the initial contour, mm (>= 0).

        Returns
        -------
        list of float
            One to three thresholds, mm, decreasing, each >= 0.
        """
        schedule: list[float] = []
        for k in (0.0, 0.5, 1.0):
            threshold = max(float(distance.mean() - k * distance.std()), LOWEST_THRESHOLD)
            schedule.append(threshold)
            if threshold <= LOWEST_THRESHOLD:
                break
        return schedule


LITERAL = LiteralVariant()
ROBUST = RobustVariant()
_BY_NAME: dict[str, Variant] = {ROBUST.name: ROBUST, LITERAL.name: LITERAL}


def variant_named(name: str) -> Variant:
    """The variant object of a name.

    Parameters
    ----------
    name : {"robust", "literal"}

    Returns
    -------
    Variant

    Raises
    ------
    planner.PlannerError
        For another name.
    """
    return _BY_NAME[check_choice("variant", name, tuple(_BY_NAME))]
