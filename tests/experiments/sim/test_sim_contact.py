"""Fingertip contact: tangent, friction cone at 20 and 60 deg, opening, rigid pushes."""

import numpy as np
import pytest

from experiments.sim.contact import evaluate_contact, tip_resultants
from tests.experiments.sim.helpers import box, solver

R = 11.5  # fingertip radius of the BH8-262, mm


def test_contact_tangent_matches_finite_differences():
    rng = np.random.default_rng(1)
    centres = np.array([[0.0, 0.0], [30.0, 0.0]])
    x = np.column_stack([rng.uniform(-12, 40, 60), rng.uniform(-12, 12, 60)])
    anchors = rng.uniform(-np.pi, np.pi, (60, 2))
    k = rng.uniform(50, 100, 60)
    active = np.linalg.norm(x[:, None] - centres[None], axis=2) < R
    slip = active & (rng.random((60, 2)) < 0.5)
    direction = np.where(rng.random((60, 2)) < 0.5, 1.0, -1.0)
    res = evaluate_contact(x, centres, R, anchors, k, 0.1 * k, 1.0, active, slip, direction)
    assert active.sum() > 10 and slip.sum() > 3
    h = 1e-6
    for a in range(2):
        xp, xm = x.copy(), x.copy()
        xp[:, a] += h
        xm[:, a] -= h
        fp = evaluate_contact(xp, centres, R, anchors, k, 0.1 * k, 1.0, active, slip, direction)
        fm = evaluate_contact(xm, centres, R, anchors, k, 0.1 * k, 1.0, active, slip, direction)
        fd = (fp.force - fm.force) / (2 * h)
        assert np.abs(fd + res.stiffness[:, :, a]).max() <= 1e-5 * np.abs(res.stiffness).max()


def _oblique_push(beta_deg: float, travel: float = 6.0):
    """One tip pushed into the top face of a sponge held by a firm palm, at beta."""
    beta = np.radians(beta_deg)
    push = np.array([np.sin(beta), -np.cos(beta)])
    start = np.array([0.0, 20.0 + R + 0.01])
    s = solver(box(60.0, 40.0), 3.0, R, start[None], support=1.0)
    s.advance((start + travel * push)[None])
    return s


def test_push_outside_the_cone_slips_and_inside_sticks():
    slipping = _oblique_push(60.0)
    fn, ft, status = tip_resultants(slipping.contact)
    assert status == ("slip",)
    assert abs(ft[0]) == pytest.approx(fn[0], rel=0.02)  # on the cone's edge, mu = 1
    sticking = _oblique_push(20.0)
    fn, ft, status = tip_resultants(sticking.contact)
    assert status == ("stick",)
    assert abs(ft[0]) < 0.8 * fn[0]


def test_finger_moved_away_opens_its_contact():
    start = np.array([[0.0, 20.0 + R + 0.01]])
    s = solver(box(60.0, 40.0), 3.0, R, start, support=1.0)
    s.advance(start + [0.0, -2.0])
    assert tip_resultants(s.contact)[2] == ("stick",)
    assert tip_resultants(s.contact)[0][0] > 0.1
    s.advance(start + [0.0, 1.0])
    fn, ft, status = tip_resultants(s.contact)
    assert status == ("open",) and fn[0] == 0.0 and ft[0] == 0.0
    assert not s.contact.active.any()
    assert np.abs(s.u).max() < 1e-3  # the sponge springs back to rest


def test_single_finger_moves_the_sponge_almost_rigidly():
    start = np.array([[50.0 + R + 0.01, 0.0]])
    s = solver(box(100.0, 70.0), 4.0, R, start)
    s.advance(start + [-10.0, 0.0])
    assert s.strains().max() < 0.01
    shift = s.u.reshape(-1, 2).mean(axis=0)
    assert shift[0] == pytest.approx(-9.99, abs=0.1)  # the travel, less the initial gap
    assert abs(shift[1]) < 0.2  # drift across the push below 2 % of the travel
    fn = tip_resultants(s.contact)[0][0]
    assert 0.0 < fn < 0.05  # only the palm's weak support resists, ~1e-3 E t per mm


def test_fingertip_starting_inside_is_refused():
    with pytest.raises(ValueError, match="inside"):
        solver(box(60.0, 40.0), 4.0, R, [[0.0, 25.0]])
