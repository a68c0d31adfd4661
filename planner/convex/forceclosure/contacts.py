"""Contacts, statuses and result types of force closure; the grasp matrix and its rank."""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Mapping
from functools import cache
from typing import Any

import numpy as np

from hand.barrett import MU_MAX  # the one bound, shared with BarrettHand's friction_angle
from planner.validation import PlannerError, as_real_array, check_flags, check_positive

__all__ = [
    "BATCH_METHODS",
    "ContactFrames",
    "ForceClosureBatch",
    "ForceClosureError",
    "ForceClosureResult",
    "INACCURATE",
    "INFEASIBLE",
    "MARGIN_TOL",
    "MU_MAX",
    "OPTIMAL",
    "RANK_TOL",
    "SINGLE_METHODS",
    "SOLVER_ERROR",
    "STATUSES",
    "bucket_size",
    "characteristic_length",
    "check_contacts",
    "check_mu",
    "check_solver_options",
    "contact_frames",
    "friction_cone_angles",
    "full_rank",
    "grasp_matrix",
    "grasp_matrix_rank",
]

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


class ForceClosureError(PlannerError):
    """Malformed input to a force-closure function (a :class:`planner.PlannerError`, so a
    ``ValueError``)."""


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


def check_mu(mu: Any) -> float:
    """A friction coefficient in ``[0, MU_MAX]``.

    Parameters
    ----------
    mu : float
        The value received.

    Returns
    -------
    float

    Raises
    ------
    ForceClosureError
        When ``mu`` is not a number (booleans and strings included), not finite,
        negative or above :data:`MU_MAX`.
    """
    mu_f = check_positive("mu", mu, allow_zero=True, error=ForceClosureError)
    if mu_f > MU_MAX:
        raise ForceClosureError(
            f"mu must be a finite number >= 0 and <= {MU_MAX:g} (a cone half-angle below "
            f"90 deg), received {mu!r}"
        )
    return mu_f


@cache
def _clarabel_defaults() -> dict[str, Any]:
    """Clarabel's settings and their default values (``clarabel.DefaultSettings()``)."""
    import clarabel  # the solver cvxpy calls; imported only to list its settings

    defaults = clarabel.DefaultSettings()
    return {
        name: getattr(defaults, name)
        for name in dir(defaults)
        if not name.startswith("_") and not callable(getattr(defaults, name))
    }


def check_solver_options(
    solver_options: Any, *, error: type[PlannerError] = ForceClosureError
) -> dict[str, Any]:
    """Clarabel settings checked by name and type, or a one-line error naming the option.

    The names are those of ``clarabel.DefaultSettings()`` (``max_iter``,
    ``tol_gap_abs``, ``time_limit``, ...). A setting whose default is a boolean must be
    a boolean, an integer one a non-negative integer (booleans refused), a real one a
    non-negative number (``inf`` accepted, NaN refused), a text one a string.

    Parameters
    ----------
    solver_options : dict or None
        The settings received (None: Clarabel's defaults).
    error : type
        The :class:`planner.PlannerError` subclass to raise.

    Returns
    -------
    dict
        A copy of the settings (empty for None).

    Raises
    ------
    ForceClosureError
        (or ``error``) for a value that is not a dict, a name Clarabel does not know,
        or a value of the wrong type or sign.
    """
    if solver_options is None:
        return {}
    if not isinstance(solver_options, Mapping):
        raise error(
            "solver_options must be a dict of Clarabel settings (e.g. {'max_iter': 50}), "
            f"received {solver_options!r}"
        )
    defaults = _clarabel_defaults()
    out: dict[str, Any] = {}
    for key, value in solver_options.items():
        if key not in defaults:
            close = difflib.get_close_matches(str(key), list(defaults), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise error(f"solver_options: {key!r} is not a Clarabel setting{hint}")
        out[key] = _check_setting(key, value, defaults[key], error)
    return out


def _check_setting(key: str, value: Any, default: Any, error: type[PlannerError]) -> Any:
    """One Clarabel setting checked against the type of its default."""
    where = f"solver_options[{key!r}]"
    if isinstance(default, bool):
        check_flags(error=error, **{where: value})
        return bool(value)
    if isinstance(default, int):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise error(f"{where} must be an integer >= 0, received {value!r}")
        if value < 0 or value >= 2**32:
            raise error(f"{where} must be an integer in [0, 2**32), received {value!r}")
        return int(value)
    if isinstance(default, float):
        ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
            value, (bool, np.bool_)
        )
        if not ok or math.isnan(value) or value < 0:
            raise error(f"{where} must be a number >= 0, received {value!r}")
        return float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise error(f"{where} must be a string, received {value!r}")
        return value
    return value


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
            arr = as_real_array(name, value, copy=True)
        except ValueError as exc:
            raise ForceClosureError(f"{name} must be a real {layout} array: {exc}") from None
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
    mu_f = check_mu(mu)
    d = None
    if directions is not None:
        d = as_array(directions, "directions")
        if d.shape != p.shape:
            raise ForceClosureError(
                f"directions must have the shape of points {p.shape}, received {d.shape}"
            )
        d = unit(d, "directions")
    return p, unit(n, "normals"), mu_f, d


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
