"""`stillpoint model check`: does this build's OpenCV compute a YOLO model correctly?

The same letterboxed reference image goes through onnxruntime and through the C++ masker of this
build (stillpoint-segment --dump-outputs, i.e. the OpenCV that stillpoint-slam links). The raw
outputs are compared (max abs difference per output, box rows separately), and so are the decoded
detections (class, score, box IoU, mask IoU). OpenCV versions have silently mis-executed YOLO
graphs (../shared/models/PROVENANCE.md, "OpenCV 4.6 pitfalls"); this is the test that catches it.
"""

from __future__ import annotations

import json
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import onnxruntime

from stillpoint.core import yolo
from stillpoint.errors import StillpointError
from stillpoint.model import graph
from stillpoint.paths import segment_binary

BOX_ROWS = 4
# Agreement limits. onnxruntime and OpenCV 4.6 differ by ~3e-3 px on boxes and ~1e-5 on scores for
# the shared models; a mis-executed graph is off by pixels or by factors.
BOX_TOLERANCE_PX = 0.05
VALUE_TOLERANCE = 1e-2
MIN_BOX_IOU = 0.95
MIN_MASK_IOU = 0.9
SCORE_TOLERANCE = 0.01


@dataclass
class CheckReport:
    model: Path
    image: str
    interface: graph.Interface
    max_abs_diff: dict[str, float] = field(default_factory=dict)
    box_max_abs_diff_px: float = 0.0
    opencv_detections: list[dict] = field(default_factory=list)
    reference_detections: list[dict] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    @property
    def correct(self) -> bool:
        return not self.problems

    def text(self) -> str:
        width, height = self.interface.size
        lines = [
            f"model: {self.model} ({self.interface.layout}, input {width}x{height})",
            f"image: {self.image}",
        ]
        for name, diff in self.max_abs_diff.items():
            lines.append(f"max |OpenCV - onnxruntime| on {name}: {diff:.3g}")
        lines.append(f"max |OpenCV - onnxruntime| on box rows: {self.box_max_abs_diff_px:.3g} px")
        lines.append(
            f"detections: OpenCV {len(self.opencv_detections)}, onnxruntime {len(self.reference_detections)}"
        )
        for ours, theirs in zip(self.opencv_detections, self.reference_detections):
            lines.append(
                f"  {ours['class']} {ours['score']:.3f} vs {theirs['class']} {theirs['score']:.3f}, "
                f"box IoU {ours.get('box_iou', 0):.3f}, mask IoU {ours.get('mask_iou', 0):.3f}"
            )
        if self.correct:
            lines.append("verdict: this OpenCV computes the model correctly (outputs and detections agree)")
        else:
            lines.append("verdict: this OpenCV does NOT compute the model correctly:")
            lines += [f"  - {p}" for p in self.problems]
        return "\n".join(lines) + "\n"


def reference_image(path: Path | None) -> tuple[np.ndarray, str]:
    if path is None:
        import skimage.data

        return cv2.cvtColor(skimage.data.astronaut(), cv2.COLOR_RGB2BGR), "skimage astronaut"
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise StillpointError(f"{path}: missing or not a decodable image")
    return image, str(path)


def run_onnxruntime(model: Path, info: graph.Interface, boxed: np.ndarray) -> dict[str, np.ndarray]:
    session = onnxruntime.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    blob = cv2.dnn.blobFromImage(boxed, 1 / 255.0, info.size, swapRB=True)
    names = list(info.outputs)
    return dict(zip(names, session.run(names, {info.input_name: blob})))


def run_opencv(
    model: Path, info: graph.Interface, input_png: Path, folder: Path, classes: list[str]
) -> tuple[dict, dict]:
    """The build's masker on the (already letterboxed) input image: raw outputs and its record."""
    width, height = info.size
    config = folder / "check.yaml"
    # The camera section is required by the config format but unused for single images.
    config.write_text(
        f"camera: {{type: rgbd, width: {width}, height: {height}, fx: 500, fy: 500, "
        f"cx: {width / 2}, cy: {height / 2}}}\n"
        f"dynamic:\n  enabled: true\n  model: {json.dumps(str(model.resolve()))}\n"
        f"  input_width: {width}\n  input_height: {height}\n"
        f"  confidence: 0.25\n  nms_iou: 0.45\n  dilation_px: 0\n  classes: [{', '.join(classes)}]\n"
    )
    out = folder / "opencv"
    command = [
        str(segment_binary()),
        "--config",
        str(config),
        "--image",
        str(input_png),
        "--out",
        str(out),
        "--dump-outputs",
    ]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise StillpointError(f"OpenCV could not run {model}: {result.stderr.strip()}")
    raw = {name: np.load(out / "raw" / f"{input_png.stem}.{name}.npy") for name in info.outputs}
    record = json.loads((out / "segmentation.json").read_text())["frames"][0]
    record["mask"] = cv2.imread(str(out / "masks" / f"{input_png.stem}.png"), cv2.IMREAD_GRAYSCALE) > 0
    return raw, record


def box_iou(a: list[float], b: list[float]) -> float:
    """IoU of two [x, y, w, h] boxes."""
    x1, y1 = max(a[0], b[0]), max(a[1], b[1])
    x2, y2 = min(a[0] + a[2], b[0] + b[2]), min(a[1] + a[3], b[1] + b[3])
    inter = max(0.0, x2 - x1) * max(0.0, y2 - y1)
    union = a[2] * a[3] + b[2] * b[3] - inter
    return inter / union if union > 0 else 0.0


def check_model(model: Path, image_path: Path | None = None) -> CheckReport:
    model = Path(model)
    info = graph.interface(graph.load(model), model)
    image, image_name = reference_image(image_path)
    width, height = info.size
    boxed, _ = yolo.letterbox(image, width, height)
    report = CheckReport(model, image_name, info)
    with tempfile.TemporaryDirectory(prefix="stillpoint-model-check-") as temp:
        folder = Path(temp)
        input_png = folder / "input.png"
        cv2.imwrite(str(input_png), boxed)
        reference = run_onnxruntime(model, info, boxed)
        all_classes = [json.dumps(n) for n in yolo.COCO_NAMES]
        opencv, record = run_opencv(model, info, input_png, folder, all_classes)
    if compare_outputs(report, opencv, reference, info):
        boxes = box_output(info)
        compare_detections(report, info, reference, boxes, record, boxed.shape[:2])
    return report


def box_output(info: graph.Interface) -> str:
    """The output with boxes, scores (and coefficients): the 3-D one."""
    return next(name for name, shape in info.outputs.items() if len(shape) == 3)


def compare_outputs(report: CheckReport, opencv: dict, reference: dict, info: graph.Interface) -> bool:
    """Records the raw-output differences and problems; False when the shapes do not even match."""
    for name in info.outputs:
        if opencv[name].shape != reference[name].shape:
            report.problems.append(
                f"{name}: OpenCV shape {opencv[name].shape}, onnxruntime {reference[name].shape}"
            )
            return False
        report.max_abs_diff[name] = float(np.abs(opencv[name] - reference[name]).max())
    boxes = box_output(info)
    report.box_max_abs_diff_px = float(
        np.abs(opencv[boxes][0, :BOX_ROWS] - reference[boxes][0, :BOX_ROWS]).max()
    )
    if report.box_max_abs_diff_px > BOX_TOLERANCE_PX:
        report.problems.append(
            f"box rows differ by {report.box_max_abs_diff_px:.3g} px (limit {BOX_TOLERANCE_PX})"
        )
    rest = float(np.abs(opencv[boxes][0, BOX_ROWS:] - reference[boxes][0, BOX_ROWS:]).max())
    if rest > VALUE_TOLERANCE:
        report.problems.append(
            f"{boxes} score/coefficient rows differ by {rest:.3g} (limit {VALUE_TOLERANCE})"
        )
    for name in info.outputs:
        if name != boxes and report.max_abs_diff[name] > VALUE_TOLERANCE:
            report.problems.append(
                f"{name} differs by {report.max_abs_diff[name]:.3g} (limit {VALUE_TOLERANCE})"
            )
    return True


def compare_detections(report, info, reference, boxes, record, image_hw) -> None:
    """Decodes onnxruntime's outputs in Python and compares them with the C++ decoder's record
    (YOLO-seg; for a detection-only model the raw outputs are what is compared)."""
    names = list(info.outputs)
    if info.layout != "seg":
        report.reference_detections = []
        report.opencv_detections = record["instances"]
        return
    prototypes = reference[names[1] if boxes == names[0] else names[0]]
    geometry = yolo.Letterbox(1.0, 0, 0)
    detections = yolo.decode(
        reference[boxes], prototypes, geometry, image_hw, info.size, confidence=0.25, iou=0.45
    )
    union = np.zeros(image_hw, bool)
    for d in detections:
        union |= d.mask
        x1, y1, x2, y2 = d.box
        report.reference_detections.append(
            {"class": yolo.class_name(d.class_id), "score": d.score, "box": [x1, y1, x2 - x1, y2 - y1]}
        )
    ours = sorted(record["instances"], key=lambda i: -i["score"])
    report.opencv_detections = ours
    if len(ours) != len(report.reference_detections):
        report.problems.append(
            f"OpenCV finds {len(ours)} detections, onnxruntime {len(report.reference_detections)}"
        )
        return
    for mine, theirs in zip(ours, report.reference_detections):
        mine["box_iou"] = box_iou(mine["box"], theirs["box"])
        if mine["class"] != theirs["class"] or abs(mine["score"] - theirs["score"]) > SCORE_TOLERANCE:
            report.problems.append(
                f"detection {mine['class']} {mine['score']:.3f} vs {theirs['class']} {theirs['score']:.3f}"
            )
        if mine["box_iou"] < MIN_BOX_IOU:
            report.problems.append(f"box IoU {mine['box_iou']:.3f} < {MIN_BOX_IOU}")
    mask_iou = float((union & record["mask"]).sum() / max((union | record["mask"]).sum(), 1))
    for mine in ours:
        mine["mask_iou"] = mask_iou
    if ours and mask_iou < MIN_MASK_IOU:
        report.problems.append(f"union mask IoU {mask_iou:.3f} < {MIN_MASK_IOU}")
