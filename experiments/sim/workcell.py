"""The simulated workcell: a finite-element sponge squeezed by three Barrett fingertips.

:class:`Workcell` meshes the task's initial contour, places three rigid round
fingertips (radius ``finger_width / 2``) on the grasp's finger paths just outside the
object, and exposes :class:`SimulatedHand`, a :class:`hand.HandDriver` whose moves
advance the fingertips along their push directions while the sponge is brought to
equilibrium (:mod:`experiments.sim.solver`). :attr:`Workcell.state` reports the forces,
stick / slip, the deformed mesh and contour, the smallest element area ratio, the
deepest fingertip penetration (with a warning beyond the contact's documented bound),
and whether the grasp is lost.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from experiments.sim.camera import WorkcellCamera
from experiments.sim.contact import tip_resultants
from experiments.sim.material import Foam
from experiments.sim.mesh import SpongeMesh, mesh_contour
from experiments.sim.solver import CAUSES, SimulationError, Slide, SolverOptions, SpongeSolver
from hand import BarrettHand
from planner import Grasp, Task
from planner.contacts import check_grasp_on_object
from planner.geometry import first_self_intersection, nearest_on_contour
from planner.validation import check_count
from vision.task import check_in_view

__all__ = [
    "FOLD_REACH",
    "SimState",
    "SimulatedHand",
    "Workcell",
    "MAX_MESH_NODES",
    "check_grasp_on_object",
    "check_seed",
    "fold_reason",
    "slide_text",
    "start_centres",
]

FINGERS = ("F1", "F2", "F3")

#: Most mesh nodes a workcell accepts. The solver's cost grows faster than the node
#: count: on the sponge heart (7000 mm^2) a 2 mm move takes about 0.1 s at the default
#: 4 mm mesh (850 nodes), 0.5 s at 2 mm (3200 nodes) and 7 s at 1 mm (12900 nodes),
#: so that a 40-step loop takes minutes; a 0.3 mm mesh (112000 nodes) had not finished
#: its first move after 85 s.
MAX_MESH_NODES = 15_000

#: A fold (or self-contact) is blamed on a slide when the slid node lies within this
#: many boundary nodes, along the boundary, of an end node of a crossing edge: the
#: elements a node that slid millimetres drags with it (its own and those of its next
#: few neighbours). A fold farther along the boundary is the mesh's, whatever slid.
FOLD_REACH = 3


@dataclass(frozen=True, eq=False)
class SimState:
    """What the simulator knows of one equilibrium state (the ground truth).

    Attributes
    ----------
    contour : ndarray, shape (b, 2)
        Deformed boundary, mm, palm frame, counter-clockwise.
    nodes : ndarray, shape (n, 2)
        Deformed node positions, mm.
    triangles : ndarray, shape (m, 3)
        Mesh triangles (node indices).
    travel : ndarray, shape (3,)
        Travel of F1, F2, F3 along their push directions, mm.
    fingertips : ndarray, shape (3, 2)
        Fingertip centres, mm.
    normal_force : ndarray, shape (3,)
        Normal component of each fingertip's resultant force on the sponge, N (along
        the force-weighted mean contact normal; 0 when open).
    tangential_force : ndarray, shape (3,)
        Signed tangential component of that resultant, N.
    status : tuple of str
        ``"open"``, ``"stick"`` or ``"slip"`` per finger (slip: every node the tip
        touches slides).
    lost : bool
        Whether the grasp is lost (sticky once set).
    reason : str
        Why it is lost ("" otherwise).
    min_area_ratio : float
        Smallest deformed / reference element area.
    peak_strain : float
        Largest absolute principal Green-Lagrange strain over the elements.
    penetration : float
        Deepest penetration of a boundary node into a fingertip, mm (0 if none).
    warning : str
        What makes the state less accurate than documented, "" otherwise: a
        ``penetration`` deeper than :attr:`SolverOptions.max_penetration
        <experiments.sim.solver.SolverOptions.max_penetration>` (the contact penalty is
        too soft for the forces; the grasp is not lost, but the contour is off by that
        much under the tip), and, from the move where it happened on, a ``slide``
        (the path to this state is not quasi-static there).
    slide : float
        Farthest a node has moved in one relaxed increment of the solver where the
        sponge slid so far, mm (0 when none): a boundary node moved farther than the
        tips did over the increment beyond the boundary's rigid motion, to an
        equilibrium away from the last one
        (:attr:`experiments.sim.solver.Slide.slid`; a relaxation that only got past
        a stalled Newton solve near the last equilibrium is none). A fold near the
        slid node after it is named with it in ``reason`` (:func:`fold_reason`).
    """

    contour: np.ndarray
    nodes: np.ndarray
    triangles: np.ndarray
    travel: np.ndarray
    fingertips: np.ndarray
    normal_force: np.ndarray
    tangential_force: np.ndarray
    status: tuple[str, ...]
    lost: bool
    reason: str
    min_area_ratio: float
    peak_strain: float
    penetration: float
    warning: str = ""
    slide: float = 0.0

    def in_cone(self, mu: float) -> np.ndarray:
        """Whether each closed contact's resultant lies in the friction cone, (3,) bool."""
        fn, ft = self.normal_force, self.tangential_force
        return (fn > 0.0) & (np.abs(ft) <= mu * fn * (1.0 + 1e-9))


def start_centres(
    contour: np.ndarray,
    contacts: np.ndarray,
    push: np.ndarray,
    radius: float,
    clearance: float = 0.05,
) -> np.ndarray:
    """Fingertip centres on each push line through its contact, just outside the object.

    Parameters
    ----------
    contour : ndarray, shape (b, 2)
        Object boundary (the mesh's boundary nodes), mm.
    contacts : ndarray, shape (K, 2)
        Contact points, mm.
    push : ndarray, shape (K, 2)
        Unit push directions (into the object).
    radius : float
        Fingertip radius, mm.
    clearance : float
        Least distance between the tip's circle and the contour, mm.

    Returns
    -------
    ndarray, shape (K, 2)
        Centres ``contact - (radius + s) push`` with the smallest ``s >= 0`` (to 1e-3 mm)
        that keeps the whole contour at least ``clearance`` outside the tip.
    """
    out = np.empty_like(np.asarray(contacts, dtype=np.float64))
    need = radius + clearance
    for k, (p, d) in enumerate(zip(contacts, push, strict=True)):

        def clear(s: float, p=p, d=d) -> bool:
            c = p - (radius + s) * d
            return bool(nearest_on_contour(c[None], contour)[0][0] >= need)

        hi = 0.0
        while not clear(hi):
            hi = 2.0 * hi + 0.5
            if hi > 1e4:
                raise ValueError(f"no start position outside the object for {FINGERS[k]}")
        lo = 0.0
        if hi > 0.0:
            while hi - lo > 1e-3:
                mid = 0.5 * (lo + hi)
                lo, hi = (lo, mid) if clear(mid) else (mid, hi)
        out[k] = p - (radius + hi) * d
    return out


def _tips_line(state: SimState) -> str:
    """Each finger's contact state, force and share of its cone, for a loss's reason."""
    parts = []
    for k, name in enumerate(FINGERS):
        fn, ft, st = state.normal_force[k], state.tangential_force[k], state.status[k]
        if st == "open":
            parts.append(f"{name} open")
        else:
            parts.append(f"{name} {st} {fn:.3g} N (|f_t|/f_n {abs(ft) / fn:.2f})")
    return ", ".join(parts)


def fold_reason(
    contour: np.ndarray,
    reference: np.ndarray,
    slides: Sequence[Slide] = (),
    boundary: np.ndarray | None = None,
    increments: int | None = None,
) -> str:
    """Why a deformed boundary is no longer simple, or "" when it is.

    Two edges that cross with a single edge or none between them are a local fold: an
    element at the boundary turned over, which a finer mesh resolves unless a slide
    brought it. Edges farther apart along the boundary are two parts of the object
    pressed onto each other (a hook or a slot closing under a finger): self-contact,
    which the simulator does not model, so the state past it has no meaning on any
    mesh. Either is blamed on a slide of ``slides`` (:attr:`Slide.slid
    <experiments.sim.solver.Slide.slid>`) only when its node is a boundary node within
    :data:`FOLD_REACH` boundary nodes of an end of a crossing edge; the reason then
    names that slide (:func:`slide_text` of the slides near the fold).

    Parameters
    ----------
    contour : ndarray, shape (b, 2)
        Deformed boundary, mm, in the mesh's boundary order.
    reference : ndarray, shape (b, 2)
        The same boundary nodes in the reference configuration, mm.
    slides : sequence of Slide, optional
        The solver log's relaxed increments so far (none by default).
    boundary : array_like of int, shape (b,), optional
        The mesh's boundary node indices, in order; needed with ``slides``.
    increments : int, optional
        The log's increments so far (for :func:`slide_text`); needed with ``slides``,
        and no fewer than one past every slide's ``increment``.

    Returns
    -------
    str
        The reason, or "" for a simple boundary.

    Raises
    ------
    ValueError
        When ``slides`` is not a sequence of :class:`~experiments.sim.solver.Slide`, is
        given without a ``boundary`` or ``increments``, or a slide lies past
        ``increments``; when ``boundary`` (given) is not ``b`` node indices, or
        ``increments`` (given) not a non-negative integer.
    """
    slides = _slides(slides)
    if boundary is not None:
        boundary = _boundary_nodes(boundary)
        if boundary.size != len(contour):
            raise ValueError(
                f"boundary has {boundary.size} nodes for a contour of {len(contour)} points"
            )
    if slides and boundary is None:
        raise ValueError("fold_reason needs the boundary's node indices with slides")
    if slides or increments is not None:
        increments = _check_increments(slides, increments)
    hit = first_self_intersection(contour)
    if hit is None:
        return ""
    i, j = hit
    b = contour.shape[0]
    ends = np.array([i, i + 1, j, j + 1]) % b
    near = []
    for sl in slides:
        place = _boundary_place(boundary, sl.node)
        if sl.slid and place is not None:
            gap = np.abs(ends - place)
            if np.minimum(gap, b - gap).min() <= FOLD_REACH:
                near.append(sl)
    after = _slide_words(near, boundary, increments) if near else ""
    apart = min((j - i) % b, (i - j) % b)
    if apart <= 2:
        if after:
            return (
                f"the deformed boundary folds over itself at edges {i} and {j} after {after} "
                "(a fold the slide brought: a finer mesh may fold the same)"
            )
        return "the deformed boundary folds over itself (refine the mesh)"
    edge = np.linalg.norm(np.roll(reference, -1, axis=0) - reference, axis=1)
    lo, hi = sorted((i, j))
    along = float(min(edge[lo:hi].sum(), edge.sum() - edge[lo:hi].sum()))
    ends_i, ends_j = reference[[i, (i + 1) % b]], reference[[j, (j + 1) % b]]
    gap = float(np.linalg.norm(ends_i[:, None] - ends_j[None], axis=2).min())
    where = np.round(0.5 * (contour[i] + contour[j]), 1).tolist()
    return (
        f"two parts of the object touch at {where} mm ({along:.0f} mm apart along the "
        f"boundary, {gap:.1f} mm apart at rest): self-contact, which the simulator "
        "does not model" + (f", after {after}" if after else "")
    )


def _boundary_nodes(boundary) -> np.ndarray:
    """The mesh's boundary node indices as a 1-D integer array (ValueError otherwise)."""
    nodes = np.asarray(boundary)
    if nodes.ndim != 1 or nodes.size == 0 or not np.issubdtype(nodes.dtype, np.integer):
        raise ValueError(
            f"boundary must be a non-empty 1-D sequence of node indices, received {boundary!r}"
        )
    return nodes


def _slides(slides) -> list[Slide]:
    """``slides`` as a list of :class:`Slide` (ValueError for anything else)."""
    if not isinstance(slides, Sequence) or isinstance(slides, str):
        raise ValueError(f"slides must be a sequence of Slide, received {slides!r}")
    if not all(isinstance(sl, Slide) for sl in slides):
        raise ValueError(f"slides must be a sequence of Slide, received {list(slides)!r}")
    return list(slides)


def _check_increments(slides: list[Slide], increments) -> int:
    """The log's ``increments`` as an int, checked against the slides' increments."""
    if increments is None and slides:
        raise ValueError("the log's increments are needed with slides")
    increments = check_count("increments", increments, 0)
    late = [sl.increment for sl in slides if sl.increment >= increments]
    if late:
        raise ValueError(
            f"a slide at increment {max(late)} lies past the log's {increments} increments"
        )
    return increments


def _boundary_place(boundary: np.ndarray, node: int) -> int | None:
    """The place of mesh node ``node`` among the boundary's nodes, or None if interior."""
    on = np.flatnonzero(boundary == node)
    return int(on[0]) if on.size else None


def slide_text(slides: Sequence[Slide], boundary, increments: int) -> str:
    """The farthest slide of a solver's log in words, or "" when the sponge never slid.

    Only the relaxed increments where the sponge slid count (:attr:`Slide.slid
    <experiments.sim.solver.Slide.slid>`: a boundary node moved farther than the tips
    beyond the boundary's rigid motion); a relaxation that landed near the last
    equilibrium (Newton stalled there, or the sponge only turned) is none. The farthest
    is the one with the largest such move (``shift``).

    Parameters
    ----------
    slides : sequence of Slide
        The solver log's ``slides``.
    boundary : array_like of int, shape (b,)
        The mesh's boundary node indices, in order (a slide's node is named by its
        place among them when it is on the boundary).
    increments : int
        The log's increments so far (to say how long ago the slide was), no fewer than
        one past every slide's ``increment``.

    Returns
    -------
    str
        E.g. "the sponge slid: boundary node 27 moved 2.33 mm beyond the boundary's
        rigid motion in one increment of 0.0625 mm (farthest node move 4.24 mm, mean
        1.1 mm; in move 3, 15 increments ago; relaxed: no equilibrium near the last
        one)", with the number of other slides when there are more, and "relaxed:
        Newton stalled on a nearly singular tangent" for a slide where Newton stalled;
        no "ago" for a slide in the last increment.

    Raises
    ------
    ValueError
        When ``slides`` is not a sequence of :class:`~experiments.sim.solver.Slide`,
        ``boundary`` not a non-empty 1-D sequence of integers, ``increments`` not a
        non-negative integer, or a slide lies past ``increments``.
    """
    slides = _slides(slides)
    boundary = _boundary_nodes(boundary)
    increments = _check_increments(slides, increments)
    return _slide_words(slides, boundary, increments)


def _slide_words(slides: list[Slide], boundary: np.ndarray, increments: int) -> str:
    """:func:`slide_text` of arguments it has checked (:func:`fold_reason` checks them
    once for both)."""
    real = [sl for sl in slides if sl.slid]
    if not real:
        return ""
    far = max(real, key=lambda sl: sl.shift)
    place = _boundary_place(boundary, far.node)
    node = f"boundary node {place}" if place is not None else f"interior node {far.node}"
    ago = increments - 1 - far.increment
    when = f"in move {far.move}" + (f", {ago} increment{'s' * (ago > 1)} ago" if ago > 0 else "")
    others = len(real) - 1
    more = f"; {others} more slide{'s' * (others > 1)}" if others else ""
    return (
        f"the sponge slid: {node} moved {far.shift:.3g} mm beyond the boundary's rigid "
        f"motion in one increment of {far.tips:.3g} mm (farthest node move "
        f"{far.distance:.3g} mm, mean {far.mean:.3g} mm; {when}; relaxed: "
        f"{CAUSES[far.cause]}{more})"
    )


class SimulatedHand:
    """The Barrett hand acting on the simulated sponge; implements :class:`hand.HandDriver`.

    Created by :class:`Workcell`. Travel is measured from the start positions along each
    finger's push direction, and limited to ``[0, stroke]``.

    Attributes
    ----------
    fingertip_radius : float
        Radius of the round fingertips, mm: half the workcell's hand model's
        ``finger_width``.
    stroke : float
        Largest travel of a finger, mm: the workcell's hand model's ``stroke``
        (``Workcell(hand=BarrettHand(stroke=...))``). A controller that reads a driver's
        ``stroke`` (:class:`planner.control.ShapeController`) plans within it.
    """

    def __init__(self, cell: Workcell) -> None:
        self._cell = cell
        self.fingertip_radius = cell.hand_model.finger_width / 2.0
        self._travel = np.zeros(3)
        self._configured = False

    @property
    def stroke(self) -> float:
        """Largest travel of a finger, mm (the workcell's hand model's stroke)."""
        return float(self._cell.hand_model.stroke)

    def configure(self, theta_c: float, phi: float) -> None:
        """Set the spread for the workcell's grasp and open the fingers (travel 0).

        Parameters
        ----------
        theta_c, phi : float
            F3 direction and spread, rad; must be the workcell's grasp (the sponge is
            meshed and the fingertips placed for it).

        Raises
        ------
        ValueError
            For another grasp, or when the fingers have already moved.
        """
        g = self._cell.grasp
        if not (
            math.isclose(theta_c, g.theta_c, abs_tol=1e-9)
            and math.isclose(phi, g.phi, abs_tol=1e-9)
        ):
            raise ValueError(
                f"the workcell is set up for theta_c={g.theta_c:.6f}, phi={g.phi:.6f} rad; "
                f"received theta_c={theta_c:.6f}, phi={phi:.6f} (make a new Workcell)"
            )
        if np.any(self._travel != 0.0):
            raise ValueError("configure opens the hand only before the fingers have moved")
        self._configured = True

    def move(self, displacements: np.ndarray) -> None:
        """Advance each finger by ``displacements`` (3,) mm along its push direction.

        Large moves are split into solver increments. Negative values retract.

        Raises
        ------
        ValueError
            For a malformed command, or a resulting travel outside ``[0, stroke]``.
        SimulationError
            When no equilibrium is found (the state is then marked lost, at the last
            equilibrium reached).
        """
        d = np.asarray(displacements, dtype=np.float64)
        if d.shape != (3,) or not np.all(np.isfinite(d)):
            raise ValueError(f"displacements must be 3 finite values in mm, received {d!r}")
        target = self._travel + d
        stroke = self.stroke
        if np.any(target < -1e-12) or np.any(target > stroke + 1e-12):
            raise ValueError(
                f"travel {np.round(target, 4).tolist()} mm leaves [0, {stroke}] mm (the stroke)"
            )
        target = np.clip(target, 0.0, stroke)
        self._cell._move_to(target)
        self._travel = target

    def positions(self) -> np.ndarray:
        """Current travel (3,) of F1, F2, F3 along their paths, mm."""
        return self._travel.copy()

    def fingertips(self) -> np.ndarray:
        """Fingertip centres (3, 2), mm, palm frame."""
        return self._cell.solver.centres.copy()

    def contact_states(self) -> SimState:
        """The workcell's current :class:`SimState` (forces, stick / slip)."""
        return self._cell.state


def check_seed(seed: object) -> int:
    """The seed of a workcell's frames: an integer >= 0 (1.5 was truncated, -1 failed
    inside numpy at the first frame).

    Parameters
    ----------
    seed : object
        The value received.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        When ``seed`` is not an integer >= 0.
    """
    return check_count("seed", seed, 0)


class Workcell:
    """A task's sponge, meshed, with the grasp's three fingertips at their start positions.

    Parameters
    ----------
    task : planner.Task
        The task; ``task.initial`` is the sponge's contour, mm, palm frame.
    grasp : planner.Grasp
        The grasp: contacts, push directions, ``theta_c``, ``phi``. Its contacts must lie
        on ``task.initial`` (:func:`check_grasp_on_object`).
    hand : hand.BarrettHand, optional
        Hand model (finger width, friction angle, stroke); the default BH8-262.
    material : Foam, optional
        Sponge material and thickness; the default foam.
    mesh_size : float
        Target edge length of the mesh, mm (4); a size that would mesh the object with
        more than :data:`MAX_MESH_NODES` nodes is refused.
    seed : int
        Seed of the rendered frames' noise (the physics has no randomness), an integer
        >= 0.
    options : SolverOptions, optional
        Numerical parameters of the solver.
    """

    def __init__(
        self,
        task: Task,
        grasp: Grasp,
        *,
        hand: BarrettHand | None = None,
        material: Foam | None = None,
        mesh_size: float = 4.0,
        seed: int = 0,
        options: SolverOptions | None = None,
    ) -> None:
        if not isinstance(task, Task):
            raise ValueError(f"task must be a planner.Task, received {type(task).__name__}")
        if not isinstance(grasp, Grasp):
            raise ValueError(f"grasp must be a planner.Grasp, received {type(grasp).__name__}")
        check_grasp_on_object(task, grasp)
        seed = check_seed(seed)
        self.camera = WorkcellCamera(task.target, seed)
        view = self.camera.view  # the observer would track a contour the border cuts
        check_in_view(
            view.pixels_from_palm(task.initial),
            (view.camera.height, view.camera.width),
            "task's object in the workcell camera's image",
        )
        self.task, self.grasp, self.seed = task, grasp, seed
        self.hand_model = BarrettHand() if hand is None else hand
        self.material = Foam() if material is None else material
        self.options = SolverOptions() if options is None else options
        self.mesh: SpongeMesh = mesh_contour(task.initial, mesh_size, max_nodes=MAX_MESH_NODES)
        radius = self.hand_model.finger_width / 2.0
        self.push = np.asarray(grasp.push_directions, dtype=np.float64)
        self.start = start_centres(
            self.mesh.nodes[self.mesh.boundary],
            np.asarray(grasp.contacts, float),
            self.push,
            radius,
        )
        self.solver = SpongeSolver(
            self.mesh, self.material, radius, self.start, self.hand_model.mu, self.options
        )
        self.hand = SimulatedHand(self)
        self.hand.configure(grasp.theta_c, grasp.phi)
        self._lost, self._reason = False, ""
        self._was_closed = np.zeros(3, dtype=bool)
        self._state = self._make_state(np.zeros(3))

    # ------------------------------------------------------------------ camera

    @property
    def view(self):
        """The frames' palm-frame mm <-> pixel mapping (a :class:`vision.PalmView`)."""
        return self.camera.view

    def render(self):
        """An RGB-D frame (:class:`vision.Frame`) of the current deformed state.

        Rendered by :func:`vision.render_scene` at the demo's Kinect geometry and noise
        model, with the fingertips drawn over the sponge where they are.
        """
        return self.camera.render(
            self._state.contour, self._state.fingertips, self.hand.fingertip_radius
        )

    # ------------------------------------------------------------------ physics

    def _move_to(self, travel: np.ndarray) -> None:
        before = self.hand.positions()
        try:
            self.solver.advance(self.start + travel[:, None] * self.push)
        except SimulationError as err:
            reached = np.einsum("kd,kd->k", self.solver.centres - self.start, self.push)
            self.hand._travel = reached
            state = self._make_state(reached)
            self._lost = True
            self._reason = f"solver failure: {err}; at the last equilibrium {_tips_line(state)}"
            self._state = replace(state, lost=self._lost, reason=self._reason)
            raise
        state = self._make_state(travel)
        closed = np.array([s != "open" for s in state.status])
        if not self._lost:
            log, ring = self.solver.log, self.mesh.boundary
            fold = fold_reason(
                state.contour, self.mesh.nodes[ring], log.slides, ring, log.increments
            )
            if fold:
                self._lost, self._reason = True, fold
        if not self._lost:
            for k in range(3):
                if self._was_closed[k] and not closed[k] and travel[k] > before[k]:
                    self._lost = True
                    self._reason = f"{FINGERS[k]} lost contact while pushing (slipped off)"
                    break
        self._was_closed = closed
        self._state = replace(state, lost=self._lost, reason=self._reason)  # the same state

    def _make_state(self, travel: np.ndarray) -> SimState:
        s = self.solver
        fn, ft, status = tip_resultants(s.contact)
        pos = s.positions
        x = pos[self.mesh.boundary]
        dist = np.linalg.norm(x[:, None, :] - s.centres[None], axis=2)
        penetration = float(max(0.0, (s.radius - dist).max()))
        bound = self.options.max_penetration
        deep = (
            f"a fingertip penetrates the sponge by {penetration:.3g} mm, more than "
            f"max_penetration = {bound:g} mm: the contact penalty {s.penalty:.3g} N/mm^2 is "
            "too soft for these forces (give SolverOptions a larger penalty)"
            if penetration > bound
            else ""
        )
        slid = slide_text(s.log.slides, self.mesh.boundary, s.log.increments)
        warning = "; ".join(w for w in (deep, slid) if w)
        return SimState(
            contour=x.copy(),
            nodes=pos,
            triangles=self.mesh.triangles,
            travel=np.asarray(travel, dtype=np.float64).copy(),
            fingertips=s.centres.copy(),
            normal_force=fn,
            tangential_force=ft,
            status=status,
            lost=self._lost,
            reason=self._reason,
            min_area_ratio=float(s.area_ratios().min()),
            peak_strain=float(s.strains().max()),
            penetration=penetration,
            warning=warning,
            slide=max((sl.distance for sl in s.log.slides if sl.slid), default=0.0),
        )

    @property
    def state(self) -> SimState:
        """The current :class:`SimState`."""
        return self._state
