"""A kinematic stand-in for the workcell: a hand whose contour moves by a known linear model.

The object's contour points move as ``x(q) = x0 + A q`` for finger travels ``q``; ``A``
is a diminishing-rigidity Jacobian with its own decay (not necessarily the
controller's) plus an optional rigid translation per finger, so a controller's model
can be right or deliberately wrong. The fingertips start one radius outside their
contacts and advance along the grasp's push directions.
"""

import numpy as np

from planner.convex.reshaping import diminishing_rigidity_jacobian
from planner.geometry import resample


class SimpleState:
    """What a driver's ``contact_states()`` may report."""

    def __init__(self, status, lost=False, reason=""):
        self.status = status
        self.normal_force = np.array([1.0, 2.0, 3.0])
        self.tangential_force = np.array([0.1, 0.2, 0.3])
        self.lost = lost
        self.reason = reason


class LinearHand:
    """Fake hand.HandDriver over a linear contour model (see module docstring)."""

    stroke = 20.0
    fingertip_radius = 11.5

    def __init__(self, task, grasp, k, rigid=0.0, points=400, lose_after=None):
        self.x0 = resample(task.initial, points)
        self.push = grasp.push_directions
        jac = diminishing_rigidity_jacobian(self.x0, grasp.contacts, self.push, k)
        # a rigid share: each finger also drags the whole contour along its push
        self.A = (1.0 - rigid) * jac + rigid * np.tile(self.push.T, (points, 1))
        self.q = np.zeros(3)
        self.start = grasp.contacts - self.fingertip_radius * self.push
        self.moves = []
        self.lose_after = lose_after

    def configure(self, theta_c, phi):
        self.q = np.zeros(3)

    def move(self, displacements):
        q = self.q + np.asarray(displacements, float)
        if np.any(q < -1e-9) or np.any(q > self.stroke + 1e-9):
            raise ValueError(f"travel {q} outside [0, {self.stroke}]")
        self.moves.append(np.array(displacements, float))
        self.q = q

    def positions(self):
        return self.q.copy()

    def fingertips(self):
        return self.start + self.q[:, None] * self.push

    def contour(self):
        return self.x0 + (self.A @ self.q).reshape(-1, 2)

    def observer(self, fingertips, radius):
        return self.contour()


class ReportingHand(LinearHand):
    """A LinearHand that also reports contact states, and loses the grasp on cue."""

    def contact_states(self):
        lost = self.lose_after is not None and len(self.moves) >= self.lose_after
        status = ("slip", "stick", "stick") if lost else ("stick", "stick", "stick")
        return SimpleState(status, lost, "F1 slipped off the object" if lost else "")


class _State:
    def __init__(self, hand):
        self._hand = hand

    @property
    def contour(self):
        return self._hand.contour()

    lost = False


class FakeCell:
    """A workcell stand-in: a LinearHand, frames rendered at the demo's Kinect geometry."""

    def __init__(self, task, grasp, seed=0, mesh_size=4.0, rigid=0.0):
        import dataclasses

        from experiments.scenarios import DEMO_LAYOUT
        from planner.convex.reshaping import default_stiffness

        self.hand = ReportingHand(task, grasp, default_stiffness(23.0), rigid=rigid)
        self.state = _State(self.hand)
        self._layout = DEMO_LAYOUT
        self._replace = dataclasses.replace
        self.view = DEMO_LAYOUT.view()
        self._seed = seed
        self._frames = 0

    def render(self):
        from vision import render_scene

        self._frames += 1
        layout = self._replace(self._layout, fingertips=self.hand.fingertips())
        return render_scene(
            self.hand.contour(),
            None,
            layout=layout,
            seed=1000 * self._seed + self._frames,
            layout_seed=self._seed,
        )
