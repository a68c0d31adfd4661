"""Convex evaluation of candidate grasps: force closure, hand forces and achievable reshaping.

One function, :func:`evaluate_candidates`, gives the convex planner everything it needs
for K candidate grasps of one task, using the fast paths by default:

* free-force margin (:mod:`planner.convex.forceclosure`): do the contacts admit force closure
  at all (any contact forces inside the friction cones);
* hand-restricted margin: are the forces the Barrett hand actually applies (each finger
  pushing along its path toward the convergence point) an internal force strictly
  inside the friction cones, so the hand can hold the object; with its two parts, the
  vector-closure LP in the push magnitudes and the cone test ``beta_i < atan(mu)``;
* achievable fraction of the reshaping (:mod:`planner.convex.reshaping`) and the finger
  displacements that achieve it.

The combined score (the ranking rule)
-------------------------------------
Only candidates the hand can hold (``hand_feasible``; these are also free-force
closure) are ranked; the others score ``-inf``. For them

    score = fraction + margin_weight * 3 * hand_margin,

where ``fraction`` in [0, 1] is the achievable fraction and ``3 * hand_margin`` in
(0, 1] the hand margin normalised by its largest possible value 1/3 (three equal pure
normal pushes). The default ``margin_weight = 0.1`` makes the achievable reshaping the
principal criterion, as the paper's distance is (III-F), while a grasp much safer from
slipping wins over one that achieves at most 10 % less.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from hand import BarrettHand
from planner.convex.forceclosure import (
    INFEASIBLE,
    MARGIN_TOL,
    OPTIMAL,
    ForceClosureBatch,
    force_closure_batch,
)
from planner.convex.reshaping import DEFAULT_REG_RATIO, default_stiffness, rank_grasps
from planner.validation import PlannerError, as_real_array, check_choice, check_positive

__all__ = [
    "DEFAULT_MARGIN_WEIGHT",
    "EVALUATION_CHUNK",
    "EVALUATION_METHODS",
    "ConvexEvaluation",
    "combined_score",
    "evaluate_candidates",
    "hand_holds",
    "push_directions",
]


EVALUATION_METHODS = ("fast", "solver")
DEFAULT_MARGIN_WEIGHT = 0.1
#: Candidates evaluated at a time by :func:`evaluate_candidates`: the ranking's normal
#: equations take about 9 kB per candidate, so a chunk holds some 70 MB whatever the
#: number of candidates (176,613 at points = samples_per_region = 2000 took 1.5 GB in one
#: piece). Each candidate's results do not depend on the others.
EVALUATION_CHUNK = 8192


@dataclass(frozen=True)
class ConvexEvaluation:
    """Per-candidate results of :func:`evaluate_candidates` (K candidates).

    Attributes
    ----------
    free_margin : ndarray, shape (K,)
        Free-force margin (fraction of the unit total normal force; -inf if infeasible).
    free_feasible : ndarray of bool, shape (K,)
        The contacts admit force closure.
    free_status : ndarray of str, shape (K,)
    hand_margin : ndarray, shape (K,)
        Margin of the hand's own pushes (at most ``free_margin``).
    hand_feasible : ndarray of bool, shape (K,)
        The hand's pushes are an internal force strictly inside every cone (force
        closure with the forces the hand applies): the hand can hold the grasp.
    hand_status : ndarray of str, shape (K,)
    vector_margin : ndarray, shape (K,)
        LP part of the hand test: ``max min lam_i`` with ``sum lam_i = 1``.
    cone_ok : ndarray of bool, shape (K, 3)
        Cone part of the hand test: ``beta_i < atan(mu)``.
    beta : ndarray, shape (K, 3)
        Angle between each push direction and the inward normal, rad.
    magnitudes : ndarray, shape (K, 3)
        Push magnitudes of the hand's balanced forces (total normal force 1).
    fraction : ndarray, shape (K,)
        Achievable fraction of the reshaping, [0, 1].
    delta : ndarray, shape (K, 3)
        Finger displacements along their paths achieving it, mm.
    score : ndarray, shape (K,)
        Combined score (module docstring); ``-inf`` where not ``hand_feasible``.
    push : ndarray, shape (K, 3, 2)
        Unit push directions used (contact toward convergence point).
    exact_fallback : ndarray of bool, shape (K,)
        Candidates whose free or hand test by the cvxpy/Clarabel path ended without a
        verdict (``"inaccurate"``: stopped early; ``"solver_error"``: cvxpy's
        ``SolverError``) and were decided by the exact 2D HiGHS test instead; their
        ``free_status`` / ``hand_status`` keep the solver's status. All False on the
        fast path (which falls back to HiGHS by itself for degenerate grasps).
    timings : dict of str to float
        Seconds per part: ``"force_closure"``, ``"hand"``, ``"ranking"``, ``"total"``.
    params : dict
        ``mu``, ``stroke``, ``k``, ``reg``, ``margin_weight``, ``method``.
    """

    free_margin: np.ndarray
    free_feasible: np.ndarray
    free_status: np.ndarray
    hand_margin: np.ndarray
    hand_feasible: np.ndarray
    hand_status: np.ndarray
    vector_margin: np.ndarray
    cone_ok: np.ndarray
    beta: np.ndarray
    magnitudes: np.ndarray
    fraction: np.ndarray
    delta: np.ndarray
    score: np.ndarray
    push: np.ndarray
    exact_fallback: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    timings: dict[str, float] = field(default_factory=dict)
    params: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.score.shape[0])

    def order(self) -> np.ndarray:
        """Indices of the holdable candidates, best score first (ties: larger hand margin).

        Returns
        -------
        ndarray of int
            Candidates with ``hand_feasible``, sorted by decreasing ``score``, then by
            decreasing ``hand_margin``, then by index (stable).
        """
        keep = np.flatnonzero(self.hand_feasible)
        key = np.lexsort((-self.hand_margin[keep], -self.score[keep]))
        return keep[key]


def combined_score(
    fraction: np.ndarray,
    hand_margin: np.ndarray,
    hand_feasible: np.ndarray,
    margin_weight: float = DEFAULT_MARGIN_WEIGHT,
    n_contacts: int = 3,
) -> np.ndarray:
    """The ranking rule of the convex planner (module docstring).

    Parameters
    ----------
    fraction : ndarray, shape (K,)
        Achievable fraction in [0, 1].
    hand_margin : ndarray, shape (K,)
        Hand-restricted margin.
    hand_feasible : ndarray of bool, shape (K,)
        Whether the hand can hold each candidate.
    margin_weight : float
        Weight of the normalised margin, >= 0.
    n_contacts : int
        Contacts per grasp (the margin is at most ``1 / n_contacts``).

    Returns
    -------
    ndarray, shape (K,)
        ``fraction + margin_weight * n_contacts * hand_margin``; ``-inf`` where the
        hand cannot hold the grasp.
    """
    with np.errstate(invalid="ignore"):
        score = fraction + margin_weight * n_contacts * hand_margin
    return np.where(hand_feasible, score, -np.inf)


def push_directions(contacts: np.ndarray, convergence: np.ndarray) -> np.ndarray:
    """Unit vectors from each contact toward the convergence point of its grasp.

    Parameters
    ----------
    contacts : ndarray, shape (K, 3, 2)
        Contacts, mm.
    convergence : ndarray, shape (K, 2)
        Convergence points of the finger paths, mm.

    Returns
    -------
    ndarray, shape (K, 3, 2)

    Raises
    ------
    ValueError
        When a contact coincides with its convergence point.
    """
    v = convergence[:, None, :] - contacts
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(norm <= 1e-9):
        raise PlannerError("a contact coincides with its grasp's convergence point")
    return v / norm


def hand_holds(
    contacts: np.ndarray, normals: np.ndarray, convergence: np.ndarray, mu: float
) -> np.ndarray:
    """Whether the hand's own pushes hold each grasp (hand-restricted force closure).

    Each finger pushes along its path toward the convergence point; the grasp is held
    when those pushes, with friction ``mu``, reach force closure by a margin above
    :data:`~planner.convex.forceclosure.MARGIN_TOL` (the fast 2D closed form, degenerate
    grasps by HiGHS). A grasp whose test did not end with an optimal status is not held.

    Parameters
    ----------
    contacts, normals : ndarray, shape (K, 3, 2)
        Contacts (mm) and inward normals.
    convergence : ndarray, shape (K, 2)
        Convergence points, mm.
    mu : float
        Friction coefficient.

    Returns
    -------
    ndarray of bool, shape (K,)
    """
    c, n, conv = _check_grasps(contacts, normals, convergence)
    if c.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    held = force_closure_batch(c, n, mu, directions=push_directions(c, conv), method="fast")
    return held.feasible & (held.status == OPTIMAL)


def evaluate_candidates(
    initial: Any,
    target: Any,
    centre: Any,
    contacts: Any,
    normals: Any,
    convergence: Any,
    *,
    hand: BarrettHand | None = None,
    mu: float | None = None,
    stroke: float | None = None,
    k: float | None = None,
    reg: float | None = None,
    margin_weight: float = DEFAULT_MARGIN_WEIGHT,
    method: str = "fast",
) -> ConvexEvaluation:
    """Force-closure margins, hand margins, achievable fraction and score of K grasps.

    Parameters
    ----------
    initial : array_like, shape (M, 2)
        Initial contour, mm (its points are the ranking's quadrature points: pass the
        resampled contour, e.g. ``PreparedTask.initial``).
    target : array_like, shape (P, 2)
        Target contour, mm.
    centre : array_like, shape (2,)
        Palm centre, mm.
    contacts : array_like, shape (K, 3, 2)
        Contacts F1, F2, F3 on the initial contour, mm (K may be 0).
    normals : array_like, shape (K, 3, 2)
        Inward unit normals at the contacts.
    convergence : array_like, shape (K, 2)
        Convergence point of each grasp's finger paths, mm.
    hand : BarrettHand, optional
        Supplies ``mu`` (tan of the friction angle), ``stroke`` and the finger width of
        the default ``k``; the BH8-262 defaults if None.
    mu, stroke : float, optional
        Override the hand's friction coefficient and stroke (mm).
    k : float, optional
        Influence decay rate, 1/mm (default ``ln 2 / finger_width``).
    reg : float, optional
        Ridge term of the ranking QP, mm (default ``1e-3 / k``).
    margin_weight : float
        Weight of the normalised hand margin in the score (>= 0).
    method : {"fast", "solver"}
        ``"fast"``: closed forms and the exact active-set QP (the planner's path);
        ``"solver"``: the cvxpy/Clarabel block SOCP, per-grasp DPP restricted SOCP and
        batched QP (for cross-checks; much slower).

    Returns
    -------
    ConvexEvaluation
        Computed :data:`EVALUATION_CHUNK` candidates at a time (same results, bounded
        memory); ``timings`` sum over the chunks.

    Raises
    ------
    ValueError
        Malformed arrays, unknown method, negative ``margin_weight``.
    """
    start = time.perf_counter()
    check_choice("method", method, EVALUATION_METHODS)
    check_positive("margin_weight", margin_weight, allow_zero=True)
    hand = hand or BarrettHand()
    mu = hand.mu if mu is None else float(mu)
    stroke = hand.stroke if stroke is None else float(stroke)
    k = default_stiffness(hand.finger_width) if k is None else float(k)
    reg = DEFAULT_REG_RATIO / k if reg is None else float(reg)
    c, n, conv = _check_grasps(contacts, normals, convergence)
    if c.shape[0] > EVALUATION_CHUNK:
        parts = [
            evaluate_candidates(
                initial,
                target,
                centre,
                c[lo : lo + EVALUATION_CHUNK],
                n[lo : lo + EVALUATION_CHUNK],
                conv[lo : lo + EVALUATION_CHUNK],
                hand=hand,
                mu=mu,
                stroke=stroke,
                k=k,
                reg=reg,
                margin_weight=margin_weight,
                method=method,
            )
            for lo in range(0, c.shape[0], EVALUATION_CHUNK)
        ]
        return _merged(parts, time.perf_counter() - start)
    push = push_directions(c, conv)
    paths = _PATHS[method]
    timings: dict[str, float] = {}
    free = _timed(
        timings, "force_closure", lambda: force_closure_batch(c, n, mu, method=paths.free)
    )
    held = _timed(
        timings,
        "hand",
        lambda: force_closure_batch(c, n, mu, directions=push, method=paths.hand),
    )
    ranking = _timed(
        timings,
        "ranking",
        lambda: rank_grasps(
            initial, target, centre, c, push, stroke=stroke, k=k, reg=reg, method=paths.ranking
        ),
    )
    free, free_redo = _exact_fallback(free, c, n, mu, None)
    held, held_redo = _exact_fallback(held, c, n, mu, push)
    holdable = held.feasible & free.feasible
    score = combined_score(ranking.fraction, held.margin, holdable, margin_weight)
    timings["total"] = time.perf_counter() - start
    return ConvexEvaluation(
        free_margin=free.margin,
        free_feasible=free.feasible,
        free_status=free.status,
        hand_margin=held.margin,
        hand_feasible=holdable,
        hand_status=held.status,
        vector_margin=held.vector_margin,
        cone_ok=held.cone_ok,
        beta=held.beta,
        magnitudes=held.magnitudes,
        fraction=ranking.fraction,
        delta=ranking.delta,
        score=score,
        push=push,
        exact_fallback=free_redo | held_redo,
        timings=timings,
        params={
            "mu": mu,
            "stroke": stroke,
            "k": k,
            "reg": reg,
            "margin_weight": margin_weight,
            "method": method,
            "margin_tol": MARGIN_TOL,
        },
    )


def _merged(parts: list[ConvexEvaluation], total: float) -> ConvexEvaluation:
    """One evaluation from the evaluations of consecutive chunks of candidates."""
    arrays = {
        f.name: np.concatenate([getattr(p, f.name) for p in parts])
        for f in fields(ConvexEvaluation)
        if f.name not in ("timings", "params")
    }
    timings = {name: sum(p.timings[name] for p in parts) for name in parts[0].timings}
    timings["total"] = total
    return ConvexEvaluation(**arrays, timings=timings, params=dict(parts[0].params))


def _exact_fallback(
    batch: ForceClosureBatch,
    c: np.ndarray,
    n: np.ndarray,
    mu: float,
    push: np.ndarray | None,
) -> tuple[ForceClosureBatch, np.ndarray]:
    """Decide the grasps a solver left without a verdict by the exact 2D HiGHS LP.

    A status other than optimal or infeasible (stopped early, solver error) says
    nothing about the grasp: those grasps are solved again by ``method="lp"``, whose
    verdict (feasible only when HiGHS is optimal) replaces the solver's; the status
    keeps the solver's, so the fault stays visible. Returns the batch and the mask.
    """
    redo = ~np.isin(batch.status.astype(str), (OPTIMAL, INFEASIBLE))
    if not redo.any():
        return batch, redo
    exact = force_closure_batch(
        c[redo], n[redo], mu, directions=None if push is None else push[redo], method="lp"
    )
    updates: dict[str, np.ndarray] = {}
    for name in ("feasible", "margin", "forces", "magnitudes", "vector_margin", "beta", "cone_ok"):
        old = getattr(batch, name)
        if old is None:
            continue
        new = old.copy()
        new[redo] = getattr(exact, name)
        updates[name] = new
    return replace(batch, **updates), redo


@dataclass(frozen=True)
class _Paths:
    """The methods of the three evaluations for one ``method`` of :func:`evaluate_candidates`."""

    free: str
    hand: str
    ranking: str


#: ``"fast"``: closed forms and the exact active-set QP; ``"solver"``: cvxpy + Clarabel.
_PATHS = {"fast": _Paths("fast", "fast", "fast"), "solver": _Paths("block", "dpp", "qp")}


def _timed(timings: dict[str, float], name: str, fn: Callable[[], Any]) -> Any:
    """Call ``fn``, charge its wall-clock time to ``timings[name]``, return its result."""
    lap = time.perf_counter()
    out = fn()
    timings[name] = time.perf_counter() - lap
    return out


def _check_grasps(
    contacts: Any, normals: Any, convergence: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """K grasps' contacts and normals (K, 3, 2) and convergence points (K, 2), float64."""
    c = as_real_array("contacts", contacts)
    n = as_real_array("normals", normals)
    conv = as_real_array("convergence", convergence)
    if c.ndim != 3 or c.shape[1:] != (3, 2) or n.shape != c.shape or conv.shape != (c.shape[0], 2):
        raise PlannerError(
            "contacts and normals must have shape (K, 3, 2) and convergence (K, 2), received "
            f"{c.shape}, {n.shape} and {conv.shape}"
        )
    if not np.all(np.isfinite(conv)):
        raise PlannerError("convergence holds NaN or infinite values")
    return c, n, conv
