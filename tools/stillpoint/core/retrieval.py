"""Scoring place retrieval against ground truth (`stillpoint place score`, the retrieval test).

A query is answered right when its best database frame sees the same place: at least
`min_overlap` of the query's pixels with depth (sampled on a grid), moved into the world with the
query's ground-truth pose and into the database frame with its pose, land inside that frame's
image in front of it. Occlusion is not modelled (a wall between the two would still count), which
is exact enough for a room seen from inside. Needs a TUM-layout sequence whose rgb.txt, depth.txt
and groundtruth.txt list one line per frame (what `stillpoint sim` writes).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from stillpoint.errors import StillpointError

GRID_STEP_PX = 8


@dataclass
class Camera:
    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    depth_factor: float


def read_camera(config: Path) -> Camera:
    data = yaml.safe_load(Path(config).read_text()) or {}
    camera = data.get("camera") or {}
    try:
        return Camera(
            *(float(camera[k]) for k in ("fx", "fy", "cx", "cy")),
            int(camera["width"]),
            int(camera["height"]),
            float(camera.get("depth_factor", 5000.0)),
        )
    except (KeyError, TypeError, ValueError) as error:
        raise StillpointError(
            f"{config}: camera section without fx, fy, cx, cy, width, height ({error})"
        ) from None


def _rows(path: Path) -> list[list[str]]:
    if not path.is_file():
        raise StillpointError(
            f"{path}: missing (retrieval scoring needs a TUM-layout sequence with ground truth)"
        )
    return [
        line.split() for line in path.read_text().splitlines() if line.strip() and not line.startswith("#")
    ]


class GroundTruthScene:
    """Per frame of a generated sequence: its depth image and its ground-truth pose T_wc."""

    def __init__(self, dataset: Path, camera: Camera):
        self.dataset, self.camera = Path(dataset), camera
        self.depth = [row[1] for row in _rows(self.dataset / "depth.txt")]
        poses = _rows(self.dataset / "groundtruth.txt")
        if not len(self.depth) == len(poses) == len(_rows(self.dataset / "rgb.txt")):
            raise StillpointError(
                f"{dataset}: rgb.txt, depth.txt and groundtruth.txt must list one line per frame "
                "(a generated sequence); this one does not"
            )
        self.T_wc = []
        for row in poses:
            T = np.eye(4)
            T[:3, :3] = Rotation.from_quat([float(v) for v in row[4:8]]).as_matrix()
            T[:3, 3] = [float(v) for v in row[1:4]]
            self.T_wc.append(T)

    def world_points(self, frame: int) -> np.ndarray:
        depth = cv2.imread(str(self.dataset / self.depth[frame]), cv2.IMREAD_UNCHANGED)
        if depth is None:
            raise StillpointError(f"{self.dataset / self.depth[frame]}: cannot be read")
        c = self.camera
        v, u = np.mgrid[0 : c.height : GRID_STEP_PX, 0 : c.width : GRID_STEP_PX]
        z = depth[v, u].astype(np.float64) / c.depth_factor
        keep = z > 0
        points = np.stack(
            [(u[keep] - c.cx) / c.fx * z[keep], (v[keep] - c.cy) / c.fy * z[keep], z[keep]], axis=1
        )
        T = self.T_wc[frame]
        return points @ T[:3, :3].T + T[:3, 3]

    def overlap(self, query: int, other: int, other_scene: GroundTruthScene | None = None) -> float:
        """Share of the query's depth pixels that frame `other` (of `other_scene`, default this
        one; both in the same world frame) sees in its image."""
        world = self.world_points(query)
        if len(world) == 0:
            return 0.0
        T_cw = np.linalg.inv((other_scene or self).T_wc[other])
        p = world @ T_cw[:3, :3].T + T_cw[:3, 3]
        c = self.camera
        front = p[:, 2] > 1e-6
        u = c.fx * p[front, 0] / p[front, 2] + c.cx
        v = c.fy * p[front, 1] / p[front, 2] + c.cy
        inside = (u >= 0) & (u < c.width) & (v >= 0) & (v < c.height)
        return float(inside.sum()) / len(world)


def score_retrieval(
    report: dict, queries: Path, database: Path, camera: Camera, min_overlap: float = 0.5
) -> dict:
    """Top-1 precision (best match right, over queries with an answer) and recall (best match
    right, over queries for which some database frame sees the same place). `queries` and
    `database` are the report's two sequences (the same one, or two renderings of one scene)."""
    scene = GroundTruthScene(queries, camera)
    other = (
        scene if Path(database).resolve() == Path(queries).resolve() else GroundTruthScene(database, camera)
    )
    frames = [int(f) for f in report["database"]]
    same = other is scene
    right = answered = reachable = 0
    for query in report["queries"]:
        frame, best = int(query["frame"]), int(query["best"])
        if same and frame in frames:
            continue  # its own copy is in the database
        reachable += any(scene.overlap(frame, k, other) >= min_overlap for k in frames)
        if best < 0:
            continue
        answered += 1
        right += scene.overlap(frame, best, other) >= min_overlap
    return {
        "queries": answered,
        "reachable": reachable,
        "right": right,
        "precision": right / answered if answered else 0.0,
        "recall": right / reachable if reachable else 0.0,
        "min_overlap": min_overlap,
    }
