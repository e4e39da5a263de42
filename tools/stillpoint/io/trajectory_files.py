"""Trajectory files (TUM, KITTI, EuRoC csv) read into evo trajectories, with strict checks.

evo's own readers accept almost anything numpy can parse; ours reject what would make a metric
meaningless and say where: malformed lines (with line numbers), non-finite numbers, non-unit
quaternions, unsorted or duplicate timestamps, empty files. The arrays handed to evo are built
the way evo's readers build them, so metrics agree with `evo_ape` / `evo_rpe` bit for bit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from evo.core.trajectory import PosePath3D, PoseTrajectory3D

from stillpoint.errors import StillpointError, warn

FORMATS = ("auto", "tum", "kitti", "euroc")
UNIT_QUATERNION_TOLERANCE = 1e-3  # |q| may deviate this much from 1 (rounded files)
NANOSECONDS = 1e9


class TrajectoryFileError(StillpointError):
    """A trajectory file that cannot be used, with the file and line in the message."""


def _rows(path: Path, separator: str | None) -> list[tuple[int, list[str]]]:
    """Non-empty, non-comment lines as (line number, fields)."""
    if not path.is_file():
        raise TrajectoryFileError(f"{path}: no such file")
    rows = []
    with path.open() as stream:
        for number, line in enumerate(stream, start=1):
            text = line.strip()
            if not text or text.startswith("#"):
                continue
            fields = text.split(separator) if separator else text.split()
            rows.append((number, [field.strip() for field in fields]))
    if not rows:
        raise TrajectoryFileError(f"{path}: the file has no poses")
    return rows


def _numbers(path: Path, number: int, fields: list[str], expected: int, layout: str) -> list[float]:
    if len(fields) != expected:
        raise TrajectoryFileError(
            f"{path}:{number}: expected {expected} values ({layout}), got {len(fields)}"
        )
    values = []
    for field in fields:
        try:
            value = float(field)
        except ValueError:
            raise TrajectoryFileError(f"{path}:{number}: '{field}' is not a number") from None
        if not math.isfinite(value):
            raise TrajectoryFileError(f"{path}:{number}: '{field}' is not a finite number")
        values.append(value)
    return values


def _check_quaternion(path: Path, number: int, quaternion: list[float]) -> None:
    norm = math.sqrt(sum(q * q for q in quaternion))
    if abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE:
        raise TrajectoryFileError(f"{path}:{number}: quaternion is not of unit length (|q| = {norm:.6f})")


def _check_increasing(path: Path, numbers: list[int], stamps: np.ndarray, allow_duplicates: bool) -> None:
    steps = np.diff(stamps)
    bad = np.flatnonzero(steps < 0 if allow_duplicates else steps <= 0)
    repeats = np.flatnonzero(steps == 0)
    if allow_duplicates and repeats.size and not bad.size:
        first = int(repeats[0]) + 1
        warn(
            f"{path}: {repeats.size} timestamp(s) repeat an earlier one (first on line {numbers[first]}: "
            f"{float(stamps[first])!r}); all poses are kept, as evo does, and evo's association by time "
            "pairs each pose of the other trajectory with one of them (--strict-stamps makes this an error)"
        )
    if bad.size:
        i = int(bad[0]) + 1
        if steps[bad[0]] == 0:
            raise TrajectoryFileError(
                f"{path}:{numbers[i]}: timestamp {float(stamps[i])!r} repeats the one on line "
                f"{numbers[i - 1]} with another pose (--strict-stamps is set; without it both are kept, "
                "as evo does; the official TUM fr2/desk ground truth has one such pair)"
            )
        raise TrajectoryFileError(
            f"{path}:{numbers[i]}: timestamp {float(stamps[i])!r} is earlier than the one on line "
            f"{numbers[i - 1]} (timestamps must increase)"
        )


def read_tum(path: Path, allow_duplicates: bool = True) -> PoseTrajectory3D:
    """TUM: `t tx ty tz qx qy qz qw` per line."""
    path = Path(path)
    rows = _rows(path, None)
    numbers = [number for number, _ in rows]
    mat = np.array([_numbers(path, n, fields, 8, "t tx ty tz qx qy qz qw") for n, fields in rows])
    for (number, _), row in zip(rows, mat):
        _check_quaternion(path, number, list(row[4:8]))
    stamps = mat[:, 0]
    _check_increasing(path, numbers, stamps, allow_duplicates)
    quaternions_wxyz = np.roll(mat[:, 4:8], 1, axis=1)
    return PoseTrajectory3D(mat[:, 1:4], quaternions_wxyz, stamps)


def read_euroc(path: Path, allow_duplicates: bool = True) -> PoseTrajectory3D:
    """EuRoC / ASL state csv: `t_ns, px, py, pz, qw, qx, qy, qz, ...` (extra columns ignored)."""
    path = Path(path)
    rows = _rows(path, ",")
    parsed = []
    for number, fields in rows:
        if len(fields) < 8:
            raise TrajectoryFileError(
                f"{path}:{number}: expected at least 8 comma-separated values, got {len(fields)}"
            )
        parsed.append(_numbers(path, number, fields[:8], 8, "t_ns, p_xyz, q_wxyz"))
    mat = np.array(parsed)
    for (number, _), row in zip(rows, mat):
        _check_quaternion(path, number, list(row[4:8]))
    stamps = mat[:, 0] / NANOSECONDS
    _check_increasing(path, [n for n, _ in rows], stamps, allow_duplicates)
    return PoseTrajectory3D(mat[:, 1:4], mat[:, 4:8], stamps)


def read_kitti(path: Path, allow_duplicates: bool = True) -> PosePath3D:
    """KITTI: 12 numbers per line, the row-major 3x4 pose; no timestamps."""
    path = Path(path)
    rows = _rows(path, None)
    poses = []
    for number, fields in rows:
        values = _numbers(path, number, fields, 12, "row-major 3x4 pose")
        pose = np.eye(4)
        pose[:3, :4] = np.array(values).reshape(3, 4)
        rotation = pose[:3, :3]
        if np.abs(rotation @ rotation.T - np.eye(3)).max() > UNIT_QUATERNION_TOLERANCE:
            raise TrajectoryFileError(f"{path}:{number}: the 3x3 block is not a rotation")
        poses.append(pose)
    return PosePath3D(poses_se3=poses)


def detect_format(path: Path) -> str:
    """By content: a csv with commas is EuRoC, 12 fields KITTI, 8 fields TUM."""
    number, fields = _rows(Path(path), None)[0]
    first = Path(path).read_text().split("\n")[number - 1]
    if "," in first:
        return "euroc"
    if len(fields) == 12:
        return "kitti"
    if len(fields) == 8:
        return "tum"
    raise TrajectoryFileError(
        f"{path}:{number}: cannot tell the format: {len(fields)} fields "
        "(TUM has 8, KITTI 12, EuRoC csv uses commas)"
    )


def read_trajectory(path: Path, file_format: str = "auto", allow_duplicates: bool = True) -> PosePath3D:
    path = Path(path)
    if file_format not in FORMATS:
        raise StillpointError(
            f"unknown trajectory format '{file_format}'; expected one of {', '.join(FORMATS)}"
        )
    chosen = detect_format(path) if file_format == "auto" else file_format
    reader = {"tum": read_tum, "kitti": read_kitti, "euroc": read_euroc}[chosen]
    return reader(path, allow_duplicates)
