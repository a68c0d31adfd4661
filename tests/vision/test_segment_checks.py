"""Inputs of detect_contour and track_contour refused in one line (from a review)."""

import numpy as np
import pytest

from experiments.scenarios import demo_frame
from vision import detect_contour, track_contour


@pytest.fixture(scope="module")
def demo():
    frame = demo_frame()
    return frame, detect_contour(frame.rgb, frame.object_seed)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"band": -1.0}, "band needs region_model='mixture'"),
        ({"band": 5.0}, "band needs region_model='mixture'"),
        ({"shape_weight": np.nan}, "shape_weight"),
        ({"update_rate": 5.0}, "update_rate"),
        ({"predict_motion": "no"}, "predict_motion"),
    ],
)
def test_mixture_options_are_checked_with_the_single_gaussian_too(demo, options, match):
    # they were accepted and ignored, invalid values included
    frame, contour = demo
    with pytest.raises(ValueError, match=match):
        track_contour(frame.rgb, contour, **options)


def test_a_boolean_seed_is_refused(demo):
    frame, _ = demo
    with pytest.raises(ValueError, match="numeric"):
        detect_contour(frame.rgb, (True, 240))  # was read as x = 1


def test_an_outline_target_takes_no_depth(demo):
    # review E5: the depth was checked, then ignored
    frame, _ = demo
    with pytest.raises(ValueError, match="outline=True takes no depth"):
        detect_contour(frame.rgb, frame.target_seed, outline=True, depth=frame.depth)


def test_tracking_with_the_single_gaussian_says_only_detection_reads_depth(demo):
    # review E4: the message said the single Gaussian uses colour only
    frame, contour = demo
    with pytest.raises(ValueError, match="depth needs region_model='mixture'.*detect_contour"):
        track_contour(frame.rgb, contour, depth=frame.depth)
