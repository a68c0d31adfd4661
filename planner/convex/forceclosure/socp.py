"""Force closure as a second-order cone program in cvxpy, solved by Clarabel (DPP and block
problems compiled once). The only force-closure module that imports cvxpy."""

from __future__ import annotations

import time
import warnings
from functools import lru_cache
from typing import Any

import cvxpy as cp
import numpy as np

from planner.convex.forceclosure.contacts import (
    INACCURATE,
    INFEASIBLE,
    MARGIN_TOL,
    OPTIMAL,
    SOLVER_ERROR,
    ForceClosureError,
    ForceClosureResult,
    _regular,
    bucket_size,
    characteristic_length,
    check_contacts,
    check_solver_options,
    contact_frames,
    friction_cone_angles,
    full_rank,
    grasp_matrix_rank,
)
from planner.convex.forceclosure.lp import _vector_lp

__all__ = [
    "socp_force_closure",
    "build_force_closure",
    "solve_clarabel",
    "solve_force_closure",
    "solve_force_closure_batch",
]

_CVXPY_STATUS = {
    cp.OPTIMAL: OPTIMAL,
    cp.OPTIMAL_INACCURATE: INACCURATE,
    cp.USER_LIMIT: INACCURATE,
    cp.INFEASIBLE: INFEASIBLE,
    cp.INFEASIBLE_INACCURATE: INACCURATE,
    cp.UNBOUNDED: SOLVER_ERROR,
    cp.UNBOUNDED_INACCURATE: SOLVER_ERROR,
    cp.SOLVER_ERROR: SOLVER_ERROR,
}


def _program(data: dict[str, Any], k: int, m: int, d: int, restricted: bool) -> cp.Problem:
    """The free or hand-restricted program for ``k`` grasps from constants or Parameters."""
    q = 1 if d == 2 else 3
    t = cp.Variable(k, name="t")
    ones = np.ones((1, m))
    t_mat = cp.reshape(t, (k, 1), order="C") @ ones
    if restricted:
        lam = cp.Variable((k, m), name="lam")
        force = [cp.multiply(data[f"D{c}"], lam) for c in range(d)]
        torque = [cp.multiply(data[f"AD{r}"], lam) for r in range(q)]
        fn = cp.multiply(data["Dn"], lam)
        mu_fn = cp.multiply(data["muDn"], lam)
        ft = [cp.multiply(data[f"Dt{b}"], lam) for b in range(d - 1)]
        extra = [lam >= t_mat]
    else:
        f = [cp.Variable((k, m), name=f"f{c}") for c in range(d)]
        force = f
        torque = [sum(cp.multiply(data[f"A{r}{c}"], f[c]) for c in range(d)) for r in range(q)]
        fn = sum(cp.multiply(data[f"N{c}"], f[c]) for c in range(d))
        mu_fn = sum(cp.multiply(data[f"muN{c}"], f[c]) for c in range(d))
        ft = [sum(cp.multiply(data[f"T{b}{c}"], f[c]) for c in range(d)) for b in range(d - 1)]
        extra = []
    rhs = cp.vec(mu_fn - data["mu"] * t_mat, order="C")
    tangential = cp.vstack([cp.vec(x, order="C") for x in ft])
    constraints = [cp.sum(x, axis=1) == 0 for x in force + torque]
    constraints += [cp.sum(fn, axis=1) == 1, fn >= t_mat, cp.SOC(rhs, tangential, axis=0)]
    constraints += extra
    return cp.Problem(cp.Maximize(cp.sum(t)), constraints)


def _program_data(
    points: np.ndarray, normals: np.ndarray, mu: float, directions: np.ndarray | None
) -> dict[str, np.ndarray | float]:
    """Numeric values of the program's data for grasps (K, m, d)."""
    fr = contact_frames(points, normals)
    d = points.shape[-1]
    q = fr.torque.shape[-2]
    out: dict[str, np.ndarray | float] = {"mu": mu}
    if directions is None:
        for c in range(d):
            out[f"N{c}"] = fr.normals[..., c]
            out[f"muN{c}"] = mu * fr.normals[..., c]
            for b in range(d - 1):
                out[f"T{b}{c}"] = fr.tangents[..., b, c]
            for r in range(q):
                out[f"A{r}{c}"] = fr.torque[..., r, c]
    else:
        dn = np.sum(directions * fr.normals, axis=-1)
        out["Dn"] = dn
        out["muDn"] = mu * dn
        for c in range(d):
            out[f"D{c}"] = directions[..., c]
        for b in range(d - 1):
            out[f"Dt{b}"] = np.sum(directions * fr.tangents[..., b, :], axis=-1)
        for r in range(q):
            out[f"AD{r}"] = np.einsum("...c,...c->...", fr.torque[..., r, :], directions)
    return out


def build_force_closure(
    n_contacts: int = 3, *, dim: int = 2, n_grasps: int = 1, restricted: bool = False
) -> cp.Problem:
    """The force-closure program with cvxpy Parameters (DPP), for re-solving without compiling.

    Parameters
    ----------
    n_contacts : int
        ``m``, contacts per grasp (>= 2).
    dim : int
        2 (planar) or 3 (spatial).
    n_grasps : int
        ``K``: grasps solved together as one block problem (independent blocks,
        objective the sum of the margins).
    restricted : bool
        Build the hand-restricted variant (forces along given push directions).

    Returns
    -------
    cvxpy.Problem
        DPP problem; its ``param_dict`` holds arrays of shape (K, m) and the scalar
        ``"mu"``, filled by :func:`solve_force_closure` / :func:`solve_force_closure_batch`.
    """
    m, d, k = int(n_contacts), int(dim), int(n_grasps)
    if m < 2 or d not in (2, 3) or k < 1:
        raise ForceClosureError(
            f"need n_contacts >= 2, dim in (2, 3), n_grasps >= 1, received {m}, {d}, {k}"
        )
    q = 1 if d == 2 else 3
    if restricted:
        names = ["Dn", "muDn"] + [f"D{c}" for c in range(d)]
        names += [f"Dt{b}" for b in range(d - 1)] + [f"AD{r}" for r in range(q)]
    else:
        names = [f"N{c}" for c in range(d)] + [f"muN{c}" for c in range(d)]
        names += [f"T{b}{c}" for b in range(d - 1) for c in range(d)]
        names += [f"A{r}{c}" for r in range(q) for c in range(d)]
    data: dict[str, Any] = {name: cp.Parameter((k, m), name=name) for name in names}
    data["mu"] = cp.Parameter(nonneg=True, name="mu")
    return _program(data, k, m, d, restricted)


def _problem_shape(problem: cp.Problem) -> tuple[int, int, int, bool]:
    params = problem.param_dict
    restricted = "Dn" in params
    k, m = params["Dn" if restricted else "N0"].shape
    d = 3 if ("D2" in params or "N2" in params) else 2
    return k, m, d, restricted


def solve_clarabel(
    problem: cp.Problem, solver_options: dict[str, Any] | None, **cvxpy_options: Any
) -> tuple[str, str, float]:
    """Solve a cvxpy problem with Clarabel and name its status.

    Parameters
    ----------
    problem : cvxpy.Problem
        Any problem Clarabel accepts.
    solver_options : dict or None
        Clarabel settings (``max_iter``, ``tol_gap_abs``, ...), checked by
        :func:`~planner.convex.forceclosure.contacts.check_solver_options`.
    **cvxpy_options
        Keywords of ``Problem.solve`` itself (e.g. ``canon_backend="COO"``).

    Returns
    -------
    status : str
        One of :data:`STATUSES`.
    raw : str
        cvxpy's status (or the solver error's message).
    seconds : float
        Wall-clock time of ``Problem.solve``.

    Notes
    -----
    ``warm_start=False``: cvxpy's cached Clarabel solver otherwise keeps settings such as
    ``max_iter`` from an earlier call. cvxpy's "Solution may be inaccurate" warning is
    silenced here because the inaccuracy is reported as the ``"inaccurate"`` status.
    """
    opts = check_solver_options(solver_options)
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            problem.solve(solver=cp.CLARABEL, warm_start=False, **cvxpy_options, **opts)
        raw = str(problem.status)
    except cp.error.SolverError as exc:
        raw = f"solver_error: {exc}"
    elapsed = time.perf_counter() - start
    return _CVXPY_STATUS.get(raw, SOLVER_ERROR), raw, elapsed


def _extract(problem: cp.Problem, status: str, k: int, m: int, d: int, restricted: bool, data):
    """Margins (K,), forces (K, m, d) and magnitudes (K, m) or None from a solved problem."""
    var = problem.var_dict
    t = var["t"].value
    if status == INFEASIBLE:
        return np.full(k, -np.inf), np.full((k, m, d), np.nan), None
    if t is None or status == SOLVER_ERROR:
        return np.full(k, np.nan), np.full((k, m, d), np.nan), None
    margin = np.asarray(t, dtype=np.float64).reshape(k)
    if restricted:
        lam = np.asarray(var["lam"].value).reshape(k, m)
        dirs = np.stack([data[f"D{c}"] for c in range(d)], axis=-1)
        return margin, lam[..., None] * dirs, lam
    forces = np.stack([np.asarray(var[f"f{c}"].value).reshape(k, m) for c in range(d)], axis=-1)
    return margin, forces, None


def _assign(problem: cp.Problem, data: dict[str, Any]) -> None:
    for name, param in problem.param_dict.items():
        param.value = data[name]


def solve_force_closure(
    problem: cp.Problem,
    points: Any,
    normals: Any,
    mu: float,
    *,
    directions: Any = None,
    solver_options: dict[str, Any] | None = None,
) -> ForceClosureResult:
    """Set the Parameters of a one-grasp problem from :func:`build_force_closure` and solve it.

    Parameters
    ----------
    problem : cvxpy.Problem
        Built with ``n_grasps=1`` and matching ``n_contacts``, ``dim`` and ``restricted``.
    points, normals : array_like, shape (m, d)
        Contacts and inward normals.
    mu : float
        Friction coefficient (>= 0).
    directions : array_like, shape (m, d), optional
        Push directions; required exactly when the problem is the restricted variant.
    solver_options : dict, optional
        Clarabel settings (e.g. ``{"max_iter": 50}``).

    Returns
    -------
    ForceClosureResult
    """
    p, n, mu, dirs = check_contacts(points, normals, mu, directions)
    k, m, d, restricted = _problem_shape(problem)
    if k != 1 or (m, d) != p.shape or restricted != (dirs is not None):
        raise ForceClosureError(
            f"problem expects 1 grasp of shape ({m}, {d}) with restricted={restricted}, "
            f"received shape {p.shape} with directions={'given' if dirs is not None else None}"
        )
    data = _program_data(p[None], n[None], mu, None if dirs is None else dirs[None])
    _assign(problem, data)
    status, raw, elapsed = solve_clarabel(problem, solver_options)
    solved = _extract(problem, status, 1, m, d, restricted, data)
    return _single_result(p, n, mu, dirs, solved, status, elapsed, "dpp", raw)


def _single_result(p, n, mu, dirs, solved, status, elapsed, method, raw) -> ForceClosureResult:
    """Result of one grasp from ``solved`` = (margins (1,), forces (1, m, d), lam or None)."""
    margin, forces, lam = solved[0][0], solved[1][0], None if solved[2] is None else solved[2][0]
    rank = int(grasp_matrix_rank(p, n, mu))
    length = float(characteristic_length(p))
    feasible = bool(status == OPTIMAL and margin > MARGIN_TOL and rank == full_rank(p.shape[-1]))
    extra: dict[str, Any] = {}
    if dirs is not None:
        beta = friction_cone_angles(n, dirs)
        extra = {
            "magnitudes": lam if lam is not None else np.full(p.shape[0], np.nan),
            "vector_margin": float(_vector_lp(p, dirs)[0]),
            "beta": beta,
            "cone_ok": beta < np.arctan(mu),
        }
    return ForceClosureResult(
        feasible=feasible,
        margin=float(margin),
        forces=forces,
        status=status,
        solve_time=elapsed,
        rank=rank,
        method=method,
        length=length,
        raw_status=raw,
        **extra,
    )


def _batch_dpp(p, n, mu, dirs, solver_options):
    k, m, d = p.shape
    problem = build_force_closure(m, dim=d, restricted=dirs is not None)
    margin = np.empty(k)
    forces = np.empty((k, m, d))
    lam = None if dirs is None else np.empty((k, m))
    status = np.empty(k, dtype=object)
    for i in range(k):
        res = solve_force_closure(
            problem,
            p[i],
            n[i],
            mu,
            directions=None if dirs is None else dirs[i],
            solver_options=solver_options,
        )
        margin[i], forces[i], status[i] = res.margin, res.forces, res.status
        if lam is not None:
            lam[i] = res.magnitudes
    return margin, forces, lam, status


def solve_force_closure_batch(
    problem: cp.Problem,
    points: np.ndarray,
    normals: np.ndarray,
    mu: float,
    *,
    solver_options: dict[str, Any] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fill a block problem from :func:`build_force_closure` (free forces) and solve it.

    Parameters
    ----------
    problem : cvxpy.Problem
        Built with ``n_grasps=K``, matching ``n_contacts`` and ``dim``, not restricted.
    points, normals : ndarray, shape (K, m, d)
        Contacts and inward normals; every grasp must be regular (its program
        feasible), else the whole block is infeasible.
    mu : float
        Friction coefficient.
    solver_options : dict, optional
        Clarabel settings.

    Returns
    -------
    margin : ndarray, shape (K,)
    forces : ndarray, shape (K, m, d)
    status : ndarray of str, shape (K,)
        The block's status, repeated.
    """
    p, n, mu, _ = check_contacts(points, normals, mu, batch=True)
    k, m, d, restricted = _problem_shape(problem)
    if restricted or p.shape != (k, m, d):
        raise ForceClosureError(
            f"problem expects free-force grasps of shape ({k}, {m}, {d}), received {p.shape}"
        )
    data = _program_data(p, n, mu, None)
    _assign(problem, data)
    status, _, _ = solve_clarabel(problem, solver_options, canon_backend="COO")
    margin, forces, _ = _extract(problem, status, k, m, d, False, data)
    return margin, forces, np.full(k, status, dtype=object)


@lru_cache(maxsize=16)
def _block_problem(k: int, m: int, d: int) -> cp.Problem:
    """Compiled block problems, reused across calls (Parameters re-filled; not thread-safe)."""
    return build_force_closure(m, dim=d, n_grasps=k)


def _batch_block(p, n, mu, block, solver_options):
    k, m, d = p.shape
    block = max(1, int(block))
    margin = np.empty(k)
    forces = np.empty((k, m, d))
    status = np.empty(k, dtype=object)
    regular = _regular(p, n)
    idx = np.flatnonzero(regular)
    size = bucket_size(max(idx.size, 1), block)
    for lo in range(0, idx.size, block):
        chunk = idx[lo : lo + block]
        pad = np.concatenate([chunk, np.repeat(chunk[:1], size - chunk.size)])
        mg, fc, st = solve_force_closure_batch(
            _block_problem(size, m, d), p[pad], n[pad], mu, solver_options=solver_options
        )
        margin[chunk], forces[chunk], status[chunk] = mg[: chunk.size], fc[: chunk.size], st[0]
    odd = np.flatnonzero(~regular)
    if odd.size:
        mg, fc, _, st = _batch_dpp(p[odd], n[odd], mu, None, solver_options)
        margin[odd], forces[odd], status[odd] = mg, fc, st
    return margin, forces, status, int(odd.size)


def socp_force_closure(
    p: np.ndarray,
    n: np.ndarray,
    mu: float,
    dirs: np.ndarray | None,
    solver_options: dict[str, Any] | None = None,
) -> ForceClosureResult:
    """One grasp's force closure by a new SOCP solved with Clarabel.

    Parameters
    ----------
    p, n : ndarray, shape (m, d)
        Contacts and unit inward normals, already checked (:func:`check_contacts`).
    mu : float
        Friction coefficient.
    dirs : ndarray, shape (m, d), or None
        Unit push directions: the hand-restricted variant.
    solver_options : dict, optional
        Clarabel settings.

    Returns
    -------
    ForceClosureResult
    """
    m, d = p.shape
    data = _program_data(p[None], n[None], mu, None if dirs is None else dirs[None])
    problem = _program(data, 1, m, d, dirs is not None)
    status, raw, elapsed = solve_clarabel(problem, solver_options)
    solved = _extract(problem, status, 1, m, d, dirs is not None, data)
    return _single_result(p, n, mu, dirs, solved, status, elapsed, "socp", raw)
