"""One depth rule for every input: range (<= 10 m), no infinities, mm not metres.

Review of the vision front end, S6 / S7 / S8 and the read_depth cosmetics: define_task
took an in-memory frame with depths beyond 10 m (the 100 x 70 mm sponge became
1677 x 1173 mm at 10 001 mm); detect_contour / track_contour with the mixture model took
a depth map in metres without a word (and then the palm for the sponge); save_frame to
"d.NPY" wrote "d.NPY.npy"; read_depth read an infinite depth as a hole and a (0, 0)
array as a frame.
"""

import dataclasses

import numpy as np
import pytest

from experiments.scenarios import demo_frame
from vision import define_task, detect_contour, load_frame, read_depth, save_frame, track_contour
from vision.depthcue import MAX_DEPTH_MM, MIN_DEPTH_MM, check_depth, check_depth_values
from vision.io import MAX_DEPTH_MM as IO_MAX_DEPTH_MM
from vision.task import MIN_TASK_DEPTH_MM


@pytest.fixture(scope="module")
def frame():
    return demo_frame()


def test_the_bounds_are_one_rule_everywhere():
    assert IO_MAX_DEPTH_MM == MAX_DEPTH_MM == 10_000.0
    assert MIN_TASK_DEPTH_MM == MIN_DEPTH_MM == 100.0


@pytest.mark.parametrize("value", [MAX_DEPTH_MM + 1.0, 20_000.0, 1e6])
def test_define_task_refuses_depths_beyond_the_sensor_range(frame, value):
    depth = np.where(frame.object_mask, value, frame.depth).astype(np.float32)
    with pytest.raises(ValueError, match="beyond the sensor's range"):
        define_task(dataclasses.replace(frame, depth=depth))


def test_define_task_takes_the_largest_depth_and_holes(frame):
    depth = frame.depth.copy()
    depth[0, :3] = [np.nan, 0.0, MAX_DEPTH_MM]  # away from both shapes
    task = define_task(dataclasses.replace(frame, depth=depth))
    ref = define_task(frame)
    np.testing.assert_array_equal(task.initial, ref.initial)


def test_define_task_refuses_infinite_depth(frame):
    depth = frame.depth.copy()
    depth[0, 0] = np.inf
    with pytest.raises(ValueError, match="infinite"):
        define_task(dataclasses.replace(frame, depth=depth))


def test_a_depth_map_in_metres_is_refused_by_detection_and_tracking(frame):
    metres = frame.depth / 1000.0
    with pytest.raises(ValueError, match="in metres"):
        detect_contour(frame.rgb, frame.object_seed, region_model="mixture", depth=metres)
    contour = detect_contour(frame.rgb, frame.object_seed)
    with pytest.raises(ValueError, match="in metres"):
        track_contour(frame.rgb, contour, region_model="mixture", depth=metres)
    with pytest.raises(ValueError, match="in metres"):
        define_task(dataclasses.replace(frame, depth=metres), region_model="mixture")


def test_check_depth_rules():
    shape = (2, 3)
    ok = check_depth(np.array([[600, 0, 10_000], [650, 700, 0]], np.uint16), shape)
    assert np.isnan(ok[0, 1]) and ok[0, 2] == MAX_DEPTH_MM
    # negatives are holes in memory
    assert np.isnan(check_depth(np.array([[-1.0, 600, 600], [600, 600, 600]]), shape)[0, 0])
    with pytest.raises(ValueError, match="beyond the sensor's range"):
        check_depth(np.full(shape, MAX_DEPTH_MM + 1.0), shape)
    with pytest.raises(ValueError, match="in metres"):
        check_depth(np.full(shape, 0.6), shape)
    with pytest.raises(ValueError, match="infinite"):
        check_depth(np.array([[-np.inf, 600, 600], [600, 600, 600]]), shape)
    # no reading at all: nothing to judge the unit by, all holes
    assert np.isnan(check_depth(np.zeros(shape), shape)).all()
    # a float64 beyond float32's range is measured before any cast
    with pytest.raises(ValueError, match="up to 1e\\+40 mm"):
        check_depth_values(np.array([1e40]))
    with pytest.raises(ValueError, match="must not be negative"):
        check_depth_values(np.array([-2.0, 600.0]), negative_is_hole=False)


def test_read_depth_refuses_an_empty_array(tmp_path):
    np.save(tmp_path / "d.npy", np.zeros((0, 0)))
    with pytest.raises(ValueError, match="non-empty"):
        read_depth(tmp_path / "d.npy")


def test_save_frame_refuses_infinite_depths(tmp_path, frame):
    depth = frame.depth.copy()
    depth[3, 3] = np.inf
    with pytest.raises(ValueError, match="infinite"):
        save_frame(dataclasses.replace(frame, depth=depth), tmp_path / "a.png", tmp_path / "d.png")
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("name", ["d.NPY", "d.Npy", "d.npy"])
def test_save_frame_writes_exactly_the_path_given(tmp_path, frame, name):
    save_frame(frame, tmp_path / "rgb.png", tmp_path / name)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["rgb.png", name])
    back = load_frame(tmp_path / "rgb.png", tmp_path / name)
    np.testing.assert_array_equal(np.isnan(back.depth), np.isnan(frame.depth))
    ok = np.isfinite(frame.depth)
    np.testing.assert_array_equal(back.depth[ok], frame.depth[ok])


@pytest.mark.parametrize("flag", ["yes", "no", 1, None])
def test_define_task_refuses_a_non_boolean_return_details(frame, flag):
    with pytest.raises(ValueError, match="return_details must be True or False"):
        define_task(frame, return_details=flag)
