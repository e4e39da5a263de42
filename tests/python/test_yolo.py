"""The Python YOLO-seg decoder on synthetic outputs with known answers, and on the real model."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from stillpoint.core.yolo import Letterbox, YoloSeg, decode, letterbox, nms

CLASSES = 80
INPUT = (64, 64)  # width, height
PROTO = 16  # prototypes at 1/4 of the input


def synthetic_outputs(anchors: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """output0 rows: box (4), 80 class scores, 32 coefficients. Prototype k is 1 on its own
    quadrant-of-the-image block and -1 elsewhere, so a coefficient picks a known region."""
    output0 = np.zeros((1, 4 + CLASSES + 32, len(anchors)), np.float32)
    for i, anchor in enumerate(anchors):
        output0[0, :4, i] = anchor["box"]
        output0[0, 4 + anchor["class"], i] = anchor["score"]
        output0[0, 4 + CLASSES + anchor["proto"], i] = 10.0
    output1 = -np.ones((1, 32, PROTO, PROTO), np.float32)
    output1[0, 0, :8, :8] = 1.0  # top-left quarter
    output1[0, 1, 8:, 8:] = 1.0  # bottom-right quarter
    return output0, output1


def test_decoding_gives_known_boxes_scores_and_masks():
    anchors = [
        {"box": (16, 16, 32, 32), "class": 0, "score": 0.9, "proto": 0},  # top-left person
        {"box": (17, 16, 32, 30), "class": 0, "score": 0.7, "proto": 0},  # its duplicate: suppressed
        {"box": (48, 48, 32, 32), "class": 56, "score": 0.8, "proto": 1},  # a chair bottom-right
        {"box": (40, 20, 10, 10), "class": 0, "score": 0.3, "proto": 0},  # below confidence
    ]
    output0, output1 = synthetic_outputs(anchors)
    identity = Letterbox(1.0, 0, 0)
    detections = decode(output0, output1, identity, (64, 64), INPUT, confidence=0.5, iou=0.6)
    assert [(d.class_id, round(d.score, 3)) for d in detections] == [(0, 0.9), (56, 0.8)]
    person, chair = detections
    assert person.box == (0.0, 0.0, 32.0, 32.0)
    expected = np.zeros((64, 64), bool)
    expected[:32, :32] = True
    assert (person.mask ^ expected).sum() <= 2 * 32  # one row/column of resize blur at most
    assert chair.mask[40:, 40:].all() and not chair.mask[:30, :].any()
    only_people = decode(output0, output1, identity, (64, 64), INPUT, classes={0})
    assert [d.class_id for d in only_people] == [0]


def test_mask_is_cropped_to_its_box():
    anchors = [{"box": (8, 8, 16, 16), "class": 0, "score": 0.9, "proto": 0}]  # box in the top-left 16x16
    output0, output1 = synthetic_outputs(anchors)
    (detection,) = decode(output0, output1, Letterbox(1.0, 0, 0), (64, 64), INPUT)
    assert detection.mask[:14, :14].all()
    assert not detection.mask[20:, :].any() and not detection.mask[:, 20:].any()


def test_letterbox_maps_back_to_image_coordinates():
    image = np.zeros((480, 640, 3), np.uint8)
    boxed, geometry = letterbox(image, 640, 640)
    assert boxed.shape == (640, 640, 3) and geometry.scale == 1.0 and geometry.pad_y == 80
    anchors = [{"box": (320, 320, 100, 100), "class": 0, "score": 0.9, "proto": 0}]
    output0, _ = synthetic_outputs(anchors)
    output1 = np.ones((1, 32, 160, 160), np.float32)
    (detection,) = decode(output0, output1, geometry, (480, 640), (640, 640))
    assert detection.box == pytest.approx((270.0, 190.0, 370.0, 290.0))
    assert detection.mask.shape == (480, 640)
    ys, xs = np.nonzero(detection.mask)
    assert abs(xs.min() - 270) <= 4 and abs(ys.min() - 190) <= 4


def test_nms_keeps_the_best_of_overlapping_boxes():
    boxes = np.array([[0, 0, 10, 10], [1, 1, 10, 10], [20, 20, 30, 30]], float)
    assert nms(boxes, np.array([0.5, 0.9, 0.4]), 0.5) == [1, 2]


def test_real_model_finds_the_astronaut(shared_datasets):
    model = shared_datasets.parent / "models" / "yolo11n-seg-640-dq.onnx"
    if not model.is_file():
        pytest.skip(f"{model} not found")
    import skimage.data

    image = cv2.cvtColor(skimage.data.astronaut(), cv2.COLOR_RGB2BGR)
    detections = YoloSeg(model)(image, confidence=0.25, iou=0.45)
    people = [d for d in detections if d.class_id == 0]
    assert len(people) == 1
    assert people[0].score == pytest.approx(0.878, abs=0.01)
    assert people[0].box == pytest.approx((12, 18, 365, 511), abs=3)
    assert people[0].mask.sum() == pytest.approx(108_849, rel=0.02)  # PROVENANCE.md's reference count


def test_python_and_cpp_decoders_agree_on_the_same_raw_outputs(tmp_path):
    """One set of rules: stillpoint-segment dumps the network's raw outputs for a real Bonn frame
    and its own (C++) decoding; the Python decoder, given those very tensors, finds the same
    people with the same scores, boxes and mask areas."""
    import json
    import subprocess

    from stillpoint.paths import segment_binary, shared_dir

    shared = shared_dir()
    model = shared / "models" / "yolo11n-seg-320-dq.onnx" if shared else None
    frames = shared / "datasets" / "bonn_crowd_busy100" / "rgb" if shared else None
    if model is None or not model.is_file() or not frames.is_dir():
        pytest.skip("the shared 320 model or the Bonn frames are not found")
    image_path = sorted(frames.glob("*.png"))[39]  # two people in view
    out = tmp_path / "seg"
    command = [str(segment_binary()), "--config", "configs/bonn.yaml", "--image", str(image_path)]
    command += ["--dump-outputs", "--set", "dynamic.dilation_px=0", "--out", str(out)]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    cpp = json.loads((out / "segmentation.json").read_text())["frames"][0]["instances"]
    assert len(cpp) >= 2
    output0 = np.load(out / "raw" / f"{image_path.stem}.output0.npy")
    output1 = np.load(out / "raw" / f"{image_path.stem}.output1.npy")
    image = cv2.imread(str(image_path))
    _, geometry = letterbox(image, 320, 320)
    size = (320, 320)
    ours = decode(output0, output1, geometry, image.shape[:2], size, confidence=0.5, iou=0.6, classes={0})
    assert len(ours) == len(cpp)
    for mine, theirs in zip(ours, sorted(cpp, key=lambda i: -i["score"])):
        assert theirs["class"] == "person" and mine.class_id == 0
        assert mine.score == pytest.approx(theirs["score"], abs=1e-5)
        x1, y1, x2, y2 = mine.box
        assert np.allclose([x1, y1, x2 - x1, y2 - y1], theirs["box"], atol=0.5)
        assert int(mine.mask.sum()) == pytest.approx(theirs["pixels"], rel=0.02)
