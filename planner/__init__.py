"""Grasp selection for in-hand shape control (paper III-D to III-F) and its convex counterparts.

Free of cv2 and matplotlib: every function takes plain numpy arrays in millimetres.
Importing the package does not load cvxpy: the convex names below are imported on first
use (PEP 562), and cvxpy itself only by the solver paths that need it.

Subpackages: :mod:`planner.heuristic` (the paper's cascade), :mod:`planner.convex`
(force closure, the reshaping QP, the convex planner), :mod:`planner.control` (shape
controllers of the closed loop).
"""

from typing import Any

from planner.pipeline import Stage, StageFailure
from planner.planning import METHODS, plan
from planner.types import Grasp, GraspArrays, PlanDetails, PlanResult, Task
from planner.validation import PlannerError

__all__ = [
    "METHODS",
    "Grasp",
    "GraspArrays",
    "PlanDetails",
    "PlanResult",
    "PlannerError",
    "Stage",
    "StageFailure",
    "Task",
    "force_closure",
    "plan",
]

_LAZY = {"force_closure": "planner.convex.forceclosure"}


def __getattr__(name: str) -> Any:
    """Load the convex entry points on first use (their modules import scipy's solvers)."""
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'planner' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
