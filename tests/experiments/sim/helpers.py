"""Shared builders for the workcell tests: boxes, solvers with custom tips, grasps."""

from __future__ import annotations

from functools import cache

import numpy as np

from experiments.scenarios import canonical_tasks
from experiments.sim import Foam, SolverOptions, mesh_contour
from experiments.sim.solver import SpongeSolver
from planner import Grasp, plan


def box(width: float, height: float) -> np.ndarray:
    """Counter-clockwise rectangle about the origin, starting at a corner."""
    w, h = width / 2.0, height / 2.0
    return np.array([[-w, -h], [w, -h], [w, h], [-w, h]])


def solver(contour, size, radius, centres, *, mu=1.0, foam=None, **options) -> SpongeSolver:
    """A sponge solver with arbitrary tips (round, of one radius)."""
    return SpongeSolver(
        mesh_contour(contour, size),
        Foam() if foam is None else foam,
        radius,
        np.asarray(centres, dtype=np.float64),
        mu,
        SolverOptions(**options),
    )


@cache
def selected(name: str) -> tuple:
    """A canonical task and the planner's selected grasp for it."""
    task = canonical_tasks()[name]
    return task, plan(task).best


def failing_grasp() -> Grasp:
    """F1 and F2 both on the top face of the demo sponge, pushing mostly along it.

    The paths meet at (0, 30), 5 mm under the top face (y = 35): F1 from (-40, 35) at
    83 deg and F2 from (-10, 35) at 63 deg from the face's normal (both outside the
    45 deg cone, both toward +x); F3 from (0, -35) pushes straight up. Nothing but
    friction holds the fingers' push along the face. (Not a spread the BH8-262 can
    make: F1 and F2 are not mirror images about F3's path; the simulator only needs the
    contacts and the convergence point.)
    """
    contacts = np.array([[-40.0, 35.0], [-10.0, 35.0], [0.0, -35.0]])
    convergence = np.array([0.0, 30.0])
    normals = np.array([[0.0, -1.0], [0.0, -1.0], [0.0, 1.0]])
    push = convergence - contacts
    push /= np.linalg.norm(push, axis=1, keepdims=True)
    beta = np.arccos(np.einsum("kd,kd->k", push, normals))
    return Grasp(
        contacts=contacts,
        target_contacts=contacts.copy(),
        normals=normals,
        theta_c=-0.5 * np.pi,
        phi=0.5 * np.pi,
        convergence=convergence,
        beta=beta,
    )
