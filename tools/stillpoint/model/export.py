"""`stillpoint model export`: Ultralytics ONNX export, the OpenCV-4.6 rewrite, then `check`.

Ultralytics (and torch) are an optional extra (`pip install -e .[export]`); everything else here
works without them. The export uses opset 12 and onnx-simplifier, as the shared models' notes
recommend for OpenCV 4.x, then tiles the box decode's broadcast constants (model/graph.py).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import onnx

from stillpoint.errors import StillpointError
from stillpoint.model import graph

OPSET = 12


def parse_rect(text: str | None) -> tuple[int, int] | None:
    """'480x640' (height x width, the Ultralytics imgsz order) -> (480, 640)."""
    if text is None:
        return None
    try:
        height, width = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise StillpointError(f"--rect {text}: expected HEIGHTxWIDTH, e.g. 480x640") from None
    if height % 32 or width % 32 or height <= 0 or width <= 0:
        raise StillpointError(f"--rect {text}: both sides must be positive multiples of 32")
    return height, width


def rewrite_for_opencv(source: Path, target: Path) -> list[str]:
    """Writes `source` with the OpenCV-4.6 compatibility rewrite to `target`; returns what changed."""
    model = graph.load(source)
    changed = graph.tile_broadcast_constants(model)
    graph.interface(model, source)  # the result must still have the YOLO interface
    temporary = target.with_suffix(target.suffix + ".partial")
    onnx.save(model, str(temporary))
    temporary.replace(target)
    return changed


def ultralytics_export(weights: Path, imgsz: int, rect: tuple[int, int] | None, folder: Path) -> Path:
    try:
        from ultralytics import YOLO
    except ImportError:
        raise StillpointError(
            "model export needs Ultralytics (and torch): pip install -e '.[export]' "
            "(an optional extra; checking and rewriting models works without it)"
        ) from None
    if not Path(weights).is_file():
        raise StillpointError(f"{weights}: no such weights file")
    copy = folder / Path(weights).name
    shutil.copy(weights, copy)
    size = list(rect) if rect else imgsz
    exported = YOLO(str(copy)).export(format="onnx", opset=OPSET, simplify=True, imgsz=size, dynamic=False)
    return Path(exported)
