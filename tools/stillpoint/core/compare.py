"""Comparison tables: ours against a baseline, per sequence and metric, and tracking-time tables.

Both conventions are reported and labelled, because papers use both:
- reduction % = (b - o) / b: the share of the baseline's error that is gone (at most 100 %);
- improvement % = (b - o) / o: the reference dissertation's convention (unbounded; 0.273 m ->
  0.0174 m is a 1469 % improvement but a 93.6 % reduction).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stillpoint.errors import StillpointError
from stillpoint.io.json_files import load_json

#: (metric, statistic) rows of a comparison table, in the order shown.
DEFAULT_ROWS = (
    ("ape_trans", "rmse"),
    ("ape_trans", "mean"),
    ("ape_trans", "median"),
    ("ape_trans", "max"),
    ("ape_rot", "rmse"),
    ("rpe_trans_1f", "rmse"),
    ("rpe_rot_1f", "rmse"),
    ("rpe_trans_1s", "rmse"),
    ("rpe_rot_1s", "rmse"),
)
TIME_PERCENTILE = 95


@dataclass
class RunRecord:
    """One evaluated run: its metrics.json and, when present beside it, its run.json."""

    path: Path
    sequence: str
    label: str
    metrics: dict[str, Any]
    coverage: float | None
    run: dict[str, Any] | None


def load_run(path: Path) -> RunRecord:
    path = Path(path)
    metrics_file = path / "metrics.json" if path.is_dir() else path
    if not metrics_file.is_file():
        raise StillpointError(f"{path}: no metrics.json (run `stillpoint eval ... --out {path}` first)")
    record = load_json(metrics_file, "metrics file")
    if record.get("format") != "stillpoint-metrics":
        raise StillpointError(
            f"{metrics_file}: not a stillpoint metrics file (format '{record.get('format')}')"
        )
    run_file = metrics_file.parent / "run.json"
    run = load_json(run_file, "run.json") if run_file.is_file() else None
    coverage = (record.get("coverage") or {}).get("fraction")
    return RunRecord(
        metrics_file.parent, record["sequence"], record["label"], record["metrics"], coverage, run
    )


def reduction(baseline: float, ours: float) -> float | None:
    return None if baseline == 0 else 100.0 * (baseline - ours) / baseline


def improvement(baseline: float, ours: float) -> float | None:
    return None if ours == 0 else 100.0 * (baseline - ours) / ours


def metric_value(run: RunRecord, metric: str, stat: str) -> float | None:
    entry = run.metrics.get(metric)
    return None if entry is None else entry["stats"].get(stat)


def comparison_rows(
    runs: list[RunRecord], baseline_label: str, rows: tuple[tuple[str, str], ...] = DEFAULT_ROWS
) -> tuple[list[str], list[list[Any]]]:
    """Rows of (sequence, metric, stat, unit, baseline, ours, label, reduction %, improvement %) for
    every non-baseline run, against the baseline run of the same sequence."""
    baselines = {run.sequence: run for run in runs if run.label == baseline_label}
    if not baselines:
        raise StillpointError(
            f"no run is labelled '{baseline_label}' (labels: {sorted({r.label for r in runs})})"
        )
    headers = ["sequence", "metric", "unit", "baseline", "value", "run", "reduction %", "improvement %"]
    table = []
    for run in runs:
        if run.label == baseline_label:
            continue
        base = baselines.get(run.sequence)
        if base is None:
            raise StillpointError(
                f"{run.path}: no baseline run '{baseline_label}' for sequence '{run.sequence}'"
            )
        for metric, stat in rows:
            ours, theirs = metric_value(run, metric, stat), metric_value(base, metric, stat)
            if ours is None or theirs is None:
                continue
            unit = run.metrics[metric]["unit"] or "-"
            table.append(
                [
                    run.sequence,
                    f"{metric} {stat}",
                    unit,
                    theirs,
                    ours,
                    run.label,
                    reduction(theirs, ours),
                    improvement(theirs, ours),
                ]
            )
        if run.coverage is not None and base.coverage is not None:
            table.append(
                [
                    run.sequence,
                    "coverage",
                    "%",
                    100 * base.coverage,
                    100 * run.coverage,
                    run.label,
                    None,
                    None,
                ]
            )
    return headers, table


def stage_times(run: dict[str, Any]) -> dict[str, np.ndarray]:
    """Per-stage times [ms] over the frames of a run.json."""
    frames = run.get("frames")
    if not isinstance(frames, list) or not frames:
        raise StillpointError("run.json has no per-frame records ('frames')")
    stages: dict[str, list[float]] = {}
    for frame in frames:
        for stage, value in (frame.get("times_ms") or {}).items():
            stages.setdefault(stage, []).append(float(value))
    if "total" not in stages:
        raise StillpointError("run.json frames have no 'times_ms.total'")
    return {stage: np.array(values) for stage, values in stages.items()}


def timing_rows(runs: list[RunRecord]) -> tuple[list[str], list[list[Any]]]:
    """Mean, median and p95 per stage [ms], and frames per second from the mean total."""
    headers = ["sequence", "run", "stage", "mean ms", "median ms", f"p{TIME_PERCENTILE} ms", "FPS"]
    table = []
    for run in runs:
        if run.run is None:
            continue
        for stage, values in stage_times(run.run).items():
            fps = 1000.0 / float(np.mean(values)) if stage == "total" and np.mean(values) > 0 else None
            table.append(
                [
                    run.sequence,
                    run.label,
                    stage,
                    float(np.mean(values)),
                    float(np.median(values)),
                    float(np.percentile(values, TIME_PERCENTILE)),
                    fps,
                ]
            )
    return headers, table
