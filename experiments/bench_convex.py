"""Benchmark of the convex programs: per-grasp cost of force closure on every path.

``run_force_closure_bench`` times, in one process and on the same seeded grasps,

* naive: build and solve a new cvxpy problem per grasp (``force_closure(method="socp")``),
  measured on a subset and reported per grasp;
* DPP: one compiled single-grasp problem re-solved with new Parameters per grasp;
* batched: one cvxpy block problem per 200 grasps (compiled once; the first pass with
  compilation and a re-solve pass are both reported);
* fast: the vectorised 2D closed form (``force_closure_batch(method="fast")``);

and checks that they agree with the independent HiGHS edge LP. ``run_evaluation_bench``
times :func:`planner.convex.evaluate_candidates` (both force-closure variants and the
ranking) on Barrett candidates of a synthetic task. Run ``python -m experiments.bench_convex``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from experiments.timing import median_time, timed
from hand import BarrettHand
from planner.convex.evaluate import evaluate_candidates
from planner.convex.forceclosure import (
    MARGIN_TOL,
    build_force_closure,
    force_closure,
    force_closure_batch,
    solve_force_closure,
)
from planner.geometry import cast_rays, inward_normals

__all__ = ["BLOCK", "barrett_grasps", "main", "run_evaluation_bench", "run_force_closure_bench"]


BLOCK = 200


def barrett_grasps(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Seeded Barrett grasps: contacts on the finger paths, normals tilted from the pushes.

    Parameters
    ----------
    n : int
        Number of grasps.
    seed : int
        Seed of the generator.

    Returns
    -------
    points, normals : ndarray, shape (n, 3, 2)
        Contacts (mm) and inward unit normals; about half are force closure at mu = 1.
    """
    rng = np.random.default_rng(seed)
    hand = BarrettHand()
    paths = hand.finger_paths(rng.uniform(0, 2 * np.pi, n), rng.uniform(1.2, 3.0, n))
    points = paths.convergence[:, None, :] + rng.uniform(20, 60, (n, 3, 1)) * paths.directions
    tilt = rng.normal(0.0, 1.0, (n, 3))
    push = paths.push
    c, s = np.cos(tilt), np.sin(tilt)
    normals = np.stack(
        [c * push[..., 0] - s * push[..., 1], s * push[..., 0] + c * push[..., 1]], axis=-1
    )
    return points, normals


def run_force_closure_bench(
    n: int = 1000, report: Callable[[str], Any] = print, seed: int = 0, *, naive: int = 50
) -> dict[str, Any]:
    """Per-grasp cost of the force-closure paths, side by side with ratios to naive.

    Parameters
    ----------
    n : int
        Number of grasps (DPP, batched and fast paths run on all of them).
    report : callable
        Receives each line of the printout.
    seed : int
        Seed of the grasps.
    naive : int
        Grasps solved the naive way (a new cvxpy problem each); the cost is per grasp.

    Returns
    -------
    dict
        ``per_grasp_s`` (path -> seconds per grasp), ``speedup`` (path -> naive / path),
        ``compile_s`` (batched first pass minus re-solve), ``disagreements`` (path ->
        feasibility disagreements with the LP where its margin is not within 1e-6 of
        zero), ``max_margin_error`` (path -> largest difference to the LP margin),
        ``targets`` (bool per target of issue 4), ``n``, ``mu``.
    """
    mu = BarrettHand().mu
    points, normals = barrett_grasps(n, seed)
    n_naive = min(int(naive), n)
    per: dict[str, float] = {}

    seconds, naive_res = timed(
        lambda: [force_closure(points[i], normals[i], mu) for i in range(n_naive)]
    )
    per["naive"] = seconds / n_naive

    problem = build_force_closure(3)
    solve_force_closure(problem, points[0], normals[0], mu)  # compile once
    seconds, dpp_res = timed(
        lambda: [solve_force_closure(problem, points[i], normals[i], mu) for i in range(n)]
    )
    per["dpp"] = seconds / n

    first, _ = timed(lambda: force_closure_batch(points, normals, mu, method="block", block=BLOCK))
    seconds, block = timed(
        lambda: force_closure_batch(points, normals, mu, method="block", block=BLOCK)
    )
    per["batched"] = seconds / n
    compile_s = max(first - per["batched"] * n, 0.0)

    fast = force_closure_batch(points, normals, mu)
    per["fast"] = (
        median_time(lambda: force_closure_batch(points, normals, mu), 7, warm_up=False)[0] / n
    )

    lp = force_closure_batch(points, normals, mu, method="lp")
    clear = ~(np.abs(lp.margin) <= 1e-6)
    ok = np.isfinite(lp.margin)
    margins = {
        "naive": np.array([r.margin for r in naive_res]),
        "dpp": np.array([r.margin for r in dpp_res]),
        "batched": block.margin,
        "fast": fast.margin,
    }
    feasible = {
        "naive": np.array([r.feasible for r in naive_res]),
        "dpp": np.array([r.feasible for r in dpp_res]),
        "batched": block.feasible,
        "fast": fast.feasible,
    }
    disagreements, errors = {}, {}
    for name, m in margins.items():
        size = m.size
        differ = (feasible[name] != lp.feasible[:size]) & clear[:size]
        disagreements[name] = int(differ.sum())
        sel = ok[:size]
        errors[name] = float(np.max(np.abs(m[sel] - lp.margin[:size][sel]))) if sel.any() else 0.0

    speed = {name: per["naive"] / t for name, t in per.items()}
    targets = {
        "batched_or_fast_20x": max(speed["batched"], speed["fast"]) >= 20.0,
        "batched_or_fast_0.1ms": min(per["batched"], per["fast"]) <= 1e-4,
    }
    report(
        f"force closure, {n} Barrett grasps (seed {seed}), mu = {mu:.2f}; "
        f"{int(fast.feasible.sum())} are force closure"
    )
    report(
        f"naive measured on {n_naive} grasps (a new cvxpy Problem each), per grasp; "
        f"batched = blocks of {BLOCK}, compiled once ({compile_s:.2f} s, not amortised)"
    )
    report(f"{'path':<10}{'ms/grasp':>12}{'x naive':>10}{'disagree':>10}{'max |dm|':>12}")
    for name in ("naive", "dpp", "batched", "fast"):
        report(
            f"{name:<10}{per[name] * 1e3:>12.4f}{speed[name]:>10.1f}"
            f"{disagreements[name]:>10d}{errors[name]:>12.2e}"
        )
    report(
        "(disagreements and margin errors against the HiGHS edge LP; feasibility compared "
        f"where |LP margin| > 1e-6, closure threshold {MARGIN_TOL:g})"
    )
    for name, passed in targets.items():
        report(f"target {name}: {'met' if passed else 'NOT met'}")
    return {
        "n": n,
        "mu": mu,
        "per_grasp_s": per,
        "speedup": speed,
        "compile_s": compile_s,
        "disagreements": disagreements,
        "max_margin_error": errors,
        "targets": targets,
    }


def _synthetic_task(n_points: int = 360) -> tuple[np.ndarray, np.ndarray]:
    theta = np.linspace(0.0, 2.0 * np.pi, n_points, endpoint=False)
    r = 50.0 + 8.0 * np.cos(3.0 * theta)
    gap = np.angle(np.exp(1j * (theta[:, None] - np.radians([90.0, 210.0, 330.0]))))
    dent = 12.0 * np.exp(-((gap / 0.25) ** 2)).sum(axis=1)
    initial = np.column_stack([r * np.cos(theta), 1.2 * r * np.sin(theta)])
    target = np.column_stack([(r - dent) * np.cos(theta), 1.2 * (r - dent) * np.sin(theta)])
    return initial, target


def run_evaluation_bench(
    n: int = 1000, report: Callable[[str], Any] = print, seed: int = 0
) -> dict[str, Any]:
    """Cost of :func:`planner.convex.evaluate_candidates` for n Barrett candidates of a task.

    Parameters
    ----------
    n : int
        Candidates (grasps whose three finger paths meet the initial contour).
    report : callable
        Receives each line of the printout.
    seed : int
        Seed of the candidates.

    Returns
    -------
    dict
        ``n``, ``timings_s`` (part -> median seconds over 7 runs), ``per_candidate_s``,
        ``holdable`` (candidates the hand can hold).
    """
    initial, target = _synthetic_task()
    rng = np.random.default_rng(seed)
    paths = BarrettHand().finger_paths(
        rng.uniform(0, 2 * np.pi, 3 * n), rng.uniform(1.4, 3.0, 3 * n)
    )
    hits, _, edge = cast_rays(
        np.repeat(paths.convergence, 3, axis=0), paths.directions.reshape(-1, 2), initial
    )
    hits, edge = hits.reshape(-1, 3, 2), edge.reshape(-1, 3)
    keep = np.flatnonzero(np.all(edge >= 0, axis=1))[:n]
    contacts, conv = hits[keep], paths.convergence[keep]
    normals = inward_normals(initial)[edge[keep]]
    runs = [
        evaluate_candidates(initial, target, (0.0, 0.0), contacts, normals, conv) for _ in range(7)
    ]
    timings = {key: float(np.median([r.timings[key] for r in runs])) for key in runs[0].timings}
    report(f"convex evaluation of {keep.size} candidates (fast paths), median of 7 runs:")
    for key, value in timings.items():
        report(f"  {key:<14}{value * 1e3:9.2f} ms")
    report(
        f"  per candidate {timings['total'] / max(keep.size, 1) * 1e6:9.2f} us; "
        f"{int(runs[0].hand_feasible.sum())} holdable"
    )
    return {
        "n": int(keep.size),
        "timings_s": timings,
        "per_candidate_s": timings["total"] / max(keep.size, 1),
        "holdable": int(runs[0].hand_feasible.sum()),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Run both benchmarks, printing to stdout.

    Parameters
    ----------
    argv : sequence of str, optional
        ``[n]``: number of grasps and candidates (default 1000); ``sys.argv[1:]`` if None.

    Returns
    -------
    int
        Exit status 0.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    n = int(args[0]) if args else 1000
    run_force_closure_bench(n)
    run_evaluation_bench(n)
    return 0


if __name__ == "__main__":
    sys.exit(main())
