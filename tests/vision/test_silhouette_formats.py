"""silhouette reads soft float masks in [0, 1] and RGBA images whose shape is in the alpha.

Reviewer's defect: a Gaussian-blurred float mask was refused ("no pixel above 127"), and
an RGBA image with black colour and the shape only in its alpha (array or PNG file) was
refused too, since only the first colour channel (or the grey conversion of the file)
was read.
"""

import cv2
import numpy as np
import pytest

from planner.geometry import nearest_on_contour, signed_area
from vision import silhouette

H, W = 200, 300


def _ellipse(dtype=np.uint8, value=255):
    """A 200 x 100 px ellipse, its centre at (150, 100), in an H x W frame."""
    yy, xx = np.mgrid[:H, :W]
    inside = ((xx - 150) / 100.0) ** 2 + ((yy - 100) / 50.0) ** 2 <= 1
    return inside.astype(dtype) * dtype(value)


@pytest.fixture(scope="module")
def reference():
    """The 8-bit white-on-black reading of the ellipse, the 100 mm silhouette."""
    return silhouette(_ellipse(), 100.0)


def _same_shape(c, reference, tol=0.5):
    """``c`` follows ``reference`` (both mm, size 100) within ``tol`` mm everywhere."""
    assert nearest_on_contour(c, reference)[0].max() < tol
    assert nearest_on_contour(reference, c)[0].max() < tol


def test_the_reviewers_soft_float_mask_is_the_ellipse(reference):
    soft = cv2.GaussianBlur(_ellipse(np.float32, 1.0), (5, 5), 1)
    assert np.unique(soft).size > 2  # truly soft, not a 0/1 mask
    c = silhouette(soft, 100.0)
    _same_shape(c, reference)
    # a 2:1 ellipse: 100 x 50 mm, area pi * 50 * 25
    assert np.ptp(c, axis=0) == pytest.approx([100.0, 50.0], rel=0.02)
    assert signed_area(c) == pytest.approx(np.pi * 50 * 25, rel=0.02)


def test_a_float_mask_is_split_at_one_half():
    """Known answer: a ramp in [0, 1] across x; the object is where it exceeds 0.5."""
    image = np.zeros((60, 100), np.float64)
    image[10:50, 10:90] = np.linspace(0.0, 1.0, 80)[None, :]  # 0 at x = 10, 1 at x = 89
    c = silhouette(image, 10.0)
    # above 0.5 from x = 50 to 89: a 40 x 40 px square, turned into a 10 x 10 mm one
    assert np.ptp(c, axis=0) == pytest.approx([10.0, 10.0], rel=0.05)
    # the 127 rule would find nothing; the 0/1 rule (> 0) would give 79 x 40 px
    image[10:50, 10:90] = np.where(image[10:50, 10:90] > 0.5, 0.9, 0.4)
    np.testing.assert_allclose(silhouette(image, 10.0), c, atol=1e-9)


def test_exact_0_1_float_masks_and_their_inverse_read_as_before(reference):
    for dtype in (np.float32, np.float64):
        mask = _ellipse(dtype, 1.0)
        np.testing.assert_array_equal(silhouette(mask, 100.0), reference)
        # black on white: the polarity rule applies to the float reading too
        np.testing.assert_array_equal(silhouette(1.0 - mask, 100.0), reference)


def test_floats_beyond_one_keep_the_127_rule(reference):
    image = _ellipse(np.float64, 255.0)
    np.testing.assert_array_equal(silhouette(image, 100.0), reference)
    grey = _ellipse(np.float64, 100.0)  # grey on black, beyond [0, 1]: no object at 127
    with pytest.raises(ValueError, match="no pixel above 127"):
        silhouette(grey, 100.0)


def test_a_float_mask_below_one_half_names_its_rule():
    with pytest.raises(ValueError, match=r"no pixel above 0\.5.*float mask in \[0, 1\]"):
        silhouette(_ellipse(np.float64, 0.4), 10.0)


def _rgba(colour, alpha):
    return np.dstack([colour, alpha]).astype(np.uint8)


def test_the_reviewers_rgba_array_uses_its_alpha(reference):
    rgba = _rgba(np.zeros((H, W, 3)), _ellipse())
    np.testing.assert_array_equal(silhouette(rgba, 100.0), reference)
    # any constant colour, white too (the first channel is 255 throughout)
    rgba = _rgba(np.full((H, W, 3), 255), _ellipse())
    np.testing.assert_array_equal(silhouette(rgba, 100.0), reference)


def test_an_rgba_png_file_uses_its_alpha(tmp_path, reference):
    path = tmp_path / "alpha.png"
    assert cv2.imwrite(str(path), _rgba(np.zeros((H, W, 3)), _ellipse()))
    assert cv2.imread(str(path), cv2.IMREAD_UNCHANGED).shape == (H, W, 4)
    np.testing.assert_array_equal(silhouette(path, 100.0), reference)
    # a 16-bit RGBA file: its alpha is read at 8 bits, as the grey reading of files is
    path16 = tmp_path / "alpha16.png"
    assert cv2.imwrite(str(path16), _rgba(np.zeros((H, W, 3)), _ellipse()).astype(np.uint16) * 257)
    np.testing.assert_array_equal(silhouette(path16, 100.0), reference)


def test_a_colour_drawn_shape_on_a_transparent_margin_reads_its_colour(reference, tmp_path):
    """A black ellipse drawn on white, opaque, in a frame with a fully transparent 5 px
    margin: the colour draws the shape (reading the alpha gave the opaque frame)."""
    colour = np.dstack([255 - _ellipse()] * 3)
    alpha = np.full((H, W), 255)
    alpha[:5], alpha[-5:], alpha[:, :5], alpha[:, -5:] = 0, 0, 0, 0
    rgba = _rgba(colour, alpha)
    _same_shape(silhouette(rgba, 100.0), reference)
    path = tmp_path / "margin.png"
    assert cv2.imwrite(str(path), rgba)
    _same_shape(silhouette(path, 100.0), reference)


def test_a_cut_out_with_colour_and_a_transparent_background_reads_its_alpha_when_told(reference):
    """A textured object on a fully transparent background: its colour varies, so the
    caller says the alpha draws it (``channel="alpha"``), or passes the alpha alone."""
    rng = np.random.default_rng(7)
    colour = rng.integers(0, 256, (H, W, 3))  # noise everywhere, under the alpha too
    alpha = _ellipse().astype(np.float64)
    alpha = cv2.GaussianBlur(alpha, (5, 5), 1).round()  # anti-aliased edge, 0 outside
    _same_shape(silhouette(_rgba(colour, alpha), 100.0, channel="alpha"), reference)
    _same_shape(silhouette(_rgba(colour, alpha)[..., 3], 100.0), reference)


def test_clip_art_and_premultiplied_images_read_their_alpha_when_told(reference, tmp_path):
    """A blue fill with a black outline on a transparent background, and premultiplied
    blue with an anti-aliased edge: the colour varies, the alpha is the shape when the
    caller says so; ``channel="colour"`` forces the colour even where auto reads alpha."""
    inside = _ellipse(bool, True)
    ring = inside & ~cv2.erode(inside.astype(np.uint8), np.ones((9, 9), np.uint8)).astype(bool)
    colour = np.zeros((H, W, 3), np.uint8)
    colour[inside & ~ring] = (255, 0, 0)
    clip = _rgba(colour, inside.astype(np.uint8) * 255)
    _same_shape(silhouette(clip, 100.0, channel="alpha"), reference)
    path = tmp_path / "clip.png"
    assert cv2.imwrite(str(path), clip)
    _same_shape(silhouette(path, 100.0, channel="alpha"), reference)
    soft = cv2.GaussianBlur(_ellipse(np.float32, 1.0), (5, 5), 1)
    blue = (soft * 255).round().astype(np.uint8)
    zero = np.zeros_like(blue)
    _same_shape(silhouette(np.dstack([blue, zero, zero, blue]), 100.0, channel="alpha"), reference)
    # black with the shape in alpha: auto reads the alpha; "colour" reads the (empty) colour
    black = _rgba(np.zeros((H, W, 3)), _ellipse())
    _same_shape(silhouette(black, 100.0), reference)
    with pytest.raises(ValueError, match="no white object"):
        silhouette(black, 100.0, channel="colour")
    with pytest.raises(ValueError, match="channel"):
        silhouette(black, 100.0, channel="rgb")


def test_a_16_bit_rgba_array_reads_as_its_png_file(tmp_path, reference):
    """Soft 16-bit alpha: the array was split above 127 of 65535, the file at 8 bits;
    a 0 / 1 or 8-bit range held in uint16 keeps its values."""
    soft = cv2.GaussianBlur(_ellipse(np.float32, 1.0), (0, 0), 4)
    rgba = np.dstack([np.zeros((H, W, 3)), soft * 65535]).round().astype(np.uint16)
    path = tmp_path / "soft16.png"
    assert cv2.imwrite(str(path), rgba)
    np.testing.assert_array_equal(silhouette(rgba, 100.0), silhouette(path, 100.0))
    mask = _ellipse(np.uint16, 1)
    for value in (1, 255):
        rgba = np.dstack([np.zeros((H, W, 3), np.uint16), mask * value])
        np.testing.assert_array_equal(silhouette(rgba, 100.0), reference)
    opaque = np.dstack([mask] * 3 + [np.ones((H, W), np.uint16)])
    np.testing.assert_array_equal(silhouette(opaque, 100.0), reference)


def test_an_alpha_of_0_1_is_a_mask_and_a_float_alpha_is_split_at_one_half(reference):
    mask = _ellipse(np.uint8, 1)
    stacked = np.dstack([mask] * 4)  # a 0/1 mask stacked into four channels, as before
    np.testing.assert_array_equal(silhouette(stacked, 100.0), reference)
    soft = cv2.GaussianBlur(_ellipse(np.float32, 1.0), (5, 5), 1)
    rgba = np.dstack([np.zeros((H, W, 3), np.float32), soft])
    _same_shape(silhouette(rgba, 100.0), reference)


def test_an_opaque_rgba_image_keeps_the_colour_rule(tmp_path, reference):
    """Alpha 255 throughout: the white-on-black (or black-on-white) colour is the shape."""
    grey = np.dstack([_ellipse()] * 3)
    rgba = _rgba(grey, np.full((H, W), 255))
    np.testing.assert_array_equal(silhouette(rgba, 100.0), reference)
    np.testing.assert_array_equal(
        silhouette(_rgba(255 - grey, np.full((H, W), 255)), 100.0), reference
    )
    path = tmp_path / "opaque.png"
    assert cv2.imwrite(str(path), rgba)
    np.testing.assert_array_equal(silhouette(path, 100.0), reference)
    # an opaque image of one colour still holds nothing, under the colour rule
    with pytest.raises(ValueError, match="no pixel above 127"):
        silhouette(_rgba(np.full((H, W, 3), 50), np.full((H, W), 255)), 10.0)


def test_a_translucent_image_with_colour_keeps_the_colour_rule(reference):
    """Alpha varies but is nowhere 0, and the colour holds a shape: the colour is read."""
    alpha = np.tile(np.linspace(60, 255, W), (H, 1))
    rgba = _rgba(np.dstack([_ellipse()] * 3), alpha)
    np.testing.assert_array_equal(silhouette(rgba, 100.0), reference)


def test_an_alpha_that_is_transparent_beside_a_cropped_shape_keeps_the_polarity_rule():
    """A shape filling three sides of the frame in alpha: the shape, not the strip."""
    alpha = np.zeros((140, 200), np.uint8)
    alpha[:, :150] = 255
    c = silhouette(_rgba(np.zeros((140, 200, 3)), alpha), 100.0)
    np.testing.assert_allclose(np.ptp(c, axis=0), [100.0, 100.0 * 139 / 149], atol=0.1)


def test_an_rgba_image_without_an_alpha_shape_names_the_alpha_rule():
    alpha = np.zeros((H, W), np.uint8)
    alpha[50:150, 100:200] = 100  # translucent, not opaque enough to count
    with pytest.raises(ValueError, match="no pixel with alpha above 127"):
        silhouette(_rgba(np.zeros((H, W, 3)), alpha), 10.0)
    alpha[:] = 200
    alpha[0, 0] = 255  # opaque enough everywhere: no object either
    with pytest.raises(ValueError, match=r"white \(alpha above 127\) throughout"):
        silhouette(_rgba(np.zeros((H, W, 3)), alpha), 10.0)
