"""The control benchmark's figures: efficiency where the open loop reduces nothing, steps."""

import math

import numpy as np

from experiments.bench_control import HEADLINE, VARIANTS, efficiency, steps_to


def test_efficiency_is_undefined_where_no_fixed_travels_help():
    assert efficiency(0.2, 0.25) == 0.8
    assert efficiency(-0.1, 0.2) == -0.5
    assert math.isnan(efficiency(0.01, 0.0))
    assert math.isnan(efficiency(-0.05, -0.01))


def test_steps_to_a_level():
    errors = np.array([9.0, 8.0, 6.5, 7.0, 6.0])
    assert steps_to(errors, 9.0) == 0
    assert steps_to(errors, 6.5) == 2
    assert steps_to(errors, 6.2) == 4
    assert steps_to(errors, 5.0) is None


def test_the_headline_rows_are_the_controllers_with_their_defaults():
    rows = {label: (controller, options) for label, controller, options in VARIANTS}
    assert all(rows[c] == (c, {}) for c in HEADLINE)
