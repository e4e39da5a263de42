"""Conversion throughput and peak memory on a large generated bag (docs/BENCHMARKS.md).

The bag is an uncompressed mcap file of 640x480 frames (rgb8 colour + 32FC1 depth + camera_info) made from
real TUM frames when ../shared has them (else simulated ones), repeated until it reaches the
requested size. It is generated here, never stored in git. The conversion runs in its own
process, so its peak resident memory (ru_maxrss) is measured alone.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from stillpoint.bag.write import BagWriter
from stillpoint.paths import shared_dir

FRAME_PERIOD_NS = 33_333_333
SOURCE_FRAMES = 20
TUM_FX, TUM_FY, TUM_CX, TUM_CY = 517.3, 516.5, 318.6, 255.3


def _frames() -> list[tuple[np.ndarray, np.ndarray]]:
    root = shared_dir()
    folder = root / "datasets" / "tum_fr1_rpy_first100" if root else None
    if folder is not None and folder.is_dir():
        rgb = sorted((folder / "rgb").glob("*.png"))[:SOURCE_FRAMES]
        depth = sorted((folder / "depth").glob("*.png"))[:SOURCE_FRAMES]
        return [
            (
                cv2.cvtColor(cv2.imread(str(c)), cv2.COLOR_BGR2RGB),
                cv2.imread(str(d), cv2.IMREAD_UNCHANGED).astype(np.float32) / 5000.0,
            )
            for c, d in zip(rgb, depth)
        ]
    from stillpoint.sim.motion import CameraPath
    from stillpoint.sim.render import CAMERAS, Renderer
    from stillpoint.sim.scene import load_scene

    scene = load_scene()
    renderer, path = Renderer(scene, CAMERAS["tum"]), CameraPath(scene.route)
    out = []
    for i in range(SOURCE_FRAMES):
        frame = renderer.render(path.pose(i / 30), i / 30)
        out.append(
            ((frame.colour * 255).astype(np.uint8), np.where(np.isfinite(frame.depth), frame.depth, 0))
        )
    return out


def write_large_bag(path: Path, gigabytes: float) -> int:
    frames = _frames()
    target = gigabytes * 1e9
    written = 0
    count = 0
    with BagWriter(path, "mcap", compress=False) as bag:  # uncompressed: the file is as large as asked
        while written < target:
            colour, depth = frames[count % len(frames)]
            t = 1_000_000_000_000_000_000 + count * FRAME_PERIOD_NS
            bag.write("/camera/rgb/image_color", bag.image(t, colour, "rgb8"), t)
            bag.write("/camera/depth/image", bag.image(t, depth.astype(np.float32), "32FC1"), t)
            bag.write(
                "/camera/rgb/camera_info", bag.camera_info(t, 640, 480, [TUM_FX, TUM_FY, TUM_CX, TUM_CY]), t
            )
            written += colour.nbytes + depth.astype(np.float32).nbytes
            count += 1
    return count


def run(out: Path, gigabytes: float = 2.0) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    bag = out / "large.mcap"
    if bag.exists():
        bag.unlink()
    started = time.perf_counter()
    frames = write_large_bag(bag, gigabytes)
    write_seconds = time.perf_counter() - started
    dataset = out / "dataset"
    command = [
        sys.executable,
        "-m",
        "stillpoint.cli.main",
        "bag",
        "convert",
        str(bag),
        "--out",
        str(dataset),
        "--preset",
        "tum",
    ]
    started = time.perf_counter()
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    seconds = time.perf_counter() - started
    peak_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if result.returncode != 0:
        raise RuntimeError(f"conversion failed: {result.stderr[-2000:]}")
    record = {
        "bag_bytes": bag.stat().st_size,
        "frames": frames,
        "write_seconds": write_seconds,
        "convert_seconds": seconds,
        "frames_per_second": frames / seconds,
        "peak_rss_mb": peak_kib / 1024,
        "written_frames": len(list((dataset / "rgb").glob("*.png"))),
    }
    (out / "bag_bench.json").write_text(json.dumps(record, indent=2) + "\n")
    bag.unlink()
    return record
