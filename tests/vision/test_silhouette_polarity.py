"""silhouette() takes the side that does not hold the image's border (review S9).

A black-on-white image, or a mask whose object fills the frame, came back as the image's
own outline, a square; a missing file printed OpenCV's warning before the ValueError.
"""

import cv2
import numpy as np
import pytest

from vision.scene import silhouette


def _ellipse_image(h=100, w=120):
    img = np.zeros((h, w), np.uint8)
    cv2.ellipse(img, (60, 50), (40, 18), 20.0, 0, 360, 255, -1)
    return img


def test_black_on_white_gives_the_same_shape_as_white_on_black():
    img = _ellipse_image()
    white = silhouette(img, 80.0)
    np.testing.assert_array_equal(silhouette(255 - img, 80.0), white)
    # the shape, not the 120 x 100 frame: a turned ellipse, its box longer than wide
    extent = np.ptp(white, axis=0)
    assert extent.max() == pytest.approx(80.0)
    assert 1.3 < extent.max() / extent.min() < 2.0


def test_an_inverted_mask_and_a_colour_file_follow_the_same_rule(tmp_path):
    img = _ellipse_image()
    white = silhouette(img, 50.0)
    np.testing.assert_array_equal(silhouette(img == 0, 50.0), white)
    np.testing.assert_array_equal(silhouette((img == 0).astype(np.uint8), 50.0), white)
    path = tmp_path / "black_on_white.png"
    cv2.imwrite(str(path), cv2.cvtColor(255 - img, cv2.COLOR_GRAY2BGR))
    np.testing.assert_array_equal(silhouette(path, 50.0), white)


@pytest.mark.parametrize("value", [True, 1, 255])
def test_a_frame_filled_with_one_value_is_refused(value):
    image = np.full((40, 50), value, dtype=bool if value is True else np.uint8)
    with pytest.raises(ValueError, match="no object: it is white .* throughout"):
        silhouette(image, 10.0)


def test_an_object_spanning_the_image_border_to_border_is_refused():
    cross = np.zeros((60, 60), np.uint8)
    cross[25:35, :] = 255
    cross[:, 25:35] = 255
    with pytest.raises(ValueError, match="spans the image from border to border"):
        silhouette(cross, 10.0)


def test_a_missing_file_is_refused_before_opencv_reads_it(tmp_path, capfd):
    with pytest.raises(ValueError, match="no such file"):
        silhouette(tmp_path / "nope.png", 10.0)
    assert capfd.readouterr().err == ""
