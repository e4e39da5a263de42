"""`stillpoint bench MATRIX.yaml`: repeated runs over sequences x configurations, with a report."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from stillpoint.core.evaluation import EvalOptions
from stillpoint.core.tables import format_table
from stillpoint.errors import StillpointError
from stillpoint.io.atomic import write_text_atomically
from stillpoint.io.datasets import find_groundtruth
from stillpoint.paths import slam_binary
from stillpoint.runner.bench import (
    TIMING_PERCENTILES,
    TRAJECTORY_FILE,
    Cell,
    Matrix,
    RunSpec,
    current_commit,
    load_matrix,
    plan,
    run_matrix,
    summarise,
)
from stillpoint.runner.cluster import ClusterOptions, parse_data_root
from stillpoint.runner.evaluate import EvalRequest, run_evaluation
from stillpoint.view.report import write_report

REPORT_ROWS = (
    ("ape_trans", "rmse"),
    ("ape_rot", "rmse"),
    ("rpe_trans_1f", "rmse"),
    ("rpe_rot_1f", "rmse"),
    ("rpe_trans_1s", "rmse"),
)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "bench",
        help="run a matrix of sequences x configurations x repeats and write a report",
        description="Runs the estimator (stillpoint-slam --sequential by default) for every cell and repeat, "
        "evaluates each run, and writes report.md, report.json and figures into the output folder. "
        "Finished runs are not redone; failed runs are reported, never dropped.",
    )
    parser.add_argument("matrix", type=Path, help="matrix YAML (see docs/benchmarking.md)")
    parser.add_argument("--out", type=Path, help="output folder (default: bench-results/<matrix name>)")
    parser.add_argument("--jobs", type=int, default=1, help="runs at the same time (1)")
    parser.add_argument("--repeats", type=int, help="override the matrix's repeat count")
    parser.add_argument(
        "--stride",
        type=int,
        help="use every Nth frame of each sequence in every configuration (stillpoint-slam --stride)",
    )
    parser.add_argument(
        "--scheduler",
        help="run on a Dask distributed cluster: its scheduler address (tcp://host:8786), or 'local' "
        "for a LocalCluster of --jobs workers here; workers need the same files (see --data-root)",
    )
    parser.add_argument(
        "--data-root",
        action="append",
        metavar="LOCAL=REMOTE",
        help="with --scheduler: paths under LOCAL are at REMOTE on the workers (repeatable)",
    )
    parser.add_argument(
        "--commit",
        help="what finished runs are keyed by besides their matrix entry (default: git describe of "
        "this checkout); runs made at another commit are done again",
    )
    parser.add_argument(
        "--no-html", action="store_true", help="skip report.html (the `stillpoint report` of the matrix)"
    )
    parser.set_defaults(
        handler=lambda args, extra: run_bench(
            args.matrix,
            args.out,
            args.jobs,
            args.repeats,
            args.stride,
            scheduler=args.scheduler,
            data_root=args.data_root,
            commit=args.commit,
            html=not args.no_html,
        )
    )


def evaluate_run(spec: RunSpec, options: EvalOptions) -> dict[str, Any]:
    groundtruth = spec.sequence.groundtruth or find_groundtruth(spec.sequence.dataset)
    if groundtruth is None:
        raise StillpointError(
            f"{spec.sequence.dataset}: no ground truth found; give the sequence a groundtruth:"
        )
    if spec.sequence.reference_correction is not None:
        options = dataclasses.replace(options, reference_correction=spec.sequence.reference_correction)
    request = EvalRequest(
        groundtruth,
        spec.folder / TRAJECTORY_FILE,
        options=options,
        frames=spec.sequence.dataset,
        name=spec.sequence.name,
        label=spec.configuration.name,
        first_frame=spec.start_frame,
        stride=spec.configuration.stride,
    )
    _, record = run_evaluation(request)
    record["repeat"] = spec.repeat
    record["start_frame"] = spec.start_frame
    record["stride"] = spec.configuration.stride
    return record


def _spread_text(spread: dict[str, float] | None, scale: float = 1.0) -> str:
    if not spread:
        return "-"
    return f"{spread['median'] * scale:.4g} [{spread['min'] * scale:.4g}, {spread['max'] * scale:.4g}]"


def report_markdown(matrix: Matrix, cells: list[Cell], figures: list[str]) -> str:
    lines = [
        f"# Benchmark: {matrix.name}",
        "",
        f"{len(matrix.sequences)} sequence(s) x {len(matrix.configurations)} configuration(s) x "
        f"{matrix.repeats} repeat(s). Each cell: median [min, max] over the runs that finished.",
        f"Evaluation: alignment {matrix.eval_options.align}, association {matrix.eval_options.max_diff} s.",
        "",
    ]
    headers = ["sequence", "configuration", "runs ok", *[f"{m} {s}" for m, s in REPORT_ROWS], "coverage %"]
    rows = []
    for cell in cells:
        values = [_spread_text(cell.metrics.get(m, {}).get(s)) for m, s in REPORT_ROWS]
        rows.append(
            [
                cell.sequence,
                cell.configuration,
                f"{cell.ok}/{cell.ok + len(cell.failed)}",
                *values,
                _spread_text(cell.coverage, 100.0),
            ]
        )
    lines.append(format_table(headers, rows, "md"))
    lines += timing_markdown(cells)
    failures = [(cell, failure) for cell in cells for failure in cell.failed]
    if failures:
        lines += ["## Failed or lost runs", ""]
        lines += [
            f"- {cell.sequence} / {cell.configuration} / repeat {f['repeat']}: {f['reason']}"
            for cell, f in failures
        ]
        lines.append("")
    if figures:
        lines += ["## Figures", ""] + [f"![{name}](figures/{name})" for name in figures] + [""]
    return "\n".join(lines)


def timing_markdown(cells: list[Cell]) -> list[str]:
    """Per-frame times of run.json (track and its steps, lock waits, total), pooled over each
    cell's finished runs."""
    rows = [
        [cell.sequence, cell.configuration, stage, *(f"{values[name]:.2f}" for name in TIMING_PERCENTILES)]
        for cell in cells
        for stage, values in cell.timing.items()
    ]
    if not rows:
        return []
    headers = ["sequence", "configuration", "stage", *(f"{name} ms" for name in TIMING_PERCENTILES)]
    return ["## Timing per frame (all frames of the finished runs)", "", format_table(headers, rows, "md")]


def write_figures(cells: list[Cell], folder: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    folder.mkdir(parents=True, exist_ok=True)
    sequences = list(dict.fromkeys(cell.sequence for cell in cells))
    configurations = list(dict.fromkeys(cell.configuration for cell in cells))
    figure, ax = plt.subplots(figsize=(max(5, 1.6 * len(sequences) * len(configurations)), 4))
    width = 0.8 / max(1, len(configurations))
    for k, configuration in enumerate(configurations):
        medians, low, high = [], [], []
        for sequence in sequences:
            cell = next(c for c in cells if c.sequence == sequence and c.configuration == configuration)
            spread = cell.metrics.get("ape_trans", {}).get("rmse")
            medians.append(spread["median"] if spread else np.nan)
            low.append(spread["median"] - spread["min"] if spread else 0)
            high.append(spread["max"] - spread["median"] if spread else 0)
        positions = np.arange(len(sequences)) + k * width
        ax.bar(positions, medians, width, yerr=[low, high], capsize=3, label=configuration)
    ax.set_xticks(np.arange(len(sequences)) + width * (len(configurations) - 1) / 2, sequences)
    ax.set_ylabel("APE RMSE [m] (median, min-max)")
    ax.legend(fontsize="small")
    figure.tight_layout()
    figure.savefig(folder / "ape_rmse.png", dpi=110)
    plt.close("all")
    return ["ape_rmse.png"]


def run_bench(
    matrix_path: Path,
    out: Path | None = None,
    jobs: int = 1,
    repeats: int | None = None,
    stride: int | None = None,
    scheduler: str | None = None,
    data_root: list[str] | None = None,
    commit: str | None = None,
    html: bool = True,
) -> int:
    matrix = load_matrix(matrix_path)
    if stride is not None:
        if stride < 1:
            raise StillpointError(f"--stride must be >= 1, got {stride}")
        if any(c.stride != 1 for c in matrix.configurations):
            raise StillpointError(
                f"{matrix_path}: the matrix sets strides itself; --stride would replace them"
            )
        matrix.configurations = [dataclasses.replace(c, stride=stride) for c in matrix.configurations]
    if repeats is not None:
        if repeats < 1:
            raise StillpointError(f"--repeats must be >= 1, got {repeats}")
        matrix.repeats = repeats
    if jobs < 1:
        raise StillpointError(f"--jobs must be >= 1, got {jobs}")
    if data_root and not scheduler:
        raise StillpointError("--data-root maps paths for cluster workers: it needs --scheduler")
    cluster = ClusterOptions(scheduler, jobs, parse_data_root(data_root)) if scheduler else None
    commit = commit or current_commit()
    out = out or Path("bench-results") / matrix.name
    binary = slam_binary() if matrix.estimator is None else Path(matrix.estimator[0])
    from tqdm import tqdm

    total = len(plan(matrix, out))
    with tqdm(total=total, desc=f"bench {matrix.name}", unit="run", file=sys.stderr) as bar:
        specs = run_matrix(
            matrix, out, binary, jobs, evaluate_run, progress=bar.update, commit=commit, cluster=cluster
        )
    cells = summarise(matrix, specs)
    figures = write_figures(cells, out / "figures")
    write_text_atomically(out / "report.md", report_markdown(matrix, cells, figures))
    summary = [
        {
            "sequence": c.sequence,
            "configuration": c.configuration,
            "ok": c.ok,
            "failed": c.failed,
            "metrics": c.metrics,
            "coverage": c.coverage,
            "timing_ms": c.timing,
            "median_run": str(c.median_run) if c.median_run else None,
        }
        for c in cells
    ]
    write_text_atomically(
        out / "report.json",
        json.dumps({"matrix": matrix.name, "commit": commit, "cells": summary}, indent=2) + "\n",
    )
    if html:
        write_report([out], out / "report.html")
    failed = sum(len(c.failed) for c in cells)
    print(report_markdown(matrix, cells, []))
    written = f"{out / 'report.md'}" + (f", {out / 'report.html'}" if html else "")
    print(f"report: {written}" + (f" ({failed} run(s) failed)" if failed else ""))
    return 0 if failed == 0 else 1


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint bench ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["bench", *(argv or [])])
