"""Stage 4 of the cascade: accurate grasps inside region triples (paper III-E, Fig. 11).

For a triple of regions holding F3, F1 and F2, every sampled F3 direction and F1 point
gives the exact spread ``phi`` and convergence point by eq. (4)-(8)
(:meth:`hand.BarrettHand.solve_spread`); F2's path from the convergence point must then
cross F2's region, where it gives F2's contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hand import BarrettHand
from planner.heuristic.algorithm1 import Triples
from planner.heuristic.ranking import friction_angles, interpolate_on_contour, separated
from planner.heuristic.regions import Regions
from planner.pipeline import within_reach
from planner.prepared import PreparedTask
from planner.types import GraspArrays

__all__ = [
    "F1_SAMPLES_PER_F3",
    "MAX_PAIRS",
    "NO_ACCURATE",
    "RegionSamples",
    "accurate_grasps",
    "triple_batches",
]

HALF_PI = 0.5 * np.pi
F1_SAMPLES_PER_F3 = 3
NO_ACCURATE = "no F3 direction and F1 point puts F2's path inside F2's region"
#: (F3, F1) candidate pairs, padded, that one :func:`accurate_grasps` call of
#: :func:`triple_batches` holds at most (some 100 MB of working arrays).
MAX_PAIRS = 1 << 20


def _padded(index_lists: list[np.ndarray]) -> np.ndarray:
    """Index lists as one (R, L) array padded with -1."""
    size = max((r.size for r in index_lists), default=0)
    out = np.full((len(index_lists), size), -1, dtype=np.int64)
    for i, r in enumerate(index_lists):
        out[i, : r.size] = r
    return out


def _sampled(full: np.ndarray, width: int, peak: np.ndarray) -> np.ndarray:
    """Each row of a padded index array sampled to ``width`` evenly spaced entries plus
    the entry where ``peak`` (a per-point score) is largest; shorter rows kept whole."""
    count = (full >= 0).sum(axis=1)
    if full.shape[1] <= width:
        return full
    even = np.rint(np.linspace(0.0, 1.0, width)[None, :] * (count[:, None] - 1)).astype(int)
    score = np.where(full >= 0, peak[np.maximum(full, 0)], -np.inf)
    cols = np.column_stack([even, np.argmax(score, axis=1)])
    rows = np.take_along_axis(full, cols, axis=1)
    short = count <= width
    rows[short] = -1
    rows[short, :width] = full[short, :width]
    return rows


@dataclass(frozen=True)
class RegionSamples:
    """Initial-contour points of every region as (R, L) index arrays padded with -1.

    Attributes
    ----------
    f3 : ndarray of int
        F3 candidates: ``samples`` evenly spaced points plus the region's point farthest
        from the target.
    f1 : ndarray of int
        F1 candidates: the same with ``F1_SAMPLES_PER_F3`` times as many points.
    full : ndarray of int
        Every point, in contour order (F2's polyline).
    """

    f3: np.ndarray
    f1: np.ndarray
    full: np.ndarray

    @classmethod
    def build(cls, prep: PreparedTask, regions: Regions, samples: int | None) -> RegionSamples:
        """Sample every region once for the accurate stage (every point if None)."""
        peak = prep.distance_initial
        full = _padded(regions.initial_idx)
        if samples is None:
            return cls(f3=full, f1=full, full=full)
        return cls(
            f3=_sampled(full, samples, peak),
            f1=_sampled(full, F1_SAMPLES_PER_F3 * samples, peak),
            full=full,
        )


def triple_batches(
    triples: Triples, samples: RegionSamples, most: int = MAX_PAIRS
) -> list[np.ndarray]:
    """Indices of consecutive triples, in batches of at most ``most`` (F3, F1) pairs.

    :func:`accurate_grasps` lays out every sampled F3 point against every sampled F1
    point of each triple, padded to the widest region, so its memory grows with
    ``len(triples) * width(f3) * width(f1)``; evaluating the batches one after the other
    bounds it (one triple per batch at least) and gives the same grasps in the same
    order.

    Parameters
    ----------
    triples : Triples
    samples : RegionSamples
    most : int
        Largest number of padded pairs per batch.

    Returns
    -------
    list of ndarray of int
        Consecutive index ranges covering ``range(len(triples))``.
    """
    per_triple = max(1, samples.f3.shape[1] * samples.f1.shape[1])
    step = max(1, int(most) // per_triple)
    order = np.arange(len(triples))
    return [order[lo : lo + step] for lo in range(0, len(triples), step)]


def accurate_grasps(
    prep: PreparedTask,
    regions: Regions,
    triples: Triples,
    hand: BarrettHand,
    samples: int | RegionSamples,
    *,
    contact_lines: bool = False,
) -> tuple[GraspArrays, np.ndarray]:
    """Stage 4: exact spread, convergence point and contacts inside each triple's regions.

    For each triple, every sampled initial point of F3's region gives ``theta_c`` (its
    polar angle about the palm centre; F3's contact is that point) and every point of
    F1's region lying clockwise of F3 gives ``phi`` and ``y(phi)`` by
    :meth:`hand.BarrettHand.solve_spread`. F2's direction ``theta_c + phi`` from the
    convergence point must lie inside the polar interval, about the convergence point,
    of F2's region; F2's contact is the outermost intersection of its path with that
    region. Grasps with ``phi < 90 deg`` fail vector closure and are dropped, and so are
    grasps with a contact beyond its finger's reach (:func:`planner.pipeline.within_reach`).

    Parameters
    ----------
    prep : PreparedTask
    regions : Regions
    triples : Triples
    hand : BarrettHand
    samples : int or RegionSamples
        F3 directions sampled evenly in F3's region, plus the region's point farthest
        from the target; F1's region is sampled the same way with
        ``F1_SAMPLES_PER_F3 * samples`` points (every point of a finger-width region).
        A :class:`RegionSamples` built once may be passed instead.
    contact_lines : bool
        False (the paper): normals and curvature from the best-fit line of each region.
        True: from the finger-width stretch centred on each contact, as the exhaustive
        baseline evaluates them.

    Returns
    -------
    arrays : GraspArrays
        With ``beta``, ``normals`` and total ``curvature`` from the chosen lines.
    curvature : ndarray, shape (K, 3)
        Curvature of each finger's line, mm.
    """
    if not isinstance(samples, RegionSamples):
        samples = RegionSamples.build(prep, regions, samples)
    tri, i3, i1 = _f3_f1_pairs(prep, triples, samples)
    theta_c = prep.theta_initial[i3]
    p1 = prep.initial[i1]
    phi, y = hand.solve_spread(theta_c, p1, prep.centre)
    ok = np.isfinite(phi) & (phi >= HALF_PI) & (phi < np.pi - 1e-9)
    tri, i3, i1, theta_c, phi, y, p1 = (a[ok] for a in (tri, i3, i1, theta_c, phi, y, p1))
    p3 = prep.initial[i3]
    conv = prep.centre + y[:, None] * prep.rays_initial[i3]
    sel, p2, edge2, t2 = _f2_contacts(
        prep, hand, triples.f2[tri], conv, theta_c + phi, p1, i3, samples
    )
    tri, i3, i1, theta_c, phi, conv, p3, p1 = (
        a[sel] for a in (tri, i3, i1, theta_c, phi, conv, p3, p1)
    )
    contacts = np.stack([p1, p2, p3], axis=1)
    reach = within_reach(contacts, prep.centre, hand, theta_c)
    tri, i3, i1, theta_c, phi, conv, contacts, p2, edge2, t2 = (
        a[reach] for a in (tri, i3, i1, theta_c, phi, conv, contacts, p2, edge2, t2)
    )
    regs = np.column_stack([triples.f1[tri], triples.f2[tri], triples.f3[tri]])
    if contact_lines:
        n = prep.initial.shape[0]
        vertex = np.column_stack([i1, np.where(t2 < 0.5, edge2, (edge2 + 1) % n), i3])
        normals = prep.lines_initial.normals[vertex]
        curvature = prep.lines_initial.curvature[vertex]
    else:
        normals = regions.normals[regs]
        curvature = regions.curvature[regs]
    dist = prep.distance_initial
    distance = dist[i1] + interpolate_on_contour(dist, edge2, t2) + dist[i3]
    centres = np.stack([regions.centre_points[regs[:, f]] for f in range(3)], axis=1)
    arrays = GraspArrays(
        theta_c=np.mod(theta_c, 2.0 * np.pi),
        phi=phi,
        convergence=conv,
        contacts=contacts,
        normals=normals,
        beta=friction_angles(contacts, normals, conv),
        distance=distance,
        curvature=curvature.sum(axis=1),
        centre_offset=np.linalg.norm(contacts - centres, axis=-1).mean(axis=1),
        regions=regs,
    )
    return arrays, curvature


def _f3_f1_pairs(
    prep: PreparedTask, triples: Triples, samples: RegionSamples
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every sampled (F3 point, F1 point) of each triple with F1 clockwise of F3's direction.

    Returns the triple, F3 and F1 indices (initial-contour points) of each pair.
    """
    sampled, dense = samples.f3, samples.f1
    k = len(triples)
    s3, s1 = sampled.shape[1], dense.shape[1]
    i3 = np.broadcast_to(sampled[triples.f3][:, :, None], (k, s3, s1))
    i1 = np.broadcast_to(dense[triples.f1][:, None, :], (k, s3, s1))
    tri = np.broadcast_to(np.arange(k)[:, None, None], (k, s3, s1))
    # F1 must lie clockwise of F3's direction (cross(e_c, p1 - centre) < 0).
    ray = prep.rays_initial
    rel = prep.initial - prep.centre
    cross = ray[i3, 0] * rel[i1, 1] - ray[i3, 1] * rel[i1, 0]
    ok = (i3 >= 0) & (i1 >= 0) & (cross < 0.0)
    return tri[ok], i3[ok], i1[ok]


def _f2_contacts(
    prep: PreparedTask,
    hand: BarrettHand,
    reg2: np.ndarray,
    conv: np.ndarray,
    ang2: np.ndarray,
    p1: np.ndarray,
    i3: np.ndarray,
    samples: RegionSamples,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """F2's contact where its path from the convergence point crosses F2's region.

    Returns the indices of the candidates kept (a hit, fingertips a finger width apart),
    and F2's contact, edge and edge parameter for each of them.
    """
    pts = prep.initial
    u2 = np.column_stack([np.cos(ang2), np.sin(ang2)])
    p2, edge2, t2 = _ray_polyline(conv, u2, pts, samples.full, reg2)
    sel = np.arange(p2.shape[0])
    hit = np.isfinite(p2[:, 0])
    if hit.any():
        # Two fingertips cannot touch the contour closer than a finger width apart.
        trio = np.stack([p1[hit], p2[hit], pts[i3[hit]]], axis=1)
        hit[np.flatnonzero(hit)[~separated(trio, hand.finger_width)]] = False
    return sel[hit], p2[hit], edge2[hit], t2[hit]


def _ray_polyline(
    origins: np.ndarray,
    directions: np.ndarray,
    pts: np.ndarray,
    rows: np.ndarray,
    which: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Crossing of each ray with its own open polyline ``pts[rows[which[k]]]``.

    ``rows`` holds one polyline of contour indices per row, padded with -1.

    The polyline runs counter-clockwise as seen from the ray's origin, so
    ``cross(u, p - origin)`` is <= 0 at its first point and > 0 at its last one when the
    ray passes through it; a crossing segment is found by bisection on that sign (the
    polyline's own order), and the crossing must lie in front of the origin.

    Returns the points (K, 2) (NaN on a miss), the contour edge index (K,) of the hit
    (edge i joins contour vertices i and i + 1) and the position on that edge (K,).
    """
    k = origins.shape[0]
    n = pts.shape[0]
    points = np.full((k, 2), np.nan)
    edge = np.zeros(k, dtype=np.int64)
    pos = np.zeros(k)
    if k == 0 or rows.shape[1] < 2:
        return points, edge, pos
    width = rows.shape[1]
    flat = rows.reshape(-1)
    base = which * width
    last = (rows >= 0).sum(axis=1)[which] - 1
    px, py = pts[:, 0], pts[:, 1]
    ox, oy = origins[:, 0], origins[:, 1]
    ux, uy = directions[:, 0], directions[:, 1]

    def cross(v, rows_k):
        return ux[rows_k] * (py[v] - oy[rows_k]) - uy[rows_k] * (px[v] - ox[rows_k])

    every = np.arange(k)
    first_v = flat[base]
    last_v = flat[base + np.maximum(last, 0)]
    found = np.flatnonzero(
        (last > 0) & (cross(first_v, every) <= 0.0) & (cross(last_v, every) > 0.0)
    )
    lo = np.zeros(found.size, dtype=np.int64)
    hi = last[found]
    fb = base[found]
    while True:
        open_ = hi - lo > 1
        if not open_.any():
            break
        mid = (lo + hi) // 2
        right = cross(flat[fb + mid], found) <= 0.0
        lo = np.where(open_ & right, mid, lo)
        hi = np.where(open_ & ~right, mid, hi)
    va, vb = flat[fb + lo], flat[fb + hi]
    c0, c1 = cross(va, found), cross(vb, found)
    s = c0 / (c0 - c1)
    hx = px[va] + s * (px[vb] - px[va])
    hy = py[va] + s * (py[vb] - py[va])
    ahead = (hx - ox[found]) * ux[found] + (hy - oy[found]) * uy[found] > 0.0
    hit = found[ahead]
    points[hit, 0] = hx[ahead]
    points[hit, 1] = hy[ahead]
    # Consecutive region points are consecutive contour vertices.
    edge[hit] = va[ahead] % n
    pos[hit] = s[ahead]
    return points, edge, pos
