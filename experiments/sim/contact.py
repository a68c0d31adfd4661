"""Frictional contact between boundary nodes and rigid round fingertips.

Node-to-rigid-circle contact with a penalty on the normal gap and Coulomb friction by
return mapping, solved with an active set (Wriggers, *Computational Contact Mechanics*,
2nd ed., 2006, sec. 5.2, 6.3 and 10.3; Simo & Laursen 1992). For a boundary node at
``x`` and a fingertip of centre ``c`` and radius ``r``, with ``d = |x - c|``, normal
``n = (x - c) / d``, polar angle ``theta`` of ``x - c`` and tangent
``t = (-sin theta, cos theta)``:

* normal: the gap is ``g = d - r``; a node in the active set is pushed out with
  ``f_n = k (r - d)`` along ``n``. The active set is updated only between converged
  Newton solves (see :mod:`experiments.sim.solver`): a pair whose normal force is
  tensile leaves it (the contact opens), a node that penetrates a tip joins it.
* tangential: each node in contact keeps an anchor angle ``psi`` on the tip (tips
  translate without turning, so the anchor is fixed in the tip's frame). The elastic
  tangential gap is the arc ``g_t = r (theta - psi)`` and the trial force
  ``-k_t g_t t``. A sticking pair carries the trial force; a slipping pair carries
  ``-mu f_n s t`` on the cone's edge, ``s`` its slip direction. Stick / slip is also
  part of the active set: a sticking pair whose trial force leaves the cone slips, a
  slipping pair whose trial force falls back inside the cone (or reverses) sticks.
  After each converged increment the anchors of slipping pairs are moved back onto
  the cone's edge (the return map), so sliding accumulates.
* a node that comes into contact is anchored where it first touches the tip.

The penalties are per node: ``k = penalty * l`` with ``l`` the node's share of boundary
length, so the contact pressure, not the nodal force, sets the penetration, and
refining the mesh does not stiffen the contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.geometry import wrap_angle

__all__ = ["ContactResult", "evaluate_contact", "tip_resultants"]


@dataclass(frozen=True)
class ContactResult:
    """Contact forces and their linearisation at one configuration and active set.

    Attributes
    ----------
    force : ndarray, shape (b, 2)
        Force of the tips on each boundary node, N.
    stiffness : ndarray, shape (b, 2, 2)
        ``-d force / d x`` per node (the contact's share of the tangent), N/mm.
    active : ndarray of bool, shape (b, K)
        Pairs in the active set.
    slip : ndarray of bool, shape (b, K)
        Active pairs that slip.
    direction : ndarray, shape (b, K)
        Slip direction ``s`` (+1 or -1) of slipping pairs, 0 elsewhere.
    normal : ndarray, shape (b, K)
        Normal force, N (0 where inactive; negative means tensile).
    tangential : ndarray, shape (b, K)
        Signed tangential force along ``t``, N.
    angle : ndarray, shape (b, K)
        Polar angle ``theta`` of each node about each tip, rad.
    gap : ndarray, shape (b, K)
        Normal gap ``d - r``, mm (negative: penetration).
    gap_t : ndarray, shape (b, K)
        Tangential gap ``g_t`` from the anchor, mm (0 where inactive).
    """

    force: np.ndarray
    stiffness: np.ndarray
    active: np.ndarray
    slip: np.ndarray
    direction: np.ndarray
    normal: np.ndarray
    tangential: np.ndarray
    angle: np.ndarray
    gap: np.ndarray
    gap_t: np.ndarray


def evaluate_contact(
    x: np.ndarray,
    centres: np.ndarray,
    radius: float,
    anchors: np.ndarray,
    k_normal: np.ndarray,
    k_tangent: np.ndarray,
    mu: float,
    active: np.ndarray,
    slip: np.ndarray,
    direction: np.ndarray,
) -> ContactResult:
    """Penalty contact forces of rigid round tips on boundary nodes for a given active set.

    Parameters
    ----------
    x : ndarray, shape (b, 2)
        Current boundary node positions, mm.
    centres : ndarray, shape (K, 2)
        Fingertip centres, mm.
    radius : float
        Fingertip radius, mm.
    anchors : ndarray, shape (b, K)
        Anchor angle ``psi`` of each node on each tip, rad (the stick reference); NaN
        where no anchor is set, which anchors the node where it is now.
    k_normal, k_tangent : ndarray, shape (b,)
        Normal and tangential penalty of each node, N/mm.
    mu : float
        Coulomb friction coefficient.
    active, slip : ndarray of bool, shape (b, K)
        The active set: pairs in contact, and which of them slip.
    direction : ndarray, shape (b, K)
        Slip direction (+1 / -1) of the slipping pairs.

    Returns
    -------
    ContactResult
        Forces and the consistent tangent for that active set.
    """
    d = x[:, None, :] - centres[None, :, :]  # (b, K, 2)
    dist = np.hypot(d[..., 0], d[..., 1])
    theta = np.arctan2(d[..., 1], d[..., 0])
    b, k = dist.shape
    force = np.zeros((b, 2))
    stiffness = np.zeros((b, 2, 2))
    normal = np.zeros((b, k))
    tangential = np.zeros((b, k))
    gap_t = np.zeros((b, k))
    slip = slip & active
    direction = np.where(slip, direction, 0.0)
    i, j = np.nonzero(active)
    if i.size:
        dd = dist[i, j]
        n = d[i, j] / dd[:, None]
        t = np.column_stack([-n[:, 1], n[:, 0]])
        kn, kt = k_normal[i], k_tangent[i]
        fn = kn * (radius - dd)
        psi = anchors[i, j]
        psi = np.where(np.isnan(psi), theta[i, j], psi)
        gt = radius * wrap_angle(theta[i, j] - psi)
        sl = slip[i, j]
        s = direction[i, j]
        ft = np.where(sl, -s * mu * fn, -kt * gt)
        f = fn[:, None] * n + ft[:, None] * t
        nn = n[:, :, None] * n[:, None, :]
        tt = t[:, :, None] * t[:, None, :]
        nt = n[:, :, None] * t[:, None, :]  # n t^T
        tn = t[:, :, None] * n[:, None, :]  # t n^T
        # d f / d x: normal part -k n n^T + f_n / d t t^T (dn/dx = t t^T / d)
        df = -kn[:, None, None] * nn + (fn / dd)[:, None, None] * tt
        # stick: f_t = -k_t r (theta - psi) t, d theta / dx = t^T / d, dt/dx = -n t^T / d
        stick_part = -(kt * radius / dd)[:, None, None] * tt + (kt * gt / dd)[:, None, None] * nt
        # slip: f_t = -s mu f_n t
        slip_part = (s * mu * kn)[:, None, None] * tn + (s * mu * fn / dd)[:, None, None] * nt
        df += np.where(sl[:, None, None], slip_part, stick_part)
        np.add.at(force, i, f)
        np.add.at(stiffness, i, -df)
        normal[i, j] = fn
        tangential[i, j] = ft
        gap_t[i, j] = gt
    return ContactResult(
        force, stiffness, active, slip, direction, normal, tangential, theta, dist - radius, gap_t
    )


def tip_resultants(con: ContactResult) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Each tip's resultant force on the sponge, split into normal and tangential parts.

    Parameters
    ----------
    con : ContactResult
        A converged contact state.

    Returns
    -------
    normal : ndarray, shape (K,)
        Component along the force-weighted mean contact normal, N (0 when open).
    tangential : ndarray, shape (K,)
        Signed component along the tangent of that normal, N.
    status : tuple of str
        ``"open"`` (no node in contact), ``"slip"`` (every node in contact slides) or
        ``"stick"``, per tip.
    """
    theta = con.angle
    n = np.stack([np.cos(theta), np.sin(theta)], axis=-1)  # (b, K, 2)
    t = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
    resultant = (con.normal[..., None] * n + con.tangential[..., None] * t).sum(axis=0)
    mean_n = (con.normal[..., None] * n).sum(axis=0)
    norm = np.linalg.norm(mean_n, axis=1)
    closed = con.active.any(axis=0) & (norm > 0.0)
    nbar = np.where(closed[:, None], mean_n / np.where(norm > 0.0, norm, 1.0)[:, None], 0.0)
    tbar = np.column_stack([-nbar[:, 1], nbar[:, 0]])
    normal = np.einsum("kd,kd->k", resultant, nbar)
    tangential = np.einsum("kd,kd->k", resultant, tbar)
    status = tuple(
        "open" if not closed[k] else ("slip" if np.all(con.slip[con.active[:, k], k]) else "stick")
        for k in range(theta.shape[1])
    )
    return normal, tangential, status
