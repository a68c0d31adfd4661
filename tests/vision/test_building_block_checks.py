"""Parameter checks of the log-polar and level-set building blocks (review T3).

OpenCV's "Insufficient memory" for a (100000, 100000) log-polar image, its assertion
``!_src.empty()`` for an empty one; fast_level_set ran on NaN features and a negative
variance floor, and divided by zero (RuntimeWarnings) with smooth_sigma=0.
"""

import numpy as np
import pytest

from experiments.scenarios import demo_frame
from vision import detect_contour
from vision.levelset import fast_level_set, region_models
from vision.logpolar import MAX_LOGPOLAR_SAMPLES, LogPolar


@pytest.mark.parametrize("size", [(100_000, 100_000), (MAX_LOGPOLAR_SAMPLES // 3 + 1, 3)])
def test_a_log_polar_image_beyond_the_bound_is_refused(size):
    with pytest.raises(ValueError, match="log-polar samples, more than 4194304"):
        LogPolar(centre=(5.0, 5.0), max_radius=20.0, size=size)


def test_the_largest_log_polar_image_is_accepted():
    lp = LogPolar(centre=(5.0, 5.0), max_radius=20.0, size=(2048, 2048))
    assert lp.size == (2048, 2048)


def test_detect_contour_with_a_huge_coarse_size_is_a_value_error():
    frame = demo_frame()
    with pytest.raises(ValueError, match="log-polar samples"):
        detect_contour(frame.rgb, frame.object_seed, coarse_size=(100_000, 100_000))


@pytest.mark.parametrize("shape", [(0, 0, 3), (0, 5), (4,), (2, 2, 2, 2)])
def test_warp_refuses_an_empty_or_malformed_image(shape):
    lp = LogPolar((25.0, 25.0), 30.0, (64, 64))
    with pytest.raises(ValueError, match=r"non-empty \(H, W\) or \(H, W, C\)"):
        lp.warp(np.zeros(shape, np.uint8))


def _grid():
    feats = np.zeros((20, 20, 3), np.float32)
    feats[5:15, 5:15] = 100.0
    init = np.zeros((20, 20), bool)
    init[8:12, 8:12] = True
    return feats, init


def test_the_level_set_still_finds_a_square():
    feats, init = _grid()
    result = fast_level_set(feats, init)
    assert result.inside.sum() == 100 and result.inside[5:15, 5:15].all()


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_the_level_set_refuses_non_finite_features(bad):
    feats, init = _grid()
    feats[0, 0, 1] = bad
    with pytest.raises(ValueError, match="features must be finite"):
        fast_level_set(feats, init)
    with pytest.raises(ValueError, match="features must be finite"):
        region_models(feats, init, np.ones_like(init))


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"variance_floor": -1.0}, "variance_floor must be finite and >= 0"),
        ({"variance_floor": np.nan}, "variance_floor must be finite and >= 0"),
        ({"smooth_sigma": 0.0}, r"smooth_sigma \(px\) must be finite and > 0"),
        ({"smooth_sigma": -2.0}, r"smooth_sigma \(px\) must be finite and > 0"),
        ({"smooth_sigma": "1"}, r"smooth_sigma \(px\) must be a number"),
    ],
)
def test_the_level_set_refuses_bad_options(options, match):
    feats, init = _grid()
    with pytest.raises(ValueError, match=match):
        fast_level_set(feats, init, **options)


def test_region_models_refuses_a_negative_floor():
    feats, init = _grid()
    with pytest.raises(ValueError, match="variance_floor must be finite and >= 0"):
        region_models(feats, init, np.ones_like(init), variance_floor=-0.5)
