"""Quasi-static equilibrium of the sponge under the fingertips: Newton with load increments.

Unknowns are the nodal displacements ``u`` (2n,, interleaved). The residual is::

    R(u) = f_int(u) + K_s u - f_contact(u)

with the neo-Hookean internal forces (:mod:`experiments.sim.material`), the palm's
weak distributed support ``K_s`` (a lumped spring per node, proportional to the node's
area, anchored at the reference position; its total stiffness is ``support`` times the
sponge's in-plane stiffness ``E * thickness``) and the fingertips' penalty contact
(:mod:`experiments.sim.contact`). The load is the fingertip travel: a commanded move is
split into increments of at most ``max_increment`` mm of travel of any finger; each
increment is solved by full Newton (the consistent, non-symmetric tangent factorised by
SuperLU) with a backtracking line search on the residual norm that also refuses
inverted elements. An increment that does not converge in ``max_newton`` iterations is
halved and retried, down to ``min_increment``.

What does not change is built once: the mesh geometry and shape-function gradients,
the sparsity pattern with its scatter map, the support, the contact penalties.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from experiments.sim.contact import ContactResult, evaluate_contact
from experiments.sim.material import Foam, P1Kernel
from experiments.sim.mesh import SpongeMesh
from planner.geometry import wrap_angle

__all__ = ["SimulationError", "SolverOptions", "SpongeSolver"]


class SimulationError(RuntimeError):
    """The solver could not reach equilibrium even at its smallest increment."""


@dataclass(frozen=True)
class SolverOptions:
    """Numerical parameters of the workcell's solver.

    Parameters
    ----------
    penalty : float
        Contact penalty per unit boundary length (and per unit tangential slip), N/mm^2.
        Default 50 N/mm^2 = 1000 E of the default foam: a 1 N/mm line load penetrates
        0.02 mm.
    support : float
        Total stiffness of the palm's support relative to the sponge's ``E * thickness``
        (1e-3).
    max_increment : float
        Largest fingertip travel per increment, mm.
    min_increment : float
        Smallest increment the step cutting may reach, mm.
    max_newton : int
        Newton iterations before an increment is cut.
    force_tol : float
        Convergence tolerance on the largest residual force component, N.
    tangential : float
        Tangential penalty relative to the normal one (0.1): the elastic slip before
        sliding is ``mu f_n / k_t``, a few hundredths of a mm; a softer tangential
        penalty keeps Newton's method out of stick-slip cycles.
    smoothing : float
        Penetration over which the contact's normal force is C1-regularised, mm
        (:func:`experiments.sim.contact.evaluate_contact`).
    """

    penalty: float = 50.0
    support: float = 1e-3
    max_increment: float = 1.0
    min_increment: float = 1.0 / 64.0
    max_newton: int = 25
    force_tol: float = 1e-6
    smoothing: float = 0.01
    tangential: float = 0.1

    def __post_init__(self) -> None:
        for name in (
            "penalty",
            "support",
            "max_increment",
            "min_increment",
            "force_tol",
            "tangential",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive, received {value}")
        if self.min_increment > self.max_increment:
            raise ValueError(
                f"min_increment {self.min_increment} exceeds max_increment {self.max_increment}"
            )
        if int(self.max_newton) < 2:
            raise ValueError(f"max_newton must be at least 2, received {self.max_newton}")


@dataclass
class IncrementLog:
    """Statistics of the solver: increments, Newton iterations, cuts."""

    increments: int = 0
    iterations: list[int] = field(default_factory=list)
    cuts: int = 0
    travel: float = 0.0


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
        self.k_normal = options.penalty * share
        self.k_tangent = options.tangential * options.penalty * share
        self.bdofs = (2 * bnd[:, None] + np.arange(2)).ravel()
        c = np.array(centres, dtype=np.float64)
        if c.ndim != 2 or c.shape[1] != 2:
            raise ValueError(f"centres must have shape (K, 2), received {c.shape}")
        self.centres = c
        self.u = np.zeros(2 * n)
        self.anchors = np.full((bnd.size, c.shape[0]), np.nan)
        self.log = IncrementLog()
        self.contact = self._contact(self.u, self.centres, self.anchors)
        if self.contact.active.any():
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

    def _contact(self, u: np.ndarray, centres: np.ndarray, anchors: np.ndarray) -> ContactResult:
        x = self.mesh.nodes[self.mesh.boundary] + u[self.bdofs].reshape(-1, 2)
        return evaluate_contact(
            x,
            centres,
            self.radius,
            anchors,
            self.k_normal,
            self.k_tangent,
            self.mu,
            self.options.smoothing,
        )

    def _residual(self, u, centres, anchors, tangent: bool):
        _, f_int, K = self.kernel.assemble(u, tangent=tangent)
        con = self._contact(u, centres, anchors)
        r = f_int + self.support * u
        r[self.bdofs] -= con.force.ravel()
        if tangent:
            K.data[self.kernel.diag_index] += self.support
            blocks = self.kernel.block_index[self.mesh.boundary]
            K.data[blocks.ravel()] += con.stiffness.reshape(-1)
        return r, K, con

    def _solve_increment(self, centres: np.ndarray):
        """Newton from the current state to equilibrium with the tips at ``centres``.

        Each step solves ``(K + lam D) du = -R`` with ``D`` the diagonal of ``K`` and
        ``lam`` a Levenberg-Marquardt damping that is 0 while full steps succeed; it grows
        when the line search has to shorten a step (soft sliding modes held only by
        friction and the palm) and shrinks again after full steps. The damping only
        shapes the path: convergence is on the undamped residual, so the equilibrium is
        exact. A node that touches a tip during the increment is anchored where it first
        touches (at the Newton iterate where it becomes active).

        Returns
        -------
        u, contact, iterations, anchors
        """
        anchors = self.anchors.copy()
        u = self.u.copy()
        r, K, con = self._residual(u, centres, anchors, True)
        opts = self.options
        lam = 0.0
        for it in range(1, opts.max_newton + 1):
            A = K if lam == 0.0 else K + sp.diags(lam * np.abs(K.diagonal()))
            du = sla.splu(A.tocsc()).solve(-r)
            if not np.all(np.isfinite(du)):
                break
            norm0 = np.linalg.norm(r)
            alpha, accepted = 1.0, None
            for _ in range(6):
                trial = u + alpha * du
                if self.area_ratios(trial).min() > 0.0:
                    rt, _, ct = self._residual(trial, centres, anchors, False)
                    nt = np.linalg.norm(rt)
                    if accepted is None or nt < accepted[2]:
                        accepted = (trial, rt, nt, ct, alpha)
                    if nt <= (1.0 - 1e-4 * alpha) * norm0:
                        break
                alpha *= 0.5
            if accepted is None:
                break
            lam = lam * 0.1 if accepted[4] == 1.0 else max(10.0 * lam, 1e-3)
            if lam < 1e-6:
                lam = 0.0
            u = accepted[0]
            fresh = np.isnan(anchors) & accepted[3].active
            anchors[fresh] = accepted[3].angle[fresh]
            if np.abs(accepted[1]).max() <= opts.force_tol and not fresh.any():
                # the contact forces are continuous in u (they vanish at zero gap and the
                # stick and slip forces agree on the cone's edge), so a small residual is
                # equilibrium even where a node sits on a switch
                return u, accepted[3], it, anchors
            r, K, con = self._residual(u, centres, anchors, True)
        raise SimulationError("Newton did not converge")

    def _commit(self, u, con: ContactResult, centres: np.ndarray, anchors: np.ndarray) -> None:
        """Accept an increment: state, and the return-mapped anchors of the contacts."""
        r = self.radius
        # slipping nodes: move the anchor onto the cone's edge
        with np.errstate(divide="ignore", invalid="ignore"):
            back = np.where(
                con.slip,
                con.angle
                - np.sign(con.gap_t) * self.mu * con.normal / (self.k_tangent[:, None] * r),
                anchors,
            )
        self.anchors = np.where(con.active, wrap_angle(back), np.nan)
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
        start = self.centres.copy()
        total = float(np.linalg.norm(target - start, axis=1).max())
        if total == 0.0:
            return
        done = 0.0  # fraction of the move completed
        step = min(opts.max_increment, total) / total
        while done < 1.0 - 1e-12:
            step = min(step, 1.0 - done)
            centres_next = start + (done + step) * (target - start)
            try:
                u, con, it, anchors = self._solve_increment(centres_next)
            except SimulationError:
                if step * total <= opts.min_increment * (1.0 + 1e-9):
                    raise SimulationError(
                        f"no equilibrium within {opts.max_newton} Newton iterations at an "
                        f"increment of {step * total:.4f} mm, after {done * total:.3f} of "
                        f"{total:.3f} mm"
                    ) from None
                step *= 0.5
                self.log.cuts += 1
                continue
            self._commit(u, con, centres_next, anchors)
            self.log.increments += 1
            self.log.iterations.append(it)
            self.log.travel += step * total
            done += step
            step = min(2.0 * step, opts.max_increment / total)
