"""``save_frame`` refuses an RGB and a depth output that name the same file."""

from __future__ import annotations

import os

import numpy as np
import pytest

from experiments.scenarios import demo_frame
from vision import read_rgb, save_frame


@pytest.fixture(scope="module")
def frame():
    return demo_frame(seed=0)


@pytest.mark.parametrize(
    "depth_name", ["same.png", "./same.png", "sub/../same.png", "{tmp}/same.png"]
)
def test_equal_paths_are_refused_before_anything_is_written(
    tmp_path, monkeypatch, frame, depth_name
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    with pytest.raises(ValueError, match="same file"):
        save_frame(frame, "same.png", depth_name.format(tmp=tmp_path))
    assert not (tmp_path / "same.png").exists()


def test_an_existing_colour_image_is_kept(tmp_path, frame):
    rgb = tmp_path / "rgb.png"
    save_frame(frame, rgb, tmp_path / "depth.png")
    before = rgb.read_bytes()
    with pytest.raises(ValueError, match="same file"):
        save_frame(frame, rgb, rgb)
    assert rgb.read_bytes() == before
    assert np.array_equal(read_rgb(rgb), frame.rgb)


def test_a_link_to_the_colour_image_is_the_same_file(tmp_path, frame):
    rgb = tmp_path / "rgb.png"
    save_frame(frame, rgb, tmp_path / "depth.png")
    link = tmp_path / "alias.png"
    os.link(rgb, link)  # a hard link: resolve() does not see it, samefile does
    with pytest.raises(ValueError, match="same file"):
        save_frame(frame, rgb, link)
    assert np.array_equal(read_rgb(rgb), frame.rgb)


def test_a_bad_depth_suffix_writes_no_colour_image(tmp_path, frame):
    with pytest.raises(ValueError, match="depth output must be"):
        save_frame(frame, tmp_path / "rgb.png", tmp_path / "depth.tif")
    assert not (tmp_path / "rgb.png").exists()


def test_distinct_paths_still_write_both(tmp_path, frame):
    save_frame(frame, tmp_path / "a.png", tmp_path / "a_depth.png")
    save_frame(frame, tmp_path / "b.jpg", tmp_path / "b.npy")
    for name in ("a.png", "a_depth.png", "b.jpg", "b.npy"):
        assert (tmp_path / name).stat().st_size > 0
