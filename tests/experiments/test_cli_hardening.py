"""Regression tests of issue 12's defects 5, 7 and 10 in the ``shapegrasp`` command line:
one-line errors, distinct exit codes for "no grasp" and "error", ``--out`` checked before
any work, bounded sizes, ``--seed`` named in its message, a truncated PNG."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from experiments.cli import EXIT_ERROR, EXIT_NO_GRASP, build_parser, main


def one_line_error(capsys) -> str:
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    return lines[0]


def test_defect5_exit_codes_are_distinct_and_documented(capsys):
    assert EXIT_NO_GRASP != EXIT_ERROR and 0 not in (EXIT_NO_GRASP, EXIT_ERROR)
    text = build_parser().format_help()
    assert f"{EXIT_NO_GRASP} no grasp" in text and f"{EXIT_ERROR} error" in text
    with pytest.raises(SystemExit) as info:
        main(["plan", "--help"])
    assert info.value.code == 0
    assert f"{EXIT_NO_GRASP} no grasp" in capsys.readouterr().out


def test_defect5_no_grasp_exits_with_the_no_grasp_code(tmp_path, monkeypatch, capsys):
    import planner
    from experiments.scenarios import demo_frame
    from planner import Task
    from vision import save_frame

    frame = demo_frame()
    save_frame(frame, tmp_path / "rgb.png", tmp_path / "depth.npy")
    real = planner.plan
    # the same command with the target replaced by the object: nothing to reshape
    monkeypatch.setattr(
        "planner.plan", lambda task, **kw: real(Task(task.initial, task.initial, task.centre), **kw)
    )
    seeds = [f"{frame.object_seed[0]},{frame.object_seed[1]}"]
    seeds.append(f"{frame.target_seed[0]},{frame.target_seed[1]}")
    argv = ["plan", "--rgb", str(tmp_path / "rgb.png"), "--depth", str(tmp_path / "depth.npy")]
    code = main([*argv, "--object-seed", seeds[0], "--target-seed", seeds[1]])
    assert code == EXIT_NO_GRASP
    assert "no grasp: prepare: the target already matches" in capsys.readouterr().out


@pytest.mark.parametrize("case", ["file", "under a file", "read-only"])
def test_defect5_unwritable_out_is_one_line_before_any_work(tmp_path, monkeypatch, capsys, case):
    blocker = tmp_path / "blocker"
    blocker.write_text("x")
    out = {"file": blocker, "under a file": blocker / "sub", "read-only": tmp_path / "ro"}[case]
    if case == "read-only":  # the tests may run as root, for whom chmod does not block
        real = Path.write_bytes

        def refuse(self, data):
            if self.parent == out:
                raise PermissionError(13, "Permission denied")
            return real(self, data)

        monkeypatch.setattr(Path, "write_bytes", refuse)
    rendered = []
    monkeypatch.setattr("experiments.scenarios.demo_frame", lambda seed=0: rendered.append(1))
    assert main(["demo", "--out", str(out)]) == EXIT_ERROR
    line = one_line_error(capsys)
    assert line.startswith("shapegrasp demo: --out") and str(out) in line
    assert rendered == []  # checked before the scene was rendered or a grasp printed


@pytest.mark.parametrize(
    "argv, option",
    [
        (["hand", "--step", "1e-9"], "--step"),
        (["hand", "--step", "nan"], "--step"),
        (["hand", "--step", "-5"], "--step"),
        (["demo", "--seed", "-1"], "--seed"),
        (["control", "--steps", "1000000"], "--steps"),
        (["compare", "--workers", "0"], "--workers"),
    ],
)
def test_defect7_and_10_bounds_name_the_option_on_one_line(argv, option, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == EXIT_ERROR
    line = one_line_error(capsys)
    assert option in line


def test_defect10_truncated_png_is_a_one_line_cli_error(tmp_path, capfd):
    rgb, depth = tmp_path / "rgb.png", tmp_path / "depth.png"
    cv2.imwrite(str(rgb), np.full((48, 64, 3), 90, np.uint8))
    cv2.imwrite(str(depth), np.full((48, 64), 600, np.uint16))
    rgb.write_bytes(rgb.read_bytes()[:40])
    argv = ["plan", "--rgb", str(rgb), "--depth", str(depth)]
    code = main([*argv, "--object-seed", "10,10", "--target-seed", "20,20"])
    assert code == EXIT_ERROR
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "truncated" in err[0] and "libpng" not in err[0]
