"""Regression tests of issue 12's defect 10 in :mod:`vision.io`: a directory as a frame
path, a truncated PNG (one message, no libpng line), depths beyond the sensor's range."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from vision import load_frame, read_depth, read_rgb
from vision.io import MAX_DEPTH_MM


@pytest.fixture()
def pngs(tmp_path):
    rgb = tmp_path / "rgb.png"
    depth = tmp_path / "depth.png"
    cv2.imwrite(str(rgb), np.full((8, 10, 3), 90, np.uint8))
    cv2.imwrite(str(depth), np.full((8, 10), 600, np.uint16))
    return rgb, depth


def test_defect10_a_directory_is_not_reported_as_a_missing_file(tmp_path, pngs):
    folder = tmp_path / "frames.png"
    folder.mkdir()
    with pytest.raises(IsADirectoryError, match="is a directory"):
        read_rgb(folder)
    with pytest.raises(IsADirectoryError, match="is a directory"):
        load_frame(pngs[0], folder)
    with pytest.raises(FileNotFoundError, match="not found"):
        read_rgb(tmp_path / "missing.png")


@pytest.mark.parametrize("which", ["rgb", "depth"])
def test_defect10_truncated_png_is_one_message_without_a_libpng_line(capfd, pngs, which):
    path = pngs[0] if which == "rgb" else pngs[1]
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    reader = read_rgb if which == "rgb" else read_depth
    with pytest.raises(ValueError, match="truncated") as info:
        reader(path)
    assert "\n" not in str(info.value)
    assert capfd.readouterr().err == ""  # OpenCV / libpng were not asked to decode it


def test_defect10_a_file_that_is_not_a_png_is_refused(tmp_path):
    fake = tmp_path / "fake.png"
    fake.write_bytes(b"GIF89a not a png")
    with pytest.raises(ValueError, match="not a PNG"):
        read_rgb(fake)


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (1e30, "beyond the sensor's range"),
        (1e40, "beyond the sensor's range"),  # inf once cast to float32
        (MAX_DEPTH_MM + 1.0, "beyond the sensor's range"),
        (np.inf, "infinite"),  # was read as a hole, check_depth refuses it (review T3)
        (-np.inf, "infinite"),
    ],
)
def test_defect10_depths_beyond_the_sensor_range_are_refused(tmp_path, value, match):
    depth = np.full((8, 10), 600.0)
    depth[2, 3] = value
    np.save(tmp_path / "d.npy", depth)
    with pytest.raises(ValueError, match=match):
        read_depth(tmp_path / "d.npy")


def test_defect10_depths_within_the_range_and_holes_are_kept(tmp_path):
    depth = np.full((8, 10), 600.0)
    depth[0, 0] = MAX_DEPTH_MM
    depth[1, 1] = np.nan
    depth[1, 2] = 0.0
    np.save(tmp_path / "d.npy", depth)
    back = read_depth(tmp_path / "d.npy")
    assert back[0, 0] == MAX_DEPTH_MM and np.isnan(back[1, 1]) and np.isnan(back[1, 2])
    cv2.imwrite(str(tmp_path / "far.png"), np.full((8, 10), 65535, np.uint16))
    with pytest.raises(ValueError, match="beyond the sensor's range"):
        read_depth(tmp_path / "far.png")
