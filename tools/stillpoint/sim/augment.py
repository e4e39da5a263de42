"""Composite walking people into a real RGB-D sequence (TUM layout), with exact masks.

The people are the simulator's billboards (cut-out photographs) placed in the world frame of the
sequence's ground truth: they walk back and forth across the first frame's view, centred on its
optical axis in front of the scene (at a fraction of the first frame's median depth), at
different distances and speeds. Each frame is rendered from its ground-truth camera pose with the
camera's intrinsics, and a person pixel replaces the real colour and depth where the person is
nearer than the real surface (or the real depth is missing); real surfaces in front of a person
hide it. The masks are exactly the replaced pixels, and the real ground truth is kept, so a
masked SLAM run can be scored against it. The composited people are rendered without lens
distortion (the background keeps its own).
"""

from __future__ import annotations

import json
import math
import shutil
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import yaml
from scipy.spatial.transform import Rotation, Slerp

from stillpoint.errors import StillpointError
from stillpoint.io.atomic import atomic_directory, refuse_to_replace
from stillpoint.io.trajectory_files import read_tum
from stillpoint.paths import repo_root
from stillpoint.sim.render import CameraModel, Renderer
from stillpoint.sim.scene import Agent, Route, Scene

ASSOCIATION_MAX_DT = 0.02  # [s] rgb/depth pairing, as stillpoint-slam's default
GROUND_TRUTH_MAX_DT = 0.02  # [s] a frame needs a ground-truth pose this close to be composited
PERSON_NOISE_SIGMA = 0.007  # image noise added to person pixels, like the real sensor's
WALK_HALF_WIDTH_M = 1.6  # people walk from -this to +this across the first view
WALK_DEPTH_FRACTIONS = (0.55, 0.7, 0.8, 0.62)  # of the first frame's median depth
MIN_WALK_DISTANCE_M = 0.8
WALK_SPEEDS = (0.7, 0.5, 0.9, 0.6)
PERSON_PICTURE_HEIGHT_M = 0.9
PERSON_PICTURE_WIDTH_M = 0.9


@dataclass
class AugmentRequest:
    dataset: Path
    out: Path
    people: int = 1
    config: Path | None = None
    seed: int = 0
    force: bool = False  # replace an existing output folder


def _camera(config: Path, image_size: tuple[int, int]) -> tuple[CameraModel, float]:
    data = yaml.safe_load(config.read_text()) or {}
    camera = data.get("camera") or {}
    missing = [key for key in ("fx", "fy", "cx", "cy") if key not in camera]
    if missing:
        raise StillpointError(f"{config}: camera section lacks {', '.join(missing)}")
    factor = float(camera.get("depth_factor", 5000.0))
    width, height = image_size
    model = CameraModel(
        width,
        height,
        float(camera["fx"]),
        float(camera["fy"]),
        float(camera["cx"]),
        float(camera["cy"]),
        0.0,
        float(camera.get("depth_near", 0.1)),
        float(camera.get("depth_far", 10.0)),
        PERSON_NOISE_SIGMA,
    )
    return model, factor


def _list(path: Path) -> list[tuple[float, str]]:
    if not path.is_file():
        raise StillpointError(f"{path}: missing (expected a TUM-layout dataset)")
    rows = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        parts = text.split()
        if len(parts) != 2:
            raise StillpointError(f"{path}:{number}: expected 'timestamp filename'")
        rows.append((float(parts[0]), parts[1]))
    return rows


def _associate(rgb: list[tuple[float, str]], depth: list[tuple[float, str]]) -> list[tuple[int, int]]:
    candidates = sorted(
        (abs(tr - td), i, j)
        for i, (tr, _) in enumerate(rgb)
        for j, (td, _) in enumerate(depth)
        if abs(tr - td) <= ASSOCIATION_MAX_DT
    )
    used_rgb, used_depth, pairs = set(), set(), []
    for _, i, j in candidates:
        if i not in used_rgb and j not in used_depth:
            used_rgb.add(i)
            used_depth.add(j)
            pairs.append((i, j))
    return sorted(pairs)


def _pose_interpolator(groundtruth: Path):
    trajectory = read_tum(groundtruth, allow_duplicates=True)
    stamps = trajectory.timestamps
    keep = np.concatenate([[True], np.diff(stamps) > 0])
    stamps, positions = stamps[keep], trajectory.positions_xyz[keep]
    rotations = Rotation.from_quat(np.roll(trajectory.orientations_quat_wxyz[keep], -1, axis=1))
    slerp = Slerp(stamps, rotations)

    def pose(t: float) -> np.ndarray | None:
        index = np.searchsorted(stamps, t)
        near = min(abs(stamps[min(index, len(stamps) - 1)] - t), abs(stamps[max(index - 1, 0)] - t))
        if t < stamps[0] or t > stamps[-1] or near > GROUND_TRUTH_MAX_DT:
            return None
        result = np.eye(4)
        result[:3, :3] = slerp([t]).as_matrix()[0]
        result[:3, 3] = [np.interp(t, stamps, positions[:, k]) for k in range(3)]
        return result

    return pose


def walkers(first_pose: np.ndarray, median_depth: float, count: int, seed: int) -> list[Agent]:
    """People walking across the first frame's view, in the ground truth's world frame (z up)."""
    axis = first_pose[:3, 2]
    horizontal = np.array([axis[0], axis[1], 0.0])
    if np.linalg.norm(horizontal) < 1e-6:
        raise StillpointError("the first camera looks straight up or down; cannot place walkers")
    horizontal /= np.linalg.norm(horizontal)
    across = np.array([-horizontal[1], horizontal[0], 0.0])
    rng = np.random.default_rng(seed)
    agents = []
    for k in range(count):
        distance = max(
            MIN_WALK_DISTANCE_M, WALK_DEPTH_FRACTIONS[k % len(WALK_DEPTH_FRACTIONS)] * median_depth
        )
        centre = first_pose[:3, 3] + axis * distance
        a = centre - across * WALK_HALF_WIDTH_M
        b = centre + across * WALK_HALF_WIDTH_M
        texture = "person:astronaut" if k % 2 == 0 else "person:cameraman"
        height = PERSON_PICTURE_HEIGHT_M * (1.45 if texture == "person:cameraman" else 1.0)
        width = PERSON_PICTURE_WIDTH_M * (1.45 if texture == "person:cameraman" else 1.0)
        bottom = centre[2] - height / 2
        agents.append(
            Agent(
                texture,
                width,
                bottom,
                bottom + height,
                WALK_SPEEDS[k % len(WALK_SPEEDS)],
                [(a[0], a[1]), (b[0], b[1])],
                pause=0.5,
                start=float(rng.uniform(0, 4)),
            )
        )
    return agents


def augment(request: AugmentRequest) -> dict:
    dataset = Path(request.dataset)
    if request.people < 1:
        raise StillpointError(f"--people must be >= 1, got {request.people}")
    config = request.config or repo_root() / "configs" / "tum_fr1.yaml"
    rgb, depth = _list(dataset / "rgb.txt"), _list(dataset / "depth.txt")
    groundtruth = dataset / "groundtruth.txt"
    if not groundtruth.is_file():
        raise StillpointError(f"{groundtruth}: missing; augmenting needs the ground-truth poses")
    pairs = _associate(rgb, depth)
    if not pairs:
        raise StillpointError(f"{dataset}: no rgb/depth pairs within {ASSOCIATION_MAX_DT} s")
    first = cv2.imread(str(dataset / rgb[pairs[0][0]][1]))
    if first is None:
        raise StillpointError(f"{dataset / rgb[pairs[0][0]][1]}: cannot be read")
    camera, depth_factor = _camera(config, (first.shape[1], first.shape[0]))
    pose_at = _pose_interpolator(groundtruth)
    t0 = rgb[pairs[0][0]][0]
    first_pose = pose_at(t0)
    if first_pose is None:
        raise StillpointError(
            f"{groundtruth}: no pose within {GROUND_TRUTH_MAX_DT} s of the first frame {t0}"
        )
    first_depth = cv2.imread(str(dataset / depth[pairs[0][1]][1]), cv2.IMREAD_UNCHANGED)
    valid = first_depth[first_depth > 0] if first_depth is not None else np.array([])
    if valid.size == 0:
        raise StillpointError(f"{dataset / depth[pairs[0][1]][1]}: the first depth image has no valid pixel")
    agents = walkers(first_pose, float(np.median(valid)) / depth_factor, request.people, request.seed)
    scene = Scene(None, [], None, None, [], [], 1.0, agents, Route([(0, 0), (1, 0)], 1.0, 1.0, 90.0, 0.0))
    renderer = Renderer(scene, camera)
    rng = np.random.default_rng(request.seed)
    written, skipped, masked_fraction = 0, 0, []
    refuse_to_replace(request.out, request.force)
    with atomic_directory(request.out) as folder:
        for sub in ("rgb", "depth", "mask"):
            (folder / sub).mkdir()
        rgb_lines, depth_lines = ["# color images (people composited)"], ["# depth maps (people composited)"]
        for i, j in pairs:
            t, rgb_name = rgb[i]
            pose = pose_at(t)
            if pose is None:
                skipped += 1
                continue
            colour = cv2.imread(str(dataset / rgb_name), cv2.IMREAD_COLOR)
            raw_depth = cv2.imread(str(dataset / depth[j][1]), cv2.IMREAD_UNCHANGED)
            if colour is None or raw_depth is None or raw_depth.dtype != np.uint16:
                raise StillpointError(f"{dataset}: frame {rgb_name} or its 16-bit depth cannot be read")
            people = renderer.render(pose, t - t0, lights_on=False)
            real = raw_depth.astype(np.float64) / depth_factor
            replace = (people.instance > 0) & ((real == 0) | (people.depth < real))
            person_rgb = np.clip(
                people.colour
                + rng.standard_normal(people.colour.shape, dtype=np.float32) * PERSON_NOISE_SIGMA,
                0,
                1,
            )
            colour[replace] = (person_rgb[replace][:, ::-1] * 255 + 0.5).astype(np.uint8)
            out_depth = raw_depth.copy()
            out_depth[replace] = np.round(people.depth[replace] * depth_factor).astype(np.uint16)
            mask = np.where(replace, people.instance, 0).astype(np.uint8)
            cv2.imwrite(str(folder / rgb_name), colour)
            cv2.imwrite(str(folder / "depth" / Path(depth[j][1]).name), out_depth)
            cv2.imwrite(str(folder / "mask" / Path(rgb_name).name), mask)
            rgb_lines.append(f"{rgb_name.split('/')[-1].removesuffix('.png')} rgb/{Path(rgb_name).name}")
            depth_lines.append(
                f"{depth[j][1].split('/')[-1].removesuffix('.png')} depth/{Path(depth[j][1]).name}"
            )
            masked_fraction.append(float(replace.mean()))
            written += 1
        if written == 0:
            raise StillpointError(
                f"{dataset}: no frame has a ground-truth pose within {GROUND_TRUTH_MAX_DT} s"
            )
        (folder / "rgb.txt").write_text("\n".join(rgb_lines) + "\n")
        (folder / "depth.txt").write_text("\n".join(depth_lines) + "\n")
        shutil.copyfile(groundtruth, folder / "groundtruth.txt")
        record = {
            "generator": "stillpoint sim augment",
            "source": str(dataset),
            "config": str(config),
            "people": request.people,
            "seed": request.seed,
            "frames": written,
            "skipped": skipped,
            "mean_masked_fraction": float(np.mean(masked_fraction)),
            "frames_with_person": int(sum(f > 0 for f in masked_fraction)),
            "walk_distances_m": [
                round(float(np.linalg.norm(np.array(a.path[0]) - first_pose[:2, 3])), 3) for a in agents
            ],
            "first_yaw_deg": math.degrees(math.atan2(first_pose[1, 2], first_pose[0, 2])),
        }
        (folder / "augment.json").write_text(json.dumps(record, indent=2) + "\n")
    return record
