"""The `stillpoint` command: subcommands and the one top-level error handler."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from stillpoint import __version__
from stillpoint.cli import bag, bench, compare, doctor, eval, masks, model, run, sim
from stillpoint.errors import StillpointError

EXIT_FAILURE = 1
SUBCOMMANDS = (doctor, run, sim, bag, eval, compare, bench, model, masks)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stillpoint",
        description="Stillpoint tools: check the installation, run SLAM, and (as they land) simulate, "
        "convert bags and evaluate trajectories.",
    )
    parser.add_argument("--version", action="version", version=f"stillpoint {__version__}")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in SUBCOMMANDS:
        module.add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra and not getattr(args, "accepts_extra", False):
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return int(args.handler(args, extra) or 0)
    except StillpointError as error:
        print(f"stillpoint {args.command}: error: {error}", file=sys.stderr)
        return EXIT_FAILURE


def entry_point() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
