"""Faster forms of the mixture path checked against their direct counterparts, value for
value: the stacked appearance features, the level set's sorted unique and clipped phi,
the skipped final models, the shared reduced frame and the windowed sub-pixel step."""

import cv2
import numpy as np
import pytest

from vision import segment
from vision.appearance import (
    MixtureAppearance,
    appearance_features,
    colour_features,
    texture_channel,
)
from vision.levelset import _CLIPPED_PHI, _sorted_unique, fast_level_set, region_models
from vision.mixture import _mean_displacement, reduce_frame
from vision.segment import _edge_window, _pixel_contour, _subpixel_edges


def _photo(rng, h, w):
    """A noisy image with a few coloured discs (texture and edges)."""
    img = (rng.random((h, w, 3)) * 60 + 60).astype(np.uint8)
    for _ in range(4):
        centre = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        colour = tuple(int(v) for v in rng.integers(0, 256, 3))
        cv2.circle(img, centre, int(rng.integers(5, max(6, min(h, w) // 3))), colour, -1)
    return img


@pytest.mark.parametrize("shape", [(1, 1), (3, 7), (57, 91), (240, 333)])
def test_appearance_features_are_colour_and_texture_stacked(shape):
    rng = np.random.default_rng(shape[0])
    img = _photo(rng, *shape) if min(shape) > 2 else rng.integers(0, 256, shape + (3,), np.uint8)
    colour = colour_features(img)
    direct = np.concatenate([colour, texture_channel(colour[..., 0])[..., None]], 2)
    got = appearance_features(img)
    assert got.dtype == np.float32 and got.shape == shape + (4,)
    assert np.array_equal(got, direct)
    # a caller's colour given as a strided view or in float64 takes the general path
    view = np.concatenate([colour, colour], 1)[:, : shape[1]]
    assert np.array_equal(appearance_features(img, colour=view), direct)
    wide = appearance_features(img, colour=colour.astype(np.float64))
    assert wide.dtype == np.float64
    assert np.allclose(wide, direct, atol=1e-3)


def test_sorted_unique_is_numpys_unique():
    rng = np.random.default_rng(3)
    for n in (0, 1, 2, 5, 40, 1000):
        for high in (3, 50, 10**6):
            values = rng.integers(0, high, n).astype(np.int64)
            assert np.array_equal(_sorted_unique(values), np.unique(values))


def test_clipped_phi_lookup_is_the_clip():
    phi = np.arange(-4, 5, dtype=np.int8)
    assert np.array_equal(_CLIPPED_PHI[phi], np.clip(phi, -3, 3).astype(np.float64))
    assert _CLIPPED_PHI[phi].dtype == np.float64


@pytest.mark.parametrize("callable_speed", [False, True])
def test_skipped_final_models_are_those_region_models_computes(callable_speed):
    rng = np.random.default_rng(5)
    h, w = 80, 100
    yy, xx = np.mgrid[:h, :w]
    speed = np.where(np.hypot(xx - 50, yy - 40) < 25, 1.0, -1.0) + 0.3 * rng.standard_normal((h, w))
    feats = rng.normal(size=(h, w, 3)).astype(np.float32) + 3.0 * (speed[..., None] > 0)
    initial = np.hypot(xx - 50, yy - 40) < 8
    valid = np.hypot(xx - 50, yy - 40) < 45
    held = np.hypot(xx - 50, yy - 40) < 4
    given = (lambda r, c: speed[r, c]) if callable_speed else speed
    kwargs = dict(valid=valid, speed=given, held_inside=held, max_iter=200)
    full = fast_level_set(feats, initial, **kwargs)
    bare = fast_level_set(feats, initial, final_models=False, **kwargs)
    assert bare.inside_model is None and bare.outside_model is None
    assert np.isnan(bare.separation)
    assert np.array_equal(full.phi, bare.phi)
    assert np.array_equal(full.lin, bare.lin) and np.array_equal(full.lout, bare.lout)
    later = region_models(feats, bare.inside, valid & ~held)
    for a, b in zip((full.inside_model, full.outside_model), later[:2], strict=True):
        assert np.array_equal(a.mean, b.mean) and np.array_equal(a.cov, b.cov)
        assert a.count == b.count
    assert full.separation == later[2]


def test_reduce_frame_reuses_a_reduced_image():
    rng = np.random.default_rng(7)
    img = _photo(rng, 121, 163)
    yy, xx = np.mgrid[:121, :163]
    first = np.hypot(xx - 80, yy - 60) < 30
    second = np.hypot(xx - 70, yy - 50) < 20
    small = reduce_frame(img, first, (80.0, 60.0), None, 3)[0]
    again = reduce_frame(img, second, (70.0, 50.0), None, 3, reduced_image=small)
    direct = reduce_frame(img, second, (70.0, 50.0), None, 3)
    assert again[0] is small
    assert np.array_equal(again[0], direct[0]) and np.array_equal(again[1], direct[1])
    assert again[2] == direct[2]
    with pytest.raises(ValueError, match="reduced_image must have shape"):
        reduce_frame(img, second, (70.0, 50.0), None, 2, reduced_image=small)


@pytest.mark.parametrize("case", range(8))
def test_windowed_subpixel_step_is_the_whole_crop_one(case, monkeypatch):
    rng = np.random.default_rng(case)
    h, w = int(rng.integers(60, 260)), int(rng.integers(60, 260))
    img = _photo(rng, h, w)
    yy, xx = np.mgrid[:h, :w]
    # an object well inside the crop, or cut by its right / bottom / left edge
    cx = [w / 2, w - 5, w / 2, 4][case % 4]
    cy = [h / 2, h / 2, h - 3, h / 2][case % 4]
    r = 0.25 * min(h, w)
    mask = np.hypot(xx - cx, (yy - cy) * 1.3) < r
    colour = colour_features(img)
    result = fast_level_set(colour, mask, speed=np.where(mask, 1.0, -1.0), max_iter=1)
    inside, outside = result.inside_model, result.outside_model
    chain = _pixel_contour(mask)
    window = _edge_window(chain, mask.shape, 3.0, 2, 3.0)
    assert window[0] % 16 == 0
    got = _subpixel_edges(colour, mask, chain, inside, outside)
    # the direct form: the edge field of the whole crop
    monkeypatch.setattr(segment, "_edge_window", lambda *a: (0, 0, w, h))
    assert np.array_equal(got, _subpixel_edges(colour, mask, chain, inside, outside))


def test_mean_displacement_on_the_bounding_box_is_the_whole_frame_one():
    def whole(before, after):
        m = after.astype(np.uint8)
        edge = np.count_nonzero(m - cv2.erode(m, np.ones((3, 3), np.uint8)))
        return np.count_nonzero(before != after) / max(edge, 1)

    rng = np.random.default_rng(11)
    for case in range(200):
        h, w = (int(v) for v in rng.integers(3, 60, 2))
        before = rng.random((h, w)) < rng.random()
        after = np.zeros((h, w), bool)
        y0, x0 = int(rng.integers(0, h)), int(rng.integers(0, w))
        after[y0 : y0 + int(rng.integers(1, h)), x0 : x0 + int(rng.integers(1, w))] = True
        if case % 4 == 0:
            before[:] = False
        if case % 7 == 0:
            after[:] = False
        assert _mean_displacement(before, after) == whole(before, after)


def test_log_ratio_is_the_clipped_difference_of_the_two_log_likelihoods():
    rng = np.random.default_rng(13)
    img = _photo(rng, 90, 120)
    feats = appearance_features(img)
    yy, xx = np.mgrid[:90, :120]
    inside = np.hypot(xx - 60, yy - 45) < 25
    model = MixtureAppearance.fit(feats, inside, ~inside, cap=5.0)
    model = model.adopt([0]) if model.outside.weights.size > 1 else model  # unequal sizes
    x = feats.reshape(-1, 4)
    direct = np.clip(
        model.inside.log_likelihood(x) - model.outside.log_likelihood(x), -5.0, 5.0
    ).astype(np.float32)
    got = model.log_ratio(feats)
    assert got.dtype == np.float32
    assert np.array_equal(got, direct.reshape(90, 120))
    assert np.array_equal(model.log_ratio(feats[:0]), np.zeros((0, 120), np.float32))
