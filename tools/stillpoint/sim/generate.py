"""Scenario sequences: render a scene along its route and write a dataset with exact ground truth.

RGB-D output uses the TUM layout (rgb/, depth/ 16-bit with 5000 units per metre, rgb.txt,
depth.txt, groundtruth.txt); stereo output uses Stillpoint's own layout (left/, right/,
frames.txt, dataset.yaml, groundtruth.txt; see docs/formats.md); monocular output (--monocular)
also uses it, with rgb/ and a `timestamp image` frames.txt (depth/ is still written, as ground
truth, but not listed). All add mask/ (per-frame instance masks of the people: 0 = static,
k = person k), camera.yaml (a stillpoint-slam config for the camera) and sim.json (how the
sequence was made); scenarios with people add instances.json (per instance id: person or box, and
per frame whether it moves), and those with moving boxes object_mask/ (k = A + j for box j of a
scene with A people), which a person masker does not see. Output is deterministic for a seed: each
frame's noise comes from its own generator seeded by (seed, frame index), so frames can be
rendered in parallel and still come out identical.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import multiprocessing
import os
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from stillpoint.errors import StillpointError
from stillpoint.io.atomic import atomic_directory, refuse_to_replace
from stillpoint.io.camera_configs import dynamic_section, place_section
from stillpoint.sim.exposure import motion_blur, row_offsets, row_poses
from stillpoint.sim.motion import (
    HANDHELD_EXPOSURE_MS,
    CameraPath,
    HandheldPath,
    is_moving,
    mover_position,
    person_position,
)
from stillpoint.sim.render import CAMERAS, CameraModel, Renderer
from stillpoint.sim.scene import DEFAULT_SCENE, Scene, Surface, load_scene

DEPTH_FACTOR = 5000.0  # raw units per metre in depth PNGs (TUM convention)
DEFAULT_FPS = 30.0
# Kinect-like axial depth noise, sigma(z) = a + b (z - z0)^2 (Nguyen, Izadi, Lovell, 3DIMPVT 2012).
KINECT_SIGMA_A, KINECT_SIGMA_B, KINECT_SIGMA_Z0 = 0.0012, 0.0019, 0.4
EDGE_JUMP_M = 0.1  # with depth noise on, pixels next to a depth jump larger than this are missing
# Structured light returns nothing where too little of its pattern comes back: on surfaces seen at a
# grazing angle and on dark ones. Below the first value always missing, above the second never,
# in between missing in blobs (a smooth random field) as often as the ramp says.
OBLIQUE_INCIDENCE = (0.2, 0.35)  # |cos| of the viewing angle (78 deg .. 70 deg from the normal)
DARK_REFLECTANCE = (0.06, 0.14)  # grey albedo on [0, 1]
HOLE_BLOB_PX = 8  # [px] size of the random field's cells
LOW_LIGHT_AMBIENT = 0.12
LOW_LIGHT_NOISE_SIGMA = 0.02
FORMAT_VERSION = 2  # 2: the route bobs vertically


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    agents: bool = False
    lights_on: bool = True
    ambient: float | None = None  # None: the scene's
    props: bool = True
    plain_surfaces: bool = False
    noise_sigma: float | None = None  # None: the camera's
    cast: str | None = None  # a cast of the scene's `casts` (None: its `agents`, the walkers)
    handheld: bool = False  # carried by hand (motion.HandheldPath) instead of driven along the route
    exposure_ms: float = 0.0  # default exposure time (motion blur); --exposure-ms overrides it
    depth_noise: bool = False  # Kinect-like depth whatever --depth-noise says


SCENARIOS = {
    "ideal": Scenario("ideal", "the textured, lit room, static"),
    "low_light": Scenario(
        "low_light",
        "lights off, a dim ambient, more sensor noise",
        lights_on=False,
        ambient=LOW_LIGHT_AMBIENT,
        noise_sigma=LOW_LIGHT_NOISE_SIGMA,
    ),
    "low_texture": Scenario(
        "low_texture", "props removed, plain walls, floor and ceiling", props=False, plain_surfaces=True
    ),
    "dynamic": Scenario("dynamic", "the ideal room with people walking through the view", agents=True),
    "static_people": Scenario(
        "static_people",
        "people standing and sitting still in view, shifting slightly; one starts walking half-way",
        agents=True,
        cast="static_people",
    ),
    "pushed_object": Scenario(
        "pushed_object",
        "a person pushes a textured box across the floor and leaves it; another carries a box",
        agents=True,
        cast="pushed_object",
    ),
    "handheld": Scenario(
        "handheld",
        "carried by hand along the route (TUM fr1-like): fast look-around about all axes, hand shake, "
        "motion blur, Kinect-like depth",
        handheld=True,
        exposure_ms=HANDHELD_EXPOSURE_MS,
        depth_noise=True,
    ),
}


@dataclass
class SimRequest:
    out: Path
    scenario: str = "ideal"
    camera: str = "reference"
    frames: int = 300
    seed: int = 0
    stereo: bool = False
    scene: Path = DEFAULT_SCENE
    depth_noise: bool = False
    sensor_noise: bool = True
    fps: float = DEFAULT_FPS
    jobs: int = 0  # 0: one per core
    reuse: bool = False  # keep an existing output made with the same request, scene and generator
    force: bool = False  # replace an existing output (reuse: replace it when it does not match)
    monocular: bool = False  # one camera, Stillpoint's layout (exclusive with stereo)
    exposure_ms: float | None = None  # motion blur over this exposure (None: the scenario's)
    rolling_shutter_ms: float = 0.0  # row readout time of a rolling shutter (0: a global shutter)

    @property
    def sensor(self) -> str:
        return "stereo" if self.stereo else "monocular" if self.monocular else "rgbd"

    @property
    def exposure(self) -> float:
        """[ms] the exposure time blurring each frame."""
        return SCENARIOS[self.scenario].exposure_ms if self.exposure_ms is None else self.exposure_ms

    @property
    def kinect_depth(self) -> bool:
        return self.depth_noise or SCENARIOS[self.scenario].depth_noise


def camera_path(scene: Scene, scenario: Scenario, seed: int) -> CameraPath | HandheldPath:
    """The camera's motion: driven along the scene's route, or carried by hand along it (seeded)."""
    return HandheldPath(scene.route, seed) if scenario.handheld else CameraPath(scene.route)


def scenario_scene(scene: Scene, scenario: Scenario) -> Scene:
    if scenario.cast is not None:
        if scenario.cast not in scene.casts:
            known = ", ".join(scene.casts) or "none"
            raise StillpointError(
                f"{scene.source}: scenario '{scenario.name}' needs the cast '{scenario.cast}' under `casts:` "
                f"(the scene has: {known})"
            )
        cast = scene.casts[scenario.cast]
        scene = dataclasses.replace(scene, agents=cast.agents, movers=cast.movers)
    if not scenario.plain_surfaces:
        return scene
    plain = Surface("plain", 1.0)
    return dataclasses.replace(scene, walls=[plain] * 4, floor=plain, ceiling=plain)


def instance_labels(scene: Scene, request: SimRequest) -> dict:
    """instances.json: every instance id of the masks (mask/: people, object_mask/: objects), what
    it is, and per frame whether it moves (faster than motion.MOVING_SPEED_M_S), exactly."""
    times = [float(stamp_text(i, request.fps)) for i in range(request.frames)]
    instances = []
    for index, agent in enumerate(scene.agents):
        position = functools.partial(person_position, agent)
        moving = [int(is_moving(position, t)) for t in times]
        instances.append({"id": index + 1, "class": "person", "texture": agent.texture, "moving": moving})
    for index, mover in enumerate(scene.movers):
        position = functools.partial(mover_position, mover, agents=scene.agents)
        moving = [int(is_moving(position, t)) for t in times]
        carried = None if mover.carried_by is None else mover.carried_by + 1
        instances.append(
            {"id": len(scene.agents) + index + 1, "class": "box", "carried_by": carried, "moving": moving}
        )
    return {"format": "stillpoint-sim-instances", "version": 1, "fps": request.fps, "instances": instances}


def stamp_text(index: int, fps: float) -> str:
    return f"{index / fps:.6f}"


def _missing_share(value: np.ndarray, ramp: tuple[float, float]) -> np.ndarray:
    """1 below ramp[0], 0 above ramp[1], linear in between."""
    low, high = ramp
    return np.clip((high - value) / (high - low), 0.0, 1.0)


def _hole_field(shape: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """A smooth random field on [0, 1]: uniform values on HOLE_BLOB_PX cells, interpolated."""
    cells = (shape[0] // HOLE_BLOB_PX + 2, shape[1] // HOLE_BLOB_PX + 2)
    coarse = rng.random(cells).astype(np.float32)
    return cv2.resize(coarse, (shape[1], shape[0]), interpolation=cv2.INTER_LINEAR)


def kinect_noise(
    depth: np.ndarray,
    rng: np.random.Generator,
    incidence: np.ndarray | None = None,
    reflectance: np.ndarray | None = None,
) -> np.ndarray:
    """Adds axial noise growing with z^2 and removes depth next to discontinuities and, given the
    rendering's incidence and reflectance, on grazing and dark surfaces (beyond the camera's range
    depth_png removes it)."""
    sigma = KINECT_SIGMA_A + KINECT_SIGMA_B * (depth - KINECT_SIGMA_Z0) ** 2
    noisy = depth + rng.normal(0.0, 1.0, depth.shape) * sigma
    jump = np.zeros(depth.shape, bool)
    dx, dy = np.abs(np.diff(depth, axis=1)) > EDGE_JUMP_M, np.abs(np.diff(depth, axis=0)) > EDGE_JUMP_M
    jump[:, 1:] |= dx
    jump[:, :-1] |= dx
    jump[1:, :] |= dy
    jump[:-1, :] |= dy
    noisy[jump] = np.inf
    if incidence is not None and reflectance is not None:
        share = np.maximum(
            _missing_share(incidence, OBLIQUE_INCIDENCE), _missing_share(reflectance, DARK_REFLECTANCE)
        )
        noisy[_hole_field(depth.shape, rng) < share] = np.inf
    return noisy


def depth_png(depth: np.ndarray, camera: CameraModel) -> np.ndarray:
    valid = np.isfinite(depth) & (depth >= camera.near) & (depth <= camera.far)
    return np.where(valid, np.round(depth * DEPTH_FACTOR), 0).astype(np.uint16)


def colour_png(colour: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    noisy = colour + rng.standard_normal(colour.shape, dtype=np.float32) * sigma if sigma > 0 else colour
    return cv2.cvtColor((np.clip(noisy, 0, 1) * 255 + 0.5).astype(np.uint8), cv2.COLOR_RGB2BGR)


class FrameWriter:
    """Renders and writes one frame; built once per worker process."""

    def __init__(self, request: SimRequest, scene: Scene, folder: Path):
        self.request, self.folder = request, folder
        self.scenario = SCENARIOS[request.scenario]
        self.camera = CAMERAS[request.camera]
        self.scene = scenario_scene(scene, self.scenario)
        self.renderer = Renderer(self.scene, self.camera)
        self.path = camera_path(self.scene, self.scenario, request.seed)
        self.row_offsets = row_offsets(self.camera, request.rolling_shutter_ms / 1000.0)

    def render_options(self) -> dict:
        scenario = self.scenario
        return dict(
            agents=scenario.agents,
            lights_on=scenario.lights_on,
            ambient=scenario.ambient,
            props=scenario.props,
        )

    def depth(self, rendering, rng: np.random.Generator) -> np.ndarray:
        """The depth image the sensor gives for a rendering [m] (inf: missing)."""
        if not self.request.kinect_depth:
            return rendering.depth
        return kinect_noise(rendering.depth, rng, rendering.incidence, rendering.reflectance)

    def render_camera(self, pose: np.ndarray, t: float, **options):
        """One camera's rendering at t (each row at its own time with a rolling shutter) and its
        colour blurred over the exposure."""
        rows = row_poses(self.path.pose, t, self.row_offsets) if self.row_offsets.any() else None
        rendering = self.renderer.render(pose, t, row_poses=rows, **options)  # offset_x applies to rows
        offset_x = options.get("offset_x", 0.0)
        pose_at = (
            self.path.pose if offset_x == 0.0 else functools.partial(_shifted_pose, self.path.pose, offset_x)
        )
        colour, _ = motion_blur(
            rendering.colour,
            rendering.depth,
            self.camera,
            pose_at,
            t,
            self.request.exposure / 1000.0,
            self.row_offsets,
        )
        return rendering, colour

    def __call__(self, index: int) -> None:
        request, camera, scenario = self.request, self.camera, self.scenario
        name = stamp_text(index, request.fps)
        t = float(name)
        pose = self.path.pose(t)
        rng = np.random.default_rng([request.seed, index])
        options = self.render_options()
        left, left_colour = self.render_camera(pose, t, **options)
        sigma = (
            (scenario.noise_sigma if scenario.noise_sigma is not None else camera.noise_sigma)
            if request.sensor_noise
            else 0.0
        )
        depth = self.depth(left, rng)
        primary = "left" if request.stereo else "rgb"
        cv2.imwrite(str(self.folder / primary / f"{name}.png"), colour_png(left_colour, sigma, rng))
        cv2.imwrite(str(self.folder / "depth" / f"{name}.png"), depth_png(depth, camera))
        people = len(self.scene.agents)
        cv2.imwrite(
            str(self.folder / "mask" / f"{name}.png"), np.where(left.instance <= people, left.instance, 0)
        )
        if self.scene.movers:
            objects = np.where(left.instance > people, left.instance, 0).astype(np.uint8)
            cv2.imwrite(str(self.folder / "object_mask" / f"{name}.png"), objects)
        if request.stereo:
            _, right_colour = self.render_camera(
                pose, t, offset_x=camera.baseline, viewer=pose[:3, 3], **options
            )
            cv2.imwrite(str(self.folder / "right" / f"{name}.png"), colour_png(right_colour, sigma, rng))


def _shifted_pose(pose_at, offset_x: float, t: float) -> np.ndarray:
    """The pose of a camera offset_x along the x axis of pose_at's (the right camera of a pair)."""
    pose = pose_at(t).copy()
    pose[:3, 3] += pose[:3, 0] * offset_x
    return pose


_WORKER: FrameWriter | None = None


#: Worker processes each use one thread: with one process per core, BLAS or OpenCV threads inside
#: them only contend (measured: 4.6 frames/s with them against 8.7 without, 640x480, 2 cores).
SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _init_worker(request: SimRequest, scene: Scene, folder: Path) -> None:
    global _WORKER  # one renderer per worker process, built once (process-local state)
    cv2.setNumThreads(1)
    _WORKER = FrameWriter(request, scene, folder)


@contextlib.contextmanager
def _worker_pool(jobs: int, request: SimRequest, scene: Scene, folder: Path) -> Iterator[ProcessPoolExecutor]:
    """Spawned (not forked) workers, started while the thread limits are in the environment, so
    they apply when each worker imports numpy; the parent's environment is restored after."""
    saved = {key: os.environ.get(key) for key in SINGLE_THREAD_ENV}
    os.environ.update(SINGLE_THREAD_ENV)
    try:
        with ProcessPoolExecutor(
            jobs,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_worker,
            initargs=(request, scene, folder),
        ) as pool:
            yield pool
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def _render_in_worker(index: int) -> int:
    assert _WORKER is not None
    _WORKER(index)
    return index


def tum_line(stamp: str, pose: np.ndarray) -> str:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(pose[:3, :3]).as_quat()
    tx, ty, tz = pose[:3, 3]
    return f"{stamp} {tx:.9f} {ty:.9f} {tz:.9f} {x:.9f} {y:.9f} {z:.9f} {w:.9f}"


# Generated sequences are scored unmasked and masked (exact masks in mask/, or YOLO); the
# generated config leaves the choice to the run.
SIM_MASKING_OFF = (
    "simulated: mask with --set dynamic.source=folder --set dynamic.mask_folder=SEQ/mask (exact masks)"
)


def camera_config(camera: CameraModel, sensor: str, fps: float) -> str:
    """A stillpoint-slam config for the simulated camera (sensor: rgbd, stereo or monocular)."""
    common = f"""camera:
  type: {sensor}
  width: {camera.width}                  # [px]
  height: {camera.height}                 # [px]
  fps: {fps}                   # [Hz]
  fx: {camera.fx}                 # [px]
  fy: {camera.fy}                 # [px]
  cx: {camera.cx}                   # [px]
  cy: {camera.cy}                   # [px]
  depth_near: {camera.near}            # [m] the simulated sensor's range
  depth_far: {camera.far}             # [m]
"""
    if sensor == "monocular":
        return (
            "# Generated by stillpoint sim: one camera in Stillpoint's layout (no SLAM yet: no depth).\n"
            f"dataset:\n  layout: stillpoint\n{common}"
        )
    if sensor == "stereo":
        return (
            f"# Generated by stillpoint sim: rectified stereo in Stillpoint's layout.\n"
            f"dataset:\n  layout: stillpoint\n{common}  rectified: true\n  baseline: {camera.baseline}\n"
        )
    return (
        f"# Generated by stillpoint sim: RGB-D in the TUM layout.\n"
        f"dataset:\n  layout: tum\n{common}  depth_factor: {DEPTH_FACTOR}\n"
        f"  virtual_baseline: {camera.baseline}      # [m] = the simulated stereo baseline\n"
    )


def write_lists(folder: Path, request: SimRequest, path: CameraPath | HandheldPath) -> None:
    names = [stamp_text(i, request.fps) for i in range(request.frames)]
    ground_truth = [tum_line(name, path.pose(float(name))) for name in names]
    (folder / "groundtruth.txt").write_text(
        "# timestamp tx ty tz qx qy qz qw (T_wc, world z up)\n" + "\n".join(ground_truth) + "\n"
    )
    if request.stereo or request.monocular:
        rows = (
            f"{n} left/{n}.png right/{n}.png\n" if request.stereo else f"{n} rgb/{n}.png\n" for n in names
        )
        columns = "left right" if request.stereo else "image"
        (folder / "frames.txt").write_text(f"# timestamp {columns}\n" + "".join(rows))
        (folder / "dataset.yaml").write_text(
            f"format: stillpoint-dataset\nversion: 1\nsensor: {request.sensor}\nframes: frames.txt\n"
            "groundtruth: groundtruth.txt\ncamera_config: camera.yaml\n"
        )
    else:
        (folder / "rgb.txt").write_text(
            "# color images\n# timestamp filename\n" + "".join(f"{n} rgb/{n}.png\n" for n in names)
        )
        (folder / "depth.txt").write_text(
            "# depth maps\n# timestamp filename\n" + "".join(f"{n} depth/{n}.png\n" for n in names)
        )


@functools.cache
def generator_sha256() -> str:
    """A hash of the simulator's own source (this package's modules and packaged scenes): a change
    to how frames, masks or labels are made invalidates outputs kept by --reuse."""
    digest = hashlib.sha256()
    package = Path(__file__).parent
    for path in sorted([*package.glob("*.py"), *package.glob("scenes/*.yaml")]):
        digest.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def describe(request: SimRequest, scene: Scene) -> dict:
    """The sim.json record: everything the output depends on."""
    scenario = SCENARIOS[request.scenario]
    cast = scenario_scene(scene, scenario) if scenario.agents else scene
    return {
        "generator": "stillpoint sim",
        "generator_sha256": generator_sha256(),
        "format_version": FORMAT_VERSION,
        "scenario": request.scenario,
        "description": scenario.description,
        "camera": dataclasses.asdict(CAMERAS[request.camera]),
        "camera_preset": request.camera,
        "frames": request.frames,
        "fps": request.fps,
        "seed": request.seed,
        "stereo": request.stereo,
        # only when set, so the records (and --reuse) of existing RGB-D and stereo outputs stay valid
        **({"monocular": True} if request.monocular else {}),
        "depth_noise": request.kinect_depth,
        # only when set, so the records (and --reuse) of existing outputs stay valid
        **({"exposure_ms": request.exposure} if request.exposure else {}),
        **({"rolling_shutter_ms": request.rolling_shutter_ms} if request.rolling_shutter_ms else {}),
        "sensor_noise": request.sensor_noise,
        "scene": str(request.scene),
        "scene_sha256": hashlib.sha256(Path(request.scene).read_bytes()).hexdigest(),
        "people": len(cast.agents) if scenario.agents else 0,
        # only when there are any, so the records (and --reuse) of existing outputs stay valid
        **({"objects": len(cast.movers)} if scenario.agents and cast.movers else {}),
    }


def _matches(existing: Path, record: dict) -> bool:
    try:
        return json.loads(existing.read_text()) == record
    except (OSError, json.JSONDecodeError):
        return False


def _check_shutter_time(option: str, milliseconds: float, fps: float) -> None:
    """Exposure and readout fit in one frame."""
    frame_ms = 1000.0 / fps
    if not 0.0 <= milliseconds <= frame_ms:
        raise StillpointError(
            f"{option} must be in [0, {frame_ms:g}] (one frame at --fps), got {milliseconds:g}"
        )


def generate(request: SimRequest, progress: Callable[[int], object] | None = None) -> dict:
    """Writes the sequence to request.out (all or nothing) and returns its sim.json record."""
    if request.scenario not in SCENARIOS:
        raise StillpointError(
            f"unknown scenario '{request.scenario}'; expected one of {', '.join(SCENARIOS)}"
        )
    if request.camera not in CAMERAS:
        raise StillpointError(f"unknown camera '{request.camera}'; expected one of {', '.join(CAMERAS)}")
    if request.frames < 1:
        raise StillpointError(f"--frames must be >= 1, got {request.frames}")
    if request.stereo and request.monocular:
        raise StillpointError("--stereo and --monocular exclude each other")
    _check_shutter_time("--exposure-ms", request.exposure, request.fps)
    _check_shutter_time("--rolling-shutter-ms", request.rolling_shutter_ms, request.fps)
    scene = load_scene(request.scene)
    record = describe(request, scene)
    if request.reuse and _matches(request.out / "sim.json", record):
        return {**record, "reused": True}
    same_options = "; --reuse keeps it when it was made with the same options"
    refuse_to_replace(request.out, request.force or request.reuse, same_options)
    jobs = request.jobs or os.cpu_count() or 1
    with atomic_directory(request.out) as folder:
        for sub in ("left", "right") if request.stereo else ("rgb",):
            (folder / sub).mkdir()
        (folder / "depth").mkdir()
        (folder / "mask").mkdir()
        cast = scenario_scene(scene, SCENARIOS[request.scenario])
        if cast.movers:
            (folder / "object_mask").mkdir()
        write_lists(folder, request, camera_path(cast, SCENARIOS[request.scenario], request.seed))
        if SCENARIOS[request.scenario].agents:
            (folder / "instances.json").write_text(json.dumps(instance_labels(cast, request)) + "\n")
        if jobs == 1:
            writer = FrameWriter(request, scene, folder)
            for index in range(request.frames):
                writer(index)
                if progress:
                    progress(1)
        else:
            with _worker_pool(jobs, request, scene, folder) as pool:
                for _ in pool.map(_render_in_worker, range(request.frames), chunksize=4):
                    if progress:
                        progress(1)
        (folder / "camera.yaml").write_text(
            camera_config(CAMERAS[request.camera], request.sensor, request.fps)
            + dynamic_section(folder, None, SIM_MASKING_OFF)
            + place_section(folder)
        )
        (folder / "sim.json").write_text(json.dumps(record, indent=2) + "\n")
    return record
