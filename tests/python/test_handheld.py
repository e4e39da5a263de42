"""The handheld scenario: its motion, motion blur, rolling shutter and Kinect-like depth, each
against an exact answer (rendered sub-frames, per-row renderings, the noise model's own formula)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stillpoint.errors import StillpointError
from stillpoint.io.trajectory_files import read_tum
from stillpoint.sim.exposure import motion_blur, row_offsets, row_poses
from stillpoint.sim.generate import (
    DARK_REFLECTANCE,
    KINECT_SIGMA_A,
    KINECT_SIGMA_B,
    KINECT_SIGMA_Z0,
    SimRequest,
    generate,
    kinect_noise,
)
from stillpoint.sim.motion import (
    HANDHELD_EXPOSURE_MS,
    HANDHELD_LOOK_WEIGHTS,
    HANDHELD_PEAK_RATE_DEG_S,
    CameraPath,
    HandheldPath,
)
from stillpoint.sim.render import CameraModel, Renderer
from stillpoint.sim.scene import DEFAULT_SCENE, load_scene

SMALL = CameraModel(160, 120, 131.25, 131.25, 79.5, 59.5, 0.07, 0.05, 10.0, 0.007)
RATE_STEP_S = 1.0 / 300.0
# camera axes: x (right) carries pitch, y (down) yaw, z (forward) roll
AXIS_OF = {"pitch": 0, "yaw": 1, "roll": 2}


@pytest.fixture(scope="module")
def scene():
    return load_scene(DEFAULT_SCENE)


def body_rates(path, times: np.ndarray) -> np.ndarray:
    """|angular velocity| [deg/s] about each camera axis between consecutive times."""
    poses = [path.pose(t) for t in times]
    rates = [
        Rotation.from_matrix(a[:3, :3].T @ b[:3, :3]).as_rotvec() / (t1 - t0)
        for a, b, t0, t1 in zip(poses, poses[1:], times, times[1:])
    ]
    return np.degrees(np.abs(np.array(rates)))


def fastest_time(path, duration: float) -> float:
    times = np.arange(0.0, duration, RATE_STEP_S)
    return float(times[np.argmax(np.linalg.norm(body_rates(path, times), axis=1))])


def test_handheld_motion_turns_about_every_axis_at_the_target_peak_rate_and_follows_the_route(scene):
    path = HandheldPath(scene.route, seed=0)
    times = np.arange(0.0, path.duration, RATE_STEP_S)
    peaks = body_rates(path, times).max(axis=0)
    for axis, weight in HANDHELD_LOOK_WEIGHTS.items():
        target = HANDHELD_PEAK_RATE_DEG_S * weight
        assert 0.8 * target <= peaks[AXIS_OF[axis]] <= 1.4 * target, (axis, peaks)
    # it walks the robot's route: positions stay within hand's reach of it, at its pace on average
    route = CameraPath(scene.route)
    offsets = [np.linalg.norm(path.pose(t)[:3, 3] - route.pose(t)[:3, 3]) for t in times[::30]]
    assert max(offsets) < 0.05
    step = 1.0 / 30.0
    positions = np.array([path.pose(t)[:3, 3] for t in np.arange(0.0, path.duration, step)])
    speed = np.linalg.norm(np.diff(positions, axis=0), axis=1).mean() / step
    assert speed == pytest.approx(scene.route.speed, rel=0.15)


def test_handheld_motion_is_fixed_by_its_seed(scene):
    a, b, c = HandheldPath(scene.route, 0), HandheldPath(scene.route, 0), HandheldPath(scene.route, 1)
    assert np.array_equal(a.pose(12.3), b.pose(12.3))
    angle = Rotation.from_matrix(a.pose(12.3)[:3, :3].T @ c.pose(12.3)[:3, :3]).magnitude()
    assert math.degrees(angle) > 1.0


def sub_frame_mean(renderer: Renderer, path, t: float, exposure_s: float, samples: int) -> np.ndarray:
    """The exposure integrated by brute force: frames rendered at evenly spaced instants, averaged."""
    taus = exposure_s * ((np.arange(samples) + 0.5) / samples - 0.5)
    return np.mean(
        [renderer.render(path.pose(t + tau), t + tau, agents=False).colour for tau in taus], axis=0
    )


@pytest.mark.slow
def test_motion_blur_matches_frames_rendered_across_the_exposure(scene):
    path = HandheldPath(scene.route, seed=0)
    renderer = Renderer(scene, SMALL)
    t = fastest_time(path, 10.0)
    exposure = HANDHELD_EXPOSURE_MS / 1000.0
    sharp = renderer.render(path.pose(t), t, agents=False)
    blurred, samples = motion_blur(
        sharp.colour, sharp.depth, SMALL, path.pose, t, exposure, row_offsets(SMALL, 0.0)
    )
    truth = sub_frame_mean(renderer, path, t, exposure, 48)
    inner = (slice(8, -8), slice(8, -8))  # at the border the blur samples beyond the image
    blur_error = np.abs(blurred - truth)[inner].mean()
    sharp_error = np.abs(sharp.colour - truth)[inner].mean()
    assert samples > 4
    assert blur_error < 0.2 * sharp_error, (blur_error, sharp_error)


def test_a_still_camera_or_no_exposure_leaves_the_frame_sharp(scene):
    renderer = Renderer(scene, SMALL)
    still = CameraPath(scene.route).pose(0.0)
    frame = renderer.render(still, 0.0, agents=False)
    offsets = row_offsets(SMALL, 0.0)
    blurred, samples = motion_blur(frame.colour, frame.depth, SMALL, lambda _t: still, 0.0, 0.015, offsets)
    assert samples == 1 and np.array_equal(blurred, frame.colour)
    moving = HandheldPath(scene.route, 0)
    unblurred, samples = motion_blur(frame.colour, frame.depth, SMALL, moving.pose, 1.0, 0.0, offsets)
    assert samples == 1 and np.array_equal(unblurred, frame.colour)


def test_rolling_shutter_renders_each_row_at_its_own_time(scene):
    path = HandheldPath(scene.route, seed=0)
    renderer = Renderer(scene, SMALL)
    t, readout = fastest_time(path, 10.0), 0.03
    offsets = row_offsets(SMALL, readout)
    assert offsets[0] == pytest.approx(-readout / 2) and offsets[-1] == pytest.approx(readout / 2)
    rolling = renderer.render(path.pose(t), t, agents=False, row_poses=row_poses(path.pose, t, offsets))
    for row in (0, SMALL.height // 3, SMALL.height - 1):
        at_row_time = renderer.render(path.pose(t + offsets[row]), t, agents=False)
        assert np.allclose(rolling.depth[row], at_row_time.depth[row], atol=1e-4)
        assert np.abs(rolling.colour[row] - at_row_time.colour[row]).mean() < 1e-3
    global_shutter = renderer.render(path.pose(t), t, agents=False)
    assert np.abs(rolling.colour[0] - global_shutter.colour[0]).mean() > 0.01  # the motion shows


def test_kinect_noise_grows_with_the_square_of_depth():
    rng = np.random.default_rng(3)
    shape = (200, 200)
    spread = {}
    for z in (1.0, 3.0):
        noisy = kinect_noise(np.full(shape, z), rng, np.ones(shape), np.ones(shape))
        assert np.isfinite(noisy).all()  # a flat, bright, facing wall keeps all its depth
        spread[z] = float(np.std(noisy - z))
    for z, measured in spread.items():
        assert measured == pytest.approx(
            KINECT_SIGMA_A + KINECT_SIGMA_B * (z - KINECT_SIGMA_Z0) ** 2, rel=0.05
        )


def test_kinect_depth_is_missing_on_grazing_and_dark_surfaces_in_proportion_to_the_ramp():
    rng = np.random.default_rng(4)
    shape = (240, 320)
    depth, bright = np.full(shape, 2.0), np.ones(shape)
    grazing = kinect_noise(depth, rng, np.full(shape, 0.1), bright)
    assert not np.isfinite(grazing).any()
    dark = kinect_noise(depth, rng, bright, np.full(shape, DARK_REFLECTANCE[0] / 2))
    assert not np.isfinite(dark).any()
    halfway = sum(DARK_REFLECTANCE) / 2
    shares = [
        (~np.isfinite(kinect_noise(depth, rng, bright, np.full(shape, halfway)))).mean() for _ in range(8)
    ]
    assert np.mean(shares) == pytest.approx(0.5, abs=0.08)


def test_handheld_sequences_record_their_shutter_and_depth_and_their_motion_depends_on_the_seed(tmp_path):
    outputs = {}
    for seed in (0, 1):
        out = tmp_path / f"hh{seed}"
        record = generate(SimRequest(out, "handheld", "kinect", frames=2, seed=seed, jobs=1))
        assert record["exposure_ms"] == HANDHELD_EXPOSURE_MS and record["depth_noise"] is True
        assert json.loads((out / "sim.json").read_text()) == record
        outputs[seed] = read_tum(out / "groundtruth.txt").poses_se3
    assert not np.allclose(outputs[0][1], outputs[1][1])
    rolling = generate(
        SimRequest(
            tmp_path / "rs", "handheld", "kinect", frames=1, exposure_ms=0.0, rolling_shutter_ms=20.0, jobs=1
        )
    )
    assert rolling["rolling_shutter_ms"] == 20.0 and "exposure_ms" not in rolling
    assert "exposure_ms" not in generate(SimRequest(tmp_path / "ideal", "ideal", "kinect", frames=1, jobs=1))


@pytest.mark.parametrize(
    "options, message",
    [
        ({"exposure_ms": 40.0}, "--exposure-ms must be in [0, 33.3333]"),
        ({"exposure_ms": -1.0}, "--exposure-ms must be in"),
        ({"rolling_shutter_ms": 50.0}, "--rolling-shutter-ms must be in [0, 33.3333]"),
    ],
)
def test_shutter_times_longer_than_a_frame_are_refused(tmp_path, options, message):
    with pytest.raises(StillpointError, match=message.replace("[", r"\[").replace("]", r"\]")):
        generate(SimRequest(tmp_path / "x", "handheld", "kinect", frames=1, **options))
    assert not (tmp_path / "x").exists()
