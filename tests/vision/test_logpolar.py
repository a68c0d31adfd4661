"""Log-polar transform about a focal point (paper III-C, Fig. 5a)."""

import math

import cv2
import numpy as np
import pytest

from vision.logpolar import LogPolar


def test_points_round_trip_exactly():
    rng = np.random.default_rng(0)
    lp = LogPolar(centre=(321.3, 207.8), max_radius=700.0, size=(64, 48))
    px = rng.uniform([0, 0], [639, 479], size=(500, 2))
    back = lp.pixels_from_logpolar(lp.logpolar_from_pixels(px))
    assert np.allclose(back, px, atol=1e-9)
    lpts = np.column_stack([rng.uniform(0, 63, 200), rng.uniform(0, 48, 200)])
    again = lp.logpolar_from_pixels(lp.pixels_from_logpolar(lpts))
    assert np.allclose(again, lpts, atol=1e-9)


def test_point_map_is_the_sampling_of_cv2_warppolar():
    # warping the coordinate ramps X and Y reads back where each sample was taken
    h, w = 480, 640
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    lp = LogPolar.covering((h, w), (250.5, 260.25), (64, 32))
    wx, wy = lp.warp(xs), lp.warp(ys)
    flags = cv2.INTER_LINEAR | cv2.WARP_POLAR_LOG | cv2.WARP_FILL_OUTLIERS
    direct_x = cv2.warpPolar(xs, lp.size, lp.centre, lp.max_radius, flags)
    inside = lp.valid_mask((h, w)).ravel()
    assert np.array_equal(wx.ravel()[inside], direct_x.ravel()[inside])
    rows, cols = np.mgrid[0:32, 0:64]
    expected = lp.pixels_from_logpolar(np.column_stack([cols.ravel(), rows.ravel()]))
    got = np.column_stack([wx.ravel(), wy.ravel()])
    assert inside.sum() > 1000
    assert np.allclose(got[inside], expected[inside], atol=2e-3)


def test_valid_mask_and_covering_reach_every_corner():
    h, w = 120, 200
    lp = LogPolar.covering((h, w), (10.0, 100.0), (40, 36))
    far = math.hypot(w - 1 - 10.0, 100.0)
    assert lp.radius(lp.size[0] - 1) == pytest.approx(far + 1.0)
    valid = lp.valid_mask((h, w))
    assert valid[:, 0].all()  # the focal point itself
    # a sample is valid exactly when its pixel is inside the image
    rows, cols = np.mgrid[0:36, 0:40]
    p = lp.pixels_from_logpolar(np.column_stack([cols.ravel(), rows.ravel()]))
    inside = (p[:, 0] >= 0) & (p[:, 0] <= w - 1) & (p[:, 1] >= 0) & (p[:, 1] <= h - 1)
    assert np.array_equal(valid.ravel(), inside)


def test_unwarp_inverts_warp_for_a_disc_about_the_focal_point():
    h, w = 200, 240
    centre = (118.0, 97.0)
    radius = 40.0
    yy, xx = np.mgrid[0:h, 0:w]
    disc = np.hypot(xx - centre[0], yy - centre[1]) < radius
    lp = LogPolar.covering((h, w), centre, (64, 64))
    band = lp.warp(disc.astype(np.uint8) * 255) > 127
    back = lp.unwarp(band, (h, w))
    assert back.dtype == bool and back.shape == (h, w)
    # the disc comes back up to the width of a log-polar column at its radius
    r = np.hypot(xx - centre[0], yy - centre[1])
    col = lp.logpolar_from_pixels(np.array([[centre[0] + radius, centre[1]]]))[0, 0]
    assert back[r < lp.radius(col - 1.5)].all()
    assert not back[r > lp.radius(col + 1.5)].any()
    crop = lp.unwarp(band, (h, w), box=(50, 40, 150, 160))
    assert np.array_equal(crop, back[40:160, 50:150])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(centre=(np.nan, 1.0), max_radius=10.0, size=(8, 8)), "centre"),
        (dict(centre=(1.0, 1.0), max_radius=1.0, size=(8, 8)), "max_radius"),
        (dict(centre=(1.0, 1.0), max_radius=10.0, size=(1, 8)), "size"),
    ],
)
def test_bad_parameters_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LogPolar(**kwargs)


def test_bad_points_and_images_are_refused():
    lp = LogPolar(centre=(5.0, 5.0), max_radius=20.0, size=(8, 8))
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        lp.logpolar_from_pixels(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="logpolar_image"):
        lp.unwarp(np.zeros((4, 4), dtype=bool), (10, 10))
