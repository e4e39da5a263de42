"""`stillpoint bag convert`: a bag's camera topics to a dataset folder, streamed.

RGB-D goes to the TUM layout (rgb/, depth/, rgb.txt, depth.txt), stereo to Stillpoint's layout
(left/, right/, frames.txt, dataset.yaml); both get camera.yaml (from camera_info, or copied from
--config), groundtruth.txt when --gt is given (TUM format) and imu.csv for --imu (EuRoC columns).
Frames are written as they are read, so memory stays bounded whatever the bag's size; stereo
halves wait for their partner in a bounded buffer. The output folder appears only when the
conversion completed.
"""

from __future__ import annotations

import json
import shutil
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from stillpoint.bag.camera_info import rgbd_config, stereo_config
from stillpoint.bag.images import Depth, decode_colour, decode_depth
from stillpoint.bag.reader import BagError, BagMessage, message_stamp_ns, open_bag
from stillpoint.errors import StillpointError
from stillpoint.io.atomic import atomic_directory
from stillpoint.io.camera_configs import DEFAULT_MODEL, default_model, dynamic_section, place_section

STEREO_PENDING_LIMIT = 64  # unpaired stereo halves kept while waiting for their partner
POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/TransformStamped", "nav_msgs/msg/Odometry")
TF_TYPES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")  # ROS 2 / ROS 1 (TUM bags use tf/tfMessage)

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


def _check_topics(request: ConvertRequest, topics: dict) -> None:
    wanted = {
        key: getattr(request, key)
        for key in ("rgb", "depth", "camera_info", "left", "right", "left_info", "right_info", "gt", "imu")
    }
    available = ", ".join(f"{name} ({info.msgtype}, {info.count})" for name, info in sorted(topics.items()))
    for key, topic in list(wanted.items()):
        if topic is None:
            continue
        if topic not in topics:
            if key in request.optional:
                setattr(request, key, None)
                if key == "gt":
                    request.gt_frames = None
                continue
            raise StillpointError(
                f"--{key.replace('_', '-')} {topic}: no such topic in the bag; available: {available}"
            )
        if topics[topic].count == 0:
            raise StillpointError(f"--{key.replace('_', '-')} {topic}: the topic has no messages")


def _pose_line(stamp_ns: int, message, request: ConvertRequest) -> list[str]:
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
        parent, child = request.gt_frames or (None, None)
        out = []
        for transform in message.transforms:
            if transform.header.frame_id.lstrip("/") == parent.lstrip(
                "/"
            ) and transform.child_frame_id.lstrip("/") == child.lstrip("/"):
                ns = message_stamp_ns(transform) if not request.receive_time else stamp_ns
                out.append(line(transform.transform.translation, transform.transform.rotation, ns))
        return out
    raise StillpointError(
        f"--gt: message type {msgtype} is not a pose; expected {', '.join(POSE_TYPES)} or a /tf message"
    )


class _Writer:
    """Writes frames into the output folder as they arrive."""

    def __init__(self, folder: Path, request: ConvertRequest, summary: Summary):
        self.folder, self.request, self.summary = folder, request, summary
        self.pending: dict[str, OrderedDict[int, np.ndarray]] = {
            "left": OrderedDict(),
            "right": OrderedDict(),
        }
        self.depth_factor: float | None = None
        self.infos: dict[str, object] = {}
        self.size: tuple[int, int] | None = None
        subfolders = ("left", "right") if request.stereo else ("rgb", "depth")
        for sub in subfolders:
            (folder / sub).mkdir()
        if request.stereo:
            self.frames = (folder / "frames.txt").open("w")
            self.frames.write("# timestamp left right\n")
        else:
            self.rgb_list = (folder / "rgb.txt").open("w")
            self.depth_list = (folder / "depth.txt").open("w")
            self.rgb_list.write("# color images\n# timestamp filename\n")
            self.depth_list.write("# depth maps\n# timestamp filename\n")
        self.gt = (folder / "groundtruth.txt").open("w") if request.gt else None
        if self.gt:
            self.gt.write("# timestamp tx ty tz qx qy qz qw\n")
        self.imu = (folder / "imu.csv").open("w") if request.imu else None
        if self.imu:
            self.imu.write(
                "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
                "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n"
            )

    def _check_size(self, image: np.ndarray, topic: str) -> bool:
        size = (image.shape[1], image.shape[0])
        if self.size is None:
            self.size = size
        if size != self.size:
            self.summary.drop(
                f"{topic}: image size {size[0]}x{size[1]} differs from {self.size[0]}x{self.size[1]}"
            )
            return False
        return True

    def colour(self, stamp: int, message, topic: str) -> None:
        image = decode_colour(message)
        if not self._check_size(image, topic):
            return
        name = stamp_text(stamp)
        cv2.imwrite(str(self.folder / "rgb" / f"{name}.png"), image)
        self.rgb_list.write(f"{name} rgb/{name}.png\n")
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
        self.summary.frames += 1

    def pose(self, stamp: int, message) -> None:
        for line in _pose_line(stamp, message, self.request):
            self.gt.write(line + "\n")
            self.summary.poses += 1

    def imu_sample(self, stamp: int, message) -> None:
        w, a = message.angular_velocity, message.linear_acceleration
        self.imu.write(f"{stamp},{w.x!r},{w.y!r},{w.z!r},{a.x!r},{a.y!r},{a.z!r}\n")
        self.summary.imu_samples += 1

    def finish(self) -> None:
        for side, queue in self.pending.items():
            for _ in queue:
                self.summary.drop(f"{side} image without a partner at the end of the bag")
        for stream in (
            getattr(self, "frames", None),
            getattr(self, "rgb_list", None),
            getattr(self, "depth_list", None),
            self.gt,
            self.imu,
        ):
            if stream:
                stream.close()


def convert(request: ConvertRequest, progress: Callable[[int], object] | None = None) -> dict:
    request.apply_preset()
    if request.stereo and not (request.left and request.right):
        raise StillpointError("stereo conversion needs both --left and --right")
    if not request.stereo and not (request.rgb and request.depth):
        raise StillpointError("give --rgb and --depth (RGB-D) or --left and --right (stereo), or a --preset")
    if request.gt and request.gt == "/tf" and request.gt_frames is None:
        raise StillpointError("--gt /tf needs --gt-frames PARENT CHILD")
    source = open_bag(request.bag)
    try:
        topics = source.topics()
        _check_topics(request, topics)
        info_topics = [t for t in (request.camera_info, request.left_info, request.right_info) if t]
        if request.config is None and not request.stereo and not request.camera_info:
            raise StillpointError(
                "depth without camera_info: give --camera-info TOPIC or --config FILE "
                "(a stillpoint-slam config with the camera)"
            )
        if request.config is None and request.stereo and not (request.left_info and request.right_info):
            raise StillpointError(
                "stereo without camera_info: give --left-info and --right-info, or --config FILE"
            )
        summary = Summary()
        routes = {}
        for key in ("rgb", "depth", "left", "right", "gt", "imu"):
            if getattr(request, key):
                routes[getattr(request, key)] = key
        with atomic_directory(request.out) as folder:
            writer = _Writer(folder, request, summary)
            try:
                for item in source.messages([*routes, *info_topics]):
                    _dispatch(item, routes, writer, request)
                    if progress:
                        progress(1)
            finally:
                writer.finish()
            if summary.frames == 0:
                raise StillpointError(
                    f"{request.bag}: no frame could be written (dropped: {summary.dropped})"
                )
            _write_camera(folder, request, writer)
            record = {
                "bag": str(request.bag),
                "layout": "stillpoint" if request.stereo else "tum",
                "frames": summary.frames,
                "dropped": summary.dropped,
                "poses": summary.poses,
                "imu_samples": summary.imu_samples,
                "clipped_depth_pixels": summary.clipped_depth_pixels,
                "depth_factor": writer.depth_factor,
                "timestamps": "receive" if request.receive_time else "header",
            }
            (folder / "conversion.json").write_text(json.dumps(record, indent=2) + "\n")
        return record
    finally:
        source.close()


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


def _write_camera(folder: Path, request: ConvertRequest, writer: _Writer) -> None:
    if request.config is not None:
        shutil.copyfile(request.config, folder / "camera.yaml")
    elif request.stereo:
        left, right = writer.infos.get(request.left_info), writer.infos.get(request.right_info)
        if left is None or right is None:
            raise BagError("no camera_info message arrived on the left/right info topics")
        (folder / "camera.yaml").write_text(stereo_config(left, right) + _masking(request))
    else:
        info = writer.infos.get(request.camera_info)
        if info is None:
            raise BagError(f"no camera_info message arrived on {request.camera_info}")
        config = rgbd_config(info, writer.depth_factor or 5000.0)
        (folder / "camera.yaml").write_text(config + _masking(request))
    if request.stereo:
        manifest = [
            "format: stillpoint-dataset",
            "version: 1",
            "sensor: stereo",
            "frames: frames.txt",
            "camera_config: camera.yaml",
        ]
        if request.gt:
            manifest.append("groundtruth: groundtruth.txt")
        (folder / "dataset.yaml").write_text("\n".join(manifest) + "\n")
