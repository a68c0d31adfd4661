"""Random reshaping tasks for the property and invariance tests and the robustness bench.

A blob is a star-shaped polygon about its centroid (a radius with a few random Fourier
harmonics); a bent blob is a blob stretched and put through the shear ``y += a sin(x / w)``
(a bijection of the plane, so a densely sampled simple polygon stays simple), which makes
it not star-shaped for large ``a``. Every function takes a numpy ``Generator``, so a seed
fixes the task.
"""

from __future__ import annotations

import numpy as np

from planner import Task
from planner.geometry import check_contour, rotate

__all__ = ["blob", "random_task"]


def blob(rng: np.random.Generator, size: float, *, bent: bool = False, n: int = 240) -> np.ndarray:
    """A random simple polygon of about ``size`` mm across, centred on the origin.

    Parameters
    ----------
    rng : numpy.random.Generator
    size : float
        Approximate diameter, mm.
    bent : bool
        Stretch and bend it (not star-shaped in general).
    n : int
        Vertices.

    Returns
    -------
    ndarray, shape (n, 2)
        Counter-clockwise contour, mm.
    """
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = np.ones(n)
    for k in range(2, 6):
        r += rng.uniform(0.0, 0.25 / k) * np.cos(k * t + rng.uniform(0.0, 2.0 * np.pi))
    pts = 0.5 * np.column_stack([r * np.cos(t), r * np.sin(t)])
    if bent:
        pts[:, 0] *= rng.uniform(1.5, 2.2)
        pts[:, 1] *= 0.6
        pts[:, 1] += rng.uniform(0.25, 0.45) * np.sin(pts[:, 0] * rng.uniform(2.5, 3.5))
    pts = rotate(pts, rng.uniform(0.0, 2.0 * np.pi))
    pts *= size / float(np.ptp(pts, axis=0).max())
    return check_contour(pts - pts.mean(axis=0))


def random_task(rng: np.random.Generator, scale: float | None = None) -> Task:
    """A random task: a blob toward another blob, placed and offset at random.

    The object and target are blobs (one in three bent) of the same size (20 to 300 mm,
    or ``scale``), the target scaled by 0.8 to 1.2 and moved by up to 10 % of the size;
    both are placed anywhere within 50 mm of the origin, and the palm centre is within
    10 mm of the object's centroid.

    Parameters
    ----------
    rng : numpy.random.Generator
    scale : float, optional
        Size of the object, mm.

    Returns
    -------
    Task
    """
    size = float(rng.uniform(20.0, 300.0)) if scale is None else float(scale)
    obj = blob(rng, size, bent=rng.random() < 1 / 3)
    target = blob(rng, size, bent=rng.random() < 1 / 3) * rng.uniform(0.8, 1.2)
    target = target + rng.uniform(-0.1, 0.1, 2) * size
    place = rng.uniform(-50.0, 50.0, 2)
    offset = rng.uniform(-1.0, 1.0, 2)
    offset *= rng.uniform(0.0, 10.0) / max(float(np.linalg.norm(offset)), 1e-12)
    return Task(obj + place, target + place, centre=place + offset)
