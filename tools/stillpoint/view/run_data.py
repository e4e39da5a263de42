"""A finished stillpoint-slam output folder, read for looking at: run.json, the trajectories of
every map, the keyframes, map.ply and (when the run saved them) features.jsonl and masks/."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from evo.core.trajectory import PoseTrajectory3D

from stillpoint.errors import StillpointError
from stillpoint.io.json_files import load_json
from stillpoint.io.trajectory_files import read_tum

RUN_FORMAT = "stillpoint-run"
FEATURES_FORMAT = "stillpoint-features"
FEATURES_VERSION = 1
KEYFRAME_CENTRE_RGB = (255, 0, 0)  # map.ply: points grey, then keyframe centres red


@dataclass
class Camera:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    sensor: str  # rgbd or stereo
    rectified: bool  # stereo: false when the images are raw (features come from rectified ones)


@dataclass
class FrameFeatures:
    x: np.ndarray
    y: np.ndarray
    level: np.ndarray
    point: np.ndarray  # map point id per keypoint, -1 none
    t: float = float("nan")  # the frame's stamp [s]
    map: int = 0  # the atlas map the point ids belong to

    @property
    def tracked(self) -> np.ndarray:
        return self.point >= 0


@dataclass
class RunData:
    folder: Path
    record: dict
    camera: Camera
    trajectories: dict[str, PoseTrajectory3D]  # "main" (CameraTrajectory.txt), "map1", ...
    keyframes: PoseTrajectory3D | None
    map_points: np.ndarray  # (N, 3), the main map
    features: dict[int, FrameFeatures] = field(default_factory=dict)  # frame index -> features
    masks: Path | None = None

    @property
    def frames(self) -> list[dict]:
        return self.record.get("frames", [])


def _camera(record: dict, run_json: Path) -> Camera:
    try:
        config = yaml.safe_load(record.get("config") or "") or {}
        camera = config["camera"]
        return Camera(
            int(camera["width"]),
            int(camera["height"]),
            float(camera["fx"]),
            float(camera["fy"]),
            float(camera["cx"]),
            float(camera["cy"]),
            str(camera.get("type", "rgbd")),
            bool(camera.get("rectified", True)),
        )
    except (yaml.YAMLError, KeyError, TypeError, ValueError) as error:
        raise StillpointError(f"{run_json}: its 'config' has no usable camera section ({error})") from None


def _trajectory(path: Path) -> PoseTrajectory3D | None:
    if not path.is_file() or not path.read_text().strip():
        return None
    return read_tum(path)


def read_map_ply(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Map points and keyframe centres of stillpoint's ASCII map.ply."""
    if not path.is_file():
        return np.zeros((0, 3)), np.zeros((0, 3))
    lines = path.read_text().splitlines()
    try:
        end = lines.index("end_header")
        rows = np.array([[float(v) for v in line.split()] for line in lines[end + 1 :] if line.strip()])
    except ValueError as error:
        raise StillpointError(f"{path}: not stillpoint's ASCII map.ply ({error})") from None
    if rows.size == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    if rows.ndim != 2 or rows.shape[1] != 6:
        raise StillpointError(f"{path}: expected 'x y z red green blue' per vertex")
    centre = np.all(rows[:, 3:6] == KEYFRAME_CENTRE_RGB, axis=1)
    return rows[~centre, :3], rows[centre, :3]


def features_of(entry: dict) -> FrameFeatures:
    """The keypoint fields of a features.jsonl line or a --stream record (the same fields)."""
    return FrameFeatures(
        np.asarray(entry["x"], float),
        np.asarray(entry["y"], float),
        np.asarray(entry["level"], int),
        np.asarray(entry["point"], np.int64),
        float(entry.get("t", "nan")),
        int(entry.get("map", 0)),
    )


def read_features(path: Path) -> dict[int, FrameFeatures]:
    """features.jsonl (stillpoint-slam --save-features; docs/formats.md)."""
    lines = path.read_text().splitlines()
    try:
        header = json.loads(lines[0]) if lines else {}
    except json.JSONDecodeError:
        header = {}
    if header.get("format") != FEATURES_FORMAT:
        raise StillpointError(f"{path}: not a features file (first line must name '{FEATURES_FORMAT}')")
    if header.get("version") != FEATURES_VERSION:
        raise StillpointError(
            f"{path}: features version {header.get('version')}, this tool reads version {FEATURES_VERSION}"
        )
    frames = {}
    for number, line in enumerate(lines[1:], start=2):
        try:
            entry = json.loads(line)
            frames[int(entry["frame"])] = features_of(entry)
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as error:
            raise StillpointError(f"{path}:{number}: not a frame's features ({error})") from None
    return frames


def load_run(folder: Path) -> RunData:
    folder = Path(folder)
    if not folder.is_dir():
        raise StillpointError(f"{folder}: no such run folder (the --out of a stillpoint-slam run)")
    run_json = folder / "run.json"
    if not run_json.is_file():
        raise StillpointError(f"{folder}: no run.json here; is it the --out folder of a stillpoint-slam run?")
    record = load_json(run_json, "run.json")
    if not isinstance(record, dict) or record.get("format") != RUN_FORMAT:
        raise StillpointError(f"{run_json}: not a stillpoint-slam run record (format must be '{RUN_FORMAT}')")
    trajectories = {}
    if (main := _trajectory(folder / "CameraTrajectory.txt")) is not None:
        trajectories["main"] = main
    for other in sorted(folder.glob("CameraTrajectory_map*.txt")):
        if (trajectory := _trajectory(other)) is not None:
            trajectories[other.stem.removeprefix("CameraTrajectory_")] = trajectory
    points, _ = read_map_ply(folder / "map.ply")
    features_file = folder / "features.jsonl"
    return RunData(
        folder,
        record,
        _camera(record, run_json),
        trajectories,
        _trajectory(folder / "KeyFrameTrajectory.txt"),
        points,
        read_features(features_file) if features_file.is_file() else {},
        folder / "masks" if (folder / "masks").is_dir() else None,
    )
