"""Force closure of K grasps at once: :func:`force_closure_batch` dispatches to the closed
form, the LP or (loading cvxpy on first use) the SOCP."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from planner.convex.forceclosure.closed_form import (
    _balanced_push,
    _batch_fast_free,
    _batch_fast_restricted,
    _batch_vector_margin,
)
from planner.convex.forceclosure.contacts import (
    BATCH_METHODS,
    MARGIN_TOL,
    OPTIMAL,
    ForceClosureBatch,
    ForceClosureError,
    characteristic_length,
    check_contacts,
    check_mu,
    check_solver_options,
    friction_cone_angles,
    full_rank,
    grasp_matrix_rank,
)
from planner.convex.forceclosure.lp import _batch_lp
from planner.validation import check_choice, check_count

__all__ = ["force_closure_batch"]


def force_closure_batch(
    points: Any,
    normals: Any,
    mu: float,
    *,
    directions: Any = None,
    method: str = "fast",
    block: int = 200,
    solver_options: dict[str, Any] | None = None,
) -> ForceClosureBatch:
    """Force closure of K grasps at once.

    Parameters
    ----------
    points, normals : array_like, shape (K, m, d)
        Contacts and inward normals of K grasps (``K`` may be 0).
    mu : float
        Friction coefficient (>= 0).
    directions : array_like, shape (K, m, d), optional
        Push directions: the hand-restricted variant.
    method : {"fast", "block", "dpp", "lp"}
        ``"fast"``: the vectorised 2D closed form (degenerate grasps by HiGHS);
        ``"block"``: free forces only, one cvxpy block problem per ``block`` grasps
        (compiled once per block size, Parameters re-filled; irregular grasps solved
        one by one); ``"dpp"``: one compiled single-grasp problem re-solved per grasp;
        ``"lp"``: HiGHS per grasp (2D).
    block : int
        Grasps per block problem for ``"block"`` (an integer >= 1).
    solver_options : dict, optional
        Clarabel settings for ``"block"`` and ``"dpp"``, checked by name and type
        (:func:`~planner.convex.forceclosure.contacts.check_solver_options`) whatever
        the method.

    Returns
    -------
    ForceClosureBatch

    Raises
    ------
    ForceClosureError
        Malformed input, unknown method, ``"fast"``/``"lp"`` in 3D, ``"block"``
        with directions, a ``block`` that is not an integer >= 1, or solver options
        Clarabel does not accept.
    """
    p_in = np.asarray(points, dtype=np.float64) if not isinstance(points, np.ndarray) else points
    if p_in.ndim == 3 and p_in.shape[0] == 0:
        check_mu(mu)
        for name, other in (("normals", normals), ("directions", directions)):
            shape = None if other is None else np.shape(other)
            if shape is not None and shape != p_in.shape:
                raise ForceClosureError(
                    f"{name} must have the shape of points {p_in.shape}, received {shape}"
                )
        return _empty_batch(p_in.shape, method, directions is not None)
    p, n, mu, dirs = check_contacts(points, normals, mu, directions, batch=True)
    check_choice("method", method, BATCH_METHODS, error=ForceClosureError)
    check_count("block", block, 1, error=ForceClosureError)
    check_solver_options(solver_options)
    k, m, d = p.shape
    if d != 2 and method in ("fast", "lp"):
        raise ForceClosureError(
            f"method {method!r} handles planar contacts (d = 2), received d = {d}"
        )
    if method == "block" and dirs is not None:
        raise ForceClosureError("method 'block' solves the free-force program; use 'fast' or 'dpp'")
    start = time.perf_counter()
    fallback = 0
    lam = None
    planar3 = dirs is not None and (m, d) == (3, 2)
    balanced = _balanced_push(p, dirs) if planar3 else None
    if method == "fast":
        if dirs is None:
            margin, forces, status, fallback = _batch_fast_free(p, n, mu)
        else:
            margin, forces, lam, status, fallback = _batch_fast_restricted(p, n, mu, dirs, balanced)
    elif method == "lp":
        margin, forces, lam, status = _batch_lp(p, n, mu, dirs)
    elif method == "dpp":
        from planner.convex.forceclosure.socp import _batch_dpp

        margin, forces, lam, status = _batch_dpp(p, n, mu, dirs, solver_options)
    else:
        from planner.convex.forceclosure.socp import _batch_block

        margin, forces, status, fallback = _batch_block(p, n, mu, block, solver_options)
    rank = grasp_matrix_rank(p, n, mu)
    feasible = (status == OPTIMAL) & (margin > MARGIN_TOL) & (rank == full_rank(d))
    extra: dict[str, Any] = {}
    if dirs is not None:
        beta = friction_cone_angles(n, dirs)
        extra = {
            "magnitudes": lam,
            "vector_margin": _batch_vector_margin(p, dirs, balanced),
            "beta": beta,
            "cone_ok": beta < np.arctan(mu),
        }
    return ForceClosureBatch(
        feasible=feasible,
        margin=margin,
        forces=forces,
        status=status,
        solve_time=time.perf_counter() - start,
        rank=rank,
        method=method,
        length=characteristic_length(p),
        fallback=fallback,
        **extra,
    )


def _empty_batch(shape: tuple[int, ...], method: str, restricted: bool) -> ForceClosureBatch:
    check_choice("method", method, BATCH_METHODS, error=ForceClosureError)
    if len(shape) != 3 or shape[-1] not in (2, 3) or shape[-2] < 2:
        raise ForceClosureError(f"points must have shape (K, m, d), received {shape}")
    m, d = shape[1], shape[2]
    extra: dict[str, Any] = {}
    if restricted:
        extra = {
            "magnitudes": np.zeros((0, m)),
            "vector_margin": np.zeros(0),
            "beta": np.zeros((0, m)),
            "cone_ok": np.zeros((0, m), dtype=bool),
        }
    return ForceClosureBatch(
        feasible=np.zeros(0, dtype=bool),
        margin=np.zeros(0),
        forces=np.zeros((0, m, d)),
        status=np.zeros(0, dtype=object),
        solve_time=0.0,
        rank=np.zeros(0, dtype=np.int64),
        method=method,
        length=np.zeros(0),
        **extra,
    )
