"""Targets printed as outlines in coloured ink, with thin lines, or seen blurred.

The outline rule of :func:`vision.detect_contour` first looked for the line only among
the pixels on the background's side of the level set; a line of blue or red ink, a
1 px line, or a line blurred by the optics is not nearer the background than the card,
and the whole card came back as the target (IoU 0.23), unrefused.
"""

from dataclasses import replace

import cv2
import numpy as np
import pytest

from experiments.scenarios import DEMO_LAYOUT, demo_frame, heart, kimia_contour
from vision import (
    SensorModel,
    define_task,
    detect_contour,
    fill_contour,
    render_scene,
    rounded_rectangle,
)


def _card_with_ellipse(width, colour, *, filled=False):
    """The demo frame with a white card holding an ellipse drawn in ``colour``."""
    rng = np.random.default_rng(0)
    img = demo_frame().rgb.copy()
    cv2.rectangle(img, (380, 300), (600, 470), (222, 226, 226), -1)
    cv2.ellipse(img, (490, 385), (60, 45), 0, 0, 360, colour, -1 if filled else width)
    truth = cv2.ellipse(np.zeros(img.shape[:2], np.uint8), (490, 385), (60, 45), 0, 0, 360, 1, -1)
    img = np.clip(cv2.GaussianBlur(img, (0, 0), 1.0) + rng.normal(0, 6, img.shape), 0, 255)
    return img.astype(np.uint8), truth.astype(bool)


@pytest.mark.parametrize(
    ("width", "colour"),
    [
        (3, (40, 38, 42)),
        (1, (40, 38, 42)),
        (3, (160, 60, 20)),
        (3, (40, 40, 200)),
        (5, (160, 60, 20)),
    ],
    ids=["grey-3px", "grey-1px", "blue-3px", "red-3px", "blue-5px"],
)
def test_an_outline_in_any_ink_is_the_shape_not_the_card(width, colour):
    img, truth = _card_with_ellipse(width, colour)
    mask = fill_contour(detect_contour(img, (490, 385), outline=True), truth.shape)
    assert (mask & truth).sum() / (mask | truth).sum() >= 0.88
    assert mask.sum() < 1.25 * truth.sum()  # the card is 4.4 times the ellipse


def test_a_filled_print_in_ink_is_unchanged_by_the_outline_rule():
    img, truth = _card_with_ellipse(0, (160, 60, 20), filled=True)
    mask = fill_contour(detect_contour(img, (490, 385), outline=True), truth.shape)
    assert (mask & truth).sum() / (mask | truth).sum() >= 0.97


@pytest.mark.parametrize("blur", [2.5, 3.0])
def test_a_blurred_outline_target_is_measured_at_its_size(blur):
    frame = render_scene(
        rounded_rectangle(100, 70, 5),
        heart(88),
        layout=replace(DEMO_LAYOUT, target_style="outline"),
        sensor=SensorModel(blur=blur),
    )
    extent = np.ptp(define_task(frame).target, axis=0)
    sharp = np.ptp(define_task(demo_frame()).target, axis=0)
    # the card is 150 mm; the heart with its line 88 x 76 mm
    assert np.all(np.abs(extent - sharp) < 6.0), (extent, sharp)


def test_a_speck_inside_a_thin_outline_is_refused_not_made_the_target():
    # a 70 mm wrench printed as an outline: on this noise draw the level set kept 8 px
    # inside the line, which define_task made a 3 x 2.5 mm target
    layout = replace(
        DEMO_LAYOUT, target_style="outline", target_rotation=-1.5367, target_depth=734.4
    )
    frame = render_scene(
        rounded_rectangle(100, 70, 5), kimia_contour("trainimage9_9", 69.6), layout=layout, seed=20
    )
    with pytest.raises(ValueError, match="too small for a contour"):
        detect_contour(frame.rgb, frame.target_seed, outline=True)
    with pytest.raises(ValueError, match="too small for a contour"):
        define_task(frame)
