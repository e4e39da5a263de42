"""`stillpoint view --live SOCKET`: receives `stillpoint-slam --stream SOCKET` records (one JSON
datagram per frame; docs/formats.md) on a Unix socket this side binds, and logs them into rerun as
they come: the camera (pose and pinhole), its keypoints (tracked green, untracked orange) and mask,
the trajectory so far, the points tracked in the frame and every point seen so far, keyframes as
frusta, and time series of the tracking state and tracked points.

Start the viewer first: the SLAM side sends without waiting, so records sent while no one has
bound the socket, or while this side falls behind, are dropped there (run.json counts them); here,
`frames_missing` counts the gaps in the frame indices received.
"""

from __future__ import annotations

import json
import os
import socket
import stat
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stillpoint.errors import StillpointError, warn
from stillpoint.view.recording import (
    ESTIMATE_RGB,
    KEYFRAME_RGB,
    STATE_CODES,
    TRACKED_RGB,
    height_colours,
    keypoints,
    mask_overlay,
    pinhole,
)
from stillpoint.view.run_data import features_of

STREAM_FORMAT = "stillpoint-stream"
STREAM_VERSION = 1
MAX_RECORD_BYTES = 1 << 22  # larger than any record the SLAM side sends in one datagram
RECEIVE_BUFFER_BYTES = 1 << 23  # the socket's queue: a few seconds of frames
MAP_EVERY = 15  # frames between two logs of the accumulated points and the trajectory


@dataclass
class LiveCounts:
    frames: int = 0
    frames_missing: int = 0  # gaps in the frame indices received (dropped by the sender)
    ended: bool = False
    sender_dropped: int | None = None  # what the end record says, when it arrived


def bind_socket(path: Path) -> socket.socket:
    """A datagram socket bound at `path`; a stale socket file left there is replaced, any other
    file is not."""
    path = Path(path)
    if path.exists() or path.is_symlink():
        if not stat.S_ISSOCK(path.lstat().st_mode):
            raise StillpointError(f"{path}: exists and is not a socket; give --live a free path")
        path.unlink()
    receiver = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    try:
        receiver.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
        receiver.bind(str(path))
    except OSError as error:
        receiver.close()
        raise StillpointError(f"{path}: cannot bind a Unix socket here ({error})") from None
    return receiver


def records(receiver: socket.socket) -> Iterator[dict]:
    """Records as they arrive, until the sender's end record."""
    while True:
        data = receiver.recv(MAX_RECORD_BYTES)
        try:
            record = json.loads(data)
        except json.JSONDecodeError:
            warn("a datagram that is not a stream record was ignored")
            continue
        if record.get("format") != STREAM_FORMAT or record.get("version") != STREAM_VERSION:
            raise StillpointError(
                f"a record of format {record.get('format')!r} version {record.get('version')!r} arrived; "
                f"this viewer reads {STREAM_FORMAT} version {STREAM_VERSION}"
            )
        yield record
        if record.get("type") == "end":
            return


def mask_from_runs(size: list[int], runs: list[int]) -> np.ndarray:
    """The mask of a record's `mask_size` [width, height] and `mask_runs` [row, column, length]..."""
    width, height = int(size[0]), int(size[1])
    mask = np.zeros((height, width), bool)
    flat = np.asarray(runs, int).reshape(-1, 3)
    for row, column, length in flat:
        mask[row, column : column + length] = True
    return mask


@dataclass
class LiveLogger:
    """Logs stream records into a rerun RecordingStream."""

    rr: object
    stream: object
    counts: LiveCounts = field(default_factory=LiveCounts)
    trajectory: list[np.ndarray] = field(default_factory=list)
    points: dict[int, np.ndarray] = field(default_factory=dict)  # (map, id) folded: map * 2**40 + id
    last_index: int | None = None

    def log(self, entity: str, archetype) -> None:
        self.stream.log(entity, archetype)

    def frame(self, record: dict) -> None:
        rr = self.rr
        index = int(record["frame"])
        if self.last_index is not None and index > self.last_index + 1:
            self.counts.frames_missing += index - self.last_index - 1
        self.last_index = index
        self.counts.frames += 1
        self.stream.set_time("frame", sequence=index)
        self.stream.set_time("stamp", timestamp=float(record["t"]))
        pose = self.pose(record)
        if pose is not None:
            self.log("world/camera", pose)
            self.trajectory.append(np.asarray(record["pose"][:3], float))
        self.log("world/camera", self.pinhole(record))
        self.log("world/camera/image/keypoints", keypoints(rr, features_of(record)))
        if record.get("mask_runs"):
            mask = mask_from_runs(record["mask_size"], record["mask_runs"])
            self.log("world/camera/image/mask", mask_overlay(rr, mask))
        self.tracked_points(record)
        if record.get("keyframe", -1) >= 0 and pose is not None:
            entity = f"world/keyframes/{record['map']}_{record['keyframe']}"
            self.log(entity, pose)
            self.log(entity, self.pinhole(record, KEYFRAME_RGB))
        self.log("series/state", rr.Scalars(float(STATE_CODES.get(record.get("state"), -1))))
        self.log("series/tracking/tracked_points", rr.Scalars(float(sum(p >= 0 for p in record["point"]))))
        if self.counts.frames % MAP_EVERY == 0:
            self.accumulated()

    def pose(self, record: dict):
        if record.get("pose") is None:
            return None
        tx, ty, tz, qx, qy, qz, qw = record["pose"]
        return self.rr.Transform3D(translation=[tx, ty, tz], quaternion=[qx, qy, qz, qw])

    def pinhole(self, record: dict, colour=None):
        return pinhole(self.rr, *record["camera"], colour)

    def tracked_points(self, record: dict) -> None:
        ids = [p for p in record["point"] if p >= 0]
        positions = np.asarray(record.get("positions") or [], float).reshape(-1, 3)
        if len(ids) != len(positions):
            return
        key_base = int(record["map"]) << 40
        for point, position in zip(ids, positions):
            if np.all(np.isfinite(position)):
                self.points[key_base + int(point)] = position
        self.log("world/tracked", self.rr.Points3D(positions, colors=[TRACKED_RGB], radii=0.008))

    def accumulated(self) -> None:
        if self.trajectory:
            self.log(
                "world/estimate", self.rr.LineStrips3D([np.array(self.trajectory)], colors=[ESTIMATE_RGB])
            )
        if self.points:
            cloud = np.array(list(self.points.values()))
            self.log("world/map", self.rr.Points3D(cloud, colors=height_colours(cloud), radii=0.006))

    def end(self, record: dict) -> None:
        self.counts.ended = True
        self.counts.sender_dropped = record.get("dropped")
        self.accumulated()
        text = (
            f"run ended: {record.get('frames')} frames, {record.get('dropped')} records dropped by the sender"
        )
        self.log("events", self.rr.TextLog(text))


def receive(path: Path, stream, on_bound: Callable[[], None] | None = None) -> LiveCounts:
    """Binds `path`, logs every record into `stream` until the end record (or Ctrl-C), and removes
    the socket file. `on_bound` runs once the socket is ready (tell the user to start SLAM)."""
    import rerun as rr

    receiver = bind_socket(path)
    logger = LiveLogger(rr, stream)
    logger.log("world", rr.ViewCoordinates.RDF)
    try:
        if on_bound is not None:
            on_bound()
        for record in records(receiver):
            if record.get("type") == "frame":
                logger.frame(record)
            elif record.get("type") == "end":
                logger.end(record)
    except KeyboardInterrupt:
        logger.accumulated()
    finally:
        receiver.close()
        if os.path.exists(path):
            os.unlink(path)
    return logger.counts
