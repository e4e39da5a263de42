"""YOLO-seg decoding in numpy (Ultralytics ONNX layout), for the Python tools: measuring how a
masker sees simulated people, and checking models. The C++ masker is the production path.

Layout: output0 [1, 4 + nc + 32, N] holds per anchor the box (cx, cy, w, h in input pixels), nc
class scores (already sigmoided) and 32 mask coefficients; output1 [1, 32, H/4, W/4] holds the mask
prototypes. A detection's mask is sigmoid(coefficients . prototypes), cropped to its box.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from stillpoint.errors import StillpointError

MASK_COEFFICIENTS = 32
LETTERBOX_PAD = 114
PERSON = 0
# The 80 COCO class names in model index order (the C++ list: libslam/dynamic/coco_classes.cpp).
COCO_NAMES = (
    "person",
    "bicycle",
    "car",
    "motorcycle",
    "airplane",
    "bus",
    "train",
    "truck",
    "boat",
    "traffic light",
    "fire hydrant",
    "stop sign",
    "parking meter",
    "bench",
    "bird",
    "cat",
    "dog",
    "horse",
    "sheep",
    "cow",
    "elephant",
    "bear",
    "zebra",
    "giraffe",
    "backpack",
    "umbrella",
    "handbag",
    "tie",
    "suitcase",
    "frisbee",
    "skis",
    "snowboard",
    "sports ball",
    "kite",
    "baseball bat",
    "baseball glove",
    "skateboard",
    "surfboard",
    "tennis racket",
    "bottle",
    "wine glass",
    "cup",
    "fork",
    "knife",
    "spoon",
    "bowl",
    "banana",
    "apple",
    "sandwich",
    "orange",
    "broccoli",
    "carrot",
    "hot dog",
    "pizza",
    "donut",
    "cake",
    "chair",
    "couch",
    "potted plant",
    "bed",
    "dining table",
    "toilet",
    "tv",
    "laptop",
    "mouse",
    "remote",
    "keyboard",
    "cell phone",
    "microwave",
    "oven",
    "toaster",
    "sink",
    "refrigerator",
    "book",
    "clock",
    "vase",
    "scissors",
    "teddy bear",
    "hair drier",
    "toothbrush",
)


def class_name(class_id: int) -> str:
    return COCO_NAMES[class_id] if 0 <= class_id < len(COCO_NAMES) else f"class {class_id}"


@dataclass
class Detection:
    class_id: int
    score: float
    box: tuple[float, float, float, float]  # x1, y1, x2, y2 in image pixels
    mask: np.ndarray  # HxW bool at image size


@dataclass
class Letterbox:
    scale: float
    pad_x: float
    pad_y: float


def letterbox(image: np.ndarray, width: int, height: int) -> tuple[np.ndarray, Letterbox]:
    """Resizes keeping the aspect ratio and pads (114) to width x height, centred."""
    scale = min(width / image.shape[1], height / image.shape[0])
    new_w, new_h = round(image.shape[1] * scale), round(image.shape[0] * scale)
    resized = cv2.resize(image, (new_w, new_h), interpolation=cv2.INTER_LINEAR)
    pad_x, pad_y = (width - new_w) / 2, (height - new_h) / 2
    top, left = round(pad_y - 0.1), round(pad_x - 0.1)
    canvas = np.full((height, width, 3), LETTERBOX_PAD, np.uint8)
    canvas[top : top + new_h, left : left + new_w] = resized
    return canvas, Letterbox(scale, left, top)


def nms(boxes: np.ndarray, scores: np.ndarray, iou_threshold: float) -> list[int]:
    order = list(np.argsort(-scores))
    keep = []
    while order:
        best = order.pop(0)
        keep.append(int(best))
        remaining = []
        for other in order:
            x1 = max(boxes[best, 0], boxes[other, 0])
            y1 = max(boxes[best, 1], boxes[other, 1])
            x2 = min(boxes[best, 2], boxes[other, 2])
            y2 = min(boxes[best, 3], boxes[other, 3])
            inter = max(0.0, x2 - x1) * max(0.0, y2 - y1)
            area = lambda b: (b[2] - b[0]) * (b[3] - b[1])  # noqa: E731
            union = area(boxes[best]) + area(boxes[other]) - inter
            if union <= 0 or inter / union <= iou_threshold:
                remaining.append(other)
        order = remaining
    return keep


def decode(
    output0: np.ndarray,
    output1: np.ndarray,
    geometry: Letterbox,
    image_size: tuple[int, int],
    input_size: tuple[int, int],
    confidence: float = 0.5,
    iou: float = 0.6,
    mask_threshold: float = 0.5,
    classes: set[int] | None = None,
) -> list[Detection]:
    """Detections in image coordinates; class-wise NMS."""
    predictions = output0[0].T  # N x (4 + nc + 32)
    class_count = predictions.shape[1] - 4 - MASK_COEFFICIENTS
    if class_count < 1:
        raise StillpointError(
            f"output0 has {predictions.shape[1]} rows per anchor; expected 4 + classes + 32"
        )
    scores = predictions[:, 4 : 4 + class_count]
    class_ids = scores.argmax(axis=1)
    best = scores[np.arange(len(scores)), class_ids]
    keep = best >= confidence
    if classes is not None:
        keep &= np.isin(class_ids, list(classes))
    rows = predictions[keep]
    class_ids, best = class_ids[keep], best[keep]
    cx, cy, w, h = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
    boxes = np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], axis=1)
    chosen: list[int] = []
    for class_id in np.unique(class_ids):
        members = np.flatnonzero(class_ids == class_id)
        chosen += [int(members[i]) for i in nms(boxes[members], best[members], iou)]
    prototypes = output1[0]
    proto_h, proto_w = prototypes.shape[1:]
    in_w, in_h = input_size
    image_h, image_w = image_size
    detections = []
    for index in sorted(chosen, key=lambda i: -best[i]):
        coefficients = rows[index, 4 + class_count :]
        logits = (coefficients @ prototypes.reshape(MASK_COEFFICIENTS, -1)).reshape(proto_h, proto_w)
        probability = 1.0 / (1.0 + np.exp(-logits))
        x1, y1, x2, y2 = boxes[index]
        box_mask = np.zeros_like(probability)
        sx, sy = proto_w / in_w, proto_h / in_h
        box_mask[
            max(int(y1 * sy), 0) : int(np.ceil(y2 * sy)), max(int(x1 * sx), 0) : int(np.ceil(x2 * sx))
        ] = 1
        probability *= box_mask
        full = cv2.resize(probability, (in_w, in_h), interpolation=cv2.INTER_LINEAR)
        top, left = int(geometry.pad_y), int(geometry.pad_x)
        content = full[top : in_h - top, left : in_w - left]
        mask = cv2.resize(content, (image_w, image_h), interpolation=cv2.INTER_LINEAR) > mask_threshold
        to_image = np.array([geometry.pad_x, geometry.pad_y, geometry.pad_x, geometry.pad_y])
        box = tuple(float(v) for v in ((boxes[index] - to_image) / geometry.scale))
        detections.append(Detection(int(class_ids[index]), float(best[index]), box, mask))
    return detections


class YoloSeg:
    """A YOLO-seg ONNX model run with OpenCV DNN."""

    def __init__(self, model: Path, input_size: tuple[int, int] | None = None):
        if not Path(model).is_file():
            raise StillpointError(f"{model}: no such model file")
        self.net = cv2.dnn.readNetFromONNX(str(model))
        self.input_size = input_size or (640, 640)  # width, height

    def __call__(self, image_bgr: np.ndarray, **options) -> list[Detection]:
        width, height = self.input_size
        boxed, geometry = letterbox(image_bgr, width, height)
        blob = cv2.dnn.blobFromImage(boxed, 1 / 255.0, (width, height), swapRB=True, crop=False)
        self.net.setInput(blob)
        output0, output1 = self.net.forward(["output0", "output1"])
        return decode(output0, output1, geometry, image_bgr.shape[:2], (width, height), **options)
