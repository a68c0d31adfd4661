"""The heuristic cascade (III-D to III-F) and the exhaustive baseline: behaviour on tasks
with known intuitive answers, validity of every returned grasp, invariances, bad input."""

import numpy as np
import pytest

from experiments.scenarios import canonical_tasks, ellipse, heart, kimia_contour, rounded_rectangle
from hand import BarrettHand
from planner import Stage, Task, plan
from planner.geometry import nearest_on_contour, polar_from_cartesian, radial_hits
from tests.helpers import lp_force_closure

HAND = BarrettHand()
TASKS = canonical_tasks()
KIMIA = [
    "trainimage1_1",
    "trainimage2_5",
    "trainimage3_9",
    "trainimage5_2",
    "trainimage7_4",
    "trainimage9_8",
]


def kimia_task(name):
    return Task(rounded_rectangle(100.0, 70.0, 5.0), kimia_contour(name, 80.0))


def assert_valid(task, grasp, hand=HAND):
    assert grasp.phi >= np.pi / 2 - 1e-12
    assert np.all(grasp.beta < hand.friction_angle)
    dist = nearest_on_contour(grasp.contacts, task.initial)[0]
    assert np.all(dist <= 0.5), dist
    assert np.allclose(np.linalg.norm(grasp.normals, axis=1), 1.0)
    # The convergence point lies on F3's path at y(phi) from the palm centre.
    y = hand.convergence_offset(grasp.phi)
    expected = task.centre + y * np.array([np.cos(grasp.theta_c), np.sin(grasp.theta_c)])
    assert np.allclose(grasp.convergence, expected, atol=1e-9)
    # Each contact lies on its finger's path from the convergence point.
    paths = hand.finger_paths(grasp.theta_c, grasp.phi, task.centre)
    for f in range(3):
        v = grasp.contacts[f] - grasp.convergence
        d = paths.directions[f]
        assert abs(d[0] * v[1] - d[1] * v[0]) < 1e-6 and d @ v > 0
    assert lp_force_closure(grasp.contacts, grasp.normals, hand.mu)


@pytest.mark.parametrize("name", sorted(TASKS))
def test_every_grasp_valid_on_canonical_tasks(name):
    result = plan(TASKS[name])
    assert result.best is not None, result.reason
    assert result.reason is None
    for g in result.grasps:
        assert_valid(TASKS[name], g)


@pytest.mark.parametrize("name", KIMIA)
def test_every_grasp_valid_on_kimia_targets(name):
    task = kimia_task(name)
    result = plan(task)
    assert result.best is not None, result.reason
    for g in result.grasps:
        assert_valid(task, g)


def test_ranking_is_distance_first():
    result = plan(TASKS["round-heart"])
    res = result.details.prepared.spacing_initial
    levels = [np.floor(g.distance / res) for g in result.grasps]
    assert levels == sorted(levels, reverse=True)


def test_heart_concavity_draws_a_contact():
    # Fig. 12b: a rounder object toward a heart; the heart's concavity is on +y.
    result = plan(TASKS["round-heart"])
    g = result.best
    _, theta = polar_from_cartesian(g.contacts, (0.0, 0.0))
    gap = np.degrees(np.abs(np.angle(np.exp(1j * (theta - np.pi / 2)))))
    assert gap.min() < 10.0
    # That contact is the one farthest from the target: the concavity draws it.
    far = nearest_on_contour(g.contacts, TASKS["round-heart"].target)[0]
    assert int(np.argmin(gap)) == int(np.argmax(far))


def test_crossing_ellipses_no_contact_on_the_long_ends():
    # Fig. 12c: the target is longer than the object in y and shorter in x.
    task = TASKS["cross-ellipse"]
    g = plan(task).best
    r, theta = polar_from_cartesian(g.contacts, task.centre)
    r_target = radial_hits(task.target, task.centre, theta)
    assert np.all(r_target <= r + 1e-6)  # every finger pushes, none sits where pulling is needed
    assert np.all(np.abs(np.sin(theta)) < np.cos(np.radians(25.0)))  # not at the tips
    push = g.push_directions
    assert np.abs(push[:, 0]).sum() > np.abs(push[:, 1]).sum()


def test_square_squeeze_contacts_on_the_squeezed_sides():
    task = TASKS["square-squeeze"]
    g = plan(task).best
    # The target is narrower in x: two contacts sit on the x = +-40 sides, pushing inward
    # in x, and no contact sits on the top or bottom far from the squeezed sides.
    on_side = np.abs(np.abs(g.contacts[:, 0]) - 40.0) < 1.0
    assert on_side.sum() >= 2
    assert np.all(np.abs(g.contacts[:, 0]) > 25.0)
    push = g.push_directions
    assert np.abs(push[:, 0]).sum() > np.abs(push[:, 1]).sum()


def test_rotation_rotates_the_grasp():
    rng = np.random.default_rng(0)
    for name in ("trainimage2_5", "trainimage5_2"):
        task = kimia_task(name)
        base = plan(task).best
        for angle in rng.uniform(-np.pi, np.pi, 3):
            moved = plan(task.transformed(rotation=angle)).best
            c, s = np.cos(angle), np.sin(angle)
            rot = np.array([[c, -s], [s, c]])
            assert moved.distance == pytest.approx(base.distance, rel=1e-6)
            assert np.allclose(moved.contacts, base.contacts @ rot.T, atol=1e-6)
            assert np.cos(moved.theta_c - base.theta_c - angle) == pytest.approx(1.0)


def test_translation_translates_the_grasp():
    rng = np.random.default_rng(1)
    task = TASKS["sponge-diamond"]
    base = plan(task).best
    for shift in rng.uniform(-30, 30, (3, 2)):
        moved = plan(task.transformed(translation=shift)).best
        assert np.allclose(moved.contacts, base.contacts + shift, atol=1e-6)
        assert np.allclose(moved.convergence, base.convergence + shift, atol=1e-6)


def test_target_containing_the_object_needs_pulling():
    obj = ellipse(40.0, 30.0)
    task = Task(obj, 1.3 * obj)
    for method in ("heuristic", "exhaustive"):
        result = plan(task, method=method)
        assert result.best is None
        assert result.reason
    assert "pull" in plan(task).reason


def test_funnel_and_timings_follow_the_stages():
    result = plan(TASKS["sponge-heart"])
    assert list(result.funnel) == [
        "regions",
        "support regions",
        "triples",
        "algorithm 1",
        "vector closure",
        "curvature",
        "accurate grasps",
        "friction cones",
        "force closure (hand)",
        "refinement",
        "ranking",
    ]
    assert result.funnel["vector closure"] <= result.funnel["algorithm 1"]
    assert result.funnel["friction cones"] <= result.funnel["accurate grasps"]
    assert result.funnel["force closure (hand)"] <= result.funnel["friction cones"]
    assert set(result.timings) >= {"prepare", "regions", "accurate grasps", "ranking"}
    assert all(t >= 0 for t in result.timings.values())


def test_reason_names_the_stage_that_removed_the_last_candidate():
    result = plan(TASKS["sponge-heart"], variant="literal")
    if result.best is None:
        stage = result.failed_stage
        assert stage in result.funnel or stage is Stage.REGIONS
        assert result.funnel[stage] == 0 if stage in result.funnel else True


def test_literal_variant_is_selectable_and_valid():
    found = 0
    for task in TASKS.values():
        result = plan(task, variant="literal")
        assert result.details.variant == "literal"
        if result.best is not None:
            found += 1
            assert_valid(task, result.best)
    assert found >= 1


def test_exhaustive_baseline_grasps_are_valid():
    task = TASKS["round-heart"]
    result = plan(task, method="exhaustive", theta_step_deg=3.0, phi_step_deg=3.0)
    assert result.method == "exhaustive" and result.best is not None
    for g in result.grasps:
        assert_valid(task, g)
    assert result.funnel["sampled grasps"] >= result.funnel["ranking"]


def test_heuristic_close_to_exhaustive_on_the_heart_tasks():
    for name in ("sponge-heart", "round-heart"):
        h = plan(TASKS[name]).best
        e = plan(TASKS[name], method="exhaustive").best
        assert h.distance >= 0.95 * e.distance


@pytest.mark.parametrize(
    "bad",
    [
        np.array([[0, 0], [1, 1], [2, 2]], float),
        np.array([[0, 0], [3, 3], [3, 0], [0, 2]], float),
        np.full((10, 2), np.nan),
        np.zeros((4, 3)),
    ],
)
def test_malformed_contours_raise(bad):
    with pytest.raises(ValueError):
        plan(Task(bad, heart(80.0)))
    with pytest.raises(ValueError):
        Task(ellipse(40, 30), bad)


def test_bad_arguments_raise():
    task = TASKS["round-heart"]
    with pytest.raises(ValueError, match="method"):
        plan(task, method="magic")
    with pytest.raises(ValueError, match="option"):
        plan(task, no_such_option=1)
    with pytest.raises(ValueError, match="variant"):
        plan(task, variant="loose")
    with pytest.raises(ValueError, match="Task"):
        plan(np.zeros((5, 2)))
    with pytest.raises(ValueError, match="centre"):
        Task(ellipse(40, 30), heart(80.0), centre=(np.nan, 0.0))


def test_target_equal_to_object_needs_no_grasp():
    result = plan(Task(ellipse(40.0, 30.0), ellipse(40.0, 30.0)))
    assert result.best is None and "already matches" in result.reason


def test_object_narrower_than_a_finger_has_no_flat_contact():
    result = plan(Task(ellipse(4.0, 3.0), ellipse(2.0, 3.5)))
    assert result.best is None and "curv" in result.reason


def test_returned_grasps_are_distinct():
    for method in ("heuristic", "convex", "exhaustive"):
        grasps = plan(TASKS["sponge-heart"], method=method).grasps
        keys = {tuple(np.round(g.contacts.ravel(), 3)) for g in grasps}
        assert len(keys) == len(grasps)


def test_fingertips_at_least_a_finger_width_apart():
    for hand in (BarrettHand(pivot_offset=0.0), BarrettHand(finger_width=15.0)):
        for method in ("heuristic", "exhaustive"):
            result = plan(TASKS["cross-ellipse"], hand=hand, method=method)
            for g in result.grasps:
                gaps = [
                    np.linalg.norm(g.contacts[i] - g.contacts[j])
                    for i, j in ((0, 1), (0, 2), (1, 2))
                ]
                assert min(gaps) >= hand.finger_width - 1e-9
                assert g.phi < np.pi


def test_exhaustive_respects_a_narrow_spread_range():
    hand = BarrettHand(spread_max=np.radians(120.0))
    grasps = plan(TASKS["sponge-heart"], hand=hand, method="exhaustive").grasps
    assert grasps and all(g.phi <= np.radians(120.0) + 1e-12 for g in grasps)


@pytest.mark.parametrize(
    "options",
    [
        {"samples_per_region": 2.5},
        {"max_grasps": 0},
        {"refine": -1},
        {"points": np.nan},
        {"curvature_turn_deg": 170.0},
        {"curvature_turn_deg": -5.0},
        {"threshold": np.inf},
    ],
)
def test_bad_options_raise(options):
    with pytest.raises(ValueError):
        plan(TASKS["round-heart"], **options)


@pytest.mark.parametrize("options", [{"evaluation": "bogus"}, {"margin_weight": -1.0}])
def test_bad_convex_options_raise_even_without_candidates(options):
    obj = ellipse(40.0, 30.0)
    with pytest.raises(ValueError):
        plan(Task(obj, 1.3 * obj), method="convex", **options)


def test_exhaustive_says_the_target_already_matches():
    result = plan(Task(ellipse(40.0, 30.0), ellipse(40.0, 30.0)), method="exhaustive")
    assert result.best is None and "already matches" in result.reason


def test_tasks_and_grasps_compare_by_identity():
    task = TASKS["sponge-heart"]
    assert task == task and task != Task(task.initial, task.target)
    assert len({task, task}) == 1
    g = plan(task).best
    assert g == g


def test_coarse_contours_and_large_objects_still_plan_quickly():
    task = TASKS["sponge-heart"]
    coarse = plan(task, hand=BarrettHand(finger_width=15.0), points=24)
    assert coarse.best is not None, coarse.reason  # one-point regions keep a width
    big_task = Task(20 * task.initial, 20 * task.target)
    assert "beyond the hand's reach" in plan(big_task).reason  # ~2 m: out of the BH8's reach
    big = plan(big_task, hand=BarrettHand(finger_length=1e5))  # a hand that reaches it
    assert big.best is not None, big.reason
    assert big.funnel["regions"] <= 32 and big.funnel["support regions"] <= 16
