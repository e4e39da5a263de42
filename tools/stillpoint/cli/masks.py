"""`stillpoint masks score REFERENCE MASKS`: mask quality against reference masks."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from stillpoint.core.mask_quality import score_masks


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "masks",
        help="score masks against reference masks (IoU, recall, precision)",
        description="Compares the PNG masks of a folder (stillpoint-slam --save-masks, stillpoint-segment) "
        "with same-named reference masks (e.g. a simulated sequence's mask/ folder).",
    )
    sub = parser.add_subparsers(dest="masks_command", required=True, metavar="ACTION")
    scoring = sub.add_parser("score", help="per-frame IoU / recall / precision, summarised")
    scoring.add_argument("reference", type=Path, help="folder of reference masks (non-zero = dynamic)")
    scoring.add_argument("masks", type=Path, help="folder of masks to score (same file names)")
    scoring.add_argument(
        "--min-area", type=float, default=0.02, help="skip frames whose reference covers less (0.02)"
    )
    scoring.add_argument("--json", action="store_true", help="print the summary as JSON")
    scoring.set_defaults(
        handler=lambda args, extra: score(args.reference, args.masks, args.min_area, args.json)
    )


def score(reference: Path, masks: Path, min_area: float = 0.02, as_json: bool = False) -> int:
    scores = score_masks(reference, masks, min_area)
    summary = {**scores.summary(), "skipped_small": scores.skipped_small}
    if as_json:
        print(json.dumps(summary, indent=2))
        return 0
    if not scores.frames:
        print(f"no frame has a reference mask covering >= {min_area:.0%} ({scores.skipped_small} skipped)")
        return 0
    print(
        f"{summary['frames']} frames (people >= {min_area:.0%} of the image; "
        f"{scores.skipped_small} skipped): "
        f"IoU median {summary['iou_median']:.3f} (mean {summary['iou_mean']:.3f}), "
        f"recall median {summary['recall_median']:.3f} (10th percentile {summary['recall_p10']:.3f}), "
        f"precision median {summary['precision_median']:.3f}"
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint masks ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["masks", *(argv or [])])
