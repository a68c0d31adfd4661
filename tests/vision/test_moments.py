"""Image moments of filled contours (paper III-C, ref. [20])."""

import math

import numpy as np
import pytest

from planner.geometry import contains
from vision import contour_moments, ellipse, fill_contour, random_blob
from vision.moments import mask_moments


def test_ellipse_moments_known_answer():
    a, b, angle = 40.0, 20.0, 0.5
    c = ellipse(a, b, angle=angle, n=2048) + [100.0, 80.0]
    m = contour_moments(c)
    assert m.area == pytest.approx(math.pi * a * b, rel=1e-4)
    assert np.allclose(m.centroid, [100.0, 80.0], atol=1e-6)
    assert m.angle == pytest.approx(angle, abs=1e-6)
    # the standard deviation of a filled ellipse along an axis is half its semi-axis
    assert m.major == pytest.approx(a / 2, rel=1e-4)
    assert m.minor == pytest.approx(b / 2, rel=1e-4)
    assert m.elongation == pytest.approx(2.0, rel=1e-4)


def test_main_axis_is_a_line_not_a_direction():
    for k, angle in enumerate(np.linspace(-3.0, 3.0, 13)):
        m = contour_moments(ellipse(30.0, 12.0, angle=angle) + k)
        assert -math.pi / 2 < m.angle <= math.pi / 2
        diff = math.remainder(m.angle - angle, math.pi)
        assert abs(diff) < 1e-6
    # the winding does not change the moments
    c = random_blob(20.0, seed=3)
    assert contour_moments(c[::-1]).area == pytest.approx(contour_moments(c).area)


def test_fill_contour_is_the_pixel_centre_rule_of_contains():
    rng = np.random.default_rng(0)
    for seed in range(6):
        c = random_blob(rng.uniform(5.0, 25.0), seed=seed, roughness=0.3) + rng.uniform(
            [5, 5], [55, 45]
        )
        mask = fill_contour(c, (50, 60))
        yy, xx = np.mgrid[0:50, 0:60]
        ref = contains(c, np.column_stack([xx.ravel(), yy.ravel()])).reshape(50, 60)
        assert np.array_equal(mask, ref)


def test_mask_moments_agree_with_contour_moments():
    c = ellipse(45.0, 25.0, angle=-0.4) + [80.0, 60.0]
    mask = fill_contour(c, (120, 160))
    mc, mm = contour_moments(c), mask_moments(mask)
    assert mm.area == pytest.approx(mc.area, rel=5e-3)
    assert np.allclose(mm.centroid, mc.centroid, atol=0.05)
    assert mm.angle == pytest.approx(mc.angle, abs=math.radians(0.3))


def test_fill_contour_clips_to_the_image():
    c = ellipse(30.0, 30.0) + [-5.0, 10.0]
    mask = fill_contour(c, (40, 40))
    assert mask[10, 0] and mask[10, 20] and not mask[10, 30]
    assert not fill_contour(c + 200.0, (40, 40)).any()


def test_degenerate_input_is_refused():
    with pytest.raises(ValueError, match="zero area"):
        mask_moments(np.zeros((10, 10), dtype=bool))
    with pytest.raises(ValueError, match="collinear"):
        contour_moments(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]))
    with pytest.raises(ValueError, match="finite"):
        fill_contour(np.array([[0.0, 0.0], [np.nan, 1.0], [2.0, 0.0]]), (5, 5))


@pytest.mark.parametrize("scale", [1e-9, 1e-4, 3.0, 1e6])  # 1e6: up to MAX_COORDINATE
def test_contour_moments_at_any_scale(scale):
    """A silhouette of size 1e-9 read zero area (OpenCV's float32 moments); the moments
    scale as they should, exactly for the powers of two they are taken at."""
    base = contour_moments(ellipse(40.0, 15.0, angle=0.4) + [5.0, -2.0])
    m = contour_moments(scale * (ellipse(40.0, 15.0, angle=0.4) + [5.0, -2.0]))
    assert m.area == pytest.approx(scale**2 * base.area, rel=1e-6)
    np.testing.assert_allclose(m.centroid, scale * base.centroid, rtol=1e-6)
    assert m.angle == pytest.approx(base.angle, abs=1e-6)
    assert m.major == pytest.approx(scale * base.major, rel=1e-6)
    assert m.minor == pytest.approx(scale * base.minor, rel=1e-6)
    assert base.area == pytest.approx(np.pi * 40.0 * 15.0, rel=1e-3)
