"""Grasp ranking as a convex program: how much of the reshaping a grasp can achieve.

For a candidate grasp with contacts ``c_f`` on the initial contour and unit push
directions ``u_f`` (toward the convergence point), the diminishing-rigidity model
(Berenson, Srinivasa and Kuffner, 2013) moves contour point ``x_j`` by

    J_j delta = sum_f exp(-k d_jf) u_f delta_f,

with ``d_jf`` the arc-length distance along the initial contour from ``x_j`` to
``c_f`` and ``delta_f`` (mm) the displacement of finger ``f`` along its path. The
desired displacement ``e_j`` moves ``x_j`` to the target contour point at the same
polar angle about the palm centre (paper III-D). The finger displacements solve the
box-constrained least squares (a QP)

    min_delta  sum_j w_j ||J_j delta - e_j||^2 + reg ||delta||^2,   0 <= delta <= stroke,

with ``w_j`` the arc length around point ``j`` (so the sum approximates the integral
along the contour and does not depend on the sampling), and the grasp scores the
achievable fraction ``1 - residual / ||e||^2`` (both weighted; the regularisation is
not part of the residual). It lies in [0, 1]; 0 when the grasp cannot help at all.

Defaults, not tuned to any test:

* ``k = ln 2 / finger_width``: a finger's influence halves one finger width (23 mm)
  along the contour from its contact;
* ``reg = 1e-3 / k`` (mm): 0.1 % of the self-influence ``int exp(-2 k |s|) ds = 1/k`` of
  one finger on a long contour, enough to make the QP strictly convex when two fingers
  push the same way at the same place;
* 128 quadrature points equally spaced along the initial contour (about 3 mm apart on
  a sponge, against an influence that decays over 23 mm), positions measured along
  the given contour.

Paths: ``method="fast"`` builds the 3 x 3 normal equations of every candidate without
forming ``J`` and enumerates the 27 active sets of the three bounds exactly (vectorised
over all candidates); ``"qp"`` solves all candidates in one cvxpy problem (Parameters,
DPP); ``"lsq"`` calls ``scipy.optimize.lsq_linear`` on the explicit Jacobian per
candidate (the reference). All three agree (tests).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from functools import cache, lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import cKDTree

from planner.convex.forceclosure.contacts import bucket_size, check_solver_options
from planner.geometry import (
    arc_lengths,
    cast_rays,
    check_contour,
    nearest_on_contour,
    perimeter,
    resample,
    rotate,
)
from planner.validation import PlannerError, check_array, check_choice, check_positive

if TYPE_CHECKING:
    import cvxpy as cp

__all__ = [
    "DEFAULT_QUADRATURE",
    "DEFAULT_REG_RATIO",
    "RANKING_METHODS",
    "NormalEquations",
    "Quadrature",
    "RankingResult",
    "arc_weights",
    "box_least_squares",
    "build_ranking_qp",
    "contact_arc_positions",
    "contour_quadrature",
    "default_stiffness",
    "desired_displacement",
    "diminishing_rigidity_jacobian",
    "normal_equations",
    "rank_grasps",
    "solve_ranking_qp",
]

RANKING_METHODS = ("fast", "qp", "lsq")
DEFAULT_REG_RATIO = 1e-3
DEFAULT_QUADRATURE = 128


# --------------------------------------------------------------------------- model


def default_stiffness(finger_width: float = 23.0) -> float:
    """Decay rate ``k`` of the diminishing-rigidity influence, 1/mm.

    Parameters
    ----------
    finger_width : float
        Finger width, mm (23 mm for the BH8-262).

    Returns
    -------
    float
        ``ln 2 / finger_width``: the influence halves one finger width from the contact.

    Raises
    ------
    PlannerError
        When ``finger_width`` is not a finite number > 0 (booleans and strings refused).
    """
    width = check_positive("finger_width (mm)", finger_width)  # strings, None, booleans too
    return float(np.log(2.0) / width)


def arc_weights(contour: np.ndarray) -> np.ndarray:
    """Arc length attributed to each contour point (half of each adjacent edge).

    Parameters
    ----------
    contour : ndarray, shape (M, 2)
        Closed contour.

    Returns
    -------
    ndarray, shape (M,)
        Quadrature weights in the contour's units; they sum to the perimeter.
    """
    edge = np.linalg.norm(np.roll(contour, -1, axis=0) - contour, axis=1)
    return 0.5 * (edge + np.roll(edge, 1))


@dataclass(frozen=True)
class Quadrature:
    """Points along a contour at which the ranking least squares is evaluated.

    Attributes
    ----------
    points : ndarray, shape (M, 2)
        Quadrature points, mm.
    s : ndarray, shape (M,)
        Their arc-length positions along the contour they come from, mm.
    weights : ndarray, shape (M,)
        Arc length each point stands for, mm (sums to ``total``).
    total : float
        Perimeter of that contour, mm.
    """

    points: np.ndarray
    s: np.ndarray
    weights: np.ndarray
    total: float


def contour_quadrature(contour: np.ndarray, n: int | None = None) -> Quadrature:
    """Quadrature points of a contour: its vertices, or ``n`` points equally spaced.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed contour, mm.
    n : int, optional
        Resample to ``n >= 3`` points at arc lengths ``j L / n`` (positions keep the
        contour's own arc-length parametrisation); the vertices if None.

    Returns
    -------
    Quadrature
    """
    total = perimeter(contour)
    if n is None:
        return Quadrature(contour, arc_lengths(contour), arc_weights(contour), total)
    pts = resample(contour, int(n))
    m = pts.shape[0]
    return Quadrature(pts, np.arange(m) * (total / m), np.full(m, total / m), total)


def contact_arc_positions(contour: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Arc-length position along a contour of the closest contour point to each point.

    Points lying on the contour (contacts) are placed on their edge through the edges
    next to their two nearest vertices; the others by :func:`nearest_on_contour`.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Closed contour; positions are measured from vertex 0 counter-clockwise.
    points : ndarray, shape (..., 2)
        Points on (or near) the contour, e.g. contacts.

    Returns
    -------
    ndarray, shape (...)
        Arc lengths in [0, perimeter), in the contour's units.
    """
    pts = np.asarray(points, dtype=np.float64)
    flat = pts.reshape(-1, 2)
    if flat.shape[0] == 0:
        return np.zeros(pts.shape[:-1])
    keys, inverse = np.unique(flat[:, 0] + 1j * flat[:, 1], return_inverse=True)
    uniq = np.column_stack([keys.real, keys.imag])
    n = contour.shape[0]
    _, near = cKDTree(contour).query(uniq, k=2)
    cand = np.concatenate([near, (near - 1) % n], axis=1)  # edges touching the 2 vertices
    a = contour[cand]
    e = contour[(cand + 1) % n] - a
    ee = np.einsum("ucd,ucd->uc", e, e)
    rel = uniq[:, None, :] - a
    t = np.clip(np.einsum("ucd,ucd->uc", rel, e) / np.where(ee > 0, ee, 1.0), 0.0, 1.0)
    gap = rel - t[..., None] * e
    d2 = np.einsum("ucd,ucd->uc", gap, gap)
    j = np.argmin(d2, axis=1)
    rows = np.arange(uniq.shape[0])
    edge, tpar = cand[rows, j], t[rows, j]
    scale = 1e-9 * max(1.0, float(np.abs(contour).max()))
    off = np.flatnonzero(d2[rows, j] > scale * scale)
    if off.size:
        _, _, edge[off], tpar[off] = nearest_on_contour(uniq[off], contour)
    s = arc_lengths(contour)
    length = np.sqrt(np.einsum("nd,nd->n", *(2 * [np.roll(contour, -1, axis=0) - contour])))
    pos = np.mod(s[edge] + tpar * length[edge], perimeter(contour))
    return pos[inverse.reshape(-1)].reshape(pts.shape[:-1])


def _influence(s_points: np.ndarray, s_contacts: np.ndarray, total: float, k: float):
    """exp(-k d) between quadrature positions (M,) and contact positions (...): (..., M).

    Both positions lie in [0, total), so the shortest arc distance is
    ``min(|a - b|, total - |a - b|)`` without the modulo of
    :func:`planner.geometry.arc_distance` (this is the ranking's innermost loop).
    """
    diff = np.abs(s_contacts[..., None] - s_points)
    return np.exp(-k * np.minimum(diff, total - diff))


def _jacobian(quad: Quadrature, s_contacts: np.ndarray, push: np.ndarray, k: float):
    infl = _influence(quad.s, s_contacts, quad.total, k)  # (..., 3, M)
    jac = infl[..., :, :, None] * push[..., :, None, :]  # (..., 3, M, 2)
    jac = np.moveaxis(jac, -3, -1)  # (..., M, 2, 3)
    return jac.reshape(*jac.shape[:-3], -1, 3)


def diminishing_rigidity_jacobian(
    contour: np.ndarray, contacts: np.ndarray, push: np.ndarray, k: float
) -> np.ndarray:
    """Diminishing-rigidity Jacobian of the contour points w.r.t. the finger displacements.

    Parameters
    ----------
    contour : ndarray, shape (M, 2)
        Contour points that move, mm (arc lengths measured along this polygon).
    contacts : ndarray, shape (3, 2) or (K, 3, 2)
        Finger contacts on the contour (F1, F2, F3), mm.
    push : ndarray, same shape as ``contacts``
        Unit push directions of the fingers.
    k : float
        Decay rate of the influence, 1/mm (see :func:`default_stiffness`).

    Returns
    -------
    ndarray, shape (2M, 3) or (K, 2M, 3)
        Rows ``2j`` and ``2j + 1`` are the x and y displacement of point ``j`` per mm of
        each finger's displacement: ``exp(-k d_jf) push_f``.
    """
    contacts = np.asarray(contacts, dtype=np.float64)
    push = np.asarray(push, dtype=np.float64)
    if contacts.shape[-2:] != (3, 2) or push.shape != contacts.shape:
        raise PlannerError(
            "contacts and push must both have shape (3, 2) or (K, 3, 2), received "
            f"{contacts.shape} and {push.shape}"
        )
    quad = contour_quadrature(contour)
    return _jacobian(quad, contact_arc_positions(contour, contacts), push, k)


def desired_displacement(initial: np.ndarray, target: np.ndarray, centre: Any) -> np.ndarray:
    """Displacement of each initial point to the target point at the same polar angle.

    Parameters
    ----------
    initial : ndarray, shape (M, 2)
        Initial contour points, mm.
    target : ndarray, shape (P, 2)
        Target contour, mm.
    centre : array_like, shape (2,)
        Palm centre, mm (pole of the polar correspondence, paper III-D).

    Returns
    -------
    ndarray, shape (M, 2)
        ``y_j - x_j`` with ``y_j`` the outermost intersection of the ray from the centre
        through ``x_j`` with the target contour; 0 where the ray misses the target or
        ``x_j`` is the centre.
    """
    c = np.asarray(centre, dtype=np.float64)
    d = initial - c
    r = np.hypot(d[:, 0], d[:, 1])
    ok = r > 0
    u = np.where(ok[:, None], d / np.where(ok, r, 1.0)[:, None], 1.0)
    hit, _, _ = cast_rays(np.broadcast_to(c, d.shape), u, target)
    for turn in (1e-9, -1e-9):
        # a ray through a target vertex can slip between its two edges in floating point
        miss = np.flatnonzero(ok & ~np.all(np.isfinite(hit), axis=1))
        if miss.size == 0:
            break
        hit[miss] = cast_rays(np.broadcast_to(c, (miss.size, 2)), rotate(u[miss], turn), target)[0]
    good = ok & np.all(np.isfinite(hit), axis=1)
    return np.where(good[:, None], np.nan_to_num(hit) - initial, 0.0)


@dataclass(frozen=True)
class NormalEquations:
    """Weighted normal equations of the ranking least squares for K candidates.

    Attributes
    ----------
    gram : ndarray, shape (K, 3, 3)
        ``J^T W J`` (mm).
    rhs : ndarray, shape (K, 3)
        ``J^T W e`` (mm^2).
    energy : float
        ``e^T W e`` (mm^3), the residual of doing nothing.
    """

    gram: np.ndarray
    rhs: np.ndarray
    energy: float


def normal_equations(
    quad: Quadrature,
    s_contacts: np.ndarray,
    push: np.ndarray,
    displacement: np.ndarray,
    k: float,
) -> NormalEquations:
    """Normal equations of the weighted least squares without forming the Jacobians.

    Parameters
    ----------
    quad : Quadrature
        Quadrature points, positions and weights.
    s_contacts : ndarray, shape (K, 3)
        Arc-length positions of the contacts (same parametrisation as ``quad.s``), mm.
    push : ndarray, shape (K, 3, 2)
        Unit push directions.
    displacement : ndarray, shape (M, 2)
        Desired displacement ``e`` at the quadrature points, mm.
    k : float
        Influence decay rate, 1/mm.

    Returns
    -------
    NormalEquations
    """
    w = quad.weights
    uniq, inverse = np.unique(s_contacts.reshape(-1), return_inverse=True)
    idx = inverse.reshape(s_contacts.shape)
    infl = _influence(quad.s, uniq, quad.total, k)  # (U, M)
    weighted = infl * w
    toward = weighted @ displacement  # (U, 2)
    if uniq.size**2 <= 200 * s_contacts.shape[0]:
        # few distinct contacts: all their overlaps at once (U x U), then gather
        table = weighted @ infl.T
        overlap = table[idx[:, :, None], idx[:, None, :]]
    else:
        overlap = weighted[idx] @ np.swapaxes(infl[idx], -1, -2)  # (K, 3, 3)
    gram = overlap * (push @ np.swapaxes(push, -1, -2))
    rhs = np.einsum("kfc,kfc->kf", toward[idx], push)
    energy = float(np.sum(w * np.sum(displacement**2, axis=1)))
    return NormalEquations(gram=gram, rhs=rhs, energy=energy)


# --------------------------------------------------------------------------- solvers


@cache
def _patterns() -> tuple[tuple[list[int], list[int], np.ndarray], ...]:
    """Active sets of three box constraints grouped by free set: (free, fixed, states).

    ``states`` (S, len(fixed)) holds 0 (at the lower bound) or 1 (at the upper bound).
    """
    out = []
    for r in range(4):
        for free in itertools.combinations(range(3), r):
            fixed = [i for i in range(3) if i not in free]
            states = list(itertools.product((0.0, 1.0), repeat=len(fixed)))
            out.append(
                (list(free), fixed, np.array(states, dtype=np.float64).reshape(len(states), -1))
            )
    return tuple(out)


def _small_solve(a: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Solve ``a x = r`` for (K, n, n) matrices and (K, S, n) right-hand sides, n <= 3.

    Cramer's rule / the adjugate, elementwise over the batch (singular systems give
    non-finite entries, which the caller discards).
    """
    n = a.shape[-1]
    if n == 1:
        return r / a[:, None, :, 0]
    if n == 2:
        det = (a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] * a[:, 1, 0])[:, None]
        x0 = a[:, None, 1, 1] * r[..., 0] - a[:, None, 0, 1] * r[..., 1]
        x1 = a[:, None, 0, 0] * r[..., 1] - a[:, None, 1, 0] * r[..., 0]
        return np.stack([x0, x1], axis=-1) / det[..., None]
    c0 = np.cross(a[:, 1], a[:, 2])
    c1 = np.cross(a[:, 2], a[:, 0])
    c2 = np.cross(a[:, 0], a[:, 1])
    adj = np.stack([c0, c1, c2], axis=-1)  # inverse times det
    det = np.einsum("ki,ki->k", a[:, 0], c0)
    return (r @ np.swapaxes(adj, -1, -2)) / det[:, None, None]


def box_least_squares(
    gram: np.ndarray, rhs: np.ndarray, upper: float, reg: float = 0.0
) -> np.ndarray:
    """Exact minimiser of ``d^T (G + reg I) d - 2 g^T d`` over ``0 <= d <= upper`` (3 variables).

    Every active set (each variable at 0, at ``upper`` or free; 27 in all) gives the
    minimiser on its face; the optimum is the best of those that satisfy the bounds
    (the face of the optimum yields it, any other candidate is a feasible point).

    Parameters
    ----------
    gram : ndarray, shape (K, 3, 3)
        Positive semi-definite ``G``.
    rhs : ndarray, shape (K, 3)
        ``g``.
    upper : float
        Upper bound (the stroke, mm), > 0.
    reg : float
        Ridge term ``reg >= 0``; with ``reg = 0`` singular faces are skipped.

    Returns
    -------
    ndarray, shape (K, 3)
        Optimal displacements, within the bounds.
    """
    h = gram + reg * np.eye(3)
    k = h.shape[0]
    cands = []
    with np.errstate(all="ignore"):
        for free, fixed, states in _patterns():
            x = np.zeros((k, states.shape[0], 3))
            xb = states * upper
            x[:, :, fixed] = xb
            if free:
                r = rhs[:, None, free] - np.einsum("kfb,sb->ksf", h[:, free][:, :, fixed], xb)
                x[:, :, free] = _small_solve(h[:, free][:, :, free], r)
            cands.append(x)
        x = np.concatenate(cands, axis=1)  # (K, 27, 3)
        tol = 1e-9 * upper
        inside = np.all((x >= -tol) & (x <= upper + tol), axis=2)
        xc = np.clip(np.where(inside[..., None], x, 0.0), 0.0, upper)
        val = np.einsum("kpi,kpi->kp", xc @ h, xc) - 2.0 * np.einsum("kpi,ki->kp", xc, rhs)
    val = np.where(inside, val, np.inf)
    j = np.argmin(val, axis=1)
    return xc[np.arange(k), j]


def build_ranking_qp(n_candidates: int) -> cp.Problem:
    """All candidates' ranking QPs as one cvxpy problem with Parameters (DPP).

    The objective ``sum_k ||U_k delta_k - c_k||^2`` with ``U_k^T U_k = G_k + reg I`` and
    ``U_k^T c_k = g_k`` equals the ranking objective up to a constant.

    Parameters
    ----------
    n_candidates : int
        ``K >= 1``.

    Returns
    -------
    cvxpy.Problem
        Parameters ``U0, U1, U2`` (K, 3): the rows of each ``U_k``; ``c`` (K, 3);
        ``upper`` (scalar, mm). Variable ``delta`` (K, 3).
    """
    import cvxpy as cp

    k = int(n_candidates)
    if k < 1:
        raise PlannerError(f"n_candidates must be >= 1, received {n_candidates}")
    delta = cp.Variable((k, 3), name="delta")
    rows = [cp.Parameter((k, 3), name=f"U{r}") for r in range(3)]
    c = cp.Parameter((k, 3), name="c")
    upper = cp.Parameter(nonneg=True, name="upper")
    resid = [cp.sum(cp.multiply(rows[r], delta), axis=1) - c[:, r] for r in range(3)]
    objective = cp.Minimize(sum(cp.sum_squares(x) for x in resid))
    return cp.Problem(objective, [delta >= 0, delta <= upper])


def solve_ranking_qp(
    problem: cp.Problem,
    gram: np.ndarray,
    rhs: np.ndarray,
    upper: float,
    reg: float,
    *,
    solver_options: dict[str, Any] | None = None,
) -> tuple[np.ndarray, str, float]:
    """Fill a problem from :func:`build_ranking_qp` and solve it with Clarabel.

    Parameters
    ----------
    problem : cvxpy.Problem
        Built for ``K`` candidates.
    gram, rhs : ndarray, shapes (K, 3, 3) and (K, 3)
        Normal equations.
    upper : float
        Stroke, mm.
    reg : float
        Ridge term (> 0 keeps the Cholesky factor defined).
    solver_options : dict, optional
        Clarabel settings.

    Returns
    -------
    delta : ndarray, shape (K, 3)
        Displacements (NaN when the solver returned none).
    status : str
        ``"optimal"``, ``"inaccurate"``, ``"infeasible"`` or ``"solver_error"``.
    seconds : float
        Wall-clock time of the solve.
    """
    from planner.convex.forceclosure.socp import solve_clarabel

    h = gram + reg * np.eye(3)
    chol = np.linalg.cholesky(h)  # lower L, H = L L^T; U = L^T
    u = np.swapaxes(chol, -1, -2)
    c = np.linalg.solve(chol, rhs[..., None])[..., 0]  # L c = g  =>  U^T c = g
    params = problem.param_dict
    for r in range(3):
        params[f"U{r}"].value = u[:, r, :]
    params["c"].value = c
    params["upper"].value = float(upper)
    status, _, elapsed = solve_clarabel(problem, solver_options, canon_backend="COO")
    value = problem.var_dict["delta"].value
    delta = np.full(rhs.shape, np.nan) if value is None else np.clip(value, 0.0, upper)
    return delta, status, elapsed


@lru_cache(maxsize=8)
def _qp_problem(k: int) -> cp.Problem:
    """Compiled ranking QPs by size, reused across calls (not thread-safe)."""
    return build_ranking_qp(k)


def _lsq_reference(
    quad: Quadrature,
    s_contacts: np.ndarray,
    push: np.ndarray,
    displacement: np.ndarray,
    k: float,
    upper: float,
    reg: float,
) -> np.ndarray:
    """``scipy.optimize.lsq_linear`` on the explicit weighted Jacobian, one candidate at a time."""
    from scipy.optimize import lsq_linear

    jac = _jacobian(quad, s_contacts, push, k)  # (K, 2M, 3)
    sw = np.repeat(np.sqrt(quad.weights), 2)
    target = np.concatenate([sw * displacement.reshape(-1), np.zeros(3)])
    out = np.empty((s_contacts.shape[0], 3))
    for i in range(s_contacts.shape[0]):
        a = np.vstack([sw[:, None] * jac[i], np.sqrt(reg) * np.eye(3)])
        out[i] = lsq_linear(a, target, bounds=(0.0, upper), method="bvls", tol=1e-12).x
    return np.clip(out, 0.0, upper)


# --------------------------------------------------------------------------- entry point


@dataclass(frozen=True)
class RankingResult:
    """Achievable fraction of the reshaping for K candidate grasps.

    Attributes
    ----------
    delta : ndarray, shape (K, 3)
        Optimal finger displacements along their paths, mm, in [0, stroke].
    fraction : ndarray, shape (K,)
        ``1 - residual / energy`` in [0, 1] (1 for every grasp when ``e`` vanishes).
    residual : ndarray, shape (K,)
        Weighted ``||J delta - e||^2``, mm^3.
    energy : float
        Weighted ``||e||^2``, mm^3.
    status : str
        Solver status (``"optimal"`` for the exact enumeration).
    solve_time : float
        Seconds for the whole evaluation (Jacobian terms and solve).
    method : str
    k : float
        Influence decay rate used, 1/mm.
    reg : float
        Ridge term used, mm.
    """

    delta: np.ndarray
    fraction: np.ndarray
    residual: np.ndarray
    energy: float
    status: str
    solve_time: float
    method: str
    k: float
    reg: float


def rank_grasps(
    initial: Any,
    target: Any,
    centre: Any,
    contacts: Any,
    push: Any,
    *,
    stroke: float = 20.0,
    k: float | None = None,
    reg: float | None = None,
    finger_width: float = 23.0,
    quadrature: int | None = DEFAULT_QUADRATURE,
    method: str = "fast",
    solver_options: dict[str, Any] | None = None,
) -> RankingResult:
    """Score K candidate grasps by the fraction of the reshaping they can achieve.

    Parameters
    ----------
    initial : array_like, shape (N, 2)
        Initial contour, mm.
    target : array_like, shape (P, 2)
        Target contour, mm.
    centre : array_like, shape (2,)
        Palm centre, mm.
    contacts : array_like, shape (K, 3, 2)
        Contacts F1, F2, F3 on the initial contour, mm (K may be 0).
    push : array_like, shape (K, 3, 2)
        Push directions of the fingers (normalised here).
    stroke : float
        Largest finger displacement, mm (``BarrettHand.stroke``).
    k : float, optional
        Influence decay rate, 1/mm; :func:`default_stiffness` of ``finger_width`` if None.
    reg : float, optional
        Ridge term, mm; ``1e-3 / k`` if None (``"qp"`` needs a Cholesky factor and
        replaces 0 by 1e-12).
    finger_width : float
        Finger width, mm, for the default ``k``.
    quadrature : int or None
        Number of equally spaced quadrature points along the initial contour (default
        128, about 3 mm apart on a sponge; the influence decays over 23 mm); None uses
        the contour's own vertices (weighted by their arc length).
    method : {"fast", "qp", "lsq"}
        Exact active-set enumeration, one batched cvxpy QP, or scipy ``lsq_linear``.
    solver_options : dict, optional
        Clarabel settings for ``"qp"``.

    Returns
    -------
    RankingResult

    Raises
    ------
    ValueError
        Malformed contours or arrays, non-positive stroke or k, negative reg, fewer
        than 3 quadrature points, unknown method, solver options Clarabel does not
        accept.
    """
    start = time.perf_counter()
    check_choice("method", method, RANKING_METHODS)
    check_solver_options(solver_options, error=PlannerError)
    init = check_contour(initial, name="initial")
    targ = check_contour(target, name="target")
    c, u = _check_candidates(contacts, push)
    k, reg = _check_model(stroke, k, reg, finger_width, quadrature)
    quad = contour_quadrature(init, quadrature)
    e = desired_displacement(quad.points, targ, centre)
    n_cand = c.shape[0]
    if n_cand == 0:
        energy = float(np.sum(quad.weights * np.sum(e**2, axis=1)))
        empty = np.zeros(0)
        return RankingResult(
            np.zeros((0, 3)),
            empty,
            empty,
            energy,
            "optimal",
            time.perf_counter() - start,
            method,
            k,
            reg,
        )
    s_contacts = contact_arc_positions(init, c)
    ne = normal_equations(quad, s_contacts, u, e, k)
    problem = _RankingProblem(quad, s_contacts, u, e, k, stroke, reg, ne)
    delta, status = _SOLVERS[method](problem, solver_options)
    residual = (
        problem.ne.energy
        - 2.0 * np.einsum("ki,ki->k", problem.ne.rhs, delta)
        + np.einsum("ki,kij,kj->k", delta, problem.ne.gram, delta)
    )
    residual = np.maximum(residual, 0.0)
    # below rounding level (initial == target) there is nothing to achieve: every grasp scores 1
    negligible = quad.total * (1e-9 * (1.0 + float(np.abs(init).max()))) ** 2
    energy = problem.ne.energy
    fraction = 1.0 - residual / energy if energy > negligible else np.ones(n_cand)
    return RankingResult(
        delta=delta,
        fraction=fraction,
        residual=residual,
        energy=energy,
        status=status,
        solve_time=time.perf_counter() - start,
        method=method,
        k=k,
        reg=reg,
    )


def _check_model(stroke, k, reg, finger_width, quadrature) -> tuple[float, float]:
    """Validate the model parameters of :func:`rank_grasps`; the decay rate and ridge used."""
    check_positive("stroke", stroke)
    k = check_positive("k", default_stiffness(finger_width) if k is None else k)
    reg = check_positive("reg", DEFAULT_REG_RATIO / k if reg is None else reg, allow_zero=True)
    if quadrature is not None and int(quadrature) < 3:
        raise PlannerError(f"quadrature must be None or >= 3 points, received {quadrature!r}")
    return k, reg


@dataclass(frozen=True, eq=False)
class _RankingProblem:
    """One batch of ranking problems (K candidates), with their normal equations."""

    quad: Quadrature
    s_contacts: np.ndarray
    push: np.ndarray
    displacement: np.ndarray
    k: float
    stroke: float
    reg: float
    ne: NormalEquations


def _solve_fast(problem: _RankingProblem, solver_options) -> tuple[np.ndarray, str]:
    """Exact active-set enumeration of the 3-variable box least squares."""
    ne = problem.ne
    return box_least_squares(ne.gram, ne.rhs, problem.stroke, problem.reg), "optimal"


def _solve_qp(problem: _RankingProblem, solver_options) -> tuple[np.ndarray, str]:
    """One batched cvxpy QP (Clarabel), compiled once per bucket size."""
    ne = problem.ne
    n_cand = ne.rhs.shape[0]
    size = bucket_size(n_cand, 1 << 30)
    pad = size - n_cand  # padding candidates: G = 0, g = 0, so delta = 0
    gram = np.concatenate([ne.gram, np.zeros((pad, 3, 3))])
    rhs = np.concatenate([ne.rhs, np.zeros((pad, 3))])
    delta, status, _ = solve_ranking_qp(
        _qp_problem(size),
        gram,
        rhs,
        problem.stroke,
        max(problem.reg, 1e-12),
        solver_options=solver_options,
    )
    return delta[:n_cand], status


def _solve_lsq(problem: _RankingProblem, solver_options) -> tuple[np.ndarray, str]:
    """scipy's bounded least squares on the explicit Jacobian (the reference)."""
    p = problem
    return _lsq_reference(p.quad, p.s_contacts, p.push, p.displacement, p.k, p.stroke, p.reg), (
        "optimal"
    )


#: The ranking's solvers by ``method`` name (a dispatch table, as qpsolvers does).
_SOLVERS = {"fast": _solve_fast, "qp": _solve_qp, "lsq": _solve_lsq}


def _check_candidates(contacts: Any, push: Any) -> tuple[np.ndarray, np.ndarray]:
    c = check_array("contacts", contacts, ("K", 3, 2))
    u = check_array("push", push, ("K", 3, 2))
    if u.shape != c.shape:
        raise PlannerError(
            f"contacts and push must both have shape (K, 3, 2), received {c.shape} and {u.shape}"
        )
    norm = np.linalg.norm(u, axis=-1, keepdims=True)
    if np.any(norm <= 1e-12):
        raise PlannerError("push directions must be non-zero vectors, received a zero vector")
    return c, u / norm
