"""Small datasets written by the tests themselves (no shared data needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

WIDTH, HEIGHT = 64, 48

# Masking is on by default and would need a model: these small fixtures run unmasked.
FIXTURE_CONFIG = """dynamic:
  enabled: false
camera:
  type: rgbd
  width: 64
  height: 48
  fx: 50.0
  fy: 50.0
  cx: 32.0
  cy: 24.0
"""


def write_tum(root: Path, frames: int = 5, seed: int = 0) -> Path:
    """A TUM RGB-D folder: rgb/ (8-bit colour), depth/ (16-bit, 5000/m), lists and ground truth."""
    rng = np.random.default_rng(seed)
    (root / "rgb").mkdir(parents=True)
    (root / "depth").mkdir()
    rgb_lines, depth_lines, gt_lines = ["# color images"], ["# depth maps"], []
    for i in range(frames):
        t_rgb, t_depth = f"{1000 + i / 30:.6f}", f"{1000 + i / 30 + 0.004:.6f}"
        colour = rng.integers(0, 256, size=(HEIGHT, WIDTH, 3), dtype=np.uint8)
        Image.fromarray(colour).save(root / "rgb" / f"{t_rgb}.png")
        depth = np.full((HEIGHT, WIDTH), 5000 + i, dtype=np.uint16)
        Image.fromarray(depth).save(root / "depth" / f"{t_depth}.png")
        rgb_lines.append(f"{t_rgb} rgb/{t_rgb}.png")
        depth_lines.append(f"{t_depth} depth/{t_depth}.png")
        # a curve (not a line: SE(3) alignment needs positions that span a plane at least)
        gt_lines.append(f"{t_rgb} {0.01 * i:.6f} {0.1 * np.sin(i / 5):.6f} {0.002 * i * i:.6f} 0 0 0 1")
    (root / "rgb.txt").write_text("\n".join(rgb_lines) + "\n")
    (root / "depth.txt").write_text("\n".join(depth_lines) + "\n")
    (root / "groundtruth.txt").write_text("\n".join(gt_lines) + "\n")
    return root
