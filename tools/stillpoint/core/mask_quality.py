"""Mask quality against reference masks (e.g. the simulator's ground truth): per-frame IoU,
recall (the share of the reference's pixels the mask covers) and precision, for the frames in
which the reference covers at least `min_area` of the image."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from stillpoint.errors import StillpointError


@dataclass
class MaskScores:
    frames: list[str]
    iou: np.ndarray
    recall: np.ndarray
    precision: np.ndarray
    skipped_small: int

    def summary(self) -> dict[str, float]:
        if not self.frames:
            return {"frames": 0}
        return {
            "frames": len(self.frames),
            "iou_median": float(np.median(self.iou)),
            "iou_mean": float(np.mean(self.iou)),
            "recall_median": float(np.median(self.recall)),
            "recall_p10": float(np.percentile(self.recall, 10)),
            "precision_median": float(np.median(self.precision)),
        }


def read_mask(path: Path) -> np.ndarray:
    pixels = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if pixels is None:
        raise StillpointError(f"{path}: missing or not a decodable mask image")
    return pixels > 0


def score_masks(reference: Path, masks: Path, min_area: float = 0.02) -> MaskScores:
    """Compares every PNG in `masks` with the same-named PNG in `reference`."""
    files = sorted(Path(masks).glob("*.png"))
    if not files:
        raise StillpointError(f"{masks}: no PNG masks")
    names, ious, recalls, precisions, small = [], [], [], [], 0
    for path in files:
        truth = read_mask(Path(reference) / path.name)
        ours = read_mask(path)
        if truth.shape != ours.shape:
            raise StillpointError(
                f"{path}: {ours.shape[1]}x{ours.shape[0]}, reference {truth.shape[1]}x{truth.shape[0]}"
            )
        if truth.mean() < min_area:
            small += 1
            continue
        overlap = float((truth & ours).sum())
        names.append(path.name)
        ious.append(overlap / float((truth | ours).sum()))
        recalls.append(overlap / float(truth.sum()))
        precisions.append(overlap / float(max(ours.sum(), 1)))
    return MaskScores(names, np.array(ious), np.array(recalls), np.array(precisions), small)
