"""Tracked matches against exact ground truth (simulated sequences, issue #21's diagnosis).

For each map point, its first tracked view is back-projected with that frame's depth image and
true pose: the point's true position as the run first saw it. In every later frame that tracks the
point, the residual is the tracked keypoint minus that position projected with the frame's true
pose. A wrong match lies far off (`outlier_px`); a correct one off by the keypoint's own error,
which is split along and across the blur streak: the image motion of the point over the exposure
(its projections at stamp - E/2 and stamp + E/2). Blur spreads a keypoint along the streak, so on
fast frames the along-streak error outgrows the across-streak one, and a systematic shift along it
shows in the signed mean. And the pose the frame's compared matches give against those true
positions (PnP-RANSAC, the outliers left out): how far its own measurements leave the pose from
the truth even with a perfect map.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import cv2
import numpy as np

PoseAt = Callable[[float], np.ndarray]  # T_wc (4x4) at a time [s]
DepthAt = Callable[[float], np.ndarray]  # depth image [m] (0: none) of the frame at a time [s]

MIN_STREAK_PX = 1e-6  # shorter: no direction to split the residual along
MIN_PNP_MATCHES = 6  # fewer compared matches: no pose from them
PNP_ITERATIONS = 200
STEP_PERCENTILE = 90  # the pooled step error's upper figure


@dataclass(frozen=True)
class Pinhole:
    fx: float
    fy: float
    cx: float
    cy: float

    def project(self, T_wc: np.ndarray, point_w: np.ndarray) -> np.ndarray | None:
        """The pixel of a world point seen from T_wc (None behind the camera)."""
        T_cw = np.linalg.inv(T_wc)
        p = T_cw[:3, :3] @ point_w + T_cw[:3, 3]
        if p[2] <= 0:
            return None
        return np.array([self.fx * p[0] / p[2] + self.cx, self.fy * p[1] / p[2] + self.cy])

    def back_project(self, T_wc: np.ndarray, pixel: np.ndarray, depth: float) -> np.ndarray:
        ray = np.array([(pixel[0] - self.cx) / self.fx, (pixel[1] - self.cy) / self.fy, 1.0])
        return T_wc[:3, :3] @ (ray * depth) + T_wc[:3, 3]

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class TrackedFrame:
    frame: int
    t: float
    pixels: np.ndarray  # (N, 2) tracked keypoints
    points: np.ndarray  # (N,) their map point ids
    map: int = 0  # the atlas map the ids belong to (ids repeat across maps)


@dataclass(frozen=True)
class FrameResiduals:
    frame: int
    t: float
    tracked: int  # keypoints with a map point
    compared: int  # of them, points first seen in an earlier frame (with depth there)
    outliers: int  # residual above outlier_px: wrong matches
    median_px: float | None  # |residual|, every compared match
    streak_px: float | None  # median streak length (None: no exposure)
    along_mean_px: float | None  # signed, along the streak (start -> end of the exposure); inliers
    along_median_abs_px: float | None
    across_median_abs_px: float | None
    truth_pose_mm: float | None = None  # the PnP pose of the compared matches: its centre's error
    truth_pose_deg: float | None = None  # and its rotation's
    step_mm: float | None = None  # the run's own step from the previous frame against the truth's


def _pose_error(
    camera: Pinhole, T_wc: np.ndarray, points_w: list[np.ndarray], pixels: list[np.ndarray], outlier_px: float
) -> tuple[float | None, float | None]:
    """The pose PnP-RANSAC finds from the matches, against the true T_wc: (mm, degrees)."""
    if len(points_w) < MIN_PNP_MATCHES:
        return None, None
    solved, rvec, tvec, _ = cv2.solvePnPRansac(
        np.array(points_w, float),
        np.array(pixels, float),
        camera.matrix(),
        None,
        iterationsCount=PNP_ITERATIONS,
        reprojectionError=outlier_px,
    )
    if not solved:
        return None, None
    R_cw, _ = cv2.Rodrigues(rvec)
    centre = -R_cw.T @ tvec.reshape(3)
    rotation = R_cw @ T_wc[:3, :3]  # R_cw(estimate) R_wc(truth): the identity when exact
    angle = np.degrees(np.arccos(np.clip((np.trace(rotation) - 1.0) / 2.0, -1.0, 1.0)))
    return float(np.linalg.norm(centre - T_wc[:3, 3]) * 1000.0), float(angle)


def _depth_at_pixel(depth: np.ndarray, pixel: np.ndarray) -> float:
    column, row = round(float(pixel[0])), round(float(pixel[1]))
    if not (0 <= row < depth.shape[0] and 0 <= column < depth.shape[1]):
        return 0.0
    value = float(depth[row, column])
    return value if np.isfinite(value) and value > 0 else 0.0


def _along_streak(
    residual: np.ndarray, start: np.ndarray | None, end: np.ndarray | None
) -> tuple[float, float, float] | None:
    """The residual's signed component along the streak start -> end, its size across it, and
    the streak's length [px]; None when the streak has no direction."""
    if start is None or end is None or np.linalg.norm(end - start) < MIN_STREAK_PX:
        return None
    streak = end - start
    length = float(np.linalg.norm(streak))
    along = float(residual @ streak) / length
    across = abs(float(residual[0] * streak[1] - residual[1] * streak[0])) / length
    return along, across, length


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def match_residuals(
    frames: list[TrackedFrame],
    pose_at: PoseAt,
    depth_at: DepthAt,
    camera: Pinhole,
    exposure_s: float,
    outlier_px: float,
) -> list[FrameResiduals]:
    """Per frame (in the order given, which must be the run's), the residuals described above."""
    reference: dict[tuple[int, int], np.ndarray] = {}  # (map, point id) -> true position
    out = []
    for tracked in frames:
        T_wc = pose_at(tracked.t)
        depth = None
        streak_ends = (pose_at(tracked.t - exposure_s / 2), pose_at(tracked.t + exposure_s / 2))
        residuals, along, across, streaks, pnp_points, pnp_pixels = [], [], [], [], [], []
        for pixel, point in zip(tracked.pixels, tracked.points):
            key = (tracked.map, int(point))
            if key not in reference:
                depth = depth_at(tracked.t) if depth is None else depth
                z = _depth_at_pixel(depth, pixel)
                if z > 0:
                    reference[key] = camera.back_project(T_wc, pixel, z)
                continue
            seen = camera.project(T_wc, reference[key])
            if seen is None:
                continue
            d = pixel - seen
            residuals.append(float(np.linalg.norm(d)))
            pnp_points.append(reference[key])
            pnp_pixels.append(pixel)
            if exposure_s <= 0 or residuals[-1] > outlier_px:
                continue
            split = _along_streak(d, *(camera.project(T, reference[key]) for T in streak_ends))
            if split is not None:
                along.append(split[0])
                across.append(split[1])
                streaks.append(split[2])
        pose_mm, pose_deg = _pose_error(camera, T_wc, pnp_points, pnp_pixels, outlier_px)
        out.append(
            FrameResiduals(
                frame=tracked.frame,
                t=tracked.t,
                tracked=len(tracked.points),
                compared=len(residuals),
                outliers=sum(r > outlier_px for r in residuals),
                median_px=_median(residuals),
                streak_px=_median(streaks),
                along_mean_px=float(np.mean(along)) if along else None,
                along_median_abs_px=_median([abs(a) for a in along]),
                across_median_abs_px=_median(across),
                truth_pose_mm=pose_mm,
                truth_pose_deg=pose_deg,
            )
        )
    return out


def step_errors(
    estimate: Mapping[float, np.ndarray], pose_at: PoseAt, stamps: list[float]
) -> dict[float, tuple[float, float]]:
    """Per stamp whose predecessor in `stamps` is in `estimate` too: the error of the estimated
    step from that predecessor (T_wc per stamp, any world frame) against the true step, (mm, deg)."""
    errors = {}
    for before, after in zip(stamps, stamps[1:]):
        if before not in estimate or after not in estimate:
            continue
        step = np.linalg.inv(estimate[before]) @ estimate[after]
        truth = np.linalg.inv(pose_at(before)) @ pose_at(after)
        error = np.linalg.inv(truth) @ step
        angle = np.degrees(np.arccos(np.clip((np.trace(error[:3, :3]) - 1.0) / 2.0, -1.0, 1.0)))
        errors[after] = (float(np.linalg.norm(error[:3, 3]) * 1000.0), float(angle))
    return errors


def pooled_by_streak(
    rows: list[FrameResiduals], edges: Mapping[str, tuple[float, float]]
) -> dict[str, tuple[float | int | None, ...]]:
    """Per streak range name: (frames, then the medians over those frames of: along |.|, across
    |.|, the PnP pose's mm and degrees, the run's step error [mm] and its 90th percentile)."""
    pooled = {}
    for name, (low, high) in edges.items():
        chosen = [
            r
            for r in rows
            if r.streak_px is not None and low <= r.streak_px < high and r.along_median_abs_px is not None
        ]
        pooled[name] = (
            len(chosen),
            _median([r.along_median_abs_px for r in chosen]),
            _median([r.across_median_abs_px for r in chosen]),
            _median([r.truth_pose_mm for r in chosen if r.truth_pose_mm is not None]),
            _median([r.truth_pose_deg for r in chosen if r.truth_pose_deg is not None]),
            _median(steps := [r.step_mm for r in chosen if r.step_mm is not None]),
            float(np.percentile(steps, STEP_PERCENTILE)) if steps else None,
        )
    return pooled
