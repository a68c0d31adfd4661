"""Jacobians of the feature points w.r.t. the finger travels: the paper's and a learnt one.

* :func:`dr_jacobian`: the diminishing-rigidity model (Berenson et al. 2013) the paper's
  controller uses, ``J_jf = exp(-k d_jf) u_f`` with ``d_jf`` the arc length from feature
  ``j`` to contact ``f`` on the current contour, ``u_f`` finger ``f``'s push direction;
* :func:`broyden_update`: the rank-one secant update of the adaptive controller (in the
  spirit of Navarro-Alarcon et al.'s model-free shape servoing), which corrects the
  model from each observed feature motion.

Rows ``2j`` and ``2j + 1`` of a Jacobian are the x and y motion of feature ``j`` per mm
of each finger's travel (the layout of
:func:`planner.convex.reshaping.diminishing_rigidity_jacobian`).
"""

from __future__ import annotations

import numpy as np

from planner.convex.reshaping import diminishing_rigidity_jacobian
from planner.geometry import nearest_on_contour

# Broyden gain of the adaptive controller: the fraction of the last secant mismatch
# folded into the model. 1 is the classical ("good") Broyden update, which trusts one
# noisy observation fully; 0.5 halves the tracking noise's effect on the model while
# still correcting a wrong model within a few steps.
DEFAULT_BROYDEN_GAIN = 0.5


def contacts_on_contour(contour: np.ndarray, fingertips: np.ndarray) -> np.ndarray:
    """Current contacts: the contour points nearest to the fingertip centres.

    Parameters
    ----------
    contour : ndarray, shape (N, 2)
        Observed contour, mm.
    fingertips : ndarray, shape (3, 2)
        Fingertip centres reported by the hand, mm.

    Returns
    -------
    ndarray, shape (3, 2)
        Contact points on the contour, mm.
    """
    return nearest_on_contour(np.asarray(fingertips, dtype=np.float64), contour)[1]


def dr_jacobian(
    features: np.ndarray, contacts: np.ndarray, push: np.ndarray, k: float
) -> np.ndarray:
    """Diminishing-rigidity Jacobian of the feature points.

    Parameters
    ----------
    features : ndarray, shape (M, 2)
        Feature points of the current contour, in order along it, mm; arc lengths are
        measured along the polygon they form.
    contacts : ndarray, shape (3, 2)
        Current contacts of F1, F2, F3, mm (:func:`contacts_on_contour`).
    push : ndarray, shape (3, 2)
        Unit push directions of the fingers.
    k : float
        Influence decay rate, 1/mm (:func:`planner.convex.reshaping.default_stiffness`, the
        convex ranking's ``k``).

    Returns
    -------
    ndarray, shape (2M, 3)
        ``exp(-k d_jf) u_f`` in rows ``2j`` (x) and ``2j + 1`` (y).
    """
    return diminishing_rigidity_jacobian(features, contacts, push, k)


def broyden_update(
    jacobian: np.ndarray,
    motion: np.ndarray,
    command: np.ndarray,
    gain: float = DEFAULT_BROYDEN_GAIN,
    observed: np.ndarray | None = None,
) -> np.ndarray:
    """Rank-one secant (Broyden) update of a Jacobian from one observed motion.

    ``J <- J + gain (dy - J dq) dq^T / (dq^T dq)``, applied to the rows of the observed
    features only (hidden features keep their rows: their "motion" is no measurement).
    After a gain-1 update the model reproduces the last observed motion exactly; the
    directions orthogonal to ``dq`` keep what the model knew.

    Parameters
    ----------
    jacobian : ndarray, shape (2M, 3)
        Current model.
    motion : ndarray, shape (M, 2)
        Observed feature motion ``dy`` over the step, mm.
    command : ndarray, shape (3,)
        Finger travel ``dq`` commanded over the step, mm (non-zero).
    gain : float
        In (0, 1].
    observed : ndarray of bool, shape (M,), optional
        Features that were seen before and after the step (all if None).

    Returns
    -------
    ndarray, shape (2M, 3)
        Updated copy.

    Raises
    ------
    ValueError
        For a gain outside (0, 1], a zero command or mismatched shapes.
    """
    if not (0.0 < gain <= 1.0):
        raise ValueError(f"the Broyden gain must lie in (0, 1], received {gain!r}")
    dq = np.asarray(command, dtype=np.float64)
    dy = np.asarray(motion, dtype=np.float64).reshape(-1)
    if dq.shape != (3,) or dy.shape != (jacobian.shape[0],):
        raise ValueError(
            f"command must be (3,) and motion (M, 2) for a ({jacobian.shape[0]}, 3) Jacobian, "
            f"received {dq.shape} and {np.shape(motion)}"
        )
    norm2 = float(dq @ dq)
    if not norm2 > 0.0:
        raise ValueError("the Broyden update needs a non-zero command")
    mismatch = dy - jacobian @ dq
    if observed is not None:
        mismatch = mismatch * np.repeat(np.asarray(observed, dtype=np.float64), 2)
    return jacobian + (gain / norm2) * np.outer(mismatch, dq)
