"""`stillpoint place score RETRIEVAL.json`: place-retrieval quality against ground truth."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from stillpoint.core.retrieval import read_camera, score_retrieval
from stillpoint.errors import StillpointError
from stillpoint.io.json_files import load_json


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "place",
        help="score place retrieval (stillpoint-vocab retrieval) against ground truth",
        description="Reads what `stillpoint-vocab retrieval` wrote (each query's best database frame) and "
        "checks each answer against the sequences' ground truth: right when the two frames see the "
        "same place (enough of the query's depth pixels inside the other frame's image).",
    )
    sub = parser.add_subparsers(dest="place_command", required=True, metavar="ACTION")
    scoring = sub.add_parser("score", help="top-1 precision and recall of a retrieval report")
    scoring.add_argument("report", type=Path, help="JSON written by stillpoint-vocab retrieval --out")
    scoring.add_argument(
        "--config", type=Path, help="camera config (default: the query dataset's camera.yaml)"
    )
    scoring.add_argument(
        "--min-overlap", type=float, default=0.5, help="share of the view two frames must share (0.5)"
    )
    scoring.add_argument("--json", action="store_true", help="print the result as JSON")
    scoring.set_defaults(
        handler=lambda args, extra: score(args.report, args.config, args.min_overlap, args.json)
    )


def score(
    report_path: Path, config: Path | None = None, min_overlap: float = 0.5, as_json: bool = False
) -> int:
    report = load_json(report_path, "retrieval report")
    if report.get("format") != "stillpoint-retrieval":
        raise StillpointError(f"{report_path}: not a retrieval report (stillpoint-vocab retrieval --out)")
    if not 0.0 < min_overlap <= 1.0:
        raise StillpointError(f"--min-overlap must be in (0, 1], got {min_overlap}")
    queries, database = Path(report["query_dataset"]), Path(report["database_dataset"])
    camera = read_camera(config or queries / "camera.yaml")
    result = score_retrieval(report, queries, database, camera, min_overlap)
    result["words"] = report.get("words")
    if as_json:
        print(json.dumps(result, indent=2))
    else:
        print(
            f"{result['right']} of {result['queries']} queries right: precision {result['precision']:.3f}, "
            f"recall {result['recall']:.3f} ({result['reachable']} queries had a same-place frame; "
            f"{report.get('words')} words, overlap >= {min_overlap:.0%})"
        )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint place ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["place", *(argv or [])])
