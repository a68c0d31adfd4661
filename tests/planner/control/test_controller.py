"""ShapeController on a kinematic stand-in: reduction, stopping rules, bounds, determinism."""

from functools import cache

import numpy as np
import pytest

from experiments.scenarios import canonical_tasks
from planner import Task, plan
from planner.control import ControlResult, ShapeController, contour_error
from planner.control.correspondence import polar_features
from planner.control.jacobian import contacts_on_contour, dr_jacobian
from planner.convex.reshaping import default_stiffness
from tests.planner.control.fakes import LinearHand, ReportingHand
from vision.scene import ellipse

K = default_stiffness(23.0)


@cache
def _heart():
    task = canonical_tasks()["sponge-heart"]
    return task, plan(task).best


@cache
def _ellipse_grasp():
    """A grasp on ellipse(40, 30), planned toward a squeezed ellipse (the tasks that use
    it have targets no grasp is planned for: the object itself, a larger ellipse)."""
    return plan(Task(ellipse(40, 30), ellipse(40, 22))).best


def _run(hand, controller="diminishing-rigidity", **options):
    task, grasp = _heart()
    return ShapeController(hand, hand.observer, task, grasp, controller=controller, **options).run()


@pytest.mark.parametrize("controller", ["diminishing-rigidity", "adaptive"])
def test_both_controllers_reduce_the_error_of_a_matching_model(controller):
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K)
    result = _run(hand, controller)
    assert isinstance(result, ControlResult)
    assert result.reduction > 0.4
    # the observed error is the contour error of what the observer returned
    assert result.final_error == pytest.approx(contour_error(hand.contour(), task.target))
    assert result.errors.shape == (result.steps + 1,)
    assert result.travels.shape == (result.steps + 1, 3)
    assert set(result.timings) == {"tracking", "correspondence", "jacobian", "qp", "hand", "frame"}
    assert all(v.shape == (result.steps,) for v in result.timings.values())
    assert result.stop in ("tolerance", "stalled", "no-step", "budget")


@pytest.mark.parametrize("retract", [False, True])
def test_travels_stay_in_the_stroke_and_steps_in_their_limit(retract):
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K, rigid=0.5)
    result = _run(hand, "adaptive", max_step=1.5, retract=retract)
    assert np.all(result.commands >= (-1.5 - 1e-12 if retract else 0.0))
    assert retract == bool(np.any(result.commands < 0.0))
    assert np.all(result.commands <= 1.5 + 1e-12)
    assert np.all((result.travels >= 0.0) & (result.travels <= hand.stroke + 1e-12))
    assert np.allclose(np.cumsum(result.commands, axis=0), result.travels[1:])


def test_adaptive_model_predicts_the_observed_motion_better_than_its_prior():
    # the fingers drag the whole contour along (a loose support): half the motion is rigid,
    # which the diminishing-rigidity prior does not know
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K, rigid=0.5)
    start = hand.fingertips()
    ctrl = ShapeController(hand, hand.observer, task, grasp, controller="adaptive", max_steps=25)
    result = ctrl.run()
    dr = _run(LinearHand(task, grasp, K, rigid=0.5), "diminishing-rigidity", max_steps=25)
    assert result.final_error <= dr.final_error + 1e-9
    prior = dr_jacobian(
        polar_features(hand.x0, task.centre, ctrl.angles),
        contacts_on_contour(hand.x0, start),
        grasp.push_directions,
        K,
    )
    dq = hand.moves[-1]
    before = hand.x0 + (hand.A @ (hand.q - dq)).reshape(-1, 2)
    motion = (
        polar_features(hand.contour(), task.centre, ctrl.angles)
        - polar_features(before, task.centre, ctrl.angles)
    ).ravel()
    learnt_miss = np.linalg.norm(ctrl.model.model @ dq - motion)
    prior_miss = np.linalg.norm(prior @ dq - motion)
    assert learnt_miss < 0.8 * prior_miss


def test_stops_at_once_when_the_target_is_reached():
    task = Task(ellipse(40, 30), ellipse(40, 30))
    grasp = _ellipse_grasp()
    hand = LinearHand(task, grasp, K)
    result = ShapeController(hand, hand.observer, task, grasp).run()
    assert result.stop == "tolerance" and result.steps == 0 and hand.moves == []


def test_stops_at_the_step_budget():
    task, grasp = _heart()
    result = _run(LinearHand(task, grasp, K), max_steps=2, tolerance=1e-6)
    assert result.stop == "budget" and result.steps == 2
    assert "step budget of 2 steps used" in result.reason
    one = _run(LinearHand(task, grasp, K), max_steps=1, tolerance=1e-6)
    assert one.stop == "budget" and "step budget of 1 step used" in one.reason


def test_stops_when_nothing_moves():
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K)
    hand.A[:] = 0.0
    result = _run(hand, patience=3)
    assert result.stop == "stalled" and result.steps == 3
    assert "no improvement" in result.reason


def test_stops_when_no_push_helps():
    # a target larger all round: every feature would have to be pulled out
    task = Task(ellipse(40, 30), ellipse(48, 38))
    grasp = _ellipse_grasp()
    hand = LinearHand(task, grasp, K)
    result = ShapeController(hand, hand.observer, task, grasp).run()
    assert result.stop == "no-step" and result.steps == 0


def test_stops_when_the_hand_reports_the_grasp_lost():
    task, grasp = _heart()
    hand = ReportingHand(task, grasp, K, lose_after=2)
    result = _run(hand, tolerance=1e-6)
    assert result.stop == "grasp-lost" and result.steps == 2
    assert "F1 slipped" in result.reason
    assert result.status[0] == ("stick", "stick", "stick")
    assert result.status[-1] == ("slip", "stick", "stick")
    assert np.allclose(result.normal_force[-1], [1, 2, 3])


def test_driver_without_contact_reports_gives_nan_forces():
    task, grasp = _heart()
    result = _run(LinearHand(task, grasp, K), max_steps=1)
    assert result.status == [None, None]
    assert np.isnan(result.normal_force).all()


def test_cvxpy_and_fast_steps_give_the_same_loop():
    task, grasp = _heart()
    a = _run(LinearHand(task, grasp, K), "adaptive", max_steps=6, qp="fast")
    b = _run(LinearHand(task, grasp, K), "adaptive", max_steps=6, qp="cvxpy")
    assert a.steps == b.steps
    assert np.abs(a.commands - b.commands).max() < 1e-6


def test_runs_are_bit_identical():
    task, grasp = _heart()
    a = _run(LinearHand(task, grasp, K, rigid=0.3), "adaptive", max_steps=8)
    b = _run(LinearHand(task, grasp, K, rigid=0.3), "adaptive", max_steps=8)
    assert np.array_equal(a.commands, b.commands)
    assert np.array_equal(a.errors, b.errors)
    assert a.reason == b.reason


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"controller": "pid"}, "controller must be one of"),
        ({"speed": 3}, "unknown control options"),
        ({"gain": 1.5}, "gain"),
        ({"max_step": 0.0}, "max_step"),
        ({"qp": "osqp"}, "qp must be"),
        ({"features": 4}, "at least 8"),
        ({"qp": "cvxpy", "reg": 0.0}, "reg > 0"),
        ({"correspondence": "nearest"}, "correspondence must be one of"),
        ({"max_steps": 2.5}, "max_steps must be an integer"),
        ({"patience": True}, "patience must be an integer"),
        ({"retract": "yes"}, "retract must be True or False"),
        ({"trust_region": 1}, "trust_region must be True or False"),
    ],
)
def test_bad_options(kwargs, match):
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K)
    with pytest.raises(ValueError, match=match):
        ShapeController(hand, hand.observer, task, grasp, **kwargs)


def test_bad_collaborators():
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K)
    with pytest.raises(ValueError, match="HandDriver"):
        ShapeController(object(), hand.observer, task, grasp)
    with pytest.raises(ValueError, match="callable"):
        ShapeController(hand, None, task, grasp)
    with pytest.raises(ValueError, match="planner.Task"):
        ShapeController(hand, hand.observer, "heart", grasp)
    bad = ShapeController(hand, lambda tips, r: np.zeros(3), task, grasp)
    with pytest.raises(ValueError, match="observer must return"):
        bad.run()


class _FailingHand(LinearHand):
    def move(self, displacements):
        if len(self.moves) == 2:
            half = 0.5 * np.asarray(displacements, float)
            super().move(half)
            raise RuntimeError("no equilibrium at the smallest increment")
        super().move(displacements)


def test_a_failed_move_stops_the_loop_and_keeps_what_happened():
    task, grasp = _heart()
    hand = _FailingHand(task, grasp, K)
    result = _run(hand, "adaptive", tolerance=1e-6)
    assert result.stop == "hand-error" and result.steps == 3
    assert "no equilibrium" in result.reason
    # the recorded travel is what the hand reports (half of the last command)
    assert np.allclose(result.travels[-1], hand.q)
    assert np.allclose(result.travels[-1] - result.travels[-2], 0.5 * result.commands[-1])


def test_trust_region_halves_the_step_after_a_step_that_made_things_worse():
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K)
    hand.A *= -1.0  # pushing moves the contour outward: every step makes the error grow
    result = _run(hand, "diminishing-rigidity", patience=4, max_step=2.0, retract=False)
    assert result.stop == "stalled" and result.steps == 4
    assert np.allclose(result.step_limits, [1.0, 0.5, 0.25, 0.125])
    assert np.allclose(np.abs(result.commands).max(axis=1), [2.0, 1.0, 0.5, 0.25])
    fixed = _run(LinearHand(task, grasp, K), "diminishing-rigidity", max_steps=3)
    assert np.allclose(fixed.step_limits, 2.0)
    off = _run(hand.__class__(task, grasp, K), trust_region=False, max_steps=3, retract=False)
    assert np.allclose(off.step_limits, 2.0)


def _failing_observer(hand, after):
    """The hand's observer, raising as a camera that cannot render does after ``after`` calls."""
    calls = []

    def observe(tips, radius):
        calls.append(1)
        if len(calls) > after:
            raise ValueError("object_mm intersects itself")
        return hand.observer(tips, radius)

    return observe


def test_a_failed_observation_after_a_lost_grasp_stops_as_grasp_lost():
    """Regression: the workcell's camera cannot render a folded sponge, and the error left
    run_control from deep inside render_scene; the loop now stops and says why."""
    task, grasp = _heart()
    hand = ReportingHand(task, grasp, K, lose_after=2)
    ctrl = ShapeController(hand, _failing_observer(hand, 2), task, grasp, tolerance=1e-6)
    result = ctrl.run()
    assert result.stop == "grasp-lost"
    assert "F1 slipped" in result.reason and "intersects itself" in result.reason
    assert result.steps == 1 and len(hand.moves) == 2  # the unobserved move is not a step


def test_a_failed_observation_with_the_grasp_held_stops_as_observation_lost():
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K)
    ctrl = ShapeController(hand, _failing_observer(hand, 3), task, grasp, tolerance=1e-6)
    result = ctrl.run()
    assert result.stop == "observation-lost" and "intersects itself" in result.reason
    assert result.steps == 2 and result.errors.shape == (3,)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_non_finite_observation_after_a_move_stops_as_observation_lost(bad):
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K)
    calls = {"n": 0}

    def observe(tips, radius):
        calls["n"] += 1
        contour = hand.observer(tips, radius)
        if calls["n"] >= 3:
            contour[7] = bad
        return contour

    result = ShapeController(hand, observe, task, grasp, tolerance=1e-6).run()
    assert result.stop == "observation-lost"
    assert "NaN or infinite coordinates at 1 of" in result.reason
    assert result.steps == 1 and result.errors.shape == (2,) and np.isfinite(result.errors).all()


def test_a_non_finite_first_observation_is_refused_with_its_cause():
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K)

    def observe(tips, radius):
        contour = hand.observer(tips, radius)
        contour[0] = np.nan
        return contour

    ctrl = ShapeController(hand, observe, task, grasp)
    with pytest.raises(ValueError, match="NaN or infinite coordinates at 1 of 400"):
        ctrl.run()


def test_the_adaptive_model_learns_a_finger_that_drags_the_object():
    # F3 slides the whole contour along its push (a loose support there): the
    # diminishing-rigidity prior expects a local dent
    task, grasp = _heart()
    results = {}
    for controller in ("diminishing-rigidity", "adaptive"):
        hand = LinearHand(task, grasp, K)
        hand.A[:, 2] = np.tile(hand.push[2], hand.x0.shape[0])
        results[controller] = _run(hand, controller, tolerance=1e-6)
    dr, ad = results["diminishing-rigidity"], results["adaptive"]
    assert "returned" not in ad.reason  # its moves back are the model's steps
    assert ad.commands[:, 2].min() < -0.1
    assert ad.final_error < dr.final_error - 0.3
    hand = LinearHand(task, grasp, K)
    hand.A[:, 2] = np.tile(hand.push[2], hand.x0.shape[0])
    pushing = _run(hand, "adaptive", retract=False, tolerance=1e-6)
    assert np.all(pushing.commands >= 0.0)
    assert pushing.final_error > ad.final_error


def test_a_stalled_retracting_loop_returns_to_its_best_travels():
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K)
    hand.A *= -1.0  # every push makes the error grow; the fixed model keeps pushing
    result = _run(hand, "diminishing-rigidity", retract=True, patience=4)
    assert result.stop == "stalled"
    assert "returned to the travels of step 0" in result.reason
    assert result.travels[4].max() > 3.0  # where it had got to when it stalled
    assert np.allclose(result.travels[-1], 0.0, atol=1e-3)
    assert result.final_error == pytest.approx(result.initial_error, abs=1e-2)
    assert np.abs(result.commands[4:]).max() <= 2.0 + 1e-12  # back within the step limit
    assert result.step_limits.shape == (result.steps,)
    assert not result.returning[:4].any() and result.returning[4:].all()
    assert np.allclose(result.step_limits[4:], 2.0)  # a return move's limit is max_step
    assert result.step_time.shape == (4,)  # the return's moves are no controller steps


def test_a_retracting_loop_that_uses_its_budget_ends_at_its_best_travels():
    task, grasp = _heart()
    hand = LinearHand(task, grasp, K)
    hand.A *= -1.0
    result = _run(hand, "diminishing-rigidity", max_steps=3)
    assert result.stop == "budget" and "returned to the travels of step 0" in result.reason
    assert result.steps > 3 and np.allclose(result.travels[-1], 0.0, atol=1e-3)
    pushing = _run(LinearHand(task, grasp, K), max_steps=3, retract=False)
    assert pushing.steps == 3 and "returned" not in pushing.reason


class _StuckHand(LinearHand):
    """F1 silently refuses to move back (a blocked finger that raises nothing)."""

    def move(self, displacements):
        d = np.array(displacements, float)
        d[0] = max(d[0], 0.0)
        super().move(d)


class _FailingReturnHand(LinearHand):
    """Fails the first move that takes a finger back."""

    def move(self, displacements):
        if np.min(displacements) < 0.0:
            raise RuntimeError("no equilibrium at the smallest increment")
        super().move(displacements)


def _worsening(cls=LinearHand, **kwargs):
    task, grasp = _heart()
    hand = cls(task, grasp, K, **kwargs)
    hand.A *= -1.0  # every push makes the error grow; the fixed model keeps pushing
    return hand


def test_the_return_ends_when_the_hand_comes_no_closer():
    result = _run(_worsening(_StuckHand), "diminishing-rigidity", patience=4)
    assert result.stop == "stalled" and "did not come closer" in result.reason
    assert result.returning.sum() <= 2 + 2  # ceil(3.75 mm / 2 mm) + 2 at the most
    assert result.step_limits.shape == (result.steps,)


def test_a_failure_or_a_lost_grasp_during_the_return_is_the_stop():
    failed = _run(_worsening(_FailingReturnHand), "diminishing-rigidity", patience=4)
    assert failed.stop == "hand-error" and "while returning" in failed.reason
    assert failed.step_limits.shape == (failed.steps,) and failed.returning[-1]
    lost = _run(_worsening(ReportingHand, lose_after=5), "diminishing-rigidity", patience=4)
    assert lost.stop == "grasp-lost" and "while returning" in lost.reason
    assert "F1 slipped" in lost.reason and lost.returning.sum() == 1


def test_a_grasp_lost_on_the_stalling_step_stops_as_lost_without_a_return():
    hand = _worsening(ReportingHand, lose_after=4)
    result = _run(hand, "diminishing-rigidity", patience=4)
    assert result.stop == "grasp-lost" and "F1 slipped" in result.reason
    assert result.steps == 4 and len(hand.moves) == 4 and not result.returning.any()


def test_the_step_follows_the_chosen_correspondence():
    from planner.control.correspondence import closest_point_residuals, polar_residuals
    from planner.control.step import normal_equations, solve_step_fast, step_bounds

    task, grasp = _heart()
    commands = {}
    for kind in ("closest", "polar"):
        hand = LinearHand(task, grasp, K)
        ctrl = ShapeController(
            hand, hand.observer, task, grasp, correspondence=kind, max_step=20.0
        )  # a box wide enough that the two steps are not both clipped
        contour, tips = hand.contour(), hand.fingertips()
        features = polar_features(contour, task.centre, ctrl.angles)
        command, _ = ctrl.step_command(features, tips, contour, np.zeros(3))
        jac = dr_jacobian(features, contacts_on_contour(contour, tips), grasp.push_directions, K)
        res = (
            closest_point_residuals(features, task.target)
            if kind == "closest"
            else polar_residuals(features, polar_features(task.target, task.centre, ctrl.angles))
        )
        hessian, rhs = normal_equations(
            res.stack(jac), res.displacement, res.weights, 0.5, ctrl.options.ridge
        )
        lo, hi = step_bounds(np.zeros(3), hand.stroke, 20.0, True)
        assert np.allclose(command, solve_step_fast(hessian, rhs, lo, hi), atol=1e-12)
        commands[kind] = command
    assert not np.allclose(commands["closest"], commands["polar"], atol=1e-3)


def test_the_grasp_of_another_object_is_refused():
    """A grasp planned for another sponge would push at points the object does not have."""
    task, grasp = _heart()
    other = canonical_tasks()["round-heart"]
    hand = LinearHand(task, grasp, K)
    with pytest.raises(ValueError, match="initial contour"):
        ShapeController(hand, hand.observer, other, grasp)


def test_an_object_not_star_shaped_about_the_centre_is_said_to_be():
    """The polar features are each ray's outermost crossing: across a concavity they show
    an outline the object does not have, and the result says how far it lies."""
    from experiments.suites import scenario
    from planner.control.controller import FEATURE_GAP_WARN

    task, grasp = _heart()
    star = ShapeController(LinearHand(task, grasp, K), lambda *a: None, task, grasp)
    assert star.feature_gap < 0.2 and star.feature_note() == ""
    kimia = scenario("default", "kimia2-heart-offset").task()
    kgrasp = plan(kimia).best
    hand = LinearHand(kimia, kgrasp, K)
    result = ShapeController(hand, hand.observer, kimia, kgrasp, max_steps=1).run()
    assert result.feature_gap > FEATURE_GAP_WARN
    assert "not star-shaped" in result.reason and f"{result.feature_gap:.1f} mm" in result.reason


def test_a_palm_centre_outside_the_object_is_refused_when_the_controller_is_built():
    task, grasp = _heart()
    off = Task(task.initial, task.target, centre=(200.0, 0.0))
    hand = LinearHand(task, grasp, K)
    with pytest.raises(ValueError, match="centre the object on the palm"):
        ShapeController(hand, hand.observer, off, grasp)
