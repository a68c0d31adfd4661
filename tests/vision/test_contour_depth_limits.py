"""contour_depth at its limits (review S10, T3): no reading at all, a huge erosion."""

import warnings

import numpy as np
import pytest

from vision import contour_depth

SQUARE = np.array([[10.0, 10.0], [50.0, 10.0], [50.0, 40.0], [10.0, 40.0]])


@pytest.mark.parametrize("min_valid", [0.0, 0.5, 1.0])
def test_no_reading_at_all_is_refused_whatever_min_valid(min_valid):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's "Mean of empty slice" came first
        with pytest.raises(ValueError, match="0 of .* pixels hold a finite, positive"):
            contour_depth(np.full((60, 60), np.nan), SQUARE, min_valid=min_valid)


def test_min_valid_zero_takes_a_single_reading():
    depth = np.full((60, 60), np.nan)
    depth[25, 30] = 640.0
    assert contour_depth(depth, SQUARE, min_valid=0.0) == 640.0


@pytest.mark.parametrize("erode", [1e6, 1e3, 40.0])
def test_an_erosion_wider_than_the_shape_keeps_the_whole_shape(erode):
    """A core eroded away falls back to the whole inside: 1e6 px asked OpenCV for TiB."""
    depth = np.full((60, 60), 900.0)
    depth[10:41, 10:51] = 600.0
    depth[12:39, 12:49] = 620.0  # the core reads 620, the 2 px rim 600
    assert contour_depth(depth, SQUARE, erode=erode) == contour_depth(depth, SQUARE, erode=0.0)
    assert contour_depth(depth, SQUARE) == 620.0


def test_an_erosion_of_a_shape_filling_the_image_keeps_it():
    whole = np.array([[-1.0, -1.0], [60.0, -1.0], [60.0, 60.0], [-1.0, 60.0]])
    depth = np.full((60, 60), 700.0)
    assert contour_depth(depth, whole, erode=1e6) == 700.0
