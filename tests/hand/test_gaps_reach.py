"""The per-finger reach test of the Barrett hand and its refusals (no test reached them):
:meth:`hand.BarrettHand.finger_reaches` and the ``finger_length`` field's range."""

from __future__ import annotations

import numpy as np
import pytest

from hand import BarrettHand

HAND = BarrettHand()


@pytest.mark.parametrize("value", [0.0, -170.0, np.nan, np.inf])
def test_finger_length_must_be_finite_and_positive(value):
    with pytest.raises(ValueError, match=r"^finger_length must be > 0 mm, received"):
        BarrettHand(finger_length=value)


def test_finger_reaches_measures_from_each_fingers_own_base():
    rng = np.random.default_rng(0)
    theta = rng.uniform(-np.pi, np.pi, 50)
    centre = np.array([12.0, -7.0])
    bases = HAND.finger_bases(theta, centre)
    # F3 starts at the palm centre, F1 and F2 at pivots 25 mm either side of it, on the
    # line perpendicular to F3's path
    assert np.allclose(bases[:, 2], centre)
    f3 = np.column_stack([np.cos(theta), np.sin(theta)])
    for f in (0, 1):
        arm = bases[:, f] - centre
        assert np.allclose(np.linalg.norm(arm, axis=1), HAND.pivot_offset)
        assert np.allclose(np.einsum("kd,kd->k", arm, f3), 0.0, atol=1e-9)
    # a contact finger_length from its base is reached, 1 um farther is not
    angle = rng.uniform(-np.pi, np.pi, (50, 3))
    unit = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    assert HAND.finger_reaches(theta, bases + (HAND.finger_length - 1e-9) * unit, centre).all()
    assert not HAND.finger_reaches(theta, bases + (HAND.finger_length + 1e-3) * unit, centre).any()
    # one finger out of reach: only its entry is False
    contacts = bases + 10.0 * unit
    contacts[:, 1] = bases[:, 1] + (HAND.finger_length + 1.0) * unit[:, 1]
    assert np.array_equal(
        HAND.finger_reaches(theta, contacts, centre), np.tile([True, False, True], (50, 1))
    )


def test_finger_reaches_refuses_contacts_without_three_points_and_unbroadcastable_shapes():
    with pytest.raises(ValueError, match=r"contacts must have shape \(\.\.\., 3, 2\)"):
        HAND.finger_reaches(0.0, np.zeros((3, 2, 2)))
    with pytest.raises(ValueError, match=r"theta_c of shape \(4,\) does not broadcast"):
        HAND.finger_reaches(np.zeros(4), np.zeros((3, 3, 2)))
    with pytest.raises(ValueError, match="contacts"):
        HAND.finger_reaches(0.0, np.full((3, 2), np.nan))
