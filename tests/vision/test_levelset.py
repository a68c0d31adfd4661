"""The fast two-cycle level set of Shi and Karl (2008)."""

import numpy as np
import pytest

from vision.levelset import fast_level_set


def _disc_image(h=80, w=90, centre=(44.0, 38.0), radius=22.0, noise=6.0, seed=0):
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w]
    disc = np.hypot(xx - centre[0], yy - centre[1]) < radius
    feats = np.where(disc[..., None], [120.0, 60.0, -20.0], [110.0, 0.0, 0.0])
    return feats + rng.normal(0.0, noise, feats.shape), disc


def _iou(a, b):
    return (a & b).sum() / (a | b).sum()


def _neighbours(mask):
    pad = np.pad(mask, 1, constant_values=False)
    return [pad[:-2, 1:-1], pad[2:, 1:-1], pad[1:-1, :-2], pad[1:-1, 2:]]


@pytest.mark.parametrize("grow", [True, False])
def test_region_competition_finds_a_disc_from_inside_or_outside(grow):
    feats, disc = _disc_image()
    init = np.zeros(disc.shape, dtype=bool)
    if grow:
        init[30:46, 36:52] = True  # a square inside the disc
    else:
        init[8:72, 10:80] = True  # a box around it
    res = fast_level_set(feats, init)
    assert res.converged
    assert _iou(res.inside, disc) > 0.97
    assert res.separation > 5.0
    assert np.allclose(res.inside_model.mean, [120.0, 60.0, -20.0], atol=3.0)


def test_lists_hold_the_boundary_and_phi_takes_four_values():
    feats, disc = _disc_image(seed=1)
    init = np.zeros(disc.shape, dtype=bool)
    init[25:50, 30:60] = True
    res = fast_level_set(feats, init)
    assert set(np.unique(res.phi)) <= {-3, -1, 1, 3}
    lin = np.zeros_like(res.inside)
    lin[res.lin[:, 1], res.lin[:, 0]] = True
    lout = np.zeros_like(res.inside)
    lout[res.lout[:, 1], res.lout[:, 0]] = True
    outside_nb = np.any([~n for n in _neighbours(res.inside)], axis=0)
    inside_nb = np.any(_neighbours(res.inside), axis=0)
    # Lin: inside points with an outside neighbour; Lout: outside points with an inside one
    assert np.array_equal(lin, res.inside & outside_nb)
    assert np.array_equal(lout, ~res.inside & inside_nb)
    assert np.array_equal(res.phi == -1, lin) and np.array_equal(res.phi == 1, lout)


def test_periodic_rows_and_frozen_left_column_of_a_logpolar_band():
    # a log-polar-like image: object on the left up to a column that varies with the
    # row, wrapping from the last row to the first
    h, w = 48, 40
    rng = np.random.default_rng(2)
    edge = (18 + 6 * np.cos(2 * np.pi * np.arange(h) / h)).astype(int)
    inside = np.arange(w)[None, :] < edge[:, None]
    feats = np.where(inside[..., None], [200.0, 80.0, 10.0], [100.0, 0.0, 0.0])
    feats = feats + rng.normal(0.0, 6.0, feats.shape)
    front = np.zeros((h, w), dtype=bool)
    front[:, : w // 2] = True  # vertical initial front
    res = fast_level_set(feats, front, periodic_rows=True, inside_left=True)
    found = res.inside.sum(axis=1)
    assert np.abs(found - edge).max() <= 1
    # rows 0 and h-1 are neighbours: their boundary points are in the lists together
    assert {0, h - 1} <= set(res.lin[:, 1])


def test_smoothing_cycle_removes_a_one_pixel_spur_when_the_data_are_silent():
    feats = np.zeros((40, 40, 3))  # no colour difference: the data speed is zero
    init = np.zeros((40, 40), dtype=bool)
    init[10:30, 10:30] = True
    init[19, 30:36] = True  # a thin spur
    res = fast_level_set(feats, init, n_smooth=3)
    assert not res.inside[19, 31:36].any()
    assert res.inside[12:28, 12:28].all()
    assert res.separation == pytest.approx(0.0, abs=1e-9)


def test_invalid_cells_stay_outside_and_out_of_the_models():
    feats, disc = _disc_image(seed=3)
    valid = np.ones(disc.shape, dtype=bool)
    valid[:, 60:] = False
    feats[:, 60:] = [120.0, 60.0, -20.0]  # object-coloured, but not valid
    init = np.zeros(disc.shape, dtype=bool)
    init[30:46, 36:52] = True
    res = fast_level_set(feats, init, valid=valid)
    assert not res.inside[:, 60:].any()
    assert _iou(res.inside[:, :60], disc[:, :60]) > 0.95


def test_same_input_same_output():
    feats, disc = _disc_image(seed=4)
    init = np.zeros(disc.shape, dtype=bool)
    init[30:46, 36:52] = True
    a = fast_level_set(feats, init)
    b = fast_level_set(feats, init)
    assert np.array_equal(a.phi, b.phi) and a.iterations == b.iterations


@pytest.mark.parametrize(
    ("features", "initial", "kwargs", "match"),
    [
        (np.zeros((5, 5, 3)), np.zeros((5, 6), dtype=bool), {}, "features must be"),
        (np.zeros((0, 5, 3)), np.zeros((0, 5), dtype=bool), {}, "non-empty"),
        (np.zeros((5, 5, 3)), np.zeros((5, 5), dtype=bool), {"smooth_radius": 0}, "smooth"),
        (np.zeros((5, 5, 3)), np.zeros((5, 5), dtype=bool), {"valid": np.ones((4, 4))}, "valid"),
    ],
)
def test_bad_input_is_refused(features, initial, kwargs, match):
    with pytest.raises(ValueError, match=match):
        fast_level_set(features, initial, **kwargs)
