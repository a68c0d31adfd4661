"""The solver reaches an equilibrium where the active set cycles: the relaxation of a slide.

The case is the heuristic planner's grasp of the default suite's sponge-narrower (the
19:28 comparison sweep, 6 mm mesh): in its second 2 mm squeeze, at 1.375 mm, the
fingertip F2 holds the sponge's top face through boundary nodes 41 and 42 only. Node
42 opened penetrates the tip by 0.49 mm, joined it sticks outside its cone, slipping it
turns tensile: the active set cycled open / stick / slip at every increment down to
1/16 mm and the move ended in "no equilibrium (the active set did not settle)".
The relaxed increment is checked as committed (plain tolerances), its pseudo-steps'
return-mapped anchors, and the slide it records (log, state, warning, fold reason).
"""

from dataclasses import dataclass, field

import numpy as np
import pytest

from experiments.compare import derived_seed
from experiments.control import run_control
from experiments.sim import SimState, SimulationError, SolverOptions, Workcell, workcell
from experiments.sim.solver import Slide, nonrigid_moves
from experiments.sim.workcell import FOLD_REACH, fold_reason, slide_text
from experiments.suites import scenario
from planner import Grasp
from tests.experiments.sim.helpers import box, solver

TRAVEL = np.full(3, 2.0)  # the controller's first two moves, mm per finger


def _narrower_cell(**options) -> Workcell:
    """The sponge-narrower workcell of that sweep, with the heuristic planner's grasp."""
    task = scenario("default", "sponge-narrower").task()
    grasp = Grasp(
        contacts=np.array(
            [
                [25.943280993237405, -34.89022676719495],
                [-31.200088417293895, 35.19366675113301],
                [43.519402240270104, 35.211160500493385],
            ]
        ),
        target_contacts=np.array(
            [
                [19.39160615247599, -24.981040978630027],
                [-21.11852889675976, 24.927600002550623],
                [30.995392265888203, 25.078095646268864],
            ]
        ),
        normals=np.array(
            [
                [-8.1299938177374002e-04, 9.9999966951594799e-01],
                [-7.6245337988608579e-03, -9.9997093281972449e-01],
                [-2.8542347100726845e-01, -9.5840150364978194e-01],
            ]
        ),
        theta_c=0.6802597580201288,
        phi=1.6668672287260808,
        convergence=np.array([1.8729261356461724, 1.5153678445238894]),
        beta=np.array([0.5833758566176098, 0.7839552676255988, 0.6010883182949467]),
    )
    return Workcell(task, grasp, mesh_size=6.0, seed=3793854596, options=SolverOptions(**options))


def _assert_contact_conditions(sv, at=None, widen: float = 8.0, slack=None) -> None:
    """A solver state is an equilibrium whose set meets its contact conditions.

    Recomputed from the state ``at`` (displacement, tips, anchors, contact; the
    solver's own when None), with ``contact_tol`` and ``cone_tol`` times ``widen`` (by
    default the widest tolerances the active set may use, doubled three times) plus
    ``slack`` N (by default the violation the solver logged as accepted).
    """
    opts = sv.options
    u, centres, anchors, contact = (sv.u, sv.centres, sv.anchors, sv.contact) if at is None else at
    state = (contact.active, contact.slip, contact.direction)
    r, _, con = sv._residual(u, centres, anchors, state, False)
    assert np.abs(r).max() <= opts.force_tol
    tol = widen * opts.contact_tol + (sv.log.accepted_violation if slack is None else slack)
    band = widen * opts.cone_tol
    active, slip = con.active, con.slip
    cap = sv.mu * np.maximum(con.normal, 0.0)
    trial = sv.k_tangent[:, None] * con.gap_t
    assert np.all(con.normal[active] >= -tol)  # no tensile contact
    assert np.all((sv.k_normal[:, None] * -con.gap)[~active] <= tol)  # no open penetration
    stick = active & ~slip
    assert np.all(np.abs(trial[stick]) <= ((1.0 + band) * cap + tol)[stick])
    np.testing.assert_allclose(  # a slipping pair's force is on the cone's edge
        np.abs(con.tangential[slip]), sv.mu * np.abs(con.normal[slip]), rtol=1e-12
    )
    # a slipping pair's trial force points along its slip (the return-mapped anchor)
    assert np.all((con.direction * trial)[slip] >= ((1.0 - band) * cap - tol)[slip])


@dataclass
class _Relaxed:
    """The sweep's workcell after its two moves, and what its relaxation went through."""

    cell: Workcell
    first: SimState  # the state after the first move
    second: SimState  # the state after the second
    before: np.ndarray  # u (2n,) before the relaxed increment, mm
    after: tuple  # (u, centres, anchors, contact) just after it was committed
    increment: int  # its index in the log
    end: tuple  # (u, centres, anchors, contact) at the end of the second move
    violation: float  # the log's accepted_violation then, N
    relax_steps: int  # the log's relax_steps then
    steps: list = field(default_factory=list)  # (u, centres, anchors, set) of each damped step
    starts: list = field(default_factory=list)  # u (2n,) at the start of each relaxation
    solves: int = 0  # linear solves (one per Newton iteration) inside the relaxation


@pytest.fixture(scope="module")
def relaxed() -> _Relaxed:
    """The two moves of :func:`_narrower_cell`, watched at the solver's private steps."""
    cell = _narrower_cell()
    sv = cell.solver
    seen: dict = {"steps": [], "starts": [], "solves": 0, "inside": False}
    settle, relax, solve, commit = sv._settle, sv._relax, sv._linear_solve, sv._commit

    def spy_settle(u, centres, anchors, state, damp=None):
        if damp is not None:
            seen["steps"].append((u.copy(), centres.copy(), anchors.copy(), state))
        return settle(u, centres, anchors, state, damp)

    def spy_relax(centres):
        seen["starts"].append(sv.u.copy())
        seen["inside"] = True
        try:
            return relax(centres)
        finally:
            seen["inside"] = False

    def spy_solve(K, rhs):
        seen["solves"] += seen["inside"]
        return solve(K, rhs)

    def spy_commit(u, con, centres, anchors):
        before, count = sv.u.copy(), sv.log.relaxations
        commit(u, con, centres, anchors)
        if count > seen.get("count", 0):
            seen["count"] = count
            seen["before"], seen["increment"] = before, sv.log.increments
            seen["after"] = (sv.u.copy(), sv.centres.copy(), sv.anchors.copy(), sv.contact)

    sv._settle, sv._relax, sv._linear_solve, sv._commit = (
        spy_settle,
        spy_relax,
        spy_solve,
        spy_commit,
    )
    cell.hand.move(TRAVEL)
    first = cell.state
    cell.hand.move(TRAVEL)  # without the relaxation: no equilibrium at 1.375 mm
    del sv._settle, sv._relax, sv._linear_solve, sv._commit
    assert seen.get("count") == 1, "the case no longer relaxes exactly one increment"
    return _Relaxed(
        cell,
        first,
        cell.state,
        seen["before"],
        seen["after"],
        seen["increment"],
        (sv.u.copy(), sv.centres.copy(), sv.anchors.copy(), sv.contact),
        sv.log.accepted_violation,
        sv.log.relax_steps,
        seen["steps"],
        seen["starts"],
        seen["solves"],
    )


def test_a_cycling_set_relaxes_to_an_equilibrium_that_meets_its_contact_conditions(relaxed):
    sv = relaxed.cell.solver
    assert not relaxed.second.lost, relaxed.second.reason
    np.testing.assert_allclose(relaxed.second.travel, 4.0)
    assert relaxed.relax_steps >= 1
    # the relaxed state itself, as committed: accepted with the plain tolerances (no
    # widened hysteresis, no accepted violation)
    _assert_contact_conditions(sv, at=relaxed.after, widen=1.0, slack=0.0)
    assert sv.area_ratios(relaxed.after[0]).min() > 0.0
    # and the end of the move, after further ordinary increments
    _assert_contact_conditions(sv, at=relaxed.end, slack=relaxed.violation)
    assert relaxed.second.penetration < sv.options.max_penetration


def test_each_pseudo_step_starts_from_return_mapped_anchors(relaxed):
    # between pseudo-steps the slipping pairs' anchors are return mapped, as after an
    # increment: every damped step starts with each slipping pair's stick force on
    # its cone's edge, along its slip (steps after a settled one; the first step of a
    # relaxation starts from the committed state, with the tips already moved)
    sv = relaxed.cell.solver
    later = [
        step
        for step in relaxed.steps
        if not any(np.array_equal(step[0], start) for start in relaxed.starts)
    ]
    assert len(later) >= 3
    slipping = 0
    for u, centres, anchors, state in later:
        con = sv._contact(u, centres, anchors, *state)
        slip = con.slip
        slipping += int(slip.sum())
        trial = sv.k_tangent[:, None] * con.gap_t
        cap = sv.mu * np.maximum(con.normal, 0.0)
        np.testing.assert_allclose((con.direction * trial)[slip], cap[slip], rtol=0.0, atol=1e-9)
    assert slipping >= len(later)  # the check saw slipping pairs at every step


def test_a_relaxed_slide_is_logged_and_reported_in_the_state(relaxed):
    sv, second = relaxed.cell.solver, relaxed.second
    (slide,) = sv.log.slides
    change = (relaxed.after[0] - relaxed.before).reshape(-1, 2)
    moved = np.linalg.norm(change, axis=1)
    ring = sv.mesh.boundary
    shift = nonrigid_moves(sv.mesh.nodes[ring] + relaxed.before.reshape(-1, 2)[ring], change[ring])
    assert slide.move == 2 and slide.increment == relaxed.increment
    assert slide.distance == moved.max() and slide.mean == pytest.approx(moved.mean(), rel=1e-12)
    assert slide.shift == shift.max() and slide.node == ring[np.argmax(shift)]
    # a slide of millimetres beyond the rigid motion, not an increment's 1/16 mm
    assert slide.shift > 1.0 and slide.shift <= slide.distance + moved.mean()
    assert slide.cause == "cycling" and slide.slid
    # the tips' travel over the increment: the smallest increment, 1/16 mm
    assert slide.tips == pytest.approx(sv.options.min_increment, rel=1e-9)
    # the relaxation's iterations are all its Newton iterations (one linear solve each)
    assert sv.log.iterations[slide.increment] == relaxed.solves
    assert relaxed.first.slide == 0.0 and relaxed.first.warning == ""
    assert second.slide == slide.distance
    place = int(np.flatnonzero(ring == slide.node)[0])
    assert second.warning.startswith(
        f"the sponge slid: boundary node {place} moved {slide.shift:.3g} mm beyond the "
        f"boundary's rigid motion in one increment of 0.0625 mm (farthest node move "
        f"{slide.distance:.3g} mm, mean {slide.mean:.3g} mm; in move 2"
    )
    assert "relaxed: no equilibrium near the last one" in second.warning


def test_a_fold_after_a_relaxed_slide_names_the_slide(relaxed, monkeypatch):
    # the workcell's wiring: the next move's boundary is taken as folded at the two
    # edges on either side of the slid node's neighbour (the real case,
    # sponge-narrower's convex grasp, takes 5 s to reach its fold); its reason names
    # the slide, not only a finer mesh
    cell = relaxed.cell
    (slide,) = cell.solver.log.slides
    place = int(np.flatnonzero(cell.mesh.boundary == slide.node)[0])
    edges = (place, place + 2)  # nodes place .. place + 3 folded
    monkeypatch.setattr(workcell, "first_self_intersection", lambda contour: edges)
    cell.hand.move(np.full(3, 0.5))
    reason = cell.state.reason
    assert cell.state.lost
    assert reason.startswith(f"the deformed boundary folds over itself at edges {edges[0]} and")
    assert (
        f"after the sponge slid: boundary node {place} moved {slide.shift:.3g} mm beyond "
        "the boundary's rigid motion in one increment of 0.0625 mm (farthest node move"
    ) in reason
    assert "refine the mesh" not in reason


def _ring() -> np.ndarray:
    angle = np.linspace(0.0, 2.0 * np.pi, 40, endpoint=False)
    return 20.0 * np.column_stack([np.cos(angle), np.sin(angle)])


RING_NODES = np.arange(40) * 3 + 5  # the ring's boundary: mesh nodes 5, 8, ..., 122


def _slide(place, distance=4.2, tips=0.0625, cause="cycling", node=None) -> Slide:
    """A relaxed increment moving boundary node ``place`` of the ring (or mesh ``node``)
    by ``distance`` beyond the boundary's rigid motion."""
    node = int(RING_NODES[place]) if node is None else node
    return Slide(3, 5, distance, distance, node, 1.1, tips, cause)


def test_fold_reason_names_a_slide_near_the_fold_only():
    ring = _ring()
    refine = "the deformed boundary folds over itself (refine the mesh)"
    assert fold_reason(ring, ring, [_slide(10)], RING_NODES, 8) == ""
    local = ring.copy()
    local[[10, 11]] = local[[11, 10]]  # two neighbours swapped: edges 9 and 11 cross
    assert fold_reason(local, ring) == refine
    for place in (6, 10, 12, 15, 12 + FOLD_REACH):  # within FOLD_REACH of nodes 9..12
        reason = fold_reason(local, ring, [_slide(30), _slide(place, 2.0)], RING_NODES, 8)
        after = slide_text([_slide(place, 2.0)], RING_NODES, 8)
        assert reason == (
            f"the deformed boundary folds over itself at edges 9 and 11 after {after} "
            "(a fold the slide brought: a finer mesh may fold the same)"
        )
    for far in (9 - FOLD_REACH - 1, 12 + FOLD_REACH + 1, 30):
        assert fold_reason(local, ring, [_slide(far)], RING_NODES, 8) == refine
    # a relaxation that did not slide (a stalled Newton solve: no node moved farther
    # than the tips) and a slid interior node are never blamed, however near
    stalled = _slide(10, distance=0.998, tips=1.0, cause="stalled")
    assert fold_reason(local, ring, [stalled], RING_NODES, 8) == refine
    assert fold_reason(local, ring, [_slide(0, node=4)], RING_NODES, 8) == refine
    # self-contact (edges 0 and 19): named after a slide near either edge only
    pressed = ring.copy()
    pressed[0] = [-25.0, 0.0]  # a node pushed through the far side of the object
    plain = fold_reason(pressed, ring)
    assert plain.endswith("self-contact, which the simulator does not model")
    for place in (38, 2, 17, 22):
        after = slide_text([_slide(place)], RING_NODES, 8)
        assert (
            fold_reason(pressed, ring, [_slide(place)], RING_NODES, 8) == f"{plain}, after {after}"
        )
    assert fold_reason(pressed, ring, [_slide(10), stalled], RING_NODES, 8) == plain
    with pytest.raises(ValueError, match="needs the boundary"):
        fold_reason(local, ring, [_slide(10)])


@pytest.mark.parametrize("folded", [False, True])
def test_fold_reason_checks_its_boundary_and_increments_up_front(folded):
    # checked only when a slide lay near a fold: a simple boundary, or a slide far
    # from the fold, passed any boundary and increments
    ring = _ring()
    contour = ring.copy()
    if folded:
        contour[[10, 11]] = contour[[11, 10]]
    far = [_slide(30)]
    with pytest.raises(ValueError, match="39 nodes for a contour of 40"):
        fold_reason(contour, ring, far, RING_NODES[:-1], 8)
    with pytest.raises(ValueError, match="39 nodes for a contour of 40"):
        fold_reason(contour, ring, (), RING_NODES[:-1], 8)
    with pytest.raises(ValueError, match="boundary must be a non-empty 1-D sequence"):
        fold_reason(contour, ring, far, [1.5] * 40, 8)
    with pytest.raises(ValueError, match="increments are needed with slides"):
        fold_reason(contour, ring, far, RING_NODES)
    with pytest.raises(ValueError, match="increments must be an integer >= 0"):
        fold_reason(contour, ring, far, RING_NODES, -1)
    with pytest.raises(ValueError, match="a slide at increment 5 lies past the log's 5"):
        fold_reason(contour, ring, far, RING_NODES, 5)
    with pytest.raises(ValueError, match="slides must be a sequence of Slide"):
        fold_reason(contour, ring, [object()], RING_NODES, 8)


def test_slide_text_names_the_farthest_slide_and_counts_the_others():
    boundary = np.array([4, 7, 9])
    slides = [
        Slide(1, 0, 0.5, 0.5, 3, 0.1, 0.25, "cycling"),
        Slide(3, 5, 2.25, 2.0, 9, 0.4, 0.0625, "cycling"),
        Slide(3, 6, 2.5, 1.0, 7, 0.2, 0.125, "stalled"),  # moved farther, less beyond rigid
        Slide(4, 7, 3.0, 3.0, 4, 0.9, 3.5, "stalled"),  # farthest, but no farther than the tips
        Slide(4, 8, 5.0, 0.5, 4, 0.9, 1.0, "stalled"),  # a turn: far, but rigidly
    ]
    assert slide_text([], boundary, 7) == ""
    assert slide_text(slides, boundary, 9) == (
        "the sponge slid: boundary node 2 moved 2 mm beyond the boundary's rigid motion in "
        "one increment of 0.0625 mm (farthest node move 2.25 mm, mean 0.4 mm; in move 3, "
        "3 increments ago; relaxed: no equilibrium near the last one; 2 more slides)"
    )
    assert slide_text(slides[:1], boundary, 1) == (
        "the sponge slid: interior node 3 moved 0.5 mm beyond the boundary's rigid motion "
        "in one increment of 0.25 mm (farthest node move 0.5 mm, mean 0.1 mm; in move 1; "
        "relaxed: no equilibrium near the last one)"
    )
    assert slide_text(slides[2:4], boundary, 8) == (
        "the sponge slid: boundary node 1 moved 1 mm beyond the boundary's rigid motion in "
        "one increment of 0.125 mm (farthest node move 2.5 mm, mean 0.2 mm; in move 3, "
        "1 increment ago; relaxed: Newton stalled on a nearly singular tangent)"
    )
    assert slide_text(slides[3:], boundary, 9) == ""


def test_slide_text_refuses_a_slide_past_the_log():
    # a slide at increment 5 of a log of 0 increments read "-6 increment ago"
    slide = Slide(3, 5, 4.2, 4.2, 10, 1.1, 0.0625, "cycling")
    for increments in (0, 5):
        with pytest.raises(ValueError, match="a slide at increment 5 lies past the log's"):
            slide_text([slide], [10, 27], increments)
    assert "ago" not in slide_text([slide], [10, 27], 6)  # the last increment
    assert "in move 3, 1 increment ago;" in slide_text([slide], [10, 27], 7)


@pytest.mark.parametrize(
    "slides", [[object()], None, "slides", (sl for sl in ()), [_slide(1), None], 3]
)
def test_slide_text_and_fold_reason_refuse_what_is_no_sequence_of_slides(slides):
    ring = _ring()
    with pytest.raises(ValueError, match="slides must be a sequence of Slide"):
        slide_text(slides, RING_NODES, 8)
    with pytest.raises(ValueError, match="slides must be a sequence of Slide"):
        fold_reason(ring, ring, slides, RING_NODES, 8)


@pytest.mark.parametrize("boundary", [[10, 27, 30], (10, 27, 30), np.array([10, 27, 30])])
def test_slide_text_reads_any_sequence_of_boundary_nodes(boundary):
    # a list gave "interior node 27" (a list == int is False), the array "boundary node 1"
    text = slide_text([Slide(3, 5, 4.3, 4.2, 27, 1.1, 0.0625, "cycling")], boundary, 20)
    assert text.startswith("the sponge slid: boundary node 1 moved 4.2 mm beyond the boundary's")


@pytest.mark.parametrize(
    "boundary", [[], [[10, 27, 30]], [10.0, 27.0], ["10", "27"], 27, None, [True, False]]
)
def test_slide_text_refuses_what_is_no_list_of_node_indices(boundary):
    with pytest.raises(ValueError, match="boundary must be a non-empty 1-D sequence"):
        slide_text([Slide(3, 5, 4.3, 4.2, 27, 1.1, 0.0625, "cycling")], boundary, 20)


@pytest.mark.parametrize("increments", [-1, 2.5, "3", None])
def test_slide_text_refuses_a_bad_increment_count(increments):
    with pytest.raises(ValueError, match="increments must be an integer >= 0"):
        slide_text([], [1, 2], increments)


@pytest.mark.parametrize("cause", ["slid", ["cycling"], None, 3])
def test_a_slide_knows_only_the_two_causes(cause):
    # a list raised a raw TypeError (unhashable)
    with pytest.raises(ValueError, match="cause must be one of"):
        Slide(3, 5, 4.3, 4.2, 27, 1.1, 0.0625, cause)


GOOD = dict(move=3, increment=5, distance=4.3, shift=4.2, node=27, mean=1.1, tips=0.0625)


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        *[
            (name, value, "must be a finite non-negative number")
            for name in ("distance", "shift", "mean", "tips")
            for value in (float("nan"), float("inf"), -0.5, "1.0", None, True)
        ],
        *[
            (name, value, "must be an integer >=")
            for name in ("move", "increment", "node")
            for value in (2.5, "3", None, -1, True)
        ],
        ("move", 0, "must be an integer >= 1"),
    ],
)
def test_a_slide_refuses_bad_numbers(name, value, message):
    with pytest.raises(ValueError, match=f"^{name} {message}"):
        Slide(**{**GOOD, name: value}, cause="cycling")


def test_a_slide_stores_plain_numbers():
    slide = Slide(np.int64(3), np.int64(5), np.float32(4.5), 4, np.int32(27), 1, 0.25, "stalled")
    assert (slide.move, slide.increment, slide.node) == (3, 5, 27)
    assert all(type(v) is int for v in (slide.move, slide.increment, slide.node))
    assert all(type(v) is float for v in (slide.distance, slide.shift, slide.mean, slide.tips))
    assert slide.slid and not Slide(**{**GOOD, "shift": 0.0625}, cause="cycling").slid


def test_nonrigid_moves_removes_a_rigid_motion_and_keeps_a_stretch():
    rng = np.random.default_rng(7)
    for _ in range(20):
        points = rng.normal(scale=20.0, size=(30, 2))
        angle, shift = rng.uniform(-1.0, 1.0), rng.normal(scale=5.0, size=2)
        c, s = np.cos(angle), np.sin(angle)
        turned = points @ np.array([[c, s], [-s, c]]) + shift
        assert nonrigid_moves(points, turned - points).max() < 1e-9
        # turned far (points move up to tens of mm), one point pulled 0.5 mm further
        pulled = turned.copy()
        pulled[4] += [0.3, 0.4]
        left = nonrigid_moves(points, pulled - points)
        assert 0.4 < left[4] <= 0.5 + 1e-9 and np.argmax(left) == 4
    # a square stretched by 1 mm at each corner: no rotation fits better than none
    square = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]) * 10.0
    np.testing.assert_allclose(nonrigid_moves(square, square / 10.0), 1.0, rtol=1e-12)
    assert nonrigid_moves([[1.0, 2.0]], [[3.0, 4.0]]).tolist() == [0.0]
    with pytest.raises(ValueError, match="must both be"):
        nonrigid_moves(square, square[:3])
    with pytest.raises(ValueError, match="finite"):
        nonrigid_moves(square, square * np.nan)


def test_a_relaxation_out_of_steps_stops_at_the_last_equilibrium_and_says_so():
    cell = _narrower_cell(max_relax=2)
    cell.hand.move(TRAVEL)
    with pytest.raises(
        SimulationError,
        match=r"did not settle; the relaxation reached no equilibrium in 2 steps \(viscous",
    ):
        cell.hand.move(TRAVEL)
    sv = cell.solver
    assert "active set did not settle" in cell.state.reason
    # the two pseudo-steps settled, but a failed relaxation counts nothing
    assert sv.log.relaxations == sv.log.relax_steps == 0 and not sv.log.slides
    assert not cell.state.slide and not cell.state.warning
    travel = np.einsum("kd,kd->k", sv.centres - cell.start, cell.push)
    assert 2.0 < travel.max() < 4.0  # the last increment reached, not the target
    _assert_contact_conditions(sv)


@pytest.mark.parametrize("name", ["max_newton", "max_updates", "max_relax"])
@pytest.mark.parametrize("value", [1, 0, -3, 2.7, 5.0, float("inf"), float("nan"), None, "5", True])
def test_iteration_counts_must_be_integers_of_at_least_two(name, value):
    # inf gave a raw OverflowError, None a TypeError, nan a ValueError of int(); "5"
    # and 2.7 were accepted (and failed later, or ran 2 steps)
    with pytest.raises(ValueError, match=rf"^{name} must be an integer >= 2, received "):
        SolverOptions(**{name: value})


@pytest.mark.parametrize("value", [2, 60, np.int64(7)])
def test_iteration_counts_of_two_or_more_are_accepted(value):
    opts = SolverOptions(max_newton=value, max_updates=value, max_relax=value)
    assert opts.max_newton == opts.max_updates == opts.max_relax == value
    assert all(type(v) is int for v in (opts.max_newton, opts.max_updates, opts.max_relax))


def test_an_unsigned_iteration_count_is_stored_as_an_int():
    # np.uint8(255) was kept: range(1, max_newton + 1) overflowed to no iteration at all
    opts = SolverOptions(max_newton=np.uint8(255))
    assert type(opts.max_newton) is int and opts.max_newton + 1 == 256


def test_a_stalled_newton_solve_relaxes_to_the_equilibrium_newton_reaches_with_more_steps():
    # two tips squeeze a 40 x 20 mm box by 2 mm each; with two Newton iterations per
    # set and no cutting (1 mm increments only) every increment stalls, and the
    # relaxation must land on the equilibrium that plain Newton reaches (all sticking)
    radius = 11.5
    start = np.array([[-20.0 - radius - 0.01, 0.0], [20.0 + radius + 0.01, 0.0]])
    move = start + np.array([[2.0, 0.0], [-2.0, 0.0]])
    stalled = solver(box(40.0, 20.0), 4.0, radius, start, max_newton=2, min_increment=1.0)
    stalled.advance(move)  # without the relaxation: "Newton did not converge"
    plain = solver(box(40.0, 20.0), 4.0, radius, start)
    plain.advance(move)
    assert plain.log.relaxations == 0
    assert stalled.log.relaxations == stalled.log.increments == 2
    np.testing.assert_array_equal(stalled.contact.active, plain.contact.active)
    np.testing.assert_array_equal(stalled.contact.slip, plain.contact.slip)
    np.testing.assert_allclose(stalled.u, plain.u, rtol=0.0, atol=1e-5)
    _assert_contact_conditions(stalled)
    # logged with its cause, but no slide: no boundary node moved farther than the tips
    # (1 mm) beyond a rigid motion, so nothing is reported and no later fold is blamed
    assert [sl.cause for sl in stalled.log.slides] == ["stalled", "stalled"]
    assert [sl.tips for sl in stalled.log.slides] == pytest.approx([1.0, 1.0], rel=1e-12)
    assert not any(sl.slid for sl in stalled.log.slides)
    ring = stalled.mesh.boundary
    assert slide_text(stalled.log.slides, ring, stalled.log.increments) == ""
    place = int(np.flatnonzero(ring == stalled.log.slides[-1].node)[0])
    with pytest.MonkeyPatch.context() as patch:  # a fold right at its farthest node
        patch.setattr(workcell, "first_self_intersection", lambda contour: (place, place + 1))
        reason = fold_reason(
            stalled.positions[ring], stalled.mesh.nodes[ring], stalled.log.slides, ring, 2
        )
    assert reason == "the deformed boundary folds over itself (refine the mesh)"


def test_a_stalled_newton_solve_that_turns_the_sponge_is_no_slide():
    # two tips turning a 40 x 20 mm box (a couple: one pushes up at the bottom left,
    # the other down at the top right, 2 mm each): with two Newton iterations per set
    # and 1 mm increments only, both increments stall and are relaxed to the state
    # plain Newton reaches; the nodes far from the pivot move farther than the tips
    # (1.23 and 1.41 mm against 1 mm), which was reported as a slide, but rigidly
    radius = 11.5
    start = np.array([[-18.0, -10.0 - radius - 0.01], [18.0, 10.0 + radius + 0.01]])
    move = start + np.array([[0.0, 2.0], [0.0, -2.0]])
    stalled = solver(box(40.0, 20.0), 4.0, radius, start, max_newton=2, min_increment=1.0)
    stalled.advance(move)
    plain = solver(box(40.0, 20.0), 4.0, radius, start, min_increment=1.0, max_increment=1.0)
    plain.advance(move)
    assert plain.log.relaxations == 0 and plain.log.increments == 2
    assert stalled.log.relaxations == stalled.log.increments == 2
    np.testing.assert_array_equal(stalled.contact.active, plain.contact.active)
    np.testing.assert_array_equal(stalled.contact.slip, plain.contact.slip)
    np.testing.assert_allclose(stalled.u, plain.u, rtol=0.0, atol=1e-4)
    slides = stalled.log.slides
    assert [sl.cause for sl in slides] == ["stalled", "stalled"]
    assert all(sl.distance > sl.tips for sl in slides)  # farther than the tips ...
    assert not any(sl.slid for sl in slides)  # ... but as the box turns
    # the figure is the boundary's move beyond its best rigid fit, recomputed here
    ring = stalled.mesh.boundary
    again = solver(box(40.0, 20.0), 4.0, radius, start, max_newton=2, min_increment=1.0)
    again.advance(start + 0.5 * (move - start))
    before, u = again.positions[ring], again.u.reshape(-1, 2)[ring]
    again.advance(move)
    change = again.u.reshape(-1, 2)[ring] - u
    np.testing.assert_allclose(stalled.u, again.u, rtol=0.0, atol=1e-12)
    assert again.log.slides[-1].shift == nonrigid_moves(before, change).max() == slides[-1].shift
    assert np.linalg.norm(change, axis=1).max() > 10.0 * slides[-1].shift
    assert slide_text(slides, ring, stalled.log.increments) == ""


def test_a_stalled_newton_relaxation_in_the_workcell_is_no_slide(monkeypatch):
    # the sponge-narrower cell with two Newton iterations and 1 mm increments only:
    # its first 1 mm increment stalls and is relaxed (boundary node 27 moves 0.58 mm
    # while the tips move 1 mm, and no boundary node more than 0.54 mm beyond the
    # boundary's rigid motion); the state carries no slide, and a fold at edges 26
    # and 28 (taken as found), or right at the node that moved most beyond the rigid
    # motion, keeps the mesh's wording
    monkeypatch.setattr(workcell, "first_self_intersection", lambda contour: (26, 28))
    cell = _narrower_cell(max_newton=2, min_increment=1.0)
    cell.hand.move(np.full(3, 1.0))
    (relax,) = cell.solver.log.slides
    ring = cell.mesh.boundary
    assert relax.cause == "stalled" and not relax.slid and 0.0 < relax.shift < relax.tips
    moved = np.linalg.norm(cell.solver.u.reshape(-1, 2), axis=1)  # from rest: one increment
    assert relax.distance == pytest.approx(moved.max(), rel=1e-12)
    assert moved[ring[27]] == relax.distance  # near the fold at 26 / 28
    place = int(np.flatnonzero(ring == relax.node)[0])
    monkeypatch.setattr(workcell, "first_self_intersection", lambda contour: (place - 1, place + 1))
    log = cell.solver.log
    assert (
        fold_reason(cell.state.contour, cell.mesh.nodes[ring], log.slides, ring, log.increments)
        == "the deformed boundary folds over itself (refine the mesh)"
    )
    state = cell.state
    assert state.slide == 0.0 and state.warning == ""
    assert state.lost
    assert state.reason == "the deformed boundary folds over itself (refine the mesh)"


@pytest.mark.parametrize("damped", [False, True])
def test_only_an_accepted_cycle_state_raises_the_logged_violation(damped):
    # a set that comes back at every update (the update stubbed to report a change
    # with a violation of 0.01 N) is settled by its least-violating state; that is
    # an increment's equilibrium undamped, but only a pseudo-step inside _relax damped
    sv = solver(box(40.0, 20.0), 4.0, 11.5, [[0.0, 100.0]])
    state = (sv.contact.active, sv.contact.slip, sv.contact.direction)

    def cycling(con, anchors, single=False, widen=1.0):
        sv._violation = 0.01
        return state, True

    sv._update_set = cycling
    damp = (np.ones_like(sv.u), sv.u.copy()) if damped else None
    u, _, _, _ = sv._settle(sv.u.copy(), sv.centres, sv.anchors.copy(), state, damp)
    np.testing.assert_array_equal(u, 0.0)  # nothing loads the sponge
    assert sv.log.accepted_violation == (0.0 if damped else 0.01)


def test_the_corner_that_rolls_off_a_tip_in_the_convex_grasp_is_a_slide_blamed_for_the_fold():
    # the real case: sponge-narrower under the convex planner's grasp (6 mm mesh),
    # whose boundary node 27 rolls off a tip, 4.24 mm in an increment of 1/16 mm
    # (2.33 mm of it beyond the boundary's rigid motion); the fold it brings at edges
    # 26 and 28 is named after it, not "refine the mesh"
    run = run_control(
        scenario("default", "sponge-narrower").task(),
        method="convex",
        seed=derived_seed(0, "sponge-narrower", "workcell"),
        mesh_size=6.0,
        steps=30,
    )
    assert run.result.stop == "grasp-lost" and run.result.steps == 14
    reason = run.result.reason
    assert (
        "the deformed boundary folds over itself at edges 26 and 28 after the sponge slid: "
        "boundary node 27 moved 2.33 mm beyond the boundary's rigid motion in one increment "
        "of 0.0625 mm (farthest node move 4.24 mm, mean 1.1 mm; in move 6, 14 increments "
        "ago; relaxed: Newton stalled on a nearly singular tangent) (a fold the slide "
        "brought: a finer mesh may fold the same)"
    ) in reason
    assert "refine the mesh" not in reason
