"""The `stillpoint` command: subcommands and the one top-level error handler."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from stillpoint import __version__
from stillpoint.cli import (
    bag,
    bench,
    compare,
    config,
    dataset,
    doctor,
    eval,
    masks,
    model,
    place,
    report,
    residuals,
    run,
    sim,
    timing,
    view,
)
from stillpoint.errors import StillpointError

EXIT_FAILURE = 1
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report it
DEBUG_FLAG = "--debug"  # accepted anywhere on the command line
SUBCOMMANDS = (
    doctor,
    run,
    sim,
    bag,
    eval,
    compare,
    bench,
    model,
    masks,
    place,
    config,
    dataset,
    timing,
    residuals,
    view,
    report,
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stillpoint",
        description="Stillpoint tools: check the installation, run SLAM, and (as they land) simulate, "
        "convert bags and evaluate trajectories.",
    )
    parser.add_argument("--version", action="version", version=f"stillpoint {__version__}")
    parser.add_argument(
        DEBUG_FLAG,
        action="store_true",
        help="show the Python traceback of an unexpected error (anywhere on the line)",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in SUBCOMMANDS:
        module.add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Runs one subcommand. Errors the user can fix print one message (exit 1); an unexpected
    exception prints one line too, with a pointer to --debug for its traceback."""
    words = list(sys.argv[1:] if argv is None else argv)
    debug = DEBUG_FLAG in words
    words = [word for word in words if word != DEBUG_FLAG]
    parser = build_parser()
    args, extra = parser.parse_known_args(words)
    if extra and not getattr(args, "accepts_extra", False):
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return int(args.handler(args, extra) or 0)
    except StillpointError as error:
        print(f"stillpoint {args.command}: error: {error}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print(f"stillpoint {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as error:
        if debug:
            raise
        print(
            f"stillpoint {args.command}: internal error: {type(error).__name__}: {error}\n"
            f"(this is a bug; run the same command with {DEBUG_FLAG} for the traceback)",
            file=sys.stderr,
        )
        return EXIT_FAILURE


def entry_point() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
