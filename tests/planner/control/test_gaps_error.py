"""error_reduction's refusals of values that are not numbers, which no test reached.

``error_reduction("1", "0.5")`` returned 0.5 (float() parsed the strings),
``error_reduction(True, 0.5)`` 0.5, and ``error_reduction(None, 1)`` ended in float()'s
TypeError; each is now a ValueError naming the argument.
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.control import error_reduction


@pytest.mark.parametrize("bad", ["1", None, True, np.ones(2), 1 + 0j])
def test_error_reduction_refuses_an_initial_error_that_is_not_a_number(bad):
    with pytest.raises(ValueError, match=r"^e_initial \(mm\) must be a number"):
        error_reduction(bad, 0.5)


@pytest.mark.parametrize("bad", ["0", None, False, [0.5]])
def test_error_reduction_refuses_a_final_error_that_is_not_a_number(bad):
    with pytest.raises(ValueError, match=r"^e_final \(mm\) must be a number"):
        error_reduction(1.0, bad)


def test_error_reduction_accepts_numpy_scalars_and_a_final_error_of_zero():
    assert error_reduction(np.float64(2.0), np.float32(0.5)) == pytest.approx(0.75)
    assert error_reduction(3, 0) == 1.0
    assert error_reduction(1.0, 2.5) == pytest.approx(-1.5)
