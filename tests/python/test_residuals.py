"""`stillpoint residuals`: tracked matches against exact ground truth, on a sequence the test writes
itself (a camera turning on the spot in front of a wall, so every residual is known exactly)."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from stillpoint.cli import main
from stillpoint.core.match_residuals import Pinhole, TrackedFrame, match_residuals
from stillpoint.sim.generate import DEPTH_FACTOR

CAMERA = Pinhole(500.0, 500.0, 320.0, 240.0)
WIDTH, HEIGHT = 640, 480
WALL_Z = 2.0  # [m] a wall facing the camera, at z = 2 in the world
RATE = 0.5  # [rad/s] the camera turns about the world's y axis
EXPOSURE_S = 0.02
STAMPS = [1.0, 1.1, 1.2, 1.3]  # the frames; the camera faces the wall at the first
SHIFT_PX = 3.0  # frame 2's keypoints lie this far along their streak
OUTLIER_PX = 20.0  # frame 3's first keypoint lies this far off


def pose_at(t: float) -> np.ndarray:
    T = np.eye(4)
    angle = RATE * (t - STAMPS[0])
    T[:3, :3] = [[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]]
    return T


def depth_image(t: float) -> np.ndarray:
    """The wall's depth [m] per pixel seen from the pose at t (pure rotation: rays from the origin)."""
    v, u = np.mgrid[0:HEIGHT, 0:WIDTH].astype(float)
    rays = np.stack([(u - CAMERA.cx) / CAMERA.fx, (v - CAMERA.cy) / CAMERA.fy, np.ones_like(u)], -1)
    world_z = rays @ pose_at(t)[:3, :3][2]
    return WALL_Z / world_z


def wall_points() -> list[np.ndarray]:
    return [np.array([x, y, WALL_Z]) for x in np.linspace(-0.4, 0.6, 6) for y in np.linspace(-0.3, 0.3, 5)]


def streak_direction(point: np.ndarray, t: float) -> np.ndarray:
    start = CAMERA.project(pose_at(t - EXPOSURE_S / 2), point)
    end = CAMERA.project(pose_at(t + EXPOSURE_S / 2), point)
    return (end - start) / np.linalg.norm(end - start)


def tracked_frames() -> list[TrackedFrame]:
    frames = []
    points = wall_points()
    for index, t in enumerate(STAMPS):
        pixels = np.array([CAMERA.project(pose_at(t), p) for p in points])
        if index == 2:
            pixels += np.array([SHIFT_PX * streak_direction(p, t) for p in points])
        if index == 3:
            pixels[0] += [OUTLIER_PX, 0.0]
        frames.append(TrackedFrame(index, t, pixels, np.arange(len(points))))
    return frames


def test_residuals_are_exact_split_along_the_streak_and_wrong_matches_are_counted():
    rows = match_residuals(tracked_frames(), pose_at, depth_image, CAMERA, EXPOSURE_S, outlier_px=8.0)
    first, exact, shifted, with_outlier = rows
    assert first.compared == 0 and first.tracked == 30  # every point's first view
    assert exact.compared == 30 and exact.outliers == 0
    assert exact.median_px == pytest.approx(0.0, abs=1e-6)
    assert exact.truth_pose_mm == pytest.approx(0.0, abs=1e-3)
    assert exact.truth_pose_deg == pytest.approx(0.0, abs=1e-4)
    assert exact.streak_px == pytest.approx(RATE * EXPOSURE_S * CAMERA.fx, rel=0.1)
    assert shifted.along_mean_px == pytest.approx(SHIFT_PX, abs=1e-6)
    assert shifted.along_median_abs_px == pytest.approx(SHIFT_PX, abs=1e-6)
    assert shifted.across_median_abs_px == pytest.approx(0.0, abs=1e-6)
    assert with_outlier.outliers == 1 and with_outlier.compared == 30
    assert with_outlier.along_mean_px == pytest.approx(0.0, abs=1e-6)  # the wrong match is left out


def test_a_sharp_sequence_has_residuals_but_no_streak():
    rows = match_residuals(tracked_frames(), pose_at, depth_image, CAMERA, 0.0, outlier_px=8.0)
    assert rows[2].median_px == pytest.approx(SHIFT_PX, abs=1e-6)
    assert rows[2].streak_px is None and rows[2].along_mean_px is None


def write_sequence(root: Path) -> Path:
    sequence = root / "sequence"
    (sequence / "depth").mkdir(parents=True)
    camera = {
        "width": WIDTH,
        "height": HEIGHT,
        "fx": CAMERA.fx,
        "fy": CAMERA.fy,
        "cx": CAMERA.cx,
        "cy": CAMERA.cy,
    }
    (sequence / "sim.json").write_text(json.dumps({"camera": camera, "exposure_ms": EXPOSURE_S * 1000}))
    lines, depth_lines = [], []
    for t in np.arange(0.9, 1.5, 0.05):
        half = RATE * (t - STAMPS[0]) / 2
        q = np.array([0.0, np.sin(half), 0.0, np.cos(half)])  # xyzw about y
        lines.append(f"{t:.6f} 0 0 0 {q[0]:.9f} {q[1]:.9f} {q[2]:.9f} {q[3]:.9f}")
    (sequence / "groundtruth.txt").write_text("\n".join(lines) + "\n")
    for t in STAMPS:
        name = f"depth/{t:.6f}.png"
        cv2.imwrite(str(sequence / name), np.round(depth_image(t) * DEPTH_FACTOR).astype(np.uint16))
        depth_lines.append(f"{t:.6f} {name}")
    (sequence / "depth.txt").write_text("\n".join(depth_lines) + "\n")
    return sequence


def write_run(root: Path) -> Path:
    run = root / "run"
    run.mkdir()
    lines = [json.dumps({"format": "stillpoint-features", "version": 1})]
    for frame in tracked_frames():
        x, y = frame.pixels[:, 0].tolist(), frame.pixels[:, 1].tolist()
        record = {"frame": frame.frame, "t": frame.t, "map": 0, "x": x, "y": y, "level": [0] * len(x)}
        lines.append(json.dumps({**record, "point": frame.points.tolist()}))
    (run / "features.jsonl").write_text("\n".join(lines) + "\n")
    return run


STEP_ERROR_M = 0.01  # the run's trajectory puts frame 2 this far off


def write_trajectory(run: Path) -> None:
    """The true poses in another world frame (shifted by 1 m), frame 2 moved by STEP_ERROR_M."""
    lines = []
    for index, t in enumerate(STAMPS):
        half = RATE * (t - STAMPS[0]) / 2
        x = 1.0 + (STEP_ERROR_M if index == 2 else 0.0)
        lines.append(f"{t:.6f} {x} 0 0 0 {np.sin(half):.12f} 0 {np.cos(half):.12f}")
    (run / "CameraTrajectory.txt").write_text("\n".join(lines) + "\n")


def test_the_command_reads_a_run_and_a_sequence_and_pools_by_streak(tmp_path, capsys):
    sequence, run = write_sequence(tmp_path), write_run(tmp_path)
    write_trajectory(run)
    assert main.main(["residuals", str(run), "--sequence", str(sequence)]) == 0
    out = capsys.readouterr().out
    assert "1 of 90 compared matches lie more than 8 px off" in out
    assert "streak 5-10 px" in out  # 0.5 rad/s over 20 ms at 500 px: a 5 px streak
    assert "warning" not in out
    assert main.main(["residuals", str(run), "--sequence", str(sequence), "--format", "csv"]) == 0
    table = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert [int(row["frame"]) for row in table] == list(range(len(STAMPS)))
    steps = [float(row["step mm"]) if row["step mm"] else None for row in table]
    assert steps[0] is None  # no previous frame
    assert steps[1] == pytest.approx(0.0, abs=1e-3)
    assert steps[2] == pytest.approx(STEP_ERROR_M * 1000, rel=1e-3)
    assert steps[3] == pytest.approx(STEP_ERROR_M * 1000, rel=0.05)  # the step back, in a turned frame


def test_bad_input_gets_a_message_naming_what_is_missing(tmp_path, capsys):
    sequence, run = write_sequence(tmp_path), write_run(tmp_path)
    (run / "features.jsonl").rename(run / "other.jsonl")
    assert main.main(["residuals", str(run), "--sequence", str(sequence)]) == 1
    assert "--save-features" in capsys.readouterr().err
    (run / "other.jsonl").rename(run / "features.jsonl")
    (sequence / "sim.json").unlink()
    assert main.main(["residuals", str(run), "--sequence", str(sequence)]) == 1
    assert "sim.json" in capsys.readouterr().err
    assert main.main(["residuals", str(tmp_path / "nowhere"), "--sequence", str(sequence)]) == 1
    assert "no such run folder" in capsys.readouterr().err
    assert main.main(["residuals", str(run), "--sequence", str(sequence), "--outlier-px", "0"]) == 1
    capsys.readouterr()
    (sequence / "sim.json").write_text(
        json.dumps({"camera": {"fx": 400.0, "fy": 400.0, "cx": 300.0, "cy": 200.0}})
    )
    assert main.main(["residuals", str(run), "--sequence", str(sequence)]) == 0  # another camera: all off
    assert "warning: most matches are off" in capsys.readouterr().out
