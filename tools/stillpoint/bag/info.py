"""`stillpoint bag info`: what a bag holds.

Counts, rates and the time span come from the record times alone; each topic's first message is
decoded to show an image's size and encoding and to find payloads that cannot be decoded, which
are reported per topic (the rest of the table stays). A bag whose messages cannot be read at all
past some point (a corrupt chunk) still lists every topic of its metadata, each with that error.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stillpoint.bag.reader import BagError, open_bag
from stillpoint.core.tables import format_table

IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
#: Median intervals below this are not a sensor's rate but stamps written in a burst (re-stamped or
#: synthetic messages); the rate is then shown as "–" instead of a number like 1e+09 Hz.
MIN_RATE_INTERVAL_NS = 1_000
NO_RATE = "–"
RATE_DIGITS = 2


@dataclass
class _TopicScan:
    stamps: list[int] = field(default_factory=list)
    image: str = ""
    error: str = ""
    decoded: bool = False


def message_rate(stamps_ns: list[int]) -> float | None:
    """Messages per second from the median interval; None when the stamps cannot give a rate
    (fewer than two messages, or the median interval under MIN_RATE_INTERVAL_NS)."""
    if len(stamps_ns) < 2:
        return None
    median = float(np.median(np.diff(np.sort(np.asarray(stamps_ns, dtype=np.int64)))))
    return None if median < MIN_RATE_INTERVAL_NS else 1e9 / median


def _describe_first(item, scan: _TopicScan) -> None:
    scan.decoded = True
    try:
        message = item.message
    except BagError as error:
        scan.error = str(error)
        return
    if item.msgtype in IMAGE_TYPES:
        scan.image = (
            f"{message.width}x{message.height} {message.encoding}"
            if hasattr(message, "encoding")
            else f"compressed ({message.format})"
        )


def _scan(source, topics) -> tuple[dict[str, _TopicScan], str]:
    scans = {name: _TopicScan() for name in topics}
    try:
        for item in source.messages(list(topics)):
            scan = scans[item.topic]
            scan.stamps.append(item.log_time_ns)
            if not scan.decoded:
                _describe_first(item, scan)
    except BagError as error:
        return scans, str(error)
    return scans, ""


def bag_info(path: Path) -> dict:
    source = open_bag(path)
    try:
        topics = source.topics()
        scans, read_error = _scan(source, topics)
    finally:
        source.close()
    rows = []
    for name, info in sorted(topics.items()):
        scan = scans[name]
        error = scan.error
        if read_error and len(scan.stamps) < info.count:
            error = f"read {len(scan.stamps)} of {info.count} messages: {read_error}"
        rows.append(
            {
                "topic": name,
                "type": info.msgtype,
                "count": info.count if read_error else len(scan.stamps),
                "rate_hz": message_rate(scan.stamps),
                "image": scan.image,
                "error": error,
            }
        )
    all_stamps = [s for scan in scans.values() for s in scan.stamps]
    start, end = (min(all_stamps), max(all_stamps)) if all_stamps else (None, None)
    return {
        "path": str(path),
        "start_ns": start,
        "end_ns": end,
        "duration_s": (end - start) / 1e9 if all_stamps else 0.0,
        "read_error": read_error,
        "topics": rows,
    }


def format_rate(rate: float | None) -> str:
    return NO_RATE if rate is None else f"{rate:.{RATE_DIGITS}f}"


def format_info(info: dict) -> str:
    with_errors = any(r["error"] for r in info["topics"])
    headers = ["topic", "type", "count", "rate Hz", "image"] + (["error"] if with_errors else [])
    table = format_table(
        headers,
        [
            [r["topic"], r["type"], r["count"], format_rate(r["rate_hz"]), r["image"]]
            + ([r["error"]] if with_errors else [])
            for r in info["topics"]
        ],
    )
    head = f"{info['path']}: {info['duration_s']:.3f} s"
    if info["start_ns"] is not None:
        head += f" ({info['start_ns'] / 1e9:.6f} .. {info['end_ns'] / 1e9:.6f})"
    if info["read_error"]:
        head += "; reading stopped early, counts are the metadata's (see the error column)"
    return head + "\n" + table
