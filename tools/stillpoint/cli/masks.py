"""`stillpoint masks score REFERENCE MASKS`: mask quality against reference masks."""

from __future__ import annotations

import argparse
import json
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
    score = sub.add_parser("score", help="per-frame IoU / recall / precision, summarised")
    score.add_argument("reference", type=Path, help="folder of reference masks (non-zero = dynamic)")
    score.add_argument("masks", type=Path, help="folder of masks to score (same file names)")
    score.add_argument(
        "--min-area", type=float, default=0.02, help="skip frames whose reference covers less (0.02)"
    )
    score.add_argument("--json", action="store_true", help="print the summary as JSON")
    score.set_defaults(handler=lambda args, extra: main(args))


def main(args: argparse.Namespace) -> int:
    scores = score_masks(args.reference, args.masks, args.min_area)
    summary = {**scores.summary(), "skipped_small": scores.skipped_small}
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    if not scores.frames:
        print(
            f"no frame has a reference mask covering >= {args.min_area:.0%} ({scores.skipped_small} skipped)"
        )
        return 0
    print(
        f"{summary['frames']} frames (people >= {args.min_area:.0%} of the image; "
        f"{scores.skipped_small} skipped): "
        f"IoU median {summary['iou_median']:.3f} (mean {summary['iou_mean']:.3f}), "
        f"recall median {summary['recall_median']:.3f} (10th percentile {summary['recall_p10']:.3f}), "
        f"precision median {summary['precision_median']:.3f}"
    )
    return 0
