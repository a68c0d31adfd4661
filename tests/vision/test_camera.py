"""Kinect pinhole model of eq. (3)."""

import numpy as np
import pytest

from vision import KinectCamera


def test_focal_length_from_both_fields_of_view():
    cam = KinectCamera()
    assert abs(cam.focal_x - 532.0) < 1.0
    assert abs(cam.focal_y - 532.0) < 1.0
    assert abs(cam.focal_px - 532.0) < 1.0


def test_mm_per_px_at_one_metre():
    cam = KinectCamera()
    assert cam.mm_per_px(1000.0) == pytest.approx(1.88, abs=0.005)
    assert np.allclose(
        cam.mm_per_px(np.array([500.0, 1000.0])), [500 / cam.focal_px, 1000 / cam.focal_px]
    )


def test_project_deproject_round_trip():
    rng = np.random.default_rng(0)
    cam = KinectCamera()
    px = rng.uniform([0, 0], [639, 479], size=(200, 2))
    z = rng.uniform(500, 1500, 200)
    pts = cam.deproject(px, z)
    assert np.allclose(cam.project(pts), px, atol=1e-9)
    assert np.allclose(pts[:, 2], z)
    # A length of L px at depth z measures L * gamma(z) mm.
    a, b = cam.deproject(np.array([[100.0, 240.0], [300.0, 240.0]]), 800.0)
    assert np.linalg.norm(a - b) == pytest.approx(200.0 * cam.focal_x**-1 * 800.0)


def test_scale_factor_is_ratio_of_gammas():
    cam = KinectCamera()
    assert cam.scale_factor(800.0, 1000.0) == pytest.approx(0.8)
    assert cam.scale_factor(800.0, 1000.0) == pytest.approx(
        cam.mm_per_px(800.0) / cam.mm_per_px(1000.0)
    )


def test_palm_frame_origin():
    cam = KinectCamera()
    out = cam.pixels_to_palm(np.array([[320.0, 240.0], [330.0, 240.0]]), 900.0, (320.0, 240.0))
    assert np.allclose(out[0], 0.0)
    assert out[1, 0] == pytest.approx(10.0 * 900.0 / cam.focal_x)


@pytest.mark.parametrize("z", [0.0, -5.0, np.nan, np.inf])
def test_bad_depth_raises(z):
    with pytest.raises(ValueError, match="depth"):
        KinectCamera().mm_per_px(z)


def test_bad_shapes_raise():
    cam = KinectCamera()
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        cam.deproject(np.zeros((3, 3)), 1.0)
    with pytest.raises(ValueError):
        KinectCamera(width=0)
    with pytest.raises(ValueError):
        KinectCamera(fov_vertical=190.0)
