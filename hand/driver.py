"""The hand-driver protocol: what the shape controller needs from a hand, real or simulated."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["HandDriver"]


@runtime_checkable
class HandDriver(Protocol):
    """A three-finger hand whose fingers move along straight paths (paper III-A1, Fig. 4).

    A simulated bench and a driver for the real BH8-262 implement the same three calls.
    Finger rows are F1, F2, F3 throughout; positions are millimetres travelled along each
    finger's path toward the convergence point, measured from the configured start.
    """

    def configure(self, theta_c: float, phi: float) -> None:
        """Set the spread ``phi`` (rad) for F3 along ``theta_c`` (rad) and open the fingers."""
        ...

    def move(self, displacements: np.ndarray) -> None:
        """Advance each finger by ``displacements`` (3,) mm along its path (negative retracts)."""
        ...

    def positions(self) -> np.ndarray:
        """Current travel (3,) of F1, F2, F3 along their paths, mm."""
        ...

    def fingertips(self) -> np.ndarray:
        """Centres (3, 2) of the F1, F2, F3 fingertips in the palm frame, mm.

        What the hand reports of where its fingers are (forward kinematics from the joint
        encoders on the real hand); the shape controller masks these regions in the
        camera's view, where the fingers hide the object's contour.
        """
        ...
