"""ORB-SLAM2/3 settings files (OpenCV `%YAML:1.0`) to stillpoint-slam configs.

Both formats ORB-SLAM users have: the pre-1.0 keys (`Camera.fx`, `Camera.bf`, `ThDepth`,
`DepthMapFactor`, ORB-SLAM2's `LEFT.K`/`LEFT.D`/`LEFT.R`/`LEFT.P` stereo rectification, ORB-SLAM3's
`Camera2.*` + `Tlr`) and the 1.0 keys (`File.version: "1.0"`, `Camera1.*`, `Camera2.*`,
`Stereo.T_c1_c2`, `Stereo.b`, `Stereo.ThDepth`, `RGBD.DepthMapFactor`). The file is read with
OpenCV's own FileStorage (it understands `!!opencv-matrix`); matrices stored as `dt: f` are read
as doubles, so the digits in the file are kept (ORB-SLAM itself rounds them to float).

Every key of the file ends in one of three places: mapped to a config key (and named in the
output's comments), kept as a comment for a feature to come (IMU noise: the inertial mode), or
listed as not mapped with the reason. Nothing is dropped silently. The file does not say which
sensor it is for (ORB-SLAM picks that by executable), so the sensor is inferred from its keys
(a depth factor: rgbd; a second camera or a baseline: stereo; else one camera) or given.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stillpoint.bag.camera_info import right_from_rectification
from stillpoint.errors import StillpointError

SENSORS = ("rgbd", "stereo", "monocular")
DISTORTION = ("k1", "k2", "p1", "p2", "k3")
INTRINSICS = ("fx", "fy", "cx", "cy")
#: ORB extractor keys (same in both formats) → the `orb` section.
ORB_KEYS = {
    "ORBextractor.nFeatures": ("n_features", int),
    "ORBextractor.scaleFactor": ("scale_factor", float),
    "ORBextractor.nLevels": ("levels", int),
    "ORBextractor.iniThFAST": ("ini_fast", int),
    "ORBextractor.minThFAST": ("min_fast", int),
}
#: Key prefixes that have no counterpart, with the reason given for each.
NOT_MAPPED = {
    "Viewer.": "Stillpoint has no built-in viewer",
    "System.": "ORB-SLAM system switches (atlas files, far-point culling) have no counterpart",
    "Camera.RGB": "Stillpoint reads image files with OpenCV, whose colour order is always BGR",
    "Camera.newWidth": "Stillpoint does not resize input images; run on images of the calibrated size",
    "Camera.newHeight": "Stillpoint does not resize input images; run on images of the calibrated size",
    "Loop.": "loop-closing tuning; Stillpoint's is in its `loop` section",
}
IMU_PREFIX = "IMU."
SUPPORTED_MODELS = ("PinHole", "Rectified")


@dataclass
class Imported:
    """The config sections built from a settings file, and what became of each of its keys."""

    format: str
    sensor: str
    config: dict
    mapped: dict[str, str] = field(default_factory=dict)  # settings key -> config key(s)
    kept: dict[str, str] = field(default_factory=dict)  # settings key -> its value, as a comment
    unmapped: dict[str, str] = field(default_factory=dict)  # settings key -> why


def _node_value(node):
    if node.isMap():
        matrix = node.mat()
        if matrix is None:
            return {key: _node_value(node.getNode(key)) for key in node.keys()}  # noqa: SIM118 (a cv2.FileNode)
        return np.asarray(matrix, dtype=float)
    if node.isSeq():
        return [_node_value(node.at(i)) for i in range(node.size())]
    if node.isString():
        return node.string()
    if node.isInt():
        return int(node.real())
    if node.isReal():
        return float(node.real())
    return None


def read_settings(path: Path) -> dict:
    """Every top-level key of an OpenCV YAML settings file (matrices as float64 arrays)."""
    import cv2

    path = Path(path)
    if not path.is_file():
        raise StillpointError(f"{path}: no such settings file")
    text = path.read_text(errors="replace")
    if not text.lstrip().startswith("%YAML"):
        raise StillpointError(
            f"{path}: not an ORB-SLAM settings file (they start with '%YAML:1.0', OpenCV's YAML)"
        )
    # dt: f matrices would be parsed into float32; as doubles the file's digits survive.
    text = re.sub(r"(\bdt:\s*)f\b", r"\1d", text)
    with tempfile.NamedTemporaryFile("w", suffix=".yaml") as copy:
        copy.write(text)
        copy.flush()
        try:
            storage = cv2.FileStorage(copy.name, cv2.FILE_STORAGE_READ)
        except (cv2.error, SystemError) as error:  # a parse error surfaces as either
            cause = error.__cause__ or error.__context__ or error
            raise StillpointError(f"{path}: OpenCV cannot parse it ({str(cause).strip()})") from None
        try:
            if not storage.isOpened():
                raise StillpointError(f"{path}: OpenCV cannot open it as a settings file")
            root = storage.root()
            return {key: _node_value(root.getNode(key)) for key in root.keys()}  # noqa: SIM118 (a cv2.FileNode)
        finally:
            storage.release()


class _Reader:
    """Takes keys out of the settings, recording where each went."""

    def __init__(self, path: Path, settings: dict, result: Imported):
        self.path, self.settings, self.result = path, settings, result

    def has(self, key: str) -> bool:
        return key in self.settings

    def number(self, key: str, target: str, required: bool = True) -> float | None:
        if key not in self.settings:
            if required:
                raise StillpointError(f"{self.path}: {key} is missing (needed for {target})")
            return None
        value = self.settings[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise StillpointError(f"{self.path}: {key} is {value!r}; expected a number (for {target})")
        self.result.mapped[key] = target
        return value

    def matrix(self, key: str, shape: tuple[int, int], target: str) -> np.ndarray:
        value = self.settings.get(key)
        if not isinstance(value, np.ndarray):
            raise StillpointError(
                f"{self.path}: {key} is missing or not an !!opencv-matrix (needed for {target})"
            )
        if value.size != shape[0] * shape[1]:
            raise StillpointError(
                f"{self.path}: {key} has {value.size} values; expected a {shape[0]}x{shape[1]} matrix"
            )
        self.result.mapped[key] = target
        return value.reshape(shape)

    def pinhole(self, prefix: str, target: str) -> dict:
        """fx fy cx cy and k1 k2 p1 p2 k3 (missing distortion terms are 0) of `prefix`."""
        values = {name: self.number(f"{prefix}.{name}", f"{target}.{name}") for name in INTRINSICS}
        for name in DISTORTION:
            value = self.number(f"{prefix}.{name}", f"{target}.{name}", required=False)
            values[name] = 0.0 if value is None else value
        return values


def _k_and_d(reader: _Reader, side: str, target: str) -> dict:
    k = reader.matrix(f"{side}.K", (3, 3), f"{target} fx fy cx cy")
    d = reader.settings.get(f"{side}.D")
    if not isinstance(d, np.ndarray):
        raise StillpointError(f"{reader.path}: {side}.D is missing (the {side.lower()} distortion)")
    coefficients = [float(v) for v in d.ravel()]
    if any(coefficients[5:]):
        raise StillpointError(
            f"{reader.path}: {side}.D has {len(coefficients)} coefficients with k4.. not zero; "
            "Stillpoint models k1 k2 p1 p2 k3"
        )
    reader.result.mapped[f"{side}.D"] = f"{target} k1 k2 p1 p2 k3"
    coefficients = (coefficients + [0.0] * 5)[:5]
    return {
        "fx": float(k[0, 0]),
        "fy": float(k[1, 1]),
        "cx": float(k[0, 2]),
        "cy": float(k[1, 2]),
        **dict(zip(DISTORTION, coefficients)),
    }


def _detect_sensor(settings: dict, version: str) -> str:
    depth_key = "RGBD.DepthMapFactor" if version == "1.0" else "DepthMapFactor"
    if depth_key in settings:
        return "rgbd"
    stereo_keys = ("Camera2.fx", "LEFT.K", "Stereo.b", "Stereo.T_c1_c2", "Tlr", "Camera.bf")
    if any(key in settings for key in stereo_keys) or settings.get("Camera.type") == "Rectified":
        return "stereo"
    return "monocular"


def _size_and_rate(reader: _Reader, camera: dict, size: tuple[int, int] | None) -> None:
    for name, index in (("width", 0), ("height", 1)):
        value = None
        for key in (f"Camera.{name}", f"LEFT.{name}"):
            if value is None and reader.has(key):
                value = reader.number(key, f"camera.{name}")
        if value is None and size is None:
            raise StillpointError(
                f"{reader.path}: Camera.{name} is missing (ORB-SLAM2 files often leave the image size "
                "out): give it with --size WIDTHxHEIGHT"
            )
        if size is not None:
            if value is not None and int(value) != size[index]:
                raise StillpointError(
                    f"{reader.path}: Camera.{name} is {int(value)} but --size says {size[index]}"
                )
            value = size[index]
        camera[name] = int(value)
    for side in ("LEFT", "RIGHT"):  # ORB-SLAM2 stereo files repeat the size per side
        for name in ("width", "height"):
            key = f"{side}.{name}"
            if reader.has(key) and int(reader.number(key, f"camera.{name} (the same)")) != camera[name]:
                raise StillpointError(
                    f"{reader.path}: {key} is {reader.settings[key]} but the image {name} is {camera[name]}"
                )
    fps = reader.number("Camera.fps", "camera.fps", required=False)
    if fps is not None:
        camera["fps"] = float(fps)


def _stereo_camera(reader: _Reader, version: str, camera: dict, model: str) -> None:
    settings = reader.settings
    fx_key = "Camera1.fx" if version == "1.0" else "Camera.fx"
    if "LEFT.K" in settings:  # ORB-SLAM2: raw pair + its rectification
        camera.update(_k_and_d(reader, "LEFT", "camera"))
        right = _k_and_d(reader, "RIGHT", "camera.right")
        r1 = reader.matrix("LEFT.R", (3, 3), "camera.right_from_left")
        r2 = reader.matrix("RIGHT.R", (3, 3), "camera.right_from_left")
        p2 = reader.matrix("RIGHT.P", (3, 4), "camera.right_from_left (baseline)")
        reader.matrix("LEFT.P", (3, 4), "the rectified camera, which Stillpoint computes itself")
        baseline = -p2[0, 3] / p2[0, 0]
        for key in (
            "Camera.fx",
            "Camera.fy",
            "Camera.cx",
            "Camera.cy",
            "Camera.bf",
            *_distortion_keys("Camera"),
        ):
            if key in settings:
                reader.result.mapped[key] = (
                    "the rectified camera (Stillpoint rectifies from LEFT/RIGHT itself)"
                )
        camera.update(
            rectified=False, right=right, right_from_left=_flat(right_from_rectification(r1, r2, baseline))
        )
        return
    second = "Camera2" if "Camera2.fx" in settings else None
    extrinsics = "Stereo.T_c1_c2" if version == "1.0" else "Tlr"
    if second and model == "PinHole":  # ORB-SLAM3: two calibrated cameras + T between them
        first = "Camera1" if version == "1.0" else "Camera"
        camera.update(reader.pinhole(first, "camera"))
        right = reader.pinhole(second, "camera.right")
        t_lr = reader.matrix(extrinsics, (4, 4), "camera.right_from_left (inverted)")
        if reader.has("Camera.bf"):
            reader.result.mapped["Camera.bf"] = "not needed: the baseline follows from " + extrinsics
        camera.update(rectified=False, right=right, right_from_left=_flat(np.linalg.inv(t_lr)))
        return
    camera.update(reader.pinhole("Camera1" if version == "1.0" else "Camera", "camera"))
    if version == "1.0":
        baseline = reader.number("Stereo.b", "camera.baseline")
    else:
        baseline = reader.number("Camera.bf", "camera.baseline (bf / fx)") / reader.settings[fx_key]
    camera.update(rectified=True, baseline=float(baseline))


def _distortion_keys(prefix: str) -> list[str]:
    return [f"{prefix}.{name}" for name in DISTORTION]


def _flat(matrix: np.ndarray) -> list[float]:
    return [float(v) for v in np.asarray(matrix, dtype=float).ravel()]


def _rgbd_camera(reader: _Reader, version: str, camera: dict) -> None:
    prefix = "Camera1" if version == "1.0" else "Camera"
    camera.update(reader.pinhole(prefix, "camera"))
    factor_key = "RGBD.DepthMapFactor" if version == "1.0" else "DepthMapFactor"
    camera["depth_factor"] = float(reader.number(factor_key, "camera.depth_factor"))
    if version == "1.0" and reader.has("Stereo.b"):
        camera["virtual_baseline"] = float(reader.number("Stereo.b", "camera.virtual_baseline"))
    elif reader.has("Camera.bf"):
        camera["virtual_baseline"] = (
            float(reader.number("Camera.bf", "camera.virtual_baseline (bf / fx)")) / camera["fx"]
        )


def _close_depth(reader: _Reader, version: str, sensor: str, config: dict) -> None:
    key = "Stereo.ThDepth" if version == "1.0" else "ThDepth"
    if not reader.has(key):
        return
    value = reader.settings[key]
    if sensor == "stereo":
        config.setdefault("tracking", {})["close_depth_baselines"] = float(
            reader.number(key, "tracking.close_depth_baselines")
        )
        return
    camera = config["camera"]
    if sensor == "rgbd" and camera.get("virtual_baseline"):
        # ORB-SLAM's RGB-D split in metres: ThDepth virtual baselines
        config.setdefault("tracking", {})["rgbd_close_depth"] = (
            float(reader.number(key, "tracking.rgbd_close_depth (ThDepth x virtual baseline)"))
            * camera["virtual_baseline"]
        )
        return
    reader.result.unmapped[key] = (
        f"{value}: one camera has no close/far split"
        if sensor != "rgbd"
        else f"{value}: without Camera.bf or Stereo.b there is no baseline to turn it into metres"
    )


def import_settings(path: Path, sensor: str | None = None, size: tuple[int, int] | None = None) -> Imported:
    """The stillpoint-slam config sections for an ORB-SLAM settings file."""
    path = Path(path)
    settings = read_settings(path)
    version = "1.0" if str(settings.get("File.version", "")) == "1.0" else "pre-1.0"
    model = str(settings.get("Camera.type", "PinHole"))
    if model not in SUPPORTED_MODELS:
        raise StillpointError(
            f"{path}: Camera.type is '{model}'; Stillpoint's camera is a pinhole with k1 k2 p1 p2 k3 "
            f"distortion ({' or '.join(SUPPORTED_MODELS)}): a fisheye (KannalaBrandt8) calibration "
            "does not map"
        )
    if sensor is not None and sensor not in SENSORS:
        raise StillpointError(f"--sensor {sensor}: expected one of {', '.join(SENSORS)}")
    sensor = sensor or _detect_sensor(settings, version)
    result = Imported(f"ORB-SLAM {'3 (1.0)' if version == '1.0' else '2/3 (pre-1.0)'}", sensor, {})
    for key, meaning in (("File.version", "which key set is read"), ("Camera.type", "camera: pinhole")):
        if key in settings:
            result.mapped[key] = meaning
    reader = _Reader(path, settings, result)
    camera: dict = {"type": sensor}
    _size_and_rate(reader, camera, size)
    if sensor == "stereo":
        _stereo_camera(reader, version, camera, model)
    elif sensor == "rgbd":
        _rgbd_camera(reader, version, camera)
    else:
        camera.update(reader.pinhole("Camera1" if version == "1.0" else "Camera", "camera"))
    result.config = {"camera": camera}
    _close_depth(reader, version, sensor, result.config)
    orb = {}
    for key, (name, kind) in ORB_KEYS.items():
        if reader.has(key):
            orb[name] = kind(reader.number(key, f"orb.{name}"))
    if orb:
        result.config["orb"] = orb
    _sort_remaining(settings, result)
    return result


def _sort_remaining(settings: dict, result: Imported) -> None:
    """Every key not mapped yet: kept (IMU), not mapped with a reason, or not mapped as unknown."""
    for key, value in settings.items():
        if key in result.mapped or key in result.unmapped:
            continue
        if key.startswith(IMU_PREFIX):
            result.kept[key] = _text(value)
            continue
        reason = next((why for prefix, why in NOT_MAPPED.items() if key.startswith(prefix)), None)
        result.unmapped[key] = reason or f"{_text(value)}: no Stillpoint counterpart known"


def _text(value) -> str:
    if isinstance(value, np.ndarray):
        return "[" + ", ".join(repr(float(v)) for v in value.ravel()) + "]"
    return repr(value)


def config_text(imported: Imported, source: Path, out: Path, layout: str = "auto") -> str:
    """The commented stillpoint-slam config: what each settings key became, then the sections."""
    from stillpoint.io.camera_configs import (
        DEFAULT_MODEL,
        default_model,
        dump_config,
        dynamic_section,
        place_section,
    )

    lines = [
        f"# Imported by `stillpoint config import` from {source}",
        f"# ({imported.format} settings, read as {imported.sensor}). Settings key -> config key:",
        *(f"#   {key} -> {target}" for key, target in imported.mapped.items()),
        "# camera.depth_near / depth_far are Stillpoint's defaults: ORB-SLAM settings have no depth range.",
    ]
    if imported.kept:
        lines.append("# Kept for the inertial mode to come (stillpoint-slam does not read them yet):")
        lines += [f"#   {key}: {value}" for key, value in imported.kept.items()]
    if imported.unmapped:
        lines.append("# Not mapped:")
        lines += [f"#   {key}: {why}" for key, why in imported.unmapped.items()]
    body = dump_config({"dataset": {"layout": layout}, **imported.config})
    reason = f"{DEFAULT_MODEL} not found in the shared models folder (../shared/models or $STILLPOINT_SHARED)"
    folder = Path(out).parent
    return (
        "\n".join(lines)
        + "\n"
        + body
        + dynamic_section(folder, default_model(), reason)
        + place_section(folder)
    )
