"""Shape control of the grasped object (paper Fig. 4, phase 3): the closed loop.

Plain numpy; cvxpy is loaded only by the ``qp="cvxpy"`` step solver. The observer of
the object (camera, tracking, fingertip masking) is injected: planner never imports
vision. See :class:`ShapeController`.
"""

from planner.control.controller import (
    PARTS,
    STOPS,
    ControlOptions,
    ControlResult,
    ControlStep,
    ShapeController,
)
from planner.control.error import contour_error, error_reduction
from planner.control.models import CONTROLLERS, Adaptive, DiminishingRigidity

__all__ = [
    "CONTROLLERS",
    "PARTS",
    "STOPS",
    "Adaptive",
    "ControlOptions",
    "ControlResult",
    "ControlStep",
    "DiminishingRigidity",
    "ShapeController",
    "contour_error",
    "error_reduction",
]
