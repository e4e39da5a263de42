"""The C++ masker on generated ONNX graphs with known answers (through stillpoint-segment), the
model check and the OpenCV-4.6 rewrite, and the real model on skimage's astronaut."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import cv2
import numpy as np
import onnxruntime
import pytest

from onnx_models import broadcast_mul, tiny_yolo_seg
from stillpoint.cli import main
from stillpoint.errors import StillpointError
from stillpoint.model import check, export, graph
from stillpoint.paths import repo_root, segment_binary

DATA = Path(__file__).resolve().parents[1] / "data"


def segment(tmp_path: Path, model: Path, image: np.ndarray, *settings: str) -> subprocess.CompletedProcess:
    size = image.shape[1], image.shape[0]
    cv2.imwrite(str(tmp_path / "frame.png"), image)
    (tmp_path / "config.yaml").write_text(
        f"camera: {{type: rgbd, width: {size[0]}, height: {size[1]}, fx: 50, fy: 50, cx: 32, cy: 32}}\n"
        f"dynamic: {{enabled: true, model: {model.name}, input_width: {size[0]}, input_height: {size[1]}, "
        "dilation_px: 0}\n"
    )
    command = [
        str(segment_binary()),
        "--config",
        str(tmp_path / "config.yaml"),
        "--image",
        str(tmp_path / "frame.png"),
    ]
    command += ["--out", str(tmp_path / "out"), "--dump-outputs"]
    for setting in settings:
        command += ["--set", setting]
    return subprocess.run(command, capture_output=True, text=True, check=False)


def record(tmp_path: Path) -> dict:
    return json.loads((tmp_path / "out" / "segmentation.json").read_text())["frames"][0]


def mask(tmp_path: Path) -> np.ndarray:
    return cv2.imread(str(tmp_path / "out" / "masks" / "frame.png"), cv2.IMREAD_GRAYSCALE) > 0


GREY = np.full((64, 64, 3), 100, np.uint8)
ANCHORS = [
    (16, 16, 32, 32, 0, 0.9, 0),  # a person, top-left quarter
    (17, 16, 32, 30, 0, 0.7, 0),  # its duplicate: suppressed by NMS
    (48, 48, 32, 32, 56, 0.8, 1),  # a chair, bottom-right quarter
    (40, 20, 10, 10, 0, 0.3, 0),  # below the confidence
]


def test_cpp_masker_decodes_known_boxes_scores_and_masks_from_a_generated_graph(tmp_path):
    arrays = tiny_yolo_seg(tmp_path / "tiny.onnx", anchors=ANCHORS)
    result = segment(tmp_path, tmp_path / "tiny.onnx", GREY)
    assert result.returncode == 0, result.stderr
    raw = np.load(tmp_path / "out" / "raw" / "frame.output0.npy")
    np.testing.assert_allclose(raw, arrays["output0"], atol=1e-6)  # OpenCV ran the graph as written
    (person,) = record(tmp_path)["instances"]  # duplicate suppressed, low score and chair filtered
    assert person["class"] == "person" and person["score"] == pytest.approx(0.9)
    assert person["box"] == pytest.approx([0, 0, 32, 32], abs=1e-4)
    expected = np.zeros((64, 64), bool)
    expected[:32, :32] = True
    assert (mask(tmp_path) ^ expected).sum() <= 2  # the quarter, up to a corner pixel of resize blur

    both = segment(tmp_path, tmp_path / "tiny.onnx", GREY, "dynamic.classes=[person, chair]")
    assert both.returncode == 0, both.stderr
    assert [i["class"] for i in record(tmp_path)["instances"]] == ["person", "chair"]
    assert mask(tmp_path)[34:, 34:].all() and mask(tmp_path)[:30, :30].all()
    assert not mask(tmp_path)[:30, 34:].any()

    grown = segment(tmp_path, tmp_path / "tiny.onnx", GREY, "dynamic.dilation_px=4")
    assert grown.returncode == 0, grown.stderr
    assert mask(tmp_path)[:35, :31].all() and mask(tmp_path)[:31, :35].all()  # grown by 4 px
    assert not mask(tmp_path)[38:, :].any() and not mask(tmp_path)[:, 38:].any()


def test_detection_only_graph_gives_box_masks(tmp_path):
    tiny_yolo_seg(tmp_path / "det.onnx", anchors=[(24, 20, 16, 24, 0, 0.9, 0)], segment=False)
    result = segment(tmp_path, tmp_path / "det.onnx", GREY)
    assert result.returncode == 0, result.stderr
    expected = np.zeros((64, 64), bool)
    expected[8:32, 16:32] = True
    assert (mask(tmp_path) == expected).all()


def test_a_model_with_the_wrong_outputs_gets_a_clear_error(tmp_path):
    tiny_yolo_seg(tmp_path / "twenty.onnx", classes=20)
    result = segment(tmp_path, tmp_path / "twenty.onnx", GREY)
    assert result.returncode != 0
    assert (
        "twenty.onnx" in result.stderr and "means 20 classes; expected the 80 COCO classes" in result.stderr
    )
    assert not (tmp_path / "out").exists() and not (tmp_path / "out.partial").exists()  # nothing half-written


def test_model_check_agrees_on_a_generated_graph_and_flags_disagreement(tmp_path):
    tiny_yolo_seg(tmp_path / "tiny.onnx", anchors=ANCHORS)
    cv2.imwrite(str(tmp_path / "image.png"), GREY)
    report = check.check_model(tmp_path / "tiny.onnx", tmp_path / "image.png")
    assert report.correct, report.text()
    assert report.box_max_abs_diff_px < 1e-5
    assert len(report.opencv_detections) == len(report.reference_detections) == 3  # at confidence 0.25
    # The comparison itself: OpenCV's boxes off by a pixel are a failure, named plainly.
    info = report.interface
    reference = check.run_onnxruntime(tmp_path / "tiny.onnx", info, GREY)
    shifted = {name: value.copy() for name, value in reference.items()}
    shifted["output0"][0, :4] += 1.0
    broken = check.CheckReport(tmp_path / "tiny.onnx", "image", info)
    check.compare_outputs(broken, shifted, reference, info)
    assert not broken.correct
    assert (
        "box rows differ by 1 px" in broken.text() and "does NOT compute the model correctly" in broken.text()
    )


def test_model_check_refuses_files_that_are_not_yolo_models(tmp_path, capsys):
    (tmp_path / "bad.onnx").write_text("not onnx")
    assert main.main(["model", "check", str(tmp_path / "bad.onnx")]) == 1
    assert "bad.onnx: not an ONNX model" in capsys.readouterr().err
    broadcast_mul(tmp_path / "mul.onnx")  # an input of rank 3: not an image model
    with pytest.raises(StillpointError, match=r"expected a fixed \[1, 3, H, W\]"):
        graph.interface(graph.load(tmp_path / "mul.onnx"), tmp_path / "mul.onnx")


def test_rewrite_tiles_the_broadcast_stride_constant_without_changing_results(tmp_path):
    stride = broadcast_mul(tmp_path / "mul.onnx", channels=4, anchors=6)
    model = graph.load(tmp_path / "mul.onnx")
    assert graph.tile_broadcast_constants(model) == ["stride"]
    (constant,) = [i for i in model.graph.initializer if i.name == "stride"]
    assert list(constant.dims) == [1, 4, 6]
    import onnx

    onnx.save(model, str(tmp_path / "tiled.onnx"))
    x = np.random.default_rng(1).normal(size=(1, 4, 6)).astype(np.float32)
    before = onnxruntime.InferenceSession(str(tmp_path / "mul.onnx")).run(None, {"x": x})[0]
    after = onnxruntime.InferenceSession(str(tmp_path / "tiled.onnx")).run(None, {"x": x})[0]
    np.testing.assert_array_equal(before, after)
    np.testing.assert_allclose(after, x * stride, rtol=1e-6)
    assert graph.tile_broadcast_constants(model) == []  # already full shape: nothing to do


def test_export_needs_the_optional_ultralytics_extra(tmp_path):
    try:
        import ultralytics  # noqa: F401
    except ImportError:
        with pytest.raises(StillpointError, match=r"pip install -e '\.\[export\]'"):
            export.ultralytics_export(tmp_path / "yolo11n-seg.pt", 640, None, tmp_path)
        pytest.skip("Ultralytics is not installed (optional extra 'export'): the export itself is not tested")
    weights = repo_root().parent / "shared" / "models" / "yolo11n-seg.pt"
    if not weights.is_file():
        pytest.skip(f"{weights} not found (no Ultralytics weights offline)")
    assert main.main(["model", "export", "--weights", str(weights), "--out", str(tmp_path / "m.onnx")]) == 0


def test_rect_argument_is_height_by_width_in_multiples_of_32():
    assert export.parse_rect("480x640") == (480, 640)
    for bad in ("480", "470x640", "ax640"):
        with pytest.raises(StillpointError, match="--rect"):
            export.parse_rect(bad)


def test_real_model_finds_the_astronaut_like_onnxruntime(tmp_path, shared_datasets):
    model = shared_datasets.parent / "models" / "yolo11n-seg-480x640-dq.onnx"
    if not model.is_file():
        pytest.skip(f"{model} not found")
    import skimage.data

    (tmp_path / "m").mkdir()
    link = tmp_path / "m" / model.name
    link.symlink_to(model)
    image = cv2.cvtColor(skimage.data.astronaut(), cv2.COLOR_RGB2BGR)
    result = segment(tmp_path / "m", link, image, "dynamic.input_width=640", "dynamic.input_height=480")
    assert result.returncode == 0, result.stderr
    (person,) = record(tmp_path / "m")["instances"]
    assert person["class"] == "person" and person["score"] == pytest.approx(0.898, abs=0.01)
    # The stored reference: onnxruntime + the Python decoder on the same model (another runtime).
    reference = cv2.imread(str(DATA / "astronaut_person_ort.png"), cv2.IMREAD_GRAYSCALE) > 0
    ours = mask(tmp_path / "m")
    assert (ours & reference).sum() / (ours | reference).sum() > 0.98
    assert main.main(["model", "check", str(model)]) == 0
