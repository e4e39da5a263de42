"""`stillpoint run ARGS...`: forwards every argument to the stillpoint-slam binary."""

from __future__ import annotations

import argparse
import subprocess
from collections.abc import Sequence

from stillpoint.paths import slam_binary


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "run",
        help="run stillpoint-slam (all arguments are passed on)",
        description="Runs build/bin/stillpoint-slam with the given arguments, e.g. "
        "`stillpoint run --config configs/tum_fr1.yaml --dataset DIR --dry-run`.",
        add_help=False,
    )
    parser.set_defaults(handler=lambda args, extra: main(extra), accepts_extra=True)


def main(arguments: Sequence[str]) -> int:
    """Runs the binary and returns its exit code."""
    return subprocess.call([str(slam_binary()), *arguments])
