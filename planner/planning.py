"""One entry point for every planner: :func:`plan`."""

from __future__ import annotations

from typing import Any

from hand import BarrettHand
from planner.task import PlanResult, Task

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
        ``"heuristic"``: the cascade of the paper (:mod:`planner.cascade`);
        ``"exhaustive"``: sample every F3 direction and spread (:mod:`planner.exhaustive`);
        ``"convex"``: the cascade's accurate grasps filtered and ranked by convex programs.
    **options
        Fields of the method's options dataclass (e.g. ``variant="literal"``).

    Returns
    -------
    PlanResult
        ``best`` is None with a ``reason`` when no grasp exists.

    Raises
    ------
    ValueError
        For an unknown method or option, or a task that is not a :class:`Task`.
    """
    if not isinstance(task, Task):
        raise ValueError(f"task must be a planner.Task, received {type(task).__name__}")
    hand = hand or BarrettHand()
    if method == "heuristic":
        from planner.cascade import HeuristicOptions, plan_heuristic

        return plan_heuristic(task, hand, _options(HeuristicOptions, options))
    if method == "exhaustive":
        from planner.exhaustive import ExhaustiveOptions, plan_exhaustive

        return plan_exhaustive(task, hand, _options(ExhaustiveOptions, options))
    if method == "convex":
        from planner.convex_planner import ConvexOptions, plan_convex

        return plan_convex(task, hand, _options(ConvexOptions, options))
    raise ValueError(f"method must be one of {METHODS}, received {method!r}")


def _options(kind: type, options: dict[str, Any]):
    try:
        return kind(**options)
    except TypeError as exc:
        raise ValueError(f"bad option for {kind.__name__}: {exc}") from None
