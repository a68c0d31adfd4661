"""A region that fills the frame is no object; one cut by three borders still is."""

import cv2
import numpy as np
import pytest

import vision
from experiments.scenarios import demo_frame


def test_a_grey_demo_frame_is_refused_not_returned_whole():
    """Without colour the mixture once took the whole frame (IoU 0.018) as the object."""
    frame = demo_frame()
    grey = cv2.cvtColor(frame.rgb, cv2.COLOR_BGR2GRAY)
    for model in ("mixture", "gaussian"):
        with pytest.raises(ValueError, match="no object found"):
            vision.detect_contour(grey, frame.object_seed, region_model=model)


@pytest.mark.parametrize("model", ["mixture", "gaussian"])
def test_an_object_cut_by_three_borders_is_found(model):
    img = np.full((240, 320, 3), 40, np.uint8)
    img[:, :200] = (30, 160, 220)
    noise = np.random.default_rng(0).normal(0, 6, img.shape)
    img = np.clip(img + noise, 0, 255).astype(np.uint8)
    contour = vision.detect_contour(img, (100, 120), region_model=model)
    mask = vision.fill_contour(contour, (240, 320))
    truth = np.zeros((240, 320), bool)
    truth[:, :200] = True
    assert (mask & truth).sum() / (mask | truth).sum() > 0.98


@pytest.mark.parametrize("size", ["64", b"64", (64.0, True), ("64", "64")])
def test_coarse_size_takes_numbers_only(size):
    frame = demo_frame()
    with pytest.raises(ValueError, match="coarse_size"):
        vision.detect_contour(frame.rgb, frame.object_seed, coarse_size=size)
