"""`stillpoint eval GT EST`: APE/RPE tables, metrics.json and plots."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from stillpoint.core.corrections import CORRECTIONS
from stillpoint.core.evaluation import STATISTICS, EvalOptions, Evaluation
from stillpoint.core.tables import format_table
from stillpoint.io.atomic import atomic_directory
from stillpoint.io.trajectory_files import FORMATS
from stillpoint.runner.evaluate import EvalRequest, run_evaluation, write_plots


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "eval",
        help="score an estimated trajectory against ground truth (APE, RPE, coverage)",
        description="Associates by timestamp, aligns (SE(3) Umeyama by default) and reports APE and RPE "
        "(translation, rotation, full) with max/mean/median/min/rmse/sse/std, the same numbers as "
        "evo_ape/evo_rpe with the same options, plus coverage of the reference timeline.",
    )
    parser.add_argument("groundtruth", type=Path, help="reference trajectory (TUM, KITTI or EuRoC csv)")
    parser.add_argument("estimate", type=Path, help="estimated trajectory (TUM, KITTI or EuRoC csv)")
    parser.add_argument("--out", type=Path, help="folder for metrics.json and the plots")
    parser.add_argument("--ref-format", choices=FORMATS, default="auto")
    parser.add_argument("--est-format", choices=FORMATS, default="auto")
    parser.add_argument("--max-diff", type=float, default=0.02, help="association tolerance [s] (0.02)")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--scale", action="store_true", help="Sim(3) alignment (monocular)")
    group.add_argument("--align-origin", action="store_true", help="align the first poses only")
    group.add_argument("--no-align", action="store_true", help="no alignment")
    parser.add_argument("--n-to-align", type=int, default=-1, help="poses used for the alignment (-1: all)")
    parser.add_argument("--delta-frames", type=int, default=1, help="RPE delta in frames (1)")
    parser.add_argument("--delta-seconds", type=float, default=1.0, help="RPE delta in seconds (1.0)")
    parser.add_argument(
        "--reference-correction",
        choices=sorted(CORRECTIONS),
        default="none",
        help="correct the reference first: bonn = Bonn RGB-D Dynamic marker -> camera optical frame",
    )
    parser.add_argument(
        "--frames",
        type=Path,
        help="dataset folder or frame list whose timestamps define coverage (default: the GT's)",
    )
    parser.add_argument(
        "--name", help="sequence name recorded in metrics.json (default: the estimate's folder)"
    )
    parser.add_argument("--label", default="estimate", help="method/configuration label in metrics.json")
    parser.add_argument("--no-plots", action="store_true", help="write metrics.json only")
    parser.add_argument(
        "--strict-stamps",
        action="store_true",
        help="fail on a timestamp that repeats (default: keep both poses with a warning, as evo does)",
    )
    # The default since the strict check became opt-in; accepted so that older commands still run.
    parser.add_argument("--allow-duplicate-stamps", action="store_true", help=argparse.SUPPRESS)
    parser.set_defaults(handler=lambda args, extra: evaluate_and_report(request_from_args(args)))


def request_from_args(args: argparse.Namespace) -> EvalRequest:
    align = "sim3" if args.scale else "origin" if args.align_origin else "none" if args.no_align else "se3"
    options = EvalOptions(
        max_diff=args.max_diff,
        align=align,
        n_to_align=args.n_to_align,
        delta_frames=args.delta_frames,
        delta_seconds=args.delta_seconds,
        reference_correction=args.reference_correction,
    )
    return EvalRequest(
        args.groundtruth,
        args.estimate,
        args.out,
        options,
        args.ref_format,
        args.est_format,
        args.frames,
        args.name,
        args.label,
        not args.no_plots,
        not args.strict_stamps,
    )


def metrics_table(evaluation: Evaluation, style: str = "text") -> str:
    rows = [
        [name, metric.unit or "-", *(metric.stats[stat] for stat in STATISTICS)]
        for name, metric in evaluation.metrics.items()
    ]
    return format_table(["metric", "unit", *STATISTICS], rows, style)


def summary_lines(evaluation: Evaluation) -> list[str]:
    lines = [
        f"poses: {evaluation.matched_poses} associated "
        f"(estimate {evaluation.estimate_poses}, reference {evaluation.reference_poses}); "
        f"alignment {evaluation.alignment['method']}, scale {evaluation.alignment['scale']:.6f}"
    ]
    if evaluation.options.reference_correction != "none":
        lines.append(f"reference corrected: {evaluation.options.reference_correction}")
    cover = evaluation.coverage
    if cover is not None:
        lines.append(
            f"coverage: {cover.fraction:.1%} of {cover.reference_frames} reference frames; "
            f"{len(cover.gaps)} gap(s), longest {cover.longest_gap:.2f} s"
        )
    return lines


def evaluate_and_report(request: EvalRequest) -> int:
    evaluation, record = run_evaluation(request)
    print(metrics_table(evaluation), end="")
    for line in summary_lines(evaluation):
        print(line)
    if request.out:
        with atomic_directory(request.out) as folder:
            record["plots"] = write_plots(evaluation, folder) if request.plots else []
            (folder / "metrics.json").write_text(json.dumps(record, indent=2) + "\n")
        print(f"wrote {request.out / 'metrics.json'}" + (" and plots" if request.plots else ""))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint eval ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["eval", *(argv or [])])
