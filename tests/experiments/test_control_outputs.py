"""experiments.control on a workcell stand-in: the CSV, figures, GIF and command output.

The stand-in (tests/planner/control/fakes.py: a linear contour model, frames rendered at
the demo's Kinect geometry) keeps this test at a few seconds; the closed loop on the
finite-element workcell is tests/experiments/test_control_loop.py.
"""

import csv
import io

import numpy as np
import pytest

from experiments import control
from tests.planner.control.fakes import FakeCell


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("control")
    seen = []
    result = control.run_control(
        "sponge-heart",
        steps=4,
        out=out,
        progress=lambda step, err: seen.append((step.step, err)),
        cell_factory=FakeCell,
    )
    result.seen = seen
    return result


def test_outputs_are_written(run):
    assert set(run.files) == {"csv", "contours", "errors", "gif"}
    for path in run.files.values():
        assert path.is_file() and path.stat().st_size > 200
    from PIL import Image

    with Image.open(run.files["gif"]) as gif:
        assert gif.n_frames == run.result.steps + 1


def test_csv_has_one_row_per_observation(run):
    with run.files["csv"].open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == run.result.steps + 1
    for key in ("step", "error_mm", "travel_f1", "travel_f2", "travel_f3", "contact_f1"):
        assert key in rows[0]
    assert [int(r["step"]) for r in rows] == list(range(run.result.steps + 1))
    assert np.allclose([float(r["travel_f3"]) for r in rows], run.result.travels[:, 2], atol=1e-4)
    assert rows[-1]["contact_f1"] == "stick"
    assert [int(r["returning"]) for r in rows[1:]] == run.result.returning.astype(int).tolist()


def test_truth_is_recorded_beside_what_the_controller_saw(run):
    assert run.true_errors.shape == run.result.errors.shape
    assert run.reduction > 0.0
    assert np.all(run.tracking_px < 1.5)
    assert [s for s, _ in run.seen] == list(range(run.result.steps + 1))
    assert run.seen[-1][1] == pytest.approx(run.true_errors[-1])


def test_step_lines_and_summary(run):
    text = io.StringIO()
    bar = io.StringIO()
    callback, close = control.reporter(4, text, bar)
    callback(control.ControlStep(1, 3.0, np.ones(3), np.ones(3), ("stick",) * 3), 2.5)
    close()
    assert "error 2.50 mm" in bar.getvalue() and text.getvalue() == ""  # not a terminal
    line = control.format_step(control.ControlStep(2, 3.0, np.ones(3), np.ones(3), None), 2.5)
    assert line.startswith("step   2") and "2.50 mm" in line
    lines = control.summary(run)
    assert any("reduction" in s for s in lines) and any("stop:" in s for s in lines)


def test_poor_grasp_passes_the_constraints_but_asks_little(run):
    poor = control.poor_grasp(run.task)
    assert poor.distance < 0.5 * run.grasp.distance
    assert np.all(poor.beta < np.pi / 4)


def test_bad_names():
    with pytest.raises(ValueError, match="task must be"):
        control.resolve_task("teapot")
    with pytest.raises(ValueError, match="method must be"):
        control.run_control("sponge-heart", method="magic", cell_factory=FakeCell)


def test_the_command_line_passes_the_loop_options(monkeypatch, tmp_path):
    from experiments import cli
    from experiments.cli import main

    seen = {}

    def fake_control(command, task, **kwargs):
        seen.update(kwargs, task=task)
        return 0

    monkeypatch.setattr(cli, "_control", fake_control)
    assert main(["control", "--task", "round-heart", "--out", str(tmp_path)]) == 0
    assert seen["task"] == "round-heart"
    assert seen["correspondence"] == "closest" and seen["retract"] is True
    args = ["control", "--push-only", "--correspondence", "polar", "--out", str(tmp_path)]
    assert main(args) == 0
    assert seen["correspondence"] == "polar" and seen["retract"] is False
    with pytest.raises(SystemExit) as bad:
        main(["control", "--correspondence", "nearest", "--out", str(tmp_path)])
    assert bad.value.code == 2


def test_run_control_passes_the_loop_options_to_the_controller():
    # a per-step limit wide enough that the steps are not all clipped alike
    pushing = control.run_control(
        "sponge-heart",
        steps=4,
        cell_factory=FakeCell,
        retract=False,
        correspondence="polar",
        max_step=20.0,
    )
    assert np.all(pushing.result.commands >= 0.0)
    default = control.run_control("sponge-heart", steps=4, cell_factory=FakeCell, max_step=20.0)
    assert not np.allclose(default.result.commands, pushing.result.commands)
    with pytest.raises(ValueError, match="steps="):
        control.run_control("sponge-heart", cell_factory=FakeCell, max_steps=3)
    with pytest.raises(ValueError, match="correspondence must be one of"):
        control.run_control("sponge-heart", cell_factory=FakeCell, correspondence="nearest")


def test_the_parser_names_agree_with_the_controller():
    from experiments import cli
    from planner.control import CONTROLLERS
    from planner.control.correspondence import CORRESPONDENCES

    assert set(cli.CONTROLLERS) == set(CONTROLLERS)
    assert set(cli.CORRESPONDENCES) == set(CORRESPONDENCES)


def test_a_run_that_lost_its_grasp_counts_as_failed(run):
    """The exit status follows ControlRun.succeeded: a lower error is not enough when the
    grasp, the hand or the observation gave out (the CLI exited 0 on a hand error)."""
    import dataclasses

    assert run.reduction > 0 and run.held and run.succeeded
    assert not dataclasses.replace(run, lost=True).succeeded
    for stop in control.FAILED_STOPS:
        failed = dataclasses.replace(run, result=dataclasses.replace(run.result, stop=stop))
        assert failed.reduction > 0 and not failed.succeeded
        assert any("did not hold" in line for line in control.summary(failed))
    assert not any("did not hold" in line for line in control.summary(run))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"steps": 0}, "steps must be"),
        ({"seed": -1}, "seed must be"),
        ({"seed": 1.5}, "seed must be"),
        ({"mesh_size": -4.0}, "mesh_size must be"),
    ],
)
def test_run_control_names_the_option_out_of_range(kwargs, match):
    with pytest.raises(ValueError, match=match):
        control.run_control("sponge-heart", **kwargs)


@pytest.fixture(scope="module")
def met():
    """A loop whose target is its object: it stops on the tolerance before any move."""
    from planner import Task, plan
    from planner.geometry import resample

    task = control.resolve_task("sponge-heart")[1]
    obj = resample(task.initial, 400)  # the stand-in's own contour
    return control.run_control(
        Task(obj, obj), grasp=plan(task).best, steps=4, cell_factory=FakeCell
    )


def test_a_target_met_before_any_move_counts_as_succeeded(met):
    assert met.result.stop == "tolerance" and met.result.steps == 0
    assert met.met_at_start and met.held and met.succeeded
    lines = control.summary(met, budget=4)
    text = "\n".join(lines)
    assert "nan" not in text
    assert "no controller step made" in text
    assert "the target was met before any move: the run counts as succeeded" in text
    assert "0 model steps (budget 4) and 0 return moves" in text


def test_an_initial_error_of_zero_has_no_reduction_and_says_so(met):
    import dataclasses

    exact = dataclasses.replace(met, true_errors=np.zeros_like(met.true_errors))
    with pytest.raises(ValueError, match="matched the target before any move"):
        _ = exact.reduction
    assert exact.succeeded  # met at the start
    text = "\n".join(control.summary(exact))
    assert "(the object matched the target before any move)" in text and "nan" not in text
    # a loop that moved from an exact match cannot have reduced the error
    moved = dataclasses.replace(exact, result=dataclasses.replace(exact.result, stop="budget"))
    assert not moved.succeeded


def test_the_reduction_is_the_one_rule_of_planner_control(run):
    from planner.control import error_reduction

    assert run.reduction == error_reduction(run.true_errors[0], run.true_errors[-1])
