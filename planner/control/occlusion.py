"""Fingertip occlusion: which contour points the fingers hide, and what stands in for them.

Seen from above, the fingertips cover the object's boundary where they touch it, so the
tracked contour there follows the fingertip's edge, not the object's. The hand reports
where its fingertips are; every feature ray whose crossing lies within
``radius + margin`` of a fingertip centre is *hidden*. A hidden feature's estimate
follows what the camera still shows along its ray, between two bounds:

* the object reaches at least as far as its tracked crossing (the pixels up to it are
  seen as object): when that lies beyond the last estimate (a finger moved back and the
  object followed it out), the estimate moves out to it, instead of keeping a dent that
  the image contradicts;
* the object cannot lie under a fingertip: when the finger has advanced past the
  estimate, the feature is moved back along its ray to where the ray enters the
  fingertip's disc; nor where the camera sees background: when the estimate lies
  beyond the hidden zone about the new crossing (the object shrank beside a finger),
  it is moved in to where the ray leaves that zone.

Between these bounds (the crossing short of the last estimate, in the fingertip's
blurred edge) the last good estimate is kept.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def hidden_by_fingertips(
    points: np.ndarray, fingertips: np.ndarray, radius: float, margin: float
) -> np.ndarray:
    """Points within ``radius + margin`` of any fingertip centre.

    Parameters
    ----------
    points : ndarray, shape (M, 2)
        Contour or feature points, mm.
    fingertips : ndarray, shape (F, 2)
        Fingertip centres, mm.
    radius : float
        Fingertip radius, mm.
    margin : float
        Extra clearance, mm (the blurred edge of the finger in the image).

    Returns
    -------
    ndarray of bool, shape (M,)
    """
    tips = np.asarray(fingertips, dtype=np.float64).reshape(-1, 2)
    d2 = np.sum((points[:, None, :] - tips[None, :, :]) ** 2, axis=2)
    return np.any(d2 <= (float(radius) + float(margin)) ** 2, axis=1)


def _disc_spans(
    centre: np.ndarray, rays: np.ndarray, fingertips: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Where each ray enters and leaves each disc of ``radius`` about a fingertip.

    Returns
    -------
    entry, exit : ndarray, shape (M, F)
        Distances along the rays, mm (``inf`` and ``-inf`` for a ray that misses the
        disc); the entry is 0 for a ray that starts inside it.
    """
    rel = fingertips[None, :, :] - centre  # (1, F, 2)
    along = np.einsum("md,mfd->mf", rays, np.broadcast_to(rel, (rays.shape[0],) + rel.shape[1:]))
    d2 = np.sum(rel**2, axis=2) - along**2
    half = np.sqrt(np.clip(radius * radius - d2, 0.0, None))
    hits = (d2 <= radius * radius) & (along + half > 0)
    entry = np.where(hits, np.clip(along - half, 0.0, None), np.inf)
    return entry, np.where(hits, along + half, -np.inf)


def mask_fingertips(
    points: np.ndarray,
    previous: np.ndarray | None,
    centre: Any,
    angles: np.ndarray,
    fingertips: np.ndarray,
    radius: float,
    margin: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Replace the hidden feature points by their estimate (see module doc).

    Parameters
    ----------
    points : ndarray, shape (M, 2)
        Feature points of the new observation (crossings of the rays at ``angles``), mm.
    previous : ndarray, shape (M, 2) or None
        The estimate of the previous observation; None on the first one, when the new
        points are kept as they are (nothing better is known).
    centre : array_like, shape (2,)
        Palm centre, the rays' origin, mm.
    angles : ndarray, shape (M,)
        Ray directions, rad.
    fingertips : ndarray, shape (F, 2)
        Fingertip centres, mm.
    radius : float
        Fingertip radius, mm.
    margin : float
        Extra clearance, mm.

    Returns
    -------
    estimate : ndarray, shape (M, 2)
        New points where visible; elsewhere the previous estimate held within what the
        camera shows along its ray: at distance
        ``min(max(r_prev, r_new), r_entry, r_exit)`` from the centre, with ``r_new`` the
        new crossing, ``r_entry`` where the ray enters a fingertip's disc and ``r_exit``
        where it leaves the hidden zone (``radius + margin``) about the new crossing.
    hidden : ndarray of bool, shape (M,)
        The features hidden in the new observation.
    """
    hidden = hidden_by_fingertips(points, fingertips, radius, margin)
    if previous is None or not hidden.any():
        return points.copy(), hidden
    c = np.asarray(centre, dtype=np.float64)
    rays = np.column_stack([np.cos(angles[hidden]), np.sin(angles[hidden])])
    r_prev = np.einsum("md,md->m", previous[hidden] - c, rays)
    r_new = np.einsum("md,md->m", points[hidden] - c, rays)  # the object is seen up to here
    tips = np.asarray(fingertips, dtype=np.float64).reshape(-1, 2)
    entry = _disc_spans(c, rays, tips, float(radius))[0].min(axis=1)
    zone = float(radius) + float(margin)
    covers = np.sum((points[hidden][:, None, :] - tips[None, :, :]) ** 2, axis=2) <= zone**2
    exit_ = np.where(covers, _disc_spans(c, rays, tips, zone)[1], -np.inf).max(axis=1)
    r = np.minimum(np.maximum(r_prev, r_new), np.minimum(entry, np.maximum(exit_, r_new)))
    out = points.copy()
    out[hidden] = c + r[:, None] * rays
    return out, hidden
