"""The level set's limit cycles: skipping their repeats gives the result of running on."""

import cv2
import numpy as np
import pytest

import vision.levelset as levelset
from vision.levelset import fast_level_set

_SKIP = levelset._CycleWatch.skip  # the real one, before any test patches it


def _noisy_case(seed: int, shape=(48, 56)):
    """Features and a fixed speed on which the two cycles may fight over boundary pixels
    for ever: a speed field of noise blurred over about a pixel, whose sign changes
    every pixel or two, and a box to start from."""
    rng = np.random.default_rng(seed)
    speed = cv2.GaussianBlur(rng.normal(0.0, 1.0, shape), (0, 0), 0.6)
    speed = speed / speed.std() + 0.2
    feats = rng.normal(0.0, 1.0, shape + (3,))
    init = np.zeros(shape, dtype=bool)
    init[12:36, 14:42] = True
    return feats, speed, init


def _run(monkeypatch, skip: bool, **kwargs):
    """fast_level_set with the limit-cycle skip on or off; returns the result and how
    many outer iterations were skipped."""
    skipped = []

    def counted(self, *args):
        n = _SKIP(self, *args) if skip else (_SKIP(self, *args) and 0)
        skipped.append(n)
        return n

    monkeypatch.setattr(levelset._CycleWatch, "skip", counted)
    return fast_level_set(**kwargs), sum(skipped)


@pytest.mark.parametrize("max_iter", [400, 395, 123, 1000])
@pytest.mark.parametrize("mode", ["fixed", "callable", "gaussian"])
def test_skipping_a_limit_cycle_ends_where_running_on_ends(monkeypatch, mode, max_iter):
    # seeds whose evolution never meets the stopping rule (found by running them), and
    # two that converge
    cycling = (29, 55) if mode == "gaussian" else (0, 1, 26, 31, 41)
    cycled = []
    for seed in cycling + (2, 3):
        feats, speed, init = _noisy_case(seed)
        kwargs = {"features": feats, "initial": init, "max_iter": max_iter}
        if mode == "fixed":
            kwargs["speed"] = speed
        elif mode == "callable":
            kwargs["speed"] = lambda r, c, s=speed: s[r, c]
        else:  # region competition on noise: the models barely separate
            kwargs["features"] = feats + 3.0 * speed[..., None]
        fast, n_skipped = _run(monkeypatch, True, **kwargs)
        slow, none = _run(monkeypatch, False, **kwargs)
        assert none == 0
        if n_skipped:
            cycled.append(seed)
        assert np.array_equal(fast.phi, slow.phi), seed
        assert np.array_equal(np.sort(fast.lin, axis=0), np.sort(slow.lin, axis=0))
        assert fast.iterations == slow.iterations and fast.converged == slow.converged
        if n_skipped:
            assert not fast.converged and fast.iterations == max_iter
        if mode == "gaussian":  # the models, up to the round-off of the skipped sums
            np.testing.assert_allclose(fast.inside_model.mean, slow.inside_model.mean, rtol=1e-9)
            np.testing.assert_allclose(fast.inside_model.cov, slow.inside_model.cov, rtol=1e-9)
            assert fast.separation == pytest.approx(slow.separation, rel=1e-9)
    if max_iter > 200:  # they enter their cycle within 200 iterations: the skip ran
        assert tuple(cycled) == cycling


def test_skipping_on_a_periodic_logpolar_band(monkeypatch):
    # seed 20 of this construction enters a limit cycle across the wrapped rows
    rng = np.random.default_rng(20)
    shape = (40, 30)
    speed = cv2.GaussianBlur(rng.normal(0.0, 1.0, shape), (0, 0), 0.6)
    speed = speed / speed.std() + 0.2
    speed[:, :6] += 3.0  # the focal side is object
    init = np.zeros(shape, dtype=bool)
    init[:, :12] = True
    kwargs = {
        "features": rng.normal(0.0, 1.0, shape + (3,)),
        "initial": init,
        "speed": speed,
        "periodic_rows": True,
        "inside_left": True,
        "max_iter": 400,
    }
    fast, n_skipped = _run(monkeypatch, True, **kwargs)
    slow, _ = _run(monkeypatch, False, **kwargs)
    assert n_skipped > 0
    assert np.array_equal(fast.phi, slow.phi) and fast.iterations == slow.iterations


def test_a_converging_evolution_is_not_cut():
    """A clean disc converges by the stopping rule, well before max_iter: no state
    repeats, nothing is skipped."""
    yy, xx = np.mgrid[0:60, 0:60]
    disc = np.hypot(xx - 30, yy - 30) < 18
    feats = np.where(disc[..., None], 200.0, 20.0) * np.ones(3)
    init = np.zeros(disc.shape, dtype=bool)
    init[24:36, 24:36] = True
    res = fast_level_set(feats, init)
    assert res.converged and res.iterations < 100
    assert np.array_equal(res.inside, disc)


def test_a_moving_curve_is_not_hashed(monkeypatch):
    """A curve that keeps growing never repeats its lists' fingerprint, so no digest of
    the grid is taken (the cost stays that of the lists, whatever the grid's size)."""
    calls = []
    real = levelset.hashlib.blake2b

    class Counting:
        @staticmethod
        def blake2b(*args, **kwargs):
            calls.append(1)
            return real(*args, **kwargs)

    monkeypatch.setattr(levelset, "hashlib", Counting)
    n = 300
    yy, xx = np.mgrid[0:n, 0:n]
    r = np.hypot(xx - n / 2, yy - n / 2)
    res = fast_level_set(
        np.zeros((n, n, 1)), r < 10, speed=np.where(r < 0.45 * n, 1.0, -1.0), max_iter=400
    )
    assert res.converged and res.inside.sum() > 0.6 * n * n * 0.45**2 * np.pi
    assert not calls
    feats, speed, init = _noisy_case(0)  # and a cycling one is hashed, and skipped
    res = fast_level_set(feats, init, speed=speed, max_iter=400)
    assert calls and not res.converged and res.iterations == 400


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("max_iter", float("inf")),
        ("max_iter", 400.0),
        ("max_iter", float("nan")),
        ("n_data", 2.0),
        ("n_smooth", 1.5),
        ("smooth_radius", 1.5),
        ("smooth_radius", 1000),
        ("speed_tile", 8.0),
    ],
)
def test_counts_must_be_integers_in_range(option, value):
    feats, speed, init = _noisy_case(0)
    with pytest.raises(ValueError, match=option):
        fast_level_set(feats, init, speed=speed, **{option: value})
