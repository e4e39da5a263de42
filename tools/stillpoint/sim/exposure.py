"""What the camera's shutter does to a frame: rolling-shutter row times and motion blur.

Timing: a frame's stamp is the middle of the exposure of its middle row. With a rolling shutter of
readout time R, row r is exposed around stamp + (r / (H - 1) - 1/2) R; with a global shutter every
row at the stamp. Ground truth is the pose at the stamp.

Motion blur integrates the image over the exposure time E. The frame is rendered once, at each
row's mid-exposure; the image at a time tau within the exposure is that rendering moved by each
pixel's own image motion, which follows from its depth and the camera's poses at the row's time and
tau later (p' = project(T(t + tau)^-1 T(t) depth K^-1 p)); the blurred frame is the mean over
evenly spaced tau, with as many samples as keep them at most BLUR_SAMPLE_SPACING_PX apart on the
image. The motion is computed exactly at both ends of the exposure and taken as quadratic in tau
in between (it is zero at tau = 0): over an exposure of milliseconds the terms left out are far
below a pixel. This is exact for rotation and, for translation, away from depth edges (a surface revealed
during the exposure is not rendered). Depth is not blurred (the depth sensor's own exposure is not
modelled); people's own motion during the exposure is not blurred either.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import cv2
import numpy as np

from stillpoint.sim.render import CameraModel

BLUR_SAMPLE_SPACING_PX = 0.5  # [px] largest image motion between two samples of the exposure
BLUR_MAX_SAMPLES = 64  # the most samples one frame's blur takes

PoseAt = Callable[[float], np.ndarray]  # T_wc (4x4) at a time [s]


def row_offsets(camera: CameraModel, readout_s: float) -> np.ndarray:
    """Each image row's exposure time relative to the frame's stamp [s] (zeros: a global shutter)."""
    rows = np.arange(camera.height, dtype=float)
    return (rows / max(camera.height - 1, 1) - 0.5) * readout_s


def row_poses(pose_at: PoseAt, t: float, offsets: np.ndarray) -> np.ndarray:
    """H x 4 x 4: T_wc of every row at t + its offset (a rolling shutter)."""
    return np.stack([pose_at(t + offset) for offset in offsets])


def _pixel_rays(camera: CameraModel) -> np.ndarray:
    v, u = np.mgrid[0 : camera.height, 0 : camera.width].astype(np.float64)
    return np.stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, np.ones_like(u)], axis=-1)


def _poses_per_row(pose_at: PoseAt, t: float, offsets: np.ndarray) -> np.ndarray:
    """T_wc per row (H x 4 x 4); one evaluation shared by all rows for a global shutter."""
    if not offsets.any():
        return np.broadcast_to(pose_at(t), (len(offsets), 4, 4))
    return row_poses(pose_at, t, offsets)


class FlowField:
    """Where each pixel of the rendering (at its row's mid-exposure) appears tau later."""

    def __init__(
        self, camera: CameraModel, depth: np.ndarray, pose_at: PoseAt, t: float, offsets: np.ndarray
    ):
        self.camera, self.pose_at, self.t, self.offsets = camera, pose_at, t, offsets
        self.valid = np.isfinite(depth) & (depth > 0)
        points = _pixel_rays(camera) * np.where(self.valid, depth, 1.0)[..., None]
        rendered = _poses_per_row(pose_at, t, offsets)
        self.points_w = np.einsum("rij,rwj->rwi", rendered[:, :3, :3], points) + rendered[:, None, :3, 3]
        v, u = np.mgrid[0 : camera.height, 0 : camera.width].astype(np.float64)
        self.pixels = np.stack([u, v], axis=-1)

    def flow(self, tau: float) -> np.ndarray:
        """H x W x 2: image motion [px] from the rendering to tau later (0 where unknown)."""
        later = _poses_per_row(self.pose_at, self.t + tau, self.offsets)
        rotation_cw = np.transpose(later[:, :3, :3], (0, 2, 1))
        local = np.einsum("rij,rwj->rwi", rotation_cw, self.points_w - later[:, None, :3, 3])
        ahead = self.valid & (local[..., 2] > 1e-6)
        z = np.where(ahead, local[..., 2], 1.0)
        camera = self.camera
        moved = np.stack(
            [camera.fx * local[..., 0] / z + camera.cx, camera.fy * local[..., 1] / z + camera.cy], -1
        )
        return np.where(ahead[..., None], moved - self.pixels, 0.0)


def blur_samples(flow_start: np.ndarray, flow_end: np.ndarray) -> int:
    """Samples over the exposure so that no pixel moves more than BLUR_SAMPLE_SPACING_PX between two."""
    travel = float(np.linalg.norm(flow_end - flow_start, axis=-1).max(initial=0.0))
    return int(min(max(math.ceil(travel / BLUR_SAMPLE_SPACING_PX), 1), BLUR_MAX_SAMPLES))


def motion_blur(
    colour: np.ndarray,
    depth: np.ndarray,
    camera: CameraModel,
    pose_at: PoseAt,
    t: float,
    exposure_s: float,
    offsets: np.ndarray,
) -> tuple[np.ndarray, int]:
    """The colour image (H x W x 3 float32) averaged over the exposure, and the samples it took."""
    if exposure_s <= 0:
        return colour, 1
    field = FlowField(camera, depth, pose_at, t, offsets)
    half = exposure_s / 2
    start, end = field.flow(-half), field.flow(half)
    samples = blur_samples(start, end)
    if samples == 1:
        return colour, 1
    # flow(tau) = a tau + b tau^2 through flow(-half) = start, flow(0) = 0, flow(half) = end
    linear = ((end - start) / (2 * half)).astype(np.float32)
    quadratic = ((end + start) / (2 * half * half)).astype(np.float32)
    total = np.zeros_like(colour, dtype=np.float32)
    pixels = field.pixels.astype(np.float32)
    for index in range(samples):
        tau = exposure_s * ((index + 0.5) / samples - 0.5)
        # the image at tau shows at p what the rendering shows at p - flow (flow taken at p: it is smooth)
        source = pixels - (linear * np.float32(tau) + quadratic * np.float32(tau * tau))
        total += cv2.remap(
            colour, source[..., 0], source[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
        )
    return total / samples, samples
