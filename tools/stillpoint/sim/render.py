"""A vectorised ray caster over the room, box props and people billboards.

Geometry is exact: every pixel's ray is intersected analytically with the room's six faces, each
(yawed) box and each billboard, and the nearest hit wins. Rays are built in the camera frame as
((u - cx)/fx, (v - cy)/fy, 1), so the ray parameter of a hit IS its depth along the optical axis,
and colour and depth come from the same ray. Shading is Lambertian (view-independent): ambient
plus point lights with a soft distance falloff. Textures are sampled bilinearly from a mip level
chosen by the pixel's footprint on the surface.

A rolling shutter is rendered exactly: `render(..., row_poses=...)` gives each image row its own
camera pose, so each row's rays start from and point along that row's camera (objects are not
culled then: every ray is tested against every object).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stillpoint.sim.motion import mover_position, person_position
from stillpoint.sim.scene import Agent, Prop, Scene, Surface
from stillpoint.sim.textures import load_texture, sample

LIGHT_RANGE_M = 3.0  # distance at which a light's contribution halves
MIN_INCIDENCE = 0.25  # cosine floor for the texture footprint (grazing angles)
EPSILON = 1e-9
NO_HIT = np.inf


@dataclass(frozen=True)
class CameraModel:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    baseline: float  # [m] stereo baseline (right camera at +x of the left)
    near: float  # [m] nearest valid depth
    far: float  # [m] farthest valid depth
    noise_sigma: float  # Gaussian intensity noise on [0, 1]


#: The reference's simulated camera, a TUM-like 640x480 camera, and a Kinect v1 like TUM's fr1:
#: its colour camera's intrinsics (without the distortion), ORB-SLAM's virtual baseline for it and
#: the range it gives depth in, 0.5-5 m (Khoshelham & Oude Elberink, Sensors 2012).
CAMERAS = {
    "reference": CameraModel(540, 540, 477.225, 477.225, 270.5, 270.5, 0.07, 0.05, 10.0, 0.007),
    "tum": CameraModel(640, 480, 525.0, 525.0, 319.5, 239.5, 0.07, 0.05, 10.0, 0.007),
    "kinect": CameraModel(640, 480, 517.306, 516.469, 318.643, 255.314, 0.08, 0.5, 5.0, 0.007),
}


@dataclass
class Rendering:
    colour: np.ndarray  # HxWx3 float32 in [0, 1], noise-free
    depth: np.ndarray  # HxW float64 [m] along the optical axis (inf where nothing was hit)
    instance: np.ndarray  # HxW uint8: 0 static scene, k <= A: agent k-1, A < k: mover k-A-1 (A agents)
    incidence: np.ndarray  # HxW float32: |cos| of the angle between the ray and the surface normal
    reflectance: np.ndarray  # HxW float32: the surface's albedo (grey, unlit) where it was hit


@dataclass
class Hits:
    """Per-ray shading results, filled surface by surface."""

    colour: np.ndarray  # n x 3
    incidence: np.ndarray  # n
    reflectance: np.ndarray  # n

    def record(self, chosen, albedo: np.ndarray, light: np.ndarray, incidence: np.ndarray) -> None:
        self.colour[chosen] = albedo * light[:, None]
        self.incidence[chosen] = incidence
        self.reflectance[chosen] = albedo.mean(axis=1)


def _subset(origin: np.ndarray, rays: np.ndarray) -> np.ndarray:
    """The origins of the rays `rays` indexes: the one camera centre, or one per ray."""
    return origin if origin.ndim == 1 else origin[rays]


class Renderer:
    def __init__(self, scene: Scene, camera: CameraModel):
        self.scene, self.camera = scene, camera
        v, u = np.mgrid[0 : camera.height, 0 : camera.width].astype(np.float32)
        self.rays_c = np.stack(
            [
                ((u - camera.cx) / camera.fx).ravel(),
                ((v - camera.cy) / camera.fy).ravel(),
                np.ones(u.size, np.float32),
            ],
            axis=1,
        ).astype(np.float32)
        self.ray_length = np.linalg.norm(self.rays_c, axis=1)
        self.pixel_index = np.arange(u.size).reshape(camera.height, camera.width)
        self.all_rays = self.pixel_index.ravel()

    # -- culling -------------------------------------------------------------------------------
    def _rays_covering(
        self, corners: np.ndarray, rotation: np.ndarray, origin: np.ndarray
    ) -> np.ndarray | None:
        """Indices of the rays whose pixels lie inside the image rectangle bounding the projection
        of `corners` (world points), padded by a pixel; None when the object is behind the camera.
        Every ray that can hit a convex object bounded by the corners is among them."""
        if origin.ndim == 2:  # a rolling shutter: every row has its own camera
            return self.all_rays
        camera = self.camera
        local = (corners - origin) @ rotation  # camera-frame coordinates
        if np.all(local[:, 2] <= EPSILON):
            return None
        if np.any(local[:, 2] <= EPSILON):
            return self.all_rays
        u = camera.fx * local[:, 0] / local[:, 2] + camera.cx
        v = camera.fy * local[:, 1] / local[:, 2] + camera.cy
        u0, u1 = max(int(np.floor(u.min())) - 1, 0), min(int(np.ceil(u.max())) + 2, camera.width)
        v0, v1 = max(int(np.floor(v.min())) - 1, 0), min(int(np.ceil(v.max())) + 2, camera.height)
        if u0 >= u1 or v0 >= v1:
            return None
        return self.pixel_index[v0:v1, u0:u1].ravel()

    @staticmethod
    def _box_corners(prop: Prop) -> np.ndarray:
        yaw = math.radians(prop.yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        to_world = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        return (signs * np.array(prop.size) / 2) @ to_world.T + np.array(prop.center)

    @staticmethod
    def _billboard_corners(agent: Agent, frame) -> np.ndarray:
        base, _, across = frame
        half = across * agent.width / 2
        return np.array(
            [base + sign * half + [0, 0, z] for sign in (-1, 1) for z in (agent.bottom, agent.top)]
        )

    # -- intersections -------------------------------------------------------------------------
    def _room(self, origin: np.ndarray, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        size = np.array(self.scene.room_size, np.float32)
        safe = np.where(np.abs(rays) < EPSILON, EPSILON, rays)
        bound = np.where(rays > 0, size, 0.0)
        t_axis = (bound - origin) / safe
        t_axis[np.abs(rays) < EPSILON] = NO_HIT
        axis = np.argmin(t_axis, axis=1)
        t = t_axis[np.arange(len(rays)), axis]
        positive = rays[np.arange(len(rays)), axis] > 0
        face = 2 * axis + positive  # 0: x=0, 1: x=max, 2: y=0, 3: y=max, 4: floor, 5: ceiling
        return t, face

    @staticmethod
    def _box(prop: Prop, origin: np.ndarray, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        yaw = math.radians(prop.yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        to_local = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]], np.float32)
        p = (origin - np.array(prop.center, np.float32)) @ to_local.T  # origin: one (3,) or one per ray
        d = rays @ to_local.T
        d = np.where(np.abs(d) < EPSILON, EPSILON, d)
        half = np.array(prop.size, np.float32) / 2
        t1, t2 = (-half - p) / d, (half - p) / d
        near, far = np.minimum(t1, t2), np.maximum(t1, t2)
        # column-wise reductions: much faster than axis=1 reductions over 3 columns
        t_in = np.maximum(np.maximum(near[:, 0], near[:, 1]), near[:, 2])
        t_out = np.minimum(np.minimum(far[:, 0], far[:, 1]), far[:, 2])
        axis = np.where(near[:, 0] == t_in, 0, np.where(near[:, 1] == t_in, 1, 2))
        hit = (t_out >= t_in) & (t_in > EPSILON)
        return np.where(hit, t_in, NO_HIT), axis

    @staticmethod
    def _billboard_frame(agent: Agent, position: tuple[float, float], viewer: np.ndarray):
        base = np.array([position[0], position[1], 0.0])
        toward = viewer[:2] - base[:2]
        norm = np.linalg.norm(toward)
        normal = np.array([*(toward / norm if norm > EPSILON else (1.0, 0.0)), 0.0])
        across = np.array([-normal[1], normal[0], 0.0])  # the viewer's right
        return base, normal, across

    def _billboard(self, agent: Agent, frame, origin: np.ndarray, rays: np.ndarray):
        base, normal, across = frame
        denominator = rays @ normal
        safe = np.where(np.abs(denominator) < EPSILON, EPSILON, denominator)
        t = ((base - origin) @ normal) / safe
        points = origin + t[:, None] * rays
        u = ((points - base) @ across) / agent.width + 0.5
        v = (points[:, 2] - agent.bottom) / (agent.top - agent.bottom)
        inside = (t > EPSILON) & (u >= 0) & (u < 1) & (v >= 0) & (v < 1) & (np.abs(denominator) > EPSILON)
        texture = load_texture(agent.texture)
        alpha = texture.alpha
        rows = np.clip(((1 - v) * alpha.shape[0]).astype(int), 0, alpha.shape[0] - 1)
        cols = np.clip((u * alpha.shape[1]).astype(int), 0, alpha.shape[1] - 1)
        hit = inside & alpha[rows, cols]
        return np.where(hit, t, NO_HIT), u, v

    # -- shading -------------------------------------------------------------------------------
    def _light(self, points: np.ndarray, normals: np.ndarray, lights_on: bool, ambient: float) -> np.ndarray:
        """Irradiance at points with unit normals (one (3,) normal for all, or one per point)."""
        total = np.full(len(points), ambient, np.float32)
        if not lights_on:
            return total
        for light in self.scene.lights:
            to_light = np.asarray(light.position, np.float32) - points
            squared = to_light[:, 0] ** 2 + to_light[:, 1] ** 2 + to_light[:, 2] ** 2
            if normals.ndim == 1:
                dot = to_light @ normals.astype(np.float32)
            else:
                dot = (
                    to_light[:, 0] * normals[:, 0]
                    + to_light[:, 1] * normals[:, 1]
                    + to_light[:, 2] * normals[:, 2]
                )
            cosine = np.maximum(dot, 0.0) / np.sqrt(np.maximum(squared, EPSILON))
            total += light.intensity * cosine / (1.0 + squared / LIGHT_RANGE_M**2)
        return total

    def _shade_surface(
        self, surface: Surface, u: np.ndarray, v: np.ndarray, distance: np.ndarray, incidence: np.ndarray
    ) -> np.ndarray:
        texture = load_texture(surface.texture)
        footprint = (
            distance / self.camera.fx * (texture.size / surface.scale) / np.maximum(incidence, MIN_INCIDENCE)
        )
        return sample(texture, u / surface.scale, v / surface.scale, footprint)

    def render(
        self,
        T_wc: np.ndarray,
        t: float,
        *,
        agents: bool = True,
        lights_on: bool = True,
        ambient: float | None = None,
        props: bool = True,
        offset_x: float = 0.0,
        viewer: np.ndarray | None = None,
        row_poses: np.ndarray | None = None,
    ) -> Rendering:
        """Renders the camera at pose T_wc at time t. offset_x moves the camera along its own x
        (the right camera of a stereo pair); billboards face `viewer` (default: this camera), so
        both cameras of a pair see the same billboard. row_poses (H x 4 x 4, optional): each image
        row's own T_wc (a rolling shutter); T_wc is then only where billboards face."""
        rotation = T_wc[:3, :3]
        viewer = T_wc[:3, 3] if viewer is None else viewer
        # float32 throughout the per-pixel work: depth resolution stays far below 1 um at 10 m
        if row_poses is None:
            rays = self.rays_c @ rotation.T.astype(np.float32)
            origin = (T_wc[:3, 3] + rotation[:, 0] * offset_x).astype(np.float32)
        else:
            rays, origin = self._row_rays(np.asarray(row_poses), offset_x)
        n = len(rays)
        if self.scene.room_size is None:  # people only (compositing into real images)
            depth, face = np.full(n, NO_HIT, np.float32), np.full(n, -1)
        else:
            depth, face = self._room(origin, rays)
        owner = np.full(n, -1)  # -1: room, 0..P-1: props (static, then movers), P..: agents
        prop_faces = np.zeros(n, dtype=int)
        static_props = self.scene.props if props else []
        scene_props = [*static_props, *(self.moving_props(t) if agents else [])]
        for index, prop in enumerate(scene_props):
            candidates = self._rays_covering(self._box_corners(prop), rotation, origin)
            if candidates is None:
                continue
            t_box, axis = self._box(prop, _subset(origin, candidates), rays[candidates])
            closer = t_box < depth[candidates]
            chosen = candidates[closer]
            depth[chosen], owner[chosen], prop_faces[chosen] = t_box[closer], index, axis[closer]
        billboard_uv = {}
        if agents:
            for index, agent in enumerate(self.scene.agents):
                frame = self._billboard_frame(agent, person_position(agent, t), viewer)
                candidates = self._rays_covering(self._billboard_corners(agent, frame), rotation, origin)
                if candidates is None:
                    continue
                t_agent, u, v = self._billboard(agent, frame, _subset(origin, candidates), rays[candidates])
                closer = t_agent < depth[candidates]
                chosen = candidates[closer]
                depth[chosen], owner[chosen] = t_agent[closer], len(scene_props) + index
                u_full, v_full = np.zeros(n), np.zeros(n)
                u_full[candidates], v_full[candidates] = u, v
                billboard_uv[index] = (u_full, v_full, frame)
        colour = np.zeros((n, 3), np.float32)
        points = origin + np.where(np.isfinite(depth), depth, 0.0)[:, None] * rays
        distance = depth * self.ray_length
        ambient_level = self.scene.ambient if ambient is None else ambient
        unit_rays = rays / np.linalg.norm(rays, axis=1, keepdims=True)
        surface = Hits(colour, np.ones(n, np.float32), np.zeros(n, np.float32))
        if self.scene.room_size is not None:
            self._shade_room(
                surface, owner == -1, face, points, distance, unit_rays, lights_on, ambient_level
            )
        for index, prop in enumerate(scene_props):
            self._shade_prop(
                surface,
                owner == index,
                prop,
                prop_faces,
                points,
                distance,
                unit_rays,
                lights_on,
                ambient_level,
            )
        for index, agent in enumerate(self.scene.agents if agents else []):
            chosen = owner == len(scene_props) + index
            if chosen.any():
                u, v, (_, normal, _) = billboard_uv[index]
                albedo = sample(load_texture(agent.texture), u[chosen], v[chosen], np.ones(chosen.sum()))
                light = self._light(points[chosen], normal, lights_on, ambient_level)
                surface.record(chosen, albedo, light, np.abs(unit_rays[chosen] @ normal))
        instance = np.zeros(n, np.uint8)
        agent_hit = owner >= len(scene_props)
        instance[agent_hit] = (owner[agent_hit] - len(scene_props) + 1).astype(np.uint8)
        mover_hit = (owner >= len(static_props)) & ~agent_hit
        first_mover_id = len(self.scene.agents) + 1
        instance[mover_hit] = (owner[mover_hit] - len(static_props) + first_mover_id).astype(np.uint8)
        shape = (self.camera.height, self.camera.width)
        return Rendering(
            np.clip(colour, 0, 1).reshape(*shape, 3),
            depth.reshape(shape),
            instance.reshape(shape),
            surface.incidence.reshape(shape),
            surface.reflectance.reshape(shape),
        )

    def _row_rays(self, row_poses: np.ndarray, offset_x: float) -> tuple[np.ndarray, np.ndarray]:
        """World rays and origins (one per pixel) when every image row has its own T_wc."""
        camera = self.camera
        if row_poses.shape != (camera.height, 4, 4):
            raise ValueError(f"row_poses: expected ({camera.height}, 4, 4), got {row_poses.shape}")
        rotations = row_poses[:, :3, :3].astype(np.float32)
        rays_c = self.rays_c.reshape(camera.height, camera.width, 3)
        rays = np.einsum("rij,rwj->rwi", rotations, rays_c).reshape(-1, 3)
        origins = row_poses[:, :3, 3] + row_poses[:, :3, 0] * offset_x
        origin = np.repeat(origins.astype(np.float32), camera.width, axis=0)
        return rays, origin

    def moving_props(self, t: float) -> list[Prop]:
        """The scene's movers at time t, as boxes."""
        boxes = []
        for mover in self.scene.movers:
            x, y = mover_position(mover, t, self.scene.agents)
            boxes.append(Prop((x, y, mover.height), mover.size, mover.yaw, mover.surface))
        return boxes

    def _shade_room(self, surface, chosen, face, points, distance, rays, lights_on, ambient):
        size = self.scene.room_size
        surfaces = [*self.scene.walls, self.scene.floor, self.scene.ceiling]
        normals = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
        for index, material in enumerate(surfaces):
            here = chosen & (face == index)
            if not here.any():
                continue
            p = points[here]
            axis = index // 2
            # texture axes: walls (horizontal along the wall, height), floor/ceiling (x, y)
            u = p[:, 1] if axis == 0 else p[:, 0]
            v = p[:, 2] if axis < 2 else p[:, 1]
            if index in (0, 3):  # so that pictures are not mirrored when seen from inside
                u = (size[1] if axis == 0 else size[0]) - u
            normal = normals[index]
            incidence = np.abs(rays[here] @ normal)
            albedo = self._shade_surface(material, u, v, distance[here], incidence)
            light = self._light(p, normal, lights_on, ambient)
            surface.record(here, albedo, light, incidence)

    def _shade_prop(self, surface, chosen, prop, axes, points, distance, rays, lights_on, ambient):
        if not chosen.any():
            return
        yaw = math.radians(prop.yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        to_world = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        local = (points[chosen] - np.array(prop.center)) @ to_world
        half = np.array(prop.size) / 2
        axis = axes[chosen]
        sign = np.sign(local[np.arange(len(local)), axis])
        normals_local = np.zeros_like(local)
        normals_local[np.arange(len(local)), axis] = sign
        normals = normals_local @ to_world.T
        shifted = local + half
        u = np.where(axis == 0, shifted[:, 1], shifted[:, 0])
        v = np.where(axis == 2, shifted[:, 1], shifted[:, 2])
        incidence = np.abs(np.einsum("ij,ij->i", rays[chosen], normals))
        albedo = self._shade_surface(prop.surface, u, v, distance[chosen], incidence)
        light = self._light(points[chosen], normals, lights_on, ambient)
        surface.record(chosen, albedo, light, incidence)
