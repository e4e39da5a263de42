"""Measurements of the generator for docs/BENCHMARKS.md: generation speed, how a real person
segmenter (YOLO11n-seg through OpenCV DNN) sees the simulated people, and ORB feature counts per
scenario."""

from __future__ import annotations

import json
import time
from pathlib import Path

import cv2
import numpy as np

from stillpoint.core.yolo import PERSON, YoloSeg
from stillpoint.errors import StillpointError
from stillpoint.paths import shared_dir
from stillpoint.sim.generate import SCENARIOS, SimRequest, generate

MIN_PERSON_AREA = 0.02  # a person counts when it covers at least 2 % of the image
MIN_MASK_IOU = 0.5
ORB_FEATURES = 1000
ORB_STRIDE = 5  # every 5th frame
YOLO_STRIDE = 1


def person_realism(folder: Path, model: Path) -> dict:
    net = YoloSeg(model)
    eligible = detected = 0
    ious = []
    for mask_file in sorted((folder / "mask").glob("*.png"))[::YOLO_STRIDE]:
        instance = cv2.imread(str(mask_file), cv2.IMREAD_GRAYSCALE)
        people = [instance == k for k in range(1, int(instance.max()) + 1)]
        people = [p for p in people if p.mean() >= MIN_PERSON_AREA]
        if not people:
            continue
        detections = [
            d for d in net(cv2.imread(str(folder / "rgb" / mask_file.name))) if d.class_id == PERSON
        ]
        for person in people:
            eligible += 1
            best = max(((d.mask & person).sum() / (d.mask | person).sum() for d in detections), default=0.0)
            ious.append(float(best))
            detected += int(best >= MIN_MASK_IOU)
    return {
        "people_instances": eligible,
        "detected": detected,
        "fraction": detected / eligible if eligible else None,
        "median_iou": float(np.median(ious)) if ious else None,
    }


def orb_counts(folder: Path) -> dict:
    orb = cv2.ORB_create(ORB_FEATURES)
    counts = [
        len(orb.detect(cv2.imread(str(f), cv2.IMREAD_GRAYSCALE), None))
        for f in sorted((folder / "rgb").glob("*.png"))[::ORB_STRIDE]
    ]
    return {"mean": float(np.mean(counts)), "min": int(np.min(counts)), "max": int(np.max(counts))}


def measure(out: Path, frames: int = 300, model: Path | None = None) -> dict:
    out = Path(out)
    model = model or ((shared_dir() or Path("../shared")) / "models" / "yolo11n-seg-640-dq.onnx")
    if not Path(model).is_file():
        raise StillpointError(f"{model}: the YOLO11n-seg model is needed for the realism measurement")
    results: dict = {"frames": frames, "camera": "tum", "scenarios": {}}
    for name in SCENARIOS:
        folder = out / name
        started = time.perf_counter()
        generate(SimRequest(folder, name, "tum", frames))
        seconds = time.perf_counter() - started
        results["scenarios"][name] = {
            "seconds": seconds,
            "frames_per_second": frames / seconds,
            "orb": orb_counts(folder),
        }
    results["person_realism"] = person_realism(out / "dynamic", Path(model))
    results["model"] = str(model)
    (out / "measurements.json").write_text(json.dumps(results, indent=2) + "\n")
    speed = results["scenarios"]["ideal"]["frames_per_second"]
    return {
        "generation (ideal, 640x480 RGB-D)": f"{speed:.1f} frames/s",
        **{f"ORB mean ({n})": f"{r['orb']['mean']:.0f}" for n, r in results["scenarios"].items()},
        "person detected (IoU>=0.5)": results["person_realism"]["fraction"],
        "median person mask IoU": results["person_realism"]["median_iou"],
    }
