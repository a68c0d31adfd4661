"""Frictional contact between boundary nodes and rigid round fingertips (penalty method).

Node-to-rigid-circle contact with a penalty on the normal gap and Coulomb friction by
return mapping (Wriggers, *Computational Contact Mechanics*, 2nd ed., 2006, sec. 5.2 and
6.3; Simo & Laursen 1992). For a boundary node at ``x`` and a fingertip of centre ``c``
and radius ``r``, with ``d = |x - c|``, normal ``n = (x - c) / d``, polar angle ``theta``
of ``x - c`` and tangent ``t = (-sin theta, cos theta)``:

* normal: the gap is ``g = d - r``; when ``g < 0`` the tip pushes the node out with
  ``f_n = k (r - d - s / 2)`` along ``n``, where the first ``s`` mm of penetration
  follow the quadratic ``k (r - d)^2 / (2 s)`` (a C1 penalty, so that Newton's method does
  not chatter on nodes that graze the tip's edge; ``s`` = 0.01 mm by default). A node
  whose gap is positive carries no force, so a contact opens as soon as its normal
  force would be tensile.
* tangential: each node in contact keeps an anchor angle ``psi`` on the tip (tips
  translate without turning, so the anchor is fixed in the tip's frame). The elastic
  tangential gap is the arc ``g_t = r (theta - psi)``, the trial force is
  ``-k_t g_t t``; while ``k_t |g_t| <= mu f_n`` the node sticks, otherwise it slips
  with ``-mu f_n sign(g_t) t`` and, once the increment has converged, the anchor is
  moved back onto the cone's edge (return mapping).
* a node that comes into contact during an increment is anchored where it first
  touches the tip.

The penalties are per node: ``k = penalty * l`` with ``l`` the node's share of boundary
length, so the contact pressure, not the nodal force, sets the penetration, and
refining the mesh does not stiffen the contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.geometry import wrap_angle

__all__ = ["ContactResult", "evaluate_contact"]


@dataclass(frozen=True)
class ContactResult:
    """Contact forces and their linearisation at one configuration.

    Attributes
    ----------
    force : ndarray, shape (b, 2)
        Force of the tips on each boundary node, N.
    stiffness : ndarray, shape (b, 2, 2)
        ``-d force / d x`` per node (the contact's share of the tangent), N/mm.
    active : ndarray of bool, shape (b, K)
        Node inside tip ``k``.
    slip : ndarray of bool, shape (b, K)
        Active and slipping.
    normal : ndarray, shape (b, K)
        Normal force magnitude, N (0 where inactive).
    tangential : ndarray, shape (b, K)
        Signed tangential force along ``t``, N.
    angle : ndarray, shape (b, K)
        Polar angle ``theta`` of each node about each tip, rad.
    gap_t : ndarray, shape (b, K)
        Trial tangential gap ``g_t``, mm (0 where inactive).
    """

    force: np.ndarray
    stiffness: np.ndarray
    active: np.ndarray
    slip: np.ndarray
    normal: np.ndarray
    tangential: np.ndarray
    angle: np.ndarray
    gap_t: np.ndarray


def evaluate_contact(
    x: np.ndarray,
    centres: np.ndarray,
    radius: float,
    anchors: np.ndarray,
    k_normal: np.ndarray,
    k_tangent: np.ndarray,
    mu: float,
    smoothing: float = 0.0,
) -> ContactResult:
    """Penalty contact forces of rigid round tips on boundary nodes, with friction.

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
        for a node that was not in contact, which is anchored where it is now.
    k_normal, k_tangent : ndarray, shape (b,)
        Normal and tangential penalty of each node, N/mm.
    mu : float
        Coulomb friction coefficient.
    smoothing : float
        Penetration, mm, over which the normal force grows quadratically before it
        becomes linear (a C1 penalty: Newton does not chatter on grazing nodes); 0 for
        the plain linear penalty.

    Returns
    -------
    ContactResult
        Forces, tangent, and the stick / slip state of every node-tip pair.
    """
    d = x[:, None, :] - centres[None, :, :]  # (b, K, 2)
    dist = np.hypot(d[..., 0], d[..., 1])
    active = dist < radius
    b, k = dist.shape
    force = np.zeros((b, 2))
    stiffness = np.zeros((b, 2, 2))
    normal = np.zeros((b, k))
    tangential = np.zeros((b, k))
    gap_t = np.zeros((b, k))
    slip = np.zeros((b, k), dtype=bool)
    theta = np.arctan2(d[..., 1], d[..., 0])
    if smoothing < 0.0:
        raise ValueError(f"smoothing must be >= 0 mm, received {smoothing}")
    if not active.any():
        return ContactResult(force, stiffness, active, slip, normal, tangential, theta, gap_t)
    i, j = np.nonzero(active)
    dd = dist[i, j]
    n = d[i, j] / dd[:, None]
    t = np.column_stack([-n[:, 1], n[:, 0]])
    kn, kt = k_normal[i], k_tangent[i]
    # normal force, C1-regularised over the first ``smoothing`` mm of penetration
    p = radius - dd
    soft = p < smoothing
    width = smoothing if smoothing > 0.0 else 1.0  # unused when nothing is soft
    fn = np.where(soft, 0.5 * kn * p * p / width, kn * (p - 0.5 * smoothing))
    kn = np.where(soft, kn * p / width, kn)  # d f_n / d p
    psi = anchors[i, j]
    psi = np.where(np.isnan(psi), theta[i, j], psi)  # touching now: anchored here
    gt = radius * wrap_angle(theta[i, j] - psi)
    trial = kt * gt
    cap = mu * fn
    sl = np.abs(trial) > cap
    s = np.sign(gt)
    ft = np.where(sl, -s * cap, -trial)
    f = fn[:, None] * n + ft[:, None] * t
    nn = n[:, :, None] * n[:, None, :]
    tt = t[:, :, None] * t[:, None, :]
    nt = n[:, :, None] * t[:, None, :]  # n t^T
    tn = t[:, :, None] * n[:, None, :]  # t n^T
    # d f / d x, normal part: -k n n^T + f_n / d t t^T
    df = -kn[:, None, None] * nn + (fn / dd)[:, None, None] * tt
    stick_part = -(kt * radius / dd)[:, None, None] * tt + (kt * gt / dd)[:, None, None] * nt
    slip_part = (s * mu * kn)[:, None, None] * tn + (s * mu * fn / dd)[:, None, None] * nt
    # the consistent slip tangent has no tangential stiffness; Newton uses the secant
    # stiffness of the return map (cap / |trial| of the stick one) in its place, which
    # keeps the step bounded along soft sliding modes (the residual stays exact)
    secant = np.where(sl, cap / np.where(sl, np.abs(trial), 1.0), 0.0)
    slip_part = slip_part - (secant * kt * radius / dd)[:, None, None] * tt
    df += np.where(sl[:, None, None], slip_part, stick_part)
    np.add.at(force, i, f)
    np.add.at(stiffness, i, -df)
    normal[i, j] = fn
    tangential[i, j] = ft
    gap_t[i, j] = gt
    slip[i, j] = sl
    return ContactResult(force, stiffness, active, slip, normal, tangential, theta, gap_t)
