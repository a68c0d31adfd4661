"""The paper's heuristic grasp selection (III-D to III-F), by stage.

``regions`` (III-D grasp regions), ``algorithm1`` (the Barrett equal-angle test),
``accurate`` (eq. (4)-(8) inside region triples), ``ranking`` (III-F), ``front`` (stages
0-3 as a pipeline front), ``variants`` (literal and robust rules), ``search`` (branch and
bound and :func:`plan_heuristic`), ``options``.
"""

from planner.heuristic.options import VARIANTS, HeuristicOptions
from planner.heuristic.search import plan_heuristic
from planner.heuristic.variants import LITERAL, ROBUST, Variant

__all__ = ["LITERAL", "ROBUST", "VARIANTS", "HeuristicOptions", "Variant", "plan_heuristic"]
