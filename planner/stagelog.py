"""Bookkeeping shared by the planners: candidates left and seconds spent per stage."""

from __future__ import annotations

import time
from typing import Any

from planner.task import Grasp, PlanResult


class StageLog:
    """Funnel and timings of a planner run, filled stage by stage.

    Attributes
    ----------
    funnel : dict of str to int
        Candidates left after each stage, in stage order.
    timings : dict of str to float
        Seconds spent in each stage (accumulated when a stage runs several times).
    """

    def __init__(self) -> None:
        self.funnel: dict[str, int] = {}
        self.timings: dict[str, float] = {}
        self._clock = time.perf_counter()

    def lap(self, stage: str) -> None:
        """Charge the time since the last lap to ``stage``."""
        now = time.perf_counter()
        self.timings[stage] = self.timings.get(stage, 0.0) + now - self._clock
        self._clock = now

    def count(self, stage: str, n: int, *, add: bool = False) -> None:
        """Record ``n`` candidates left after ``stage`` (added to the count if ``add``)."""
        self.funnel[stage] = (self.funnel.get(stage, 0) if add else 0) + int(n)

    def result(
        self,
        method: str,
        details: dict[str, Any],
        reason: str | None = None,
        grasps: list[Grasp] | tuple = (),
    ) -> PlanResult:
        """The :class:`PlanResult` of this run: grasps (best first), or the reason for none."""
        return PlanResult(
            grasps=list(grasps),
            funnel=self.funnel,
            timings=self.timings,
            reason=reason,
            method=method,
            details=details,
        )
