"""Task definition: detect, scale by depth, align by centroid and main axis (paper III-C)."""

import dataclasses
import math

import numpy as np
import pytest

from experiments.scenarios import demo_frame, heart
from planner.geometry import nearest_on_contour, rotate
from planner.types import Task
from vision import (
    Frame,
    SceneLayout,
    align_target,
    contour_depth,
    contour_moments,
    define_task,
    ellipse,
    random_blob,
    render_scene,
    rounded_rectangle,
)

OBJECT = random_blob(45.0, seed=1, roughness=0.2) @ np.diag([1.3, 0.8])
TARGET = rounded_rectangle(100.0, 55.0, 10.0) + [3.0, 0.0]  # not centred on its centroid


def _axis_difference(a, b):
    return abs(math.remainder(a - b, math.pi))


@pytest.mark.parametrize("turn_deg", [30.0, -65.0, 120.0])
def test_define_task_recovers_a_known_placement(turn_deg):
    """A target drawn turned by 30 deg, 200 mm farther than the object (issue 5)."""
    frame = render_scene(
        OBJECT,
        TARGET,
        seed=4,
        layout=SceneLayout(
            object_depth=600.0, target_depth=800.0, target_rotation=math.radians(turn_deg)
        ),
    )
    task, det = define_task(frame, return_details=True)
    assert isinstance(task, Task)
    assert det.object_depth == pytest.approx(600.0, abs=2.0)
    assert det.target_depth == pytest.approx(800.0, abs=2.0)
    assert det.scale == pytest.approx(0.75, rel=5e-3)
    obj_axis = contour_moments(OBJECT).angle
    # alignment: the turn undoes the drawing turn and adds the object's axis (mod 180 deg)
    expected = obj_axis - math.radians(turn_deg)
    assert math.degrees(_axis_difference(det.rotation, expected)) < 1.0
    m_target, m_truth = contour_moments(task.target), contour_moments(TARGET)
    assert math.degrees(_axis_difference(m_target.angle, obj_axis)) < 1.0
    assert math.sqrt(m_target.area / m_truth.area) == pytest.approx(1.0, abs=0.01)
    # the object comes back in mm in the palm frame, and the target sits on its centroid
    assert nearest_on_contour(task.initial, OBJECT)[0].mean() < 0.3
    assert np.allclose(m_target.centroid, contour_moments(task.initial).centroid, atol=1e-6)


def test_align_target_resolves_the_half_turn_by_contour_distance():
    rng = np.random.default_rng(0)
    obj = random_blob(40.0, seed=5, roughness=0.3) @ np.diag([1.4, 0.9])  # no symmetry
    for _ in range(8):
        turn = rng.uniform(-np.pi, np.pi)
        c, s = math.cos(turn), math.sin(turn)
        moved = obj @ np.array([[c, s], [-s, c]]) * 1.0 + rng.uniform(-50, 50, 2)
        aligned, rotation = align_target(obj, moved)
        # the right half turn puts the target back onto the object exactly
        assert nearest_on_contour(aligned, obj)[0].max() < 1e-6
        assert abs(math.remainder(rotation + turn, 2 * math.pi)) < 1e-6


def test_no_depth_at_the_contour_is_refused():
    frame = render_scene(OBJECT, TARGET, seed=1)
    for bad in (np.nan, 0.0):
        depth = frame.depth.copy()
        depth[frame.object_mask] = bad
        broken = Frame(
            rgb=frame.rgb,
            depth=depth,
            camera=frame.camera,
            palm_centre_px=frame.palm_centre_px,
            object_seed=frame.object_seed,
            target_seed=frame.target_seed,
        )
        with pytest.raises(ValueError, match="no valid depth"):
            define_task(broken)


def test_contour_depth_is_the_median_away_from_the_edge():
    depth = np.full((100, 100), 900.0, dtype=np.float32)
    truth = ellipse(30.0, 20.0) + [50.0, 50.0]
    depth[30:70, 20:80] = 600.0
    depth[48:52, 48:52] = np.nan  # a hole
    assert contour_depth(depth, truth) == 600.0


def test_missing_seeds_and_wrong_frames_are_refused():
    frame = render_scene(OBJECT, None, seed=1)
    with pytest.raises(ValueError, match="target seed"):
        define_task(frame)
    with pytest.raises(ValueError, match="outside the image"):
        define_task(frame, frame.object_seed, (900.0, 10.0))
    with pytest.raises(ValueError, match="Frame"):
        define_task(frame.rgb, (1.0, 1.0), (2.0, 2.0))


def test_define_task_refuses_one_shape_for_both_seeds():
    from experiments.scenarios import demo_frame

    frame = demo_frame()
    with pytest.raises(ValueError, match="same shape"):
        define_task(frame, frame.object_seed, frame.object_seed)


@pytest.mark.parametrize("palm", [(5000.0, 5000.0), "ab", (np.nan, 1.0), (True, 240.0)])
def test_define_task_checks_the_palm_centre(palm):
    from experiments.scenarios import demo_frame

    with pytest.raises(ValueError, match="palm_centre_px"):
        define_task(demo_frame(), palm_centre_px=palm)


def test_task_details_view_maps_the_detected_object_to_the_task():
    frame = render_scene(OBJECT, TARGET, seed=1)
    task, det = define_task(frame, return_details=True)
    assert np.allclose(det.view.palm_from_pixels(det.object_px), task.initial)
    assert np.allclose(det.view.pixels_from_palm(task.initial), det.object_px)
    assert det.view.depth == det.object_depth


def test_a_shape_cut_by_the_image_border_is_refused():
    """The frame cuts the sponge: its contour runs along the border, not the sponge."""
    frame = render_scene(OBJECT, TARGET, seed=0, layout=SceneLayout(palm_centre_px=(20, 240)))
    with pytest.raises(ValueError, match="object found at the seed .* reaches the image's border"):
        define_task(frame)


def test_a_depth_map_in_metres_is_refused():
    frame = render_scene(OBJECT, TARGET, seed=0)
    with pytest.raises(ValueError, match="in metres"):
        define_task(dataclasses.replace(frame, depth=frame.depth / 1000.0))


def test_a_failed_detection_names_its_seed():
    frame = render_scene(OBJECT, TARGET, seed=0)
    grey = dataclasses.replace(frame, rgb=np.full_like(frame.rgb, 120), palm_centre_px=None)
    x, y = frame.object_seed
    with pytest.raises(ValueError, match=rf"^object seed \({x:g}, {y:g}\): no object found"):
        define_task(grey)


def test_the_mixture_model_with_depth_finds_a_sponge_of_the_palms_colour():
    """Colour alone takes the palm with the sponge; the frame's depth separates them."""
    frame = render_scene(
        rounded_rectangle(100.0, 70.0, 5.0),
        TARGET,
        seed=0,
        layout=SceneLayout(colour=(128, 126, 124)),
    )
    truth = abs(contour_moments(frame.object_px).area)
    _, colour = define_task(frame, return_details=True)
    _, depth = define_task(frame, region_model="mixture", return_details=True)
    assert abs(contour_moments(colour.object_px).area) > 1.5 * truth
    assert abs(contour_moments(depth.object_px).area) == pytest.approx(truth, rel=0.05)
    with pytest.raises(ValueError, match="region_model"):
        define_task(frame, region_model="grabcut")


def test_the_mixture_model_is_for_the_object_the_target_keeps_the_outline_rule():
    """The paper's target, a heart printed as an outline: with region_model="mixture"
    the mixture took the whole card around it; the target is always found with the
    single Gaussian and the outline rule, as with the default."""
    from experiments.scenarios import heart

    frame = render_scene(
        rounded_rectangle(100.0, 70.0, 5.0),
        heart(88.0),
        seed=0,
        layout=SceneLayout(target_style="outline"),
    )
    _, gaussian = define_task(frame, return_details=True)
    _, mixture = define_task(frame, region_model="mixture", return_details=True)
    np.testing.assert_array_equal(mixture.target_px, gaussian.target_px)
    truth = abs(contour_moments(frame.target_px).area)
    assert abs(contour_moments(mixture.target_px).area) == pytest.approx(truth, rel=0.1)


def test_turn_margin_is_how_much_better_the_kept_turn_fits():
    frame = render_scene(OBJECT, random_blob(40.0, seed=3, roughness=0.3), seed=2)
    task, det = define_task(frame, return_details=True)
    centre = contour_moments(task.initial).centroid
    other = 2.0 * centre - task.target  # the other turn: half a turn about the centroid

    def mean_distance(a, b):
        return 0.5 * (nearest_on_contour(a, b)[0].mean() + nearest_on_contour(b, a)[0].mean())

    kept = mean_distance(task.target, task.initial)
    assert det.turn_margin > 0.5  # the blobs are far from symmetric under a half turn
    assert mean_distance(other, task.initial) - kept == pytest.approx(det.turn_margin, abs=1e-9)


@pytest.mark.parametrize("gap, cut", [(0, True), (1, False), (2, False)])
def test_only_a_shape_that_reaches_the_border_counts_as_cut(gap, cut):
    """One column of palm between the sponge and the image's edge is in view."""
    from vision import detect_contour
    from vision.task import check_in_view

    rng = np.random.default_rng(gap)
    img = np.full((240, 320, 3), (90, 90, 90), np.uint8)
    img[60:180, gap : gap + 150] = (40, 200, 230)
    img = np.clip(img + rng.normal(0, 4, img.shape), 0, 255).astype(np.uint8)
    for image in (img, np.ascontiguousarray(img[:, ::-1])):  # the left edge, the right
        seed = (gap + 75.0, 120.0) if image is img else (320.0 - gap - 76.0, 120.0)
        contour = detect_contour(image, seed)
        if cut:
            with pytest.raises(ValueError, match="reaches the image's border"):
                check_in_view(contour, image.shape, "object")
        else:
            check_in_view(contour, image.shape, "object")


def test_a_half_turn_tie_keeps_the_target_the_way_it_was_drawn():
    # a rectangle fits a heart equally well both ways up: the smaller turn is kept
    rect = rounded_rectangle(100.0, 70.0, 5.0)
    target = heart(88.0)
    rng = np.random.default_rng(3)
    for drawn in np.radians([-170.0, -100.0, -30.0, 20.0, 80.0, 160.0]):
        shown = rotate(target, drawn) + (200.0, -40.0)
        _, rotation = align_target(rect, shown)
        assert abs(rotation) <= math.pi / 2 + 1e-9
        for _ in range(3):  # a slightly different view of the same card cannot flip it
            other = rotate(shown, rng.normal(0.0, 0.002)) * rng.uniform(0.995, 1.005)
            wobbly = rect * (1.0 + rng.uniform(-0.003, 0.003, 2))
            _, jittered = align_target(wobbly, other)
            assert abs(math.remainder(jittered - rotation, 2 * math.pi)) < np.radians(1.0)
    # not a tie: an asymmetric object still decides by distance, whatever the size of turn
    blob = random_blob(40.0, seed=5, roughness=0.3) @ np.diag([1.4, 0.9])
    c, s = math.cos(3.0), math.sin(3.0)
    aligned, rotation = align_target(blob, blob @ np.array([[c, s], [-s, c]]))
    assert abs(math.remainder(rotation + 3.0, 2 * math.pi)) < 1e-6


def test_the_demo_scene_turns_its_target_the_same_way_in_every_noise_draw():
    turns = []
    for seed in range(4):
        _, details = define_task(demo_frame(seed), return_details=True)
        turns.append(details.rotation)
    assert np.ptp(turns) < np.radians(1.0)
    assert abs(np.degrees(turns[0]) + 30.0) < 1.0  # the card's 30 degree turn undone
