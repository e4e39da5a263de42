"""`stillpoint masks score REFERENCE MASKS`: mask quality against reference masks.
`stillpoint masks decisions RUN SEQUENCE`: the motion check's decisions against a simulated
sequence's motion labels."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from stillpoint.core.mask_quality import score_masks
from stillpoint.core.motion_decisions import CONFIRM_WINDOW, MOVING_WINDOW, score_decisions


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
    decisions = sub.add_parser(
        "decisions",
        help="the motion check's moving/static decisions against a simulated sequence's labels",
        description="Scores run.json's motion_check regions (a run with --set dynamic.motion_check=instances "
        "and the simulator's masks as the folder source) against SEQUENCE/instances.json, per instance: "
        "frames judged right outside the windows after each label change, and frames used while moving.",
    )
    decisions.add_argument("run", type=Path, help="stillpoint-slam output folder (its run.json)")
    decisions.add_argument("sequence", type=Path, help="the simulated sequence (its instances.json)")
    decisions.add_argument(
        "--confirm-window",
        type=int,
        default=CONFIRM_WINDOW,
        help=f"frames left out after an instance appears or stops ({CONFIRM_WINDOW})",
    )
    decisions.add_argument(
        "--moving-window",
        type=int,
        default=MOVING_WINDOW,
        help=f"frames left out after it starts moving ({MOVING_WINDOW})",
    )
    decisions.add_argument("--json", action="store_true", help="print the scores as JSON")
    decisions.set_defaults(handler=lambda args, extra: report_decisions(args))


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


def report_decisions(args: argparse.Namespace) -> int:
    scores = score_decisions(
        args.run / "run.json", args.sequence / "instances.json", args.confirm_window, args.moving_window
    )
    if args.json:
        print(json.dumps({k: vars(v) for k, v in sorted(scores.items())}, indent=2))
        return 0
    judged = sum(s.judged for s in scores.values())
    right = sum(s.right for s in scores.values())
    for instance, s in sorted(scores.items()):
        share = f"{s.right / s.judged:.0%}" if s.judged else "-"
        used = len(s.used_while_moving)
        print(
            f"instance {instance}: {s.right}/{s.judged} right ({share}), used while moving in {used} frames"
        )
    print(f"all: {right}/{judged} right" + (f" ({right / judged:.0%})" if judged else ""))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint masks ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["masks", *(argv or [])])
