"""Geometry of the Barrett BH8-262 hand seen normal to the palm (paper III-A1, III-E).

F3 is fixed and closes along a straight path of direction ``theta_c`` (the polar angle,
about the palm centre, of the side it comes from). F1 and F2 rotate about pivots placed
``pivot_offset`` = 25 mm on either side of the palm centre, on the line through the
centre perpendicular to F3's path. With the spread angle ``phi`` between F3 and each of
F1, F2 measured at the convergence point, the three paths meet on F3's path at
``y(phi) = 25 mm tan(phi - 90 deg)`` from the palm centre (eq. (2)). Seen from the
convergence point, F1 lies at the polar angle ``theta_c - phi``, F2 at ``theta_c + phi``
and F3 at ``theta_c``; each finger pushes toward the convergence point.

Angles are radians, lengths millimetres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["HALF_PI", "MU_MAX", "BarrettHand", "FingerPaths"]


HALF_PI = 0.5 * np.pi
#: Spreads within this of 0 or pi (rad) have parallel finger paths (no convergence point).
_PARALLEL = 1e-12

#: Largest friction coefficient ``tan(friction_angle)`` accepted (a cone half-angle of
#: 89.4 deg), by the hand and by the planner's force-closure programs
#: (:mod:`planner.convex.forceclosure`). Far above any real contact; beyond it the cone
#: programs are badly conditioned (at mu = 1e9 Clarabel reports "inaccurate" where the
#: LP and the closed form say feasible).
MU_MAX = 100.0


@dataclass(frozen=True)
class FingerPaths:
    """Straight finger paths of a Barrett grasp (broadcast over leading dimensions).

    Attributes
    ----------
    convergence : ndarray, shape (..., 2)
        Convergence point of the three paths, mm.
    directions : ndarray, shape (..., 3, 2)
        Unit vectors from the convergence point toward F1, F2, F3 (polar angles
        ``theta_c - phi``, ``theta_c + phi``, ``theta_c``).
    """

    convergence: np.ndarray
    directions: np.ndarray

    @property
    def push(self) -> np.ndarray:
        """Unit push directions (..., 3, 2): from each finger toward the convergence point."""
        return -self.directions


@dataclass(frozen=True)
class BarrettHand:
    """The BH8-262 Barrett hand, immutable.

    Parameters
    ----------
    pivot_offset : float
        Distance from the palm centre to the pivots of F1 and F2, mm (25 mm, paper III-A1).
    finger_width : float
        Width of a fingertip (distal link), mm; sets the size of grasp sub-regions.
    spread_min, spread_max : float
        Range of the spread angle ``phi`` in radians (0 to pi).
    friction_angle : float
        Half-angle ``alpha`` of the friction cone in radians (45 deg, paper III-E), in
        ``(0, atan(MU_MAX)]`` (at most 89.43 deg: :data:`MU_MAX`).
    stroke : float
        Largest push of a finger past its contact during shape control, mm.
    finger_length : float
        Length of a finger from its first flexion joint's base to the fingertip, mm:
        ``A1 + A2 + A3 = 50 + 70 + 50`` mm, the link lengths of the Denavit-Hartenberg
        table of the BH8-series manual (section 9.5, "Kinematics"), in which
        ``Aw = 25`` mm is the pivot offset of the paper. F3's base is the palm centre,
        F1's and F2's their pivots; see :attr:`reach`.
    """

    pivot_offset: float = 25.0
    finger_width: float = 23.0
    spread_min: float = 0.0
    spread_max: float = np.pi
    friction_angle: float = np.pi / 4.0
    stroke: float = 20.0
    finger_length: float = 170.0

    def __post_init__(self) -> None:
        for name in (
            "pivot_offset",
            "finger_width",
            "spread_min",
            "spread_max",
            "friction_angle",
            "stroke",
            "finger_length",
        ):
            value = getattr(self, name)
            if np.ndim(value) != 0:
                raise ValueError(f"{name} must be a real number, received {value!r}")
            _real_array(name, value, finite=False)
        if not (np.isfinite(self.pivot_offset) and self.pivot_offset >= 0.0):
            raise ValueError(f"pivot_offset must be >= 0 mm, received {self.pivot_offset}")
        if not (np.isfinite(self.finger_width) and self.finger_width > 0.0):
            raise ValueError(f"finger_width must be > 0 mm, received {self.finger_width}")
        if not (0.0 <= self.spread_min < self.spread_max <= np.pi):
            raise ValueError(
                "spread range must satisfy 0 <= spread_min < spread_max <= pi rad, received "
                f"[{self.spread_min}, {self.spread_max}]"
            )
        if not (0.0 < self.friction_angle < HALF_PI):
            raise ValueError(
                f"friction_angle must be in (0, pi/2) rad, received {self.friction_angle}"
            )
        if self.friction_angle > np.arctan(MU_MAX):
            raise ValueError(
                f"friction_angle must be at most atan(MU_MAX) = {np.arctan(MU_MAX):.6g} rad "
                f"({np.degrees(np.arctan(MU_MAX)):.2f} deg, friction coefficient "
                f"{MU_MAX:g}), received {self.friction_angle} rad (mu = "
                f"{np.tan(self.friction_angle):.4g})"
            )
        if not (np.isfinite(self.stroke) and self.stroke > 0.0):
            raise ValueError(f"stroke must be > 0 mm, received {self.stroke}")
        if not (np.isfinite(self.finger_length) and self.finger_length > 0.0):
            raise ValueError(f"finger_length must be > 0 mm, received {self.finger_length}")

    @property
    def reach(self) -> float:
        """Farthest a fingertip gets from the palm centre, mm (195 mm for the BH8-262).

        ``pivot_offset + finger_length``: F3's finger starts at the palm centre, F1's and
        F2's at their pivots, ``pivot_offset`` from it, and none is longer than
        ``finger_length``. No contact farther than this from the palm centre can be
        touched, whatever the spread and the finger joints; whether a finger reaches a
        contact in a given grasp is :meth:`finger_reaches` (from its own base).
        """
        return float(self.pivot_offset + self.finger_length)

    @property
    def mu(self) -> float:
        """Friction coefficient ``tan(alpha)`` (1 for alpha = 45 deg), at most :data:`MU_MAX`
        (``tan(atan(MU_MAX))`` rounds above it)."""
        return float(min(np.tan(self.friction_angle), MU_MAX))

    def convergence_offset(self, phi: float | np.ndarray) -> float | np.ndarray:
        """Offset ``y(phi) = pivot_offset tan(phi - pi/2)`` of the convergence point, eq. (2).

        Parameters
        ----------
        phi : float or ndarray
            Spread angle in radians.

        Returns
        -------
        float or ndarray
            Signed distance in mm from the palm centre to the convergence point along
            F3's direction: 0 at 90 deg, positive (toward F3) above, negative below;
            NaN where ``phi`` is NaN; ``+inf`` at ``phi = pi`` and ``-inf`` at
            ``phi = 0`` (to ``1e-12`` rad), where the three paths are parallel and never
            meet (``tan`` of the rounded ``pi/2`` would give +-4e17 mm).

        Raises
        ------
        ValueError
            When a ``phi`` lies outside ``[spread_min, spread_max]`` (see
            :meth:`check_spread`).
        """
        ph = self.check_spread(phi)
        out = self.pivot_offset * np.tan(ph - HALF_PI)
        out = np.where(ph >= np.pi - _PARALLEL, np.inf, out)
        out = np.where(ph <= _PARALLEL, -np.inf, out)
        return float(out) if np.ndim(out) == 0 else out

    def check_spread(self, phi: float | np.ndarray) -> np.ndarray:
        """Spread angles checked against the hand's range.

        A spread outside ``[spread_min, spread_max]`` is refused (eq. (2) would give the
        offset of another branch of ``tan``, e.g. -68.7 mm at 200 deg); NaN passes
        through, as :meth:`solve_spread` returns it for points the hand cannot reach.

        Parameters
        ----------
        phi : float or ndarray
            Spread angles, rad.

        Returns
        -------
        ndarray of float64

        Raises
        ------
        ValueError
            For a spread outside the range (to ``1e-12`` rad) or an infinite one, and for
            a value that is not a real number (a string, a boolean, a complex number).
        """
        ph = _real_array("phi", phi, finite=False)
        known = ph[~np.isnan(ph)]
        tol = 1e-12
        if known.size and (
            known.min() < self.spread_min - tol or known.max() > self.spread_max + tol
        ):
            raise ValueError(
                f"phi must lie in the hand's spread range [{self.spread_min:.6g}, "
                f"{self.spread_max:.6g}] rad, received values in [{known.min():.6g}, "
                f"{known.max():.6g}]"
            )
        return ph

    def pivots(self, theta_c: float | np.ndarray, centre=(0.0, 0.0)) -> np.ndarray:
        """Pivot points of F1 and F2.

        Parameters
        ----------
        theta_c : float or ndarray, shape (...)
            Direction of F3 in radians.
        centre : array_like, shape (2,)
            Palm centre, mm.

        Returns
        -------
        ndarray, shape (..., 2, 2)
            Rows F1 (at ``theta_c - pi/2`` from the centre) and F2 (``theta_c + pi/2``).

        Raises
        ------
        ValueError
            When ``theta_c`` is not finite real numbers, or ``centre`` not a finite pair.
        """
        th = _real_array("theta_c", theta_c)[..., None] + np.array([-HALF_PI, HALF_PI])
        c = _centre(centre)
        return c + self.pivot_offset * np.stack([np.cos(th), np.sin(th)], axis=-1)

    def finger_bases(self, theta_c: float | np.ndarray, centre=(0.0, 0.0)) -> np.ndarray:
        """Where each finger starts: F1's and F2's pivots, and the palm centre for F3.

        Parameters
        ----------
        theta_c : float or ndarray, shape (...)
            Direction of F3 in radians.
        centre : array_like, shape (2,)
            Palm centre, mm.

        Returns
        -------
        ndarray, shape (..., 3, 2)
            Rows F1, F2 (:meth:`pivots`) and F3 (the palm centre), mm.

        Raises
        ------
        ValueError
            When ``theta_c`` is not finite real numbers, or ``centre`` not a finite pair.
        """
        piv = self.pivots(theta_c, centre)
        f3 = np.broadcast_to(_centre(centre), piv.shape[:-2] + (1, 2))
        return np.concatenate([piv, f3], axis=-2)

    def finger_reaches(
        self, theta_c: float | np.ndarray, contacts: np.ndarray, centre=(0.0, 0.0)
    ) -> np.ndarray:
        """Whether each finger reaches its contact from its own base (:meth:`finger_bases`).

        A fingertip gets at most ``finger_length`` from where its finger starts: F3 from
        the palm centre, F1 and F2 from their pivots (which turn with ``theta_c``).
        :attr:`reach` is the bound of this over every ``theta_c``.

        Parameters
        ----------
        theta_c : float or ndarray, shape (...)
            F3 direction of each grasp, rad.
        contacts : ndarray, shape (..., 3, 2)
            Contacts of F1, F2, F3, mm (broadcast against ``theta_c``).
        centre : array_like, shape (2,)
            Palm centre, mm.

        Returns
        -------
        ndarray of bool, shape (..., 3)
            True where ``|contact - base| <= finger_length``.

        Raises
        ------
        ValueError
            When ``theta_c`` or ``contacts`` is not finite real numbers, ``contacts`` has
            no trailing (3, 2) axes, or the two do not broadcast.
        """
        c = _real_array("contacts", contacts)
        if c.shape[-2:] != (3, 2):
            raise ValueError(f"contacts must have shape (..., 3, 2), received {c.shape}")
        bases = self.finger_bases(theta_c, centre)
        try:
            gap = c - bases
        except ValueError:
            raise ValueError(
                f"theta_c of shape {np.shape(theta_c)} does not broadcast against contacts of "
                f"shape {c.shape}"
            ) from None
        return np.hypot(gap[..., 0], gap[..., 1]) <= self.finger_length

    def solve_spread(
        self, theta_c: float | np.ndarray, point: np.ndarray, centre=(0.0, 0.0)
    ) -> tuple[np.ndarray | float, np.ndarray | float]:
        """Spread angle and convergence offset from F3's direction and a target point, eq. (4)-(8).

        With the point at polar ``(r1, theta_1)`` about the palm centre and
        ``phi' = |theta_c - theta_1|``, eq. (7)-(8) give its distance ``d`` from F3's path
        and ``v1`` behind the pivot line; eq. (6) gives
        ``phi = 90 deg + arctan(v1 / (d - pivot_offset))`` and eq. (2) ``y(phi)``. The
        point may lie on F1's side (clockwise of ``theta_c``) or on F2's side.

        Parameters
        ----------
        theta_c : float or ndarray, shape (...)
            F3 contact direction, rad (polar angle about the palm centre).
        point : ndarray, shape (..., 2)
            Target contact point of F1 or F2, mm (broadcast against ``theta_c``).
        centre : array_like, shape (2,)
            Palm centre, mm.

        Returns
        -------
        phi : float or ndarray
            Spread angle at the convergence point, rad.
        y : float or ndarray
            Convergence offset ``y(phi)``, mm; the convergence point is
            ``centre + y (cos theta_c, sin theta_c)``.

        Notes
        -----
        Both outputs are NaN where no valid spread exists:

        * ``d <= pivot_offset``: the point lies between F3's path and the line parallel
          to it through the pivot; no line through the pivot reaches it at an angle in
          (0, 180) deg with the pivot between the point and F3's path (this includes
          points on F3's path itself);
        * ``phi`` outside ``[spread_min, spread_max]``.

        Raises
        ------
        ValueError
            When ``theta_c`` or ``point`` is not finite real numbers (strings, booleans,
            NaN and infinities refused), ``point`` has no last axis of 2, the two do not
            broadcast, or ``centre`` is not a finite pair.
        """
        th = _real_array("theta_c", theta_c)
        p = _real_array("point", point)
        if p.shape[-1:] != (2,):
            raise ValueError(f"point must have shape (..., 2), received {p.shape}")
        p = p - _centre(centre)
        try:
            np.broadcast_shapes(th.shape, p.shape[:-1])
        except ValueError:
            raise ValueError(
                f"theta_c of shape {th.shape} does not broadcast against points of shape {p.shape}"
            ) from None
        c, s = np.cos(th), np.sin(th)
        px, py = p[..., 0], p[..., 1]
        v1 = -(px * c + py * s)  # behind the pivot line, eq. (8)
        d = np.abs(c * py - s * px)  # distance from F3's path, eq. (7)
        lever = d - self.pivot_offset
        with np.errstate(divide="ignore", invalid="ignore"):
            phi = HALF_PI + np.arctan2(v1, lever)
            y = self.pivot_offset * v1 / lever
        bad = (lever <= 0.0) | (phi < self.spread_min) | (phi > self.spread_max)
        bad |= ~np.isfinite(phi)
        phi = np.where(bad, np.nan, phi)
        y = np.where(bad, np.nan, y)
        if phi.ndim == 0:
            return float(phi), float(y)
        return phi, y

    def solve_spread_numeric(
        self,
        theta_c: float | np.ndarray,
        point: np.ndarray,
        centre=(0.0, 0.0),
        *,
        pivot: tuple[float, float] | None = None,
        grid: int = 721,
        xtol: float = 1e-14,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Spread angle by root finding on the geometry of Fig. 11, for any pivot position.

        Independent of the closed form of eq. (6): in F3's frame (axis ``e_c`` along
        ``theta_c``, ``e_s`` toward the point's side) the finger path is the line through
        the pivot ``a e_s + b e_c`` whose direction makes the angle ``phi`` with ``e_c``.
        The root of ``cross(u(phi), point - pivot)`` with the point beyond the pivot
        (``u . (point - pivot) > 0``) is bracketed on a grid over the spread range and
        refined with Brent's method; the convergence offset is where that line meets
        F3's path, ``y = b - a cot(phi)`` (eq. (2) when ``b = 0``).

        Parameters
        ----------
        theta_c : float or ndarray, shape (K,)
            F3 direction, rad.
        point : ndarray, shape (K, 2) or (2,)
            Target contact point of F1 or F2, mm.
        centre : array_like, shape (2,)
            Palm centre, mm.
        pivot : tuple of float, optional
            ``(a, b)``: the pivot's distance from F3's path and its offset along
            ``theta_c``, mm; ``(pivot_offset, 0)``, the BH8-262, if None.
        grid : int
            Number of bracketing samples over the spread range (>= 2).
        xtol : float
            Absolute tolerance of Brent's method, rad (> 0).

        Returns
        -------
        phi, y : ndarray, shape (K,)
            Spread angle (rad) and convergence offset (mm); NaN where no root exists.

        Raises
        ------
        ValueError
            As :meth:`solve_spread`: ``theta_c`` or ``point`` not finite real numbers
            (strings, booleans, NaN and infinities refused), shapes other than (K,) and
            (K, 2) (or a scalar and one point) or that do not broadcast, ``centre`` or
            ``pivot`` not a finite pair; and a ``grid`` that is not an integer >= 2, an
            ``xtol`` that is not a number > 0.
        """
        if pivot is None:
            a, b = self.pivot_offset, 0.0
        else:
            piv = _real_array("pivot", pivot)
            if piv.shape != (2,):
                raise ValueError(f"pivot must be an (a, b) pair in mm, received {pivot!r}")
            a, b = float(piv[0]), float(piv[1])
        if isinstance(grid, (bool, np.bool_)) or not isinstance(grid, (int, np.integer)):
            raise ValueError(f"grid must be an integer >= 2, received {grid!r}")
        if grid < 2:
            raise ValueError(f"grid must be an integer >= 2, received {grid!r}")
        tol = _real_array("xtol", xtol)
        if tol.ndim != 0 or not tol > 0.0:
            raise ValueError(f"xtol must be a number > 0 rad, received {xtol!r}")
        th = _real_array("theta_c", theta_c)
        p = _real_array("point", point)
        if p.shape[-1:] != (2,) or p.ndim > 2 or th.ndim > 1:
            raise ValueError(
                f"theta_c must have shape (K,) or () and point (K, 2) or (2,), received "
                f"{th.shape} and {p.shape}"
            )
        pts = p.reshape(-1, 2) - _centre(centre)
        th = np.atleast_1d(th)
        try:
            th, px = np.broadcast_arrays(th, pts[:, 0])
        except ValueError:
            raise ValueError(
                f"theta_c of shape {th.shape} does not broadcast against points of shape {p.shape}"
            ) from None
        _, py = np.broadcast_arrays(th, pts[:, 1])
        samples = np.linspace(
            max(self.spread_min, 1e-9), min(self.spread_max, np.pi - 1e-9), int(grid)
        )
        phis = np.full(th.shape, np.nan)
        ys = np.full(th.shape, np.nan)
        from scipy.optimize import brentq  # only this cross-check needs scipy's root finder

        for k in range(th.size):
            c, s = np.cos(th[k]), np.sin(th[k])
            axial = c * px[k] + s * py[k]
            lateral = abs(c * py[k] - s * px[k])
            qa, qs = axial - b, lateral - a  # point minus pivot, in (e_c, e_s)

            def cross(phi, qa=qa, qs=qs):
                return np.cos(phi) * qs - np.sin(phi) * qa

            vals = cross(samples)
            sign = np.sign(vals)
            for i in np.flatnonzero(sign[:-1] * sign[1:] <= 0):
                lo, hi = samples[i], samples[i + 1]
                root = (
                    lo
                    if vals[i] == 0
                    else hi
                    if vals[i + 1] == 0
                    else brentq(cross, lo, hi, xtol=float(tol))
                )
                if np.cos(root) * qa + np.sin(root) * qs > 0.0:
                    phis[k] = root
                    ys[k] = b - a / np.tan(root)
                    break
        return phis, ys

    def finger_paths(
        self, theta_c: float | np.ndarray, phi: float | np.ndarray, centre=(0.0, 0.0)
    ) -> FingerPaths:
        """Convergence point and the three finger directions of a grasp.

        Parameters
        ----------
        theta_c : float or ndarray, shape (...)
            F3 direction, rad.
        phi : float or ndarray, shape (...)
            Spread angle, rad.
        centre : array_like, shape (2,)
            Palm centre, mm.

        Returns
        -------
        FingerPaths
            ``convergence`` (..., 2) and ``directions`` (..., 3, 2): unit vectors from the
            convergence point toward F1 (``theta_c - phi``), F2 (``theta_c + phi``) and
            F3 (``theta_c``); ``push`` gives the opposite vectors. The convergence point
            is NaN at ``phi = 0`` or ``pi``, where the paths are parallel
            (:meth:`convergence_offset` is infinite).

        Raises
        ------
        ValueError
            When a ``phi`` lies outside the hand's spread range (:meth:`check_spread`),
            or ``theta_c`` or ``phi`` is not finite real numbers (a NaN spread has no
            paths), or the two do not broadcast.
        """
        th = _real_array("theta_c", theta_c)
        ph = _real_array("phi", self.check_spread(phi))  # the range first, then NaN
        try:
            th, ph = np.broadcast_arrays(th, ph)
        except ValueError:
            raise ValueError(
                f"theta_c of shape {th.shape} does not broadcast against phi of shape {ph.shape}"
            ) from None
        y = np.asarray(self.convergence_offset(ph))
        c = _centre(centre)
        meet = np.isfinite(y)
        along = np.where(meet, y, 0.0)[..., None] * np.stack([np.cos(th), np.sin(th)], axis=-1)
        conv = np.where(meet[..., None], c + along, np.nan)
        ang = np.stack([th - ph, th + ph, th], axis=-1)
        dirs = np.stack([np.cos(ang), np.sin(ang)], axis=-1)
        return FingerPaths(convergence=conv, directions=dirs)


def _real_array(name: str, value: object, *, finite: bool = True) -> np.ndarray:
    """``value`` as a float64 array of real numbers, or a one-line ``ValueError``.

    ``np.asarray(value, dtype=float)`` would take ``"1"`` and ``True`` for 1.0; strings,
    booleans, complex numbers and other non-numbers are refused here, and, with
    ``finite``, NaN and infinities. (The hand sits below the planner, so it does not
    import :mod:`planner.validation`, whose ``check_array`` does the same for arrays.)

    Parameters
    ----------
    name : str
        Name of the argument, for the message.
    value : float or array_like
        The value received.
    finite : bool
        Whether every entry must be finite.

    Returns
    -------
    ndarray of float64
    """
    try:
        arr = np.asarray(value)
        if arr.dtype.kind == "O" and not any(  # numbers of mixed Python types, or not numbers
            isinstance(v, (bool, np.bool_, str, bytes, complex)) or v is None for v in arr.flat
        ):
            arr = arr.astype(np.float64)
    except (TypeError, ValueError):  # ragged nested sequences, objects that are not numbers
        raise ValueError(f"{name} must be real numbers, received {value!r}") from None
    shown = repr(value) if arr.ndim == 0 else f"an array of {arr.dtype} {arr.shape}"
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be real numbers, received {shown}")
    arr = arr.astype(np.float64, copy=False)
    if finite and not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise ValueError(
            f"{name} must be finite, received {value!r}"
            if arr.ndim == 0
            else f"{name} must be finite, received {bad} NaN or infinite of {arr.size} values"
        )
    return arr


def _centre(centre: object) -> np.ndarray:
    """The palm centre as a finite (2,) array of mm."""
    try:
        c = np.asarray(centre, dtype=np.float64)
    except (TypeError, ValueError):
        c = np.full(0, np.nan)
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise ValueError(f"centre must be a finite (x, y) pair in mm, received {centre!r}")
    return c
