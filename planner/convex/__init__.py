"""Convex counterparts of the heuristic filters: force closure, the reshaping QP, and the
convex planner.

``forceclosure`` (SOCP, LP, closed-form and batched force closure), ``reshaping`` (the
diminishing-rigidity Jacobian and the ranking QP of the achievable reshaping),
``evaluate`` (both for K candidates, and the combined score), ``planner``
(:func:`plan_convex`). cvxpy is loaded only by the solver paths that need it.
"""

from planner.convex.evaluate import ConvexEvaluation, evaluate_candidates
from planner.convex.forceclosure import ForceClosureResult, force_closure, force_closure_batch
from planner.convex.planner import ConvexOptions, plan_convex

__all__ = [
    "ConvexEvaluation",
    "ConvexOptions",
    "ForceClosureResult",
    "evaluate_candidates",
    "force_closure",
    "force_closure_batch",
    "plan_convex",
]
