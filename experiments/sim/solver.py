"""Quasi-static equilibrium of the sponge under the fingertips: Newton with load increments.

Unknowns are the nodal displacements ``u`` (2n,, interleaved). The residual is::

    R(u) = f_int(u) + K_s u - f_contact(u)

with the neo-Hookean internal forces (:mod:`experiments.sim.material`), the palm's
weak distributed support ``K_s`` (a lumped spring per node, proportional to the node's
area, anchored at the reference position; its total stiffness is ``support`` times the
sponge's in-plane stiffness ``E * thickness``) and the fingertips' penalty contact
(:mod:`experiments.sim.contact`; the penalty is also proportional to ``E * thickness``
unless given, see :attr:`SolverOptions.penalty`, so the equilibrium shape under a
squeeze does not depend on the foam's stiffness or thickness). The load is the
fingertip travel: a commanded move is split into increments of at most
``max_increment`` mm of travel of any finger.

Each increment is solved by an active-set strategy: with the contact set and the stick
/ slip states frozen the problem is smooth, and full Newton (the consistent,
non-symmetric tangent, factorised by SuperLU, with a line search that moves the nodes
in contact along their tips' circles, takes the full step when it lowers the residual
norm, else the length where the slope ``du . R`` has risen to half its start, else
backtracks the norm, and refuses inverted elements) converges quadratically; then the
set is checked against the converged state (tensile pairs open, penetrating nodes
join, sticking pairs outside the cone slip, slipping pairs back inside it stick) with
a tolerance of ``contact_tol`` N and a stick / slip hysteresis of ``cone_tol`` of the
cone, and Newton resumes until the set no longer changes. After four updates only the
worst violation is corrected at a time, and when a set comes back (a cycle) both
tolerances are doubled for the rest of the increment, at most three times; a set that
still cycles is settled by the visited state of least violation if that is below
``cycle_tol`` N (see :class:`SolverOptions`).
An increment that does not converge is halved and retried, down to ``min_increment``.
Where the set still does not settle there, no equilibrium lies near the last one (a
pair needs more friction than its cone holds, and slipping it moves against its own
slip): the sponge slides to one farther away, which a pseudo-time relaxation follows
(viscous steps, the set re-solved and the anchors return mapped at each) until the
undamped problem is in equilibrium with a settled set (:meth:`SpongeSolver._relax`;
counted in the log's ``relaxations``, how far it slid in its ``slides``); so does a
Newton solve that stalls there on a nearly singular tangent (logged with its cause,
and a slide only where a boundary node moved farther than the tips beyond the
boundary's rigid motion: :attr:`Slide.slid`). A
negative tangent along the Newton step (the sponge giving way, Hill's condition) is
reported as before.

What does not change is built once: the mesh geometry and shape-function gradients,
the sparsity pattern with its scatter map, the support, the contact penalties. The
LU factorisation of the tangent is reused as the preconditioner of GMRES while it
solves the new tangent in few iterations, and refreshed when it does not.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as sla

from experiments.sim.contact import ContactResult, evaluate_contact
from experiments.sim.material import Foam, P1Kernel
from experiments.sim.mesh import SpongeMesh
from planner.geometry import wrap_angle
from planner.validation import check_count

__all__ = [
    "CAUSES",
    "PENALTY_PER_STIFFNESS",
    "IncrementLog",
    "SimulationError",
    "Slide",
    "SolverOptions",
    "SpongeSolver",
    "nonrigid_moves",
]


#: Default normal contact penalty per unit of the sponge's in-plane stiffness
#: ``E * thickness``, 1/mm (:meth:`SolverOptions.normal_penalty`): a contact line load of
#: ``E * thickness`` N/mm penetrates ``1 / 50 = 0.02`` mm. Chosen as 1000 E of the default
#: foam (50 N/mm^2), the value the workcell's figures were made with.
PENALTY_PER_STIFFNESS = 50.0


class SimulationError(RuntimeError):
    """The solver could not reach equilibrium even at its smallest increment."""


class _GivingWay(SimulationError):
    """The tangent is negative along the Newton step: the state is unstable (Hill)."""


class _Cycling(SimulationError):
    """The active set did not settle: it cycles (no equilibrium near the last one)."""


@dataclass(frozen=True)
class SolverOptions:
    """Numerical parameters of the workcell's solver.

    Parameters
    ----------
    penalty : float, optional
        Normal contact penalty per unit boundary length, N/mm^2. None (the default):
        :data:`PENALTY_PER_STIFFNESS` (50 /mm) times the sponge's in-plane stiffness
        ``E * thickness`` (N/mm), i.e. a contact line load of ``E * thickness``
        penetrates 0.02 mm (see :meth:`normal_penalty`). The sponge's forces scale with
        ``E * thickness`` too, so the penetration relative to the squeeze does not depend
        on the foam: 50 N/mm^2 for the default foam (E = 0.05 MPa, 20 mm thick), where a
        1 N/mm line load penetrates 0.02 mm. A value given is used as it is, whatever the
        foam.
    max_penetration : float
        Deepest penetration of a boundary node into a fingertip that the workcell's
        states are trusted to, mm (0.1 mm: a tenth of a Kinect pixel at 600 mm and a fifth
        of the shape controller's 0.5 mm tolerance; the default penalty keeps it below
        0.03 mm over the 20 mm stroke on the canonical tasks, whatever the foam). A
        deeper one, possible with a soft explicit ``penalty`` or a load concentrated on
        a few nodes, is reported in :attr:`SimState.warning
        <experiments.sim.workcell.SimState.warning>`.
    tangential : float
        Tangential penalty relative to the normal one (0.1): the elastic slip before a
        node slides is ``mu f_n / k_t``, a few hundredths of a millimetre.
    support : float
        Total stiffness of the palm's support relative to the sponge's
        ``E * thickness`` (1e-3).
    max_increment : float
        Largest fingertip travel per increment, mm.
    min_increment : float
        Smallest increment the step cutting may reach, mm.
    max_newton : int
        Newton iterations per active set before the increment is cut.
    max_updates : int
        Active-set updates per increment before it is cut.
    max_relax : int
        Pseudo-time steps of the relaxation that follows a slide when the active set
        does not settle at ``min_increment`` (see :meth:`SpongeSolver._relax`), 60.
    force_tol : float
        Convergence tolerance on the largest residual force component, N.
    contact_tol : float
        Force by which a pair may violate its active-set state before the set is
        updated, N (a tensile force below it does not open a contact, a penetration
        whose penalty force is below it does not close one).
    cone_tol : float
        Hysteresis of the stick / slip switch, relative to the cone's capacity
        ``mu f_n`` (0.01): a sticking pair slips when its tangential force exceeds
        ``(1 + cone_tol) mu f_n``, a slipping one sticks when the stick force falls
        below ``(1 - cone_tol) mu f_n``.
    cycle_tol : float
        When the active set still cycles with the widest hysteresis (a node grazing a
        tip's edge that no state satisfies exactly), the visited state with the least
        violation is accepted if that violation is below this force, N (0.05 N, about
        0.5 % of a finger's force at 10 mm of squeeze); the largest accepted violation
        is kept in the solver's log.
    """

    penalty: float | None = None
    max_penetration: float = 0.1
    tangential: float = 0.1
    support: float = 1e-3
    max_increment: float = 1.0
    min_increment: float = 1.0 / 16.0
    max_newton: int = 15
    max_updates: int = 12
    max_relax: int = 60
    force_tol: float = 1e-6
    contact_tol: float = 1e-4
    cone_tol: float = 0.01
    cycle_tol: float = 0.05

    def __post_init__(self) -> None:
        names = (
            *(("penalty",) if self.penalty is not None else ()),
            "max_penetration",
            "tangential",
            "support",
            "max_increment",
            "min_increment",
            "force_tol",
            "contact_tol",
            "cone_tol",
            "cycle_tol",
        )
        for name in names:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive, received {value}")
        if self.min_increment > self.max_increment:
            raise ValueError(
                f"min_increment {self.min_increment} exceeds max_increment {self.max_increment}"
            )
        for name in ("max_newton", "max_updates", "max_relax"):
            # a ValueError naming the option; the count is stored as a Python int (a
            # numpy uint8 255 would overflow to 0 in ``max_newton + 1``)
            object.__setattr__(self, name, check_count(name, getattr(self, name), 2))

    def normal_penalty(self, foam: Foam) -> float:
        """The normal contact penalty in use for ``foam``, N/mm^2.

        Parameters
        ----------
        foam : Foam
            The sponge's material and thickness.

        Returns
        -------
        float
            :attr:`penalty` when given, else ``PENALTY_PER_STIFFNESS * E * thickness``
            (exactly 50 N/mm^2 for the default foam).
        """
        if self.penalty is not None:
            return float(self.penalty)
        return PENALTY_PER_STIFFNESS * (foam.young * foam.thickness)


#: Why :meth:`SpongeSolver._relax` ran (:attr:`Slide.cause`), in words.
CAUSES = {
    "cycling": "no equilibrium near the last one",
    "stalled": "Newton stalled on a nearly singular tangent",
}


def nonrigid_moves(points: np.ndarray, change: np.ndarray) -> np.ndarray:
    """How far each point moves beyond the best-fit rigid motion of them all, mm.

    The rigid motion (a rotation about the centroid and a translation) that carries
    ``points`` closest to ``points + change`` in the least-squares sense is removed
    (the 2-D Procrustes / Kabsch fit); what is left of each point's move is its
    non-rigid part. A body that turns and translates moves its points farther than
    the load that turns it (the nodes far from the pivot), yet none of them beyond the
    rigid motion.

    Parameters
    ----------
    points : ndarray, shape (n, 2)
        The points before the move, mm.
    change : ndarray, shape (n, 2)
        Their moves, mm.

    Returns
    -------
    ndarray, shape (n,)
        Length of each point's move less the fitted rigid motion's, mm (zeros for fewer
        than two points).

    Raises
    ------
    ValueError
        When the arrays are not both (n, 2) with finite entries.
    """
    p = np.asarray(points, dtype=np.float64)
    d = np.asarray(change, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or d.shape != p.shape:
        raise ValueError(f"points and change must both be (n, 2), received {p.shape} and {d.shape}")
    if not (np.isfinite(p).all() and np.isfinite(d).all()):
        raise ValueError("points and change must be finite")
    if p.shape[0] < 2:
        return np.zeros(p.shape[0])
    q = p + d
    a, b = p - p.mean(axis=0), q - q.mean(axis=0)
    # the rotation angle maximising sum b_i . R a_i (2-D Kabsch: a closed form)
    angle = math.atan2(float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])), float(np.sum(a * b)))
    c, s = math.cos(angle), math.sin(angle)
    fitted = a @ np.array([[c, s], [-s, c]])
    return np.linalg.norm(b - fitted, axis=1)


def _length(name: str, value) -> float:
    """``value`` as a finite float >= 0, else a ValueError naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
        raise ValueError(f"{name} must be a finite non-negative number, received {value!r}")
    number = float(value)
    if not (math.isfinite(number) and number >= 0.0):
        raise ValueError(f"{name} must be a finite non-negative number, received {value!r}")
    return number


@dataclass(frozen=True)
class Slide:
    """How far the sponge moved in one relaxed increment (see :meth:`SpongeSolver._relax`).

    Every relaxed increment is logged; it is a slide (:attr:`slid`) only when a boundary
    node moved farther than the tips did over the increment beyond the best-fit rigid
    motion of the boundary (``shift``, :func:`nonrigid_moves`). A quasi-static
    increment deforms the sponge by no more than the tips' travel that loads it (its
    nodes may move farther when it turns: nodes far from the pivot, but rigidly), so
    a relaxation that lands near the last equilibrium (Newton stalled on a nearly
    singular tangent where an equilibrium is near: the same state as plain Newton's,
    within its tolerance) is no slide, while one that follows the sponge to an
    equilibrium farther away (a corner rolling off a tip: millimetres in an increment
    of 1/16 mm) is.

    Attributes
    ----------
    move : int
        The call of :meth:`SpongeSolver.advance` it happened in, counting from 1 (every
        call counts, a zero move too: the workcell's hand moves, in order).
    increment : int
        The increment's index in the log (``IncrementLog.iterations``), from 0.
    distance : float
        Largest change of a node's displacement over the increment, mm.
    shift : float
        Largest change of a boundary node's displacement over the increment beyond
        the best-fit rigid motion of the boundary nodes, mm (:func:`nonrigid_moves`).
    node : int
        The mesh node (a boundary node) that moved ``shift``.
    mean : float
        Mean change of the nodes' displacements over the increment, mm.
    tips : float
        Largest travel of a fingertip over the increment, mm.
    cause : str
        Why the increment was relaxed: "cycling" (the active set cycled at the
        smallest increment: no equilibrium near the last one) or "stalled" (Newton or
        its line search failed there without a negative tangent: a nearly singular
        one).

    Raises
    ------
    ValueError
        When ``move`` is not a positive integer, ``increment`` or ``node`` not a
        non-negative one, ``distance``, ``shift``, ``mean`` or ``tips`` not a finite
        non-negative number, or ``cause`` not one of :data:`CAUSES`.
    """

    move: int
    increment: int
    distance: float
    shift: float
    node: int
    mean: float
    tips: float
    cause: str

    def __post_init__(self) -> None:
        for name, least in (("move", 1), ("increment", 0), ("node", 0)):
            object.__setattr__(self, name, check_count(name, getattr(self, name), least))
        for name in ("distance", "shift", "mean", "tips"):
            object.__setattr__(self, name, _length(name, getattr(self, name)))
        if not isinstance(self.cause, str) or self.cause not in CAUSES:
            raise ValueError(f"cause must be one of {sorted(CAUSES)}, received {self.cause!r}")

    @property
    def slid(self) -> bool:
        """Whether the sponge slid: a boundary node moved farther than the tips beyond
        the boundary's rigid motion (``shift > tips``)."""
        return self.shift > self.tips


@dataclass
class IncrementLog:
    """Statistics of the solver: increments, Newton iterations, cuts, LU reuse, seconds.

    ``seconds`` holds the wall time of each accepted increment's successful try: the
    tries that failed are excluded, both those cut to a smaller increment and, at a
    relaxed increment, the Newton try at the smallest increment that preceded the
    relaxation. ``iterations`` counts the Newton iterations of that try; at a relaxed
    increment those of every Newton solve of the relaxation, damped or not, converged
    or failed. ``relaxations`` counts the increments reached by
    :meth:`SpongeSolver._relax` (an equilibrium that Newton from the last one did not
    reach: the sponge slid to it, or Newton stalled near it), ``relax_steps`` the
    settled pseudo-time steps of those relaxations (a relaxation that fails adds
    nothing), and ``slides`` records how far each of them moved the sponge and why it
    ran (:class:`Slide`, in order; only those whose :attr:`Slide.slid` is true slid).
    ``moves`` counts the calls of :meth:`SpongeSolver.advance`. ``accepted_violation``
    is the largest violation of an accepted increment's contact conditions
    (``cycle_tol``).
    """

    increments: int = 0
    iterations: list[int] = field(default_factory=list)
    cuts: int = 0
    travel: float = 0.0
    factorisations: int = 0
    reused: int = 0
    accepted_violation: float = 0.0
    seconds: list[float] = field(default_factory=list)
    relaxations: int = 0
    relax_steps: int = 0
    slides: list[Slide] = field(default_factory=list)
    moves: int = 0


class SpongeSolver:
    """The sponge mesh with its material, support and fingertip contact; holds the state.

    Parameters
    ----------
    mesh : SpongeMesh
        Reference mesh.
    foam : Foam
        Material and thickness.
    radius : float
        Fingertip radius, mm.
    centres : ndarray, shape (K, 2)
        Initial fingertip centres, mm (no boundary node inside any tip).
    mu : float
        Coulomb friction coefficient between tip and sponge.
    options : SolverOptions
        Numerical parameters.
    """

    def __init__(
        self,
        mesh: SpongeMesh,
        foam: Foam,
        radius: float,
        centres: np.ndarray,
        mu: float,
        options: SolverOptions,
    ) -> None:
        if not (math.isfinite(radius) and radius > 0.0):
            raise ValueError(f"radius must be positive mm, received {radius}")
        if not (math.isfinite(mu) and mu >= 0.0):
            raise ValueError(f"mu must be >= 0, received {mu}")
        self.mesh, self.foam, self.radius, self.mu, self.options = mesh, foam, radius, mu, options
        self.kernel = P1Kernel(mesh.nodes, mesh.triangles, foam)
        n = mesh.nodes.shape[0]
        self.n = n
        areas = mesh.areas
        nodal_area = np.bincount(mesh.triangles.ravel(), np.repeat(areas / 3.0, 3), minlength=n)
        k_total = options.support * foam.young * foam.thickness
        self.support = np.repeat(k_total * nodal_area / nodal_area.sum(), 2)  # (2n,)
        bnd = mesh.boundary
        ring = mesh.nodes[bnd]
        seg = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1)
        share = 0.5 * (seg + np.roll(seg, 1))
        #: Normal contact penalty in use, N/mm^2 (:meth:`SolverOptions.normal_penalty`).
        self.penalty = options.normal_penalty(foam)
        self.k_normal = self.penalty * share
        self.k_tangent = options.tangential * self.penalty * share
        self.bdofs = (2 * bnd[:, None] + np.arange(2)).ravel()
        c = np.array(centres, dtype=np.float64)
        if c.ndim != 2 or c.shape[1] != 2:
            raise ValueError(f"centres must have shape (K, 2), received {c.shape}")
        self.centres = c
        self.u = np.zeros(2 * n)
        shape = (bnd.size, c.shape[0])
        self.anchors = np.full(shape, np.nan)
        self.log = IncrementLog()
        self._lu = None
        self._violation = 0.0
        self._newton_iterations = 0  # every Newton iteration tried, for _relax's count
        self._last = None
        none = np.zeros(shape, dtype=bool)
        self.contact = self._contact(self.u, self.centres, self.anchors, none, none, none * 0.0)
        if np.any(self.contact.gap < 0.0):
            raise ValueError("a fingertip starts inside the object")

    # ------------------------------------------------------------------ state

    @property
    def positions(self) -> np.ndarray:
        """Deformed node positions (n, 2), mm."""
        return self.mesh.nodes + self.u.reshape(-1, 2)

    def area_ratios(self, u: np.ndarray | None = None) -> np.ndarray:
        """Deformed over reference area (= det F) of every element, (m,)."""
        F = self.kernel.deformation_gradients(self.u if u is None else u)
        return F[:, 0, 0] * F[:, 1, 1] - F[:, 0, 1] * F[:, 1, 0]

    def strains(self) -> np.ndarray:
        """Largest absolute principal Green-Lagrange strain of every element, (m,)."""
        F = self.kernel.deformation_gradients(self.u)
        E = 0.5 * (np.swapaxes(F, 1, 2) @ F - np.eye(2))
        return np.abs(np.linalg.eigvalsh(E)).max(axis=1)

    # ------------------------------------------------------------------ mechanics

    def _contact(self, u, centres, anchors, active, slip, direction) -> ContactResult:
        x = self.mesh.nodes[self.mesh.boundary] + u[self.bdofs].reshape(-1, 2)
        return evaluate_contact(
            x,
            centres,
            self.radius,
            anchors,
            self.k_normal,
            self.k_tangent,
            self.mu,
            active,
            slip,
            direction,
        )

    def _residual(self, u, centres, anchors, state, tangent: bool, damp=None):
        """Residual (2n,), tangent (when ``tangent``) and contact of a frozen active set.

        ``damp``, when given, is ``(c, base)``: the pseudo-time term ``c (u - base)`` of
        :meth:`_relax` (``c`` (2n,) N/mm, ``base`` (2n,) mm) is added, and ``c`` to the
        tangent's diagonal.
        """
        _, f_int, K = self.kernel.assemble(u, tangent=tangent)
        con = self._contact(u, centres, anchors, *state)
        r = f_int + self.support * u
        r[self.bdofs] -= con.force.ravel()
        if damp is not None:
            r += damp[0] * (u - damp[1])
        if tangent:
            K.data[self.kernel.diag_index] += self.support
            if damp is not None:
                K.data[self.kernel.diag_index] += damp[0]
            blocks = self.kernel.block_index[self.mesh.boundary]
            K.data[blocks.ravel()] += con.stiffness.reshape(-1)
        return r, K, con

    def _linear_solve(self, K, rhs: np.ndarray) -> np.ndarray:
        """Solve ``K x = rhs``: GMRES preconditioned by the last LU, or a fresh LU."""
        if self._lu is not None:
            prec = sla.LinearOperator(K.shape, matvec=self._lu.solve, dtype=np.float64)
            x, info = sla.gmres(K, rhs, M=prec, rtol=1e-8, atol=0.0, restart=20, maxiter=1)
            if info == 0 and np.all(np.isfinite(x)):
                self.log.reused += 1
                return x
        self._lu = sla.splu(K.tocsc(), permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True})
        self.log.factorisations += 1
        return self._lu.solve(rhs)

    def _trial(
        self, u: np.ndarray, du: np.ndarray, alpha: float, centres: np.ndarray, active: np.ndarray
    ) -> np.ndarray:
        """The line search's trial point ``u + alpha du``, curved about the tips in contact.

        A boundary node in the active set moves on its tip's polar grid instead of the
        straight line: its distance to the tip's centre changes by the step's normal
        component and its polar angle by the tangential component over that distance.
        Both agree with the straight step to first order (Newton's quadratic convergence
        is kept), but a node sliding along a tip no longer leaves the circle by
        ``s^2 / (2 r)``: with the penalty's stiffness, that second-order dip turned a
        0.7 mm slide on an 11.5 mm tip into 8 N of spurious force against a residual of
        0.01 N, and the line search cut every step to a few thousandths (the early ends
        on thin Kimia shapes). A node active on several tips follows the first.

        Parameters
        ----------
        u, du : ndarray, shape (2n,)
            Current displacement and Newton step, mm.
        alpha : float
            Step length.
        centres : ndarray, shape (K, 2)
            Fingertip centres, mm.
        active : ndarray of bool, shape (b, K)
            The frozen active set.

        Returns
        -------
        ndarray, shape (2n,)
            Trial displacement, mm.
        """
        trial = u + alpha * du
        rows = np.flatnonzero(active.any(axis=1))
        if rows.size == 0:
            return trial
        centre = centres[np.argmax(active[rows], axis=1)]
        node = self.mesh.boundary[rows]
        dofs = 2 * node[:, None] + np.arange(2)
        rel = self.mesh.nodes[node] + u[dofs] - centre
        dist = np.hypot(rel[:, 0], rel[:, 1])
        n = rel / dist[:, None]
        step = alpha * du[dofs]
        step_n = step[:, 0] * n[:, 0] + step[:, 1] * n[:, 1]
        step_t = step[:, 1] * n[:, 0] - step[:, 0] * n[:, 1]
        angle = np.arctan2(n[:, 1], n[:, 0]) + step_t / dist
        moved = centre + (dist + step_n)[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
        trial[dofs] = moved - self.mesh.nodes[node]
        return trial

    def _line_search(self, u, du, r, centres, anchors, state, damp=None) -> np.ndarray:
        """The next Newton iterate along the step ``du`` from ``u`` (residual ``r``).

        The full step is taken when it lowers the residual norm. Otherwise, when ``du``
        runs down the slope ``du . R`` (the energy's, for the conservative part of the
        forces), the step length is where that slope has risen to half its start
        (regula falsi with the Illinois rule; Crisfield, *Non-linear Finite Element
        Analysis of Solids and Structures*, vol. 1, 1991, sec. 9.3), or the full step
        if the slope is still negative there. That point may raise the residual
        norm: where a soft mode (a thin limb swinging, a body held by one barely loaded
        contact) must move millimetres, the stiff penalty's part of the residual grows
        with the square of the move and, measured in the norm, stopped Newton at steps
        of a few thousandths. When neither applies, the residual norm is backtracked
        (Armijo). Inverted elements are refused in every case. ``damp`` is passed on to
        :meth:`_residual`.

        Returns
        -------
        ndarray, shape (2n,)
            The accepted displacement.

        Raises
        ------
        SimulationError
            When no step length is accepted.
        """
        norm0 = np.linalg.norm(r)

        def at(alpha):
            trial = self._trial(u, du, alpha, centres, state[0])
            if self.area_ratios(trial).min() <= 0.0:
                return trial, None
            return trial, self._residual(trial, centres, anchors, state, False, damp)[0]

        trial, rt = at(1.0)
        if rt is not None and np.linalg.norm(rt) <= (1.0 - 1e-4) * norm0:
            return trial
        slope0 = float(du @ r)
        if slope0 < 0.0:
            lo, f_lo, hi = 0.0, slope0, 1.0
            f_hi = math.inf if rt is None else float(du @ rt)
            if f_hi < 0.0:
                return trial  # still going down at the full step
            side = 0
            for _ in range(10):
                mid = 0.5 * (lo + hi) if math.isinf(f_hi) else hi - f_hi * (hi - lo) / (f_hi - f_lo)
                trial, rt = at(mid)
                f_mid = math.inf if rt is None else float(du @ rt)
                if abs(f_mid) <= 0.5 * abs(slope0):
                    return trial
                if f_mid < 0.0:
                    lo, f_lo = mid, f_mid
                    f_hi *= 0.5 if side == -1 else 1.0
                    side = -1
                else:
                    hi, f_hi = mid, f_mid
                    f_lo *= 0.5 if side == 1 else 1.0
                    side = 1
        alpha = 0.5
        for _ in range(11):
            trial, rt = at(alpha)
            if rt is not None and np.linalg.norm(rt) <= (1.0 - 1e-4 * alpha) * norm0:
                return trial
            alpha *= 0.5
        if slope0 >= 0.0:
            raise _GivingWay(
                "the line search found no decrease; the tangent is not positive along the "
                f"Newton step (du . K du = {-slope0:.3g} N mm < 0: Hill's stability condition "
                "fails), so the squeeze has reached a state where the sponge gives way, turning "
                "or sliding out between the fingers, instead of a quasi-static path"
            )
        raise SimulationError("the line search found no decrease")

    def _newton(self, u, centres, anchors, state, damp=None):
        """Newton's method for a frozen active set; returns (u, contact, iterations).

        ``damp`` (see :meth:`_residual`) adds :meth:`_relax`'s pseudo-time term.
        """
        opts = self.options
        r, K, con = self._residual(u, centres, anchors, state, True, damp)
        if np.abs(r).max() <= opts.force_tol:
            return u, con, 0
        for it in range(1, opts.max_newton + 1):
            self._newton_iterations += 1
            du = self._linear_solve(K, -r)
            u = self._line_search(u, du, r, centres, anchors, state, damp)
            r, K, con = self._residual(u, centres, anchors, state, True, damp)
            if np.abs(r).max() <= opts.force_tol:
                return u, con, it
        raise SimulationError("Newton did not converge")

    def _update_set(
        self, con: ContactResult, anchors: np.ndarray, single: bool = False, widen: float = 1.0
    ):
        """Active-set update from a converged state; returns the new set and whether it changed.

        A pair changes state only when it violates its present one by more than
        ``contact_tol`` N (and, between stick and slip, by more than ``cone_tol`` of the
        cone's capacity: a hysteresis band that stops pairs of coupled nodes from
        flipping between stick and slip in turn). With ``single`` only the worst
        violation is corrected; ``widen`` multiplies both tolerances.
        """
        tol, band = widen * self.options.contact_tol, widen * self.options.cone_tol
        active, slip, direction = con.active.copy(), con.slip.copy(), con.direction.copy()
        trial = self.k_tangent[:, None] * con.gap_t  # stick force magnitude along -t
        cap = self.mu * np.maximum(con.normal, 0.0)
        violation = np.stack(
            [
                np.where(~active, self.k_normal[:, None] * -con.gap - tol, -1.0),  # join
                np.where(active, -con.normal - tol, -1.0),  # open (tensile)
                np.where(active & ~slip, np.abs(trial) - (1.0 + band) * cap - tol, -1.0),
                np.where(active & slip, (1.0 - band) * cap - direction * trial - tol, -1.0),
            ]
        )
        bad = violation > 0.0
        self._violation = float(violation.max()) + tol
        if not bad.any():
            return (active, slip, direction), False
        if single:
            keep = np.zeros_like(bad)
            keep.flat[int(np.argmax(np.where(bad, violation, -np.inf)))] = True
            bad = keep
        join, leave, to_slip, to_stick = bad
        anchors[join] = con.angle[join]
        active = (active | join) & ~leave
        direction = np.where(to_slip, np.sign(con.gap_t), direction)
        slip = ((slip & ~to_stick) | to_slip) & active
        anchors[~active] = np.nan
        return (active, slip, np.where(slip, direction, 0.0)), True

    def _solve_increment(self, centres: np.ndarray):
        """Equilibrium with the tips at ``centres``, from the current state.

        Returns
        -------
        u, contact, iterations, anchors
        """
        anchors = self.anchors.copy()
        prev = self.contact
        state = (prev.active, prev.slip, prev.direction)
        u = self.u.copy()
        # predictor: the last increment's displacement change, scaled to this one's travel
        if self._last is not None:
            du_last, move_last = self._last
            move = centres - self.centres
            scale = float(np.sum(move * move_last) / max(np.sum(move_last * move_last), 1e-300))
            guess = u + scale * du_last
            if 0.0 < scale <= 2.0 and self.area_ratios(guess).min() > 0.0:
                r0 = self._residual(u, centres, anchors, state, False)[0]
                r1 = self._residual(guess, centres, anchors, state, False)[0]
                if np.linalg.norm(r1) < np.linalg.norm(r0):
                    u = guess
        return self._settle(u, centres, anchors, state)

    def _settle(self, u, centres, anchors, state, damp=None):
        """The active-set loop from ``u`` with the set ``state``; see :meth:`_solve_increment`.

        ``anchors`` is updated in place for the pairs that join. ``damp`` (see
        :meth:`_residual`) adds :meth:`_relax`'s pseudo-time term to every Newton solve.

        Returns
        -------
        u, contact, iterations, anchors
        """
        total = 0
        seen: set[bytes] = set()
        widen, best = 1.0, None
        for update in range(self.options.max_updates):
            u, con, it = self._newton(u, centres, anchors, state, damp)
            total += it
            key = np.packbits(np.concatenate([state[0].ravel(), state[1].ravel()])).tobytes()
            cycling = key in seen
            if cycling and widen < 8.0:
                widen *= 2.0  # the set cycles: widen the hysteresis for this increment
            seen.add(key)
            kept = anchors.copy()
            state, changed = self._update_set(con, anchors, single=update >= 4, widen=widen)
            if not changed:
                return u, con, max(total, 1), anchors
            if best is None or self._violation < best[0]:
                best = (self._violation, u, con, kept)
            if cycling and widen >= 8.0 and best[0] <= self.options.cycle_tol:
                # a grazing node that no state satisfies exactly: keep the visited state
                # that violates its contact conditions least (recorded in the log when
                # it is an increment's equilibrium, not a damped step of _relax)
                if damp is None:
                    self.log.accepted_violation = max(self.log.accepted_violation, best[0])
                return best[1], best[2], max(total, 1), best[3]
        raise _Cycling("the active set did not settle")

    def _relax(self, centres: np.ndarray):
        """Equilibrium with the tips at ``centres`` by pseudo-time relaxation from the state.

        Used when :meth:`_solve_increment` fails at the smallest increment other than by
        a negative tangent along the Newton step (that unstable state, the sponge giving
        way, is reported as it is). There the quasi-static problem has no equilibrium
        near the last one, or Newton cannot reach it: a pair that sticks
        needs more friction than its cone holds, while slipping the way its trial force
        points takes it to a root where it has moved against that slip (its friction
        would have driven the motion) and the set cycles stick / slip; or a node opens
        into a penetration and joins into a tensile slip; or the tangent is nearly
        singular along a soft mode, where Newton's steps grow while the line search
        shrinks them to a few thousandths and the residual stalls. The sponge then slides (a
        corner rolls off a tip onto its neighbour, a contact lets go) to an equilibrium
        farther away, which Newton from the last state does not reach.

        The slide is followed in pseudo-time (pseudo-transient continuation; Kelley &
        Keyes, SIAM J. Numer. Anal. 35, 1998): each step solves the active-set problem
        with the viscous term ``c (u - u_k)`` added, ``u_k`` the last step's state, so a
        step moves the sponge only as far as ``c`` lets it and the stick / slip switches
        see small, consistent moves. ``c`` per degree of freedom starts at the mean
        tangential contact penalty times the node's area over the mean (a step moves a
        node about as far as a sticking contact's elastic slip under the same force),
        is halved after each settled step and quadrupled (retrying from the same state)
        after one that fails. After each step the slipping pairs' anchors are return
        mapped (friction works along the slide, as over an increment) and the step's
        set is tried without the viscous term; the result is accepted only as a true
        equilibrium: Newton's ``force_tol`` on the undamped residual and a set that
        :meth:`_update_set` leaves unchanged (the same conditions as any increment).

        Returns
        -------
        u, contact, iterations, anchors
            As :meth:`_solve_increment`; ``iterations`` counts every Newton iteration
            of the relaxation (of the steps that failed and the undamped checks too).
            The settled steps are added to the log's ``relax_steps``.

        Raises
        ------
        SimulationError
            When ``max_relax`` steps (settled or failed) do not reach an equilibrium, or
            ``c`` has grown a million-fold from its start (the steps keep failing).
        """
        opts = self.options
        weight = self.support / self.support.mean()  # nodal area over the mean, (2n,)
        c0 = float(self.k_tangent.mean())
        scale = 1.0
        u, anchors, con = self.u.copy(), self.anchors.copy(), self.contact
        state = (con.active, con.slip, con.direction)
        first = self._newton_iterations  # the iterations of all steps, failed ones too
        settled = tries = 0
        while tries < opts.max_relax:
            tries += 1
            damp = (scale * c0 * weight, u)
            try:
                u_k, con_k, _, anchors_k = self._settle(u, centres, anchors.copy(), state, damp)
            except SimulationError:
                scale *= 4.0
                if scale > 1e6:
                    break
                continue
            settled += 1
            state = (con_k.active, con_k.slip, con_k.direction)
            try:  # the step's set without the viscous term: an equilibrium already?
                u_s, con_s, _ = self._newton(u_k, centres, anchors_k, state)
                check = anchors_k.copy()
                if not self._update_set(con_s, check)[1]:
                    self.log.relax_steps += settled
                    return u_s, con_s, max(self._newton_iterations - first, 1), check
            except SimulationError:
                pass
            u, anchors = u_k, self._return_map(con_k, anchors_k)
            scale *= 0.5
        raise SimulationError(
            f"the relaxation reached no equilibrium in {tries} steps (viscous term "
            f"{scale:.3g} times its start)"
        )

    def _return_map(self, con: ContactResult, anchors: np.ndarray) -> np.ndarray:
        """Anchors (b, K) after a converged state: slipping pairs' moved onto the cone's edge.

        Inactive pairs get NaN (no anchor).
        """
        with np.errstate(divide="ignore", invalid="ignore"):
            back = con.angle - con.direction * self.mu * np.maximum(con.normal, 0.0) / (
                self.k_tangent[:, None] * self.radius
            )
        anchors = np.where(con.slip, wrap_angle(back), anchors)
        return np.where(con.active, anchors, np.nan)

    def _commit(self, u, con: ContactResult, centres: np.ndarray, anchors: np.ndarray) -> None:
        """Accept an increment: state, and the return-mapped anchors of the contacts."""
        self.anchors = self._return_map(con, anchors)
        self._last = (u - self.u, centres - self.centres)
        self.u, self.contact, self.centres = u, con, centres.copy()

    def advance(self, centres: np.ndarray) -> None:
        """Move the tips to ``centres`` in increments, solving equilibrium at each.

        Parameters
        ----------
        centres : ndarray, shape (K, 2)
            Final fingertip centres, mm.

        Raises
        ------
        SimulationError
            When an increment fails to converge at ``min_increment``; the state is left
            at the last equilibrium reached.
        """
        target = np.asarray(centres, dtype=np.float64)
        opts = self.options
        self.log.moves += 1
        start = self.centres.copy()
        total = float(np.linalg.norm(target - start, axis=1).max())
        if total == 0.0:
            return
        done = 0.0  # fraction of the move completed
        step = min(opts.max_increment, total) / total
        while done < 1.0 - 1e-12:
            step = min(step, 1.0 - done)
            centres_next = start + (done + step) * (target - start)
            tic = time.perf_counter()
            relaxed = False
            try:
                u, con, it, anchors = self._solve_increment(centres_next)
            except SimulationError as err:
                if step * total > opts.min_increment * (1.0 + 1e-9):
                    step *= 0.5
                    self.log.cuts += 1
                    continue
                if isinstance(err, _GivingWay):
                    raise self._no_equilibrium(err, step * total, done * total, total) from None
                tic = time.perf_counter()  # the failed try is not the increment's time
                try:
                    u, con, it, anchors = self._relax(centres_next)
                except SimulationError as late:
                    raise self._no_equilibrium(
                        f"{err}; {late}", step * total, done * total, total
                    ) from None
                relaxed = True
                self._log_slide(u, centres_next, err)
            self._commit(u, con, centres_next, anchors)
            if relaxed:
                self._last = None  # the slide is no predictor for the next increment
            self.log.seconds.append(time.perf_counter() - tic)
            self.log.increments += 1
            self.log.iterations.append(it)
            self.log.travel += step * total
            done += step
            step = min(2.0 * step, opts.max_increment / total)

    def _log_slide(self, u: np.ndarray, centres: np.ndarray, err: SimulationError) -> None:
        """Log a relaxed increment to ``u`` with the tips at ``centres`` (before it is
        committed), relaxed after ``err``: a :class:`Slide`."""
        self.log.relaxations += 1
        change = (u - self.u).reshape(-1, 2)
        moved = np.linalg.norm(change, axis=1)
        bnd = self.mesh.boundary
        shift = nonrigid_moves(self.positions[bnd], change[bnd])
        far = int(np.argmax(shift))
        self.log.slides.append(
            Slide(
                self.log.moves,
                self.log.increments,
                float(moved.max()),
                float(shift[far]),
                int(bnd[far]),
                float(moved.mean()),
                float(np.linalg.norm(centres - self.centres, axis=1).max()),
                "cycling" if isinstance(err, _Cycling) else "stalled",
            )
        )

    @staticmethod
    def _no_equilibrium(err, step: float, done: float, total: float) -> SimulationError:
        """The error of a move stopped at the smallest increment (lengths in mm)."""
        return SimulationError(
            f"no equilibrium ({err}) at an increment of {step:.4f} mm, "
            f"after {done:.3f} of {total:.3f} mm"
        )
