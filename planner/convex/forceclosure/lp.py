"""Force closure of planar grasps as linear programs on the friction-cone edges (HiGHS)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from planner.convex.forceclosure.contacts import (
    INACCURATE,
    INFEASIBLE,
    OPTIMAL,
    SOLVER_ERROR,
    contact_frames,
)

__all__ = []


_HIGHS_STATUS = {0: OPTIMAL, 1: INACCURATE, 2: INFEASIBLE, 3: SOLVER_ERROR, 4: SOLVER_ERROR}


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
