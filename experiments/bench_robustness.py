"""``shapegrasp bench robustness``: a seeded sweep of random tasks through every method.

Each task (:func:`random_task`) is planned by the heuristic, the exhaustive baseline and
the convex planner; every returned grasp is checked independently of the planners:
``phi >= 90`` deg, ``beta < alpha`` at every contact, contacts within 0.5 mm of the input
contour, and force closure by the hand's own pushes by the HiGHS edge LP
(:func:`planner.force_closure` with ``method="lp"``). The bench prints, per method, the
tasks with a grasp, the grasps found and valid, and the median and 90th percentile of
the planning time.

A blob is a star-shaped polygon about its centroid (a radius with a few random Fourier
harmonics); a bent blob is a blob stretched and put through the shear
``y += a sin(x / w)`` (a bijection of the plane, so a densely sampled simple polygon
stays simple), which makes it not star-shaped for large ``a``. Every function takes a
numpy ``Generator``, so a seed fixes the task. The property tests of the planner
(``tests/planner/test_properties.py``) draw their tasks from here too.
"""

from __future__ import annotations

import time

import numpy as np

from planner import Grasp, Task
from planner.geometry import check_contour, nearest_on_contour, rotate

__all__ = ["blob", "check_grasp", "random_task", "run"]

CONTACT_TOLERANCE_MM = 0.5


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


def check_grasp(grasp: Grasp, task: Task, friction_angle: float = np.pi / 4) -> list[str]:
    """What is wrong with a returned grasp, by checks independent of the planners.

    Parameters
    ----------
    grasp : Grasp
    task : Task
        The task it was planned for.
    friction_angle : float
        The hand's friction angle ``alpha``, rad (``mu = tan(alpha)``).

    Returns
    -------
    list of str
        Empty for a valid grasp; otherwise one entry per failed check.
    """
    from planner import force_closure

    faults = []
    if not grasp.phi >= 0.5 * np.pi - 1e-12:
        faults.append(f"phi = {np.degrees(grasp.phi):.2f} deg < 90")
    if not np.all(grasp.beta < friction_angle):
        faults.append(f"beta up to {np.degrees(np.max(grasp.beta)):.2f} deg >= alpha")
    gap = float(nearest_on_contour(grasp.contacts, task.initial)[0].max())
    if not gap <= CONTACT_TOLERANCE_MM:
        faults.append(f"a contact is {gap:.3f} mm off the input contour")
    held = force_closure(
        grasp.contacts,
        grasp.normals,
        mu=float(np.tan(friction_angle)),
        directions=grasp.push_directions,
        method="lp",
    )
    if not held.feasible:
        faults.append(f"not held by the hand's pushes (LP margin {held.margin:.2e})")
    return faults


def run(quick: bool = False, *, tasks: int | None = None, seed: int = 0, out=print) -> dict:
    """Plan ``tasks`` random tasks (200; 30 with ``quick``) with every method and check them.

    Parameters
    ----------
    quick : bool
        30 tasks instead of 200.
    tasks : int, optional
        Number of tasks (overrides ``quick``).
    seed : int
        Seed of the task generator (task ``i`` uses ``default_rng([seed, i])``).
    out : callable
        Where to print.

    Returns
    -------
    dict
        Per method: ``tasks_with_grasp``, ``found``, ``valid``, ``errors`` (exceptions
        raised), ``median_ms``, ``p90_ms``, and ``faults`` (a list of the failed checks).
    """
    from planner import METHODS, plan

    n = tasks if tasks is not None else (30 if quick else 200)
    stats = {
        m: {"tasks_with_grasp": 0, "found": 0, "valid": 0, "errors": 0, "times": [], "faults": []}
        for m in METHODS
    }
    for i in range(n):
        task = random_task(np.random.default_rng([seed, i]))
        for method in METHODS:
            s = stats[method]
            start = time.perf_counter()
            try:
                result = plan(task, method=method)
            except Exception as exc:  # noqa: BLE001 - the sweep counts every failure
                s["errors"] += 1
                s["faults"].append(f"task {i}: {type(exc).__name__}: {exc}")
                continue
            s["times"].append(time.perf_counter() - start)
            s["tasks_with_grasp"] += result.best is not None
            for grasp in result.grasps:
                s["found"] += 1
                faults = check_grasp(grasp, task)
                s["valid"] += not faults
                s["faults"].extend(f"task {i}: {f}" for f in faults)
    out(f"robustness sweep: {n} random tasks (seed {seed}), 20-300 mm, palm offsets <= 10 mm")
    out("method       tasks w/ grasp   found   valid  errors   median ms   p90 ms")
    for method, s in stats.items():
        t = np.array(s.pop("times")) * 1e3
        s["median_ms"] = float(np.median(t)) if t.size else float("nan")
        s["p90_ms"] = float(np.percentile(t, 90)) if t.size else float("nan")
        out(
            f"{method:12s} {s['tasks_with_grasp']:7d}/{n:<7d} {s['found']:7d} {s['valid']:7d} "
            f"{s['errors']:7d} {s['median_ms']:11.1f} {s['p90_ms']:8.1f}"
        )
        for fault in s["faults"][:5]:
            out(f"  {method}: {fault}")
    return stats
