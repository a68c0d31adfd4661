"""Seeded concave tasks shared by the gap tests (internal to the test suite)."""

from __future__ import annotations

import numpy as np

from experiments.scenarios import kimia_contour, kimia_names
from planner import Task


def dented_kimia(seed: int) -> Task:
    """A Kimia object of radius 30-90 mm, its target the object with 1-5 Gaussian dents.

    Parameters
    ----------
    seed : int
        The task's rng is ``default_rng([3, seed])``; the object is the Kimia silhouette
        ``kimia_names()[seed % 99]``.

    Returns
    -------
    Task
        Dents 3 mm to 30 % of the radius deep, widths (variance of the angle) 0.05 to
        0.5 rad^2, mm.
    """
    names = kimia_names()
    rng = np.random.default_rng([3, seed])
    r = float(rng.uniform(30, 90))
    obj = kimia_contour(names[seed % len(names)], 2 * r)
    c = obj.mean(0)
    rad = obj - c
    ang = np.arctan2(rad[:, 1], rad[:, 0])
    k = rng.integers(1, 6)
    dent = sum(
        rng.uniform(3, 0.3 * r)
        * np.exp(-(np.angle(np.exp(1j * (ang - a))) ** 2) / rng.uniform(0.05, 0.5))
        for a in rng.uniform(0, 2 * np.pi, k)
    )
    tgt = c + rad * (1 - dent / np.maximum(np.linalg.norm(rad, axis=1), 1e-9))[:, None]
    return Task(obj, tgt)
