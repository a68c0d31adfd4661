"""Planner comparison: every method on a scenario suite, scored by the closed loop.

:func:`run_compare` runs, on every scenario of a suite (:mod:`experiments.suites`), the
methods

* ``heuristic``, ``convex``, ``exhaustive``: :func:`planner.plan`'s planners;
* ``random``: one seeded random grasp of the exhaustive baseline's valid set (every
  grasp that passes the Barrett constraints and the cascade's curvature, friction-cone
  and push-only tests, and pushes somewhere the target differs,
  :func:`planner.heuristic.ranking.pushes_target`);
* ``best-sampled``: the best closed-loop outcome over ``samples`` seeded grasps of
  that same set, the empirical upper reference,

each starting from the task that vision reads from the scenario's rendered frame. Each
method's grasp is then checked independently for force closure (scipy's HiGHS LP,
:func:`planner.force_closure` with ``method="lp"``, free and hand-restricted), driven
through the closed loop on the simulated workcell with the chosen controller
(:func:`experiments.control.run_control`: rendered frames, vision's tracking, the
controller) and given the controller-independent ``best_open_loop`` reduction.

Agreement between methods is measured against the paper's heuristic: whether the
top-1 contacts lie in the same grasp regions as the heuristic's top-1, and Kendall's
tau between a method's own ranking and the paper's lexicographic ranking
(:func:`planner.heuristic.ranking.lexicographic_order`, the ranking
``bench_planner.run_convex_comparison`` compares the convex one with) over the
method's ranked grasps: its returned grasps for the three planners, the sampled grasps
for ``random`` (ranked at random) and ``best-sampled`` (ranked by closed-loop outcome).
The ranking's predictive power is Spearman's rho, over the sampled grasps of a
scenario, between closed-loop reduction and three scores: the paper's distance key,
the convex achievable fraction and the combined convex score.

Determinism. The sweep is cut into work units (the selections, then every distinct
closed loop and open loop) that are pure functions of their arguments: every random
draw is seeded from ``seed`` and the scenario's name, never from a worker, and the
results are put back in a fixed order. Results therefore do not depend on the executor
or on the number of workers (:mod:`experiments.compare_executors`); only the measured
times (``selection_s``, ``loop_s``) vary between runs.

Cost. Measured on this 2-core machine while others worked: one closed loop (30-step
budget) takes about 1.8 s on the workcell's default 4 mm mesh and 1.2 s on a 6 mm one;
a ``best_open_loop`` on the grid's 7 corner directions 2 mm apart takes about 29 s and
7.5 s. Each suite therefore has a :class:`Fidelity`: the mesh, the loop's step budget,
``samples`` and the open-loop search (:data:`FIDELITY`). ``quick`` (CI)
uses a 6 mm mesh, 12 steps, 6 samples and the crudest open loop: the equal-travel
ray only (``levels=(1,)``, 2 mm apart, no local search), so its open-loop reduction is a
lower bound of the default one.
"""

from __future__ import annotations

import csv
import math
import os
import time
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from experiments.bounds import MAX_SAMPLES, MAX_SEED  # run_compare's (the command line's)
from experiments.compare_executors import EXECUTORS, Executor, make_executor
from experiments.suites import SUITES, Scenario, scenario, suite
from hand import BarrettHand
from planner import Grasp, GraspArrays, Task, plan
from planner.validation import check_count

__all__ = [
    "COLUMNS",
    "CONTROLLERS",
    "FIDELITY",
    "METHODS",
    "CompareResult",
    "Fidelity",
    "SweepInterrupted",
    "output_writers",
    "read_csv",
    "read_units",
    "rescore",
    "run_compare",
    "scored_by_method",
    "scored_reductions",
    "summarise",
]

#: Methods of the comparison, in report order.
METHODS = ("heuristic", "convex", "exhaustive", "random", "best-sampled")
#: The planners (methods that rank grasps by their own score).
PLANNERS = ("heuristic", "convex", "exhaustive")
#: Controllers of the closed loop (:class:`planner.control.ShapeController`).
CONTROLLERS = ("adaptive", "diminishing-rigidity")
#: The scores whose Spearman correlation with the closed-loop outcome is reported.
SCORES = ("distance", "fraction", "combined")
#: The score each planner ranks by (random and best-sampled have none).
OWN_SCORE = {"heuristic": "distance", "exhaustive": "distance", "convex": "combined"}

#: Columns of ``results.csv``, in order.
COLUMNS = (
    "scenario",
    "method",
    "found",
    "reason",
    "selection_s",
    "candidates",
    "funnel",
    "theta_c_deg",
    "phi_deg",
    "fc_free",
    "fc_free_margin",
    "fc_hand",
    "fc_hand_margin",
    "same_top_regions",
    "kendall_tau",
    "initial_error_mm",
    "final_error_mm",
    "reduction",
    "steps",
    "stop",
    "held",
    "open_loop_reduction",
    "fraction_of_best",
    "within_5pct",
    "rho_distance",
    "rho_fraction",
    "rho_combined",
    "loop_s",
)
#: Columns that hold measured wall-clock times (they differ between runs).
TIME_COLUMNS = ("selection_s", "loop_s")


@dataclass(frozen=True)
class Fidelity:
    """How finely the workcell and the references are run (the sweep's cost).

    Attributes
    ----------
    mesh_size : float
        Target edge length of the workcell's mesh, mm.
    steps : int
        Step budget of each closed loop.
    samples : int
        Seeded valid grasps of the exhaustive baseline run by ``best-sampled``.
    levels : tuple of float
        Components of the open-loop grid's directions (``best_open_loop``'s ``levels``).
    sweep_step : float
        Spacing of the open-loop grid along a ray, mm.
    max_evaluations : int
        Simulations of the open loop's local search.
    """

    mesh_size: float = 4.0
    steps: int = 30
    samples: int = 24
    levels: tuple[float, ...] = (0.0, 1.0)
    sweep_step: float = 2.0
    max_evaluations: int = 4

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mesh_size) and self.mesh_size > 0):
            raise ValueError(f"mesh_size must be positive mm, received {self.mesh_size!r}")
        for name in ("steps", "samples"):
            value = getattr(self, name)
            if int(value) != value or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, received {value!r}")
        if int(self.max_evaluations) != self.max_evaluations or self.max_evaluations < 0:
            raise ValueError(f"max_evaluations must be >= 0, received {self.max_evaluations!r}")


#: The fidelity of each suite (module docstring). ``default``: a 6 mm mesh (about half
#: the nodes of the workcell's 4 mm default; the control tests use it too), the
#: controller's 30-step budget, the issue's 24 samples and the open-loop grid's corner
#: directions (0 or 1 per finger) 2 mm apart without local search, which is what the
#: 36-scenario suite affords on 2 shared cores (about a minute of CPU per scenario).
#: ``quick``: 12 steps, 6 samples and the equal-travel open-loop ray only, for CI.
FIDELITY = {
    "default": Fidelity(mesh_size=6.0, steps=30, samples=24, max_evaluations=0),
    "quick": Fidelity(mesh_size=6.0, steps=12, samples=6, levels=(1.0,), max_evaluations=0),
}


@dataclass(frozen=True)
class _Config:
    """What every work unit needs (small and picklable)."""

    suite: str
    controller: str
    seed: int
    fidelity: Fidelity


@dataclass
class CompareResult:
    """Outcome of :func:`run_compare`.

    Attributes
    ----------
    rows : list of dict
        One per scenario x method (keys :data:`COLUMNS`; None where missing).
    summary : dict of str to dict
        Per method: the figures of the report's summary table (:func:`summarise`).
    scenarios : list of str
        Scenario names, in suite order.
    methods : tuple of str
    files : dict of str to Path
        Outputs written (``csv``, ``report``, figures).
    wall_s : float
        Wall-clock seconds of the sweep (outputs excluded).
    settings : dict
        Suite, controller, seed, executor, workers and the fidelity used.
    samples : dict of str to list of dict
        Per scenario, the sampled grasps' scores and closed-loop outcomes.
    """

    rows: list[dict[str, Any]]
    summary: dict[str, dict[str, float]]
    scenarios: list[str]
    methods: tuple[str, ...]
    files: dict[str, Path] = field(default_factory=dict)
    wall_s: float = 0.0
    settings: dict[str, Any] = field(default_factory=dict)
    samples: dict[str, list[dict[str, Any]]] = field(default_factory=dict)


# --------------------------------------------------------------------------- seeds, caches


def derived_seed(seed: int, *keys: str) -> int:
    """A 32-bit seed from the sweep's seed and names (a scenario, a purpose).

    Parameters
    ----------
    seed : int
        The sweep's seed.
    *keys : str
        Names that make the stream (e.g. the scenario's name and ``"samples"``).

    Returns
    -------
    int
        The same on every machine, process and worker.
    """
    entropy = [int(seed)] + [zlib.crc32(k.encode()) for k in keys]
    return int(np.random.SeedSequence(entropy).generate_state(1)[0])


@lru_cache(maxsize=4)
def _pool(suite_name: str, name: str) -> tuple[list[Grasp], float]:
    """Every valid grasp of the exhaustive baseline for a scenario, and its time."""
    task = scenario(suite_name, name).task()
    start = time.perf_counter()
    result = plan(task, method="exhaustive", max_grasps=1_000_000)
    return result.grasps, time.perf_counter() - start


def _sample_indices(cfg: _Config, name: str, size: int) -> np.ndarray:
    rng = np.random.default_rng(derived_seed(cfg.seed, name, "samples"))
    return np.sort(rng.choice(size, size=min(cfg.fidelity.samples, size), replace=False))


# --------------------------------------------------------------------------- work units


def _funnel_text(funnel: dict) -> str:
    return ";".join(f"{stage}:{count}" for stage, count in funnel.items())


def select_unit(args: tuple[_Config, str, str]) -> dict[str, Any]:
    """Work unit: one method's selection on one scenario (a grasp, or why none).

    Parameters
    ----------
    args : tuple
        ``(config, scenario name, method)``; ``method`` is one of :data:`METHODS`
        without ``best-sampled``, or ``"samples"`` (the best-sampled grasps).

    Returns
    -------
    dict
        ``grasps`` (the ranked grasps, best first; the sampled ones for ``"samples"``,
        with ``indices`` into the valid set), ``reason``, ``selection_s``,
        ``candidates``, ``funnel``.
    """
    cfg, name, method = args
    task = scenario(cfg.suite, name).task()
    if method in PLANNERS:
        repeats = 1 if method == "exhaustive" else 3
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            result = plan(task, method=method)
            times.append(time.perf_counter() - start)
        return {
            "grasps": result.grasps,
            "reason": result.reason or "",
            "selection_s": float(np.median(times)),
            "candidates": len(result.grasps),
            "funnel": _funnel_text(result.funnel),
        }
    pool, seconds = _pool(cfg.suite, name)
    out = {
        "grasps": [],
        "reason": "" if pool else "the exhaustive baseline finds no valid grasp",
        "selection_s": seconds,
        "candidates": len(pool),
        "funnel": f"valid grasps:{len(pool)}",
    }
    if not pool:
        return out
    if method == "random":
        rng = np.random.default_rng(derived_seed(cfg.seed, name, "random"))
        out["grasps"] = [pool[int(rng.integers(len(pool)))]]
    elif method == "samples":
        idx = _sample_indices(cfg, name, len(pool))
        out["grasps"] = [pool[i] for i in idx]
        out["indices"] = idx.tolist()
        out["funnel"] += f";sampled:{idx.size}"
    else:
        raise ValueError(f"unknown selection {method!r}")
    return out


def _unpack(args: tuple[_Config, str, Grasp]) -> tuple[_Config, str, Grasp, Task]:
    cfg, name, grasp = args
    return cfg, name, grasp, scenario(cfg.suite, name).task()


def loop_unit(args: tuple[_Config, str, Grasp]) -> dict[str, Any]:
    """Work unit: the closed loop of one grasp on one scenario's workcell.

    Parameters
    ----------
    args : tuple
        ``(config, scenario name, grasp)``.

    Returns
    -------
    dict
        ``initial_error``, ``final_error`` (mm, the simulator's truth), ``reduction``,
        ``steps``, ``stop``, ``held``, ``final_contour`` (N, 2) mm, ``fingertips``
        (3, 2) mm, ``radius`` mm, ``loop_s``; or ``error`` when the loop failed.
    """
    from experiments.control import run_control

    cfg, name, grasp, task = _unpack(args)
    start = time.perf_counter()
    try:
        run = run_control(
            task,
            controller=cfg.controller,
            steps=cfg.fidelity.steps,
            grasp=grasp,
            mesh_size=cfg.fidelity.mesh_size,
            seed=derived_seed(cfg.seed, name, "workcell"),
        )
    except (ValueError, RuntimeError, ArithmeticError) as err:
        return {"error": f"closed loop failed: {err}", "loop_s": time.perf_counter() - start}
    stop = run.result.stop
    return {
        "initial_error": float(run.true_errors[0]),
        "final_error": float(run.final_error),
        "reduction": float(run.reduction),
        "steps": int(run.result.steps),
        "stop": stop,
        "held": bool(run.held),  # the one rule: a lost observation is not a held grasp
        "final_contour": np.asarray(run.final_contour),
        "fingertips": np.asarray(run.final_fingertips),
        "radius": float(run.radius),
        "loop_s": time.perf_counter() - start,
    }


def _best_open_loop():
    try:
        from experiments.sim import best_open_loop
    except ImportError:  # the package root does not export it yet
        from experiments.sim.openloop import best_open_loop
    return best_open_loop


def open_loop_unit(args: tuple[_Config, str, Grasp]) -> dict[str, Any]:
    """Work unit: ``best_open_loop`` of one grasp on one scenario (at the fidelity).

    Parameters
    ----------
    args : tuple
        ``(config, scenario name, grasp)``.

    Returns
    -------
    dict
        ``reduction`` and ``travel`` (3,) mm; or ``error`` when the search failed.
    """
    cfg, name, grasp, task = _unpack(args)
    f = cfg.fidelity
    try:
        res = _best_open_loop()(
            grasp,
            task,
            mesh_size=f.mesh_size,
            levels=f.levels,
            sweep_step=f.sweep_step,
            max_evaluations=f.max_evaluations,
        )
    except (ValueError, RuntimeError, ArithmeticError) as err:
        return {"error": f"open loop failed: {err}"}
    return {"reduction": float(res.reduction), "travel": np.asarray(res.travel)}


def _grasp_key(grasp: Grasp) -> bytes:
    """Identity of a grasp for sharing its loops between methods (exact values)."""
    return np.concatenate(
        [np.asarray(grasp.contacts, float).ravel(), [grasp.theta_c, grasp.phi]]
    ).tobytes()


# --------------------------------------------------------------------------- scoring


def grasp_arrays(grasps: Sequence[Grasp]) -> GraspArrays:
    """The :class:`planner.GraspArrays` of a list of grasps (at least one).

    Parameters
    ----------
    grasps : sequence of Grasp

    Returns
    -------
    GraspArrays
    """
    if not grasps:
        raise ValueError("grasp_arrays needs at least one grasp")
    return GraspArrays(
        theta_c=np.array([g.theta_c for g in grasps]),
        phi=np.array([g.phi for g in grasps]),
        convergence=np.array([g.convergence for g in grasps]),
        contacts=np.array([g.contacts for g in grasps]),
        normals=np.array([g.normals for g in grasps]),
        beta=np.array([g.beta for g in grasps]),
        distance=np.array([g.distance for g in grasps]),
        curvature=np.array([g.curvature for g in grasps]),
        centre_offset=np.array([g.centre_offset for g in grasps]),
        regions=np.array([g.regions for g in grasps], dtype=np.int64),
    )


def kendall_vs_paper(prep, grasps: Sequence[Grasp], own_order: np.ndarray, hand) -> float:
    """Kendall's tau between a ranking of grasps and the paper's lexicographic ranking.

    Parameters
    ----------
    prep : planner.prepared.PreparedTask
        The task's prepared geometry.
    grasps : sequence of Grasp
        The candidates both rankings order (at least 2).
    own_order : ndarray of int, shape (K,)
        The method's order of ``grasps``, best first.
    hand : hand.BarrettHand

    Returns
    -------
    float
        In [-1, 1] (NaN with fewer than 2 grasps or a constant ranking).
    """
    from scipy.stats import kendalltau

    from planner.heuristic.ranking import lexicographic_order

    k = len(grasps)
    if k < 2:
        return float("nan")
    paper, _, _ = lexicographic_order(prep, grasp_arrays(grasps), hand)
    rank_paper, rank_own = np.empty(k), np.empty(k)
    rank_paper[paper] = np.arange(k)
    rank_own[np.asarray(own_order)] = np.arange(k)
    return float(kendalltau(rank_own, rank_paper).statistic)


def region_triple(prep, regions, grasp: Grasp) -> tuple[int, ...]:
    """The heuristic's grasp region of each contact of a grasp (-1 outside every region).

    Parameters
    ----------
    prep : planner.prepared.PreparedTask
    regions : planner.heuristic.regions.Regions
        The heuristic's regions.
    grasp : Grasp

    Returns
    -------
    tuple of int
        Sorted region indices of the three contacts (nearest resampled contour point).
    """
    d = np.linalg.norm(prep.initial[None, :, :] - grasp.contacts[:, None, :], axis=2)
    nearest = np.argmin(d, axis=1)
    out = []
    for idx in nearest:
        hit = [r for r, members in enumerate(regions.initial_idx) if np.any(members == idx)]
        out.append(hit[0] if hit else -1)
    return tuple(sorted(out))


def _spearman(x: np.ndarray, y: np.ndarray) -> float:
    from scipy.stats import spearmanr

    if x.size < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return float("nan")
    return float(spearmanr(x, y).statistic)


def sample_scores(task: Task, prep, grasps: Sequence[Grasp], hand) -> dict[str, np.ndarray]:
    """The three scores of :data:`SCORES` for grasps (higher is better for each).

    Parameters
    ----------
    task : planner.Task
    prep : planner.prepared.PreparedTask
    grasps : sequence of Grasp
    hand : hand.BarrettHand

    Returns
    -------
    dict of str to ndarray, shape (K,)
        ``distance``: the paper's key (summed contact-to-target distance, mm);
        ``fraction``: the convex achievable fraction; ``combined``: the convex score
        (the lowest finite score minus 1 where the hand cannot hold the grasp, so that
        it ranks last).
    """
    from planner.convex.evaluate import evaluate_candidates

    arr = grasp_arrays(grasps)
    ev = evaluate_candidates(
        prep.initial,
        prep.target,
        task.centre,
        arr.contacts,
        arr.normals,
        arr.convergence,
        hand=hand,
    )
    combined = np.asarray(ev.score, dtype=np.float64)
    finite = np.isfinite(combined)
    floor = (combined[finite].min() if finite.any() else 0.0) - 1.0
    return {
        "distance": arr.distance.astype(np.float64),
        "fraction": np.asarray(ev.fraction, dtype=np.float64),
        "combined": np.where(finite, combined, floor),
    }


def _force_closure(grasp: Grasp, hand) -> dict[str, Any]:
    from planner import force_closure

    free = force_closure(grasp.contacts, grasp.normals, hand.mu, method="lp")
    own = force_closure(
        grasp.contacts, grasp.normals, hand.mu, directions=grasp.push_directions, method="lp"
    )
    return {
        "fc_free": bool(free.feasible),
        "fc_free_margin": float(free.margin),
        "fc_hand": bool(own.feasible),
        "fc_hand_margin": float(own.margin),
    }


# --------------------------------------------------------------------------- the sweep


class _Progress:
    """A tqdm bar over scenario x method; a row advances when its last unit is done."""

    def __init__(self, total: int, enabled: bool) -> None:
        self._bar = None
        if enabled:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc="scenario x method", unit="row", ncols=80)
        self._pending: dict[tuple[str, str], set] = {}

    def expect(self, row: tuple[str, str], units: set) -> None:
        if units:
            self._pending[row] = set(units)
        elif self._bar is not None:
            self._bar.update(1)

    def done(self, unit) -> None:
        for row in list(self._pending):
            waiting = self._pending[row]
            waiting.discard(unit)
            if not waiting:
                del self._pending[row]
                if self._bar is not None:
                    self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by Ctrl-C (a ``KeyboardInterrupt``); what it finished is kept.

    Parameters
    ----------
    path : Path or None
        The ``units.pkl`` holding the finished units (None without an output folder).
    done : int
        Work units finished before the interruption.

    The message says how many units were kept and where, e.g.
    ``"12 finished work units kept in out/units.pkl"``.
    """

    def __init__(self, path: Path | None, done: int) -> None:
        where = "not kept (no output folder)" if path is None else f"kept in {path}"
        super().__init__(f"{done} finished work unit{'' if done == 1 else 's'} {where}")
        self.path = path
        self.done = done


class _UnitStore:
    """The sweep's raw results, kept in ``units.pkl`` while the sweep runs.

    Every finished unit is recorded here; the file is rewritten (to a temporary file
    renamed over it, so a reader never sees half a file) when the units recorded since the
    last write are worth it: at least a second, and ten times the last write's duration
    (so writing costs at most about a tenth of the sweep), have passed. :meth:`save` with
    ``final`` or after an interruption writes whatever is there.
    """

    def __init__(self, path: Path | None, cfg: _Config, names, methods) -> None:
        self.path = path
        self.units = {
            "complete": False,
            "cfg": cfg,
            "names": list(names),
            "methods": tuple(methods),
            "sel": {},
            "loop_res": {},
            "open_res": {},
            "best": {},
        }
        self.done = 0
        self._next = 0.0
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)

    def record(self, table: str, key, value) -> None:
        """Keep one finished unit's result under ``units[table][key]``."""
        self.units[table][key] = value
        self.done += 1
        if time.monotonic() >= self._next:
            self.save()

    def save(self, *, complete: bool = False) -> None:
        """Write ``units.pkl`` now (atomically); ``complete`` marks a finished sweep."""
        if self.path is None:
            return
        import pickle

        start = time.monotonic()
        self.units["complete"] = complete
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        try:
            tmp.write_bytes(pickle.dumps(self.units))
            os.replace(tmp, self.path)
        finally:
            tmp.unlink(missing_ok=True)
        took = time.monotonic() - start
        self._next = time.monotonic() + max(1.0, 10.0 * took)


def read_units(path: str | Path) -> dict[str, Any]:
    """The raw results kept by a sweep in its ``units.pkl``, finished or interrupted.

    Parameters
    ----------
    path : str or Path
        A ``units.pkl``, or the :func:`run_compare` output folder holding it.

    Returns
    -------
    dict
        ``complete`` (False for a sweep that was interrupted or is still running),
        ``cfg``, ``names``, ``methods`` and the finished units by key: ``sel``
        (selections), ``loop_res`` (closed loops), ``open_res`` (open loops), ``best``
        (each scenario's best sampled grasp, once known).

    Raises
    ------
    FileNotFoundError
        When there is no such file.
    ValueError
        When the file is not a sweep's units.
    """
    import pickle

    file = Path(path)
    if file.is_dir():
        file = file / "units.pkl"
    data = pickle.loads(file.read_bytes())
    if isinstance(data, tuple) and len(data) == 7:  # written before the sweep kept it live
        keys = ("cfg", "names", "methods", "sel", "loop_res", "open_res", "best")
        data = {"complete": True, **dict(zip(keys, data, strict=True))}
    if not isinstance(data, dict) or "complete" not in data:
        raise ValueError(f"{file} does not hold the units of a compare sweep")
    return data


def _run_units(executor: Executor, fn, items: list, progress: _Progress, keys: list, keep) -> list:
    """Run the units; ``keep(i, value)`` records each as it finishes (for units.pkl)."""
    out: list[Any] = [None] * len(items)
    for i, value in executor.run(fn, items):
        out[i] = value
        keep(i, value)
        progress.done(keys[i])
    return out


def run_compare(
    suite: str = "default",
    methods: Sequence[str] = METHODS,
    controller: str = "adaptive",
    workers: int = 1,
    executor: str | Executor = "local",
    scheduler: str | None = None,
    out: str | Path | None = None,
    progress: bool = True,
    seed: int = 0,
    samples: int | None = None,
    *,
    scenarios: Sequence[str] | None = None,
    fidelity: Fidelity | None = None,
    figures: bool = True,
    write: bool = True,
) -> CompareResult:
    """Run the planner comparison on a suite and write its outputs.

    Parameters
    ----------
    suite : {"default", "quick"}
        The scenario suite (:func:`experiments.suites.suite`).
    methods : sequence of str
        Methods of :data:`METHODS` to run (``best-sampled`` is needed for the fractions
        and the Spearman correlations; without it those columns are missing).
    controller : {"adaptive", "diminishing-rigidity"}
        Controller of the closed loop.
    workers : int
        Processes (``executor="local"``) or LocalCluster workers (``"dask"``).
    executor : {"local", "dask"} or Executor
        Where the work units run (:mod:`experiments.compare_executors`).
    scheduler : str, optional
        Dask scheduler address (``executor="dask"``); an in-process LocalCluster if None.
    out : str or Path, optional
        Folder for ``results.csv``, ``report.md`` and the figures (nothing if None); the
        raw unit results are also kept there (``units.pkl``) before they are scored.
    progress : bool
        Show a tqdm bar over scenario x method.
    seed : int
        Seed of every random draw (random grasp, samples, workcell noise).
    samples : int, optional
        Grasps sampled by ``best-sampled`` (the suite's :data:`FIDELITY` if None).
    scenarios : sequence of str, optional
        Run only these scenarios of the suite (in suite order).
    fidelity : Fidelity, optional
        Mesh, loop budget, samples and open-loop search (the suite's if None;
        ``samples`` overrides its ``samples``).
    figures : bool
        Write the figures (with ``out``).

    write : bool
        Whether to write the outputs into ``out`` at the end (``units.pkl`` is written
        during the sweep either way); False for a caller that prints the results first
        and writes each file on its own (:func:`output_writers`).
    Returns
    -------
    CompareResult

    Raises
    ------
    ValueError
        For an unknown suite, method, controller, executor or scenario, an empty or
        string ``scenarios``, a ``seed`` that is not an integer in [0, :data:`MAX_SEED`]
        or ``samples`` not an integer in [1, :data:`MAX_SAMPLES`].
    """
    if suite not in SUITES:
        raise ValueError(f"suite must be one of {SUITES}, received {suite!r}")
    methods = tuple(methods)
    bad = [m for m in methods if m not in METHODS]
    if bad or not methods or len(set(methods)) != len(methods):
        raise ValueError(f"methods must be distinct names of {METHODS}, received {methods!r}")
    methods = tuple(m for m in METHODS if m in methods)
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, received {controller!r}")
    seed = check_count("seed", seed, 0, most=MAX_SEED)
    fid = FIDELITY[suite] if fidelity is None else fidelity
    if samples is not None:
        fid = replace(fid, samples=check_count("samples", samples, 1, most=MAX_SAMPLES))
    if scenarios is not None and (isinstance(scenarios, str) or not len(scenarios)):
        raise ValueError(
            f"scenarios must be a non-empty sequence of scenario names, received {scenarios!r}"
        )
    names = [s.name for s in _scenarios_of(suite, scenarios)]
    cfg = _Config(suite=suite, controller=controller, seed=seed, fidelity=fid)
    if isinstance(executor, str):
        if executor not in EXECUTORS:
            raise ValueError(f"executor must be one of {EXECUTORS}, received {executor!r}")
        ex: Executor = make_executor(executor, workers, scheduler)
        own = True
    else:
        ex, own = executor, False
    bar = _Progress(len(names) * len(methods), progress)
    start = time.perf_counter()
    store = _UnitStore(None if out is None else Path(out) / "units.pkl", cfg, names, methods)
    interrupted = False
    try:
        result = _sweep(cfg, names, methods, ex, bar, store)
    except KeyboardInterrupt:
        interrupted = True
        store.save()  # everything finished so far
        raise SweepInterrupted(store.path, store.done) from None
    finally:
        bar.close()
        if own:
            ex.close(cancel=interrupted)
    result.wall_s = time.perf_counter() - start
    result.settings = {
        "suite": suite,
        "controller": controller,
        "seed": int(seed),
        "executor": ex.name,
        "workers": ex.workers,
        "fidelity": fid,
    }
    if out is not None and write:
        write_outputs(result, out, figures=figures)
    return result


def _scenarios_of(suite_name: str, names: Sequence[str] | None) -> list[Scenario]:
    every = suite(suite_name)
    if names is None:
        return every
    for n in names:
        scenario(suite_name, n)  # raises for an unknown name
    chosen = set(names)
    return [s for s in every if s.name in chosen]


def _sweep(
    cfg: _Config, names: list[str], methods: tuple[str, ...], ex, bar, store: _UnitStore
) -> CompareResult:
    # everything the scoring below imports, loaded now: a long sweep scores with the code
    # it started with
    import scipy.stats  # noqa: F401

    import planner.convex.evaluate  # noqa: F401
    import planner.heuristic.ranking  # noqa: F401

    singles = [m for m in methods if m != "best-sampled"]
    want_samples = "best-sampled" in methods
    # phase 1: selections (cheap), one unit per scenario x method, plus the samples
    sel_items = [(cfg, n, m) for n in names for m in singles]
    if want_samples:
        sel_items += [(cfg, n, "samples") for n in names]
    sel_keys = [("select", n, m) for _, n, m in sel_items]

    def keep_selection(i, value):
        store.record("sel", sel_keys[i], value)

    sel_done = _run_units(ex, select_unit, sel_items, bar, sel_keys, keep_selection)
    sel = dict(zip(sel_keys, sel_done, strict=True))
    # phase 2: every distinct closed loop and the open loops of the methods' grasps
    loops: dict[tuple[str, bytes], Grasp] = {}
    opens: dict[tuple[str, bytes], Grasp] = {}
    for n in names:
        for m in methods:
            s = sel[("select", n, "samples" if m == "best-sampled" else m)]
            chosen = s["grasps"] if m == "best-sampled" else s["grasps"][:1]
            units = set()
            for g in chosen:
                key = (n, _grasp_key(g))
                loops[key] = g
                units.add(("loop",) + key)
                if m != "best-sampled":
                    opens[key] = g
                    units.add(("open",) + key)
            if m == "best-sampled" and chosen:
                units.add(("best-open", n))
            bar.expect((n, m), units)
    # scenario by scenario (its open loops first, the longest units), so that rows finish
    # along the way and the workers stay busy to the end
    work = [("open", k, g, open_loop_unit) for k, g in opens.items()]
    work += [("loop", k, g, loop_unit) for k, g in loops.items()]
    work.sort(key=lambda w: names.index(w[1][0]))  # stable: opens before loops
    keys = [(kind,) + k for kind, k, _, _ in work]
    items = [(fn, (cfg, k[0], g)) for _, k, g, fn in work]

    def keep_loop(i, value):
        store.record("loop_res" if keys[i][0] == "loop" else "open_res", keys[i][1:], value)

    done = _run_units(ex, _dispatch, items, bar, keys, keep_loop)
    loop_res = {k[1:]: v for k, v in zip(keys, done, strict=True) if k[0] == "loop"}
    open_res = {k[1:]: v for k, v in zip(keys, done, strict=True) if k[0] == "open"}
    # phase 3: the open loop of each scenario's best sampled grasp (if not already run)
    best: dict[str, tuple[int, Grasp] | None] = {}
    extra_items, extra_keys = [], []
    for n in names:
        if not want_samples:
            continue
        best[n] = _best_sample(sel[("select", n, "samples")]["grasps"], n, loop_res)
        store.units["best"][n] = best[n]
        if best[n] is None:
            bar.done(("best-open", n))
            continue
        key = (n, _grasp_key(best[n][1]))
        if key in open_res:
            bar.done(("best-open", n))
        else:
            extra_items.append((open_loop_unit, (cfg, n, best[n][1])))
            extra_keys.append(("best-open", n))
    extra_keys_open = [(n, _grasp_key(g)) for _, (_, n, g) in extra_items]

    def keep_extra(i, value):
        store.record("open_res", extra_keys_open[i], value)

    extra_done = _run_units(ex, _dispatch, extra_items, bar, extra_keys, keep_extra)
    for key, value in zip(extra_keys_open, extra_done, strict=True):
        open_res[key] = value
    store.save(complete=True)
    return score_units(cfg, names, methods, sel, loop_res, open_res, best)


def score_units(cfg, names, methods, sel, loop_res, open_res, best) -> CompareResult:
    """Rows, summary and sample tables from the work units' results (no simulation).

    Parameters
    ----------
    cfg : _Config
    names : list of str
        Scenario names.
    methods : tuple of str
    sel, loop_res, open_res, best : dict
        Selections, closed loops and open loops by key, and each scenario's best
        sampled grasp, as the sweep collects them (and ``units.pkl`` keeps them).

    Returns
    -------
    CompareResult
        Without ``wall_s``, ``settings`` and ``files``.
    """
    hand = BarrettHand()
    rows, sample_tables = [], {}
    for n in names:
        new_rows, table = _scenario_rows(cfg, n, methods, sel, loop_res, open_res, best, hand)
        rows += new_rows
        sample_tables[n] = table
    return CompareResult(
        rows=rows,
        summary=summarise(rows, methods),
        scenarios=names,
        methods=methods,
        samples=sample_tables,
    )


def rescore(folder: str | Path, out: str | Path | None = None, *, figures: bool = True):
    """Score a finished sweep again from its ``units.pkl`` and write the outputs.

    For a report or figures changed after a long sweep, or a sweep whose scoring
    failed: no selection or simulation is repeated. The measured times are those of
    the sweep; its wall time is not known here (reported as NaN).

    Parameters
    ----------
    folder : str or Path
        A :func:`run_compare` output folder holding ``units.pkl``.
    out : str or Path, optional
        Where to write (``folder`` if None).
    figures : bool

    Returns
    -------
    CompareResult
    """
    units = read_units(folder)
    if not units["complete"]:
        n = sum(len(units[k]) for k in ("sel", "loop_res", "open_res"))
        raise ValueError(
            f"{Path(folder) / 'units.pkl'} holds an interrupted sweep ({n} finished work "
            f"unit{'' if n == 1 else 's'}): rescore needs a finished one; run the sweep again"
        )
    cfg = units["cfg"]
    result = score_units(
        cfg,
        units["names"],
        units["methods"],
        *(units[k] for k in ("sel", "loop_res", "open_res", "best")),
    )
    result.wall_s = float("nan")
    result.settings = {
        "suite": cfg.suite,
        "controller": cfg.controller,
        "seed": cfg.seed,
        "executor": "unknown (rescored)",
        "workers": 0,
        "fidelity": cfg.fidelity,
        "rescored": True,
    }
    write_outputs(result, Path(folder) if out is None else out, figures=figures)
    return result


def _dispatch(item):
    fn, args = item
    return fn(args)


def _score(held: Any, reduction: Any) -> float:
    """A closed loop's outcome as the comparison scores it: its reduction when it held
    the grasp to the end, else 0 (a lost grasp, or no outcome); ``held`` and
    ``reduction`` as a loop unit or a row holds them (CSV strings too)."""
    return float(reduction) if _truth(held) and not _missing(reduction) else 0.0


def _loop_score(res: dict[str, Any]) -> float:
    """:func:`_score` of a closed-loop unit's result."""
    return _score(res["held"], res["reduction"])


def _best_sample(grasps, name, loop_res) -> tuple[int, Grasp] | None:
    """The sampled grasp with the best scored closed-loop outcome (:func:`_loop_score`:
    a lost grasp's last reduction is no outcome to hold a planner to); ties go to a loop
    that held, then to the first sampled."""
    scored = []
    for i, g in enumerate(grasps):
        res = loop_res[(name, _grasp_key(g))]
        if "error" not in res:
            scored.append(((_loop_score(res), bool(res["held"])), -i, g))
    if not scored:
        return None
    _, neg_i, g = max(scored, key=lambda t: (t[0], t[1]))
    return -neg_i, g


def _scenario_rows(cfg, name, methods, sel, loop_res, open_res, best, hand):
    """The rows of one scenario, and its table of sampled grasps."""
    task = scenario(cfg.suite, name).task()
    heur = plan(task, hand)
    prep = heur.details.prepared
    regions = heur.details.regions
    ref_regions = region_triple(prep, regions, heur.best) if heur.best and regions else None
    table: list[dict[str, Any]] = []
    rho = dict.fromkeys(SCORES, float("nan"))
    rho_note = ""
    sampled: list[Grasp] = []
    if "best-sampled" in methods:
        s = sel[("select", name, "samples")]
        sampled = [g for g in s["grasps"] if "error" not in loop_res[(name, _grasp_key(g))]]
        if sampled:
            scores = sample_scores(task, prep, sampled, hand)
            loops = [loop_res[(name, _grasp_key(g))] for g in sampled]
            outcome = np.array([_loop_score(res) for res in loops])  # lost: 0
            for key in SCORES:
                rho[key] = _spearman(scores[key], outcome)
            for i, g in enumerate(sampled):
                table.append(
                    {
                        "index": s["indices"][s["grasps"].index(g)],
                        "reduction": float(loops[i]["reduction"]),
                        "held": bool(loops[i]["held"]),
                        "scored": float(outcome[i]),
                    }
                    | {k: float(scores[k][i]) for k in SCORES}
                )
        if any(math.isnan(v) for v in rho.values()):
            rho_note = "Spearman rho undefined (fewer than 3 sampled outcomes or a constant score)"
    rows = []
    for m in methods:
        s = sel[("select", name, "samples" if m == "best-sampled" else m)]
        row: dict[str, Any] = dict.fromkeys(COLUMNS)
        row.update(scenario=name, method=m, funnel=s["funnel"], candidates=s["candidates"])
        row.update({f"rho_{k}": rho[k] for k in SCORES})
        notes = [rho_note] if rho_note else []
        if m == "best-sampled":
            pick = best.get(name)
            grasp = None if pick is None else pick[1]
            loops_s = sum(loop_res[(name, _grasp_key(g))]["loop_s"] for g in s["grasps"])
            row["selection_s"] = s["selection_s"] + loops_s
            row["candidates"] = len(s["grasps"])
            if grasp is not None:
                order = np.argsort([-t["scored"] for t in table], kind="stable")
                row["kendall_tau"] = kendall_vs_paper(prep, sampled, order, hand)
        else:
            grasp = s["grasps"][0] if s["grasps"] else None
            row["selection_s"] = s["selection_s"]
            if m in PLANNERS and grasp is not None:
                order = np.arange(len(s["grasps"]))
                row["kendall_tau"] = kendall_vs_paper(prep, s["grasps"], order, hand)
            elif m == "random" and grasp is not None and sampled:
                rng = np.random.default_rng(derived_seed(cfg.seed, name, "random-order"))
                row["kendall_tau"] = kendall_vs_paper(
                    prep, sampled, rng.permutation(len(sampled)), hand
                )
        if grasp is None:
            row["found"] = False
            reason = s["reason"] or "no sampled grasp had a closed-loop outcome"
            row["reason"] = "; ".join([reason, *notes])
            rows.append(row)
            continue
        row["found"] = True
        row["theta_c_deg"] = math.degrees(grasp.theta_c)
        row["phi_deg"] = math.degrees(grasp.phi)
        row.update(_force_closure(grasp, hand))
        row["same_top_regions"] = bool(
            ref_regions is not None and region_triple(prep, regions, grasp) == ref_regions
        )
        if ref_regions is None:
            notes.append("no heuristic grasp regions to compare with")
        if row["kendall_tau"] is None or math.isnan(row["kendall_tau"]):
            row["kendall_tau"] = float("nan")
            notes.append("Kendall tau undefined (fewer than 2 ranked grasps)")
        key = (name, _grasp_key(grasp))
        loop = loop_res[key]
        row["loop_s"] = loop["loop_s"]
        if "error" in loop:
            notes.append(loop["error"])
        else:
            for col, k in (
                ("initial_error_mm", "initial_error"),
                ("final_error_mm", "final_error"),
                ("reduction", "reduction"),
                ("steps", "steps"),
                ("stop", "stop"),
                ("held", "held"),
            ):
                row[col] = loop[k]
            row["_figure"] = loop
        ol = open_res.get(key, {"error": "open loop not run"})
        if "error" in ol:
            notes.append(ol["error"])
        else:
            row["open_loop_reduction"] = ol["reduction"]
        row["_grasp"] = grasp
        row["reason"] = "; ".join(notes)
        rows.append(row)
    _fractions(rows)
    return rows, table


def scored_reductions(rows: Sequence[dict[str, Any]]) -> list[float | None]:
    """Each row's reduction as the comparison scores it, in the order of ``rows``.

    On a scenario where some method found a grasp (so a grasp exists), a run that held
    its grasp to the end of the loop scores its measured reduction; a method that found
    no grasp, or whose loop lost the grasp, lost the object from view or failed, scores
    0: it reshaped nothing under control (``shapegrasp control`` calls such a run
    failed). A scenario where no method found a grasp (a target that needs pulling
    everywhere) is left out (None): finding none is the right answer there.

    Parameters
    ----------
    rows : sequence of dict
        Rows of :class:`CompareResult` or of :func:`read_csv`, any scenarios.

    Returns
    -------
    list of float or None
    """
    exists = {r["scenario"] for r in rows if _truth(r["found"])}
    out: list[float | None] = []
    for r in rows:
        if r["scenario"] not in exists:
            out.append(None)
        elif _truth(r["found"]):
            out.append(_score(r["held"], r["reduction"]))
        else:
            out.append(0.0)
    return out


def scored_by_method(rows: Sequence[dict[str, Any]], methods: Sequence[str]) -> list[list[float]]:
    """Each method's scored reductions (:func:`scored_reductions`) over the scenarios that
    count, in the order of ``methods``: the values of the summary's medians and of the
    reduction figure."""
    scored = scored_reductions(rows)
    return [
        [v for r, v in zip(rows, scored, strict=True) if r["method"] == m and v is not None]
        for m in methods
    ]


def _fractions(rows: list[dict[str, Any]]) -> None:
    """Fill ``fraction_of_best`` and ``within_5pct`` of one scenario's rows: each
    method's scored reduction (:func:`scored_reductions`) over the best-sampled row's."""
    ref = next((i for i, r in enumerate(rows) if r["method"] == "best-sampled"), None)
    scored = scored_reductions(rows)
    top = None if ref is None else scored[ref]
    for r, value in zip(rows, scored, strict=True):
        if value is None:
            continue
        if top is None or not top > 0:
            why = (
                "no best-sampled reference"
                if ref is None
                else "best-sampled reduction <= 0 (or its grasp not held)"
            )
            r["reason"] = "; ".join(filter(None, [r["reason"], why]))
            continue
        r["fraction_of_best"] = value / top
        r["within_5pct"] = bool(r["fraction_of_best"] >= 0.95)


def summarise(rows: list[dict[str, Any]], methods: Sequence[str]) -> dict[str, dict[str, float]]:
    """The report's summary table: per method, medians and shares over the scenarios.

    Parameters
    ----------
    rows : list of dict
        Rows of :class:`CompareResult` (or of :func:`read_csv`).
    methods : sequence of str

    Returns
    -------
    dict of str to dict
        Per method: ``selection_s`` (median), ``reduction`` (median), ``worst``
        (smallest reduction), ``fraction`` (median fraction of best-sampled),
        ``within_5pct`` (share of scenarios within 5 % of best-sampled), ``found``
        (share of scenarios with a grasp), ``held`` (share of the scenarios with a
        grasp whose loop held it to the end), ``rho`` (median Spearman rho of the
        method's own score; NaN for random and best-sampled), ``scenarios``.
        Reductions and fractions are over the same scenarios for every method, those
        where some method found a grasp, with a missing or lost grasp scoring 0
        (:func:`scored_reductions`).
    """

    def med(values) -> float:
        v = [float(x) for x in values if x is not None and not _missing(x)]
        return float(np.median(v)) if v else float("nan")

    out = {}
    for m, red in zip(methods, scored_by_method(rows, methods), strict=True):
        mine = [r for r in rows if r["method"] == m]
        frac = [r for r in mine if not _missing(r["fraction_of_best"])]
        found = [r for r in mine if _truth(r["found"])]
        own = OWN_SCORE.get(m)
        out[m] = {
            "scenarios": len(mine),
            "selection_s": med(r["selection_s"] for r in mine if _truth(r["found"])),
            "reduction": med(red),
            "worst": float(min(float(x) for x in red)) if red else float("nan"),
            "fraction": med(r["fraction_of_best"] for r in frac),
            "within_5pct": (
                float(np.mean([_truth(r["within_5pct"]) for r in frac])) if frac else float("nan")
            ),
            "found": float(np.mean([_truth(r["found"]) for r in mine])) if mine else float("nan"),
            "held": (float(np.mean([_truth(r["held"]) for r in found])) if found else float("nan")),
            "rho": med(r[f"rho_{own}"] for r in mine) if own else float("nan"),
        }
    return out


def _missing(value: Any) -> bool:
    return value is None or value == "" or (isinstance(value, float) and math.isnan(value))


def _truth(value: Any) -> bool:
    return value is True or value == "True"


# --------------------------------------------------------------------------- outputs


def _cell(value: Any) -> str:
    if _missing(value):
        return ""
    if isinstance(value, bool | np.bool_):
        return "True" if value else "False"
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    return str(value)


def write_csv(result: CompareResult, path: str | Path) -> Path:
    """``results.csv``: one row per scenario x method, columns :data:`COLUMNS`.

    Floats have 6 significant digits; a missing value is an empty cell, and only
    where ``reason`` says why.

    Parameters
    ----------
    result : CompareResult
    path : str or Path

    Returns
    -------
    Path
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(COLUMNS)
        for row in result.rows:
            writer.writerow([_cell(row[c]) for c in COLUMNS])
    return out


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """The rows of a ``results.csv`` as dicts of strings (empty string: missing).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    list of dict
    """
    with Path(path).open(newline="") as fh:
        return list(csv.DictReader(fh))


def _pct(v: float) -> str:
    return "-" if math.isnan(v) else f"{100 * v:.0f} %"


def _num(v: float, fmt: str = ".3f") -> str:
    return "-" if v is None or _missing(v) else format(float(v), fmt)


def summary_table(result: CompareResult) -> list[str]:
    """The summary table per method, Markdown lines.

    Parameters
    ----------
    result : CompareResult

    Returns
    -------
    list of str
    """
    lines = [
        "| method | median selection [s] | median reduction | worst reduction | "
        "median fraction of best-sampled | within 5 % of best | grasp found | grasp held | "
        "median Spearman rho (own score) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for m in result.methods:
        s = result.summary[m]
        own = OWN_SCORE.get(m)
        rho = f"{_num(s['rho'], '.2f')} ({own})" if own else "-"
        lines.append(
            f"| {m} | {_num(s['selection_s'], '.3g')} | {_num(s['reduction'])} | "
            f"{_num(s['worst'])} | {_num(s['fraction'])} | {_pct(s['within_5pct'])} | "
            f"{_pct(s['found'])} | {_pct(s['held'])} | {rho} |"
        )
    return lines


def figures_of_merit(result: CompareResult) -> dict[str, Any]:
    """The issue's figures to reach, computed from the rows.

    Parameters
    ----------
    result : CompareResult

    Returns
    -------
    dict
        ``heuristic_vs_exhaustive`` (reduction ratio of medians, time ratio),
        ``convex_vs_heuristic`` (median per-scenario reduction difference),
        ``best_planner`` (per scenario: the planner with the largest fraction of
        best-sampled and that fraction), ``best_median``, ``short`` (scenarios below
        0.85 with why).
    """
    s = result.summary
    out: dict[str, Any] = {}
    if {"heuristic", "exhaustive"} <= set(s):
        h, e = s["heuristic"], s["exhaustive"]
        out["heuristic_vs_exhaustive"] = {
            "reduction_ratio": h["reduction"] / e["reduction"] if e["reduction"] else math.nan,
            "time_ratio": e["selection_s"] / h["selection_s"] if h["selection_s"] else math.nan,
        }
    by = {(r["scenario"], r["method"]): r for r in result.rows}
    scored = dict(
        zip(
            [(r["scenario"], r["method"]) for r in result.rows],
            scored_reductions(result.rows),
            strict=True,
        )
    )
    if {"heuristic", "convex"} <= set(s):
        diff = [
            scored[(n, "convex")] - scored[(n, "heuristic")]
            for n in result.scenarios
            if scored[(n, "convex")] is not None and scored[(n, "heuristic")] is not None
        ]
        out["convex_minus_heuristic_median"] = float(np.median(diff)) if diff else math.nan
    planners = [m for m in PLANNERS if m in s]
    best, short = {}, []
    if "best-sampled" in s and planners:
        for n in result.scenarios:
            ref = by[(n, "best-sampled")]
            cands = [
                (by[(n, m)]["fraction_of_best"], m)
                for m in planners
                if _truth(by[(n, m)]["found"]) and not _missing(by[(n, m)]["fraction_of_best"])
            ]
            if not cands:
                if ref["found"]:
                    why = "; ".join(
                        f"{m}: {by[(n, m)]['reason'] or 'no outcome'}" for m in planners
                    )
                    short.append((n, None, math.nan, why))
                continue
            frac, m = max(cands)
            best[n] = (m, frac)
            if frac < 0.85:
                short.append((n, m, frac, _why_short(by[(n, m)], ref, scenario_expect(result, n))))
    fr = [f for _, f in best.values()]
    out["best_planner"] = best
    out["best_median"] = float(np.median(fr)) if fr else math.nan
    out["best_min"] = float(min(fr)) if fr else math.nan
    out["short"] = short
    return out


def scenario_expect(result: CompareResult, name: str) -> str:
    """The scenario's expected outcome note (empty for an ordinary one)."""
    return scenario(result.settings.get("suite", "default"), name).expect


def _why_short(row: dict[str, Any], ref: dict[str, Any], expect: str) -> str:
    """Why a planner's grasp falls short of best-sampled, from the recorded facts."""
    parts = []
    if expect:
        parts.append(expect)
    if _missing(row["reduction"]):  # the loop failed: no outcome was measured
        parts.append(f"its closed loop gave no outcome ({row['reason'] or 'no reason kept'})")
        return "; ".join(parts)
    if not _truth(row["held"]):
        measured = f" at {row['reduction']:.2f}"
        parts.append(
            f"the loop lost the grasp (stop {row['stop']}), so it scores 0 (its measured "
            f"reduction{measured} is not counted)"
        )
        return "; ".join(parts)
    ol, ol_ref = row["open_loop_reduction"], ref["open_loop_reduction"]
    if not _missing(ol) and not _missing(ol_ref):
        if ol < 0.85 * ol_ref:
            parts.append(
                f"the grasp itself is worse: its best open-loop reduction is {ol:.2f} against "
                f"{ol_ref:.2f} for the best sampled grasp"
            )
        else:
            parts.append(
                f"the controller falls short on it: open-loop reduction {ol:.2f} (best sampled "
                f"{ol_ref:.2f}) but closed-loop {row['reduction']:.2f} after {row['steps']} "
                f"steps (stop {row['stop']})"
            )
    else:
        parts.append(
            f"no open-loop reference to tell the grasp from the controller (the open-loop "
            f"search failed); closed-loop {row['reduction']:.2f} against {ref['reduction']:.2f} "
            f"after {row['steps']} steps (stop {row['stop']})"
        )
    return "; ".join(parts)


def write_report(result: CompareResult, path: str | Path) -> Path:
    """``report.md``: settings, the summary table, the figures of merit, one line per scenario.

    Parameters
    ----------
    result : CompareResult
    path : str or Path

    Returns
    -------
    Path
    """
    st = result.settings
    f = st["fidelity"]
    fom = figures_of_merit(result)
    lines = [
        f"# Planner comparison: suite `{st['suite']}`",
        "",
        f"{len(result.scenarios)} scenarios x {len(result.methods)} methods, controller "
        f"`{st['controller']}`, seed {st['seed']}, "
        + (
            "rescored from the sweep's units.pkl (its executor and wall time are not kept)."
            if st.get("rescored")
            else f"executor `{st['executor']}` with {st['workers']} worker(s); wall time "
            f"{result.wall_s:.0f} s."
        ),
        f"Workcell mesh {f.mesh_size:g} mm, loop budget {f.steps} steps, best-sampled over "
        f"{f.samples} seeded valid grasps; open loop on the grid levels {list(f.levels)}, "
        f"{f.sweep_step:g} mm apart, {f.max_evaluations} local evaluations.",
        "",
        "## Summary per method",
        "",
        *summary_table(result),
        "",
        "Reductions are `1 - e_final / e_initial` of the simulator's true contour error; "
        "fractions are of the best-sampled reduction on the same scenario. Medians, worst "
        "reductions and fractions are over the same scenarios for every method, those "
        "where some method found a grasp; a method that found none there, or whose loop "
        "lost the grasp, scores 0 (best-sampled is the best held loop). Grasp held: the "
        "share of the scenarios with a grasp whose loop held it to the end. Spearman rho "
        "is over each scenario's sampled grasps (distance: the paper's key; combined: the "
        "convex score).",
        "",
        "## Figures to reach",
        "",
    ]
    if "heuristic_vs_exhaustive" in fom:
        hv = fom["heuristic_vs_exhaustive"]
        lines.append(
            f"- Heuristic vs exhaustive: median reduction ratio {_num(hv['reduction_ratio'])} "
            f"(target >= 0.90), exhaustive / heuristic selection time "
            f"{_num(hv['time_ratio'], '.0f')}x (target >= 20x)."
        )
    if "convex_minus_heuristic_median" in fom:
        lines.append(
            "- Convex minus heuristic reduction on the median scenario: "
            f"{_num(fom['convex_minus_heuristic_median'], '+.3f')} (target >= 0)."
        )
    lines.append(
        f"- Best planner against best-sampled: median {_num(fom['best_median'])} (target >= "
        f"0.95), smallest {_num(fom['best_min'])} (target >= 0.85 on every scenario)."
    )
    if fom["short"]:
        lines += ["", "Scenarios where the best planner falls short of 0.85 of best-sampled:", ""]
        for n, m, frac, why in fom["short"]:
            lines.append(f"- `{n}`: {m or 'no planner'} {_num(frac)}; {why}")
    lines += [
        "",
        "## Scenarios",
        "",
        "| scenario | " + " | ".join(result.methods) + " | best planner | note |",
        "|---|" + "---:|" * len(result.methods) + "---|---|",
    ]
    by = {(r["scenario"], r["method"]): r for r in result.rows}
    for n in result.scenarios:
        cells = []
        for m in result.methods:
            r = by[(n, m)]
            if not _truth(r["found"]):
                cells.append("no grasp")
            elif _missing(r["reduction"]):
                cells.append("loop failed")
            else:
                held = "" if _truth(r["held"]) else " (lost)"
                cells.append(f"{_num(r['reduction'], '.2f')}{held}")
        bp = fom["best_planner"].get(n)
        best_txt = "-" if bp is None else f"{bp[0]} {bp[1]:.2f}"
        note = scenario_expect(result, n) or next(
            (by[(n, m)]["reason"] for m in result.methods if by[(n, m)]["reason"]), ""
        )
        lines.append(f"| {n} | " + " | ".join(cells) + f" | {best_txt} | {note} |")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    return out


def output_writers(
    result: CompareResult, out: str | Path, *, figures: bool = True
) -> list[tuple[str, Path, Callable[[Path], object]]]:
    """The outputs of :func:`write_outputs`, each as ``(key, path, write(path))``, to
    write one by one: ``csv``, ``report`` and (with ``figures``) every figure
    (:func:`experiments.compare_figures.figure_writers`)."""
    folder = Path(out)
    writers: list[tuple[str, Path, Callable[[Path], object]]] = [
        ("csv", folder / "results.csv", lambda p: write_csv(result, p)),
        ("report", folder / "report.md", lambda p: write_report(result, p)),
    ]
    if figures:
        from experiments.compare_figures import figure_writers

        writers += figure_writers(result, folder)
    return writers


def write_outputs(result: CompareResult, out: str | Path, *, figures: bool = True) -> dict:
    """Write ``results.csv``, ``report.md`` and (optionally) the figures into a folder.

    Parameters
    ----------
    result : CompareResult
    out : str or Path
    figures : bool

    Returns
    -------
    dict of str to Path
        Also stored in ``result.files``.
    """
    for key, path, write in output_writers(result, out, figures=figures):
        result.files[key] = write(path)
    return result.files
