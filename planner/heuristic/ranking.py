"""Ranking of stable grasps and assembly of the returned :class:`Grasp` objects (III-F).

Shared by the heuristic cascade and the exhaustive baseline so that both rank by the
same rule:

1. largest total initial-to-target distance at the three contacts, compared in steps of
   ``resolution`` mm (the contour sampling step by default), so that grasps whose totals
   differ by less than the sampling accuracy tie;
2. then the smallest mean friction angle ``beta`` over the initial and target contacts;
3. then the smallest total curvature;
4. then the smallest mean distance between each contact and its region's centre.

Before a grasp is returned its three finger paths are cast from the convergence point:
a finger closing along its path must meet the initial contour first at its contact
(within ``contact_tolerance``), or the grasp is dropped.
"""

from __future__ import annotations

import numpy as np

from hand import BarrettHand
from planner.geometry import cast_finger_paths, nearest_on_contour
from planner.prepared import PreparedTask
from planner.types import Grasp, GraspArrays

__all__ = [
    "DUPLICATE_MM",
    "NOT_HELD",
    "PATHS_BLOCKED",
    "NO_PUSH",
    "ONLY_PULLING",
    "PUSHES_BLOCKED",
    "build_in_order",
    "friction_angles",
    "held_by_hand",
    "interpolate_on_contour",
    "lexicographic_order",
    "on_input_contour",
    "pushes_target",
    "rank_and_build",
    "ranking_reason",
    "separated",
    "target_contacts",
    "target_on_input_contour",
    "unique_grasps",
]


DUPLICATE_MM = 0.01  # contacts closer than this make the same grasp
#: The ranking's reason when every grasp is dropped because a finger meets the contour early.
PATHS_BLOCKED = "every finger path meets the contour before its contact"
#: The reason when no candidate pushes where the target differs (:func:`pushes_target`).
NO_PUSH = (
    "every grasp left touches the object only where the target already matches it (each "
    "contact within one sampling step, {tolerance:.2f} mm, of the target): none pushes "
    "where the target differs"
)
#: Added to :data:`NO_PUSH` when every target point off the object lies outside it.
ONLY_PULLING = "; the target differs only outside the object, which asks for pulling"
#: The reason when the candidates that push (:func:`pushes_target`) are all blocked and
#: the others push nowhere the target differs.
PUSHES_BLOCKED = (
    "every grasp that pushes where the target differs has a finger path that meets the "
    "contour before its contact, and the others touch only where the target already "
    "matches the object"
)
#: The reason when no candidate passes :func:`held_by_hand`.
NOT_HELD = (
    "no grasp is held by the hand's own pushes (at phi = 90 deg F1 and F2 push head-on "
    "and nothing opposes F3)"
)


def separated(contacts: np.ndarray, gap: float) -> np.ndarray:
    """Whether the three contacts of each grasp are pairwise at least ``gap`` apart.

    Parameters
    ----------
    contacts : ndarray, shape (K, 3, 2)
        Contacts, mm.
    gap : float
        Smallest distance between two fingertips, mm (the finger width).

    Returns
    -------
    ndarray of bool, shape (K,)
    """
    d = contacts[:, [0, 0, 1], :] - contacts[:, [1, 2, 2], :]
    return np.all(np.einsum("kpd,kpd->kp", d, d) >= gap * gap, axis=1)


def friction_angles(
    contacts: np.ndarray, normals: np.ndarray, convergence: np.ndarray
) -> np.ndarray:
    """Angle between the applied force and the inward normal at each contact (Fig. 10).

    Parameters
    ----------
    contacts, normals : ndarray, shape (K, 3, 2)
        Contacts (mm) and inward unit normals.
    convergence : ndarray, shape (K, 2)
        Convergence points; each force points from its contact toward it.

    Returns
    -------
    ndarray, shape (K, 3)
        ``beta`` in [0, pi] rad.
    """
    force = convergence[:, None, :] - contacts
    norm = np.linalg.norm(force, axis=-1)
    cos = np.einsum("kfd,kfd->kf", force, normals) / np.where(norm > 0, norm, 1.0)
    return np.where(norm > 0, np.arccos(np.clip(cos, -1.0, 1.0)), np.pi)


def held_by_hand(arrays: GraspArrays, hand: BarrettHand) -> np.ndarray:
    """Which candidates the hand's own pushes hold: the force-closure rule of every planner.

    The one hand-holds test of the heuristic cascade, the exhaustive baseline and the
    convex planner (:func:`planner.convex.evaluate.hand_holds`): each finger pushes
    along its path toward the convergence point, and the pushes with friction
    ``hand.mu`` must reach force closure. ``phi >= 90 deg`` (vector closure) is only
    necessary: at ``phi = 90 deg`` F1 and F2 push head-on and nothing opposes F3.

    Parameters
    ----------
    arrays : GraspArrays
        K candidates (contacts, normals and convergence points are read).
    hand : BarrettHand
        Supplies the friction coefficient ``mu``.

    Returns
    -------
    ndarray of bool, shape (K,)
    """
    from planner.convex.evaluate import hand_holds  # planner.convex imports the cascade

    return hand_holds(arrays.contacts, arrays.normals, arrays.convergence, hand.mu)


def interpolate_on_contour(values: np.ndarray, edge: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Linear interpolation of per-vertex values at points on contour edges."""
    n = values.shape[0]
    return (1.0 - t) * values[edge % n] + t * values[(edge + 1) % n]


def target_contacts(
    prep: PreparedTask, arrays: GraspArrays, hand: BarrettHand
) -> tuple[np.ndarray, np.ndarray]:
    """Where the finger paths meet the target contour, and the friction angles there.

    Parameters
    ----------
    prep : PreparedTask
    arrays : GraspArrays
    hand : BarrettHand

    Returns
    -------
    points : ndarray, shape (K, 3, 2)
        Outermost intersection of each path with the target contour, NaN on a miss.
    beta : ndarray, shape (K, 3)
        Angle between the applied force and the target's finger-width best-fit normal.
    """
    k = len(arrays)
    paths = hand.finger_paths(arrays.theta_c, arrays.phi, prep.centre)
    pts, edge = cast_finger_paths(arrays.convergence, paths.directions, prep.target)
    hit = edge >= 0
    normals = prep.target_lines(np.where(hit, edge, 0)).normals.reshape(k, 3, 2)
    beta = friction_angles(np.where(hit[..., None], pts, 0.0), normals, arrays.convergence)
    return pts, np.where(hit, beta, np.nan)


def unique_grasps(arrays: GraspArrays) -> GraspArrays:
    """Drop repeated grasps: the same three contacts (to ``DUPLICATE_MM``) found again.

    Overlapping regions hold the same contour points, so one grasp can be reached through
    several region triples; of the copies the one whose contacts lie nearest to their
    regions' centres is kept.

    Parameters
    ----------
    arrays : GraspArrays

    Returns
    -------
    GraspArrays
        One candidate per distinct grasp, in the order of first appearance.
    """
    if len(arrays) < 2:
        return arrays
    keys = np.round(arrays.contacts.reshape(len(arrays), 6) / DUPLICATE_MM).astype(np.int64)
    order = np.argsort(arrays.centre_offset, kind="stable")
    rows = np.ascontiguousarray(keys[order]).view(np.dtype((np.void, 6 * 8))).ravel()
    _, first = np.unique(rows, return_index=True)
    return arrays.subset(np.sort(order[first]))


def lexicographic_order(
    prep: PreparedTask, arrays: GraspArrays, hand: BarrettHand, resolution: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Order candidates by the ranking rule of the module docstring (all of them).

    Parameters
    ----------
    prep : PreparedTask
    arrays : GraspArrays
    hand : BarrettHand
    resolution : float, optional
        Step in mm in which total distances are compared (contour spacing if None).

    Returns
    -------
    order : ndarray of int, shape (K,)
        Best first.
    target_points : ndarray, shape (K, 3, 2)
        Where the finger paths meet the target contour (NaN on a miss).
    target_beta : ndarray, shape (K, 3)
        Friction angles at those points.
    """
    res = prep.spacing_initial if resolution is None else float(resolution)
    level = np.floor(arrays.distance / res)
    tpts, tbeta = target_contacts(prep, arrays, hand)
    beta = np.concatenate([arrays.beta, tbeta], axis=1)
    counted = np.isfinite(beta).sum(axis=1)
    mean_beta = np.where(np.isfinite(beta), beta, 0.0).sum(axis=1) / np.maximum(counted, 1)
    order = np.lexsort((arrays.centre_offset, arrays.curvature, mean_beta, -level))
    return order, tpts, tbeta


def build_in_order(
    prep: PreparedTask,
    arrays: GraspArrays,
    hand: BarrettHand,
    order: np.ndarray,
    *,
    max_grasps: int,
    target: tuple[np.ndarray, np.ndarray] | None = None,
    score: np.ndarray | None = None,
    extras: dict[str, np.ndarray] | None = None,
    contact_tolerance: float = 0.25,
) -> tuple[list[Grasp], int]:
    """Grasps from candidates taken in a given order, dropping blocked finger paths.

    A finger closing along its path must meet the initial contour first at its contact
    (within ``contact_tolerance`` mm); candidates whose paths are blocked are dropped,
    and so are those that push nowhere the target differs (:func:`pushes_target`).
    Repeated grasps are expected to be removed beforehand (:func:`unique_grasps`).

    Parameters
    ----------
    prep : PreparedTask
    arrays : GraspArrays
    hand : BarrettHand
    order : ndarray of int
        Candidate indices, best first.
    max_grasps : int
        Grasps returned at most.
    target : tuple of ndarray, optional
        Target contacts (K, 3, 2) and their friction angles (K, 3), computed if None.
    score : ndarray, shape (K,), optional
        The method's score of each candidate (``distance`` if None).
    extras : dict of str to ndarray, optional
        Per-candidate values stored in each grasp's ``extras``.
    contact_tolerance : float
        Largest gap, mm, between a contact and the first hit of its finger path.

    Returns
    -------
    grasps : list of Grasp
    rejected : int
        Candidates examined and dropped because a path is blocked.
    """
    grasps: list[Grasp] = []
    rejected = 0
    order = np.asarray(order, dtype=np.int64)
    step = max_grasps + 2
    for lo in range(0, order.size, step):
        if len(grasps) >= max_grasps:
            break
        idx = order[lo : lo + step]
        sub = arrays.subset(idx)
        if target is None:
            tpts, tbeta = target_contacts(prep, sub, hand)
        else:
            tpts, tbeta = target[0][idx], target[1][idx]
        meet = _paths_meet_contacts(prep, sub, hand, contact_tolerance)
        ok = meet & pushes_target(prep, sub)
        exact = on_input_contour(prep, sub, hand)
        tpts = target_on_input_contour(prep, sub, hand, tpts)
        for j in np.flatnonzero(ok):
            if len(grasps) >= max_grasps:
                break
            i = int(idx[j])
            grasps.append(
                _grasp(
                    sub,
                    int(j),
                    exact[j],
                    tpts[j],
                    tbeta[j],
                    float(arrays.distance[i] if score is None else score[i]),
                    {name: v[i] for name, v in (extras or {}).items()},
                )
            )
        rejected += int((~meet).sum())
    return grasps, rejected


def pushes_target(prep: PreparedTask, arrays: GraspArrays) -> np.ndarray:
    """Which candidates push somewhere the target differs from the object.

    A candidate whose three contacts all lie within :attr:`PreparedTask.match_tolerance`
    (one sampling step) of the target contour pushes nowhere the target asks for motion:
    at the robust schedule's last threshold (0 mm) every target point off the object is
    a grasp region, and on dented targets about 45 % of the heuristic's and the convex
    planner's grasps there touched only where the target already matched while the dent
    went untouched. :func:`build_in_order` skips such candidates, as it skips blocked
    paths, so every planner returns up to ``max_grasps`` grasps that push.

    Parameters
    ----------
    prep : PreparedTask
    arrays : GraspArrays

    Returns
    -------
    ndarray of bool, shape (K,)
    """
    if len(arrays) == 0:
        return np.zeros(0, dtype=bool)
    gap = nearest_on_contour(arrays.contacts.reshape(-1, 2), prep.target)[0]
    return gap.reshape(len(arrays), 3).max(axis=1) > prep.match_tolerance


def ranking_reason(prep: PreparedTask, arrays: GraspArrays, otherwise: str = PATHS_BLOCKED) -> str:
    """Why :func:`build_in_order` built no grasp from the candidates ``arrays``.

    :data:`NO_PUSH` when none of them pushes where the target differs
    (:func:`pushes_target`; with :data:`ONLY_PULLING` when every target point off the
    object lies outside it); :data:`PUSHES_BLOCKED` when some do (their paths were then
    all blocked) and the others do not; ``otherwise`` (every path blocked) when all do.
    ``arrays`` must be the candidates :func:`build_in_order` was given.
    """
    push = pushes_target(prep, arrays)
    if push.size and not push.any():
        off = prep.distance_target > prep.match_tolerance
        pulling = bool(off.any() and prep.pull_target[off].all())
        return NO_PUSH.format(tolerance=prep.match_tolerance) + (ONLY_PULLING if pulling else "")
    if not push.all():
        return PUSHES_BLOCKED
    return otherwise


def rank_and_build(
    prep: PreparedTask,
    arrays: GraspArrays,
    hand: BarrettHand,
    *,
    max_grasps: int = 10,
    resolution: float | None = None,
    tier: int | None = None,
    contact_tolerance: float = 0.25,
) -> tuple[list[Grasp], int]:
    """Rank candidates by the rule of the module docstring and build the best grasps.

    Candidates are taken in tiers of decreasing total distance (``tier`` at a time, all
    ties of the last one included), so the target contacts of the tie-breaks are only
    computed where they can matter.

    Parameters
    ----------
    prep : PreparedTask
    arrays : GraspArrays
        Stable candidates.
    hand : BarrettHand
    max_grasps : int
        Number of grasps to return at most.
    resolution : float, optional
        Step in mm in which total distances are compared (contour spacing if None).
    tier : int, optional
        Candidates ranked in full at a time (``max_grasps`` if None).
    contact_tolerance : float
        Largest gap, mm, between a contact and the first hit of its finger path.

    Returns
    -------
    grasps : list of Grasp
        Best first.
    rejected : int
        Candidates dropped because a finger path meets the contour before its contact.
    """
    if len(arrays) == 0 or max_grasps < 1:
        return [], 0
    arrays = unique_grasps(arrays)
    res = prep.spacing_initial if resolution is None else float(resolution)
    tier = max_grasps if tier is None else int(tier)
    level = np.floor(arrays.distance / res)
    by_distance = np.argsort(-level, kind="stable")
    grasps: list[Grasp] = []
    rejected = 0
    pos = 0
    while pos < by_distance.size and len(grasps) < max_grasps:
        end = min(by_distance.size, pos + tier)
        last = level[by_distance[end - 1]]
        while end < by_distance.size and level[by_distance[end]] == last:
            end += 1
        chunk = by_distance[pos:end]
        pos = end
        sub = arrays.subset(chunk)
        order, tpts, tbeta = lexicographic_order(prep, sub, hand, res)
        more, dropped = build_in_order(
            prep,
            sub,
            hand,
            order,
            max_grasps=max_grasps - len(grasps),
            target=(tpts, tbeta),
            contact_tolerance=contact_tolerance,
        )
        grasps.extend(more)
        rejected += dropped
    return grasps, rejected


def on_input_contour(prep: PreparedTask, arrays: GraspArrays, hand: BarrettHand) -> np.ndarray:
    """The candidates' contacts moved onto the task's own (not resampled) initial contour.

    Candidates are found on the resampled contour, whose chords cut inside the input
    contour (by millimetres on a large object). Each contact is moved along its finger
    path to where that path meets the input contour (the push direction and so ``beta``
    are unchanged); where that hit is more than a sampling step away (a path grazing the
    contour), to the nearest point of the input contour instead.

    Parameters
    ----------
    prep : PreparedTask
    arrays : GraspArrays
    hand : BarrettHand

    Returns
    -------
    ndarray, shape (K, 3, 2)
        Contacts on ``prep.task.initial``, mm.
    """
    return _onto_input(prep, arrays, hand, arrays.contacts, prep.task.initial, prep.spacing_initial)


def target_on_input_contour(
    prep: PreparedTask, arrays: GraspArrays, hand: BarrettHand, points: np.ndarray
) -> np.ndarray:
    """Target contacts moved onto the task's own (not resampled) target contour.

    As :func:`on_input_contour` for the contacts: each point where a finger path meets
    the resampled target (:func:`target_contacts`) is moved along that path to where it
    meets ``prep.task.target``, or to the nearest point of it where that hit is more
    than a sampling step away. The ranking's target friction angles are those of the
    resampled target (the points move by a fraction of a sampling step).

    Parameters
    ----------
    prep : PreparedTask
    arrays : GraspArrays
    hand : BarrettHand
    points : ndarray, shape (K, 3, 2)
        Target contacts on the resampled target, NaN where a path misses it.

    Returns
    -------
    ndarray, shape (K, 3, 2)
        On ``prep.task.target``, mm; NaN where ``points`` is NaN.
    """
    return _onto_input(prep, arrays, hand, points, prep.task.target, prep.spacing_target)


def _onto_input(
    prep: PreparedTask,
    arrays: GraspArrays,
    hand: BarrettHand,
    points: np.ndarray,
    contour: np.ndarray,
    step: float,
) -> np.ndarray:
    """Points on a resampled contour moved along their finger paths onto ``contour``
    (to its nearest point where the path's hit is more than ``step`` mm away)."""
    paths = hand.finger_paths(arrays.theta_c, arrays.phi, prep.centre)
    hits = cast_finger_paths(arrays.convergence, paths.directions, contour)[0]
    known = np.all(np.isfinite(points), axis=-1)
    gap = np.linalg.norm(hits - np.where(known[..., None], points, 0.0), axis=-1)
    near = known & np.isfinite(gap) & (gap <= step)
    if np.all(near | ~known):
        return np.where(near[..., None], hits, np.nan)
    projected = np.full(points.shape, np.nan)
    far = known & ~near
    projected[far] = nearest_on_contour(points[far], contour)[1]
    return np.where(near[..., None], hits, projected)


def _paths_meet_contacts(
    prep: PreparedTask, arrays: GraspArrays, hand: BarrettHand, tol: float
) -> np.ndarray:
    paths = hand.finger_paths(arrays.theta_c, arrays.phi, prep.centre)
    hits = cast_finger_paths(arrays.convergence, paths.directions, prep.initial)[0]
    gap = np.linalg.norm(hits - arrays.contacts, axis=-1)
    return np.all(gap <= tol, axis=1)


def _grasp(
    arrays: GraspArrays,
    i: int,
    contacts: np.ndarray,
    tpts: np.ndarray,
    tbeta: np.ndarray,
    score: float,
    extras: dict,
) -> Grasp:
    return Grasp(
        contacts=contacts.copy(),
        target_contacts=tpts.copy(),
        normals=arrays.normals[i].copy(),
        theta_c=float(arrays.theta_c[i]),
        phi=float(arrays.phi[i]),
        convergence=arrays.convergence[i].copy(),
        beta=arrays.beta[i].copy(),
        distance=float(arrays.distance[i]),
        curvature=float(arrays.curvature[i]),
        beta_target=tbeta.copy(),
        centre_offset=float(arrays.centre_offset[i]),
        regions=tuple(int(r) for r in arrays.regions[i]),
        score=score,
        extras=extras,
    )
