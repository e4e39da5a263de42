"""`stillpoint bag info`: what a bag holds."""

from __future__ import annotations

from pathlib import Path

from stillpoint.bag.reader import open_bag
from stillpoint.core.tables import format_table

IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")


def bag_info(path: Path) -> dict:
    source = open_bag(path)
    try:
        topics = source.topics()
        stamps: dict[str, list[int]] = {name: [] for name in topics}
        images: dict[str, str] = {}
        for item in source.messages(list(topics)):
            stamps[item.topic].append(item.log_time_ns)
            if item.msgtype in IMAGE_TYPES and item.topic not in images:
                m = item.message
                images[item.topic] = (
                    f"{m.width}x{m.height} {m.encoding}"
                    if hasattr(m, "encoding")
                    else f"compressed ({m.format})"
                )
    finally:
        source.close()
    rows = []
    all_stamps = [s for values in stamps.values() for s in values]
    for name, info in sorted(topics.items()):
        values = stamps[name]
        span = (values[-1] - values[0]) / 1e9 if len(values) > 1 else 0.0
        rate = (len(values) - 1) / span if span > 0 else None
        rows.append(
            {
                "topic": name,
                "type": info.msgtype,
                "count": len(values),
                "rate_hz": rate,
                "image": images.get(name, ""),
            }
        )
    start, end = (min(all_stamps), max(all_stamps)) if all_stamps else (None, None)
    return {
        "path": str(path),
        "start_ns": start,
        "end_ns": end,
        "duration_s": (end - start) / 1e9 if all_stamps else 0.0,
        "topics": rows,
    }


def format_info(info: dict) -> str:
    table = format_table(
        ["topic", "type", "count", "rate Hz", "image"],
        [[r["topic"], r["type"], r["count"], r["rate_hz"], r["image"]] for r in info["topics"]],
    )
    head = f"{info['path']}: {info['duration_s']:.3f} s"
    if info["start_ns"] is not None:
        head += f" ({info['start_ns'] / 1e9:.6f} .. {info['end_ns'] / 1e9:.6f})"
    return head + "\n" + table
