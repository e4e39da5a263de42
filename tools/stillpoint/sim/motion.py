"""Where the camera and the people are at any time.

The camera drives like a robot: straight runs between waypoints and sharp turns on the spot at
corners, each phase eased in and out (smoothstep), so position and orientation are smooth; a
gentle sway of yaw and pitch and a small vertical bob keep the view and the path from being
perfectly planar or straight (a straight-line ground truth makes SE(3) alignment degenerate). The route
closes on its first waypoint and repeats, so long sequences loop back to the start.

HandheldPath carries a camera by hand along the same route (TUM fr1-like): the walker's look-around
turns the view about all three camera axes in bursts (peaking at HANDHELD_PEAK_RATE_DEG_S), and hand
shake adds small fast rotations and offsets. Every term is a sum of seeded sinusoids, so the pose is
smooth, exact at any time, and different for each seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stillpoint.sim.scene import Agent, Mover, Route

SWAY_PERIOD_YAW_S = 4.0
BOB_PERIOD_S = 2.2  # vertical bob of the camera (a rolling robot's or a carried camera's)
SWAY_PERIOD_PITCH_S = 2.7
PITCH_SWAY_FRACTION = 0.5


def smoothstep(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def wrap_angle(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class Phase:
    start: float
    duration: float
    kind: str  # "turn" or "move"
    origin: tuple[float, float]
    target: tuple[float, float]
    yaw_from: float
    yaw_to: float


def camera_rotation(yaw: float, pitch: float) -> np.ndarray:
    """R_wc for a camera looking along (yaw, pitch) in a z-up world, in the OpenCV camera frame
    (x right, y down, z forward): columns are the camera axes in world coordinates."""
    forward = np.array([math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch), math.sin(pitch)])
    right = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
    down = np.cross(forward, right)
    return np.stack([right, down, forward], axis=1)


class CameraPath:
    def __init__(self, route: Route):
        self.route = route
        points = [*route.waypoints, route.waypoints[0]]
        headings = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(points, points[1:]) if a != b]
        self.phases: list[Phase] = []
        clock = 0.0
        yaw = headings[0]
        segments = [(a, b) for a, b in zip(points, points[1:]) if a != b]
        for (a, b), heading in zip(segments, headings):
            turn = wrap_angle(heading - yaw)
            if abs(turn) > 1e-9:
                duration = abs(math.degrees(turn)) / route.turn_rate
                self.phases.append(Phase(clock, duration, "turn", a, a, yaw, yaw + turn))
                clock += duration
                yaw += turn
            duration = math.dist(a, b) / route.speed
            self.phases.append(Phase(clock, duration, "move", a, b, yaw, yaw))
            clock += duration
        self.duration = clock
        # Sway and bob periods are stretched to divide the route's duration, so a looped route
        # returns to exactly the same pose (position and orientation) at its start.
        self.periods = {
            name: self.duration / max(1, round(self.duration / period))
            for name, period in (
                ("yaw", SWAY_PERIOD_YAW_S),
                ("pitch", SWAY_PERIOD_PITCH_S),
                ("bob", BOB_PERIOD_S),
            )
        }

    def pose(self, t: float) -> np.ndarray:
        """T_wc (4x4) at time t [s]; the route repeats after `duration`."""
        local = t % self.duration
        phase = next((p for p in self.phases if local < p.start + p.duration), self.phases[-1])
        progress = smoothstep((local - phase.start) / phase.duration)
        x = phase.origin[0] + (phase.target[0] - phase.origin[0]) * progress
        y = phase.origin[1] + (phase.target[1] - phase.origin[1]) * progress
        yaw = phase.yaw_from + (phase.yaw_to - phase.yaw_from) * progress
        sway = math.radians(self.route.sway_deg)
        yaw += sway * math.sin(2 * math.pi * t / self.periods["yaw"])
        pitch = PITCH_SWAY_FRACTION * sway * math.sin(2 * math.pi * t / self.periods["pitch"])
        pose = np.eye(4)
        pose[:3, :3] = camera_rotation(yaw, pitch)
        z = self.route.height + self.route.bob_m * math.sin(2 * math.pi * t / self.periods["bob"])
        pose[:3, 3] = (x, y, z)
        return pose


def rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: the rotation by `angle` [rad] about the unit `axis`."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


HANDHELD_EXPOSURE_MS = (
    15.0  # [ms] the handheld scenario's exposure: indoor auto-exposure of a Kinect-class camera
)
HANDHELD_PEAK_RATE_DEG_S = 180.0  # [deg/s] the look-around's peak rate about each camera axis (fr1/rpy-like)
HANDHELD_LOOK_FREQUENCIES_HZ = (0.25, 0.9)  # range of the look-around's frequencies
HANDHELD_LOOK_TERMS = 3  # sinusoids per axis
HANDHELD_LOOK_WEIGHTS = {"yaw": 1.0, "pitch": 0.8, "roll": 0.8}  # peak rate per axis, relative
HANDHELD_BURST_PERIOD_S = 14.0  # calm and fast stretches alternate on about this period
HANDHELD_CALM_LEVEL = 0.05  # the envelope's floor: how much look-around the calm stretches keep
HANDHELD_BURST_POWER = 4  # envelope = calm + (1 - calm) s^4, s in [0, 1] a slow sinusoid: short fast bursts
SHAKE_FREQUENCIES_HZ = (4.0, 9.0)  # physiological hand tremor
SHAKE_TERMS = 2
SHAKE_ROTATION_DEG = 0.25  # [deg] amplitude per term and axis
SHAKE_TRANSLATION_M = 0.0015  # [m] amplitude per term and axis
STEP_FREQUENCY_HZ = 0.9  # the walker's sideways sway (one left-right cycle per two steps)
STEP_SWAY_M = 0.012  # [m]
HANDHELD_HEADING_OFFSET_DEG = -45.0  # [deg] the carrier looks this far right of the walking direction
RATE_CALIBRATION_STEP_S = 1.0 / 300.0  # sampling of the look-around's rate when scaling it


@dataclass(frozen=True)
class Wave:
    """sum_k amplitude_k sin(2 pi frequency_k t + phase_k), and its time derivative."""

    amplitudes: np.ndarray
    frequencies: np.ndarray
    phases: np.ndarray

    @staticmethod
    def random(rng: np.random.Generator, terms: int, band: tuple[float, float], amplitude: float) -> Wave:
        return Wave(
            amplitude * rng.uniform(0.5, 1.0, terms) / terms,
            rng.uniform(*band, terms),
            rng.uniform(0.0, 2.0 * math.pi, terms),
        )

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        angles = 2 * math.pi * np.multiply.outer(t, self.frequencies) + self.phases
        return np.sin(angles) @ self.amplitudes

    def rate(self, t: np.ndarray | float) -> np.ndarray:
        angles = 2 * math.pi * np.multiply.outer(t, self.frequencies) + self.phases
        return np.cos(angles) @ (2 * math.pi * self.frequencies * self.amplitudes)


class HandheldPath:
    """T_wc of a camera carried by hand along `route` (the robot path's positions and headings),
    seeded: look-around rotations about the camera's yaw, pitch and roll axes, modulated by a
    burst envelope and scaled so that their peak rate over one lap of the route is
    HANDHELD_PEAK_RATE_DEG_S; hand shake and a walking sway on top."""

    def __init__(self, route: Route, seed: int):
        self.base = CameraPath(route)
        self.duration = self.base.duration
        rng = np.random.default_rng([seed, 0x4A4E])  # a stream of its own: noise seeds stay as they were
        self.burst_phase = rng.uniform(0.0, 2.0 * math.pi)
        self.look = {}
        grid = np.arange(0.0, self.duration, RATE_CALIBRATION_STEP_S)
        envelope, envelope_rate = self._envelope(grid)
        for axis, weight in HANDHELD_LOOK_WEIGHTS.items():
            wave = Wave.random(rng, HANDHELD_LOOK_TERMS, HANDHELD_LOOK_FREQUENCIES_HZ, weight)
            peak = np.abs(envelope * wave.rate(grid) + envelope_rate * wave(grid)).max()
            scale = weight * math.radians(HANDHELD_PEAK_RATE_DEG_S) / peak
            self.look[axis] = Wave(wave.amplitudes * scale, wave.frequencies, wave.phases)
        shake_angle, shake_step = math.radians(SHAKE_ROTATION_DEG), SHAKE_TRANSLATION_M
        self.shake_rotation = [
            Wave.random(rng, SHAKE_TERMS, SHAKE_FREQUENCIES_HZ, shake_angle * SHAKE_TERMS) for _ in range(3)
        ]
        self.shake_translation = [
            Wave.random(rng, SHAKE_TERMS, SHAKE_FREQUENCIES_HZ, shake_step * SHAKE_TERMS) for _ in range(3)
        ]
        self.step_phase = rng.uniform(0.0, 2.0 * math.pi)

    def _envelope(self, t):
        """Look-around intensity in [HANDHELD_CALM_LEVEL, 1] and its time derivative."""
        omega = 2 * math.pi / HANDHELD_BURST_PERIOD_S
        s = 0.5 + 0.5 * np.sin(omega * t + self.burst_phase)
        ds = 0.5 * omega * np.cos(omega * t + self.burst_phase)
        span, power = 1.0 - HANDHELD_CALM_LEVEL, HANDHELD_BURST_POWER
        return HANDHELD_CALM_LEVEL + span * s**power, span * power * s ** (power - 1) * ds

    def look_angles(self, t: float) -> tuple[float, float, float]:
        """The look-around's (yaw, pitch, roll) [rad] at time t."""
        envelope, _ = self._envelope(t)
        return tuple(float(envelope * self.look[axis](t)) for axis in ("yaw", "pitch", "roll"))

    def pose(self, t: float) -> np.ndarray:
        pose = self.base.pose(t)
        yaw, pitch, roll = self.look_angles(t)
        shake = [float(wave(t)) for wave in self.shake_rotation]
        # camera axes (x right, y down, z forward): yaw turns about -y (up), pitch about x, roll about z
        heading = math.radians(HANDHELD_HEADING_OFFSET_DEG)
        rotation = (
            rotation_about(np.array([0.0, -1.0, 0.0]), heading + yaw + shake[0])
            @ rotation_about(np.array([1.0, 0.0, 0.0]), -(pitch + shake[1]))
            @ rotation_about(np.array([0.0, 0.0, 1.0]), roll + shake[2])
        )
        sway = STEP_SWAY_M * math.sin(2 * math.pi * STEP_FREQUENCY_HZ * t + self.step_phase)
        offset = np.array([float(wave(t)) for wave in self.shake_translation])
        offset[0] += sway
        result = pose.copy()
        result[:3, :3] = pose[:3, :3] @ rotation
        result[:3, 3] = pose[:3, 3] + pose[:3, :3] @ offset
        return result


def agent_position(agent: Agent, t: float) -> tuple[float, float]:
    """(x, y) of a person walking back and forth along the path, pausing at both ends."""
    path = agent.path
    lengths = [math.dist(a, b) for a, b in zip(path, path[1:])]
    total = sum(lengths)
    if total == 0 or agent.speed == 0:
        return path[0]
    walk = total / agent.speed
    cycle = 2 * (walk + agent.pause)
    local = (t + agent.start) % cycle
    if local < walk:
        distance = local * agent.speed
    elif local < walk + agent.pause:
        distance = total
    elif local < 2 * walk + agent.pause:
        distance = total - (local - walk - agent.pause) * agent.speed
    else:
        distance = 0.0
    for index, ((a, b), length) in enumerate(zip(zip(path, path[1:]), lengths)):
        if distance <= length or index == len(lengths) - 1:
            f = 0.0 if length == 0 else min(distance / length, 1.0)
            return (a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f)
        distance -= length
    return path[-1]


FIDGET_PERIOD_S = 3.0  # a standing person's slow sideways shift
MOVING_SPEED_M_S = 0.1  # faster than this: moving (a standing person shifting 3 cm peaks at 0.06 m/s)
SPEED_STEP_S = 1e-3  # finite-difference step for the speed


def _fidget(agent: Agent, t: float) -> float:
    return agent.fidget_m * math.sin(2 * math.pi * t / FIDGET_PERIOD_S)


def person_position(agent: Agent, t: float) -> tuple[float, float]:
    """(x, y) of a person at time t: standing (fidgeting) at the path's start until `idle_until`,
    then walking back and forth (agent_position, on its own clock from then)."""
    if t < agent.idle_until or agent.speed == 0:
        x, y = agent.path[0]
        return (x + _fidget(agent, t), y)
    return agent_position(agent, t - agent.idle_until)


def mover_position(mover: Mover, t: float, agents: list[Agent]) -> tuple[float, float]:
    """(x, y) of a moving box: with its carrier, or pushed once along its path and left there."""
    if mover.carried_by is not None:
        x, y = person_position(agents[mover.carried_by], t)
        return (x + mover.offset[0], y + mover.offset[1])
    path = mover.path
    distance = max(t - mover.start, 0.0) * mover.speed
    for a, b in zip(path, path[1:]):
        length = math.dist(a, b)
        if distance <= length:
            f = 0.0 if length == 0 else distance / length
            return (a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f)
        distance -= length
    return path[-1]


def is_moving(position, t: float) -> bool:
    """Whether `position(t)` -> (x, y) moves faster than MOVING_SPEED_M_S around t."""
    before, after = position(max(t - SPEED_STEP_S, 0.0)), position(t + SPEED_STEP_S)
    elapsed = t + SPEED_STEP_S - max(t - SPEED_STEP_S, 0.0)
    return math.dist(before, after) / elapsed > MOVING_SPEED_M_S
