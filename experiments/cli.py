"""The ``shapegrasp`` command line.

Exit status: 0 on success, :data:`EXIT_NO_GRASP` (1) when the planner finds no grasp,
:data:`EXIT_ERROR` (2) for an error (bad option or input, unreadable or unwritable file),
always with a one-line message on stderr and no traceback. A command that writes files
prints its results first, then writes each file ("wrote PATH" per file written); a file
that cannot be written is named on one line on stderr, the others are still written, and
the command exits with :data:`EXIT_ERROR` at the end. Interrupted (Ctrl-C), a command
says so on one line, with what it kept, and exits with :data:`EXIT_INTERRUPTED` (130);
when the reader of its output goes away (``shapegrasp ... | head``) it goes on quietly
and exits with :data:`EXIT_BROKEN_PIPE` (141, as a shell reports a command ended by
SIGPIPE): a command that writes files (demo, plan, sim, control, compare) still writes
them all (and exits with :data:`EXIT_ERROR` when one cannot be written, named on
stderr), the others (bench, hand) stop at once.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from experiments.bounds import MAX_SAMPLES, MAX_SEED
from hand import BarrettHand

__all__ = [
    "BENCHES",
    "EXIT_BROKEN_PIPE",
    "EXIT_ERROR",
    "EXIT_INTERRUPTED",
    "EXIT_NO_GRASP",
    "METHODS",
    "build_parser",
    "main",
    "print_result",
]


BENCHES = ("planner", "convex", "vision", "sim", "control", "robustness")
EXIT_NO_GRASP = 1
EXIT_ERROR = 2
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141
_EPILOG = (
    f"exit status: 0 success, {EXIT_NO_GRASP} no grasp found (control: or the loop did not "
    f"reduce the error, or lost the grasp), {EXIT_ERROR} error (bad option or input, no "
    f"command, unreadable or unwritable file), {EXIT_INTERRUPTED} interrupted (Ctrl-C: one "
    f"line says what was kept), {EXIT_BROKEN_PIPE} output pipe closed (e.g. by head; no "
    "message; the files asked for are still written); errors are one line on stderr. "
    "Results are "
    "printed before any file is written; a file that cannot be written is named on "
    f"stderr, the others are still written, and the exit status is then {EXIT_ERROR}. A "
    "value that starts with '-' is written with '=': --object-seed=-5,240"
)
# planner.control's names, spelled out so that the parser does not import the planner
# (start-up time; tests/experiments/test_control_outputs.py checks they agree)
CONTROLLERS = ("diminishing-rigidity", "adaptive")
CORRESPONDENCES = ("closest", "polar")
METHODS = ("heuristic", "exhaustive", "convex")


def _pixel(text: str) -> tuple[float, float]:
    """Parse ``X,Y`` into a pixel pair (argparse type)."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in pixels, received {text!r}") from None
    return (x, y)


def _fov(text: str) -> tuple[float, float]:
    """Parse ``H,V`` into the camera's horizontal and vertical fields of view, degrees,
    each in (0, 180) (argparse type)."""
    try:
        h, v = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected H,V in degrees, received {text!r}") from None
    if not (0.0 < h < 180.0 and 0.0 < v < 180.0):
        raise argparse.ArgumentTypeError(
            f"fields of view must lie in (0, 180) deg, received {text!r}"
        )
    return (h, v)


def _bounded(kind: type, low: float, high: float):
    """An argparse type: a ``kind`` number in ``[low, high]`` (argparse names the option)."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected {'an integer' if kind is int else 'a number'}, received {text!r}"
            ) from None
        if not (low <= value <= high):  # also refuses NaN
            raise argparse.ArgumentTypeError(f"must be in [{low}, {high}], received {text}")
        return value

    return parse


_SEED = _bounded(int, 0, MAX_SEED)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (and exit with EXIT_ERROR)."""

    def error(self, message: str):  # noqa: D102 - argparse's hook
        if message.endswith("expected one argument"):  # e.g. --object-seed -5,240
            option = message.removeprefix("argument ").split(":")[0].split("/")[-1]
            message += f" (a value that starts with '-' is written {option}=VALUE)"
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _writable_folder(path: str | Path) -> Path:
    """Create the output folder now (before any work) or fail with a one-line error."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise NotADirectoryError(f"--out {out} exists and is not a folder") from None
    except OSError as exc:
        raise OSError(f"--out {out} cannot be created: {exc.strerror or exc}") from None
    probe = out / ".shapegrasp-write-test"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise PermissionError(f"--out {out} is not writable: {exc.strerror or exc}") from None
    return out


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = _Parser(
        prog="shapegrasp",
        epilog=_EPILOG,
        description=(
            "Grasp selection for in-hand shape control of non-rigid objects with a "
            "three-finger Barrett BH8-262 hand."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    demo = sub.add_parser(
        "demo", help="render the built-in scene, find the task by vision, plan, write figures"
    )
    demo.add_argument("--out", default="shapegrasp-out", help="folder for the figures")
    demo.add_argument("--method", default="heuristic", choices=METHODS)
    demo.add_argument("--seed", type=_SEED, default=0, help="seed of the rendered scene")
    demo.add_argument(
        "--control",
        action="store_true",
        help="end with the closed shape-control loop on the simulated workcell (into OUT/control)",
    )
    plan = sub.add_parser("plan", help="plan a grasp from an RGB-D frame on disk")
    plan.add_argument("--rgb", required=True, help="colour image (PNG or JPG)")
    plan.add_argument("--depth", required=True, help="depth: 16-bit PNG in mm, or .npy")
    plan.add_argument(
        "--object-seed",
        required=True,
        type=_pixel,
        help="X,Y pixel on the object (a negative X is written --object-seed=-X,Y)",
    )
    plan.add_argument(
        "--target-seed",
        required=True,
        type=_pixel,
        help="X,Y pixel in the target (a negative X is written --target-seed=-X,Y)",
    )
    plan.add_argument(
        "--palm-centre",
        type=_pixel,
        default=None,
        help="X,Y pixel of the palm centre (default: the object's centroid)",
    )
    plan.add_argument(
        "--fov",
        type=_fov,
        default=None,
        metavar="H,V",
        help="the camera's horizontal and vertical fields of view, degrees (default: the "
        "Kinect's 62,48.6 for a 4:3 image, 48.6,62 for a 3:4 one; needed for other sizes)",
    )
    plan.add_argument("--method", default="heuristic", choices=METHODS)
    plan.add_argument(
        "--region-model",
        default="gaussian",
        choices=("gaussian", "mixture"),
        help="contour detection: the paper's single Gaussian per region (default), or "
        "colour-and-texture mixtures with the depth map for the object (a sponge of the "
        "palm's colour, a two-coloured sponge)",
    )
    plan.add_argument("--out", default=None, help="folder for the figures (none if omitted)")
    bench = sub.add_parser("bench", help="benchmarks: ratios against baselines in one process")
    bench.add_argument(
        "which",
        nargs="?",
        default=None,
        choices=(*BENCHES, "all"),
        help="the bench to run: planner (the default), or vision when --real is given",
    )
    bench.add_argument("--quick", action="store_true", help="fewer repeats and a smaller suite")
    bench.add_argument(
        "--real",
        metavar="DIR",
        default=None,
        help="bench vision on real photographs (only with 'vision', which is then the default; "
        "any other bench is an error): a GrabCut-style folder (images/ + masks/, or the "
        "original set's data_GT/ + boundary_GT/) or a "
        "DAVIS-style folder of sequences (NNNNN.jpg + NNNNN.png side by side, or a DAVIS "
        "release's JPEGImages/480p + Annotations/480p)",
    )
    sim = sub.add_parser(
        "sim", help="squeeze the demo sponge on the simulated workcell and draw it with its forces"
    )
    sim.add_argument("--out", default="shapegrasp-out", help="folder for the figure")
    sim.add_argument(
        "--travel",
        type=_bounded(float, 0.1, BarrettHand.stroke),
        default=12.0,
        help=f"finger travel, mm (up to the fingers' stroke, {BarrettHand.stroke:g} mm)",
    )
    control = sub.add_parser(
        "control",
        help="the whole system on the simulated workcell: frame, vision, task, grasp, closed loop",
    )
    control.add_argument(
        "--task",
        default="demo",
        help="demo, or a canonical task (sponge-heart, round-heart, "
        "cross-ellipse, square-squeeze, sponge-diamond)",
    )
    control.add_argument("--method", default="heuristic", choices=METHODS)
    control.add_argument("--controller", default="diminishing-rigidity", choices=CONTROLLERS)
    control.add_argument(
        "--steps",
        type=_bounded(int, 1, 1000),
        default=40,
        help="budget of the loop's model steps; a loop that ends above its best error then "
        "returns to the travels of its best observation in extra moves (not with "
        "--push-only): a progress bar's total grows by those beyond the budget, and the summary "
        "says how many moves were model steps and how many were return moves",
    )
    control.add_argument(
        "--correspondence",
        default="closest",
        choices=CORRESPONDENCES,
        help="desired displacement: closest points both ways (Gauss-Newton on the squared "
        "closest-point distances, a surrogate of the contour error) or the target's crossing "
        "of each feature's polar ray",
    )
    control.add_argument(
        "--push-only",
        action="store_true",
        help="no finger ever moves back (and a stalled loop does not return to its best travels)",
    )
    control.add_argument("--out", default="shapegrasp-out/control", help="folder for the outputs")
    control.add_argument("--seed", type=_SEED, default=0, help="seed of the rendered frames")
    compare = sub.add_parser(
        "compare", help="planner comparison scored by the closed loop on the simulated workcell"
    )
    compare.add_argument("--suite", default="default", choices=("default", "quick"))
    compare.add_argument(
        "--methods",
        default="heuristic,convex,exhaustive,random,best-sampled",
        help="comma-separated methods",
    )
    compare.add_argument("--scenarios", default=None, help="comma-separated subset of the suite")
    compare.add_argument("--controller", default="adaptive", choices=CONTROLLERS)
    compare.add_argument(
        "--workers", type=_bounded(int, 1, 256), default=1, help="processes or Dask workers"
    )
    compare.add_argument("--executor", default="local", choices=("local", "dask"))
    compare.add_argument(
        "--scheduler", default=None, help="Dask scheduler ADDRESS (default: an in-process cluster)"
    )
    compare.add_argument(
        "--samples", type=_bounded(int, 1, MAX_SAMPLES), default=None, help="grasps of best-sampled"
    )
    compare.add_argument("--seed", type=_SEED, default=0)
    compare.add_argument("--out", default="shapegrasp-out/compare", help="folder for the outputs")
    hand = sub.add_parser(
        "hand",
        help="print the Barrett hand geometry: y(phi) over the spread",
        description="The offset y(phi) of the convergence point over the hand's whole "
        "spread range, 0 to 180 deg (eq. (2)): negative below 90 deg (the convergence point "
        "on the far side of the palm centre from F3), -inf and +inf at 0 and 180 deg (parallel "
        "finger paths). The planners keep phi >= 90 deg only (vector closure).",
    )
    hand.add_argument(
        "--step",
        type=_bounded(float, 0.01, 90.0),
        default=15.0,
        help="spread step in degrees (0.01 to 90); the rows are labelled to the step's precision",
    )
    for command in sub.choices.values():
        command.epilog = _EPILOG
    return parser


def print_result(result, out=print) -> None:
    """Print a planning result: the grasp, the funnel and the timings."""
    g = result.best
    if g is None:
        out(f"no grasp: {result.reason}")
    else:
        out(
            f"best grasp ({result.method}): theta_c = {np.degrees(g.theta_c):.1f} deg, "
            f"phi = {np.degrees(g.phi):.1f} deg, y(phi) = "
            f"{np.linalg.norm(g.convergence - result.details.prepared.centre):.1f} mm"
        )
        for f, name in enumerate(("F1", "F2", "F3")):
            x, y = g.contacts[f]
            out(
                f"  {name}: contact ({x:7.2f}, {y:7.2f}) mm, "
                f"beta = {np.degrees(g.beta[f]):5.1f} deg"
            )
        out(f"  total distance {g.distance:.2f} mm, curvature {g.curvature:.2f} mm")
    out("funnel: " + ", ".join(f"{k} {v}" for k, v in result.funnel.items()))
    out(
        "timings: "
        + ", ".join(f"{k} {v * 1e3:.2f} ms" for k, v in result.timings.items())
        + f" (total {result.total_time * 1e3:.2f} ms)"
    )


Writer = tuple[Path, Callable[[Path], object]]
"""A file to write and the function that writes it, given the path."""


def _cannot(exc: BaseException) -> str:
    """Why a write failed, in words (an OSError's ``strerror`` without its path)."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return _one_line(exc)


def _write_each(command: str, writers: Sequence[Writer], written: list[str] | None = None) -> bool:
    """Write every file of ``writers``, each on its own: one failure does not stop the rest.

    Prints ``wrote PATH`` on stdout for each file written and, for a file that cannot be
    written, one line on stderr naming it. A figure left open by a failed write is closed.

    Parameters
    ----------
    command : str
        The subcommand, for the error lines.
    writers : sequence of (Path, callable)
        Each file and the function that writes it (called with the path).
    written : list of str, optional
        Receives the path of each file written.

    Returns
    -------
    bool
        True when every file was written.
    """
    ok = True
    written = [] if written is None else written
    for path, write in writers:
        before = _open_figures()
        try:
            write(path)
        except KeyboardInterrupt:
            _close_figures_since(before)
            kept = ", ".join(written) if written else "no file of them"
            raise KeyboardInterrupt(f"kept {kept}; {path} and the rest not written") from None
        except BrokenPipeError:
            raise
        except (OSError, ValueError) as exc:
            ok = False
            sys.stdout.flush()  # the lines of the files written so far come first
            print(f"shapegrasp {command}: cannot write {path}: {_cannot(exc)}", file=sys.stderr)
            _close_figures_since(before)
        else:
            written.append(str(path))
            print(f"wrote {path}")
    return ok


def _open_figures() -> set[int]:
    """Numbers of the open matplotlib figures (none when pyplot was never imported)."""
    plt = sys.modules.get("matplotlib.pyplot")
    return set() if plt is None else set(plt.get_fignums())


def _close_figures_since(before: set[int]) -> None:
    """Close the figures opened since ``before`` (a failed savefig leaves its figure open)."""
    plt = sys.modules.get("matplotlib.pyplot")
    for number in () if plt is None else set(plt.get_fignums()) - before:
        plt.close(number)


def _figure_writers(result, task, details, frame, out: Path) -> list[Writer]:
    """The Fig. 5, 6, 7 and 12 pictures of a run, to be written into ``out``."""
    from experiments import figures, vision_figures

    writers: list[Writer] = []
    if frame is not None and details is not None:
        writers.append(
            (
                out / "fig5a_logpolar.png",
                lambda p: vision_figures.plot_logpolar(frame.rgb, frame.object_seed, p),
            )
        )
    writers.append((out / "fig5b_task.png", lambda p: vision_figures.plot_aligned_task(task, p)))
    if result.method == "heuristic":
        writers.append((out / "fig6_distance.png", lambda p: figures.plot_distance_map(result, p)))
        writers.append((out / "fig7_regions.png", lambda p: figures.plot_regions(result, p)))
    writers.append((out / "fig12_grasp.png", lambda p: figures.plot_grasp(result, p)))
    return writers


def _report_task(task, details) -> None:
    """Print the task line: both contours' extents and depths, the target's turn and scale.

    The target is measured at its own depth, so each of its pixels stands for
    ``gamma(z_target) / gamma(z_object) = 1 / details.scale`` times the millimetres of
    one of the object's pixels (:meth:`vision.camera.KinectCamera.scale_factor`): that
    factor is printed, as the target's mm per pixel relative to the object's.
    """
    ow, oh = np.ptp(task.initial, axis=0)
    tw, th = np.ptp(task.target, axis=0)
    print(
        f"task from vision: object {ow:.1f} x {oh:.1f} mm ({len(task.initial)} points) at "
        f"{details.object_depth:.0f} mm, target {tw:.1f} x {th:.1f} mm ({len(task.target)} "
        f"points) at {details.target_depth:.0f} mm; target turned by "
        f"{np.degrees(details.rotation):.1f} deg and measured at {1.0 / details.scale:.3f} "
        "times the object's mm per pixel (its depth over the object's)"
    )


def _cmd_demo(args: argparse.Namespace) -> int:
    from experiments.scenarios import demo_frame
    from planner import plan
    from vision import define_task

    out = _writable_folder(args.out)
    frame = demo_frame(seed=args.seed)
    print(
        "built-in scene: a 100 x 70 mm red sponge on the palm at 600 mm and a heart "
        "printed on a card at 750 mm, turned by 30 deg (rendered RGB-D frame, 640 x 480)"
    )
    task, details = define_task(frame, return_details=True)
    _report_task(task, details)
    result = plan(task, method=args.method)
    print_result(result)
    kept: list[str] = []
    written = _write_each("demo", _figure_writers(result, task, details, frame, out), kept)
    if result.best is None:
        status = EXIT_NO_GRASP
    elif args.control:
        try:
            status = _control(
                "demo", "demo", method=args.method, out=out / "control", seed=args.seed
            )
        except KeyboardInterrupt as exc:  # say that the figures are there
            loop = f"writing its outputs: {exc}" if str(exc) else "before writing its outputs"
            files = ", ".join(kept) if kept else "no figure"
            raise KeyboardInterrupt(
                f"kept {files}; the closed loop was interrupted {loop}"
            ) from None
    else:
        status = 0
    return status if written else EXIT_ERROR


def _cmd_plan(args: argparse.Namespace) -> int:
    from planner import plan
    from vision import define_task, load_frame

    out = None if args.out is None else _writable_folder(args.out)
    camera = None
    if args.fov is not None:  # the image's own size, with the fields of view given
        from vision import KinectCamera, read_rgb

        h, w = read_rgb(args.rgb, orient=False).shape[:2]  # as load_frame reads it
        camera = KinectCamera(w, h, fov_horizontal=args.fov[0], fov_vertical=args.fov[1])
    frame = load_frame(args.rgb, args.depth, camera=camera, palm_centre_px=args.palm_centre)
    task, details = define_task(
        frame,
        args.object_seed,
        args.target_seed,
        palm_centre_px=args.palm_centre,
        region_model=args.region_model,
        return_details=True,
    )
    _report_task(task, details)
    result = plan(task, method=args.method)
    print_result(result)
    if out is not None:
        frame = replace(frame, object_seed=args.object_seed)
        if not _write_each("plan", _figure_writers(result, task, details, frame, out)):
            return EXIT_ERROR
    return 0 if result.best is not None else EXIT_NO_GRASP


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.real is not None and args.which not in (None, "vision"):
        raise ValueError(f"--real DIR is for 'bench vision' only, received 'bench {args.which}'")
    if args.real is not None:  # before any header is printed
        from experiments.bench_vision_real import check_real_folder

        check_real_folder(args.real)
    chosen = args.which or ("vision" if args.real is not None else "planner")
    which = BENCHES if chosen == "all" else (chosen,)
    for name in which:
        print(f"== bench {name} ==")
        if name == "planner":
            from experiments import bench_planner

            if args.quick:
                bench_planner.run(repeats=11, exhaustive_repeats=1, suite_step=12)
            else:
                bench_planner.run()
        elif name == "convex":
            from experiments import bench_convex, bench_planner

            n = 200 if args.quick else 1000
            bench_convex.run_force_closure_bench(n=n)
            bench_convex.run_evaluation_bench(n=n)
            bench_planner.run_convex_comparison(repeats=3 if args.quick else 7)
        elif name == "vision" and args.real is not None:
            from experiments.bench_vision_real import run_real

            run_real(args.real)
        elif name == "vision":
            from experiments import bench_vision

            bench_vision.run(repeats=5 if args.quick else 20)
        elif name == "sim":
            from experiments import bench_sim

            bench_sim.run(quick=args.quick)
        elif name == "robustness":
            from experiments import bench_robustness

            bench_robustness.run(quick=args.quick)
        else:
            from experiments import bench_control

            bench_control.run(quick=args.quick)
    return 0


def _cmd_sim(args: argparse.Namespace) -> int:
    from experiments.sim import FIGURE_NAME, SimulationError, write_figure
    from experiments.sim.figure import demo_cell

    out = _writable_folder(args.out)
    try:
        cell = demo_cell(args.travel)
    except SimulationError as exc:  # a RuntimeError: one line, as every other error
        raise ValueError(
            f"the workcell found no equilibrium at {args.travel:g} mm: {exc}"
        ) from None
    for line in _sim_summary(cell, args.travel):
        print(line)
    figure = (out / FIGURE_NAME, lambda p: write_figure(p.parent, travel=args.travel, cell=cell))
    return 0 if _write_each("sim", [figure]) else EXIT_ERROR


def _sim_summary(cell, travel: float) -> list[str]:
    """The results of ``shapegrasp sim``: what was squeezed, the contour error, the forces.

    Parameters
    ----------
    cell : experiments.sim.Workcell
        The demo's workcell after its fingers moved (``experiments.sim.figure.demo_cell``).
    travel : float
        Travel of every finger, mm.

    Returns
    -------
    list of str
        The lines to print: the task, grasp and mesh; the contour error to the target at
        rest and squeezed; each fingertip's normal and tangential force and contact
        state; the mesh's health, and a line when the grasp is lost or the state is
        less accurate than documented.
    """
    from experiments.sim import contour_error, error_reduction

    s, g = cell.state, cell.grasp
    rest = contour_error(cell.mesh.nodes[cell.mesh.boundary], cell.task.target)
    squeezed = contour_error(s.contour, cell.task.target)
    forces = ", ".join(
        f"{name} {s.normal_force[k]:.2f} N normal / {s.tangential_force[k]:+.2f} N "
        f"tangential ({s.status[k]})"
        for k, name in enumerate(("F1", "F2", "F3"))
    )
    lines = [
        f"simulated: the demo sponge (sponge-heart task, {s.nodes.shape[0]} nodes) squeezed "
        f"by {travel:g} mm of each finger of the heuristic grasp (theta_c = "
        f"{np.degrees(g.theta_c):.1f} deg, phi = {np.degrees(g.phi):.1f} deg)",
        f"contour error to the target: {rest:.2f} mm at rest, {squeezed:.2f} mm squeezed "
        f"(reduction {error_reduction(rest, squeezed):.2f}, the fraction of it removed)",
        f"forces on the sponge: {forces}",
        f"mesh: smallest element area ratio {s.min_area_ratio:.2f}, peak strain "
        f"{s.peak_strain:.2f}, deepest fingertip penetration {s.penetration:.3f} mm",
    ]
    if s.lost:
        lines.append(f"grasp lost: {s.reason}")
    if s.warning:
        lines.append(f"warning: {s.warning}")
    return lines


def _control(command: str, task: str, *, out: str | Path, steps: int = 40, **kw) -> int:
    """Run the closed loop on the workcell, print its summary, then write its outputs.

    Parameters
    ----------
    command : str
        The subcommand, for the error lines.
    task : str
        ``"demo"`` or a canonical scenario's name (checked before the loop starts).
    out : str or Path
        Output folder.
    steps : int
        Budget of model steps.
    **kw
        ``method``, ``controller``, ``seed`` and the control options of
        :func:`experiments.control.run_control`.

    Returns
    -------
    int
        0 when the true error went down and the grasp held to the end
        (:attr:`experiments.control.ControlRun.succeeded`),
        :data:`EXIT_NO_GRASP` when not, :data:`EXIT_ERROR` when an output was not written.
    """
    from experiments import control as ctl

    seed = kw.get("seed", 0)
    name, the_task = ctl.resolve_task(task, seed)  # an unknown name fails before any progress
    callback, close = ctl.reporter(steps)
    try:
        run = ctl.run_control(the_task, steps=steps, progress=callback, **kw)
    finally:
        close()
    run.name = name
    for text in ctl.summary(run, budget=steps):
        print(text)
    folder = Path(out)
    written = _write_each(
        command,
        [
            (folder / file_name, lambda p, write=write: write(run, p))
            for _, file_name, write in ctl.OUTPUTS
        ],
    )
    if not written:
        return EXIT_ERROR
    return 0 if run.succeeded else EXIT_NO_GRASP


def _cmd_control(args: argparse.Namespace) -> int:
    _writable_folder(args.out)
    return _control(
        "control",
        args.task,
        method=args.method,
        controller=args.controller,
        steps=args.steps,
        out=args.out,
        seed=args.seed,
        correspondence=args.correspondence,
        retract=not args.push_only,
    )


def _cmd_compare(args: argparse.Namespace) -> int:
    from experiments.compare import output_writers, run_compare, summary_table

    _writable_folder(args.out)
    result = run_compare(
        suite=args.suite,
        methods=[m.strip() for m in args.methods.split(",") if m.strip()],
        controller=args.controller,
        workers=args.workers,
        executor=args.executor,
        scheduler=args.scheduler,
        out=args.out,
        seed=args.seed,
        samples=args.samples,
        scenarios=args.scenarios.split(",") if args.scenarios else None,
        write=False,
    )
    for line in summary_table(result):
        print(line)
    writers = [(path, write) for _, path, write in output_writers(result, args.out)]
    return 0 if _write_each("compare", writers) else EXIT_ERROR


def _cmd_hand(args: argparse.Namespace) -> int:
    from hand import BarrettHand

    hand = BarrettHand()
    print(
        f"BH8-262: pivot offset {hand.pivot_offset:.1f} mm, finger width {hand.finger_width:.1f} mm"
    )
    print(" phi [deg]    y(phi) [mm]")
    low, high = np.degrees(hand.spread_min), np.degrees(hand.spread_max)
    degrees = _spread_rows(low, high, args.step)
    places = _label_places(args.step)
    offsets = hand.convergence_offset(
        np.clip(np.radians(degrees), hand.spread_min, hand.spread_max)
    )
    for deg, y in zip(degrees, offsets, strict=True):
        print(f"{deg:10.{places}f} {y:14.3f}")
    return 0


def _spread_rows(low: float, high: float, step: float) -> np.ndarray:
    """The spreads of the ``hand`` table: ``low``, ``low + step``, ... up to ``high``.

    Each row is ``low + k step`` (no accumulated rounding), and ``high`` is a row when
    it is a multiple of ``step`` from ``low`` (to 1e-9 of a step).

    Parameters
    ----------
    low, high : float
        Range, degrees, ``low <= high``.
    step : float
        Step, degrees, > 0.

    Returns
    -------
    ndarray, shape (K,)
        Spreads in degrees, none above ``high``.
    """
    count = int(np.floor((high - low) / step + 1e-9)) + 1
    return np.minimum(low + step * np.arange(count), high)


def _label_places(step: float, most: int = 6) -> int:
    """Decimal places that write every multiple of ``step`` apart from its neighbours.

    The fewest places (at least 1, at most ``most``) in which ``step`` is written exactly
    to 1e-9: 1 for 15, 2 for 0.01 or 0.25, 3 for 0.015. With ``step >= 10**-most`` two
    rows never print alike.

    Parameters
    ----------
    step : float
        Step, > 0.
    most : int
        Most places.

    Returns
    -------
    int
    """
    for places in range(1, most):
        if abs(round(step, places) - step) <= 1e-9 * max(step, 1.0):
            return places
    return most


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``shapegrasp`` console script."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # the subcommand's usage error, pointing to its own --help
        _command_parser(parser, args.command).error(f"unrecognized arguments: {' '.join(extra)}")
    if args.command is None:  # the help on stdout, the error on stderr, as for a bad option
        parser.print_help()
        print(
            f"shapegrasp: error: no command given (one of {', '.join(_COMMANDS)})",
            file=sys.stderr,
        )
        return EXIT_ERROR
    stdout = sys.stdout
    guard = _KeepWriting(stdout) if args.command in _WRITES_FILES else None
    try:
        if guard is not None:
            sys.stdout = guard
        status = _COMMANDS[args.command](args)
        sys.stdout.flush()  # a closed pipe shows here, not as a message at exit
        if guard is not None and guard.gone:  # its files written; a failed one still says 2
            return EXIT_ERROR if status == EXIT_ERROR else EXIT_BROKEN_PIPE
        return status
    except BrokenPipeError:
        return _broken_pipe()
    except KeyboardInterrupt as exc:
        _flush_quietly()
        print(f"shapegrasp {args.command}: {_interrupted(exc)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (ValueError, OSError, MemoryError) as exc:  # PlannerError is a ValueError
        _flush_quietly()
        print(f"shapegrasp {args.command}: {_one_line(exc)}", file=sys.stderr)
        return EXIT_ERROR
    finally:
        sys.stdout = stdout


#: The commands that write files: when the reader of their output goes away, they go
#: on quietly and write them all, then exit with EXIT_BROKEN_PIPE (the others stop).
_WRITES_FILES = frozenset({"demo", "plan", "sim", "control", "compare"})


class _KeepWriting:
    """``sys.stdout`` of a command that writes files, for when its reader goes away.

    The first write or flush that finds the pipe closed points the process's stdout at
    :data:`os.devnull` (:func:`_broken_pipe`) and sets :attr:`gone`; that and every
    later line are dropped, and the command goes on to write its files.

    Parameters
    ----------
    stream : text stream
        The real ``sys.stdout``.
    """

    def __init__(self, stream) -> None:
        self.stream = stream
        self.gone = False

    def write(self, text: str) -> int:
        """Write ``text``, or drop it when the reader has gone; returns its length."""
        try:
            return self.stream.write(text)
        except BrokenPipeError:
            self._reader_gone()
            return len(text)

    def flush(self) -> None:
        """Flush, or drop what was pending when the reader has gone."""
        try:
            self.stream.flush()
        except BrokenPipeError:
            self._reader_gone()

    def _reader_gone(self) -> None:
        self.gone = True
        _broken_pipe()

    def __getattr__(self, name: str):
        return getattr(self.stream, name)


def _command_parser(parser: argparse.ArgumentParser, command: str | None):
    """The parser of ``command`` (the top-level one when None)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction) and command in action.choices:
            return action.choices[command]
    return parser


def _broken_pipe() -> int:
    """Stop quietly when stdout's reader has gone (the Python docs' "Note on SIGPIPE")."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())  # the interpreter's last flush then writes nowhere
    return EXIT_BROKEN_PIPE


def _flush_quietly() -> None:
    """Flush stdout before a line on stderr, ignoring a reader that has gone."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _broken_pipe()


def _interrupted(exc: KeyboardInterrupt) -> str:
    """``interrupted``, with what the command kept when the interruption says it."""
    kept = _one_line(exc) if str(exc) else ""
    return f"interrupted: {kept}" if kept else "interrupted"


_COMMANDS = {
    "demo": _cmd_demo,
    "plan": _cmd_plan,
    "bench": _cmd_bench,
    "hand": _cmd_hand,
    "sim": _cmd_sim,
    "control": _cmd_control,
    "compare": _cmd_compare,
}


def _one_line(exc: BaseException) -> str:
    """The exception's message on one line (its first line; the type if it has none)."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return lines[0] if lines else type(exc).__name__


if __name__ == "__main__":
    sys.exit(main())
