"""Regression tests of the planner defects found by the second fuzzing review (review_p)."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.scenarios import heart
from hand import BarrettHand
from planner import GraspArrays, PlanDetails, PlannerError, Stage, Task, force_closure, plan
from planner.convex import ConvexOptions
from planner.convex.forceclosure import (
    ForceClosureError,
    check_solver_options,
    force_closure_batch,
)
from planner.convex.reshaping import rank_grasps
from planner.exhaustive import ExhaustiveOptions
from planner.geometry import nearest_on_contour
from planner.heuristic.accurate import RegionSamples, triple_batches
from planner.heuristic.front import CascadeFront
from planner.heuristic.ranking import unique_grasps
from planner.heuristic.search import BranchAndBound
from planner.heuristic.variants import LOWEST_THRESHOLD, ROBUST
from planner.pipeline import NO_THRESHOLD, Pipeline, StageLog, reach_note, within_reach
from planner.prepared import prepare_task

COARSE = {"exhaustive": {"theta_step_deg": 2.0, "phi_step_deg": 2.0}}


def _circle(radius: float, n: int = 200, scale=(1.0, 1.0)) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([radius * scale[0] * np.cos(t), radius * scale[1] * np.sin(t)])


def _held(grasp, mu: float = 1.0) -> bool:
    """The independent HiGHS LP with the hand's own push directions."""
    return force_closure(
        grasp.contacts, grasp.normals, mu, directions=grasp.push_directions, method="lp"
    ).feasible


def _with_midpoints(contour: np.ndarray) -> np.ndarray:
    out = np.empty((2 * len(contour), 2))
    out[0::2] = contour
    out[1::2] = 0.5 * (contour + np.roll(contour, -1, axis=0))
    return out


# --------------------------------------------------------------------------- defect 1


def test_p1_heuristic_never_returns_a_grasp_at_phi_90_the_hand_cannot_hold():
    # 100 mm disc flattened to a 160 x 30 ellipse: the old best grasp had phi = 90 deg
    # exactly (F1 and F2 head-on, F3 unopposed; the LP said not held).
    task = Task(_circle(50.0), _circle(1.0, scale=(80.0, 15.0)))
    result = plan(task)
    assert result.grasps
    assert all(_held(g) for g in result.grasps)
    assert all(g.phi > np.radians(90.0) + 1e-9 for g in result.grasps)
    funnel = result.funnel
    assert funnel[Stage.FORCE_CLOSURE_HAND] < funnel[Stage.FRICTION_CONES]


def test_p1_edge_midpoints_do_not_change_the_heuristic_grasp():
    a = np.pi / 4 + 2 * np.pi * np.arange(4) / 4
    square = np.column_stack([55 * np.cos(a), 55 * np.sin(a)])
    plain = plan(Task(square, heart(88.0))).best
    dense = plan(Task(_with_midpoints(square), _with_midpoints(heart(88.0)))).best
    assert plain is not None and dense is not None and _held(plain) and _held(dense)
    assert np.allclose(dense.contacts, plain.contacts, atol=1e-6)
    assert abs(dense.distance - plain.distance) < 1e-6


# --------------------------------------------------------------------------- defect 2


def _strip(length: float, width: float) -> np.ndarray:
    x, y = 0.5 * length, 0.5 * width
    return np.array([[-x, -y], [x, -y], [x, y], [-x, y]])


def test_p2_a_strip_to_shorten_is_not_taken_for_a_matching_target():
    task = Task(_strip(300.0, 2.0), _strip(200.0, 2.0))
    prep = prepare_task(task)
    assert prep.distance_target.max() < prep.spacing_target  # the old, one-way test passed
    assert abs(prep.largest_gap - 50.0) < 0.5  # the ends are 50 mm beyond the target
    assert not prep.already_matches()
    for method in ("heuristic", "exhaustive", "convex"):
        result = plan(task, method=method, **COARSE.get(method, {}))
        assert result.failed_stage is not Stage.PREPARE, (method, result.reason)
        assert result.best is not None or "already matches" not in result.reason


def test_p2_the_same_contour_still_matches_both_ways():
    contour = _strip(300.0, 40.0)
    prep = prepare_task(Task(contour, np.roll(contour, 1, axis=0)))
    assert prep.already_matches() and prep.largest_gap < 1e-9
    assert "already matches" in plan(Task(contour, contour[::-1])).reason


# --------------------------------------------------------------------------- defect 3


def test_p3_no_finger_reaches_a_380_mm_disc_and_the_reason_names_f3():
    # every point 190 mm from the palm centre: under the 195 mm bound, but F3 (170 mm
    # from the palm centre) reaches none, and the old planners returned grasps
    task = Task(_circle(190.0, 400), _circle(1.0, 400, scale=(150.0, 190.0)))
    for method in ("heuristic", "exhaustive", "convex"):
        result = plan(task, method=method, **COARSE.get(method, {}))
        assert result.best is None and result.failed_stage is Stage.PREPARE
        assert result.reason.startswith("prepare: F3 cannot reach the object"), result.reason
        assert "190.0 mm" in result.reason and "170.0 mm finger length" in result.reason


def test_p3_the_195_mm_message_comes_first_when_it_applies():
    result = plan(Task(_circle(300.0), _circle(250.0)))
    assert result.reason.startswith("prepare: the object is beyond the hand's reach")
    assert "195.0 mm" in result.reason


def test_p3_within_reach_checks_each_finger_from_its_own_base():
    hand = BarrettHand()
    theta = np.array([0.0])  # F1's pivot at (0, -25), F2's at (0, 25)
    # contacts within 195 mm of the palm centre; F1 on the side away from its pivot
    reaching = np.array([[[0.0, -100.0], [0.0, 100.0], [100.0, 0.0]]])
    far_f1 = np.array([[[30.0, 187.6], [0.0, -60.0], [100.0, 0.0]]])  # F1 214.7 mm from (0, -25)
    far_f3 = np.array([[[0.0, -100.0], [0.0, 100.0], [180.0, 0.0]]])
    for contacts, ok in ((reaching, True), (far_f1, False), (far_f3, False)):
        assert np.all(np.linalg.norm(contacts, axis=-1) <= hand.reach)  # the old test passed
        assert within_reach(contacts, np.zeros(2), hand, theta)[0] == ok
        assert within_reach(contacts, np.zeros(2), hand)[0]
    assert hand.finger_reaches(theta, far_f1).tolist() == [[False, True, True]]
    assert hand.finger_reaches(theta, far_f3).tolist() == [[True, True, False]]
    bases = hand.finger_bases(np.array([0.0, np.pi / 2]), (5.0, 0.0))
    assert np.allclose(bases[0], [[5.0, -25.0], [5.0, 25.0], [5.0, 0.0]])
    assert np.allclose(bases[1], [[30.0, 0.0], [-20.0, 0.0], [5.0, 0.0]])


def test_p3_the_reach_note_names_the_fingers_that_cannot_touch_part_of_the_object():
    prep = prepare_task(Task(_circle(60.0), _circle(50.0)))
    assert reach_note(prep, BarrettHand()) is None
    note = reach_note(prep, BarrettHand(finger_length=50.0))
    assert "F3 can touch nothing farther than 50.0 mm from the palm centre" in note
    assert "F1 and F2 can touch nothing farther than 50.0 mm from their pivots" in note
    note = reach_note(prep, BarrettHand(finger_length=80.0))  # 80 - 25 < 60 <= 80
    assert "F3" not in note and "F1 and F2 can touch nothing farther than 80.0 mm" in note


# --------------------------------------------------------------------------- defect 4


@pytest.mark.parametrize("scale", [1e7, 1e11, 1e154, 1e160, 1e300])
def test_p4_huge_finite_contours_are_refused_in_one_line(scale):
    # pytest turns warnings into errors: the overflow RuntimeWarning of the shoelace area
    # (from 1e154) would fail here, and plan() ended in IndexError or cKDTree's ValueError
    ellipse = _circle(1.0, scale=(40.0, 25.0))
    with pytest.raises(PlannerError, match=r"initial has a coordinate of .* beyond the 1e\+08 mm"):
        Task(ellipse * scale, ellipse * 0.8 * scale)
    with pytest.raises(PlannerError, match="centre has a coordinate"):
        Task(ellipse, ellipse * 0.8, centre=(0.0, -100.0 * scale))


def test_p4_large_contours_below_the_bound_get_the_reach_reason():
    ellipse = _circle(1.0, scale=(40.0, 25.0))
    result = plan(Task(ellipse * 2e6, ellipse * 1.6e6))
    assert result.best is None and "beyond the hand's reach" in result.reason


@pytest.mark.parametrize("offset", [1e6, -9.9e7, 9.9e7])
def test_p4_a_task_moved_up_to_the_bound_plans_the_moved_grasp(offset):
    # at 1e10 mm the heuristic lost the grasp of the same task (the old bound was 1e12)
    from experiments.scenarios import rounded_rectangle

    obj, target = rounded_rectangle(100.0, 70.0, 5.0), heart(88.0)
    here = plan(Task(obj, target)).best
    moved = plan(Task(obj + offset, target + offset, (offset, offset))).best
    assert moved is not None
    assert np.abs(moved.contacts - offset - here.contacts).max() < 1e-6


# --------------------------------------------------------------------------- defect 6

_P = np.array([[50.0, 0.0], [-25.0, 43.3], [-25.0, -43.3]])
_N = -_P / np.linalg.norm(_P, axis=1, keepdims=True)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"max_iters": 50}, r"'max_iters' is not a Clarabel setting \(did you mean 'max_iter'\?\)"),
        ({"max_iter": -1}, r"solver_options\['max_iter'\] must be an integer"),
        ({"max_iter": 2.5}, r"solver_options\['max_iter'\] must be an integer"),
        ({"max_iter": True}, r"solver_options\['max_iter'\] must be an integer"),
        ({"tol_gap_abs": np.nan}, r"solver_options\['tol_gap_abs'\] must be a number >= 0"),
        ({"tol_gap_abs": "1e-8"}, r"solver_options\['tol_gap_abs'\] must be a number >= 0"),
        ({"verbose": 1}, r"solver_options\['verbose'\] must be True or False"),
        ("fast", r"^solver_options must be a dict of Clarabel settings"),
        ([("max_iter", 5)], r"^solver_options must be a dict of Clarabel settings"),
    ],
)
@pytest.mark.parametrize("method", ["socp", "fast"])
def test_p6_solver_options_are_checked_by_name_in_one_line(options, message, method):
    with pytest.raises(ForceClosureError, match=message):
        force_closure(_P, _N, 1.0, solver_options=options, method=method)
    with pytest.raises(ForceClosureError, match=message):
        force_closure_batch(_P[None], _N[None], 1.0, method="block", solver_options=options)


def test_p6_every_clarabel_setting_name_is_accepted_with_its_default():
    import clarabel

    defaults = clarabel.DefaultSettings()
    names = [n for n in dir(defaults) if not n.startswith("_")]
    names = [n for n in names if not callable(getattr(defaults, n))]
    assert {"max_iter", "tol_gap_abs", "time_limit", "verbose"} <= set(names)
    options = {n: getattr(defaults, n) for n in names}
    assert check_solver_options(options) == options
    result = force_closure(_P, _N, 1.0, solver_options={"max_iter": 50, "time_limit": np.inf})
    assert result.feasible


@pytest.mark.parametrize("block", [0, -3, "a", 2.5, True])
def test_p6_block_must_be_a_positive_integer(block):
    with pytest.raises(ForceClosureError, match=r"^block must be an integer >= 1"):
        force_closure_batch(_P[None], _N[None], 1.0, method="block", block=block)


def test_p6_ranking_checks_its_solver_options_too():
    grasp = _P[None] * 0.5
    with pytest.raises(PlannerError, match="'max_iters' is not a Clarabel setting"):
        rank_grasps(
            _circle(40.0),
            _circle(30.0),
            (0.0, 0.0),
            grasp,
            -grasp,
            stroke=20.0,
            solver_options={"max_iters": 5},
        )


# --------------------------------------------------------------------------- defect 8


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"theta_step_deg": np.inf}, r"^theta_step_deg must be finite and > 0, received inf"),
        ({"phi_step_deg": np.inf}, r"^phi_step_deg must be finite and > 0, received inf"),
        ({"theta_step_deg": np.nan}, r"^theta_step_deg must be finite"),
        ({"theta_step_deg": "1"}, r"^theta_step_deg must be a number, received '1'"),
        ({"phi_step_deg": True}, r"^phi_step_deg must be a number"),
        ({"theta_step_deg": -1.0}, r"^theta_step_deg must be finite and > 0"),
        ({"theta_step_deg": 180.0}, r"^theta_step_deg must be under 180 deg"),
        ({"theta_step_deg": 1e9}, r"^theta_step_deg must be under 180 deg"),
        ({"phi_step_deg": 91.0}, r"^phi_step_deg must be at most .* = 90 deg"),
        ({"phi_min_deg": "90"}, r"^phi_min_deg must be a number"),
    ],
)
def test_p8_exhaustive_sampling_steps_are_checked_by_name(kwargs, message):
    with pytest.raises(PlannerError, match=message):
        ExhaustiveOptions(**kwargs)


def test_p8_coarse_but_valid_steps_are_accepted():
    assert ExhaustiveOptions(theta_step_deg=179.0, phi_step_deg=90.0).phi_step_deg == 90.0
    one_spread = ExhaustiveOptions(phi_min_deg=120.0, phi_max_deg=120.0, phi_step_deg=1e6)
    assert one_spread.phi_min_deg == 120.0


# --------------------------------------------------------------------------- defect 9


def test_p9_target_contacts_lie_on_the_input_target_along_their_finger_paths():
    a = np.pi * np.arange(16) / 8
    star = np.where(np.arange(16) % 2 == 0, 55.0, 35.0)[:, None] * np.column_stack(
        [np.cos(a), np.sin(a)]
    )
    task = Task(_circle(50.0), star)  # the old target contacts were up to 0.096 mm off
    hand = BarrettHand()
    checked = 0
    for method in ("heuristic", "exhaustive", "convex"):
        for grasp in plan(task, method=method, **COARSE.get(method, {})).grasps:
            hit = np.isfinite(grasp.target_contacts[:, 0])
            points = grasp.target_contacts[hit]
            assert nearest_on_contour(points, task.target)[0].max() < 1e-9, method
            ways = hand.finger_paths(grasp.theta_c, grasp.phi).directions[hit]
            rel = points - grasp.convergence
            assert np.abs(rel[:, 0] * ways[:, 1] - rel[:, 1] * ways[:, 0]).max() < 1e-6
            checked += int(hit.sum())
    assert checked >= 9


# --------------------------------------------------------------------------- defect 10


def test_p10_the_robust_schedule_floors_its_lowered_thresholds_at_zero():
    # one dent: mean 0.87 mm, sigma 2.83 mm; the schedule went on to -0.54 and -1.96 mm,
    # and details.threshold could read -1.96 mm. It now ends at 0 (a lower threshold
    # selects the same grasp regions; review_d D3: stopping before 0 lost grasps)
    t = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    r = 50.0 - 15.0 * np.exp(-(((np.mod(t + np.pi, 2 * np.pi) - np.pi) / 0.15) ** 2))
    task = Task(_circle(50.0, 400), r[:, None] * np.column_stack([np.cos(t), np.sin(t)]))
    result = plan(task)
    distance = result.details.prepared.distance_target
    assert distance.mean() - 0.5 * distance.std() < 0.0
    schedule = ROBUST.thresholds(distance)
    assert schedule == pytest.approx([distance.mean(), LOWEST_THRESHOLD])
    # details.threshold is the threshold used: the one that gave the grasp, or the last
    # one tried (no grasp here: every candidate has phi < 90 deg, with either threshold)
    details = result.details
    assert details.threshold == schedule[details.attempt] and details.threshold >= 0.0
    assert result.best is not None or details.attempt == len(schedule) - 1
    sigma = np.std([0.0, 0.0, 0.0, 10.0])
    assert ROBUST.thresholds(np.array([0.0, 0.0, 0.0, 10.0])) == pytest.approx(
        [2.5, 2.5 - 0.5 * sigma, 0.0]
    )
    assert 2.5 - sigma < 0.0
    assert ROBUST.thresholds(np.array([1.0, 2.0, 3.0]))[2] == pytest.approx(2.0 - np.sqrt(2 / 3))


def test_p10_an_empty_schedule_ends_the_run_with_a_reason():
    front = CascadeFront(ROBUST, 60.0)
    pipeline = Pipeline("heuristic", front, BranchAndBound(front, 6, 1, 3), lambda prep: [])
    result = pipeline.run(Task(_circle(50.0), _circle(1.0, scale=(60.0, 30.0))), BarrettHand())
    assert result.best is None and result.failed_stage is Stage.REGIONS
    assert result.reason == f"regions: {NO_THRESHOLD}"
    assert ROBUST.thresholds(np.zeros(5)) == [LOWEST_THRESHOLD]  # never empty


# --------------------------------------------------------------------------- defect 11


def test_p11_chunked_evaluation_equals_one_piece(monkeypatch, tasks):
    from planner.convex import evaluate

    result = plan(tasks["sponge-heart"], method="convex")
    prep, arrays = result.details.prepared, result.details.candidates
    assert len(arrays) > 50
    args = (prep.initial, prep.target, prep.centre, arrays.contacts, arrays.normals)
    whole = evaluate.evaluate_candidates(*args, arrays.convergence)
    monkeypatch.setattr(evaluate, "EVALUATION_CHUNK", 17)  # several chunks and a remainder
    chunked = evaluate.evaluate_candidates(*args, arrays.convergence)
    for name in ("free_margin", "hand_margin", "fraction", "delta", "score", "magnitudes"):
        assert np.allclose(getattr(chunked, name), getattr(whole, name), equal_nan=True), name
    for name in ("free_feasible", "hand_feasible", "hand_status", "cone_ok", "exact_fallback"):
        assert np.array_equal(getattr(chunked, name), getattr(whole, name)), name
    assert np.array_equal(chunked.order(), whole.order())
    assert set(chunked.timings) == set(whole.timings)


def test_p11_accurate_grasps_in_batches_of_triples_are_the_grasps_of_one_call(tasks):
    result = plan(tasks["sponge-heart"], method="convex")
    prep, hand = result.details.prepared, BarrettHand()
    front = CascadeFront(ROBUST, ConvexOptions().curvature_turn_deg)
    details = PlanDetails(prepared=prep)
    candidates = front.run(prep, hand, result.details.threshold, StageLog(), details)
    triples = candidates.triples
    samples = RegionSamples.build(prep, candidates.regions, ConvexOptions().samples_per_region)
    one = unique_grasps(front.accurate(prep, candidates, triples, hand, samples))
    assert np.array_equal(one.contacts, result.details.candidates.contacts)
    width = samples.f3.shape[1] * samples.f1.shape[1]
    batches = triple_batches(triples, samples, most=7 * width)  # 7 triples per batch
    assert len(batches) > 2 and all(b.size == 7 for b in batches[:-1])
    assert np.array_equal(np.concatenate(batches), np.arange(len(triples)))
    parts = [front.accurate(prep, candidates, triples.subset(b), hand, samples) for b in batches]
    batched = unique_grasps(GraspArrays.concatenate(parts))
    for name in ("contacts", "phi", "theta_c", "convergence", "distance", "regions"):
        assert np.array_equal(getattr(batched, name), getattr(one, name)), name
    assert [b.size for b in triple_batches(triples, samples, most=1)] == [1] * len(triples)


@pytest.mark.parametrize("factor", [1e-3, 1 / 25.4, 0.1, 10.0, 25.4, 1e3])
def test_a_target_in_another_unit_than_the_object_is_refused(factor):
    # the three planners returned grasps for a heart 0.088 mm across on a 100 mm sponge
    from experiments.scenarios import rounded_rectangle

    obj, target = rounded_rectangle(100.0, 70.0, 5.0), heart(88.0)
    with pytest.raises(PlannerError, match=r"target's perimeter is .* are both contours in mm"):
        Task(obj, target * factor)
    with pytest.raises(PlannerError, match="perimeter"):
        Task(obj * factor, target)
    Task(obj, target * 0.3)  # within a fifth: kept
    Task(obj, _circle(1.0, scale=(60.0, 4.0)))  # thin target, plump object: kept
