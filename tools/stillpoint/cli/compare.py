"""`stillpoint compare RUN... --baseline RUN`: ours against a baseline, and tracking times."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from stillpoint.core.compare import comparison_rows, load_run, timing_rows
from stillpoint.core.tables import format_table
from stillpoint.errors import StillpointError


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "compare",
        help="compare evaluated runs with a baseline (reduction %% and improvement %%)",
        description="Each RUN is a folder with metrics.json (from `stillpoint eval --out` or a bench run) "
        "and optionally run.json. Runs are matched to the baseline run of the same sequence. "
        "reduction % = (b - o) / b; improvement % = (b - o) / o (the reference dissertation's).",
    )
    parser.add_argument("runs", nargs="+", type=Path, help="run folders or metrics.json files")
    parser.add_argument(
        "--baseline",
        required=True,
        help="a run folder (its label is the baseline) or a label, e.g. orb-slam3",
    )
    parser.add_argument("--format", choices=("md", "csv", "json", "text"), default="text")
    parser.set_defaults(handler=lambda args, extra: compare_runs(args.runs, args.baseline, args.format))


def compare_runs(run_paths: list[Path], baseline: str, style: str = "text") -> int:
    paths = list(run_paths)
    baseline_path = Path(baseline)
    if baseline_path.exists():
        base = load_run(baseline_path)
        if base.path not in {load_run(p).path for p in paths}:
            paths.append(baseline_path)
        label = base.label
    else:
        label = baseline
    runs = [load_run(path) for path in paths]
    if len({(r.sequence, r.label) for r in runs}) != len(runs):
        raise StillpointError("two runs share a sequence and label; give each compared run its own --label")
    headers, rows = comparison_rows(runs, label)
    time_headers, time_rows = timing_rows(runs)
    if style == "json":
        print(
            json.dumps(
                {
                    "baseline": label,
                    "comparison": [dict(zip(headers, row)) for row in rows],
                    "timing": [dict(zip(time_headers, row)) for row in time_rows],
                },
                indent=2,
            )
        )
        return 0
    print(format_table(headers, rows, style), end="")
    if time_rows:
        print()
        print(format_table(time_headers, time_rows, style), end="")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint compare ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["compare", *(argv or [])])
