"""`stillpoint bag convert`: a bag's camera topics to a dataset folder, streamed.

RGB-D goes to the TUM layout (rgb/, depth/, rgb.txt, depth.txt), stereo to Stillpoint's layout
(left/, right/, frames.txt, dataset.yaml), one camera without depth to Stillpoint's layout as a
monocular dataset (rgb/, frames.txt "timestamp image", dataset.yaml `sensor: monocular`; SLAM
refuses it until a monocular mode exists, --dry-run checks it). All get camera.yaml, a
stillpoint-slam config for the written dataset: made from camera_info, or from --config with what
depends on the written dataset set to it (dataset.layout, the depth unit, the image size when the
config leaves it out, paths rebased to the new folder), groundtruth.txt when --gt is given (TUM
format) and imu.csv for --imu (EuRoC columns).

Everything that can be checked before a message is read is checked first (`Conversion`): the
arguments, the topics' presence and types against what each role needs, the config's camera type;
the first image's size is checked against the config's as soon as it arrives. Frames are written as
they are read, so memory stays bounded whatever the bag's size; stereo halves wait for their
partner in a bounded buffer. The output folder appears only when the conversion completed.
"""

from __future__ import annotations

import json
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from stillpoint.bag.camera_info import monocular_config, rgbd_config, stereo_config
from stillpoint.bag.images import Depth, decode_colour, decode_depth
from stillpoint.bag.reader import BagError, BagMessage, TopicInfo, message_stamp_ns, open_bag
from stillpoint.errors import StillpointError
from stillpoint.io.atomic import atomic_directory
from stillpoint.io.camera_configs import (
    DEFAULT_MODEL,
    default_model,
    dump_config,
    dynamic_section,
    place_section,
    rebase_config_paths,
)
from stillpoint.io.yaml_files import load_yaml, parse_yaml

STEREO_PENDING_LIMIT = 64  # unpaired stereo halves kept while waiting for their partner
IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
CAMERA_INFO_TYPES = ("sensor_msgs/msg/CameraInfo",)
IMU_TYPES = ("sensor_msgs/msg/Imu",)
POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/TransformStamped", "nav_msgs/msg/Odometry")
TF_TYPES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")  # ROS 2 / ROS 1 (TUM bags use tf/tfMessage)

#: What each role accepts (message types are known from the bag's metadata before any message is
#: read) and how to say it. Depth's CompressedImage must be image_transport's compressedDepth; its
#: format string is only known per message and is checked there.
ROLES = {
    "rgb": (IMAGE_TYPES, "a colour image"),
    "depth": (IMAGE_TYPES, "a depth image (Image 16UC1/mono16/32FC1 or a compressedDepth CompressedImage)"),
    "left": (IMAGE_TYPES, "a left image"),
    "right": (IMAGE_TYPES, "a right image"),
    "camera_info": (CAMERA_INFO_TYPES, "a camera calibration"),
    "left_info": (CAMERA_INFO_TYPES, "the left camera's calibration"),
    "right_info": (CAMERA_INFO_TYPES, "the right camera's calibration"),
    "gt": (POSE_TYPES + TF_TYPES, "a ground-truth pose"),
    "imu": (IMU_TYPES, "IMU samples"),
}
IMAGE_ROLES = ("rgb", "depth", "left", "right")
INFO_ROLES = ("camera_info", "left_info", "right_info")
#: The dataset layout written for each sensor.
LAYOUTS = {"rgbd": "tum", "stereo": "stillpoint", "monocular": "stillpoint"}

PRESETS = {
    "tum": {
        "rgb": "/camera/rgb/image_color",
        "depth": "/camera/depth/image",
        "camera_info": "/camera/rgb/camera_info",
        "gt": "/tf",
        "gt_frames": ("/world", "/kinect"),
        "imu": "/imu",
    },
    "zed2i": {
        "left": "/zed2i/zed_node/left/image_rect_color",
        "right": "/zed2i/zed_node/right/image_rect_color",
        "left_info": "/zed2i/zed_node/left/camera_info",
        "right_info": "/zed2i/zed_node/right/camera_info",
        "gt": "/zed2i/zed_node/odom",
        "imu": "/zed2i/zed_node/imu/data",
    },
    "realsense": {
        "rgb": "/camera/color/image_raw",
        "depth": "/camera/aligned_depth_to_color/image_raw",
        "camera_info": "/camera/color/camera_info",
        "imu": "/camera/imu",
    },
}


def flag(role: str) -> str:
    return "--" + role.replace("_", "-")


@dataclass
class ConvertRequest:
    bag: Path
    out: Path
    rgb: str | None = None
    depth: str | None = None
    camera_info: str | None = None
    left: str | None = None
    right: str | None = None
    left_info: str | None = None
    right_info: str | None = None
    gt: str | None = None
    gt_frames: tuple[str, str] | None = None  # (parent, child) for a /tf ground truth
    imu: str | None = None
    config: Path | None = None  # use this stillpoint-slam config instead of camera_info
    receive_time: bool = False  # timestamps from the bag's record time instead of header stamps
    preset: str | None = None
    optional: set[str] = field(default_factory=set)  # preset topics that may be absent

    def apply_preset(self) -> None:
        if self.preset is None:
            return
        if self.preset not in PRESETS:
            raise StillpointError(f"unknown preset '{self.preset}'; expected one of {', '.join(PRESETS)}")
        for key, value in PRESETS[self.preset].items():
            if getattr(self, key) is None:
                setattr(self, key, value)
                if key in ("gt", "gt_frames", "imu", "camera_info", "left_info", "right_info"):
                    self.optional.add(key)

    @property
    def stereo(self) -> bool:
        return self.left is not None or self.right is not None

    @property
    def sensor(self) -> str:
        """rgbd, stereo or monocular (one colour camera without depth)."""
        if self.stereo:
            return "stereo"
        return "rgbd" if self.depth else "monocular"


@dataclass
class Summary:
    frames: int = 0
    dropped: dict[str, int] = field(default_factory=dict)
    poses: int = 0
    imu_samples: int = 0
    clipped_depth_pixels: int = 0

    def drop(self, reason: str) -> None:
        self.dropped[reason] = self.dropped.get(reason, 0) + 1


def stamp_text(ns: int) -> str:
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def _check_sensor_arguments(request: ConvertRequest) -> None:
    if request.stereo and (request.rgb or request.depth):
        raise StillpointError(
            "give either --rgb/--depth (one camera, RGB-D) or --left/--right (stereo), not both"
        )
    if request.stereo and not (request.left and request.right):
        given, missing = ("--left", "--right") if request.left else ("--right", "--left")
        raise StillpointError(
            f"{given} without {missing}: stereo needs both; a bag with one camera converts with --rgb TOPIC"
        )
    if not request.stereo and not request.rgb:
        raise StillpointError(
            "give --rgb (one camera), --rgb and --depth (RGB-D) or --left and --right (stereo), or a --preset"
        )


def _check_distinct_topics(request: ConvertRequest) -> None:
    """Each image and each calibration role needs its own topic (a stereo pair is two cameras)."""
    for group in (IMAGE_ROLES, INFO_ROLES):
        seen: dict[str, str] = {}
        for role in group:
            topic = getattr(request, role)
            if topic is None:
                continue
            if topic in seen:
                first = seen[topic]
                raise StillpointError(
                    f"{flag(first)} and {flag(role)} are the same topic {topic}: "
                    f"{first.split('_')[0]} and {role.split('_')[0]} must come from two topics"
                )
            seen[topic] = role


def _check_calibration_arguments(request: ConvertRequest) -> None:
    if request.config is not None:
        return
    if request.stereo and not (request.left_info and request.right_info):
        raise StillpointError(
            "stereo without camera_info: give --left-info and --right-info, or --config FILE"
        )
    if not request.stereo and not request.camera_info:
        kind = "depth" if request.depth else "a camera"
        raise StillpointError(
            f"{kind} without camera_info: give --camera-info TOPIC or --config FILE "
            "(a stillpoint-slam config with the camera)"
        )


def check_request(request: ConvertRequest) -> None:
    """The arguments alone, before the bag is opened."""
    request.apply_preset()
    _check_sensor_arguments(request)
    _check_distinct_topics(request)
    _check_calibration_arguments(request)


def _check_topics(request: ConvertRequest, topics: dict[str, TopicInfo]) -> None:
    """Every requested topic is in the bag, has messages and has a type its role accepts."""
    available = ", ".join(f"{name} ({info.msgtype}, {info.count})" for name, info in sorted(topics.items()))
    for role, (accepted, meaning) in ROLES.items():
        topic = getattr(request, role)
        if topic is None:
            continue
        if topic not in topics:
            if role in request.optional:
                setattr(request, role, None)
                if role == "gt":
                    request.gt_frames = None
                continue
            raise StillpointError(f"{flag(role)} {topic}: no such topic in the bag; available: {available}")
        if topics[topic].msgtype not in accepted:
            raise StillpointError(
                f"{flag(role)} {topic}: the topic is {topics[topic].msgtype}, not {meaning}; "
                f"{flag(role)} accepts {', '.join(accepted)}"
            )
        if topics[topic].count == 0:
            raise StillpointError(f"{flag(role)} {topic}: the topic has no messages")
        if role == "gt" and topics[topic].msgtype in TF_TYPES and request.gt_frames is None:
            raise StillpointError(
                f"--gt {topic} is a tf topic: give --gt-frames PARENT CHILD (the edge to use)"
            )


@dataclass
class UserConfig:
    """--config FILE: a stillpoint-slam config whose camera the written config keeps."""

    path: Path
    data: dict

    @property
    def size(self) -> tuple[int, int] | None:
        camera = self.data["camera"]
        if "width" in camera and "height" in camera:
            return int(camera["width"]), int(camera["height"])
        return None


def load_user_config(path: Path, sensor: str) -> UserConfig:
    path = Path(path)
    data = load_yaml(path, "config file (--config)")
    if not isinstance(data, dict) or not isinstance(data.get("camera"), dict):
        raise StillpointError(f"--config {path}: expected a stillpoint-slam config with a camera: section")
    camera_type = data["camera"].get("type")
    if camera_type != sensor:
        raise StillpointError(
            f"--config {path}: camera.type is {camera_type!r} but the topics given make a {sensor} dataset"
        )
    for key in ("width", "height"):
        value = data["camera"].get(key)
        if value is not None and (not isinstance(value, int) or value <= 0):
            raise StillpointError(f"--config {path}: camera.{key} is {value!r}; expected a positive integer")
    return UserConfig(path, data)


def _pose_line(stamp_ns: int, message, request: ConvertRequest, tf_edges: set[tuple[str, str]]) -> list[str]:
    """TUM lines for a ground-truth message (several for a /tf message)."""

    def line(translation, rotation, ns):
        return (
            f"{stamp_text(ns)} {translation.x!r} {translation.y!r} {translation.z!r} "
            f"{rotation.x!r} {rotation.y!r} {rotation.z!r} {rotation.w!r}"
        )

    msgtype = message.__msgtype__
    if msgtype == "geometry_msgs/msg/PoseStamped":
        return [line(message.pose.position, message.pose.orientation, stamp_ns)]
    if msgtype == "nav_msgs/msg/Odometry":
        return [line(message.pose.pose.position, message.pose.pose.orientation, stamp_ns)]
    if msgtype == "geometry_msgs/msg/TransformStamped":
        return [line(message.transform.translation, message.transform.rotation, stamp_ns)]
    if msgtype in TF_TYPES:
        parent, child = request.gt_frames
        out = []
        for transform in message.transforms:
            edge = (transform.header.frame_id.lstrip("/"), transform.child_frame_id.lstrip("/"))
            tf_edges.add(edge)
            if edge == (parent.lstrip("/"), child.lstrip("/")):
                ns = message_stamp_ns(transform) if not request.receive_time else stamp_ns
                out.append(line(transform.transform.translation, transform.transform.rotation, ns))
        return out
    raise StillpointError(
        f"--gt: message type {msgtype} is not a pose; expected {', '.join(POSE_TYPES)} or a /tf message"
    )


class _Writer:
    """Writes frames into the output folder as they arrive."""

    def __init__(self, folder: Path, request: ConvertRequest, summary: Summary, expected: UserConfig | None):
        self.folder, self.request, self.summary = folder, request, summary
        self.expected = expected
        self.pending: dict[str, OrderedDict[int, np.ndarray]] = {
            "left": OrderedDict(),
            "right": OrderedDict(),
        }
        self.depth_factor: float | None = None
        self.infos: dict[str, object] = {}
        self.size: tuple[int, int] | None = None
        self.size_topic = ""
        self.frame_stamps: list[int] = []  # of the frames written, for camera.fps
        self.tf_edges: set[tuple[str, str]] = set()  # (parent, child) of the tf messages seen
        subfolders = {"stereo": ("left", "right"), "rgbd": ("rgb", "depth"), "monocular": ("rgb",)}
        for sub in subfolders[request.sensor]:
            (folder / sub).mkdir()
        self.streams = []
        if request.sensor == "rgbd":
            self.rgb_list = self._open("rgb.txt", "# color images\n# timestamp filename\n")
            self.depth_list = self._open("depth.txt", "# depth maps\n# timestamp filename\n")
        else:
            columns = "left right" if request.stereo else "image"
            self.frames = self._open("frames.txt", f"# timestamp {columns}\n")
        self.gt = self._open("groundtruth.txt", "# timestamp tx ty tz qx qy qz qw\n") if request.gt else None
        self.imu = (
            self._open(
                "imu.csv",
                "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
                "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n",
            )
            if request.imu
            else None
        )

    def _open(self, name: str, header: str):
        stream = (self.folder / name).open("w")
        stream.write(header)
        self.streams.append(stream)
        return stream

    def _check_size(self, image: np.ndarray, topic: str) -> bool:
        size = (image.shape[1], image.shape[0])
        if self.size is None:
            self._check_expected_size(size, topic)
            self.size, self.size_topic = size, topic
        if size != self.size:
            self.summary.drop(
                f"{topic}: image size {size[0]}x{size[1]} differs from {self.size[0]}x{self.size[1]}"
            )
            return False
        return True

    def _check_expected_size(self, size: tuple[int, int], topic: str) -> None:
        expected = self.expected.size if self.expected else None
        if expected is not None and size != expected:
            raise StillpointError(
                f"the images on {topic} are {size[0]}x{size[1]} but --config {self.expected.path} has "
                f"camera.width x height {expected[0]}x{expected[1]}"
            )

    def colour(self, stamp: int, message, topic: str) -> None:
        image = decode_colour(message)
        if not self._check_size(image, topic):
            return
        name = stamp_text(stamp)
        cv2.imwrite(str(self.folder / "rgb" / f"{name}.png"), image)
        self.frame_stamps.append(stamp)
        if self.request.sensor == "rgbd":
            self.rgb_list.write(f"{name} rgb/{name}.png\n")
        else:
            self.frames.write(f"{name} rgb/{name}.png\n")
        self.summary.frames += 1

    def depth(self, stamp: int, message, topic: str) -> None:
        depth: Depth = decode_depth(message)
        if self.depth_factor is None:
            self.depth_factor = depth.factor
        if depth.factor != self.depth_factor:
            self.summary.drop(f"{topic}: depth unit changed within the topic")
            return
        if not self._check_size(depth.raw, topic):
            return
        self.summary.clipped_depth_pixels += depth.clipped
        name = stamp_text(stamp)
        cv2.imwrite(str(self.folder / "depth" / f"{name}.png"), depth.raw)
        self.depth_list.write(f"{name} depth/{name}.png\n")

    def stereo_half(self, side: str, stamp: int, message, topic: str) -> None:
        image = decode_colour(message)
        if not self._check_size(image, topic):
            return
        other = "right" if side == "left" else "left"
        partner = self.pending[other].pop(stamp, None)
        if partner is None:
            queue = self.pending[side]
            queue[stamp] = image
            if len(queue) > STEREO_PENDING_LIMIT:
                queue.popitem(last=False)
                self.summary.drop(f"{side} image without a {other} image at the same stamp")
            return
        left, right = (image, partner) if side == "left" else (partner, image)
        name = stamp_text(stamp)
        cv2.imwrite(str(self.folder / "left" / f"{name}.png"), left)
        cv2.imwrite(str(self.folder / "right" / f"{name}.png"), right)
        self.frames.write(f"{name} left/{name}.png right/{name}.png\n")
        self.frame_stamps.append(stamp)
        self.summary.frames += 1

    def pose(self, stamp: int, message) -> None:
        for line in _pose_line(stamp, message, self.request, self.tf_edges):
            self.gt.write(line + "\n")
            self.summary.poses += 1

    def imu_sample(self, stamp: int, message) -> None:
        w, a = message.angular_velocity, message.linear_acceleration
        self.imu.write(f"{stamp},{w.x!r},{w.y!r},{w.z!r},{a.x!r},{a.y!r},{a.z!r}\n")
        self.summary.imu_samples += 1

    def frame_rate(self) -> float | None:
        """The median rate of the frames written [Hz]; None with fewer than two."""
        if len(self.frame_stamps) < 2:
            return None
        median = float(np.median(np.diff(np.sort(np.asarray(self.frame_stamps, dtype=np.int64)))))
        return 1e9 / median if median > 0 else None

    def finish(self) -> None:
        for side, queue in self.pending.items():
            for _ in queue:
                self.summary.drop(f"{side} image without a partner at the end of the bag")
        for stream in self.streams:
            stream.close()


class Conversion:
    """A checked request with its bag open; `run` writes the dataset. Everything that can fail
    before the first message (arguments, topics, types, the config) fails in the constructor, so a
    caller can show progress only for a conversion that starts."""

    def __init__(self, request: ConvertRequest):
        check_request(request)
        self.request = request
        self.user_config = load_user_config(request.config, request.sensor) if request.config else None
        self.source = open_bag(request.bag)
        try:
            self.topics = self.source.topics()
            _check_topics(request, self.topics)
        except BaseException:
            self.source.close()
            raise
        streams = ("rgb", "depth", "left", "right", "gt", "imu")
        self.routes = {getattr(request, role): role for role in streams if getattr(request, role)}
        self.info_topics = [getattr(request, role) for role in INFO_ROLES if getattr(request, role)]

    @property
    def message_count(self) -> int:
        return sum(self.topics[topic].count for topic in [*self.routes, *self.info_topics])

    def __enter__(self) -> Conversion:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.source.close()

    def run(self, progress: Callable[[int], object] | None = None) -> dict:
        request, summary = self.request, Summary()
        with atomic_directory(request.out) as folder:
            writer = _Writer(folder, request, summary, self.user_config)
            try:
                for item in self.source.messages([*self.routes, *self.info_topics]):
                    _dispatch(item, self.routes, writer, request)
                    if progress:
                        progress(1)
            finally:
                writer.finish()
            if request.gt and summary.poses == 0:
                raise StillpointError(_no_pose_message(request, writer.tf_edges))
            if summary.frames == 0:
                raise StillpointError(
                    f"{request.bag}: no frame could be written (dropped: {summary.dropped})"
                )
            _write_camera(folder, request, writer, self.user_config)
            record = {
                "bag": str(request.bag),
                "sensor": request.sensor,
                "layout": LAYOUTS[request.sensor],
                "frames": summary.frames,
                "dropped": summary.dropped,
                "poses": summary.poses,
                "imu_samples": summary.imu_samples,
                "clipped_depth_pixels": summary.clipped_depth_pixels,
                "depth_factor": writer.depth_factor,
                "timestamps": "receive" if request.receive_time else "header",
                "camera_config": str(request.config) if request.config else "camera_info",
            }
            (folder / "conversion.json").write_text(json.dumps(record, indent=2) + "\n")
        return record


def _no_pose_message(request: ConvertRequest, tf_edges: set[tuple[str, str]]) -> str:
    if request.gt_frames is None:
        return f"--gt {request.gt}: no pose could be read"
    parent, child = request.gt_frames
    seen = ", ".join(f"{p} -> {c}" for p, c in sorted(tf_edges)[:12]) or "none"
    return (
        f"--gt {request.gt}: no transform {parent} -> {child} in the bag (a direct edge is needed); "
        f"edges seen: {seen}"
    )


def convert(request: ConvertRequest, progress: Callable[[int], object] | None = None) -> dict:
    with Conversion(request) as conversion:
        return conversion.run(progress)


def _dispatch(item: BagMessage, routes: dict[str, str], writer: _Writer, request: ConvertRequest) -> None:
    header_stamp = message_stamp_ns(item.message)
    stamp = item.log_time_ns if request.receive_time or header_stamp is None else header_stamp
    role = routes.get(item.topic)
    if role is None:  # a camera_info topic
        writer.infos.setdefault(item.topic, item.message)
        return
    try:
        if role == "rgb":
            writer.colour(stamp, item.message, item.topic)
        elif role == "depth":
            writer.depth(stamp, item.message, item.topic)
        elif role in ("left", "right"):
            writer.stereo_half(role, stamp, item.message, item.topic)
        elif role == "gt":
            writer.pose(stamp, item.message)
        elif role == "imu":
            writer.imu_sample(stamp, item.message)
    except StillpointError as error:
        raise StillpointError(f"{item.topic} at {stamp_text(stamp)} s: {error}") from None


def _masking(request: ConvertRequest) -> str:
    """Masking on with the default model where it is found (as in configs/), else off, said why."""
    reason = f"{DEFAULT_MODEL} not found in the shared models folder (../shared/models or $STILLPOINT_SHARED)"
    return dynamic_section(request.out, default_model(), reason) + place_section(request.out)


def _check_info_size(info, topic: str, writer: _Writer) -> None:
    size = (int(info.width), int(info.height))
    if size != writer.size:
        raise StillpointError(
            f"camera_info on {topic} is for {size[0]}x{size[1]} images but the images on {writer.size_topic} "
            f"are {writer.size[0]}x{writer.size[1]}"
        )


def _info(writer: _Writer, topic: str):
    info = writer.infos.get(topic)
    if info is None:
        raise BagError(f"no camera_info message arrived on {topic}")
    _check_info_size(info, topic, writer)
    return info


def _camera_info_config(request: ConvertRequest, writer: _Writer) -> str:
    fps = writer.frame_rate()
    if request.sensor == "stereo":
        left, right = _info(writer, request.left_info), _info(writer, request.right_info)
        config = stereo_config(left, right, fps=fps)
    elif request.sensor == "rgbd":
        config = rgbd_config(_info(writer, request.camera_info), writer.depth_factor or 5000.0, fps)
    else:
        config = monocular_config(_info(writer, request.camera_info), fps)
    return config + _masking(request)


def _user_config_text(request: ConvertRequest, writer: _Writer, user: UserConfig) -> str:
    """The user's config with what describes the written dataset set to it."""
    data = user.data
    notes = []
    dataset = data.setdefault("dataset", {})
    layout = LAYOUTS[request.sensor]
    if dataset.get("layout") != layout:
        notes.append(f"dataset.layout: {dataset.get('layout', 'auto')} -> {layout} (the layout written here)")
        dataset["layout"] = layout
    camera = data["camera"]
    for key, value in (("width", writer.size[0]), ("height", writer.size[1])):
        if key not in camera:
            camera[key] = value
            notes.append(f"camera.{key}: {value} (from the images; the config left it out)")
    if writer.depth_factor is not None and camera.get("depth_factor") != writer.depth_factor:
        notes.append(
            f"camera.depth_factor: {camera.get('depth_factor', 'default')} -> {writer.depth_factor!r} "
            "(the unit of the depth PNGs written here)"
        )
        camera["depth_factor"] = writer.depth_factor
    rebased = rebase_config_paths(data, user.path.parent, request.out)
    if rebased:
        notes.append(f"{', '.join(rebased)}: rebased to be relative to this file")
    generated = parse_yaml(_masking(request))
    for section in ("dynamic", "place"):
        if section not in data:
            data[section] = generated[section]
            notes.append(f"{section}: added (the config had none)")
    head = [f"# Written by stillpoint bag convert from {user.path} for the dataset in this folder."]
    head += [f"#   {note}" for note in notes]
    return "\n".join(head) + "\n" + dump_config(data)


def _write_camera(folder: Path, request: ConvertRequest, writer: _Writer, user: UserConfig | None) -> None:
    text = _user_config_text(request, writer, user) if user else _camera_info_config(request, writer)
    (folder / "camera.yaml").write_text(text)
    if request.sensor == "rgbd":
        return
    manifest = [
        "format: stillpoint-dataset",
        "version: 1",
        f"sensor: {request.sensor}",
        "frames: frames.txt",
        "camera_config: camera.yaml",
    ]
    if request.gt:
        manifest.append("groundtruth: groundtruth.txt")
    (folder / "dataset.yaml").write_text("\n".join(manifest) + "\n")
