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
    """Two fingers on the top face of the demo sponge, each 52 deg off the normal.

    F1 and F2 push from (-45, 35) and (45, 35) toward the centre (beta = atan(45 / 35),
    outside the 45 deg friction cone), F3 from (0, -35) straight up.
    """
    contacts = np.array([[-45.0, 35.0], [45.0, 35.0], [0.0, -35.0]])
    normals = np.array([[0.0, -1.0], [0.0, -1.0], [0.0, 1.0]])
    push = -contacts / np.linalg.norm(contacts, axis=1, keepdims=True)
    beta = np.arccos(np.einsum("kd,kd->k", push, normals))
    theta_c = -0.5 * np.pi
    phi = theta_c - np.arctan2(35.0, -45.0) + 2.0 * np.pi
    return Grasp(
        contacts=contacts,
        target_contacts=contacts.copy(),
        normals=normals,
        theta_c=theta_c,
        phi=float(phi),
        convergence=np.zeros(2),
        beta=beta,
    )
