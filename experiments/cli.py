"""The ``shapegrasp`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand that exists."""
    parser = argparse.ArgumentParser(
        prog="shapegrasp",
        description=(
            "Grasp selection for in-hand shape control of non-rigid objects with a "
            "three-finger Barrett BH8-262 hand."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    hand = sub.add_parser(
        "hand", help="print the Barrett hand geometry: y(phi) over the spread range"
    )
    hand.add_argument(
        "--step", type=float, default=15.0, help="spread step in degrees (default 15)"
    )
    return parser


def _cmd_hand(args: argparse.Namespace) -> int:
    import numpy as np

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
    handlers = {"hand": _cmd_hand}
    return handlers[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
