"""The ``shapegrasp`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

BENCHES = ("planner", "convex", "vision")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="shapegrasp",
        description=(
            "Grasp selection for in-hand shape control of non-rigid objects with a "
            "three-finger Barrett BH8-262 hand."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo = sub.add_parser("demo", help="plan a grasp on the built-in scene and write figures")
    demo.add_argument("--out", default="shapegrasp-out", help="folder for the figures")
    demo.add_argument(
        "--method", default="heuristic", choices=("heuristic", "exhaustive", "convex")
    )
    bench = sub.add_parser("bench", help="benchmarks: ratios against baselines in one process")
    bench.add_argument("which", nargs="?", default="planner", choices=(*BENCHES, "all"))
    bench.add_argument("--quick", action="store_true", help="fewer repeats and a smaller suite")
    hand = sub.add_parser("hand", help="print the Barrett hand geometry: y(phi) over the spread")
    hand.add_argument("--step", type=float, default=15.0, help="spread step in degrees")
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
            f"{np.linalg.norm(g.convergence - result.details['prepared'].centre):.1f} mm"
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


def _cmd_demo(args: argparse.Namespace) -> int:
    from experiments import figures
    from experiments.scenarios import canonical_tasks
    from planner import plan

    task = canonical_tasks()["sponge-heart"]
    print("built-in task: a 100 x 70 mm sponge toward a heart (contours in mm, palm frame)")
    result = plan(task, method=args.method)
    print_result(result)
    out = Path(args.out)
    written = [
        figures.plot_distance_map(result, out / "fig6_distance.png")
        if args.method == "heuristic"
        else None,
        figures.plot_regions(result, out / "fig7_regions.png")
        if args.method == "heuristic"
        else None,
        figures.plot_grasp(result, out / "fig12_grasp.png"),
    ]
    for path in written:
        if path is not None:
            print(f"wrote {path}")
    return 0 if result.best is not None else 1


def _cmd_bench(args: argparse.Namespace) -> int:
    which = BENCHES if args.which == "all" else (args.which,)
    for name in which:
        print(f"== bench {name} ==")
        if name == "planner":
            from experiments import bench_planner

            if args.quick:
                bench_planner.run(repeats=5, exhaustive_repeats=1, suite_step=12)
            else:
                bench_planner.run()
        elif name == "convex":
            from experiments import bench_convex, bench_planner

            n = 200 if args.quick else 1000
            bench_convex.run_force_closure_bench(n=n)
            bench_convex.run_evaluation_bench(n=n)
            bench_planner.run_convex_comparison(repeats=3 if args.quick else 7)
        else:
            from experiments import bench_vision

            bench_vision.run(quick=args.quick)
    return 0


def _cmd_hand(args: argparse.Namespace) -> int:
    from hand import BarrettHand

    if not args.step > 0:
        raise SystemExit("shapegrasp hand: --step must be positive degrees")
    hand = BarrettHand()
    print(
        f"BH8-262: pivot offset {hand.pivot_offset:.1f} mm, finger width {hand.finger_width:.1f} mm"
    )
    print(" phi [deg]    y(phi) [mm]")
    for deg in np.arange(90.0, 180.0, args.step):
        print(f"{deg:10.1f} {hand.convergence_offset(np.radians(deg)):14.3f}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``shapegrasp`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    handlers = {"demo": _cmd_demo, "bench": _cmd_bench, "hand": _cmd_hand}
    try:
        return handlers[args.command](args)
    except ValueError as exc:
        print(f"shapegrasp {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
