"""silhouette() reads white on black unless the white is the frame itself (reviews S9, D2).

A black-on-white image came back as the image's own outline, a square (S9); the fix by
the border's majority then turned white masks cropped close to their object into the
black beside them, or refused them (D2). A missing file printed OpenCV's warning before
the ValueError.
"""

from pathlib import Path

import cv2
import numpy as np
import pytest

from planner.geometry import signed_area
from vision.scene import silhouette

KIMIA = Path(__file__).resolve().parents[2] / "experiments" / "data" / "kimia99"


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


def _rounded_rectangle_image(w=200, h=140, r=20):
    """A white rounded rectangle filling a w x h frame (its corners black)."""
    img = np.zeros((h, w), np.uint8)
    cv2.rectangle(img, (r, 0), (w - 1 - r, h - 1), 255, -1)
    cv2.rectangle(img, (0, r), (w - 1, h - 1 - r), 255, -1)
    for c in ((r, r), (w - 1 - r, r), (r, h - 1 - r), (w - 1 - r, h - 1 - r)):
        cv2.circle(img, c, r, 255, -1)
    return img


def _cropped_ellipse():
    img = np.zeros((121, 201), np.uint8)
    cv2.ellipse(img, (100, 60), (100, 60), 0, 0, 360, 255, -1)
    return img


def test_a_white_rectangle_on_three_borders_is_the_rectangle():
    """D2: it came back as the 50 px black strip beside it (extent [35.3, 100])."""
    img = np.zeros((140, 200), np.uint8)
    img[:, :150] = 255
    c = silhouette(img, 100.0)
    np.testing.assert_allclose(np.ptp(c, axis=0), [100.0, 100.0 * 139 / 149], atol=0.1)
    assert abs(signed_area(c)) == pytest.approx(100.0 * 100.0 * 139 / 149, rel=0.01)


@pytest.mark.parametrize(
    ("image", "extent"),
    [
        (_cropped_ellipse(), [100.0, 60.0]),  # D2: refused as spanning the image
        (_rounded_rectangle_image(), [100.0, 69.8]),  # D2: "contour intersects itself"
        (np.pad(_rounded_rectangle_image(), ((0, 0), (0, 10))), [100.0, 69.8]),
    ],
    ids=["ellipse on four borders", "rounded rectangle filling", "margin on one side"],
)
def test_a_white_mask_cropped_close_to_its_object_is_the_object(image, extent):
    c = silhouette(image, 100.0)
    np.testing.assert_allclose(np.ptp(c, axis=0), extent, atol=0.1)
    # the same contour as from the image with a 10 px margin of black all round
    np.testing.assert_allclose(c, silhouette(np.pad(image, 10), 100.0), atol=1e-9)


def test_a_black_object_on_a_white_frame_may_touch_the_border():
    """The white frame lies along the border, the black ellipse does not: black on white."""
    img = 255 - np.pad(_cropped_ellipse(), ((0, 0), (0, 1)))  # black ellipse, 1 px touch
    c = silhouette(img, 100.0)
    np.testing.assert_allclose(np.ptp(c, axis=0), [100.0, 60.0], atol=0.1)


def test_an_object_spanning_the_image_border_to_border_is_white_on_black():
    """A white cross: a shape (S9's fix refused it as having no known side)."""
    cross = np.zeros((60, 60), np.uint8)
    cross[25:35, :] = 255
    cross[:, 25:35] = 255
    c = silhouette(cross, 59.0)
    np.testing.assert_allclose(np.ptp(c, axis=0), [59.0, 59.0])
    # outlines through pixel centres: bars 9 px wide, 59 px long
    assert abs(signed_area(c)) == pytest.approx(2 * 9 * 59 - 81, rel=0.03)


def test_a_white_object_filling_the_frame_is_kept_where_both_readings_lie_on_the_border():
    """A white rounded rectangle with 5 px corners filling the frame: the black corners
    lie along the border too, so white, the default, is kept."""
    c = silhouette(_rounded_rectangle_image(r=5), 100.0)
    np.testing.assert_allclose(np.ptp(c, axis=0), [100.0, 69.8], atol=0.2)


def test_a_black_ellipse_touching_four_borders_is_the_ellipse():
    """The white corners lie along the border, the black ellipse only touches it."""
    c = silhouette(255 - _cropped_ellipse(), 100.0)
    np.testing.assert_allclose(np.ptp(c, axis=0), [100.0, 60.0], atol=0.1)


def _inverted_kimia():
    image = cv2.imread(str(KIMIA / "trainimage1_1.png"), cv2.IMREAD_GRAYSCALE)
    return 255 - image, silhouette(KIMIA / "trainimage1_1.png", 100.0)


def test_a_black_object_beside_a_dark_strip_along_one_edge_is_the_object():
    """Review E2: the white background then had 89 % of the border, under the old 90 %
    rule, and came back as the shape (a 98 x 100 rectangle)."""
    image, expected = _inverted_kimia()
    image = image.copy()
    image[:, :2] = 0  # a scanner's dark edge
    np.testing.assert_allclose(silhouette(image, 100.0), expected, atol=1e-9)


def test_a_black_object_cut_by_the_border_is_the_object():
    """Review E2: a black disc on white cut by the left border came back as the frame."""
    img = np.full((100, 100), 255, np.uint8)
    cv2.circle(img, (20, 50), 40, 0, -1)
    c = silhouette(img, 100.0)
    extent = np.ptp(c, axis=0)
    assert extent[1] == pytest.approx(100.0)
    assert extent[0] == pytest.approx(100.0 * 60 / 80, abs=2.0)  # 60 of 80 px across


def test_the_kimia_silhouettes_read_the_same_inverted_or_cropped_to_their_box():
    """99 white-on-black shapes with a margin: inverted, each is read as black on white;
    cropped to its bounding box (98 of them were refused as spanning the image), each is
    the same contour."""
    files = sorted(KIMIA.glob("*.png"))
    assert len(files) == 99
    for path in files:
        image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        expected = silhouette(path, 40.0)
        np.testing.assert_array_equal(silhouette(255 - image, 40.0), expected)
        x, y, w, h = cv2.boundingRect((image > 127).astype(np.uint8))
        cropped = silhouette(image[y : y + h, x : x + w], 40.0)
        np.testing.assert_allclose(cropped, expected, rtol=0, atol=1e-9)


def test_a_missing_file_is_refused_before_opencv_reads_it(tmp_path, capfd):
    with pytest.raises(ValueError, match="no such file"):
        silhouette(tmp_path / "nope.png", 10.0)
    assert capfd.readouterr().err == ""
