"""ContourObserver refuses bad options when built and bad fingertips before reading a frame."""

import numpy as np
import pytest

from vision import ContourObserver, PalmView
from vision.camera import KinectCamera
from vision.scene import ellipse


def _observer(**kwargs):
    calls = []

    def source():
        calls.append(1)
        raise AssertionError("the frame must not be read for bad fingertips")

    view = PalmView(KinectCamera(), (320.0, 240.0), 700.0)
    return ContourObserver(source, view, ellipse(40.0, 30.0), **kwargs), calls


def test_unknown_tracking_keywords_are_refused_at_construction():
    with pytest.raises(ValueError, match=r"track_options \['foo'\]"):
        _observer(track_options={"foo": 1})
    with pytest.raises(ValueError, match="not keywords"):
        _observer(track_options={"previous": np.zeros((3, 2))})  # the observer's own
    with pytest.raises(ValueError, match="must be a dict"):
        _observer(track_options=[("band", 3.0)])
    observer, _ = _observer(track_options={"region_model": "mixture", "band": 3.0})
    assert observer.track_options == {"region_model": "mixture", "band": 3.0}


@pytest.mark.parametrize(
    "tips, radius, match",
    [
        (np.full((3, 2), np.nan), 11.5, "fingertips"),
        (np.zeros((2, 1)), 11.5, "fingertips"),
        (np.zeros(3), 11.5, "fingertips"),
        (np.zeros((3, 2)), -1.0, "radius"),
        (np.zeros((3, 2)), np.inf, "radius"),
        (np.zeros((3, 2)), "2", "radius"),
        (np.zeros((3, 2)), True, "radius"),
    ],
)
def test_bad_fingertips_are_refused_before_the_frame_is_read(tips, radius, match):
    observer, calls = _observer()
    with pytest.raises(ValueError, match=match):
        observer(tips, radius)
    assert not calls
