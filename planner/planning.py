"""One entry point for every planner: :func:`plan`."""

from __future__ import annotations

from typing import Any

from hand import BarrettHand
from planner.types import PlanResult, Task
from planner.validation import PlannerError, check_choice

__all__ = ["METHODS", "plan"]

METHODS = ("heuristic", "exhaustive", "convex")


def plan(
    task: Task, hand: BarrettHand | None = None, method: str = "heuristic", **options: Any
) -> PlanResult:
    """Select grasps for a reshaping task.

    Parameters
    ----------
    task : Task
        Initial and target contours in mm (palm frame) and the palm centre.
    hand : BarrettHand, optional
        The hand; the BH8-262 defaults if None.
    method : {"heuristic", "exhaustive", "convex"}
        ``"heuristic"``: the cascade of the paper (:mod:`planner.heuristic`);
        ``"exhaustive"``: sample every F3 direction and spread (:mod:`planner.exhaustive`);
        ``"convex"``: the cascade's accurate grasps filtered and ranked by convex programs
        (:mod:`planner.convex`; the only method that may load cvxpy).
    **options
        Fields of the method's options dataclass (e.g. ``variant="literal"``).

    Returns
    -------
    PlanResult
        ``best`` is None, with ``failed_stage`` and ``reason``, when no grasp exists.

    Raises
    ------
    PlannerError
        For an unknown method or option, a task that is not a :class:`Task`, or a hand
        that is not a :class:`hand.BarrettHand`.
    """
    if not isinstance(task, Task):
        raise PlannerError(f"task must be a planner.Task, received {type(task).__name__}")
    check_choice("method", method, METHODS)
    if hand is None:
        hand = BarrettHand()
    elif not isinstance(hand, BarrettHand):
        raise PlannerError(f"hand must be a hand.BarrettHand, received {type(hand).__name__}")
    if method == "heuristic":
        from planner.heuristic import HeuristicOptions, plan_heuristic

        return plan_heuristic(task, hand, _options(HeuristicOptions, options))
    if method == "exhaustive":
        from planner.exhaustive import ExhaustiveOptions, plan_exhaustive

        return plan_exhaustive(task, hand, _options(ExhaustiveOptions, options))
    from planner.convex.planner import ConvexOptions, plan_convex

    return plan_convex(task, hand, _options(ConvexOptions, options))


def _options(kind: type, options: dict[str, Any]):
    try:
        return kind(**options)
    except TypeError as exc:
        raise PlannerError(f"bad option for {kind.__name__}: {exc}") from None
