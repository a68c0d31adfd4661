"""The renderer's parameters are checked with messages naming them (review T3 and the
cosmetic list): TypeErrors from numpy or float(), "high - low < 0" for an 8 x 6 camera,
a MemoryError for a 100000 x 100000 one, a truthy "no" for clutter, a 1e9 mm object
depth rendered with an int16 overflow, and a seed (True, 240) taken as x = 1."""

import dataclasses
import warnings

import numpy as np
import pytest

from experiments.scenarios import demo_frame
from vision import KinectCamera, SceneLayout, SensorModel, render_scene, rounded_rectangle
from vision.depthcue import MAX_DEPTH_MM
from vision.scene import MAX_RENDER_PIXELS, MIN_RENDER_SIDE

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


@pytest.mark.parametrize(
    ("size", "match"),
    [
        ((8, 6), "8 x 6 px image cannot be rendered"),
        ((MIN_RENDER_SIDE - 1, 480), "at least 64 px"),
        ((100_000, 100_000), f"at most {MAX_RENDER_PIXELS} px"),
    ],
)
def test_cameras_too_small_or_too_large_to_render_are_refused(size, match):
    with pytest.raises(ValueError, match=match):
        SensorModel(camera=KinectCamera(*size))


def test_the_smallest_camera_renders():
    cam = KinectCamera(MIN_RENDER_SIDE, MIN_RENDER_SIDE)
    frame = render_scene(rounded_rectangle(10.0, 8.0, 2.0), sensor=SensorModel(camera=cam))
    assert frame.shape == (MIN_RENDER_SIDE, MIN_RENDER_SIDE) and frame.object_mask.any()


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
