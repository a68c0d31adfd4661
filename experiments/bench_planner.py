"""Planner benchmark: heuristic cascade vs the exhaustive baseline, in one process.

Prints, for every canonical task, the heuristic's median time, the exhaustive baseline's
time, their ratio, both best total distances and the heuristic's fraction of the
exhaustive best; then, over a suite of Kimia-99 targets, how often each variant of the
cascade finds a grasp and how close it comes to the exhaustive best.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from experiments.scenarios import canonical_tasks, kimia_contour, kimia_names, rounded_rectangle
from experiments.timing import median_time, timed
from planner import Task, plan
from planner.heuristic.ranking import lexicographic_order

__all__ = ["kimia_suite", "run", "run_convex_comparison"]


def kimia_suite(step: int = 4) -> dict[str, Task]:
    """A sponge toward every ``step``-th Kimia-99 silhouette (80 mm across)."""
    sponge = rounded_rectangle(100.0, 70.0, 5.0)
    return {name: Task(sponge, kimia_contour(name, 80.0)) for name in kimia_names()[::step]}


def run(
    report: Callable[[str], None] = print,
    *,
    repeats: int = 31,
    exhaustive_repeats: int = 2,
    suite_step: int = 4,
    progress: bool = True,
) -> dict:
    """Run the planner benchmark and print its table.

    Parameters
    ----------
    report : callable
        Receives each printed line.
    repeats : int
        Timed runs of the heuristic per task (median reported).
    exhaustive_repeats : int
        Timed runs of the exhaustive baseline per task.
    suite_step : int
        Every ``suite_step``-th Kimia-99 silhouette is a target in the suite.
    progress : bool
        Show a tqdm progress bar over the suite.

    Returns
    -------
    dict
        Per-task figures and the suite summary.
    """
    rows = {}
    tasks = canonical_tasks()
    warm_until = time.perf_counter() + 1.0  # let the CPU clock settle before timing
    while time.perf_counter() < warm_until:
        for task in tasks.values():
            plan(task)
    report("canonical tasks (times are medians; ratio = exhaustive / heuristic)")
    report(
        f"{'task':16s} {'heur ms':>8s} {'exh ms':>8s} {'speed-up':>9s} "
        f"{'heur mm':>8s} {'exh mm':>8s} {'fraction':>9s} {'literal':>9s}"
    )
    for name, task in tasks.items():
        t_h, h = median_time(lambda task=task: plan(task), repeats)
        t_e, e = median_time(lambda task=task: plan(task, method="exhaustive"), exhaustive_repeats)
        lit = plan(task, variant="literal")
        dh = h.best.distance if h.best else float("nan")
        de = e.best.distance if e.best else float("nan")
        dl = lit.best.distance / de if lit.best else float("nan")
        rows[name] = {
            "heuristic_s": t_h,
            "exhaustive_s": t_e,
            "speedup": t_e / t_h,
            "heuristic_mm": dh,
            "exhaustive_mm": de,
            "fraction": dh / de,
            "literal_fraction": dl,
        }
        report(
            f"{name:16s} {t_h * 1e3:8.2f} {t_e * 1e3:8.1f} {t_e / t_h:8.0f}x "
            f"{dh:8.2f} {de:8.2f} {dh / de:9.3f} {dl:9.3f}"
        )
    med_h = float(np.median([r["heuristic_s"] for r in rows.values()]))
    min_speed = min(r["speedup"] for r in rows.values())
    min_frac = min(r["fraction"] for r in rows.values())
    report(
        f"heuristic median over tasks {med_h * 1e3:.2f} ms; smallest speed-up {min_speed:.0f}x; "
        f"smallest fraction of the exhaustive best {min_frac:.3f}"
    )
    suite = kimia_suite(suite_step)
    names = list(suite)
    if progress:
        from tqdm import tqdm

        names = tqdm(names, desc="kimia suite", leave=False)
    found = {"robust": 0, "literal": 0, "exhaustive": 0}
    fractions = {"robust": [], "literal": []}
    times = []
    for name in names:
        task = suite[name]
        e = plan(task, method="exhaustive")
        found["exhaustive"] += e.best is not None
        for variant in ("robust", "literal"):
            seconds, r = timed(lambda task=task, variant=variant: plan(task, variant=variant))
            if variant == "robust":
                times.append(seconds)
            if r.best is not None:
                found[variant] += 1
                if e.best is not None:
                    fractions[variant].append(r.best.distance / e.best.distance)
    n = len(suite)
    report(
        f"kimia suite: {n} targets, a 100 x 70 mm sponge each; heuristic median "
        f"{np.median(times) * 1e3:.2f} ms"
    )
    for variant in ("robust", "literal"):
        f = np.array(fractions[variant])
        summary = (
            f"median fraction {np.median(f):.3f}, min {f.min():.3f}, >= 0.95 on "
            f"{(f >= 0.95).sum()}/{f.size}"
            if f.size
            else "no grasp"
        )
        report(f"  {variant:8s} finds a grasp on {found[variant]}/{n}; {summary}")
    report(f"  exhaustive finds a grasp on {found['exhaustive']}/{n}")
    return {
        "tasks": rows,
        "heuristic_median_s": med_h,
        "suite_found": found,
        "suite_fractions": {k: list(v) for k, v in fractions.items()},
    }


def run_convex_comparison(report: Callable[[str], None] = print, *, repeats: int = 7) -> dict:
    """Convex planner vs heuristic cascade on the canonical tasks, in one process.

    Prints each planner's median time and their ratio, whether the top grasps use the
    same regions, and Kendall's tau between the two rankings over the candidates both
    keep (heuristic friction test passed and the hand's forces hold the grasp).

    Parameters
    ----------
    report : callable
        Receives each printed line.
    repeats : int
        Timed runs per planner and task.

    Returns
    -------
    dict
        Per-task figures.
    """
    from scipy.stats import kendalltau

    from hand import BarrettHand

    hand = BarrettHand()
    rows = {}
    report(
        f"{'task':16s} {'convex ms':>10s} {'heur ms':>8s} {'ratio':>6s} "
        f"{'top-1 regions':>14s} {'kendall tau':>12s} {'shared':>7s}"
    )
    for name, task in canonical_tasks().items():
        t_c, c = median_time(lambda task=task: plan(task, method="convex"), repeats)
        t_h, h = median_time(lambda task=task: plan(task), repeats)
        same = (
            c.best is not None
            and h.best is not None
            and c.details.threshold == h.details.threshold
            and sorted(c.best.regions) == sorted(h.best.regions)
        )
        tau, shared = float("nan"), 0
        if c.details.evaluation is not None:
            ev, arrays = c.details.evaluation, c.details.candidates
            keep = ev.hand_feasible & np.all(arrays.beta < hand.friction_angle, axis=1)
            shared = int(keep.sum())
            if shared >= 2:
                sub = arrays.subset(keep)
                heur_order, _, _ = lexicographic_order(c.details.prepared, sub, hand)
                heur_rank = np.empty(shared)
                heur_rank[heur_order] = np.arange(shared)
                conv_order = np.lexsort((-ev.hand_margin[keep], -ev.score[keep]))
                conv_rank = np.empty(shared)
                conv_rank[conv_order] = np.arange(shared)
                tau = float(kendalltau(heur_rank, conv_rank).statistic)
        rows[name] = {
            "convex_s": t_c,
            "heuristic_s": t_h,
            "ratio": t_c / t_h,
            "same_top_regions": same,
            "kendall_tau": tau,
            "shared": shared,
        }
        report(
            f"{name:16s} {t_c * 1e3:10.2f} {t_h * 1e3:8.2f} {t_c / t_h:6.1f} "
            f"{'same' if same else 'different':>14s} {tau:12.3f} {shared:7d}"
        )
    med = float(np.median([r["convex_s"] for r in rows.values()]))
    report(
        f"convex planner median over tasks {med * 1e3:.2f} ms; "
        f"top-1 regions agree on {sum(r['same_top_regions'] for r in rows.values())}"
        f"/{len(rows)} tasks"
    )
    return {"tasks": rows, "convex_median_s": med}
