"""`stillpoint residuals RUN --sequence SIM`: a run's tracked matches against a simulated
sequence's exact ground truth, per frame (stillpoint/core/match_residuals.py says how)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from stillpoint.core.match_residuals import (
    FrameResiduals,
    Pinhole,
    TrackedFrame,
    match_residuals,
    pooled_by_streak,
    step_errors,
)
from stillpoint.core.tables import format_table
from stillpoint.errors import StillpointError
from stillpoint.io.datasets import listed_images
from stillpoint.io.json_files import load_json
from stillpoint.io.trajectory_files import read_tum
from stillpoint.sim.generate import DEPTH_FACTOR
from stillpoint.view.run_data import read_features

STAMP_TOLERANCE_S = 1e-3  # a depth image belongs to a frame when their stamps are this close
MOST_WRONG_SHARE = 0.5  # more wrong matches than this share: the run is likely of another sequence
STAMP_DIGITS = 6  # stamps of features.jsonl and CameraTrajectory.txt agree to this many decimals
STREAK_RANGES = {  # [px] the summary's rows
    "sharp (streak < 5 px)": (0.0, 5.0),
    "streak 5-10 px": (5.0, 10.0),
    "streak >= 10 px": (10.0, float("inf")),
}


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "residuals",
        help="a run's tracked matches against a simulated sequence's exact ground truth, per frame",
        description="Reads RUN/features.jsonl (stillpoint-slam --save-features) and the sequence "
        "stillpoint sim wrote (sim.json, groundtruth.txt, depth images). Each map point's true position "
        "is its first tracked view back-projected with that frame's depth and true pose; in each later "
        "frame the residual is the tracked keypoint minus that position projected with the true pose. "
        "Per frame: matches compared, wrong ones (residual > --outlier-px), the median residual and, "
        "for the others, the residual along and across the blur streak (the point's image motion over "
        "the exposure of sim.json's exposure_ms), and the error of the pose PnP-RANSAC gives from the "
        "compared matches and the true positions (what the frame's own keypoints allow with a perfect "
        "map), next to the error of the run's own step from the previous frame (CameraTrajectory.txt "
        "against the true step). Then the medians pooled by streak length.",
    )
    parser.add_argument("run", type=Path, help="a stillpoint-slam --out folder run with --save-features")
    parser.add_argument(
        "--sequence", type=Path, required=True, help="the RGB-D sequence stillpoint sim wrote"
    )
    parser.add_argument(
        "--outlier-px", type=float, default=8.0, help="a residual above this is a wrong match [px] (8)"
    )
    parser.add_argument("--format", choices=("md", "csv", "text"), default="text")
    parser.set_defaults(
        handler=lambda args, extra: show(args.run, args.sequence, args.outlier_px, args.format)
    )


def _tracked_frames(run: Path) -> list[TrackedFrame]:
    path = run / "features.jsonl"
    if not path.is_file():
        raise StillpointError(f"{path}: missing; run stillpoint-slam with --save-features to write it")
    frames = []
    for index, features in read_features(path).items():
        if not np.isfinite(features.t):
            raise StillpointError(f"{path}: frame {index} has no time stamp 't'")
        tracked = features.tracked
        pixels = np.stack([features.x[tracked], features.y[tracked]], axis=1)
        frames.append(TrackedFrame(index, features.t, pixels, features.point[tracked], features.map))
    return frames


def _sim_record(sequence: Path) -> tuple[Pinhole, float]:
    record = load_json(sequence / "sim.json", "sim.json (a sequence stillpoint sim wrote)")
    try:
        camera = record["camera"]
        pinhole = Pinhole(float(camera["fx"]), float(camera["fy"]), float(camera["cx"]), float(camera["cy"]))
        exposure_s = float(record.get("exposure_ms", 0.0)) / 1000.0
    except (KeyError, TypeError, ValueError) as error:
        raise StillpointError(f"{sequence / 'sim.json'}: no camera fx, fy, cx, cy ({error})") from None
    return pinhole, exposure_s


def _pose_at(groundtruth: Path):
    trajectory = read_tum(groundtruth)
    stamps = np.asarray(trajectory.timestamps, float)
    if len(stamps) < 2:
        raise StillpointError(f"{groundtruth}: fewer than two poses")
    poses = np.asarray(trajectory.poses_se3)
    slerp = Slerp(stamps, Rotation.from_matrix(poses[:, :3, :3]))

    def pose_at(t: float) -> np.ndarray:
        t = float(np.clip(t, stamps[0], stamps[-1]))
        T = np.eye(4)
        T[:3, :3] = slerp([t]).as_matrix()[0]
        T[:3, 3] = [np.interp(t, stamps, poses[:, axis, 3]) for axis in range(3)]
        return T

    return pose_at


def _depth_at(sequence: Path):
    listing = sequence / "depth.txt"
    if not listing.is_file():
        raise StillpointError(f"{listing}: missing; residuals need an RGB-D sequence's depth images")
    entries = listed_images(listing, sequence)
    stamps = np.array([t for t, _ in entries])

    def depth_at(t: float) -> np.ndarray:
        nearest = int(np.argmin(np.abs(stamps - t))) if len(stamps) else -1
        if nearest < 0 or abs(stamps[nearest] - t) > STAMP_TOLERANCE_S:
            raise StillpointError(f"{listing}: no depth image at t = {t:.6f} s (the run's frame)")
        image = cv2.imread(str(entries[nearest][1]), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise StillpointError(f"{entries[nearest][1]}: not a readable depth image")
        return image.astype(float) / DEPTH_FACTOR

    return depth_at


def _estimate(run: Path) -> dict[float, np.ndarray]:
    """T_wc per stamp of the run's main trajectory (CameraTrajectory.txt; empty without one)."""
    path = run / "CameraTrajectory.txt"
    if not path.is_file():
        return {}
    trajectory = read_tum(path)
    return {round(float(t), STAMP_DIGITS): T for t, T in zip(trajectory.timestamps, trajectory.poses_se3)}


def residuals_of(run: Path, sequence: Path, outlier_px: float) -> list[FrameResiduals]:
    if not run.is_dir():
        raise StillpointError(f"{run}: no such run folder (the --out of a stillpoint-slam run)")
    if not sequence.is_dir():
        raise StillpointError(f"{sequence}: no such sequence folder")
    camera, exposure_s = _sim_record(sequence)
    groundtruth = sequence / "groundtruth.txt"
    if not groundtruth.is_file():
        raise StillpointError(f"{groundtruth}: missing")
    pose_at = _pose_at(groundtruth)
    frames = _tracked_frames(run)
    rows = match_residuals(frames, pose_at, _depth_at(sequence), camera, exposure_s, outlier_px)
    stamps = [round(frame.t, STAMP_DIGITS) for frame in frames]
    steps = step_errors(_estimate(run), pose_at, stamps)
    return [replace(row, step_mm=steps.get(t, (None,))[0]) for row, t in zip(rows, stamps)]


def show(run: Path, sequence: Path, outlier_px: float, style: str) -> int:
    if outlier_px <= 0:
        raise StillpointError(f"--outlier-px {outlier_px}: expected a positive number of pixels")
    rows = residuals_of(run, sequence, outlier_px)
    headers = [
        "frame",
        "tracked",
        "compared",
        "wrong",
        "median px",
        "streak px",
        "along mean px",
        "along |.| px",
        "across |.| px",
        "PnP mm",
        "PnP deg",
        "step mm",
    ]
    table = [
        [
            r.frame,
            r.tracked,
            r.compared,
            r.outliers,
            r.median_px,
            r.streak_px,
            r.along_mean_px,
            r.along_median_abs_px,
            r.across_median_abs_px,
            r.truth_pose_mm,
            r.truth_pose_deg,
            r.step_mm,
        ]
        for r in rows
    ]
    print(format_table(headers, table, style, digits=2), end="")
    if style == "csv":
        return 0
    compared = sum(r.compared for r in rows)
    wrong = sum(r.outliers for r in rows)
    print(f"\n{wrong} of {compared} compared matches lie more than {outlier_px:g} px off ({run})")
    if compared and wrong > MOST_WRONG_SHARE * compared:
        print(
            f"warning: most matches are off: was {run} run on {sequence} (the same frames, from its start)?"
        )
    pooled = pooled_by_streak(rows, STREAK_RANGES)
    summary = [[name, *values] for name, values in pooled.items()]
    headers = [
        "frames",
        "count",
        "along |.| px",
        "across |.| px",
        "PnP mm",
        "PnP deg",
        "step mm",
        "step p90 mm",
    ]
    print(format_table(headers, summary, style, digits=2), end="")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint residuals ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["residuals", *(argv or [])])
