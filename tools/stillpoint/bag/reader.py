"""One way to read every bag kind: topics with their types and counts, and messages in time order,
deserialised into rosbags' message classes when first used (`BagMessage.message`), so a topic whose
payload cannot be decoded is named by topic and does not stop a reader that only needs stamps.

- ROS 1 `.bag` and ROS 2 bag folders (metadata.yaml + .db3 or .mcap): rosbags' AnyReader.
- A bare `.db3` file: its folder, which must hold the metadata.yaml.
- A bare `.mcap` file: the mcap library's reader; ROS 2 (CDR) and ROS 1 payloads are decoded
  with rosbags' typestore from the schemas stored in the file.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stillpoint.errors import StillpointError


@dataclass
class TopicInfo:
    name: str
    msgtype: str
    count: int
    first_ns: int | None = None
    last_ns: int | None = None


class BagError(StillpointError):
    """A bag that cannot be opened or read (missing, truncated, unknown format)."""


@dataclass
class BagMessage:
    topic: str
    msgtype: str
    log_time_ns: int  # when the bag recorded it
    decode: Callable[[], Any] = field(repr=False)  # the payload as a rosbags message dataclass
    _message: Any = field(default=None, repr=False)

    @property
    def message(self) -> Any:
        """The deserialised message; BagError naming the topic when the payload does not decode."""
        if self._message is None:
            try:
                self._message = self.decode()
            except StillpointError:
                raise
            except Exception as error:  # the deserialisers raise several unrelated types
                raise BagError(
                    f"{self.topic}: a {self.msgtype} message cannot be decoded "
                    f"({type(error).__name__}: {error})"
                ) from None
        return self._message


def message_stamp_ns(message: Any) -> int | None:
    """header.stamp in nanoseconds, when the message has a header."""
    header = getattr(message, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None:
        return None
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class RosbagsSource:
    """ROS 1 bags and ROS 2 bag folders through rosbags' AnyReader."""

    def __init__(self, path: Path):
        from rosbags.highlevel import AnyReader

        self.path = path
        try:
            self.reader = AnyReader([path])
            self.reader.open()
        except Exception as error:  # rosbags raises several unrelated types for broken files
            raise BagError(f"{path}: cannot open the bag ({type(error).__name__}: {error})") from None

    def topics(self) -> dict[str, TopicInfo]:
        infos = {}
        for connection in self.reader.connections:
            info = infos.setdefault(connection.topic, TopicInfo(connection.topic, connection.msgtype, 0))
            info.count += connection.msgcount
        return infos

    def messages(self, topics: list[str]) -> Iterator[BagMessage]:
        connections = [c for c in self.reader.connections if c.topic in set(topics)]
        try:
            for connection, log_time, raw in self.reader.messages(connections=connections):
                yield BagMessage(
                    connection.topic,
                    connection.msgtype,
                    log_time,
                    lambda raw=raw, msgtype=connection.msgtype: self.reader.deserialize(raw, msgtype),
                )
        except StillpointError:
            raise
        except Exception as error:
            raise BagError(f"{self.path}: cannot read the bag ({type(error).__name__}: {error})") from None

    def close(self) -> None:
        self.reader.close()


class McapSource:
    """A bare .mcap file through the mcap library."""

    def __init__(self, path: Path):
        from mcap.reader import make_reader
        from rosbags.typesys import Stores, get_typestore

        self.path = path
        self.stream = path.open("rb")
        try:
            self.reader = make_reader(self.stream)
            self.summary = self.reader.get_summary()
        except Exception as error:
            self.stream.close()
            raise BagError(f"{path}: cannot open the mcap file ({type(error).__name__}: {error})") from None
        if self.summary is None:
            self.stream.close()
            raise BagError(
                f"{path}: the mcap file has no summary section (truncated or still being written?)"
            )
        self.typestores = {
            "cdr": get_typestore(Stores.ROS2_HUMBLE),
            "ros1": get_typestore(Stores.ROS1_NOETIC),
        }
        self._register_schemas()

    def _register_schemas(self) -> None:
        from rosbags.typesys import get_types_from_msg

        for channel in self.summary.channels.values():
            schema = self.summary.schemas.get(channel.schema_id)
            store = self.typestores.get(channel.message_encoding)
            if schema is None or store is None:
                continue
            name = schema.name if "/msg/" in schema.name else schema.name.replace("/", "/msg/", 1)
            if name in store.types:
                continue
            try:
                store.register(get_types_from_msg(schema.data.decode(), name))
            except Exception as error:
                raise BagError(f"{self.path}: cannot parse the schema of {schema.name} ({error})") from None

    def _msgtype(self, channel) -> str:
        schema = self.summary.schemas.get(channel.schema_id)
        name = schema.name if schema else "?"
        return name if "/msg/" in name else name.replace("/", "/msg/", 1)

    def topics(self) -> dict[str, TopicInfo]:
        infos = {}
        counts = self.summary.statistics.channel_message_counts if self.summary.statistics else {}
        for channel_id, channel in self.summary.channels.items():
            info = infos.setdefault(channel.topic, TopicInfo(channel.topic, self._msgtype(channel), 0))
            info.count += counts.get(channel_id, 0)
        return infos

    def messages(self, topics: list[str]) -> Iterator[BagMessage]:
        try:
            for _schema, channel, message in self.reader.iter_messages(topics=topics, log_time_order=True):
                msgtype = self._msgtype(channel)
                yield BagMessage(
                    channel.topic,
                    msgtype,
                    message.log_time,
                    lambda data=message.data, channel=channel, msgtype=msgtype: self._decode(
                        data, channel, msgtype
                    ),
                )
        except StillpointError:
            raise
        except Exception as error:
            raise BagError(
                f"{self.path}: cannot read the mcap file ({type(error).__name__}: {error})"
            ) from None

    def _decode(self, data: bytes, channel, msgtype: str) -> Any:
        store = self.typestores.get(channel.message_encoding)
        if store is None:
            raise BagError(
                f"{channel.topic}: message encoding '{channel.message_encoding}'; "
                "expected cdr (ROS 2) or ros1"
            )
        if channel.message_encoding == "cdr":
            return store.deserialize_cdr(data, msgtype)
        return store.deserialize_ros1(data, msgtype)

    def close(self) -> None:
        self.stream.close()


def open_bag(path: Path):
    """The right reader for `path`: .bag, .mcap, .db3, or a rosbag2 folder."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such bag")
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise BagError(f"{path}: a ROS 2 bag folder needs metadata.yaml")
        return RosbagsSource(path)
    if path.suffix == ".mcap":
        return McapSource(path)
    if path.suffix == ".db3":
        if not (path.parent / "metadata.yaml").is_file():
            raise BagError(f"{path}: a ROS 2 .db3 needs the metadata.yaml of its bag folder ({path.parent})")
        return RosbagsSource(path.parent)
    if path.suffix == ".bag":
        return RosbagsSource(path)
    raise BagError(f"{path}: unknown bag kind; expected .bag (ROS 1), .mcap, .db3 or a rosbag2 folder")
