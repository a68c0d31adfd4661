"""Scene, shape and camera values the reviewer's fuzzing found accepted that must be refused.

Each bad value was accepted before the fix: a fractional image size, shapes of zero,
negative or NaN size (all zeros, or a mirrored shape), too few points, a NaN or negative
texture (a RuntimeWarning at render time) and a palm nearer the camera than the sponge.
"""

from pathlib import Path

import cv2
import numpy as np
import pytest

import experiments
from vision import (
    KinectCamera,
    SceneLayout,
    contour_moments,
    ellipse,
    random_blob,
    render_scene,
    rounded_rectangle,
    silhouette,
)
from vision.effects import finger_shadow, pore_darkening, scouring_weight, specular_weight

SPONGE_PX = ellipse(40.0, 30.0) + [100.0, 100.0]
BOX = (50, 60, 150, 140)
KIMIA = Path(experiments.__file__).parent / "data" / "kimia99" / "trainimage2_1.png"


def _disc_image() -> np.ndarray:
    image = np.zeros((64, 64), np.uint8)
    cv2.circle(image, (32, 32), 20, 255, -1)
    return image


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"width": 640.5}, "width"),
        ({"width": 640.0}, "width"),
        ({"height": 479.9}, "height"),
        ({"height": True}, "height"),
        ({"width": "640"}, "width"),
        ({"width": -640}, "width"),
        ({"height": 0}, "height"),
        ({"fov_vertical": float("nan")}, "fov_vertical"),
        ({"fov_horizontal": "wide"}, "fov_horizontal"),
        ({"principal_point": (np.nan, 240.0)}, "principal_point"),
        ({"principal_point": (1.0, 2.0, 3.0)}, "principal_point"),
    ],
)
def test_camera_size_must_be_positive_integers(kwargs, match):
    with pytest.raises(ValueError, match=rf"{match}.*received"):
        KinectCamera(**kwargs)


def test_camera_accepts_numpy_integers_and_stores_ints():
    cam = KinectCamera(width=np.int64(320), height=np.uint16(240))
    assert (cam.width, cam.height) == (320, 240)
    assert type(cam.width) is int and type(cam.height) is int
    assert KinectCamera(principal_point=(300, 200)).centre == (300.0, 200.0)


@pytest.mark.parametrize("size", [0.0, -150.0, np.nan, np.inf, True, "150"])
def test_silhouette_size_must_be_positive(size):
    with pytest.raises(ValueError, match=r"size.*received"):
        silhouette(KIMIA, size)
    with pytest.raises(ValueError, match=r"size.*received"):
        silhouette(_disc_image(), size)


def test_silhouette_keeps_its_size_and_orientation():
    c = silhouette(_disc_image(), 30.0)
    assert np.ptp(c, axis=0).max() == pytest.approx(30.0)
    assert contour_moments(c).area > 0  # counter-clockwise, not mirrored
    with pytest.raises(ValueError, match="angle"):
        silhouette(_disc_image(), 30.0, angle=np.nan)


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((0.0, 5.0), {}, "a "),
        ((5.0, 0.0), {}, "b "),
        ((-5.0, 4.0), {}, "a "),
        ((5.0, np.nan), {}, "b "),
        ((5.0, 4.0), {"n": 2}, "n "),
        ((5.0, 4.0), {"n": 0}, "n "),
        ((5.0, 4.0), {"n": 16.5}, "n "),
        ((5.0, 4.0), {"angle": np.inf}, "angle"),
    ],
)
def test_ellipse_refuses_non_positive_axes_and_too_few_points(args, kwargs, match):
    with pytest.raises(ValueError, match=rf"{match}.*received"):
        ellipse(*args, **kwargs)


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((-5.0,), {}, "radius"),
        ((0.0,), {}, "radius"),
        ((np.nan,), {}, "radius"),
        ((20.0,), {"n": 2}, "n "),
        ((20.0,), {"roughness": 1.0}, "roughness"),
        ((20.0,), {"roughness": -0.1}, "roughness"),
        ((20.0,), {"harmonics": 1}, "harmonics"),
    ],
)
def test_random_blob_refuses_non_positive_radius_and_too_few_points(args, kwargs, match):
    with pytest.raises(ValueError, match=rf"{match}.*received"):
        random_blob(*args, **kwargs)


def test_valid_shapes_are_unchanged():
    t = np.linspace(0.0, 2.0 * np.pi, 3, endpoint=False)
    np.testing.assert_array_equal(
        ellipse(5.0, 4.0, n=3), np.column_stack([5 * np.cos(t), 4 * np.sin(t)])
    )
    blob = random_blob(20.0, seed=3, roughness=0.99, n=64)
    assert blob.shape == (64, 2) and np.all(np.linalg.norm(blob, axis=1) > 0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"texture": float("nan")}, "texture"),
        ({"texture": -1.0}, "texture"),
        ({"texture": float("inf")}, "texture"),
        ({"object_depth": 600.0, "palm_depth": 550.0}, "palm_depth"),
        ({"object_depth": 600.0, "palm_depth": 600.0}, "palm_depth"),
        ({"palm_depth": float("nan")}, "palm_depth"),
        ({"target_depth": -100.0}, "target_depth"),
        ({"target_depth": float("nan")}, "target_depth"),
        ({"target_rotation": float("nan")}, "target_rotation"),
        ({"palm_centre_px": (np.nan, 10.0)}, "palm_centre_px"),
        ({"target_centre_px": (1.0, 2.0, 3.0)}, "target_centre_px"),
    ],
)
def test_scene_layout_refuses_bad_texture_and_depths(kwargs, match):
    with pytest.raises(ValueError, match=rf"{match}.*received"):
        SceneLayout(**kwargs)


def test_scene_layout_keeps_valid_depths_and_renders():
    layout = SceneLayout(object_depth=600.0, palm_depth=640.0, target_depth=500.0, texture=0.0)
    frame = render_scene(ellipse(40.0, 30.0), ellipse(30.0, 40.0), layout=layout, seed=0)
    assert frame.object_mask.any() and frame.target_mask.any()


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((-10.0, 20.0, 1.0), {}, "width"),
        ((10.0, np.nan, 1.0), {}, "height"),
        ((10.0, 20.0, 1.0), {"spacing": 0.0}, "spacing"),
        ((10.0, 20.0, 6.0), {}, "radius"),
    ],
)
def test_rounded_rectangle_names_the_bad_side(args, kwargs, match):
    with pytest.raises(ValueError, match=rf"{match}.*received"):
        rounded_rectangle(*args, **kwargs)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: scouring_weight(SPONGE_PX, BOX, np.nan), "fraction"),
        (lambda: scouring_weight(SPONGE_PX, BOX, 2.0), "fraction"),
        (lambda: pore_darkening(BOX, np.array([100, 100]), -1.0), "strength"),
        (lambda: specular_weight(SPONGE_PX, BOX, np.nan), "strength"),
        (lambda: specular_weight(SPONGE_PX, BOX, "0.5"), "strength"),
        (lambda: finger_shadow((200, 200), SPONGE_PX, 20.0, 2.0), "strength"),
        (lambda: finger_shadow((200, 200), SPONGE_PX, -20.0, 0.5), "finger_px"),
        (lambda: SceneLayout(shadow=np.nan), "shadow"),
        (lambda: SceneLayout(pores=True), "pores"),
    ],
)
def test_effects_refuse_strengths_out_of_range(call, match):
    with pytest.raises(ValueError, match=rf"{match}.*received"):
        call()


def test_effects_in_range_are_unchanged():
    assert np.all(pore_darkening(BOX, np.array([100, 100]), 0.0) == 1.0)
    assert np.all(finger_shadow((200, 200), SPONGE_PX, 20.0, 0.0) == 1.0)
    assert specular_weight(SPONGE_PX, BOX, 1.0).max() <= 1.0
