"""Approximate Barrett grasps from triples of regions (paper III-D, Algorithm 1, Fig. 8).

Every combination of three regions is tested for the Barrett constraint that F3 makes
the same angle ``phi`` with F1 and with F2, using the palm centre as an approximation of
the convergence point. :func:`algorithm1` is the paper's test on the regions' central
angles with the tolerance ``tau``; :func:`interval_triples` is the robust variant that
accepts a triple when some placement of the fingers inside the regions' angular
intervals satisfies the constraint.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from itertools import combinations

import numpy as np

from planner.geometry import wrap_angle

__all__ = [
    "TWO_PI",
    "Triples",
    "algorithm1",
    "all_triples",
    "angular_separation",
    "interval_triples",
    "literal_triples",
]


TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class Triples:
    """Region triples that pass the Barrett equal-angle test, with finger roles.

    Attributes
    ----------
    f1, f2, f3 : ndarray of int, shape (K,)
        Region holding F1 (at ``theta_c - phi``), F2 (``theta_c + phi``) and F3.
    theta_c : ndarray, shape (K,)
        Approximate F3 direction, rad.
    phi : ndarray, shape (K,)
        Approximate spread angle, rad.
    phi_max : ndarray, shape (K,)
        Largest spread angle the regions allow (equal to ``phi`` for Algorithm 1), rad.
    tested : int
        Number of candidates tested: region triples (literal rules), or region triples
        times their three role assignments (robust rules, :func:`interval_triples`), so
        that the accepted candidates never outnumber it.
    """

    f1: np.ndarray
    f2: np.ndarray
    f3: np.ndarray
    theta_c: np.ndarray
    phi: np.ndarray
    phi_max: np.ndarray
    tested: int

    def __len__(self) -> int:
        return int(self.f3.size)

    def subset(self, keep: np.ndarray) -> Triples:
        """The triples selected by a boolean mask or index array."""
        return Triples(
            f1=self.f1[keep],
            f2=self.f2[keep],
            f3=self.f3[keep],
            theta_c=self.theta_c[keep],
            phi=self.phi[keep],
            phi_max=self.phi_max[keep],
            tested=self.tested,
        )


def angular_separation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unsigned angle between directions, in [0, pi] (phi_ij of Algorithm 1)."""
    return np.abs(wrap_angle(np.asarray(a) - np.asarray(b)))


def algorithm1(
    theta: np.ndarray, tau: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Algorithm 1 of the paper, vectorised over K triples of angles.

    The three pairwise separations ``phi_12, phi_13, phi_23`` (folded to [0, 180] deg)
    are compared; the finger whose two separations are the most similar is the central
    finger F3 if the difference is below ``tau``, and ``phi`` is their mean. (The
    pseudo-code's inner loop also visits ``i = j``; only the three pairwise separations
    are meant.)

    Parameters
    ----------
    theta : ndarray, shape (K, 3)
        Candidate finger directions (central angles of three regions), rad.
    tau : float or ndarray, shape (K,)
        Tolerance on the equality of the internal angles, rad.

    Returns
    -------
    valid : ndarray of bool, shape (K,)
    central : ndarray of int, shape (K,)
        Column of ``theta`` holding F3 (meaningful where valid).
    theta_c : ndarray, shape (K,)
        F3 direction, rad.
    phi : ndarray, shape (K,)
        Spread angle, rad.
    """
    th = np.asarray(theta, dtype=np.float64).reshape(-1, 3)
    p12 = angular_separation(th[:, 0], th[:, 1])
    p13 = angular_separation(th[:, 0], th[:, 2])
    p23 = angular_separation(th[:, 1], th[:, 2])
    diffs = np.column_stack([np.abs(p12 - p13), np.abs(p12 - p23), np.abs(p13 - p23)])
    central = np.argmin(diffs, axis=1)
    best = diffs[np.arange(th.shape[0]), central]
    means = np.column_stack([(p12 + p13) / 2, (p12 + p23) / 2, (p13 + p23) / 2])
    phi = means[np.arange(th.shape[0]), central]
    theta_c = th[np.arange(th.shape[0]), central]
    valid = best < np.broadcast_to(np.asarray(tau, dtype=np.float64), best.shape)
    return valid, central, theta_c, phi


@cache
def all_triples(n: int) -> np.ndarray:
    """Every combination of three distinct region indices, shape (C(n, 3), 3), read-only."""
    out = np.array(list(combinations(range(n), 3)), dtype=np.int64).reshape(-1, 3)
    out.flags.writeable = False
    return out


def literal_triples(mid: np.ndarray, width: np.ndarray) -> Triples:
    """Algorithm 1 on the regions' central angles with tau = half the largest range.

    Parameters
    ----------
    mid : ndarray, shape (R,)
        Central polar angle of each region about the palm centre, rad.
    width : ndarray, shape (R,)
        Angular range of each region, rad.

    Returns
    -------
    Triples
        The triples Algorithm 1 accepts, F1 being the non-central region clockwise of F3.
    """
    combos = all_triples(mid.size)
    tested = int(combos.shape[0])
    if tested == 0:
        return _empty(0)
    tau = 0.5 * width[combos].max(axis=1)
    valid, central, theta_c, phi = algorithm1(mid[combos], tau)
    combos, central, theta_c, phi = combos[valid], central[valid], theta_c[valid], phi[valid]
    k = np.arange(combos.shape[0])
    f3 = combos[k, central]
    others = np.column_stack([combos[k, (central + 1) % 3], combos[k, (central + 2) % 3]])
    cw = wrap_angle(mid[others[:, 0]] - theta_c) < 0.0
    f1 = np.where(cw, others[:, 0], others[:, 1])
    f2 = np.where(cw, others[:, 1], others[:, 0])
    same_side = np.sign(wrap_angle(mid[f1] - theta_c)) == np.sign(wrap_angle(mid[f2] - theta_c))
    keep = ~same_side
    return Triples(
        f1=f1[keep],
        f2=f2[keep],
        f3=f3[keep],
        theta_c=theta_c[keep],
        phi=phi[keep],
        phi_max=phi[keep],
        tested=tested,
    )


def interval_triples(mid: np.ndarray, width: np.ndarray, slack: float = 0.0) -> Triples:
    """Robust Algorithm 1: fingers may sit anywhere in their regions' angular intervals.

    For F3 in region c and F1, F2 in regions l, r (clockwise and counter-clockwise of c),
    the offsets ``a`` of F1 and ``b`` of F2 from c's central angle range over their
    intervals and F3's offset ``s`` over ``[-w_c/2, w_c/2]``; the equal-angle constraint
    ``s - a = b - s`` is satisfiable iff ``[a_lo + b_lo, a_hi + b_hi]`` meets
    ``[-w_c - slack, w_c + slack]``. Every role assignment of every triple is tested.

    Parameters
    ----------
    mid, width : ndarray, shape (R,)
        Central angle and angular range of each region, rad.
    slack : float
        Extra tolerance on the constraint, rad.

    Returns
    -------
    Triples
        Accepted (triple, role) pairs; ``phi`` is the spread at the interval midpoints and
        ``phi_max`` the largest spread the intervals allow.
    """
    combos = all_triples(mid.size)
    if combos.shape[0] == 0:
        return _empty(0)
    roles = np.concatenate([np.roll(combos, -k, axis=1) for k in range(3)])
    c, o1, o2 = roles[:, 0], roles[:, 1], roles[:, 2]
    m1 = wrap_angle(mid[o1] - mid[c])
    m2 = wrap_angle(mid[o2] - mid[c])
    cw = m1 < 0.0
    f1 = np.where(cw, o1, o2)
    f2 = np.where(cw, o2, o1)
    a_mid = np.where(cw, m1, m2)
    b_mid = np.where(cw, m2, m1)
    opposite = (a_mid < 0.0) & (b_mid > 0.0)
    ha, hb, hc = 0.5 * width[f1], 0.5 * width[f2], 0.5 * width[c]
    lo = a_mid - ha + b_mid - hb
    hi = a_mid + ha + b_mid + hb
    feasible = opposite & (lo <= 2.0 * hc + slack) & (hi >= -2.0 * hc - slack)
    s = np.clip(0.5 * (a_mid + b_mid), -hc, hc)
    phi = 0.5 * (b_mid - a_mid)
    phi_max = 0.5 * ((b_mid + hb) - (a_mid - ha))
    keep = feasible
    return Triples(
        f1=f1[keep],
        f2=f2[keep],
        f3=c[keep],
        theta_c=np.mod(mid[c][keep] + s[keep], TWO_PI),
        phi=phi[keep],
        phi_max=np.minimum(phi_max[keep], np.pi),
        tested=int(roles.shape[0]),  # the candidates are (triple, roles) pairs
    )


def _empty(tested: int) -> Triples:
    z = np.empty(0, dtype=np.int64)
    f = np.empty(0)
    return Triples(f1=z, f2=z, f3=z, theta_c=f, phi=f, phi_max=f, tested=tested)
