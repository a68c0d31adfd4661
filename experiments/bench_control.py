"""Benchmark of the shape-control phase (``shapegrasp bench control``).

Figures of issue 10, measured in one process on the simulated workcell
(:class:`experiments.sim.Workcell`, default mesh), printed as medians and ratios:

- **controller efficiency** per canonical task and controller: the closed loop's true
  error reduction (simulator contour against the target) divided by the reduction of
  :func:`experiments.sim.best_open_loop` for the same grasp on the same simulator
  (targets: >= 0.9 adaptive, >= 0.8 diminishing rigidity, on every task), with the
  steps taken and the stopping reason;
- whether the adaptive controller reaches at least the diminishing-rigidity reduction
  on every task, in no more steps on the median task;
- **one controller step**: median time of tracking, correspondence (with the error of
  the stopping rule), Jacobian and QP, and of their sum per step (target <= 10 ms); the
  simulator's own solve (``hand``) and the frame rendering are reported apart;
- **the demo heart task**: the selected grasp's closed-loop reduction for both
  controllers, the task defined by vision on the demo frame.

The grasp of each task is the heuristic planner's selection (the paper's). Timings are
wall-clock on whatever else the machine is doing: noisy on a shared 2-core machine.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from experiments.control import CONTROLLER_NAMES, ControlRun, run_control
from experiments.scenarios import canonical_tasks
from planner import plan

OWN_PARTS = ("tracking", "correspondence", "jacobian", "qp")

__all__ = ["run", "step_timings"]


def step_timings(runs: list[ControlRun]) -> dict[str, float]:
    """Median seconds of each part of a step over every step of several loops.

    Parameters
    ----------
    runs : list of ControlRun

    Returns
    -------
    dict of str to float
        The four parts of the controller's own time, ``step`` (their sum per step),
        ``hand`` (the simulator's solve) and ``frame`` (rendering).
    """
    pooled = {p: np.concatenate([r.result.timings[p] for r in runs]) for p in OWN_PARTS}
    out = {p: float(np.median(v)) for p, v in pooled.items()}
    out["step"] = float(np.median(np.concatenate([r.result.step_time for r in runs])))
    for p in ("hand", "frame"):
        out[p] = float(np.median(np.concatenate([r.result.timings[p] for r in runs])))
    return out


def run(quick: bool = False, *, steps: int = 30, print_fn=print) -> dict[str, Any]:
    """Run the control benchmark and print its table.

    Parameters
    ----------
    quick : bool
        One task (``sponge-heart``) and a 6-step budget, for a smoke run.
    steps : int
        Step budget of each closed loop (ignored with ``quick``).
    print_fn : callable
        Where lines go.

    Returns
    -------
    dict
        ``tasks``: per task ``open_loop`` (reduction, travel) and per controller
        ``reduction``, ``efficiency``, ``steps``, ``stop``; ``timings`` (see
        :func:`step_timings`); ``demo``: reduction per controller; ``adaptive_at_least_dr``
        and ``median_steps`` per controller.
    """
    from experiments.sim import best_open_loop

    tasks = canonical_tasks()
    names = ["sponge-heart"] if quick else list(tasks)
    budget = 6 if quick else int(steps)
    report: dict[str, Any] = {"tasks": {}}
    runs: list[ControlRun] = []
    print_fn(
        f"{'task':16s} {'open-loop':>9s} | {'controller':21s} {'reduction':>9s} "
        f"{'efficiency':>10s} {'steps':>5s}  stop"
    )
    for name in names:
        task = tasks[name]
        grasp = plan(task).best
        if grasp is None:
            print_fn(f"{name:16s} no grasp selected")
            continue
        open_loop = best_open_loop(grasp, task)
        entry: dict[str, Any] = {
            "open_loop": {"reduction": float(open_loop.reduction), "travel": open_loop.travel}
        }
        for controller in CONTROLLER_NAMES:
            loop = run_control(task, controller=controller, steps=budget, grasp=grasp)
            runs.append(loop)
            eff = loop.reduction / open_loop.reduction if open_loop.reduction > 0 else np.nan
            entry[controller] = {
                "reduction": loop.reduction,
                "efficiency": float(eff),
                "steps": loop.result.steps,
                "stop": loop.result.stop,
                "lost": loop.lost,
                "tracking_px": float(np.nanmax(loop.tracking_px)),
            }
            print_fn(
                f"{name:16s} {open_loop.reduction:9.3f} | {controller:21s} {loop.reduction:9.3f} "
                f"{eff:10.3f} {loop.result.steps:5d}  {loop.result.stop}"
            )
        report["tasks"][name] = entry
    per = report["tasks"].values()
    report["adaptive_at_least_dr"] = all(
        e["adaptive"]["reduction"] >= e["diminishing-rigidity"]["reduction"] for e in per
    )
    report["median_steps"] = {
        c: float(np.median([e[c]["steps"] for e in per])) for c in CONTROLLER_NAMES
    }
    for c in CONTROLLER_NAMES:
        effs = [e[c]["efficiency"] for e in per]
        print_fn(
            f"{c}: efficiency min {min(effs):.3f}, median {np.median(effs):.3f}; "
            f"median steps {report['median_steps'][c]:.0f}"
        )
    verdict = report["adaptive_at_least_dr"]
    print_fn(f"adaptive reduction >= diminishing rigidity on every task: {verdict}")
    demo = {}
    for controller in CONTROLLER_NAMES:
        loop = run_control("demo", controller=controller, steps=budget)
        runs.append(loop)
        demo[controller] = loop.reduction
        print_fn(
            f"demo heart (vision task, selected grasp), {controller}: error "
            f"{loop.true_errors[0]:.2f} -> {loop.true_errors[-1]:.2f} mm, reduction "
            f"{loop.reduction:.3f} in {loop.result.steps} steps ({loop.result.stop})"
        )
    report["demo"] = demo
    timing = step_timings(runs)
    report["timings"] = timing
    print_fn(
        "one controller step, median ms: "
        + ", ".join(f"{p} {1e3 * timing[p]:.2f}" for p in OWN_PARTS)
        + f"; total {1e3 * timing['step']:.2f} (target <= 10)"
    )
    print_fn(
        f"apart: simulator solve (hand.move) {1e3 * timing['hand']:.1f} ms, frame rendering "
        f"{1e3 * timing['frame']:.1f} ms per step"
    )
    return report
