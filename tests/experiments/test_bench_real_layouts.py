"""``bench vision --real`` on the folder layouts real data sets come in: a DAVIS release
(``JPEGImages/480p``, ``Annotations/480p``), multi-object DAVIS masks, GrabCut masks of
another suffix, and images without a mask."""

import shutil

import cv2
import numpy as np
import pytest

from experiments.bench_vision_real import run_real
from tests.experiments.test_cli_output import davis_sequence, grabcut_folder


def test_a_davis_release_layout_is_read(tmp_path, capsys):
    """Frames under JPEGImages/480p/SEQ, masks under Annotations/480p/SEQ."""
    davis_sequence(tmp_path / "flat" / "disk")
    for sub, suffix in (("JPEGImages", ".jpg"), ("Annotations", ".png")):
        dest = tmp_path / "DAVIS" / sub / "480p" / "disk"
        dest.mkdir(parents=True)
        for f in (tmp_path / "flat" / "disk").glob(f"*{suffix}"):
            shutil.copy(f, dest / f.name)
    (tmp_path / "DAVIS" / "Annotations" / "480p" / "other").mkdir()  # no frames: ignored
    results = run_real(tmp_path / "DAVIS")
    assert list(results) == ["disk"]
    assert len(results["disk"]["ours"]) == 2 and min(results["disk"]["ours"]) > 0.9
    assert any(line.startswith("disk") for line in capsys.readouterr().out.splitlines())


def test_multi_object_davis_masks_count_every_object(tmp_path):
    """A DAVIS 2017 mask numbers its objects (1, 2, ...): all of them are the object,
    where the GrabCut rule (255 object, other values unknown) found no object at all."""
    davis_sequence(tmp_path / "two")
    for m in (tmp_path / "two").glob("*.png"):
        mask = cv2.imread(str(m), cv2.IMREAD_GRAYSCALE)
        labels = np.where(mask > 0, 1, 0).astype(np.uint8)
        labels[:, 60:] *= 2  # the disk's right part is object 2
        cv2.imwrite(str(m), labels)
    results = run_real(tmp_path / "two")
    assert min(results["two"]["ours"]) > 0.9


def test_grabcut_files_of_other_suffixes_and_images_without_a_mask(tmp_path, capsys):
    folder = grabcut_folder(tmp_path, {"a": {}, "b": {}, "c": {}})
    mask = cv2.imread(str(folder / "masks" / "a.png"), cv2.IMREAD_GRAYSCALE)
    (folder / "masks" / "a.png").unlink()
    cv2.imwrite(str(folder / "masks" / "a.bmp"), mask)
    (folder / "masks" / "c.png").unlink()
    image = cv2.imread(str(folder / "images" / "b.png"))
    (folder / "images" / "b.png").unlink()
    cv2.imwrite(str(folder / "images" / "b.bmp"), image)  # the GrabCut originals' format
    scores = run_real(folder, peers=False)
    assert sorted(scores) == ["a", "b"]
    assert scores["a"]["ours"].iou > 0.9 and scores["b"]["ours"].iou > 0.9
    out = capsys.readouterr().out
    assert "skipped 1 images without a mask in masks/: c" in out


def test_a_folder_of_images_without_masks_says_so(tmp_path):
    folder = grabcut_folder(tmp_path, {"a": {}})
    (folder / "masks" / "a.png").unlink()
    with pytest.raises(ValueError, match="1 images have no mask"):
        run_real(folder, peers=False)


def test_the_original_grabcut_folder_names_are_read(tmp_path):
    """The GrabCut set as published: images in data_GT/, masks in boundary_GT/ (BMP, 128
    for the unknown band)."""
    folder = grabcut_folder(tmp_path / "set", {"a": {}})
    (folder / "images").rename(folder / "data_GT")
    mask = cv2.imread(str(folder / "masks" / "a.png"), cv2.IMREAD_GRAYSCALE)
    band = cv2.dilate(mask, np.ones((5, 5), np.uint8)) - cv2.erode(mask, np.ones((5, 5), np.uint8))
    mask[band > 0] = 128
    (folder / "masks").rename(folder / "boundary_GT")
    (folder / "boundary_GT" / "a.png").unlink()
    cv2.imwrite(str(folder / "boundary_GT" / "a.bmp"), mask)
    scores = run_real(folder, peers=False)
    assert list(scores) == ["a"] and scores["a"]["ours"].iou > 0.95


def test_a_jpeg_mask_is_thresholded_not_read_as_an_unknown_band(tmp_path):
    """JPEG artefacts (values 1-254) were read as GrabCut's unknown band, only exact 255
    counting as object: a perfect result then scored a boundary error of 1.5 px."""
    from experiments.bench_vision_real import _read_mask

    mask = np.zeros((60, 80), np.uint8)
    cv2.circle(mask, (40, 30), 20, 255, -1)
    cv2.imwrite(str(tmp_path / "m.jpg"), mask)
    truth, known = _read_mask(tmp_path / "m.jpg")
    assert known.all()
    assert abs(int(truth.sum()) - int((mask > 0).sum())) <= 0.05 * (mask > 0).sum()


def _one_frame_sequence(folder):
    davis_sequence(folder)
    for stem in ("00001", "00002"):
        for suffix in (".jpg", ".png"):
            (folder / f"{stem}{suffix}").unlink()


def test_a_one_frame_sequence_is_skipped_and_the_rest_reported(tmp_path, capsys):
    """A DAVIS-style folder with a one-frame sequence aborted the whole benchmark with
    numpy's "zero-size array to reduction operation minimum" (review T1)."""
    _one_frame_sequence(tmp_path / "one")
    davis_sequence(tmp_path / "two")
    results = run_real(tmp_path)
    assert list(results) == ["two"]
    assert len(results["two"]["ours"]) == 2 and min(results["two"]["ours"]) > 0.9
    lines = capsys.readouterr().out.splitlines()
    assert "skipped sequence one: needs at least 2 frames to track, holds 1 (00000.jpg)" in lines
    assert "skipped 1 of 2 sequences (named above)" in lines
    assert any(line.startswith("two") for line in lines)


def test_only_one_frame_sequences_are_refused(tmp_path):
    _one_frame_sequence(tmp_path / "one")
    with pytest.raises(ValueError, match="every one of the 1 sequences .* was skipped"):
        run_real(tmp_path)


def test_a_missing_folder_is_named_as_missing(tmp_path):
    # a missing path read "--real expects a folder"; a file still does
    with pytest.raises(ValueError, match="no such folder"):
        run_real(tmp_path / "absent")
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(ValueError, match="expects a folder"):
        run_real(tmp_path / "file.txt")
