"""The mixture model's own test of an object (held-out accuracy), issue 13."""

import numpy as np
import pytest
from scipy.special import ndtr

from vision import detect_contour, fill_contour
from vision.appearance import appearance_features, held_out_accuracy
from vision.levelset import fast_level_set
from vision.mixture import region_evidence


def _halves(h=60, w=80):
    left = np.zeros((h, w), dtype=bool)
    left[:, : w // 2] = True
    return left, ~left


def test_held_out_accuracy_known_answers():
    left, right = _halves()
    rng = np.random.default_rng(0)
    same = rng.normal(100.0, 10.0, left.shape + (2,))
    # one distribution on both sides: chance, whatever the mixtures overfit
    assert abs(held_out_accuracy(same, left, right) - 0.5) < 0.06
    # two Gaussians of equal spread two standard deviations apart: Phi(1)
    apart = same.copy()
    apart[left, 0] += 20.0
    assert abs(held_out_accuracy(apart, left, right) - float(ndtr(1.0))) < 0.05
    # no shared values: every held-out pixel on its side
    far = same.copy()
    far[left] += 200.0
    assert held_out_accuracy(far, left, right) == 1.0


def test_held_out_accuracy_bad_inputs():
    left, right = _halves()
    f = np.zeros(left.shape + (3,))
    tiny = np.zeros_like(left)
    tiny[0, :3] = True
    with pytest.raises(ValueError, match="at least 4 pixels"):
        held_out_accuracy(f, tiny, right)
    with pytest.raises(ValueError, match="masks"):
        held_out_accuracy(f, left[:10], right)
    with pytest.raises(ValueError, match="n_components"):
        held_out_accuracy(f, left, right, n_components=0)


def test_a_region_carved_out_of_noise_shows_no_evidence_beyond_its_contour():
    """The level set puts each boundary pixel on the side its own value favours, so in
    noise the pixels near its contour separate; its deep interior and the ring do not."""
    for seed in range(4):
        rng = np.random.default_rng(seed)
        noise = rng.normal(128.0, 30.0, (120, 160, 3)).astype(np.float32)
        start = np.zeros((120, 160), dtype=bool)
        start[40:80, 50:110] = True
        found = fast_level_set(noise, start, max_iter=200).inside
        feats = np.concatenate([noise, np.zeros((120, 160, 1), np.float32)], axis=2)
        assert found.sum() > 100
        beyond = region_evidence(feats, found)
        assert beyond < float(ndtr(1.0))
        # the contour's own pixels carry the selection: with no guard they separate
        assert region_evidence(feats, found, guard=0) > beyond + 0.1
        # and an arbitrary square of the same noise: chance
        assert abs(region_evidence(feats, start) - 0.5) < 0.1


def test_region_evidence_of_an_object_and_bad_inputs():
    rng = np.random.default_rng(3)
    img = np.clip(rng.normal(120.0, 6.0, (120, 160, 3)), 0, 255).astype(np.uint8)
    yy, xx = np.mgrid[:120, :160]
    disc = (xx - 80) ** 2 + (yy - 60) ** 2 <= 35**2
    img[disc] = np.clip(img[disc].astype(int) + (60, -40, 0), 0, 255)
    feats = appearance_features(img)
    assert region_evidence(feats, disc) > 0.99
    # too few pixels to tell: chance
    speck = np.zeros_like(disc)
    speck[60:63, 80:83] = True
    assert region_evidence(feats, speck) == 0.5
    assert region_evidence(feats, np.zeros_like(disc)) == 0.5
    with pytest.raises(ValueError, match="guard"):
        region_evidence(feats, disc, guard=-1)
    with pytest.raises(ValueError, match="features"):
        region_evidence(feats[:10], disc)


@pytest.mark.parametrize("sigma", [6.0, 30.0, 60.0])
def test_noise_without_an_object_is_refused_by_the_mixture_model_too(sigma):
    """A coarse separation below ``min_separation`` sends the mixture model to its own
    test; noise fails it, whatever its level."""
    own_test = 0
    for seed in range(4):
        rng = np.random.default_rng(seed)
        noise = np.clip(128 + rng.normal(0.0, sigma, (240, 320, 3)), 0, 255).astype(np.uint8)
        with pytest.raises(ValueError, match="no object") as err:
            detect_contour(noise, (160.0, 120.0), region_model="mixture")
        own_test += "held-out" in str(err.value) or "left the seed" in str(err.value)
    assert own_test >= 2  # most reach the mixture's test (others stop at the coarse stage)


def _checkerboard_scene(seed):
    """A grey disc on a black-and-white checkerboard: the board's mean is the disc's
    grey, so one Gaussian per side cannot separate them (coarse stage too weak)."""
    rng = np.random.default_rng(seed)
    h, w = 240, 320
    yy, xx = np.mgrid[:h, :w]
    cx, cy, r = 160 + rng.uniform(-10, 10), 120 + rng.uniform(-10, 10), rng.uniform(40, 60)
    disc = (xx - cx) ** 2 + (yy - cy) ** 2 <= r * r
    board = np.where((xx // 40 + yy // 40) % 2 == 0, 40.0, 216.0)
    img = np.where(disc, 128.0, board)[..., None] * np.ones(3) + rng.normal(0, 4, (h, w, 3))
    return np.clip(img, 0, 255).astype(np.uint8), (cx, cy)


def test_a_weakly_separated_result_must_hold_the_seed():
    """Where the coarse stage is weak, the mixture's level set may end on another
    region (a square of the board): that is refused, never returned as the object."""
    refused = 0
    for seed in range(6):
        img, (cx, cy) = _checkerboard_scene(seed)
        with pytest.raises(ValueError, match="no object found around"):
            detect_contour(img, (cx, cy))  # the paper's model: too weak
        try:
            contour = detect_contour(img, (cx, cy), region_model="mixture")
        except ValueError as err:
            assert "no object" in str(err)
            refused += 1
            continue
        assert fill_contour(contour, img.shape[:2])[int(round(cy)), int(round(cx))]
    assert refused >= 1
