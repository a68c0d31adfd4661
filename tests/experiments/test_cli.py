"""The shapegrasp command line: demo, plan from files, hand, help, bad input."""

import re

import numpy as np
import pytest

from experiments.cli import main
from experiments.scenarios import demo_frame
from vision import save_frame


def test_help_lists_the_subcommands(capsys):
    assert main([]) == 2  # no command: the help, and the error status
    out = capsys.readouterr().out
    for name in ("demo", "plan", "bench", "hand"):
        assert name in out


def test_demo_goes_through_vision_and_writes_the_figures(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "task from vision" in out and "best grasp" in out and "funnel:" in out
    for name in ("fig5a_logpolar", "fig5b_task", "fig6_distance", "fig7_regions", "fig12_grasp"):
        path = tmp_path / f"{name}.png"
        assert path.is_file() and path.stat().st_size > 10_000


def test_plan_from_files_matches_the_rendered_frame(tmp_path, capsys):
    frame = demo_frame(seed=1)
    rgb, depth = tmp_path / "rgb.png", tmp_path / "depth.png"
    save_frame(frame, rgb, depth)
    seed_o = ",".join(f"{v:.0f}" for v in frame.object_seed)
    seed_t = ",".join(f"{v:.0f}" for v in frame.target_seed)
    code = main(
        [
            "plan",
            "--rgb",
            str(rgb),
            "--depth",
            str(depth),
            "--object-seed",
            seed_o,
            "--target-seed",
            seed_t,
            "--out",
            str(tmp_path / "out"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0, out
    assert "best grasp" in out
    assert (tmp_path / "out" / "fig12_grasp.png").is_file()


def test_plan_bad_input_is_a_clear_error(tmp_path, capsys):
    code = main(
        [
            "plan",
            "--rgb",
            str(tmp_path / "missing.png"),
            "--depth",
            str(tmp_path / "missing.npy"),
            "--object-seed",
            "10,10",
            "--target-seed",
            "20,20",
        ]
    )
    assert code == 2
    assert "missing.png" in capsys.readouterr().err
    np.save(tmp_path / "d.npy", np.full((4, 4), 600.0))
    with pytest.raises(SystemExit):
        main(
            [
                "plan",
                "--rgb",
                "x.png",
                "--depth",
                "d.npy",
                "--object-seed",
                "ten",
                "--target-seed",
                "1,1",
            ]
        )


def test_hand_table(capsys):
    assert main(["hand", "--step", "45"]) == 0
    out = capsys.readouterr().out
    assert "135.0" in out and "25.000" in out


def test_plan_with_the_mixture_model_finds_a_sponge_of_the_palms_colour(tmp_path, capsys):
    """--region-model mixture passes to define_task, which then uses the depth map."""
    from experiments.scenarios import heart
    from vision import SceneLayout, render_scene, rounded_rectangle

    frame = render_scene(
        rounded_rectangle(100.0, 70.0, 5.0),
        heart(60.0),
        seed=0,
        layout=SceneLayout(colour=(128, 126, 124)),
    )
    rgb, depth = tmp_path / "rgb.png", tmp_path / "depth.png"
    save_frame(frame, rgb, depth)
    seeds = [",".join(f"{v:.0f}" for v in s) for s in (frame.object_seed, frame.target_seed)]
    files = ["--rgb", str(rgb), "--depth", str(depth)]
    widths = {}
    for model in ("gaussian", "mixture"):
        main(
            [
                "plan",
                *files,
                "--object-seed",
                seeds[0],
                "--target-seed",
                seeds[1],
                "--region-model",
                model,
            ]
        )
        out = capsys.readouterr().out
        widths[model] = float(re.search(r"object ([\d.]+) x [\d.]+ mm", out).group(1))
    assert abs(widths["mixture"] - 100.0) < 10.0  # the palm taken with it: 135 mm
    assert abs(widths["gaussian"] - 100.0) > 30.0


def test_sim_travel_is_bounded_by_the_stroke(capsys):
    with pytest.raises(SystemExit) as bad:
        main(["sim", "--travel", "25"])
    assert bad.value.code == 2
    assert "[0.1, 20.0]" in capsys.readouterr().err
