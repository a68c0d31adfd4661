"""The renderer's parameters are checked with messages naming them (review T3 and the
cosmetic list): TypeErrors from numpy or float(), "high - low < 0" for an 8 x 6 camera
drawn with clutter (without clutter any camera renders: review D4), a MemoryError for a
100000 x 100000 one, a truthy "no" for clutter, a 1e9 mm object depth rendered with an
int16 overflow, and a seed (True, 240) taken as x = 1."""

import dataclasses
import warnings

import numpy as np
import pytest

from experiments.scenarios import demo_frame, heart
from planner.geometry import signed_area
from vision import (
    KinectCamera,
    SceneLayout,
    SensorModel,
    detect_contour,
    fill_contour,
    render_scene,
    rounded_rectangle,
)
from vision.depthcue import MAX_DEPTH_MM
from vision.scene import MAX_RENDER_PIXELS, MIN_CLUTTER_SIDE

SPONGE = rounded_rectangle(100.0, 70.0, 5.0)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"seed": 1.5}, "seed must be an integer >= 0, received 1.5"),
        ({"seed": -1}, "seed must be an integer >= 0, received -1"),
        ({"seed": True}, "seed must be an integer >= 0, received True"),
        ({"layout_seed": "a"}, "layout_seed must be an integer >= 0, received 'a'"),
        ({"layout_seed": -3}, "layout_seed must be an integer >= 0"),
    ],
)
def test_render_scene_refuses_bad_seeds(options, match):
    with pytest.raises(ValueError, match=match):
        render_scene(SPONGE, **options)


def test_numpy_integer_seeds_are_taken():
    a = render_scene(SPONGE, seed=np.int64(3), layout_seed=np.uint8(2))
    b = render_scene(SPONGE, seed=3, layout_seed=2)
    np.testing.assert_array_equal(a.rgb, b.rgb)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"noise_sigma": "a"}, "noise_sigma must be a finite number and >= 0, received 'a'"),
        ({"blur": -1.0}, "blur must be a finite number and >= 0"),
        ({"light": True}, "light must be a finite number"),
        ({"depth_holes": "x"}, "depth_holes must be a finite number"),
        ({"depth_holes": 1.0}, r"depth_holes must be in \[0, 1\)"),
    ],
)
def test_sensor_model_names_the_bad_field(options, match):
    with pytest.raises(ValueError, match=match):
        SensorModel(**options)


def test_a_camera_too_large_to_draw_in_memory_is_refused():
    with pytest.raises(
        ValueError, match=f"100000 x 100000 px image .* at most {MAX_RENDER_PIXELS} px"
    ):
        SensorModel(camera=KinectCamera(100_000, 100_000))


def _iou(a, b):
    return float((a & b).sum() / (a | b).sum())


@pytest.mark.parametrize("size", [(80, 60), (120, 48)])
def test_small_cameras_render_and_the_sponge_is_found_without_clutter(size):
    """Review D4: 80 x 60 and 120 x 48 were refused (a 64 px bound) though they render."""
    layout = SceneLayout(clutter=False)
    cam = KinectCamera(*size)
    frame = render_scene(SPONGE, heart(88.0), layout=layout, sensor=SensorModel(camera=cam))
    assert frame.shape == size[::-1]
    # the drawn mask against the projected outline's area, to within half its perimeter
    outline = frame.object_px
    perimeter = np.linalg.norm(np.diff(outline, axis=0, append=outline[:1]), axis=1).sum()
    assert abs(frame.object_mask.sum() - abs(signed_area(outline))) < 0.5 * perimeter
    found = fill_contour(detect_contour(frame.rgb, frame.object_seed), frame.shape)
    assert _iou(found, frame.object_mask) > 0.7


@pytest.mark.parametrize("size", [(1, 1), (8, 6)])
def test_any_camera_renders_without_clutter(size):
    frame = render_scene(
        SPONGE,
        heart(88.0),
        layout=SceneLayout(clutter=False),
        sensor=SensorModel(camera=KinectCamera(*size)),
    )
    assert frame.rgb.shape == (*size[::-1], 3) and frame.depth.shape == size[::-1]


@pytest.mark.parametrize("size", [(80, 60), (MIN_CLUTTER_SIDE, MIN_CLUTTER_SIDE)])
def test_cameras_of_the_clutter_bound_render_clutter(size):
    """Every layout seed: at 59 px a side most seeds gave numpy's 'high - low < 0'."""
    sensor = SensorModel(camera=KinectCamera(*size))
    for layout_seed in range(12):
        frame = render_scene(SPONGE, heart(88.0), sensor=sensor, layout_seed=layout_seed)
        assert frame.shape == size[::-1]


@pytest.mark.parametrize("size", [(60, 45), (MIN_CLUTTER_SIDE - 1, 480), (8, 6)])
def test_a_camera_too_small_for_the_clutter_is_refused_with_its_size(size):
    sensor = SensorModel(camera=KinectCamera(*size))  # the camera alone is fine
    w, h = size
    match = (
        f"the camera's {w} x {h} px image is too small for the layout's clutter: each side "
        f"must be at least {MIN_CLUTTER_SIDE} px"
    )
    with pytest.raises(ValueError, match=match) as refused:
        render_scene(SPONGE, heart(88.0), sensor=sensor)
    assert "\n" not in str(refused.value)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"fingertip_radius": "a"}, r"fingertip_radius \(mm\) must be a finite number and > 0"),
        ({"fingertip_radius": 0.0}, r"fingertip_radius \(mm\) must be a finite number and > 0"),
        ({"palm_colour": "grey"}, "palm_colour must be a BGR triple in .0, 255., received 'grey'"),
        ({"palm_colour": (1, 2, "a")}, "palm_colour must be a BGR triple"),
        ({"colour": (1, 2, "a")}, "colour must be a BGR triple"),
        ({"colour": (300, 0, 0)}, "colour must be a BGR triple"),
        ({"clutter": "no"}, "clutter must be True or False, received 'no'"),
        ({"clutter": 0}, "clutter must be True or False"),
        ({"object_depth": 1e9}, "beyond the sensor's range"),
        ({"object_depth": MAX_DEPTH_MM}, "up to 10180 mm from the camera"),
        ({"target_depth": MAX_DEPTH_MM + 1.0}, "beyond the sensor's range"),
    ],
)
def test_scene_layout_names_the_bad_field(options, match):
    with pytest.raises(ValueError, match=match):
        SceneLayout(**options)


def test_a_far_scene_has_no_reading_beyond_the_sensor_range():
    """At 9.8 m the Kinect noise (274 mm) puts some table readings past 10 m: missing."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        frame = render_scene(SPONGE, layout=SceneLayout(object_depth=9800.0))
    assert np.nanmax(frame.depth) <= MAX_DEPTH_MM
    readings = np.isfinite(frame.depth)
    assert 0.3 < readings.mean() < 0.9  # the table, 9980 mm away, half beyond 10 m


@pytest.mark.parametrize("seed", [(True, 240), (1.0, False), ("a", 2.0)])
def test_a_frame_refuses_boolean_or_string_seeds(seed):
    with pytest.raises(ValueError, match=r"object_seed must be a finite \(x, y\) pair"):
        dataclasses.replace(demo_frame(), object_seed=seed)
