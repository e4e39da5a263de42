"""What the Python tools need to know about dataset folders: their frame timestamps and their
ground truth. (Reading the images is the C++ readers' job.)"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from stillpoint.errors import StillpointError

NANOSECONDS = 1e9


def _first_column(path: Path, separator: str | None = None) -> list[str]:
    values = []
    for line in path.read_text().splitlines():
        text = line.strip()
        if text and not text.startswith("#"):
            values.append(text.split(separator)[0].strip())
    return values


def _parse_seconds(path: Path, values: list[str], scale: float = 1.0) -> np.ndarray:
    try:
        return np.array([float(v) for v in values]) / scale
    except ValueError as error:
        raise StillpointError(f"{path}: not a list of timestamps ({error})") from None


def frame_timestamps(path: Path) -> np.ndarray:
    """Frame times [s] of a dataset folder (TUM rgb.txt, EuRoC cam0, KITTI times.txt, our
    frames.txt) or of such a list file."""
    path = Path(path)
    if path.is_dir():
        for candidate, kind in (
            (path / "dataset.yaml", "stillpoint"),
            (path / "rgb.txt", "list"),
            (path / "mav0" / "cam0" / "data.csv", "csv"),
            (path / "times.txt", "list"),
        ):
            if candidate.is_file():
                if kind == "stillpoint":
                    manifest = yaml.safe_load(candidate.read_text()) or {}
                    return frame_timestamps(path / manifest.get("frames", "frames.txt"))
                return frame_timestamps(candidate)
        raise StillpointError(
            f"{path}: no frame list found (rgb.txt, mav0/cam0/data.csv, times.txt, dataset.yaml)"
        )
    if not path.is_file():
        raise StillpointError(f"{path}: no such file")
    if path.suffix == ".csv":
        return _parse_seconds(path, _first_column(path, ","), NANOSECONDS)
    return _parse_seconds(path, _first_column(path))


def find_groundtruth(dataset: Path) -> Path | None:
    """The ground-truth trajectory file of a dataset folder, when it has one."""
    dataset = Path(dataset)
    manifest = dataset / "dataset.yaml"
    if manifest.is_file():
        listed = (yaml.safe_load(manifest.read_text()) or {}).get("groundtruth")
        return dataset / listed if listed and (dataset / listed).is_file() else None
    for candidate in (
        dataset / "groundtruth.txt",
        dataset / "mav0" / "state_groundtruth_estimate0" / "data.csv",
    ):
        if candidate.is_file():
            return candidate
    return None


def listed_images(
    path: Path, root: Path, separator: str | None = None, scale: float = 1.0
) -> list[tuple[float, Path]]:
    """(time [s], image path under root) per line of a 'timestamp image' list (TUM rgb.txt /
    depth.txt, EuRoC data.csv with separator ',' and scale 1e9)."""
    frames = []
    for line in path.read_text().splitlines():
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        fields = [field.strip() for field in text.split(separator)]
        if len(fields) < 2:
            raise StillpointError(f"{path}: '{text}' is not 'timestamp image'")
        try:
            stamp = float(fields[0]) / scale
        except ValueError:
            raise StillpointError(f"{path}: '{fields[0]}' is not a timestamp") from None
        frames.append((stamp, root / fields[1]))
    return frames


def frame_images(dataset: Path) -> list[tuple[float, Path]]:
    """(time [s], colour or left image) per frame listed by a dataset folder, in its order: our
    layout's frames.txt, TUM rgb.txt, EuRoC cam0, KITTI image_0."""
    dataset = Path(dataset)
    manifest = dataset / "dataset.yaml"
    if manifest.is_file():
        listed = (yaml.safe_load(manifest.read_text()) or {}).get("frames", "frames.txt")
        return listed_images(dataset / listed, dataset, None, 1.0)
    if (dataset / "rgb.txt").is_file():
        return listed_images(dataset / "rgb.txt", dataset, None, 1.0)
    euroc = dataset / "mav0" / "cam0"
    if (euroc / "data.csv").is_file():
        return listed_images(euroc / "data.csv", euroc / "data", ",", NANOSECONDS)
    if (dataset / "times.txt").is_file():
        stamps = frame_timestamps(dataset / "times.txt")
        return [(float(t), dataset / "image_0" / f"{i:06d}.png") for i, t in enumerate(stamps)]
    raise StillpointError(
        f"{dataset}: no frame list found (rgb.txt, mav0/cam0/data.csv, times.txt, dataset.yaml)"
    )
