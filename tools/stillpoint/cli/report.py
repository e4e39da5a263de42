"""`stillpoint report DIR... --out report.html`: one self-contained HTML report of eval, run and
bench folders (tools/stillpoint/view/report.py lists what it shows)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from stillpoint.view.browser import screenshot
from stillpoint.view.report import write_report


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "report",
        help="one self-contained HTML report (tables, interactive plots) of eval, run and bench folders",
        description="Writes one HTML file that opens without a network (plotly.js embedded): for "
        "`stillpoint eval --out` folders the APE/RPE tables, coverage, trajectory and APE plots, and "
        "the comparison of several (reduction % and improvement % against a baseline label); for "
        "SLAM run folders the per-stage timing, masking statistics, configuration and commit; for "
        "`stillpoint bench --out` folders the matrix with its spread. `stillpoint bench` writes one "
        "next to its report.md.",
    )
    parser.add_argument("folders", nargs="+", type=Path, help="eval, SLAM run or bench output folders")
    parser.add_argument("--out", type=Path, required=True, help="the HTML file to write")
    parser.add_argument("--baseline", help="label of the baseline runs (default: the first eval folder's)")
    parser.add_argument(
        "--screenshot",
        type=Path,
        metavar="FILE.png",
        help="also render the report in headless Chromium to this PNG",
    )
    parser.set_defaults(
        handler=lambda args, extra: report(args.folders, args.out, args.baseline, args.screenshot)
    )


def report(folders: list[Path], out: Path, baseline: str | None, shot: Path | None = None) -> int:
    written = write_report(folders, out, baseline)
    print(f"report: {written}")
    if shot is not None:
        print(f"screenshot: {screenshot(written, shot)}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint report ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["report", *(argv or [])])
