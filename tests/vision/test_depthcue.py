"""Depth as a cue: holes are unknown, never near or far (vision.depthcue)."""

import numpy as np
import pytest

from vision.depthcue import DepthCue, check_depth, known_depth


def _scene(rng, holes=0.0):
    depth = np.full((50, 60), 630.0) + rng.normal(scale=1.0, size=(50, 60))  # palm
    obj = np.zeros((50, 60), bool)
    obj[10:40, 15:45] = True
    depth[obj] = 600.0 + rng.normal(scale=1.0, size=int(obj.sum()))  # sponge top face
    depth = np.rint(depth).astype(np.uint16)
    if holes:
        depth[rng.random(depth.shape) < holes] = 0
    return depth, obj


def test_check_depth_marks_holes_unknown():
    raw = np.array([[0, 600], [650, 0]], np.uint16)
    d = check_depth(raw, (2, 2, 3))
    assert d.dtype == np.float32
    np.testing.assert_array_equal(known_depth(d), [[False, True], [True, False]])
    f = check_depth(np.array([[np.nan, -1.0], [600.0, 601.0]]), (2, 2))
    np.testing.assert_array_equal(known_depth(f), [[False, False], [True, True]])


def test_log_ratio_separates_by_depth_and_is_zero_at_holes():
    rng = np.random.default_rng(0)
    raw, obj = _scene(rng, holes=0.2)
    depth = check_depth(raw, raw.shape)
    cue = DepthCue.fit(depth, obj, ~obj)
    ratio = cue.log_ratio(depth)
    holes = ~known_depth(depth)
    assert holes.mean() > 0.1
    np.testing.assert_array_equal(ratio[holes], 0.0)
    assert (ratio[obj & ~holes] > 0).all()
    assert (ratio[~obj & ~holes] < 0).all()
    assert np.abs(ratio).max() <= cue.cap


def test_holes_never_enter_the_models():
    rng = np.random.default_rng(1)
    raw, obj = _scene(rng)
    depth = check_depth(raw, raw.shape)
    holed = depth.copy()
    holed[::3, ::2] = np.nan  # a third of the readings missing
    a = DepthCue.fit(holed, obj, ~obj)
    # holes are not zero-depth: the object's model stays at its face, 600 mm
    np.testing.assert_allclose(a.inside.means.ravel() @ a.inside.weights, 600.0, atol=1.0)
    assert DepthCue.fit(np.full_like(depth, np.nan), obj, ~obj) is None


def test_update_keeps_models_where_there_is_no_reading():
    rng = np.random.default_rng(2)
    raw, obj = _scene(rng)
    depth = check_depth(raw, raw.shape)
    cue = DepthCue.fit(depth, obj, ~obj)
    blank = cue.updated(np.full_like(depth, np.nan), obj, ~obj, 0.5)
    np.testing.assert_allclose(blank.inside.means, cue.inside.means)


def test_bad_depth():
    with pytest.raises(ValueError, match="shape"):
        check_depth(np.zeros((3, 4)), (4, 3))
    with pytest.raises(ValueError, match="numeric"):
        check_depth(np.array([["a"]]), (1, 1))
    with pytest.raises(ValueError, match="infinite"):
        check_depth(np.array([[np.inf]]), (1, 1))
