"""Refusals of the shape controllers' options that no test reached.

Before this file, a string, None or a complex number given as a real option of
:class:`planner.control.ControlOptions` (or as the adaptive model's Broyden gain) ended in
a TypeError from numpy (``ufunc 'isfinite' not supported``), a list in numpy's
"truth value of an array is ambiguous", and a boolean or a one-element array was
accepted as a number. Each is now one ValueError naming the option.
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.control import ControlOptions
from planner.control.models import Adaptive

REAL_OPTIONS = (
    "tolerance",
    "gain",
    "max_step",
    "min_command",
    "broyden_gain",
    "min_improvement",
    "mask_margin",
    "k",
    "reg",
)


@pytest.mark.parametrize("name", REAL_OPTIONS)
@pytest.mark.parametrize("value", ["0.5", True, np.array([0.5]), [0.5, 0.5], 0.5 + 0j])
def test_a_real_option_that_is_not_a_real_number_is_one_value_error(name, value):
    with pytest.raises(ValueError, match=f"^{name}.* must be a number, received"):
        ControlOptions(**{name: value})


@pytest.mark.parametrize("name", [n for n in REAL_OPTIONS if n not in ("k", "reg")])
def test_none_is_refused_where_the_option_has_no_default_rule(name):
    with pytest.raises(ValueError, match=f"^{name} must be a number, received None"):
        ControlOptions(**{name: None})


def test_k_and_reg_none_mean_the_defaults():
    options = ControlOptions(k=None, reg=None)
    assert options.stiffness > 0 and options.ridge > 0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"min_improvement": -0.01}, r"min_improvement must be finite and >= 0"),
        ({"mask_margin": np.nan}, r"mask_margin must be finite and >= 0"),
        ({"mask_margin": -1.0}, r"mask_margin must be finite and >= 0"),
        ({"broyden_gain": 0.0}, r"broyden_gain must be finite and > 0"),
        ({"broyden_gain": 1.5}, r"broyden_gain must lie in \(0, 1\]"),
        ({"broyden_gain": np.inf}, r"broyden_gain must be finite"),
        ({"k": 0.0}, r"k \(1/mm\) must be finite and > 0"),
        ({"k": -2.0}, r"k \(1/mm\) must be finite and > 0"),
        ({"k": np.inf}, r"k \(1/mm\) must be finite and > 0"),
        ({"reg": -1e-3}, r"reg \(mm\) must be finite and >= 0"),
        ({"reg": np.nan}, r"reg \(mm\) must be finite and >= 0"),
        ({"tolerance": 0.0}, r"tolerance must be finite and > 0"),
        ({"min_command": -1.0}, r"min_command must be finite and > 0"),
        ({"hand": "BH8-262"}, r"hand must be a BarrettHand, received str"),
    ],
)
def test_out_of_range_options_say_which_and_why(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ControlOptions(**kwargs)


def test_the_bounds_themselves_are_accepted():
    options = ControlOptions(min_improvement=0.0, mask_margin=0.0, broyden_gain=1.0, reg=0.0)
    assert options.ridge == 0.0
    assert ControlOptions(k=np.float32(0.05), gain=np.array(1.0)).stiffness == pytest.approx(0.05)


@pytest.mark.parametrize("gain", [0.0, 1.01, np.nan, "0.5", None])
def test_the_adaptive_model_refuses_a_gain_outside_zero_one(gain):
    with pytest.raises(ValueError, match="broyden_gain"):
        Adaptive(0.03, gain)
    assert Adaptive(0.03, 1.0).gain == 1.0
