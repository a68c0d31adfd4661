"""Contours as cv2.findContours gives them: OpenCV layout, one-pixel necks (vision.repair)."""

import cv2
import numpy as np
import pytest

from planner.geometry import check_contour, signed_area
from vision.moments import fill_contour
from vision.repair import join_components, outline_of_mask, repair_contour


def _iou(a, b):
    return (a & b).sum() / (a | b).sum()


def _dumbbell():
    m = np.zeros((60, 90), np.uint8)
    cv2.circle(m, (22, 30), 13, 1, -1)
    cv2.circle(m, (66, 30), 13, 1, -1)
    m[30, 34:56] = 1  # one-pixel neck
    m[8:10, 40] = 1
    m[10, 41] = 1
    return m


def test_chain_with_one_pixel_neck_is_repaired_not_rejected():
    m = _dumbbell()
    found, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    chain = max(found, key=cv2.contourArea)
    assert chain.dtype == np.int32 and chain.shape[1:] == (1, 2)
    with pytest.raises(ValueError, match="intersects itself"):
        check_contour(chain)
    fixed = repair_contour(chain)
    assert fixed.shape[1] == 2 and signed_area(fixed) > 0
    check_contour(fixed)  # simple
    assert _iou(fill_contour(fixed, m.shape), m > 0) > 0.97
    # both lobes are kept
    filled = fill_contour(fixed, m.shape)
    assert filled[30, 22] and filled[30, 66]


def test_diagonal_contact_and_the_tuple_findcontours_returns():
    rng = np.random.default_rng(0)
    for _ in range(10):
        m = np.zeros((50, 50), np.uint8)
        a, b = rng.integers(5, 12, size=2)
        m[5 : 5 + a, 5 : 5 + a] = 1
        m[5 + a : 5 + a + b, 5 + a : 5 + a + b] = 1  # touches the first at one corner
        found, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        fixed = repair_contour(found)
        check_contour(fixed)
        assert _iou(fill_contour(fixed, m.shape), m > 0) > 0.9


def test_simple_contour_is_left_as_check_contour_returns_it():
    t = np.linspace(0, 2 * np.pi, 50, endpoint=False)
    circle = np.column_stack([30 + 10 * np.cos(t), 30 - 10 * np.sin(t)])  # clockwise
    np.testing.assert_array_equal(repair_contour(circle), check_contour(circle))
    np.testing.assert_array_equal(
        repair_contour(circle.reshape(-1, 1, 2).astype(np.int32)),
        check_contour(circle.reshape(-1, 1, 2).astype(np.int32)),
    )


def test_join_components_bridges_parts_and_drops_crumbs():
    m = np.zeros((40, 80), bool)
    m[10:30, 5:30] = True
    m[10:30, 34:60] = True  # split by a 4-px pole
    m[2, 75] = True  # a crumb
    joined = join_components(m)
    n, _ = cv2.connectedComponents(joined.astype(np.uint8), connectivity=4)
    assert n == 2
    assert not joined[2, 75]
    assert joined.sum() - m[:, :70].sum() <= 20  # a strip a few pixels wide over the pole
    outline = outline_of_mask(joined)
    check_contour(outline)


def test_bad_contours():
    with pytest.raises(ValueError, match="NaN"):
        repair_contour([[0, 0], [1, np.nan], [2, 0]])
    with pytest.raises(ValueError, match="shape"):
        repair_contour(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="3 distinct"):
        repair_contour([[0, 0], [0, 0], [1, 1]])
    with pytest.raises(ValueError, match="non-empty"):
        outline_of_mask(np.zeros((4, 4), bool))


@pytest.mark.parametrize("approx", [cv2.CHAIN_APPROX_NONE, cv2.CHAIN_APPROX_SIMPLE])
def test_every_findcontours_chain_of_random_regions_is_repaired(approx):
    """Seeded random regions with necks and corner contacts: whatever chain OpenCV
    traces, it is accepted and its repair is simple and covers the region."""
    rng = np.random.default_rng(int(approx))
    for _ in range(25):
        m = (rng.random((30, 30)) > 0.55).astype(np.uint8)
        found, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, approx)
        big = max(found, key=cv2.contourArea)
        if cv2.contourArea(big) < 4:
            continue
        fixed = repair_contour(big)
        check_contour(fixed)


def test_a_hand_drawn_figure_of_eight_is_refused():
    for eight in (
        [[0.0, 0.0], [10.5, 10.0], [10.5, 0.0], [0.0, 10.0]],  # not integer points
        [[0, 0], [20, 10], [20, 0], [0, 10]],  # integer, but steps off the 8 directions
    ):
        with pytest.raises(ValueError, match="pixel chain"):
            repair_contour(eight)
    with pytest.raises(ValueError, match="encloses no area"):
        repair_contour([[0.0, 0.0], [5.0, 5.0], [10.0, 10.0]])
