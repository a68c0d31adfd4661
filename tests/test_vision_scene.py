"""Synthetic RGB-D frames of the setup (paper Fig. 1b) and their ground truth."""

from pathlib import Path

import numpy as np
import pytest

import experiments
from vision import (
    Frame,
    KinectCamera,
    contour_moments,
    ellipse,
    fill_contour,
    render_scene,
    rounded_rectangle,
    silhouette,
)

KIMIA = Path(experiments.__file__).parent / "data" / "kimia99"


def test_same_seed_same_frame_other_seed_other_noise():
    obj, tgt = rounded_rectangle(100.0, 60.0, 10.0), ellipse(40.0, 25.0)
    a = render_scene(obj, tgt, seed=3)
    b = render_scene(obj, tgt, seed=3)
    c = render_scene(obj, tgt, seed=4)
    assert np.array_equal(a.rgb, b.rgb)
    assert np.array_equal(a.depth, b.depth, equal_nan=True)
    assert not np.array_equal(a.rgb, c.rgb)
    assert np.array_equal(a.object_mask, c.object_mask)


def test_frame_layout_and_ground_truth():
    cam = KinectCamera()
    obj = rounded_rectangle(100.0, 60.0, 10.0, angle=0.2)
    f = render_scene(obj, ellipse(40.0, 25.0), seed=0, object_depth=620.0, target_depth=760.0)
    assert isinstance(f, Frame)
    assert f.rgb.shape == (480, 640, 3) and f.rgb.dtype == np.uint8
    assert f.depth.shape == (480, 640) and f.depth.dtype == np.float32
    assert np.array_equal(f.object_mask, fill_contour(f.object_px, f.shape))
    assert np.array_equal(f.target_mask, fill_contour(f.target_px, f.shape))
    sx, sy = (int(round(v)) for v in f.object_seed)
    tx, ty = (int(round(v)) for v in f.target_seed)
    assert f.object_mask[sy, sx] and f.target_mask[ty, tx]
    # the object is drawn at its depth: back to the palm frame it is the given contour
    back = cam.pixels_to_palm(f.object_px, 620.0, f.palm_centre_px)
    assert np.allclose(back, obj, atol=1e-9)
    # the target appears smaller by the ratio of depths (eq. (3))
    ratio = contour_moments(f.target_px).area / contour_moments(ellipse(40.0, 25.0)).area
    assert ratio == pytest.approx((cam.focal_px / 760.0) ** 2, rel=2e-3)
    assert np.nanmedian(f.depth[f.object_mask]) == pytest.approx(620.0, abs=1.0)
    assert np.nanmedian(f.depth[f.target_mask]) == pytest.approx(760.0, abs=1.0)
    assert 0.0005 < np.isnan(f.depth).mean() < 0.005


def test_target_is_turned_about_its_centroid():
    tgt = rounded_rectangle(90.0, 40.0, 8.0)
    f = render_scene(
        ellipse(40.0, 30.0),
        tgt,
        seed=1,
        target_rotation=np.radians(30.0),
        target_centre_px=(500.0, 300.0),
        target_depth=800.0,
    )
    # in mm on the card's plane (the pixel axes differ by the focal lengths' ratio)
    card = f.camera.pixels_to_palm(f.target_px, 800.0, (500.0, 300.0))
    m = contour_moments(card)
    assert np.degrees(m.angle) == pytest.approx(30.0, abs=1e-4)
    assert np.allclose(m.centroid, 0.0, atol=1e-5)
    assert m.area == pytest.approx(contour_moments(tgt).area, rel=1e-6)


def test_sensor_noise_has_the_requested_sigma():
    f = render_scene(
        ellipse(30.0, 20.0), seed=2, clutter=False, light=0.0, blur=0.0, noise_sigma=6.0
    )
    patch = f.rgb[20:120, 20:160].astype(np.float64)  # the bare table
    assert patch.std(axis=(0, 1)) == pytest.approx([6.0, 6.0, 6.0], rel=0.08)
    clean = render_scene(
        ellipse(30.0, 20.0), seed=2, clutter=False, light=0.0, blur=0.0, noise_sigma=0.0
    )
    assert clean.rgb[20:120, 20:160].std(axis=(0, 1)).max() == 0.0


def test_silhouette_from_kimia():
    c = silhouette(KIMIA / "trainimage2_1.png", 150.0)
    assert np.ptp(c, axis=0).max() == pytest.approx(150.0)
    assert np.allclose(contour_moments(c).centroid, 0.0, atol=1e-5)
    f = render_scene(c, seed=0)
    assert f.object_mask.sum() > 5000


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"colour": "teal"}, "unknown colour"),
        ({"colour": (0, 300, 0)}, "BGR triple"),
        ({"target_style": "dashed"}, "target_style"),
        ({"object_depth": -5.0}, "object_depth"),
    ],
)
def test_bad_parameters_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        render_scene(ellipse(30.0, 20.0), ellipse(20.0, 10.0), **kwargs)


def test_frame_validation():
    rgb = np.zeros((4, 5, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match="same size"):
        Frame(rgb=rgb, depth=np.zeros((4, 4), np.float32), camera=KinectCamera(5, 4))
    with pytest.raises(ValueError, match="float"):
        Frame(rgb=rgb, depth=np.zeros((4, 5), np.uint16), camera=KinectCamera(5, 4))
    with pytest.raises(ValueError, match="camera is 640 x 480"):
        Frame(rgb=rgb, depth=np.zeros((4, 5), np.float32))
    with pytest.raises(ValueError, match="uint8"):
        Frame(rgb=rgb.astype(float), depth=np.zeros((4, 5), np.float32))
