"""Force closure as a second-order cone program, with batched and closed-form paths.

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

import dataclasses
import itertools
import time
import warnings
from functools import cache, lru_cache
from typing import Any

import cvxpy as cp
import numpy as np
from scipy.optimize import linprog

OPTIMAL = "optimal"
INACCURATE = "inaccurate"
INFEASIBLE = "infeasible"
SOLVER_ERROR = "solver_error"
STATUSES = (OPTIMAL, INACCURATE, INFEASIBLE, SOLVER_ERROR)

MARGIN_TOL = 1e-7
"""A margin must exceed this to count as force closure (solver accuracy is ~1e-8)."""
RANK_TOL = 1e-9
"""Relative singular-value threshold of the rank test of the grasp matrix."""

SINGLE_METHODS = ("socp", "lp", "fast")
BATCH_METHODS = ("fast", "block", "dpp", "lp")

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
_HIGHS_STATUS = {0: OPTIMAL, 1: INACCURATE, 2: INFEASIBLE, 3: SOLVER_ERROR, 4: SOLVER_ERROR}


class ForceClosureError(ValueError):
    """Malformed input to a force-closure function (a ``ValueError``)."""


# --------------------------------------------------------------------------- results


@dataclasses.dataclass(frozen=True)
class ForceClosureResult:
    """Outcome of a force-closure test of one grasp.

    Attributes
    ----------
    feasible : bool
        Force closure: status optimal, ``margin > MARGIN_TOL`` and full-rank grasp matrix.
    margin : float
        ``t*`` of the module docstring (dimensionless, a fraction of the unit total
        normal force); ``-inf`` when infeasible, NaN after a solver error.
    forces : ndarray, shape (m, d)
        Optimal contact forces (total normal force 1), NaN when unavailable.
    status : str
        One of :data:`STATUSES`.
    solve_time : float
        Wall-clock seconds of the solve (model building excluded for ``solve_*``).
    rank : int
        Rank of the grasp matrix of the contact model.
    method : str
        The path that produced the result.
    length : float
        Characteristic length ``L`` of the torque rows, in the units of ``points``.
    raw_status : str
        The backend's own status (cvxpy status, HiGHS message or "closed form").
    magnitudes : ndarray, shape (m,) or None
        Hand-restricted variant: push magnitudes ``lam_i`` (forces ``lam_i d_i``).
    vector_margin : float or None
        Hand-restricted variant: optimum of the linear program in the magnitudes.
    beta : ndarray, shape (m,) or None
        Hand-restricted variant: angle between push direction and normal, rad.
    cone_ok : ndarray of bool, shape (m,) or None
        Hand-restricted variant: ``beta_i < atan(mu)``.
    """

    feasible: bool
    margin: float
    forces: np.ndarray
    status: str
    solve_time: float
    rank: int
    method: str
    length: float
    raw_status: str = ""
    magnitudes: np.ndarray | None = None
    vector_margin: float | None = None
    beta: np.ndarray | None = None
    cone_ok: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class ForceClosureBatch:
    """Outcome of force-closure tests of K grasps (fields as in ForceClosureResult).

    Attributes
    ----------
    feasible : ndarray of bool, shape (K,)
    margin : ndarray, shape (K,)
    forces : ndarray, shape (K, m, d)
    status : ndarray of str, shape (K,)
    solve_time : float
        Wall-clock seconds for the whole batch (compilation of new problems included).
    rank : ndarray of int, shape (K,)
    method : str
    length : ndarray, shape (K,)
    fallback : int
        Grasps the closed form or the block problem handed to a per-grasp solver
        (degenerate ones).
    magnitudes, vector_margin, beta, cone_ok : ndarray or None
        Hand-restricted variant: shapes (K, m), (K,), (K, m), (K, m).
    """

    feasible: np.ndarray
    margin: np.ndarray
    forces: np.ndarray
    status: np.ndarray
    solve_time: float
    rank: np.ndarray
    method: str
    length: np.ndarray
    fallback: int = 0
    magnitudes: np.ndarray | None = None
    vector_margin: np.ndarray | None = None
    beta: np.ndarray | None = None
    cone_ok: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.margin.shape[0])

    def __getitem__(self, k: int) -> ForceClosureResult:
        """The result of grasp ``k`` as a :class:`ForceClosureResult`."""

        def pick(a):
            return None if a is None else a[k]

        vm = pick(self.vector_margin)
        return ForceClosureResult(
            feasible=bool(self.feasible[k]),
            margin=float(self.margin[k]),
            forces=self.forces[k],
            status=str(self.status[k]),
            solve_time=self.solve_time / max(len(self), 1),
            rank=int(self.rank[k]),
            method=self.method,
            length=float(self.length[k]),
            magnitudes=pick(self.magnitudes),
            vector_margin=None if vm is None else float(vm),
            beta=pick(self.beta),
            cone_ok=pick(self.cone_ok),
        )


# --------------------------------------------------------------------------- validation


def check_contacts(
    points: Any, normals: Any, mu: Any, directions: Any = None, *, batch: bool = False
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray | None]:
    """Validate contacts and return clean float64 copies.

    Parameters
    ----------
    points : array_like, shape (m, d) or (K, m, d) with ``batch``
        Contact points, ``d`` = 2 or 3, ``m >= 2``.
    normals : array_like, same shape as ``points``
        Inward normals (normalised here; must be non-zero).
    mu : float
        Friction coefficient, finite and ``>= 0``.
    directions : array_like, same shape as ``points``, optional
        Push directions of the hand-restricted variant (normalised here).
    batch : bool
        Whether a leading batch dimension is expected.

    Returns
    -------
    points, normals : ndarray
        Float64 copies, normals of unit length.
    mu : float
    directions : ndarray or None
        Unit push directions.

    Raises
    ------
    ForceClosureError
        Shapes that do not match, NaN or infinite values, zero-length normals or
        directions, or ``mu`` negative or not finite.
    """
    ndim = 3 if batch else 2
    layout = "(K, m, d)" if batch else "(m, d)"

    def as_array(value: Any, name: str) -> np.ndarray:
        try:
            arr = np.array(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ForceClosureError(f"{name} must be a numeric {layout} array: {exc}") from None
        if arr.ndim != ndim or arr.shape[-1] not in (2, 3) or arr.shape[-2] < 2:
            raise ForceClosureError(
                f"{name} must have shape {layout} with m >= 2 and d in (2, 3), received {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise ForceClosureError(f"{name} holds NaN or infinite values")
        return arr

    def unit(arr: np.ndarray, name: str) -> np.ndarray:
        norm = np.linalg.norm(arr, axis=-1, keepdims=True)
        if np.any(norm <= 1e-12):
            raise ForceClosureError(f"{name} must be non-zero vectors, received a zero vector")
        return arr / norm

    p = as_array(points, "points")
    n = as_array(normals, "normals")
    if n.shape != p.shape:
        raise ForceClosureError(
            f"normals must have the shape of points {p.shape}, received {n.shape}"
        )
    try:
        mu_f = float(mu)
    except (TypeError, ValueError):
        raise ForceClosureError(f"mu must be a finite number >= 0, received {mu!r}") from None
    if not (np.isfinite(mu_f) and mu_f >= 0.0):
        raise ForceClosureError(f"mu must be a finite number >= 0, received {mu!r}")
    d = None
    if directions is not None:
        d = as_array(directions, "directions")
        if d.shape != p.shape:
            raise ForceClosureError(
                f"directions must have the shape of points {p.shape}, received {d.shape}"
            )
        d = unit(d, "directions")
    return p, unit(n, "normals"), mu_f, d


# --------------------------------------------------------------------------- geometry


@dataclasses.dataclass(frozen=True)
class ContactFrames:
    """Contact frames of a batch of grasps (leading dimensions ``...``).

    Attributes
    ----------
    normals : ndarray, shape (..., m, d)
        Unit inward normals.
    tangents : ndarray, shape (..., m, d - 1, d)
        Orthonormal tangent bases (in 2D the normal turned by +90 deg).
    torque : ndarray, shape (..., m, q, d)
        Linear maps ``f -> (p_i - pbar) x f / L``; ``q`` = 1 in 2D, 3 in 3D.
    length : ndarray, shape (...)
        Characteristic length ``L`` (1 when the contacts coincide).
    """

    normals: np.ndarray
    tangents: np.ndarray
    torque: np.ndarray
    length: np.ndarray


def _coincident(points: np.ndarray) -> np.ndarray:
    """Whether all contacts of a grasp are one point (to within 1e-9 of their size)."""
    centred = points - points.mean(axis=-2, keepdims=True)
    rms = np.sqrt(np.mean(np.sum(centred**2, axis=-1), axis=-1))
    return rms <= 1e-9 * (1.0 + np.max(np.abs(points), axis=(-2, -1)))


def characteristic_length(points: np.ndarray) -> np.ndarray:
    """Root-mean-square distance of the contacts from their centroid.

    Parameters
    ----------
    points : ndarray, shape (..., m, d)
        Contact points.

    Returns
    -------
    ndarray, shape (...)
        ``L`` in the units of ``points``; 1 where the contacts coincide (to within
        ``1e-9`` of their size), so that their torques are zero rather than noise.
    """
    centred = points - points.mean(axis=-2, keepdims=True)
    rms = np.sqrt(np.mean(np.sum(centred**2, axis=-1), axis=-1))
    return np.where(_coincident(points), 1.0, rms)


def contact_frames(points: np.ndarray, normals: np.ndarray) -> ContactFrames:
    """Normals, tangent bases and scaled torque maps of contacts.

    Parameters
    ----------
    points : ndarray, shape (..., m, d)
        Contact points (d = 2 or 3).
    normals : ndarray, shape (..., m, d)
        Unit inward normals.

    Returns
    -------
    ContactFrames
    """
    d = points.shape[-1]
    length = characteristic_length(points)
    centred = points - points.mean(axis=-2, keepdims=True)
    arm = np.where(_coincident(points)[..., None, None], 0.0, centred / length[..., None, None])
    if d == 2:
        tangents = np.stack([-normals[..., 1], normals[..., 0]], axis=-1)[..., None, :]
        torque = np.stack([-arm[..., 1], arm[..., 0]], axis=-1)[..., None, :]
    else:
        helper = np.zeros_like(normals)
        use_x = np.abs(normals[..., 0]) < 0.9
        helper[..., 0] = np.where(use_x, 1.0, 0.0)
        helper[..., 1] = np.where(use_x, 0.0, 1.0)
        t1 = helper - np.sum(helper * normals, axis=-1, keepdims=True) * normals
        t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
        t2 = np.cross(normals, t1)
        tangents = np.stack([t1, t2], axis=-2)
        x, y, z = arm[..., 0], arm[..., 1], arm[..., 2]
        zero = np.zeros_like(x)
        torque = np.stack(
            [
                np.stack([zero, -z, y], axis=-1),
                np.stack([z, zero, -x], axis=-1),
                np.stack([-y, x, zero], axis=-1),
            ],
            axis=-2,
        )
    return ContactFrames(normals=normals, tangents=tangents, torque=torque, length=length)


def grasp_matrix(points: np.ndarray, normals: np.ndarray, mu: float) -> np.ndarray:
    """Grasp matrix of the contact model, torque rows scaled by the characteristic length.

    Parameters
    ----------
    points, normals : ndarray, shape (..., m, d)
        Contacts and unit inward normals.
    mu : float
        Friction coefficient; 0 selects frictionless contacts (normal columns only).

    Returns
    -------
    ndarray, shape (..., d + q, m * c)
        Column ``(i, j)`` is the wrench ``(b, (p_i - pbar) x b / L)`` of basis vector
        ``b`` of contact ``i`` (``c = d`` bases, the normal then the tangents, with
        friction; ``c = 1``, the normal, without). ``q`` = 1 in 2D, 3 in 3D.
    """
    fr = contact_frames(points, normals)
    basis = fr.normals[..., None, :]
    if mu > 0.0:
        basis = np.concatenate([basis, fr.tangents], axis=-2)  # (..., m, c, d)
    force = basis
    torque = np.einsum("...mqd,...mcd->...mcq", fr.torque, basis)
    cols = np.concatenate([force, torque], axis=-1)  # (..., m, c, d + q)
    lead = cols.shape[:-3]
    cols = cols.reshape(*lead, -1, cols.shape[-1])
    return np.swapaxes(cols, -1, -2)


def grasp_matrix_rank(points: np.ndarray, normals: np.ndarray, mu: float) -> np.ndarray:
    """Rank of the grasp matrix of the contact model (vectorised over grasps).

    Parameters
    ----------
    points, normals : ndarray, shape (..., m, d)
        Contacts and unit inward normals.
    mu : float
        Friction coefficient (0: frictionless model).

    Returns
    -------
    ndarray of int, shape (...)
        Number of singular values above ``RANK_TOL`` times the largest; full rank is
        3 in 2D and 6 in 3D.
    """
    if points.shape[-1] == 2 and mu > 0.0:
        # planar contacts with friction: rank 3 unless every contact is at one point
        return np.where(_coincident(points), 2, 3)
    g = grasp_matrix(points, normals, mu)
    sv = np.linalg.svd(g, compute_uv=False)
    return np.sum(sv > RANK_TOL * sv[..., :1], axis=-1)


def full_rank(dim: int) -> int:
    """Dimension of the wrench space, the rank a force-closure grasp matrix must have.

    Parameters
    ----------
    dim : int
        2 (planar) or 3 (spatial).

    Returns
    -------
    int
        3 for planar grasps, 6 for spatial ones.
    """
    return 3 if dim == 2 else 6


def friction_cone_angles(normals: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Angle between each push direction and the inward normal (beta of paper Fig. 10).

    Parameters
    ----------
    normals, directions : ndarray, shape (..., m, d)
        Unit inward normals and unit push directions.

    Returns
    -------
    ndarray, shape (..., m)
        Angles in [0, pi], rad.
    """
    dn = np.sum(normals * directions, axis=-1)
    dt = np.linalg.norm(directions - dn[..., None] * normals, axis=-1)
    return np.arctan2(dt, dn)


def _regular(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Whether the balance rows and the normalisation row are independent (per grasp).

    Regular grasps have a feasible, well-posed free-force program; the others (equal
    parallel normals, coincident contacts) are left to a per-grasp solver.
    """
    g = grasp_matrix(points, normals, 1.0)
    m, d = points.shape[-2], points.shape[-1]
    row = np.zeros(m * d)
    row[::d] = 1.0
    full = np.concatenate([g, np.broadcast_to(row, (*g.shape[:-2], 1, m * d))], axis=-2)
    sv = np.linalg.svd(full, compute_uv=False)
    return sv[..., -1] > RANK_TOL * sv[..., 0]


# --------------------------------------------------------------------------- cvxpy programs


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
        Clarabel settings (``max_iter``, ``tol_gap_abs``, ...).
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
    opts = dict(solver_options or {})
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


# --------------------------------------------------------------------------- linear programs


def _edge_wrenches(points: np.ndarray, normals: np.ndarray, mu: float) -> np.ndarray:
    """Wrenches (..., 2m, 3) of the cone edges ``n +- mu tau`` (edges 2i, 2i+1 of contact i)."""
    fr = contact_frames(points, normals)
    tau = fr.tangents[..., 0, :]
    edges = np.stack([fr.normals + mu * tau, fr.normals - mu * tau], axis=-2)  # (..., m, 2, 2)
    torque = np.einsum("...mc,...mjc->...mj", fr.torque[..., 0, :], edges)
    w = np.concatenate([edges, torque[..., None]], axis=-1)  # (..., m, 2, 3)
    return w.reshape(*w.shape[:-3], -1, 3)


def _edge_forces(points: np.ndarray, normals: np.ndarray, mu: float, b: np.ndarray) -> np.ndarray:
    """Contact forces (..., m, 2) from edge coefficients b (..., 2m)."""
    fr = contact_frames(points, normals)
    tau = fr.tangents[..., 0, :]
    bb = b.reshape(*b.shape[:-1], -1, 2)
    return (bb[..., 0:1] + bb[..., 1:2]) * fr.normals + mu * (bb[..., 0:1] - bb[..., 1:2]) * tau


def _max_last_variable(a_ub: np.ndarray, a_eq: np.ndarray, b_eq: np.ndarray):
    """HiGHS LP: maximise the last variable s.t. ``a_ub x <= 0``, ``a_eq x = b_eq``.

    Returns scipy's result and its status mapped to this module's named ones.
    """
    c = np.zeros(a_ub.shape[1])
    c[-1] = -1.0
    res = linprog(
        c,
        A_ub=a_ub,
        b_ub=np.zeros(a_ub.shape[0]),
        A_eq=a_eq,
        b_eq=b_eq,
        bounds=[(None, None)] * a_ub.shape[1],
        method="highs",
    )
    return res, _HIGHS_STATUS.get(res.status, SOLVER_ERROR)


def _free_lp(
    points: np.ndarray, normals: np.ndarray, mu: float
) -> tuple[float, np.ndarray, str, str]:
    """Free-force margin by HiGHS on the two edges of each 2D cone (margin, forces, status, msg)."""
    m = points.shape[0]
    w = _edge_wrenches(points, normals, mu)  # (2m, 3)
    n = 2 * m
    a_eq = np.zeros((4, n + 1))
    a_eq[:3, :n] = w.T
    a_eq[3, :n] = 1.0
    b_eq = np.array([0.0, 0.0, 0.0, 1.0])
    a_ub = np.hstack([-np.eye(n), np.full((n, 1), 0.5)])
    res, status = _max_last_variable(a_ub, a_eq, b_eq)
    if status == OPTIMAL:
        return float(res.x[-1]), _edge_forces(points, normals, mu, res.x[:n]), status, res.message
    margin = -np.inf if status == INFEASIBLE else np.nan
    return margin, np.full((m, 2), np.nan), status, res.message


def _restricted_lp(
    points: np.ndarray, normals: np.ndarray, mu: float, directions: np.ndarray
) -> tuple[float, np.ndarray, str, str]:
    """Hand margin by HiGHS (2D): variables lam (m) and t; returns margin, lam, status, msg."""
    m = points.shape[0]
    fr = contact_frames(points, normals)
    dn = np.sum(directions * fr.normals, axis=-1)
    dt = np.sum(directions * fr.tangents[:, 0, :], axis=-1)
    ad = np.einsum("mc,mc->m", fr.torque[:, 0, :], directions)
    a_eq = np.zeros((4, m + 1))
    a_eq[0, :m], a_eq[1, :m], a_eq[2, :m], a_eq[3, :m] = directions[:, 0], directions[:, 1], ad, dn
    b_eq = np.array([0.0, 0.0, 0.0, 1.0])
    eye = np.eye(m)
    rows = [
        np.hstack([-eye, np.ones((m, 1))]),  # t <= lam_i
        np.hstack([-eye * dn, np.ones((m, 1))]),  # t <= lam_i dn_i
        np.hstack([eye * (dt - mu * dn), np.full((m, 1), mu)]),  # +dt lam <= mu (dn lam - t)
        np.hstack([eye * (-dt - mu * dn), np.full((m, 1), mu)]),  # -dt lam <= mu (dn lam - t)
    ]
    a_ub = np.vstack(rows)
    res, status = _max_last_variable(a_ub, a_eq, b_eq)
    if status == OPTIMAL:
        return float(res.x[-1]), res.x[:m], status, res.message
    margin = -np.inf if status == INFEASIBLE else np.nan
    return margin, np.full(m, np.nan), status, res.message


def _vector_lp(points: np.ndarray, directions: np.ndarray) -> tuple[float, np.ndarray, str]:
    """Vector-closure LP: max s s.t. balance of lam_i d_i, sum lam = 1, lam_i >= s."""
    m, d = points.shape
    fr = contact_frames(points, directions)
    ad = np.einsum("mqc,mc->qm", fr.torque, directions)
    bal = np.vstack([directions.T, ad])
    a_eq = np.zeros((bal.shape[0] + 1, m + 1))
    a_eq[:-1, :m] = bal
    a_eq[-1, :m] = 1.0
    b_eq = np.zeros(bal.shape[0] + 1)
    b_eq[-1] = 1.0
    a_ub = np.hstack([-np.eye(m), np.ones((m, 1))])
    res, status = _max_last_variable(a_ub, a_eq, b_eq)
    if status == OPTIMAL:
        return float(res.x[-1]), res.x[:m], status
    return (-np.inf if status == INFEASIBLE else np.nan), np.full(m, np.nan), status


# --------------------------------------------------------------------------- closed form (2D)


@cache
def _vertex_tables(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Tables of the vertex enumeration for m contacts (2m edges).

    Returns the 3-subsets ``combos`` (C, 3) of the edges (the free ones; the others are
    tied), their complements ``rest`` (C, 2m - 3), the linear map ``to_null`` (C, 4C)
    from the C determinants ``det(w_a, w_b, w_c)`` (a < b < c) to the null vectors
    ``z`` (C, 4) of every choice, and the weights (4,) of the normalisation row.

    For free edges ``p < q < r`` and ``S`` the sum of the tied edges, the null vector of
    ``[w_p, w_q, w_r, S]`` is ``(-det(w_q, w_r, S), det(w_p, w_r, S), -det(w_p, w_q, S),
    det(w_p, w_q, w_r))`` (the Laplace expansion of a matrix with a repeated row), each
    ``det(., ., S)`` a signed sum of the tabulated determinants.
    """
    n = 2 * m
    combos = list(itertools.combinations(range(n), 3))
    position = {c: i for i, c in enumerate(combos)}
    rest = np.array([[j for j in range(n) if j not in c] for c in combos])
    to_null = np.zeros((len(combos), 4 * len(combos)))
    for i, (p, q, r) in enumerate(combos):
        for row, (a, b, sign) in enumerate(((q, r, -1.0), (p, r, 1.0), (p, q, -1.0))):
            for j in rest[i]:
                order = sorted((a, b, int(j)))
                perm = [order.index(x) for x in (a, b, int(j))]
                odd = sum(perm[u] > perm[v] for u in range(3) for v in range(u + 1, 3)) % 2
                to_null[position[tuple(order)], 4 * i + row] += sign * (-1.0 if odd else 1.0)
        to_null[i, 4 * i + 3] = 1.0
    weights = np.array([1.0, 1.0, 1.0, float(n - 3)])
    return np.array(combos), rest, to_null, weights


def _free_closed_form(points: np.ndarray, normals: np.ndarray, mu: float):
    """Vectorised vertex enumeration of the edge LP; returns margin (K,), b (K, 2m), ok (K,).

    Every choice whose normalisation is not singular gives a point of the affine set;
    the best is kept after checking its balance residual (a choice that fails is
    dropped and the next best taken), and ``ok`` is False where none passes.
    """
    k, m, _ = points.shape
    combos, rest, to_null, weights = _vertex_tables(m)
    n_choice = combos.shape[0]
    w = _edge_wrenches(points, normals, mu)  # (K, n, 3)
    a, b, c = w[:, combos[:, 0]], w[:, combos[:, 1]], w[:, combos[:, 2]]
    dets = np.einsum("kci,kci->kc", a, np.cross(b, c))  # (K, C)
    z = (dets @ to_null).reshape(k, n_choice, 4)
    denom = z @ weights
    valid = np.abs(denom) > 1e-12 * (np.abs(z) @ weights)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        y = z / denom[..., None]
        value = np.where(valid, np.min(y, axis=-1), -np.inf)
    total = w.sum(axis=1)
    wmax = np.max(np.linalg.norm(w, axis=-1), axis=-1)
    rows = np.arange(k)
    pending = rows
    best = np.zeros(k, dtype=np.int64)
    for _ in range(n_choice):
        pick = np.argmax(value[pending], axis=1)
        best[pending] = pick
        yb = y[pending, pick]
        free = w[pending[:, None], combos[pick]]  # (P, 3, 3)
        tied = total[pending] - free.sum(axis=1)
        with np.errstate(invalid="ignore", over="ignore"):
            resid = np.einsum("pj,pjc->pc", yb[:, :3], free) + yb[:, 3:4] * tied
            good = np.linalg.norm(resid, axis=-1) <= 1e-9 * (np.abs(yb) @ weights) * wmax[pending]
        bad = ~good & np.isfinite(value[pending, pick])
        if not bad.any():
            break
        value[pending[bad], pick[bad]] = -np.inf
        pending = pending[bad]
    margin = value[rows, best]
    ok = np.isfinite(margin)
    yb = np.where(ok[:, None], y[rows, best], 0.0)
    coeff = np.empty((k, 2 * m))
    coeff[rows[:, None], combos[best]] = yb[:, :3]
    coeff[rows[:, None], rest[best]] = yb[:, 3:4]
    return 2.0 * margin, coeff, ok


def _balanced_push(points: np.ndarray, dirs: np.ndarray):
    """Null vector of the 3 x 3 balance matrix of K planar 3-finger pushes.

    Rows are force x, force y and torque per unit push; the matrix has rank 2 when the
    three paths meet in one point (always, for the Barrett hand), and its null vector
    is the only balanced push up to scale. Returns ``z`` (K, 3), ``concurrent`` (K,) and
    ``rank1`` (K,) (a null space of dimension 2 or more: left to the LP).
    """
    fr = contact_frames(points, dirs)
    ad = np.einsum("kmc,kmc->km", fr.torque[..., 0, :], dirs)
    rows = np.stack([dirs[..., 0], dirs[..., 1], ad], axis=1)  # (K, 3 rows, 3 fingers)
    norms = np.linalg.norm(rows, axis=-1)
    norms[:, 2] = np.maximum(norms[:, 2], 1.0)  # torques are O(1) (arms scaled by L) or ~0
    concurrent = np.abs(np.linalg.det(rows)) <= 1e-9 * np.prod(norms, axis=-1)
    pairs = np.stack(
        [
            np.cross(rows[:, 0], rows[:, 1]),
            np.cross(rows[:, 0], rows[:, 2]),
            np.cross(rows[:, 1], rows[:, 2]),
        ],
        axis=1,
    )
    bounds = np.stack(
        [norms[:, 0] * norms[:, 1], norms[:, 0] * norms[:, 2], norms[:, 1] * norms[:, 2]], axis=1
    )
    size = np.linalg.norm(pairs, axis=-1)
    pick = np.argmax(size, axis=1)
    kk = np.arange(points.shape[0])
    rank1 = size[kk, pick] <= 1e-9 * bounds.max(axis=1)
    return pairs[kk, pick], concurrent, rank1


def _vector_closed_form(z: np.ndarray, concurrent: np.ndarray) -> np.ndarray:
    """Vector margin ``min lam`` with ``sum lam = 1`` from the balanced push ``z``."""
    zs = np.sum(z, axis=-1)
    ok = concurrent & (np.abs(zs) > 1e-12 * np.linalg.norm(z, axis=-1))
    with np.errstate(divide="ignore", invalid="ignore"):
        vec = np.min(z / zs[:, None], axis=-1)
    return np.where(ok, vec, -np.inf)


def _restricted_closed_form(points, normals, mu, dirs, balanced):
    """Hand margin and magnitudes of K planar 3-finger grasps in closed form.

    ``balanced`` is :func:`_balanced_push` of the grasps. Returns margin (K,), lam
    (K, 3) and a code (K,): 0 solved, 1 infeasible (paths not concurrent, or the
    balanced push has no normal component), 2 degenerate (left to the LP).
    """
    z, concurrent, rank1 = balanced
    fr = contact_frames(points, normals)
    dn = np.sum(dirs * fr.normals, axis=-1)
    dt = np.sum(dirs * fr.tangents[..., 0, :], axis=-1)
    zn = np.sum(z * dn, axis=-1)
    normalisable = np.abs(zn) > 1e-12 * np.linalg.norm(z, axis=-1)
    infeasible = ~concurrent | ~normalisable
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(infeasible[:, None], np.nan, z / zn[:, None])
        base = np.minimum(lam, lam * dn)
        if mu > 0.0:
            margin = np.min(np.minimum(base, lam * dn - np.abs(lam * dt) / mu), axis=-1)
        else:  # no friction: any tangential push component makes the program infeasible
            slip = np.abs(lam * dt) > 1e-12 * np.abs(lam).max(axis=-1, keepdims=True)
            infeasible |= np.any(slip, axis=-1)
            margin = np.min(base, axis=-1)
    margin = np.where(infeasible, -np.inf, margin)
    code = np.where(infeasible, 1, 0)
    code[concurrent & rank1] = 2
    return margin, lam, code


# --------------------------------------------------------------------------- entry points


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
        Clarabel settings for ``"socp"`` (e.g. ``{"max_iter": 1}``).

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
        (a ``ValueError``) for malformed input or an unknown method, or ``"lp"`` /
        ``"fast"`` on 3D contacts.
    """
    p, n, mu, dirs = check_contacts(points, normals, mu, directions)
    if method not in SINGLE_METHODS:
        raise ForceClosureError(f"method must be one of {SINGLE_METHODS}, received {method!r}")
    m, d = p.shape
    if method == "socp":
        data = _program_data(p[None], n[None], mu, None if dirs is None else dirs[None])
        problem = _program(data, 1, m, d, dirs is not None)
        status, raw, elapsed = solve_clarabel(problem, solver_options)
        solved = _extract(problem, status, 1, m, d, dirs is not None, data)
        return _single_result(p, n, mu, dirs, solved, status, elapsed, method, raw)
    batch = force_closure_batch(
        p[None], n[None], mu, directions=None if dirs is None else dirs[None], method=method
    )
    return dataclasses.replace(batch[0], solve_time=batch.solve_time, method=method)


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
        Grasps per block problem for ``"block"``.
    solver_options : dict, optional
        Clarabel settings for ``"block"`` and ``"dpp"``.

    Returns
    -------
    ForceClosureBatch

    Raises
    ------
    ForceClosureError
        Malformed input, unknown method, ``"fast"``/``"lp"`` in 3D, or ``"block"``
        with directions.
    """
    p_in = np.asarray(points, dtype=np.float64) if not isinstance(points, np.ndarray) else points
    if p_in.ndim == 3 and p_in.shape[0] == 0:
        return _empty_batch(p_in.shape, method, directions is not None)
    p, n, mu, dirs = check_contacts(points, normals, mu, directions, batch=True)
    if method not in BATCH_METHODS:
        raise ForceClosureError(f"method must be one of {BATCH_METHODS}, received {method!r}")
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
        margin, forces, lam, status = _batch_dpp(p, n, mu, dirs, solver_options)
    else:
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
    if method not in BATCH_METHODS:
        raise ForceClosureError(f"method must be one of {BATCH_METHODS}, received {method!r}")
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


def _batch_fast_free(p: np.ndarray, n: np.ndarray, mu: float):
    k, m, _ = p.shape
    margin, coeff, ok = _free_closed_form(p, n, mu)
    forces = _edge_forces(p, n, mu, coeff)
    status = np.full(k, OPTIMAL, dtype=object)
    bad = np.flatnonzero(~ok)
    for i in bad:
        margin[i], forces[i], status[i], _ = _free_lp(p[i], n[i], mu)
    return margin, forces, status, int(bad.size)


def _batch_fast_restricted(p, n, mu, dirs, balanced):
    k = p.shape[0]
    if balanced is None:  # not three planar contacts: per-grasp LP
        margin, forces, lam, status = _batch_lp(p, n, mu, dirs)
        return margin, forces, lam, status, k
    margin, lam, code = _restricted_closed_form(p, n, mu, dirs, balanced)
    status = np.where(code == 1, INFEASIBLE, OPTIMAL).astype(object)
    bad = np.flatnonzero(code == 2)
    for i in bad:
        margin[i], lam[i], status[i], _ = _restricted_lp(p[i], n[i], mu, dirs[i])
    return margin, np.nan_to_num(lam)[..., None] * dirs, lam, status, int(bad.size)


def _batch_vector_margin(p: np.ndarray, dirs: np.ndarray, balanced) -> np.ndarray:
    k = p.shape[0]
    if balanced is not None:
        z, concurrent, rank1 = balanced
        vec = _vector_closed_form(z, concurrent)
        for i in np.flatnonzero(concurrent & rank1):
            vec[i] = _vector_lp(p[i], dirs[i])[0]
        return vec
    return np.array([_vector_lp(p[i], dirs[i])[0] for i in range(k)])


def _batch_lp(p: np.ndarray, n: np.ndarray, mu: float, dirs: np.ndarray | None):
    k, m, d = p.shape
    margin = np.empty(k)
    forces = np.empty((k, m, d))
    lam = None if dirs is None else np.empty((k, m))
    status = np.empty(k, dtype=object)
    for i in range(k):
        if dirs is None:
            margin[i], forces[i], status[i], _ = _free_lp(p[i], n[i], mu)
        else:
            margin[i], lam[i], status[i], _ = _restricted_lp(p[i], n[i], mu, dirs[i])
            forces[i] = lam[i][:, None] * dirs[i]
    return margin, forces, lam, status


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


def bucket_size(count: int, limit: int) -> int:
    """Smallest power of two (at least 8) holding ``count``, capped at ``limit``.

    Parameters
    ----------
    count : int
        Items to fit (>= 1).
    limit : int
        Largest size.

    Returns
    -------
    int
        The size of the compiled block problem used for ``count`` items, so that a few
        compiled problems serve every batch size.
    """
    return int(min(limit, max(8, 1 << (int(count) - 1).bit_length())))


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
