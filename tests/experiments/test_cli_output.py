"""The ``shapegrasp`` output when a write fails, the CLI's progress and parsing cosmetics, and
``bench vision --real`` skipping a bad image / mask pair instead of aborting."""

from __future__ import annotations

import re
import sys
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from experiments import cli, control
from experiments.bench_vision_real import run_real
from experiments.cli import EXIT_ERROR, EXIT_NO_GRASP, main

CONTROL_FILES = ("control.csv", "control_contours.png", "control_errors.png", "control.gif")
FIGURES = ("fig5a_logpolar", "fig5b_task", "fig6_distance", "fig7_regions", "fig12_grasp")


#: A frame of a tqdm bar (``control``'s and ``compare``'s, on stderr).
BAR_FRAME = re.compile(r"\| *\d+/\d+ \[")


def without_bar(err: str) -> list[str]:
    """The lines of stderr other than the progress bar's frames."""
    return [s for s in re.split(r"[\r\n]", err) if s.strip() and not BAR_FRAME.search(s)]


def blocked_write(capsys, folder: Path, blocked: str, names) -> tuple[str, str]:
    """Check the stdout / stderr of a command whose file ``blocked`` was a folder."""
    out, err = capsys.readouterr()
    lines = without_bar(err)
    assert len(lines) == 1 and "Traceback" not in err, err
    assert str(folder / blocked) in lines[0] and "cannot write" in lines[0]
    wrote = [line.removeprefix("wrote ") for line in out.splitlines() if line.startswith("wrote ")]
    others = [str(folder / n) for n in names if n != blocked]
    assert wrote == others, out
    for path in others:
        assert Path(path).is_file() and Path(path).stat().st_size > 0
    return out, err


@pytest.fixture(scope="module")
def frame_files(tmp_path_factory):
    from experiments.scenarios import demo_frame
    from vision import save_frame

    folder = tmp_path_factory.mktemp("frame")
    frame = demo_frame(seed=0)
    save_frame(frame, folder / "rgb.png", folder / "depth.png")
    seeds = [",".join(f"{v:.0f}" for v in s) for s in (frame.object_seed, frame.target_seed)]
    return ["--rgb", str(folder / "rgb.png"), "--depth", str(folder / "depth.png")], seeds


# ------------------------------------------------------------------ defect 1: failed writes


def test_control_prints_its_summary_and_the_other_files_when_one_write_fails(tmp_path, capsys):
    (tmp_path / "control_errors.png").mkdir()
    assert main(["control", "--steps", "2", "--out", str(tmp_path)]) == EXIT_ERROR
    out, _ = blocked_write(capsys, tmp_path, "control_errors.png", CONTROL_FILES)
    summary = out.index("on the simulator (reduction")
    assert "steps 2, stop: budget" in out and summary < out.index("wrote ")


def test_plan_writes_the_other_figures_when_one_fails(tmp_path, capsys, frame_files):
    files, (seed_o, seed_t) = frame_files
    (tmp_path / "fig6_distance.png").mkdir()
    argv = ["plan", *files, "--object-seed", seed_o, "--target-seed", seed_t, "--out"]
    assert main([*argv, str(tmp_path)]) == EXIT_ERROR
    out, _ = blocked_write(capsys, tmp_path, "fig6_distance.png", [f"{n}.png" for n in FIGURES])
    assert out.index("best grasp") < out.index("wrote ")


def test_demo_writes_the_other_figures_when_the_first_fails(tmp_path, capsys):
    (tmp_path / "fig5a_logpolar.png").mkdir()
    assert main(["demo", "--out", str(tmp_path)]) == EXIT_ERROR
    out, _ = blocked_write(capsys, tmp_path, "fig5a_logpolar.png", [f"{n}.png" for n in FIGURES])
    assert out.index("best grasp") < out.index("wrote ")


def test_sim_names_the_file_it_cannot_write(tmp_path, capsys):
    (tmp_path / "sim_workcell.png").mkdir()
    assert main(["sim", "--out", str(tmp_path), "--travel", "2"]) == EXIT_ERROR
    blocked_write(capsys, tmp_path, "sim_workcell.png", ["sim_workcell.png"])


def test_a_failed_figure_write_leaves_no_figure_open(tmp_path, capsys):
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    (tmp_path / "fig.png").mkdir()

    def draw(path):
        fig, ax = plt.subplots()
        ax.plot([0, 1])
        fig.savefig(path)

    assert not cli._write_each("test", [(tmp_path / "fig.png", draw)])
    assert set(plt.get_fignums()) == before
    assert f"cannot write {tmp_path / 'fig.png'}" in capsys.readouterr().err


# ------------------------------------------------------------------ defect 3: cosmetics


def test_an_unknown_task_fails_before_any_progress(tmp_path, capsys):
    assert main(["control", "--task", "nosuch", "--out", str(tmp_path)]) == EXIT_ERROR
    out, err = capsys.readouterr()
    assert out == ""
    assert len(err.strip().splitlines()) == 1 and "nosuch" in err


def test_no_command_prints_the_help_and_exits_with_the_error_code(capsys):
    assert main([]) == EXIT_ERROR
    out, err = capsys.readouterr()
    assert "usage: shapegrasp" in out and "control" in out
    assert err.strip().splitlines() == [err.strip()] and "no command" in err


def test_a_negative_seed_is_written_with_an_equals_sign(capsys, frame_files):
    files, (_, seed_t) = frame_files
    with pytest.raises(SystemExit) as info:
        main(["plan", *files, "--object-seed", "-5,240", "--target-seed", seed_t])
    assert info.value.code == EXIT_ERROR
    assert "--object-seed=VALUE" in capsys.readouterr().err
    code = main(["plan", *files, "--object-seed=-5,240", "--target-seed", seed_t])
    assert code == EXIT_ERROR
    err = capsys.readouterr().err
    assert "(-5, 240)" in err and "outside the image" in err
    assert "--object-seed=-" in cli.build_parser().format_help()


def fake_step(i: int):
    return SimpleNamespace(step=i, error=1.0, travel=np.zeros(3), command=np.zeros(3), status=None)


def test_the_bar_grows_by_the_return_moves_beyond_the_budget(capsys):
    callback, close = control.reporter(3)
    for i in range(6):  # step 0, three model steps, two return moves
        callback(fake_step(i), 1.0)
    close()
    captured = capsys.readouterr()
    assert captured.out == ""  # the bar goes to stderr, as compare's: results stay clean
    counts = [tuple(map(int, m)) for m in re.findall(r"(\d+)/(\d+) \[", captured.err)]
    assert counts and all(n <= total for n, total in counts)
    assert counts[-1] == (5, 5)


def test_the_lines_mark_the_return_moves_beyond_the_budget(capsys, monkeypatch):
    monkeypatch.setattr(sys.stdout, "isatty", lambda: True)
    callback, close = control.reporter(2)
    for i in range(4):
        callback(fake_step(i), 1.0)
    close()
    lines = capsys.readouterr().out.splitlines()
    assert ["return" in line for line in lines] == [False, False, False, True]


def test_the_summary_counts_the_return_moves_apart(tmp_path, capsys):
    code = main(["control", "--task", "square-squeeze", "--steps", "3", "--out", str(tmp_path)])
    assert code in (0, EXIT_NO_GRASP)
    out, err = capsys.readouterr()
    steps = int(re.search(r"^steps (\d+), stop", out, re.M).group(1))
    model, back = map(
        int, re.search(r"moves: (\d+) model steps \(budget 3\) and (\d+)", out).groups()
    )
    assert back > 0, "this task is expected to return to its best travels after 3 steps"
    assert model <= 3 and model + back == steps
    assert not BAR_FRAME.search(out)  # the bar is on stderr
    counts = [tuple(map(int, m)) for m in re.findall(r"(\d+)/(\d+) \[", err)]
    assert all(n <= total for n, total in counts) and counts[-1] == (steps, steps)


# ------------------------------------------------------------------ defect 4: bench --real


def grabcut_folder(root: Path, pairs: dict[str, dict]) -> Path:
    """A GrabCut-style folder: a dark-red disk on green per image, its mask in masks/."""
    (root / "images").mkdir(parents=True)
    (root / "masks").mkdir()
    for name, how in pairs.items():
        w, h = 120, 100
        image = np.full((h, w, 3), (90, 140, 90), np.uint8)
        mask = np.zeros((h, w), np.uint8)
        cv2.circle(image, (60, 50), 30, (30, 30, 200), -1)
        cv2.circle(mask, (60, 50), 30, 255, -1)
        if "mask_size" in how:
            mask = cv2.resize(mask, how["mask_size"], interpolation=cv2.INTER_NEAREST)
        if how.get("empty"):
            mask[:] = 0
        cv2.imwrite(str(root / "images" / f"{name}.png"), image)
        cv2.imwrite(str(root / "masks" / f"{name}.png"), mask)
        if how.get("corrupt"):
            (root / "images" / f"{name}.png").write_bytes(b"not a png")
    return root


def test_bad_pairs_are_named_and_skipped(tmp_path, capsys):
    folder = grabcut_folder(
        tmp_path,
        {"a": {}, "b": {"mask_size": (100, 80)}, "c": {"empty": True}, "d": {"corrupt": True}},
    )
    scores = run_real(folder, peers=False)
    assert list(scores) == ["a"] and scores["a"]["ours"].iou > 0.9
    lines = capsys.readouterr().out.splitlines()
    skipped = {line.split()[1].rstrip(":"): line for line in lines if line.startswith("skipped ")}
    assert set(skipped) == {"b", "c", "d"}
    assert str(folder / "masks" / "b.png") in skipped["b"] and "100 x 80 px" in skipped["b"]
    assert str(folder / "masks" / "c.png") in skipped["c"] and "no object" in skipped["c"]
    assert str(folder / "images" / "d.png") in skipped["d"]
    assert any("skipped 3 of 4 image / mask pairs" in line for line in lines)


def test_every_pair_skipped_is_an_error(tmp_path, capsys):
    folder = grabcut_folder(tmp_path, {"b": {"mask_size": (100, 80)}})
    with pytest.raises(ValueError, match="every one of the 1 image / mask pairs"):
        run_real(folder, peers=False)
    assert "skipped b: mask" in capsys.readouterr().out


def test_bench_command_goes_on_after_a_bad_pair(tmp_path, capsys):
    folder = grabcut_folder(tmp_path, {"a": {}, "b": {"empty": True}})
    assert main(["bench", "vision", "--real", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "skipped b:" in out and "skipped 1 of 2" in out and re.search(r"^a\s+\d", out, re.M)


def davis_sequence(folder: Path, bad: int | None = None, empty: int | None = None) -> None:
    """Three frames of a disk moving right; frame ``bad`` gets a mask of another size."""
    folder.mkdir(parents=True)
    for i in range(3):
        image = np.full((100, 120, 3), (90, 140, 90), np.uint8)
        mask = np.zeros((100, 120), np.uint8)
        cv2.circle(image, (55 + 3 * i, 50), 25, (30, 30, 200), -1)
        cv2.circle(mask, (55 + 3 * i, 50), 25, 255, -1)
        if i == bad:
            mask = mask[:90, :110]
        if i == empty:
            mask[:] = 0
        cv2.imwrite(str(folder / f"{i:05d}.jpg"), image)
        cv2.imwrite(str(folder / f"{i:05d}.png"), mask)


def test_a_sequence_with_a_bad_frame_is_named_and_skipped(tmp_path, capsys):
    davis_sequence(tmp_path / "good")
    davis_sequence(tmp_path / "mismatch", bad=2)
    davis_sequence(tmp_path / "gone", empty=2)  # the object may leave a later frame
    results = run_real(tmp_path)
    assert sorted(results) == ["gone", "good"]
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("skipped sequence mismatch"))
    assert str(tmp_path / "mismatch" / "00002.png") in line and "110 x 90 px" in line
    assert "skipped 1 of 3 sequences" in out
