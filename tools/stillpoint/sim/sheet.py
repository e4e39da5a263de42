"""A contact sheet of the scenarios: colour, depth and person mask of one frame each."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from PIL import Image

from stillpoint.sim.generate import DEFAULT_FPS, SCENARIOS, FrameWriter, SimRequest, colour_png
from stillpoint.sim.render import CAMERAS
from stillpoint.sim.scene import load_scene

TILE_WIDTH = 320
PALETTE_COLOURS = 256
DEPTH_DISPLAY_MAX_M = 8.0
MASK_COLOURS = ((0, 0, 0), (60, 60, 230), (60, 200, 60), (230, 120, 40))  # BGR per instance


def _depth_tile(depth: np.ndarray) -> np.ndarray:
    scaled = np.clip(np.nan_to_num(depth, posinf=0) / DEPTH_DISPLAY_MAX_M, 0, 1)
    return cv2.applyColorMap((scaled * 255).astype(np.uint8), cv2.COLORMAP_VIRIDIS)


def _mask_tile(colour_bgr: np.ndarray, instance: np.ndarray) -> np.ndarray:
    overlay = np.zeros_like(colour_bgr)
    for k in range(1, int(instance.max()) + 1):
        overlay[instance == k] = MASK_COLOURS[min(k, len(MASK_COLOURS) - 1)]
    return np.where(
        instance[..., None] > 0, cv2.addWeighted(colour_bgr, 0.4, overlay, 0.6, 0), colour_bgr // 3
    )


def _row(label: str, colour: np.ndarray, depth: np.ndarray, instance: np.ndarray) -> np.ndarray:
    tiles = [colour, _depth_tile(depth), _mask_tile(colour, instance)]
    height = round(TILE_WIDTH * colour.shape[0] / colour.shape[1])
    tiles = [cv2.resize(tile, (TILE_WIDTH, height), interpolation=cv2.INTER_AREA) for tile in tiles]
    row = np.hstack(tiles)
    cv2.putText(row, label, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2, cv2.LINE_AA)
    return row


def contact_sheet(out: Path, frame: int = 75, augmented: Path | None = None) -> None:
    scene = load_scene()
    camera = CAMERAS["reference"]
    rows = []
    t = frame / DEFAULT_FPS
    for name, scenario in SCENARIOS.items():
        # each scenario as generate() makes it: its motion, blur and depth model
        writer = FrameWriter(SimRequest(out, name, "reference", frames=frame + 1), scene, out.parent)
        pose = writer.path.pose(t)
        result, colour = writer.render_camera(pose, t, **writer.render_options())
        rng = np.random.default_rng(frame)
        depth = writer.depth(result, rng)
        sigma = scenario.noise_sigma if scenario.noise_sigma is not None else camera.noise_sigma
        rows.append(
            _row(f"{name} (colour | depth | people)", colour_png(colour, sigma, rng), depth, result.instance)
        )
    if augmented is not None:
        masks = sorted((Path(augmented) / "mask").glob("*.png"))
        best = max(masks, key=lambda m: (cv2.imread(str(m), 0) > 0).mean())
        colour = cv2.imread(str(Path(augmented) / "rgb" / best.name))
        depth_files = sorted((Path(augmented) / "depth").glob("*.png"))
        index = masks.index(best)
        depth = cv2.imread(str(depth_files[index]), cv2.IMREAD_UNCHANGED) / 5000.0
        instance = cv2.imread(str(best), 0)
        rows.append(_row("augmented real sequence", colour, depth, instance))
    width = max(row.shape[1] for row in rows)
    sheet = np.vstack([np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0))) for r in rows])
    # A 256-colour palette keeps the PNG small enough for the docs (noise does not compress).
    Image.fromarray(cv2.cvtColor(sheet, cv2.COLOR_BGR2RGB)).quantize(PALETTE_COLOURS).save(out, optimize=True)
