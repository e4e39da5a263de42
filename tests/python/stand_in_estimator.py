#!/usr/bin/env python3
"""TEST FIXTURE, NOT A SLAM SYSTEM: a stand-in for stillpoint-slam used to prove the benchmark
harness. It takes the same command line, looks up the dataset's ground truth at each frame,
perturbs it with seeded noise and writes CameraTrajectory.txt and run.json.

Config overrides it understands (all others are accepted and ignored, like real config keys it
does not need): stand_in.noise=<m> (position noise, default 0.01), stand_in.fail=true (exit 3),
stand_in.lose_after=<n> (stop after n frames: a lost track), stand_in.crash=true (dies of SIGSEGV),
stand_in.kill_parent_once=<file> (the first run to find <file> absent creates it and SIGKILLs the
process that started it: a benchmark worker dying mid-job).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from stillpoint.io.datasets import find_groundtruth, frame_timestamps
from stillpoint.io.trajectory_files import read_trajectory

MAX_DIFF = 0.02


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--config", required=True)
    parser.add_argument("--dataset", required=True, type=Path)
    parser.add_argument("--out", required=True, type=Path)
    parser.add_argument("--sequential", action="store_true")
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--start-frame", type=int, default=0)
    parser.add_argument("--stride", type=int, default=1)
    args = parser.parse_args()
    settings = dict(item.split("=", 1) for item in args.set)
    if settings.get("stand_in.crash") == "true":
        print("stand-in estimator: crashing on request", file=sys.stderr, flush=True)
        os.kill(os.getpid(), signal.SIGSEGV)
    marker = settings.get("stand_in.kill_parent_once")
    if marker and not Path(marker).exists():
        Path(marker).write_text(str(os.getppid()))
        os.kill(os.getppid(), signal.SIGKILL)
        return 9
    if settings.get("stand_in.fail") == "true":
        print("stand-in estimator: failing on request", file=sys.stderr)
        return 3
    noise = float(settings.get("stand_in.noise", 0.01))
    lose_after = int(settings.get("stand_in.lose_after", 10**9))
    rng = np.random.default_rng(int(os.environ.get("STILLPOINT_REPEAT", "0")) + 1000 * args.start_frame)
    gt = read_trajectory(find_groundtruth(args.dataset), allow_duplicates=True)
    lines, frames = [], []
    for index, stamp in enumerate(frame_timestamps(args.dataset)[args.start_frame :: args.stride]):
        started = time.perf_counter()
        nearest = int(np.argmin(np.abs(gt.timestamps - stamp)))
        if index >= lose_after or abs(gt.timestamps[nearest] - stamp) > MAX_DIFF:
            continue
        position = gt.positions_xyz[nearest] + rng.normal(0.0, noise, 3)
        w, x, y, z = gt.orientations_quat_wxyz[nearest]
        values = (*position, x, y, z, w)
        lines.append(f"{stamp:.9f} " + " ".join(f"{v:.9f}" for v in values))
        elapsed = 1000.0 * (time.perf_counter() - started)
        frames.append({"t": stamp, "state": "OK", "times_ms": {"lookup": elapsed, "total": elapsed}})
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "CameraTrajectory.txt").write_text("\n".join(lines) + "\n")
    (args.out / "run.json").write_text(json.dumps({"estimator": "stand-in (test fixture)", "frames": frames}))
    with (args.out.parent / "calls.log").open("a") as log:
        log.write(f"{args.out.name}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
