"""Mixture region models with a texture channel (vision.appearance)."""

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from vision.appearance import (
    GaussianMixture,
    MixtureAppearance,
    appearance_features,
    check_region_model,
    colour_features,
    texture_channel,
)
from vision.levelset import RegionModel, discriminant


def test_fit_recovers_the_means_of_separated_clusters():
    rng = np.random.default_rng(0)
    centres = np.array([[0.0, 0.0], [40.0, 0.0], [0.0, 40.0]])
    x = np.concatenate([c + rng.normal(scale=2.0, size=(400, 2)) for c in centres])
    gm = GaussianMixture.fit(x, n_components=3, variance_floor=0.1)
    found = gm.means[np.argsort(gm.means[:, 0] * 10 + gm.means[:, 1])]
    want = centres[np.argsort(centres[:, 0] * 10 + centres[:, 1])]
    np.testing.assert_allclose(found, want, atol=0.5)
    np.testing.assert_allclose(gm.weights, 1.0 / 3.0, atol=0.02)


def test_single_component_density_matches_scipy():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(500, 3)) @ np.array([[2.0, 0.3, 0.0], [0.0, 1.0, 0.5], [0.0, 0.0, 3.0]])
    gm = GaussianMixture.fit(x, n_components=1, variance_floor=1e-6)
    ref = multivariate_normal(gm.means[0], gm.covs[0]).logpdf(x[:20])
    np.testing.assert_allclose(gm.log_likelihood(x[:20]), ref, rtol=1e-6, atol=1e-8)
    # float32 features give the same density to float32 precision
    np.testing.assert_allclose(
        gm.log_likelihood(x[:20].astype(np.float32)), ref, rtol=1e-4, atol=1e-3
    )


def test_blend_ends_and_refit_keeps_component_order():
    rng = np.random.default_rng(2)
    a = GaussianMixture.fit(rng.normal(size=(300, 2)) + [0, 0], n_components=2)
    b = a.refit(rng.normal(size=(300, 2)) + [5.0, 0.0])
    assert b.means.shape == a.means.shape
    np.testing.assert_allclose(a.blend(b, 0.0).means, a.means)
    np.testing.assert_allclose(a.blend(b, 1.0).means, b.means)
    np.testing.assert_allclose(a.blend(b, 0.5).means, 0.5 * (a.means + b.means))
    with pytest.raises(ValueError, match="rate"):
        a.blend(b, 1.5)


def test_two_coloured_object_that_one_gaussian_cannot_separate():
    """Object colours either side of the background's: the means coincide, so the
    paper's Fisher discriminant has nothing to separate; the mixtures do."""
    rng = np.random.default_rng(3)
    h, w = 60, 80
    img = np.full((h, w, 3), (120, 120, 120), np.float64)
    img[15:45, 20:40] = (60, 60, 60)  # dark half of the object
    img[15:45, 40:60] = (180, 180, 180)  # light half
    img = np.clip(img + rng.normal(scale=3.0, size=img.shape), 0, 255).astype(np.uint8)
    inside = np.zeros((h, w), bool)
    inside[15:45, 20:60] = True
    feats = appearance_features(img)
    x_in, x_out = feats[inside].astype(np.float64), feats[~inside].astype(np.float64)
    gauss = [RegionModel(x.mean(0), np.cov(x.T) + np.eye(4), len(x)) for x in (x_in, x_out)]
    assert discriminant(*gauss)[1] < 1.0  # the single models barely differ
    model = MixtureAppearance.fit(feats, inside, ~inside)
    ratio = model.log_ratio(feats)
    assert (ratio[inside] > 0).mean() > 0.98
    assert (ratio[~inside] < 0).mean() > 0.98
    assert np.abs(ratio).max() <= model.cap


def test_update_moves_slowly_toward_the_new_frame():
    rng = np.random.default_rng(4)
    h, w = 40, 40
    inside = np.zeros((h, w), bool)
    inside[10:30, 10:30] = True
    feats = rng.normal(scale=2.0, size=(h, w, 4)).astype(np.float32)
    feats[inside] += 50.0
    model = MixtureAppearance.fit(feats, inside, ~inside, n_components=1)
    shifted = feats.copy()
    shifted[inside] += 10.0
    same = model.updated(shifted, inside, ~inside, 0.0)
    np.testing.assert_allclose(same.inside.means, model.inside.means)
    slow = model.updated(shifted, inside, ~inside, 0.1)
    np.testing.assert_allclose(slow.inside.means - model.inside.means, 1.0, atol=0.1)


def test_texture_channel_known_answers():
    assert np.all(texture_channel(np.full((20, 20), 77.0)) < 1e-2)
    board = (np.indices((40, 40)).sum(axis=0) % 2) * 100.0
    assert 45.0 < float(np.median(texture_channel(board)[5:-5, 5:-5])) <= 50.0
    with pytest.raises(ValueError, match="sigma"):
        texture_channel(board, 0.0)


def test_colour_features_are_intensity_and_opponents():
    img = np.array([[[10, 20, 30]]], np.uint8)  # B, G, R
    np.testing.assert_allclose(colour_features(img)[0, 0], [20.0, 10.0, 0.0], atol=1e-4)


def test_bad_inputs():
    with pytest.raises(ValueError, match="region_model"):
        check_region_model("kmeans")
    assert check_region_model("gaussian") == "gaussian"
    with pytest.raises(ValueError, match="at least one"):
        GaussianMixture.fit(np.zeros((0, 2)))
    with pytest.raises(ValueError, match="NaN"):
        GaussianMixture.fit(np.array([[0.0, np.nan]]))
    feats = np.zeros((5, 5, 4), np.float32)
    with pytest.raises(ValueError, match="both regions"):
        MixtureAppearance.fit(feats, np.zeros((5, 5), bool), np.ones((5, 5), bool))
    with pytest.raises(ValueError, match="shape"):
        appearance_features(np.zeros((5, 5), np.uint8))
