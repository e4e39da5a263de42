"""Writing bags (ROS 1 .bag, ROS 2 sqlite3 folder, bare ROS 2 .mcap) from numpy frames: for the
round-trip tests, the presets' sample bags and the throughput benchmark, and for users who want
to turn a dataset into a bag."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_typestore

#: ros1-bz2: a ROS 1 bag with bz2-compressed chunks, as many public bags are.
KINDS = ("ros1", "ros1-bz2", "ros2-sqlite3", "mcap")


def typestore_for(kind: str):
    return get_typestore(Stores.ROS1_NOETIC if kind.startswith("ros1") else Stores.ROS2_HUMBLE)


class BagWriter:
    """Messages in, a bag out; message classes come from `self.types`."""

    def __init__(self, path: Path, kind: str, compress: bool = True):
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}")
        self.path, self.kind = Path(path), kind
        self.store = typestore_for(kind)
        if "tf2_msgs/msg/TFMessage" not in self.store.types:  # ROS 1 Noetic's store lacks it
            from rosbags.typesys import get_types_from_msg

            self.store.register(
                get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage")
            )
        self.types = self.store.types
        self.connections: dict[str, object] = {}
        if kind.startswith("ros1"):
            from rosbags.rosbag1 import Writer

            self.writer = Writer(self.path)
            if kind == "ros1-bz2":
                self.writer.set_compression(Writer.CompressionFormat.BZ2)
            self.writer.open()
        elif kind == "ros2-sqlite3":
            from rosbags.rosbag2 import StoragePlugin, Writer

            self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.SQLITE3)
            self.writer.open()
        else:
            from mcap.writer import CompressionType, Writer

            self.stream = self.path.open("wb")
            self.writer = Writer(
                self.stream, compression=CompressionType.ZSTD if compress else CompressionType.NONE
            )
            self.writer.start(profile="ros2", library="stillpoint")

    def _connection(self, topic: str, msgtype: str):
        if topic not in self.connections:
            if self.kind == "mcap":
                msgdef, _ = self.store.generate_msgdef(msgtype, ros_version=2)
                schema = self.writer.register_schema(name=msgtype, encoding="ros2msg", data=msgdef.encode())
                self.connections[topic] = self.writer.register_channel(
                    topic=topic, message_encoding="cdr", schema_id=schema
                )
            else:
                self.connections[topic] = self.writer.add_connection(topic, msgtype, typestore=self.store)
        return self.connections[topic]

    def write(self, topic: str, message, log_time_ns: int) -> None:
        msgtype = message.__msgtype__
        connection = self._connection(topic, msgtype)
        if self.kind.startswith("ros1"):
            self.writer.write(connection, log_time_ns, self.store.serialize_ros1(message, msgtype))
        elif self.kind == "ros2-sqlite3":
            self.writer.write(connection, log_time_ns, self.store.serialize_cdr(message, msgtype))
        else:
            data = self.store.serialize_cdr(message, msgtype)
            self.writer.add_message(
                connection, log_time=log_time_ns, data=bytes(data), publish_time=log_time_ns
            )

    def close(self) -> None:
        if self.kind == "mcap":
            self.writer.finish()
            self.stream.close()
        else:
            self.writer.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- message builders --------------------------------------------------------------------
    def header(self, stamp_ns: int, frame_id: str):
        Time = self.types["builtin_interfaces/msg/Time"]
        Header = self.types["std_msgs/msg/Header"]
        stamp = Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
        fields = Header.__dataclass_fields__
        return (
            Header(seq=0, stamp=stamp, frame_id=frame_id)
            if "seq" in fields
            else Header(stamp=stamp, frame_id=frame_id)
        )

    def image(self, stamp_ns: int, array: np.ndarray, encoding: str, frame_id: str = "camera"):
        Image = self.types["sensor_msgs/msg/Image"]
        data = np.ascontiguousarray(array)
        height, width = data.shape[:2]
        step = data.strides[0]
        return Image(
            header=self.header(stamp_ns, frame_id),
            height=height,
            width=width,
            encoding=encoding,
            is_bigendian=0,
            step=step,
            data=data.view(np.uint8).ravel(),
        )

    def compressed(self, stamp_ns: int, payload: bytes, fmt: str, frame_id: str = "camera"):
        CompressedImage = self.types["sensor_msgs/msg/CompressedImage"]
        return CompressedImage(
            header=self.header(stamp_ns, frame_id), format=fmt, data=np.frombuffer(payload, np.uint8)
        )

    def camera_info(
        self,
        stamp_ns: int,
        width: int,
        height: int,
        k: list[float],
        d: list[float] | None = None,
        p: list[float] | None = None,
        r: list[float] | None = None,
        frame_id: str = "camera",
    ):
        CameraInfo = self.types["sensor_msgs/msg/CameraInfo"]
        RegionOfInterest = self.types["sensor_msgs/msg/RegionOfInterest"]
        fx, fy, cx, cy = k
        d = d or [0.0] * 5
        p = p or [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
        r = r or [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        roi = RegionOfInterest(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
        fields = dict(
            header=self.header(stamp_ns, frame_id),
            height=height,
            width=width,
            distortion_model="plumb_bob",
            binning_x=0,
            binning_y=0,
            roi=roi,
        )
        if self.kind.startswith("ros1"):
            fields.update(
                D=np.array(d, float),
                K=np.array([fx, 0, cx, 0, fy, cy, 0, 0, 1], float),
                R=np.array(r, float),
                P=np.array(p, float),
            )
        else:
            fields.update(
                d=np.array(d, float),
                k=np.array([fx, 0, cx, 0, fy, cy, 0, 0, 1], float),
                r=np.array(r, float),
                p=np.array(p, float),
            )
        return CameraInfo(**fields)

    def transform(self, stamp_ns: int, parent: str, child: str, xyz, quat_xyzw):
        T = self.types
        transform = T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=xyz[0], y=xyz[1], z=xyz[2]),
            rotation=T["geometry_msgs/msg/Quaternion"](
                x=quat_xyzw[0], y=quat_xyzw[1], z=quat_xyzw[2], w=quat_xyzw[3]
            ),
        )
        return T["geometry_msgs/msg/TransformStamped"](
            header=self.header(stamp_ns, parent), child_frame_id=child, transform=transform
        )

    def tf(self, transforms: list):
        return self.types["tf2_msgs/msg/TFMessage"](transforms=transforms)

    def odometry(self, stamp_ns: int, xyz, quat_xyzw, frame: str = "odom", child: str = "base_link"):
        T = self.types
        pose = T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=xyz[0], y=xyz[1], z=xyz[2]),
            orientation=T["geometry_msgs/msg/Quaternion"](
                x=quat_xyzw[0], y=quat_xyzw[1], z=quat_xyzw[2], w=quat_xyzw[3]
            ),
        )
        covariance = np.zeros(36)
        twist = T["geometry_msgs/msg/Twist"](
            linear=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
            angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        )
        return T["nav_msgs/msg/Odometry"](
            header=self.header(stamp_ns, frame),
            child_frame_id=child,
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=covariance),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=covariance),
        )

    def imu(self, stamp_ns: int, gyro, accel):
        T = self.types
        vector = T["geometry_msgs/msg/Vector3"]
        return T["sensor_msgs/msg/Imu"](
            header=self.header(stamp_ns, "imu"),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            orientation_covariance=np.zeros(9),
            angular_velocity=vector(x=gyro[0], y=gyro[1], z=gyro[2]),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=vector(x=accel[0], y=accel[1], z=accel[2]),
            linear_acceleration_covariance=np.zeros(9),
        )
