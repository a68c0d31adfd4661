"""The coarse stage scaled to the object, and the level set driven by a given speed."""

import numpy as np
import pytest

from vision import SceneLayout, detect_contour, fill_contour, render_scene
from vision.levelset import fast_level_set
from vision.scene import ellipse


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


@pytest.mark.parametrize("region_model", ["gaussian", "mixture"])
@pytest.mark.parametrize("size_mm", [36.0, 260.0])
def test_small_and_large_objects_from_their_centre(size_mm, region_model):
    """The first front starts near the object's own boundary (its strongest edge along
    the rays), so a sponge 35 px or 300 px across is found from its centre."""
    obj = ellipse(size_mm / 2, size_mm / 3, angle=0.4)
    frame = render_scene(obj, seed=2, layout=SceneLayout(colour="blue", clutter=False))
    _, det = detect_contour(
        frame.rgb, frame.object_seed, region_model=region_model, return_details=True
    )
    contour = detect_contour(frame.rgb, frame.object_seed, region_model=region_model)
    assert iou(fill_contour(contour, frame.shape), frame.object_mask) >= 0.97
    # the coarse stage's first front (a vertical line in the log-polar image) lies within
    # a factor 2.5 of the object's radius, whatever its size
    lp = det.logpolar
    start = int(det.coarse.inside.sum(axis=1).max())
    radius = np.sqrt(frame.object_mask.sum() / np.pi)
    assert 0.2 * radius < float(lp.radius(start)) < 2.5 * radius


def test_level_set_with_a_given_speed_finds_its_positive_region():
    h, w = 60, 80
    speed = -np.ones((h, w))
    speed[15:45, 20:60] = 1.0
    initial = np.zeros((h, w), bool)
    initial[28:32, 38:42] = True
    result = fast_level_set(np.zeros((h, w, 3)), initial, speed=speed, max_iter=400)
    assert result.converged
    truth = speed > 0
    assert iou(result.inside, truth) > 0.97
    # from a larger start it shrinks onto the same region
    big = np.zeros((h, w), bool)
    big[5:55, 5:75] = True
    shrunk = fast_level_set(np.zeros((h, w, 3)), big, speed=speed, max_iter=400)
    assert iou(shrunk.inside, truth) > 0.97


def test_level_set_speed_must_match_the_grid():
    with pytest.raises(ValueError, match="speed"):
        fast_level_set(np.zeros((5, 5, 3)), np.ones((5, 5), bool), speed=np.zeros((4, 5)))
    with pytest.raises(ValueError, match="speed"):
        fast_level_set(np.zeros((5, 5, 3)), np.ones((5, 5), bool), speed=np.full((5, 5), np.nan))
