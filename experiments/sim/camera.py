"""Rendered Kinect frames of the workcell: the deformed sponge with the fingertips over it.

Frames come from :func:`vision.render_scene` at the demo's Kinect geometry and sensor
model (:data:`experiments.scenarios.DEMO_LAYOUT`, the default :class:`vision.SensorModel`):
the sponge's deformed boundary is drawn as the object, the three fingertips are drawn
over it at their simulated centres (they occlude the contour, as real fingers do), the
task's target is printed on the card. The layout (clutter, light direction) is fixed by
the workcell's seed; the sensor noise changes from frame to frame, seeded by the seed
and the frame's index, so the same commands give the same frames.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from experiments.scenarios import DEMO_LAYOUT
from vision import Frame, PalmView, SceneLayout, SensorModel, render_scene

__all__ = ["WorkcellCamera"]


class WorkcellCamera:
    """The Kinect above the simulated palm.

    Parameters
    ----------
    target : ndarray, shape (M, 2)
        Target contour, mm (printed on the card).
    seed : int
        Seed of the layout, and with each frame's index of its noise.
    layout : vision.SceneLayout, optional
        Scene layout (default: the demo's).
    sensor : vision.SensorModel, optional
        Sensor model (default: the demo's).
    """

    def __init__(
        self,
        target: np.ndarray,
        seed: int = 0,
        *,
        layout: SceneLayout | None = None,
        sensor: SensorModel | None = None,
    ) -> None:
        self.target = np.asarray(target, dtype=np.float64)
        self.seed = int(seed)
        self.layout = DEMO_LAYOUT if layout is None else layout
        self.sensor = SensorModel() if sensor is None else sensor
        self.frames = 0

    @property
    def view(self) -> PalmView:
        """Palm-frame mm <-> pixel mapping of the rendered frames."""
        return self.layout.view(self.sensor.camera)

    def render(self, contour: np.ndarray, fingertips: np.ndarray, radius: float) -> Frame:
        """Render one frame.

        Parameters
        ----------
        contour : ndarray, shape (N, 2)
            The object's (deformed) boundary, mm, palm frame.
        fingertips : ndarray, shape (K, 2)
            Fingertip centres, mm, palm frame.
        radius : float
            Fingertip radius, mm.

        Returns
        -------
        vision.Frame
            Colour and depth, with the ground-truth object mask and pixel contour.
        """
        layout = replace(
            self.layout, fingertips=np.asarray(fingertips, float), fingertip_radius=radius
        )
        frame = render_scene(
            contour,
            self.target,
            layout=layout,
            sensor=self.sensor,
            seed=self.seed * 1_000_003 + self.frames,
            layout_seed=self.seed,
        )
        self.frames += 1
        return frame
