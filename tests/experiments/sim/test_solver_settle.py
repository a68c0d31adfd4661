"""The solver reaches an equilibrium where the active set cycles: the relaxation of a slide.

The case is the heuristic planner's grasp of the default suite's sponge-narrower (the
19:28 comparison sweep, 6 mm mesh): in its second 2 mm squeeze, at 1.375 mm, the
fingertip F2 holds the sponge's top face through boundary nodes 41 and 42 only. Node
42 opened penetrates the tip by 0.49 mm, joined it sticks outside its cone, slipping it
turns tensile: the active set cycled open / stick / slip at every increment down to
1/16 mm and the move ended in "no equilibrium (the active set did not settle)".
"""

import numpy as np
import pytest

from experiments.sim import SimulationError, SolverOptions, Workcell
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


def _assert_contact_conditions(sv) -> None:
    """The solver's state is an equilibrium whose set meets its contact conditions.

    Recomputed from the state (displacement, tips, anchors, set), with the widest
    tolerances the active set may use (``contact_tol`` and ``cone_tol`` doubled three
    times) plus any violation the solver logged as accepted.
    """
    opts = sv.options
    state = (sv.contact.active, sv.contact.slip, sv.contact.direction)
    r, _, con = sv._residual(sv.u, sv.centres, sv.anchors, state, False)
    assert np.abs(r).max() <= opts.force_tol
    tol = 8.0 * opts.contact_tol + sv.log.accepted_violation
    band = 8.0 * opts.cone_tol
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


def test_a_cycling_set_relaxes_to_an_equilibrium_that_meets_its_contact_conditions():
    cell = _narrower_cell()
    cell.hand.move(TRAVEL)
    cell.hand.move(TRAVEL)  # without the relaxation: no equilibrium at 1.375 mm
    sv = cell.solver
    assert not cell.state.lost, cell.state.reason
    np.testing.assert_allclose(cell.hand.positions(), 4.0)
    assert sv.log.relaxations >= 1 and sv.log.relax_steps >= sv.log.relaxations
    _assert_contact_conditions(sv)
    assert sv.area_ratios().min() > 0.0
    assert cell.state.penetration < sv.options.max_penetration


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
    travel = np.einsum("kd,kd->k", sv.centres - cell.start, cell.push)
    assert 2.0 < travel.max() < 4.0  # the last increment reached, not the target
    _assert_contact_conditions(sv)


def test_max_relax_below_two_is_refused():
    with pytest.raises(ValueError, match="max_relax must be at least 2"):
        SolverOptions(max_relax=1)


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
