"""`stillpoint timing RUN... [--windows N]`: per-frame times of runs (run.json), whole or per window."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from stillpoint.core.compare import stage_times
from stillpoint.core.tables import format_table
from stillpoint.errors import StillpointError
from stillpoint.io.json_files import load_json
from stillpoint.runner.bench import TIMING_PERCENTILES as PERCENTILES


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "timing",
        help="per-frame times of SLAM runs: median, p90, p99 of each stage, whole or per window",
        description="Reads RUN/run.json (stillpoint-slam --out RUN) and prints, per stage of "
        "frames[].times_ms (extract, track and its steps, lock_wait, total, ...), the median, p90 and "
        "p99 over the run's frames, or over consecutive windows of N frames (does the time grow as the "
        "map grows?).",
    )
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (with run.json)")
    parser.add_argument("--windows", type=int, help="frames per window (default: the whole run)")
    parser.add_argument("--stages", nargs="+", help="only these stages (default: all)")
    parser.add_argument("--format", choices=("md", "csv", "text"), default="text")
    parser.set_defaults(handler=lambda args, extra: show(args.runs, args.windows, args.stages, args.format))


def _run(folder: Path) -> dict:
    path = folder / "run.json" if folder.is_dir() else folder
    if not path.is_file():
        raise StillpointError(f"{folder}: no run.json (a stillpoint-slam --out folder is expected)")
    return load_json(path, "run.json")


def timing_table(runs: list[Path], window: int | None, stages: list[str] | None) -> list[list]:
    if window is not None and window < 1:
        raise StillpointError(f"--windows must be >= 1, got {window}")
    rows = []
    for folder in runs:
        times = stage_times(_run(folder))
        unknown = sorted(set(stages or []) - set(times))
        if unknown:
            raise StillpointError(f"{folder}: no stage {', '.join(unknown)}; the run has {', '.join(times)}")
        count = len(times["total"])
        size = window or count
        for start in range(0, count, size):
            for stage in stages or list(times):
                values = times[stage][start : start + size]
                stats = [float(np.percentile(values, q)) for q in PERCENTILES.values()]
                rows.append([str(folder), f"{start}-{start + len(values) - 1}", stage, *stats])
    return rows


def show(runs: list[Path], window: int | None, stages: list[str] | None, style: str = "text") -> int:
    rows = timing_table(runs, window, stages)
    headers = ["run", "frames", "stage", *(f"{name} ms" for name in PERCENTILES)]
    print(format_table(headers, rows, style, digits=4), end="")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint timing ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["timing", *(argv or [])])
