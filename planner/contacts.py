"""Whether a grasp belongs to a task: its contacts on the task's object contour."""

from __future__ import annotations

import numpy as np

from planner.geometry import nearest_on_contour, perimeter
from planner.heuristic.options import HeuristicOptions
from planner.types import Grasp, Task
from planner.validation import check_array

__all__ = ["check_grasp_on_object"]

_FINGERS = ("F1", "F2", "F3")


def check_grasp_on_object(task: Task, grasp: Grasp) -> float:
    """Check that the grasp's contacts lie on the task's initial contour.

    The planners find contacts on the initial contour resampled to
    ``HeuristicOptions.points`` points (one sampling step apart), then move them onto the
    task's own contour (:func:`planner.heuristic.ranking.on_input_contour`), so the
    grasps of :func:`planner.plan` lie on it to rounding; a contact computed on the
    resampled contour (a chord) lies within half a step of it. A contact farther than a
    whole step is not on this object: most likely the grasp of another task, or of the
    task before it was moved.

    Parameters
    ----------
    task : planner.Task
    grasp : planner.Grasp

    Returns
    -------
    float
        The tolerance used, mm: the initial contour's perimeter over the planner's default
        number of points.

    Raises
    ------
    ValueError
        When the contacts or the convergence point are not finite, or a contact lies
        farther than the tolerance from ``task.initial``.
    """
    contacts = check_array("grasp.contacts", grasp.contacts, (3, 2))
    convergence = check_array("grasp.convergence", grasp.convergence, (2,))
    if np.any(np.linalg.norm(convergence - contacts, axis=1) == 0.0):
        raise ValueError("grasp.convergence must differ from every contact (the push direction)")
    tol = perimeter(task.initial) / HeuristicOptions.points
    gap = nearest_on_contour(contacts, task.initial)[0]
    off = np.flatnonzero(gap > tol)
    if off.size:
        where = ", ".join(f"{_FINGERS[k]} {gap[k]:.2f} mm" for k in off)
        raise ValueError(
            f"grasp contacts must lie on the task's initial contour (within {tol:.2f} mm, "
            f"one sampling step of the planner); received {where} from it: the grasp of "
            "another task?"
        )
    return tol
