"""Fingertip occlusion: which contour points the fingers hide, and what stands in for them.

Seen from above, the fingertips cover the object's boundary where they touch it, so the
tracked contour there follows the fingertip's edge, not the object's. The hand reports
where its fingertips are; every feature ray whose crossing lies within
``radius + margin`` of a fingertip centre is *hidden*. A hidden feature keeps its last
good estimate, with one correction the geometry allows: the object cannot lie under a
fingertip, so when the finger has advanced past the old estimate the feature is moved
back along its ray to where the ray enters the fingertip's disc.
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


def _disc_entry(
    centre: np.ndarray, rays: np.ndarray, fingertips: np.ndarray, radius: float
) -> np.ndarray:
    """Smallest distance along each ray at which it enters a fingertip disc (inf: none)."""
    rel = fingertips[None, :, :] - centre  # (1, F, 2)
    along = np.einsum("md,mfd->mf", rays, np.broadcast_to(rel, (rays.shape[0],) + rel.shape[1:]))
    d2 = np.sum(rel**2, axis=2) - along**2
    half = np.sqrt(np.clip(radius * radius - d2, 0.0, None))
    entry = np.where((d2 <= radius * radius) & (along + half > 0), along - half, np.inf)
    return np.clip(entry, 0.0, None).min(axis=1)


def mask_fingertips(
    points: np.ndarray,
    previous: np.ndarray | None,
    centre: Any,
    angles: np.ndarray,
    fingertips: np.ndarray,
    radius: float,
    margin: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Replace the hidden feature points by their last good estimate (see module doc).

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
        New points where visible; elsewhere the previous estimate, pulled back along its
        ray to the edge of a fingertip that now covers it.
    hidden : ndarray of bool, shape (M,)
        The features hidden in the new observation.
    """
    hidden = hidden_by_fingertips(points, fingertips, radius, margin)
    if previous is None or not hidden.any():
        return points.copy(), hidden
    c = np.asarray(centre, dtype=np.float64)
    rays = np.column_stack([np.cos(angles[hidden]), np.sin(angles[hidden])])
    r_prev = np.einsum("md,md->m", previous[hidden] - c, rays)
    tips = np.asarray(fingertips, dtype=np.float64).reshape(-1, 2)
    r = np.minimum(r_prev, _disc_entry(c, rays, tips, float(radius)))
    out = points.copy()
    out[hidden] = c + r[:, None] * rays
    return out, hidden
