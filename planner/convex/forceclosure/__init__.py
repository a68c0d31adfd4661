"""Force closure as a second-order cone program, with batched and closed-form paths.

Modules: ``contacts`` (input checks, result types, grasp matrix), ``socp`` (the cvxpy
programs; the only one that imports cvxpy, loaded on first use), ``lp`` (HiGHS),
``closed_form`` (the 2D closed form), ``batch`` and ``single`` (the entry points).

The margin (defined once, used by every path)
---------------------------------------------
For contacts ``p_i`` with inward unit normals ``n_i`` and friction coefficient ``mu``,
the free-force margin is the optimum ``t*`` of the second-order cone program

    maximise    t
    subject to  sum_i f_i = 0                                   (force balance)
                sum_i (p_i - pbar) x f_i / L = 0                (torque balance)
                sum_i n_i . f_i = 1                             (total normal force)
                n_i . f_i >= t
                || f_i - (n_i . f_i) n_i || <= mu (n_i . f_i - t)   (second-order cone)

so that ``t`` is the largest amount by which every contact's normal force could drop
(with the tangential force unchanged) and the force would still lie inside its friction
cone; equivalently every ``f_i - t n_i`` lies in the cone. ``pbar`` is the centroid of
the contacts and ``L`` the characteristic length (root-mean-square distance of the
contacts from ``pbar``): the torque rows are dimensionless, the program is well scaled
for any object size, and the margin is invariant to translating, rotating and scaling
the grasp. ``t* <= 1/m`` for ``m`` contacts, reached when the balanced forces are
equal pure normal forces.

``t* > 0`` if and only if there are balanced contact forces strictly inside every
friction cone. The grasp is force closure if and only if ``t* > 0`` and the grasp
matrix of the contact model has rank 3 in 2D (6 in 3D) (Murray, Li and Sastry 1994,
Prop. 5.2): with friction its columns are the normal and tangent wrenches of every
contact, without friction (``mu = 0``) only the normal wrenches. The margin is
non-decreasing in ``mu`` (the cones are nested). A grasp is reported ``feasible`` when
the solve is optimal, ``t* > MARGIN_TOL`` and the rank is full.

The program is infeasible only when no balanced force has a unit total normal force,
i.e. when the normals are the velocities, at the contacts, of one rigid motion of the
object (for example equal parallel normals): the object can slide out and the grasp is
not force closure.

Hand-restricted variant (``directions=``)
-----------------------------------------
Each finger can only push along its path, ``f_i = lam_i d_i`` with ``d_i`` the unit
push direction toward the convergence point. The same program in ``lam`` (the cone
rows become ``|lam_i| ||d_i - (n_i . d_i) n_i|| <= mu (lam_i n_i . d_i - t)``), with the
extra rows ``lam_i >= t``, gives the hand margin; it is at most the free margin, and
positive if and only if both parts below hold (reported separately):

* the linear program in the magnitudes: ``max s`` subject to force and torque balance,
  ``sum lam_i = 1``, ``lam_i >= s`` (``vector_margin = s* > 0``: a strictly positive
  balanced push exists; the vector closure of paper III-E plus the torque balance);
* the cone test: the angle ``beta_i`` between ``d_i`` and ``n_i`` is below
  ``atan(mu)`` at every contact (paper Fig. 10).

Paths (all agree; the tests check it)
-------------------------------------
``force_closure`` (one grasp, ``method="socp"`` builds and solves a new cvxpy problem,
``"lp"`` uses scipy's HiGHS on the two edges of each 2D friction cone, ``"fast"`` the
closed form); ``build_force_closure`` / ``solve_force_closure`` (a DPP problem compiled
once, re-solved with new Parameters); ``force_closure_batch`` over ``(K, m, 2)`` arrays
with ``method="fast"`` (vectorised closed form, the planner's hot loop), ``"block"``
(one cvxpy block problem of many grasps, compiled once per block size), ``"dpp"`` or
``"lp"`` (per-grasp loops). Compiled block problems are cached by size (powers of two up
to the block size), so repeated batches pay no compilation; the cache is not thread-safe.

The 2D closed form. With cone edges ``e_i+- = n_i +- mu tau_i`` (``tau_i`` the unit
tangent), ``f_i = b_i+ e_i+ + b_i- e_i-`` with free real ``b`` turns the program into
the linear program ``max t`` s.t. ``W b = 0``, ``sum b = 1``, ``b_j >= t / 2`` over the
``2m`` edge wrenches ``W`` (the normal component of each edge is 1), so
``t* = 2 max min_j b_j`` over an affine set of dimension ``2m - 4``. Its maximum is
attained where ``2m - 3`` of the ``b_j`` are equal: for each choice of the three other
edges ``(p, q, r)`` the point follows from 3x3 determinants of the edge wrenches by
Cramer's rule, and ``t*`` is twice the largest ``min_j b_j`` over the ``C(2m, 3)``
choices (20 for three contacts). Degenerate grasps where no choice gives a verified
point fall back to the LP.

Statuses are ``"optimal"``, ``"inaccurate"`` (stopped early, e.g. by ``max_iter``, or
reduced accuracy), ``"infeasible"`` and ``"solver_error"``; only ``"optimal"`` can be
``feasible``.
"""

from __future__ import annotations

from typing import Any

from planner.convex.forceclosure.batch import force_closure_batch
from planner.convex.forceclosure.contacts import (
    BATCH_METHODS,
    INACCURATE,
    INFEASIBLE,
    MARGIN_TOL,
    MU_MAX,
    OPTIMAL,
    RANK_TOL,
    SINGLE_METHODS,
    SOLVER_ERROR,
    STATUSES,
    ContactFrames,
    ForceClosureBatch,
    ForceClosureError,
    ForceClosureResult,
    bucket_size,
    characteristic_length,
    check_contacts,
    check_mu,
    check_solver_options,
    contact_frames,
    friction_cone_angles,
    full_rank,
    grasp_matrix,
    grasp_matrix_rank,
)
from planner.convex.forceclosure.single import force_closure

__all__ = [
    "BATCH_METHODS",
    "INACCURATE",
    "INFEASIBLE",
    "MARGIN_TOL",
    "MU_MAX",
    "OPTIMAL",
    "RANK_TOL",
    "SINGLE_METHODS",
    "SOLVER_ERROR",
    "STATUSES",
    "ContactFrames",
    "ForceClosureBatch",
    "ForceClosureError",
    "ForceClosureResult",
    "bucket_size",
    "build_force_closure",
    "characteristic_length",
    "check_contacts",
    "check_mu",
    "check_solver_options",
    "contact_frames",
    "force_closure",
    "force_closure_batch",
    "friction_cone_angles",
    "full_rank",
    "grasp_matrix",
    "grasp_matrix_rank",
    "solve_clarabel",
    "solve_force_closure",
    "solve_force_closure_batch",
]

#: Names of the SOCP module, which imports cvxpy: loaded on first use (PEP 562).
_SOCP = (
    "build_force_closure",
    "solve_clarabel",
    "solve_force_closure",
    "solve_force_closure_batch",
)


def __getattr__(name: str) -> Any:
    """Import the cvxpy programs only when one of their names is first used."""
    if name in _SOCP:
        from planner.convex.forceclosure import socp

        return getattr(socp, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
