"""`stillpoint timing RUN... [--windows N] [--keyframes]`: per-frame times of runs (run.json), or
local mapping's per keyframe (times and local BA's size), whole or per window."""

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
        "map grows?). --keyframes: local mapping's records (keyframes[]) instead, windowed by the frame "
        "each keyframe was made from: times_ms (ba, total, ...) and local BA's size (ba_keyframes, "
        "ba_fixed, ba_points, ba_observations, ba_iterations).",
    )
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (with run.json)")
    parser.add_argument("--windows", type=int, help="frames per window (default: the whole run)")
    parser.add_argument("--stages", nargs="+", help="only these stages (default: all)")
    parser.add_argument(
        "--keyframes", action="store_true", help="local mapping's per-keyframe records instead of the frames'"
    )
    parser.add_argument("--format", choices=("md", "csv", "text"), default="text")
    parser.set_defaults(
        handler=lambda args, extra: show(args.runs, args.windows, args.stages, args.format, args.keyframes)
    )


def _run(folder: Path) -> dict:
    path = folder / "run.json" if folder.is_dir() else folder
    if not path.is_file():
        raise StillpointError(f"{folder}: no run.json (a stillpoint-slam --out folder is expected)")
    return load_json(path, "run.json")


def keyframe_values(run: dict) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The frame of each keyframe record and, per quantity, its values: `<stage>_ms` from times_ms,
    `ba_<size>` from local BA's size."""
    records = run.get("keyframes")
    if not isinstance(records, list) or not records:
        raise StillpointError("run.json has no keyframe records ('keyframes'; a run without local mapping?)")
    values: dict[str, list[float]] = {}
    for record in records:
        for stage, value in (record.get("times_ms") or {}).items():
            values.setdefault(f"{stage}_ms", []).append(float(value))
        for size, value in (record.get("ba") or {}).items():
            values.setdefault(f"ba_{size}", []).append(float(value))
    lengths = {len(v) for v in values.values()}
    if lengths != {len(records)}:
        raise StillpointError("run.json keyframe records do not all have the same fields (times_ms, ba)")
    frames = np.array([float(record.get("frame", 0)) for record in records])
    return frames, {name: np.array(v) for name, v in values.items()}


def _windows(positions: np.ndarray, size: int | None) -> list[tuple[str, np.ndarray]]:
    """(label, selection) per window of `size` positions (frame numbers), or the whole run."""
    last = int(positions.max()) if positions.size else 0
    if size is None:
        return [(f"0-{last}", np.ones(positions.shape, dtype=bool))]
    out = []
    for start in range(0, last + 1, size):
        chosen = (positions >= start) & (positions < start + size)
        if chosen.any():
            out.append((f"{start}-{start + size - 1}", chosen))
    return out


def timing_table(
    runs: list[Path], window: int | None, stages: list[str] | None, keyframes: bool = False
) -> list[list]:
    if window is not None and window < 1:
        raise StillpointError(f"--windows must be >= 1, got {window}")
    rows = []
    for folder in runs:
        if keyframes:
            positions, values = keyframe_values(_run(folder))
        else:
            values = stage_times(_run(folder))
            positions = np.arange(len(values["total"]), dtype=float)
        unknown = sorted(set(stages or []) - set(values))
        if unknown:
            raise StillpointError(f"{folder}: no stage {', '.join(unknown)}; the run has {', '.join(values)}")
        for label, chosen in _windows(positions, window):
            for stage in stages or list(values):
                selected = values[stage][chosen]
                stats = [float(np.percentile(selected, q)) for q in PERCENTILES.values()]
                rows.append([str(folder), label, stage, *stats])
    return rows


def show(
    runs: list[Path],
    window: int | None,
    stages: list[str] | None,
    style: str = "text",
    keyframes: bool = False,
) -> int:
    rows = timing_table(runs, window, stages, keyframes)
    unit = "" if keyframes else " ms"  # keyframe quantities carry their unit in the name
    span = "keyframes from frames" if keyframes else "frames"
    headers = ["run", span, "stage", *(f"{name}{unit}" for name in PERCENTILES)]
    print(format_table(headers, rows, style, digits=4), end="")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint timing ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["timing", *(argv or [])])
