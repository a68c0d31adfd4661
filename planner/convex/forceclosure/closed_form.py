"""The 2D closed form of the force-closure margin (Cramer's rule on the cone edges), vectorised
over K grasps; degenerate grasps fall back to the LP."""

from __future__ import annotations

import itertools
from functools import cache

import numpy as np

from planner.convex.forceclosure.contacts import INFEASIBLE, OPTIMAL, contact_frames
from planner.convex.forceclosure.lp import (
    _batch_lp,
    _edge_forces,
    _edge_wrenches,
    _free_lp,
    _restricted_lp,
    _vector_lp,
)

__all__ = []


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
