"""repair_contour bounds what it allocates and wants coordinates (review T2, cosmetics).

A 45-degree figure of eight with corners at 0 and 1e7 px is a pixel chain: its repair
allocated a 1e7 x 1e7 mask (MemoryError, 90.9 TiB), from track_contour too, before the
"outside the image" check; a boolean previous contour was read as 0 / 1 coordinates.
"""

import numpy as np
import pytest

from experiments.scenarios import demo_frame
from vision import track_contour
from vision.repair import MAX_REPAIR_PIXELS, repair_contour


def _figure_of_eight(span):
    return np.array([[0, 0], [span, span], [span, 0], [0, span]], float)


@pytest.mark.parametrize("span", [10**7, 10**5, 8200])
def test_a_huge_self_touching_chain_is_refused_before_allocating(span):
    assert (span + 5) ** 2 > MAX_REPAIR_PIXELS
    with pytest.raises(ValueError, match=r"touches itself over a \d+ x \d+ px box"):
        repair_contour(_figure_of_eight(span))


def test_track_contour_refuses_it_too():
    with pytest.raises(ValueError, match="previous touches itself over a 10000005 x 10000005"):
        track_contour(demo_frame().rgb, _figure_of_eight(10**7))


def test_a_small_figure_of_eight_is_still_repaired():
    out = repair_contour(_figure_of_eight(40))
    # the two lobes' region: two triangles of 20 x 40 px meeting at (20, 20)
    assert out.min(axis=0) == pytest.approx([-0.25, -0.25])
    assert out.max(axis=0) == pytest.approx([40.25, 40.25])


@pytest.mark.parametrize(
    "bad", [np.ones((5, 2), bool), [["1", "2"], ["3", "4"], ["5", "1"]]], ids=["bool", "str"]
)
def test_non_numeric_coordinates_are_refused(bad):
    with pytest.raises(ValueError, match=r"must be a numeric \(N, 2\) array"):
        repair_contour(bad, name="previous")
