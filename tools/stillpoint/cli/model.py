"""`stillpoint model check|export|rewrite`: YOLO ONNX models for the C++ masker."""

from __future__ import annotations

import argparse
import tempfile
from collections.abc import Sequence
from pathlib import Path

from stillpoint.errors import StillpointError
from stillpoint.model import export
from stillpoint.model.check import check_model


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "model",
        help="check, export and rewrite YOLO ONNX models for the masker",
        description="Checks whether this build's OpenCV computes a YOLO ONNX model correctly (against "
        "onnxruntime), exports Ultralytics weights and rewrites exports so that OpenCV 4.6 runs them.",
    )
    sub = parser.add_subparsers(dest="model_command", required=True, metavar="ACTION")
    check = sub.add_parser("check", help="compare OpenCV (this build) with onnxruntime on a reference image")
    check.add_argument("model", type=Path)
    check.add_argument("--image", type=Path, help="reference image (default: skimage's astronaut)")
    check.set_defaults(handler=lambda args, extra: run_check(args.model, args.image))
    rewrite = sub.add_parser("rewrite", help="apply the OpenCV-4.6 compatibility rewrite to an ONNX file")
    rewrite.add_argument("model", type=Path)
    rewrite.add_argument("--out", type=Path, required=True)
    rewrite.set_defaults(handler=lambda args, extra: run_rewrite(args.model, args.out))
    exporter = sub.add_parser("export", help="Ultralytics export (opset 12, simplify) + rewrite + check")
    exporter.add_argument("--weights", type=Path, required=True, help="e.g. yolo11n-seg.pt")
    exporter.add_argument("--imgsz", type=int, default=640, help="square input side (640)")
    exporter.add_argument("--rect", help="rectangular input HEIGHTxWIDTH instead, e.g. 480x640")
    exporter.add_argument("--out", type=Path, required=True, help="the ONNX file to write")
    exporter.set_defaults(
        handler=lambda args, extra: run_export(args.weights, args.imgsz, args.rect, args.out)
    )


def run_check(model: Path, image: Path | None) -> int:
    report = check_model(model, image)
    print(report.text(), end="")
    return 0 if report.correct else 1


def run_rewrite(model: Path, out: Path) -> int:
    changed = export.rewrite_for_opencv(model, out)
    print(f"wrote {out}: {len(changed)} constant(s) tiled" + (f" ({', '.join(changed)})" if changed else ""))
    return 0


def run_export(weights: Path, imgsz: int, rect_text: str | None, out: Path) -> int:
    rect = export.parse_rect(rect_text)
    if imgsz % 32:
        raise StillpointError(f"--imgsz {imgsz}: must be a multiple of 32")
    with tempfile.TemporaryDirectory(prefix="stillpoint-export-") as temp:
        exported = export.ultralytics_export(weights, imgsz, rect, Path(temp))
        run_rewrite(exported, out)
    return run_check(out, None)


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint model ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["model", *(argv or [])])
