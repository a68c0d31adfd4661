"""Fuzz review, defects A and E: Ctrl-C, a closed output pipe, and ``bench --real``.

Interrupted, a command says on one line what it kept and exits with 130; the compare
sweep keeps its finished units in ``units.pkl`` as it runs. A reader that goes away
(``| head``) ends the command quietly with 141. ``--real`` belongs to ``bench vision``.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import pytest

from experiments import compare
from experiments.cli import (
    EXIT_BROKEN_PIPE,
    EXIT_ERROR,
    EXIT_INTERRUPTED,
    _write_each,
    build_parser,
    main,
)
from experiments.compare import SweepInterrupted, read_units, rescore, run_compare
from experiments.compare_executors import LocalExecutor
from tests.experiments.test_cli_output import grabcut_folder

SCENARIO = ["sponge-heart-offset"]


class InterruptedExecutor(LocalExecutor):
    """In-process units; Ctrl-C arrives when the sweep's ``stop_at``-th batch starts.

    ``seen`` records, at that moment, what ``units.pkl`` held (the sweep writes it as
    units finish, not at the end).
    """

    def __init__(self, pkl, stop_at: int = 2) -> None:
        super().__init__(1)
        self.pkl, self.stop_at, self.calls, self.seen = pkl, stop_at, 0, None

    def run(self, fn, items):
        self.calls += 1
        if self.calls == self.stop_at:
            self.seen = read_units(self.pkl) if self.pkl.exists() else None
            raise KeyboardInterrupt
        yield from super().run(fn, items)


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("interrupted")
    ex = InterruptedExecutor(out / "units.pkl")
    with pytest.raises(SweepInterrupted) as info:
        run_compare(
            "quick",
            methods=("heuristic",),
            scenarios=SCENARIO,
            executor=ex,
            out=out,
            progress=False,
        )
    return out, ex, info.value


def test_an_interrupted_sweep_keeps_its_finished_units(interrupted):
    out, ex, exc = interrupted
    assert isinstance(exc, KeyboardInterrupt)  # callers catching Ctrl-C still do
    assert str(exc) == f"1 finished work unit kept in {out / 'units.pkl'}"
    # written while the sweep ran: the selection was there before the loops started
    assert ex.seen is not None and list(ex.seen["sel"]) == [("select", SCENARIO[0], "heuristic")]
    units = read_units(out)
    assert units["complete"] is False
    assert units["sel"][("select", SCENARIO[0], "heuristic")]["grasps"]
    assert units["loop_res"] == {} and units["open_res"] == {}
    assert [p.name for p in out.iterdir()] == ["units.pkl"]  # no temporary file left


def test_rescore_refuses_an_interrupted_sweep_and_says_so(interrupted, tmp_path):
    out, _, _ = interrupted
    with pytest.raises(ValueError, match=r"holds an interrupted sweep \(1 finished work unit\)"):
        rescore(out, tmp_path, figures=False)


def test_a_finished_sweep_is_marked_complete(tmp_path):
    run_compare(
        "default",
        methods=("heuristic",),
        scenarios=["sponge-grow"],
        out=tmp_path,
        progress=False,
        figures=False,
    )
    units = read_units(tmp_path / "units.pkl")
    assert units["complete"] is True and len(units["sel"]) == 1


def test_the_cli_says_what_an_interrupted_sweep_kept(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(
        compare, "make_executor", lambda *a: InterruptedExecutor(tmp_path / "units.pkl")
    )
    argv = [
        "compare",
        "--suite",
        "quick",
        "--methods",
        "heuristic",
        "--scenarios",
        SCENARIO[0],
        "--out",
        str(tmp_path),
    ]
    assert main(argv) == EXIT_INTERRUPTED
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.splitlines()[-1] == (  # after the progress bar
        f"shapegrasp compare: interrupted: 1 finished work unit kept in {tmp_path / 'units.pkl'}"
    )


def test_interrupted_writes_name_the_files_kept(tmp_path, monkeypatch, capsys):
    def stop(path):
        raise KeyboardInterrupt

    writers = [(tmp_path / "a.csv", lambda p: p.write_text("x")), (tmp_path / "b.png", stop)]
    with pytest.raises(KeyboardInterrupt, match=r"^kept .*a\.csv; .*b\.png and the rest not"):
        _write_each("control", writers)

    monkeypatch.setitem(
        main.__globals__["_COMMANDS"], "hand", lambda args: _write_each("hand", writers)
    )
    assert main(["hand"]) == EXIT_INTERRUPTED
    captured = capsys.readouterr()
    assert captured.err.splitlines() == [
        f"shapegrasp hand: interrupted: kept {tmp_path / 'a.csv'}; {tmp_path / 'b.png'} and "
        "the rest not written"
    ]
    assert f"wrote {tmp_path / 'a.csv'}" in captured.out


def test_a_plain_interruption_is_one_line(monkeypatch, capsys):
    def stop(args):
        raise KeyboardInterrupt

    monkeypatch.setitem(main.__globals__["_COMMANDS"], "hand", stop)
    assert main(["hand"]) == EXIT_INTERRUPTED
    assert capsys.readouterr().err == "shapegrasp hand: interrupted\n"


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_sigint_during_a_real_sweep(tmp_path):
    # the signal itself, in a child process: one line, no traceback, status 130, units kept
    argv = [
        sys.executable,
        "-m",
        "experiments.cli",
        "compare",
        "--suite",
        "quick",
        "--methods",
        "heuristic,exhaustive",
        "--workers",
        "2",
        "--out",
        str(tmp_path),
    ]
    child = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        # a pytest started with SIGINT ignored (a background job, nohup) would hand the
        # child SIG_IGN, and Python then installs no KeyboardInterrupt: as at a terminal
        preexec_fn=_default_sigint,
    )
    deadline = time.monotonic() + 240
    while not (tmp_path / "units.pkl").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    os.killpg(child.pid, signal.SIGINT)  # as a terminal's Ctrl-C: to every process
    _, err = child.communicate(timeout=120)
    assert child.returncode == EXIT_INTERRUPTED, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1].split("\r")[-1]
    assert last.startswith("shapegrasp compare: interrupted: ")
    assert re.search(rf" finished work units? kept in {re.escape(str(tmp_path))}/units.pkl$", last)
    assert read_units(tmp_path)["sel"]


def test_the_sweep_child_gets_ctrl_c_when_pytest_ignores_it():
    # the reviewer's case: pytest run in the background of a script, SIGINT ignored
    probe = [
        sys.executable,
        "-c",
        "import signal; print(signal.getsignal(signal.SIGINT) is signal.default_int_handler)",
    ]
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        ignored = subprocess.run(probe, capture_output=True, text=True, timeout=60).stdout
        restored = subprocess.run(
            probe, capture_output=True, text=True, timeout=60, preexec_fn=_default_sigint
        ).stdout
    finally:
        signal.signal(signal.SIGINT, before)
    assert ignored == "False\n"  # what the sweep's child inherited: no KeyboardInterrupt
    assert restored == "True\n"  # Ctrl-C raises KeyboardInterrupt there


def test_a_closed_pipe_ends_quietly():
    argv = [sys.executable, "-m", "experiments.cli", "hand", "--step", "0.01"]
    child = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = child.stdout.readline()
    child.stdout.close()  # as `| head -1` does
    err = child.stderr.read().decode()
    child.stderr.close()
    assert child.wait(timeout=60) == EXIT_BROKEN_PIPE
    assert first.startswith(b"BH8-262") and err == ""


@pytest.mark.parametrize("which", ["planner", "convex", "sim", "all"])
def test_real_with_another_bench_is_an_error(which, tmp_path, capsys):
    assert main(["bench", which, "--real", str(tmp_path)]) == EXIT_ERROR
    captured = capsys.readouterr()
    assert captured.out == ""  # no bench ran
    assert captured.err == (
        f"shapegrasp bench: --real DIR is for 'bench vision' only, received 'bench {which}'\n"
    )


def test_real_without_a_bench_runs_the_vision_bench(tmp_path, capsys):
    folder = grabcut_folder(tmp_path, {"a": {}})
    assert main(["bench", "--real", str(folder)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("== bench vision ==") and "== bench planner" not in out


def test_the_help_says_so():
    text = " ".join(
        build_parser()._subparsers._group_actions[0].choices["bench"].format_help().split()
    )
    assert "planner (the default), or vision when --real is given" in text
    assert "only with 'vision', which is then the default; any other bench is an error" in text
    assert f"{EXIT_INTERRUPTED} interrupted" in text and f"{EXIT_BROKEN_PIPE} output pipe" in text


def test_an_interrupted_demo_loop_names_the_figures_kept(tmp_path, monkeypatch, capsys):
    from experiments import control

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(control, "run_control", interrupted)
    assert main(["demo", "--control", "--out", str(tmp_path)]) == EXIT_INTERRUPTED
    captured = capsys.readouterr()
    written = re.findall(r"^wrote (.*)$", captured.out, re.M)
    assert len(written) == 5 and all(os.path.exists(p) for p in written)
    assert captured.err.splitlines()[-1] == (
        f"shapegrasp demo: interrupted: kept {', '.join(written)}; the closed loop was "
        "interrupted before writing its outputs"
    )


@pytest.mark.parametrize(
    ("argv", "where"),
    [(["hand", "extra"], "shapegrasp hand"), (["--bogus"], "shapegrasp")],
)
def test_an_unknown_argument_points_to_its_commands_help(argv, where, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == EXIT_ERROR
    assert capsys.readouterr().err == (
        f"{where}: error: unrecognized arguments: {argv[-1]} (see {where} --help)\n"
    )
