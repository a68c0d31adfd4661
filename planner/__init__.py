"""Grasp selection for in-hand shape control (paper III-D to III-F) and its convex counterparts.

Free of cv2 and matplotlib: every function takes plain numpy arrays in millimetres.
"""

from planner.forceclosure import force_closure
from planner.planning import plan
from planner.task import Grasp, PlanResult, Task

__all__ = ["Grasp", "PlanResult", "Task", "force_closure", "plan"]
