"""Evaluation of one run: trajectory files in, an Evaluation and its metrics.json record out,
and the plots of it (`stillpoint eval`, `stillpoint bench`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stillpoint.core.evaluation import EvalOptions, Evaluation, evaluate
from stillpoint.io.datasets import frame_timestamps
from stillpoint.io.trajectory_files import read_trajectory

METRICS_FORMAT = "stillpoint-metrics"
METRICS_VERSION = 1


@dataclass
class EvalRequest:
    groundtruth: Path
    estimate: Path
    out: Path | None = None
    options: EvalOptions | None = None
    ref_format: str = "auto"
    est_format: str = "auto"
    frames: Path | None = None
    name: str | None = None
    label: str = "estimate"
    plots: bool = True
    allow_duplicates: bool = True
    first_frame: int = 0  # coverage counts the frames from this one (a run with --start-frame)
    stride: int = 1  # ... and every Nth of them (a run with --stride)


def write_plots(evaluation: Evaluation, folder: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from stillpoint.plots import plot_colored_trajectory, plot_error_over_time, plot_trajectories

    ref, est = evaluation.reference.positions_xyz, evaluation.estimate.positions_xyz
    written = []
    figure, axes = plt.subplots(1, 2, figsize=(11, 5))
    plot_trajectories(axes[0], ref, est, "xy")
    axes[0].set_title("top view")
    plot_trajectories(axes[1], ref, est, "xz")
    axes[1].set_title("side view")
    figure.tight_layout()
    figure.savefig(folder / "trajectory.png", dpi=110)
    written.append("trajectory.png")
    ape = evaluation.metrics["ape_trans"]
    figure, ax = plt.subplots(figsize=(6.5, 5))
    plot_colored_trajectory(ax, est, ape.errors, "xy", ape.unit, reference_xyz=ref)
    ax.set_title("estimate coloured by APE (top view)")
    figure.tight_layout()
    figure.savefig(folder / "trajectory_ape.png", dpi=110)
    written.append("trajectory_ape.png")
    for name, metric, title in (
        ("ape_over_time.png", ape, "APE (translation)"),
        (
            "rpe_over_time.png",
            evaluation.metrics[f"rpe_trans_{evaluation.options.delta_frames}f"],
            "RPE (translation)",
        ),
    ):
        figure, ax = plt.subplots(figsize=(8, 3.5))
        plot_error_over_time(ax, metric, title)
        figure.tight_layout()
        figure.savefig(folder / name, dpi=110)
        written.append(name)
    plt.close("all")
    return written


def run_evaluation(request: EvalRequest) -> tuple[Evaluation, dict]:
    reference = read_trajectory(request.groundtruth, request.ref_format, request.allow_duplicates)
    estimate = read_trajectory(request.estimate, request.est_format, request.allow_duplicates)
    frames: np.ndarray | None = frame_timestamps(request.frames) if request.frames else None
    if frames is not None:
        frames = frames[request.first_frame :: request.stride]
    evaluation = evaluate(reference, estimate, request.options, frames)
    record = {
        "format": METRICS_FORMAT,
        "version": METRICS_VERSION,
        "sequence": request.name or request.estimate.resolve().parent.name,
        "label": request.label,
        "groundtruth": str(request.groundtruth),
        "estimate": str(request.estimate),
        **evaluation.to_json(),
    }
    return evaluation, record
