"""`stillpoint view`: a rerun recording of a finished run.

Entities (all in the SLAM world frame; rerun's "frame" and "stamp" timelines are the run's frame
index and its timestamps):
  world/estimate/<map>      the estimated trajectory of each map (line strip, static)
  world/reference           the ground truth, aligned into the SLAM frame as `stillpoint eval`
                            aligns the estimate to it (SE(3) Umeyama over the associated poses)
  world/map                 map.ply's points, coloured by height (static)
  world/keyframes/<k>       each keyframe as a camera frustum, from the frame it was made at
  world/camera              the tracked camera at each frame (pose + pinhole), with
  world/camera/image        the frame's image (with --dataset), its dynamic mask (run with
                            --save-masks) and its keypoints, tracked or not (--save-features)
  series/...                per-frame time series from run.json (stage times, matches, inliers,
                            masked area, features, local map, memory, state)
  events                    new maps, losses, relocalisations, returns to an older map, loops
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from evo.core.trajectory import PoseTrajectory3D

from stillpoint.core.corrections import correct_reference
from stillpoint.core.evaluation import EvalOptions, evaluate
from stillpoint.errors import StillpointError, warn
from stillpoint.io.datasets import find_groundtruth, frame_images
from stillpoint.io.trajectory_files import read_trajectory
from stillpoint.view.run_data import FrameFeatures, RunData, load_run

APPLICATION_ID = "stillpoint"
STAMP_MATCH_S = 1e-3  # a dataset image belongs to a run frame when their stamps differ by less
MASK_RGBA = (255, 40, 200, 110)  # the overlay of masked (dynamic) pixels; the rest transparent
TRACKED_RGB = (40, 220, 60)
UNTRACKED_RGB = (255, 150, 0)
ESTIMATE_RGB = (30, 120, 255)
OTHER_MAP_RGB = (170, 90, 255)
REFERENCE_RGB = (120, 120, 120)
KEYFRAME_RGB = (255, 60, 60)
FRUSTUM_DEPTH_M = 0.1  # how far keyframe and camera frusta reach [m]
KEYPOINT_RADIUS_PX = 2.0
DEFAULT_JPEG_QUALITY = 90
STATE_CODES = {"NOT_INITIALIZED": 0, "OK": 1, "RECENTLY_LOST": 2, "LOST": 3}
SERIES = {  # run.json frame field path -> series entity
    ("matches",): "series/tracking/matches",
    ("inliers",): "series/tracking/inliers",
    ("features",): "series/features/extracted",
    ("masked_area",): "series/masking/masked_area",
    ("local_map", "keyframes"): "series/local_map/keyframes",
    ("local_map", "points"): "series/local_map/points",
    ("rss_mb",): "series/memory/rss_mb",
}


@dataclass
class ViewRequest:
    run: Path
    dataset: Path | None = None
    reference: Path | None = None
    reference_correction: str = "none"
    image_every: int = 1  # log every Nth frame's image (1: all)
    jpeg_quality: int | None = DEFAULT_JPEG_QUALITY  # None: the dataset's image files as they are


@dataclass
class ViewSummary:
    frames: int
    images: int
    masks: int
    features: int
    keyframes: int
    map_points: int
    reference: Path | None
    ate_rmse: float | None


def _rr():
    try:
        import rerun
    except ImportError:
        raise StillpointError(
            "the rerun-sdk package is not installed in this environment; run tools/setup.sh (or "
            "`pip install rerun-sdk`)"
        ) from None
    return rerun


def _quaternion_xyzw(trajectory: PoseTrajectory3D) -> np.ndarray:
    return np.roll(trajectory.orientations_quat_wxyz, -1, axis=1)


def height_colours(points: np.ndarray) -> np.ndarray:
    """Colours from blue (low) to red (high); height is -y (the first camera's y points down)."""
    if len(points) == 0:
        return np.zeros((0, 3), np.uint8)
    height = -points[:, 1]
    low, high = np.percentile(height, [2, 98])
    t = np.clip((height - low) / max(high - low, 1e-9), 0.0, 1.0)
    return np.stack([255 * t, 80 + 100 * (1 - np.abs(2 * t - 1)), 255 * (1 - t)], axis=1).astype(np.uint8)


def pinhole(rr, width: int, height: int, fx: float, fy: float, cx: float, cy: float, colour=None):
    """A camera frustum (and the image plane its 2-D entities are drawn in)."""
    return rr.Pinhole(
        focal_length=[fx, fy],
        principal_point=[cx, cy],
        width=width,
        height=height,
        camera_xyz=rr.ViewCoordinates.RDF,
        image_plane_distance=FRUSTUM_DEPTH_M,
        color=colour,
    )


def keypoints(rr, features: FrameFeatures):
    """A frame's keypoints: tracked green, untracked orange, larger on coarser pyramid levels."""
    colours = np.where(features.tracked[:, None], TRACKED_RGB, UNTRACKED_RGB).astype(np.uint8)
    positions = np.stack([features.x, features.y], axis=1)
    return rr.Points2D(positions, colors=colours, radii=KEYPOINT_RADIUS_PX * (1 + features.level))


def mask_overlay(rr, mask: np.ndarray):
    """A boolean mask as a PNG overlay (a raw per-pixel image costs ~100x more in the recording)."""
    import cv2

    rgba = np.zeros((*mask.shape, 4), np.uint8)
    rgba[mask] = MASK_RGBA[2::-1] + MASK_RGBA[3:]  # OpenCV writes BGRA
    ok, png = cv2.imencode(".png", rgba)
    if not ok:
        raise StillpointError("could not encode a mask overlay")
    return rr.EncodedImage(contents=png.tobytes(), media_type="image/png")


def reference_in_slam_frame(
    run: RunData, reference_file: Path, correction: str
) -> tuple[np.ndarray, float | None]:
    """The whole reference trajectory's positions in the SLAM world frame, and the ATE RMSE of
    the alignment (None when the main trajectory could not be aligned)."""
    reference = read_trajectory(reference_file)
    estimate = run.trajectories.get("main")
    positions = correct_reference(reference, correction).positions_xyz
    if estimate is None:
        return positions, None
    try:
        evaluation = evaluate(reference, estimate, EvalOptions(reference_correction=correction))
    except StillpointError as error:
        warn(f"{reference_file}: the reference is shown unaligned ({error})")
        return positions, None
    transform = np.asarray(evaluation.alignment["transform"], float)  # estimate -> reference frame
    scale = float(evaluation.alignment.get("scale", 1.0))
    rotation, translation = transform[:3, :3] / scale, transform[:3, 3]
    in_slam = (positions - translation) @ rotation / scale  # inverse of x_ref = s R x_slam + t
    return in_slam, float(evaluation.metrics["ape_trans"].stats["rmse"])


def _images_by_frame(run: RunData, dataset: Path) -> dict[int, Path]:
    images = frame_images(dataset)
    if not images:
        return {}
    stamps = np.array([stamp for stamp, _ in images])
    found = {}
    for frame in run.frames:
        nearest = int(np.argmin(np.abs(stamps - frame["t"])))
        if abs(stamps[nearest] - frame["t"]) < STAMP_MATCH_S:
            found[int(frame["index"])] = images[nearest][1]
    if run.frames and not found:
        raise StillpointError(
            f"{dataset}: none of its image stamps matches the run's frames; is it the dataset the run used?"
        )
    return found


class RecordingBuilder:
    """Logs one run into a rerun RecordingStream (see the module docstring for the entities)."""

    def __init__(self, rr, stream, run: RunData, jpeg_quality: int | None = DEFAULT_JPEG_QUALITY):
        self.rr, self.stream, self.run, self.jpeg_quality = rr, stream, run, jpeg_quality
        self.counts = {"images": 0, "masks": 0, "features": 0}

    def log(self, entity: str, archetype, static: bool = False) -> None:
        self.stream.log(entity, archetype, static=static)

    def at_frame(self, frame: dict) -> None:
        self.stream.set_time("frame", sequence=int(frame["index"]))
        self.stream.set_time("stamp", timestamp=float(frame["t"]))

    def static_scene(self, reference: np.ndarray | None) -> None:
        rr = self.rr
        self.log("world", rr.ViewCoordinates.RDF, static=True)  # the first camera's axes
        for name, trajectory in self.run.trajectories.items():
            colour = ESTIMATE_RGB if name == "main" else OTHER_MAP_RGB
            self.log(
                f"world/estimate/{name}", rr.LineStrips3D([trajectory.positions_xyz], colors=[colour]), True
            )
        if reference is not None:
            self.log("world/reference", rr.LineStrips3D([reference], colors=[REFERENCE_RGB]), True)
        points = self.run.map_points
        self.log("world/map", rr.Points3D(points, colors=height_colours(points), radii=0.006), True)
        self.log("events", rr.TextLog(f"run {self.run.folder}: {self._summary_text()}"), True)

    def _summary_text(self) -> str:
        summary = self.run.record.get("summary", {})
        keys = ("frames", "tracked", "keyframes", "points", "maps", "losses", "relocalisations", "loops")
        return ", ".join(f"{key} {summary[key]}" for key in keys if key in summary)

    def pinhole(self, colour=None):
        c = self.run.camera
        return pinhole(self.rr, c.width, c.height, c.fx, c.fy, c.cx, c.cy, colour)

    def keyframes(self) -> int:
        keyframes = self.run.keyframes
        if keyframes is None:
            return 0
        frames = {round(float(f["t"]), 6): f for f in self.run.frames}
        quaternions = _quaternion_xyzw(keyframes)
        for k, (stamp, position) in enumerate(zip(keyframes.timestamps, keyframes.positions_xyz)):
            frame = frames.get(round(float(stamp), 6))
            if frame is not None:
                self.at_frame(frame)
            entity = f"world/keyframes/{k}"
            self.log(
                entity, self.rr.Transform3D(translation=position, quaternion=quaternions[k]), frame is None
            )
            self.log(entity, self.pinhole(KEYFRAME_RGB), frame is None)
        return keyframes.num_poses

    def camera(self, frame: dict, poses: dict[float, tuple[np.ndarray, np.ndarray]]) -> None:
        pose = poses.get(round(float(frame["t"]), 6))
        if pose is not None:
            self.log("world/camera", self.rr.Transform3D(translation=pose[0], quaternion=pose[1]))
            self.log("world/camera", self.pinhole())

    def image(self, frame: dict, image: Path | None) -> None:
        if image is None:
            return
        if not image.is_file():
            warn(f"{image}: missing; frame {frame['index']} is shown without its image")
            return
        self.log("world/camera/image", self.encoded_image(image))
        self.counts["images"] += 1
        mask = self.run.masks / f"{image.stem}.png" if self.run.masks else None
        if mask is not None and mask.is_file():
            import cv2

            pixels = cv2.imread(str(mask), cv2.IMREAD_GRAYSCALE)
            if pixels is None:
                raise StillpointError(f"{mask}: not a readable mask image")
            self.log("world/camera/image/mask", mask_overlay(self.rr, pixels > 0))
            self.counts["masks"] += 1

    def encoded_image(self, image: Path):
        """The dataset's file as it is (lossless, or already JPEG), else re-encoded as JPEG: noisy
        PNGs are ~10x larger, and the recording holds every frame."""
        if self.jpeg_quality is None or image.suffix.lower() in (".jpg", ".jpeg"):
            return self.rr.EncodedImage(path=image)
        import cv2

        pixels = cv2.imread(str(image), cv2.IMREAD_UNCHANGED)
        if pixels is None:
            raise StillpointError(f"{image}: not a readable image")
        ok, jpeg = cv2.imencode(".jpg", pixels, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        if not ok:
            raise StillpointError(f"{image}: could not be encoded as JPEG")
        return self.rr.EncodedImage(contents=jpeg.tobytes(), media_type="image/jpeg")

    def features(self, frame: dict, features: FrameFeatures | None) -> None:
        if features is None:
            return
        self.log("world/camera/image/keypoints", keypoints(self.rr, features))
        self.counts["features"] += 1

    def series(self, frame: dict) -> None:
        for path, entity in SERIES.items():
            value = frame
            for key in path:
                value = value.get(key) if isinstance(value, dict) else None
            if isinstance(value, (int, float)):
                self.log(entity, self.rr.Scalars(float(value)))
        for stage, value in (frame.get("times_ms") or {}).items():
            if isinstance(value, (int, float)):
                self.log(f"series/times_ms/{stage}", self.rr.Scalars(float(value)))
        self.log("series/state", self.rr.Scalars(float(STATE_CODES.get(frame.get("state"), -1))))

    def events(self, frame: dict, previous: dict | None) -> None:
        rr = self.rr
        state, index = frame.get("state"), frame["index"]
        if previous is not None and previous.get("state") != state:
            level = rr.TextLogLevel.INFO if state == "OK" else rr.TextLogLevel.WARN
            self.log(
                "events",
                rr.TextLog(f"frame {index}: tracking {previous.get('state')} -> {state}", level=level),
            )
        if previous is not None and previous.get("map") != frame.get("map"):
            self.log(
                "events",
                rr.TextLog(f"frame {index}: now in map {frame.get('map')}", level=rr.TextLogLevel.WARN),
            )
        relocalised = frame.get("relocalised")
        if isinstance(relocalised, dict) and relocalised.get("success"):
            where, inliers = relocalised.get("map"), relocalised.get("inliers")
            text = f"frame {index}: relocalised in map {where} ({inliers} inliers)"
            self.log("events", rr.TextLog(text))

    def loop_events(self) -> None:
        frames = {int(f["index"]): f for f in self.run.frames}
        for loop in self.run.record.get("loops", []):
            if (frame := frames.get(int(loop.get("frame", -1)))) is not None:
                self.at_frame(frame)
            keyframe, candidate = loop.get("keyframe"), loop.get("candidate")
            text = f"loop closed: keyframe {keyframe} with {candidate} in map {loop.get('map')}"
            self.log("events", self.rr.TextLog(text), frame is None)
        for link in self.run.record.get("map_links", []):
            if (frame := frames.get(int(link.get("frame", -1)))) is not None:
                self.at_frame(frame)
            text = f"returned from map {link.get('from')} to map {link.get('to')}"
            self.log("events", self.rr.TextLog(text), frame is None)


def _poses_by_stamp(run: RunData) -> dict[float, tuple[np.ndarray, np.ndarray]]:
    poses = {}
    for trajectory in run.trajectories.values():
        quaternions = _quaternion_xyzw(trajectory)
        for i, stamp in enumerate(trajectory.timestamps):
            poses[round(float(stamp), 6)] = (trajectory.positions_xyz[i], quaternions[i])
    return poses


def build_recording(request: ViewRequest, stream) -> ViewSummary:
    """Logs the run of `request` into `stream` (a rerun RecordingStream)."""
    if request.image_every < 1:
        raise StillpointError(f"--image-every must be >= 1 (got {request.image_every})")
    rr = _rr()
    run = load_run(request.run)
    reference_file = request.reference
    if reference_file is None and request.dataset is not None:
        reference_file = find_groundtruth(request.dataset)
    reference, ate = (None, None)
    if reference_file is not None:
        reference, ate = reference_in_slam_frame(run, reference_file, request.reference_correction)
    images = _images_by_frame(run, request.dataset) if request.dataset is not None else {}
    if images and run.camera.sensor == "stereo" and not run.camera.rectified:
        warn("raw (unrectified) stereo: the keypoints and masks are in rectified pixels; images are left out")
        images = {}
    if request.jpeg_quality is not None and not 1 <= request.jpeg_quality <= 100:
        raise StillpointError(f"--jpeg-quality must be 1..100 (got {request.jpeg_quality})")
    builder = RecordingBuilder(rr, stream, run, request.jpeg_quality)
    builder.static_scene(reference)
    keyframes = builder.keyframes()
    poses = _poses_by_stamp(run)
    previous = None
    for n, frame in enumerate(run.frames):
        builder.at_frame(frame)
        builder.camera(frame, poses)
        index = int(frame["index"])
        if n % request.image_every == 0:
            builder.image(frame, images.get(index))
        builder.features(frame, run.features.get(index))
        builder.series(frame)
        builder.events(frame, previous)
        previous = frame
    builder.loop_events()
    return ViewSummary(
        len(run.frames),
        builder.counts["images"],
        builder.counts["masks"],
        builder.counts["features"],
        keyframes,
        len(run.map_points),
        reference_file,
        ate,
    )


def new_stream(name: str):
    return _rr().RecordingStream(APPLICATION_ID, recording_id=name)


class RecordingSink:
    """Where a recording goes: an .rrd file (written as FILE.rrd.partial and renamed when complete,
    removed on failure), rerun's web viewer on 127.0.0.1 (`serve`: web and gRPC ports), or a
    native viewer it spawns (needs a display). Used as a context manager: leaving it normally
    completes the recording, leaving it by an exception discards a partial file."""

    def __init__(self, name: str, save: Path | None = None, serve: tuple[int, int] | None = None):
        import os

        rr = _rr()
        self.stream, self.save, self.partial, self.url = new_stream(name), save, None, None
        if save is not None:
            if save.suffix != ".rrd":
                raise StillpointError(f"{save}: the recording file must end in .rrd")
            save.parent.mkdir(parents=True, exist_ok=True)
            self.partial = save.with_name(save.name + ".partial")
            self.stream.save(self.partial)
        elif serve is not None:
            web_port, grpc_port = serve
            try:
                uri = self.stream.serve_grpc(grpc_port=grpc_port)
                rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=uri)
            except RuntimeError as error:
                raise StillpointError(
                    f"cannot serve the viewer on ports {web_port}/{grpc_port}: {error}"
                ) from None
            self.url = f"http://127.0.0.1:{web_port}/?url={uri}"
        else:
            if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
                raise StillpointError(
                    "no display here: use --save FILE.rrd (open it with `rerun FILE.rrd`) or --serve"
                )
            self.stream.spawn()

    def close(self) -> None:
        self.stream.flush()
        if self.partial is not None:
            self.stream.disconnect()
            self.partial.replace(self.save)

    def abort(self) -> None:
        if self.partial is not None:
            self.stream.disconnect()
            self.partial.unlink(missing_ok=True)

    def __enter__(self) -> RecordingSink:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.close()
        else:
            self.abort()


def save_recording(request: ViewRequest, out: Path) -> ViewSummary:
    """Writes the recording to `out` (.rrd), replacing it only once it is complete."""
    with RecordingSink(str(request.run), save=out) as sink:
        return build_recording(request, sink.stream)
