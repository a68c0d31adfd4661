"""Force closure of one grasp: :func:`force_closure`."""

from __future__ import annotations

import dataclasses
from typing import Any

from planner.convex.forceclosure.batch import force_closure_batch
from planner.convex.forceclosure.contacts import (
    SINGLE_METHODS,
    ForceClosureError,
    ForceClosureResult,
    check_contacts,
    check_solver_options,
)
from planner.validation import check_choice

__all__ = ["force_closure"]


def force_closure(
    points: Any,
    normals: Any,
    mu: float,
    *,
    directions: Any = None,
    method: str = "socp",
    solver_options: dict[str, Any] | None = None,
) -> ForceClosureResult:
    """Whether a grasp is force closure, with its margin and contact forces (paper III-E).

    Parameters
    ----------
    points : array_like, shape (m, d)
        Contact points (any unit, mm in the planner), ``d`` = 2 or 3, ``m >= 2``.
    normals : array_like, shape (m, d)
        Inward normals at the contacts (normalised here).
    mu : float
        Friction coefficient ``tan(alpha)``, ``>= 0`` (1 for the paper's 45 deg).
    directions : array_like, shape (m, d), optional
        Unit push directions of the fingers (toward the convergence point): the
        hand-restricted variant, forces ``lam_i d_i`` only (see the module docstring).
    method : {"socp", "lp", "fast"}
        ``"socp"``: build a new cvxpy problem and solve it with Clarabel (for many
        grasps prefer :func:`force_closure_batch` or :func:`build_force_closure`);
        ``"lp"``: scipy HiGHS on the edges of the 2D cones; ``"fast"``: the 2D closed form.
    solver_options : dict, optional
        Clarabel settings for ``"socp"`` (e.g. ``{"max_iter": 1}``), checked by name
        and type whatever the method
        (:func:`~planner.convex.forceclosure.contacts.check_solver_options`).

    Returns
    -------
    ForceClosureResult
        ``feasible`` (force closure, or for the restricted variant: the hand's own
        pushes are an internal force strictly inside the cones), ``margin``, ``forces``,
        ``status``, ``solve_time``; restricted variant: also ``magnitudes``,
        ``vector_margin``, ``beta`` and ``cone_ok``.

    Raises
    ------
    ForceClosureError
        (a ``ValueError``) for malformed input, an unknown method, ``"lp"`` /
        ``"fast"`` on 3D contacts, or solver options Clarabel does not accept.
    """
    p, n, mu, dirs = check_contacts(points, normals, mu, directions)
    check_choice("method", method, SINGLE_METHODS, error=ForceClosureError)
    check_solver_options(solver_options)
    if method == "socp":
        from planner.convex.forceclosure.socp import socp_force_closure

        return socp_force_closure(p, n, mu, dirs, solver_options)
    batch = force_closure_batch(
        p[None], n[None], mu, directions=None if dirs is None else dirs[None], method=method
    )
    return dataclasses.replace(batch[0], solve_time=batch.solve_time, method=method)
