"""Textures for simulated surfaces: real photographs shipped with scikit-image, procedural
patterns, and people cut out of photographs along hand-drawn silhouettes.

Every texture is an RGB float32 array in [0, 1] with a mip pyramid (each level blurred and halved)
so that distant surfaces are sampled without aliasing; people also carry a binary alpha mask.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import cv2
import numpy as np

from stillpoint.errors import StillpointError

MIP_LEVELS = 7

#: Photographs bundled with scikit-image (no download), by the name a scene uses.
PHOTOS = {
    "brick": "brick",
    "grass": "grass",
    "gravel": "gravel",
    "coffee": "coffee",
    "chelsea": "chelsea",
    "rocket": "rocket",
    "coins": "coins",
    "hubble": "hubble_deep_field",
    "cells": "immunohistochemistry",
    "moon": "moon",
    "page": "page",
    "text": "text",
    "clock": "clock",
    "retina": "retina",
    "colorwheel": "colorwheel",
}

#: Silhouettes of the people in scikit-image's `astronaut` and `camera` photographs, drawn by hand
#: as polygons in the 512x512 images' pixel coordinates (x, y). The astronaut's held helmet and
#: the cameraman's tripod are left out, as a person segmentation would leave them out.
PEOPLE = {
    "astronaut": (
        "astronaut",
        [
            (225, 14),
            (262, 20),
            (290, 40),
            (300, 80),
            (296, 125),
            (285, 150),
            (298, 172),
            (305, 205),
            (302, 235),
            (318, 252),
            (345, 285),
            (360, 320),
            (364, 348),
            (335, 352),
            (305, 372),
            (288, 405),
            (280, 450),
            (280, 512),
            (15, 512),
            (17, 420),
            (22, 340),
            (38, 285),
            (72, 250),
            (112, 232),
            (112, 200),
            (125, 172),
            (158, 150),
            (156, 125),
            (150, 80),
            (160, 42),
            (190, 20),
        ],
    ),
    "cameraman": (
        "camera",
        [
            (195, 68),
            (230, 66),
            (255, 78),
            (262, 95),
            (268, 115),
            (266, 135),
            (256, 150),
            (254, 175),
            (262, 190),
            (300, 183),
            (326, 172),
            (333, 198),
            (322, 226),
            (300, 236),
            (288, 262),
            (284, 300),
            (250, 312),
            (200, 330),
            (165, 352),
            (155, 400),
            (150, 512),
            (0, 512),
            (0, 250),
            (18, 212),
            (45, 182),
            (90, 152),
            (128, 122),
            (160, 104),
            (172, 84),
        ],
    ),
}

PROCEDURAL = ("checker", "noise", "stripes", "wood", "plain")
PLAIN_ALBEDO = 0.45


@dataclass
class Texture:
    name: str
    levels: list[np.ndarray]  # mip pyramid, level 0 full size, HxWx3 float32
    alpha: np.ndarray | None = field(default=None, repr=False)  # HxW bool (people only)

    @property
    def size(self) -> int:
        return self.levels[0].shape[1]


def _pyramid(image: np.ndarray) -> list[np.ndarray]:
    levels = [image]
    while len(levels) < MIP_LEVELS and min(levels[-1].shape[:2]) > 8:
        levels.append(cv2.pyrDown(levels[-1]))
    return levels


def _as_rgb_float(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.dtype == bool:
        image = image.astype(np.uint8) * 255
    if image.ndim == 2:
        image = np.repeat(image[:, :, None], 3, axis=2)
    return (image[:, :, :3].astype(np.float32) / 255.0).copy()


def _photo(name: str) -> np.ndarray:
    import skimage.data

    return _as_rgb_float(getattr(skimage.data, PHOTOS[name])())


def _procedural(kind: str, seed: int = 7, size: int = 512) -> np.ndarray:
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:size, 0:size].astype(np.float32) / size
    if kind == "checker":
        cells = ((np.floor(x * 8) + np.floor(y * 8)) % 2).astype(np.float32)
        base = 0.25 + 0.55 * cells
        return np.stack([base, base * 0.95, base * 0.85], axis=2)
    if kind == "noise":  # smooth value noise over several octaves
        total = np.zeros((size, size), np.float32)
        for octave in range(1, 6):
            cells = 2 ** (octave + 1)
            grid = rng.random((cells, cells)).astype(np.float32)
            total += cv2.resize(grid, (size, size), interpolation=cv2.INTER_CUBIC) / octave
        total = (total - total.min()) / (total.max() - total.min())
        return np.stack([0.3 + 0.6 * total, 0.35 + 0.4 * total, 0.25 + 0.3 * total], axis=2)
    if kind == "stripes":
        band = 0.5 + 0.4 * np.sign(np.sin(2 * np.pi * 6 * (x + 0.3 * y)))
        return np.stack([band, 0.6 * band, 0.4 + 0.2 * band], axis=2).astype(np.float32)
    if kind == "wood":
        grain = 0.5 + 0.5 * np.sin(2 * np.pi * (20 * x + 2 * np.sin(6 * np.pi * y)))
        return np.stack([0.45 + 0.25 * grain, 0.3 + 0.15 * grain, 0.15 + 0.08 * grain], axis=2).astype(
            np.float32
        )
    if kind == "plain":  # mid-grey: lit walls stay below saturation
        return np.full((16, 16, 3), PLAIN_ALBEDO, np.float32)
    raise StillpointError(f"unknown procedural texture '{kind}'")


def texture_names() -> list[str]:
    return sorted([*PHOTOS, *PROCEDURAL, *(f"person:{name}" for name in PEOPLE)])


@lru_cache(maxsize=64)
def load_texture(name: str) -> Texture:
    """A texture by its scene name: a photo, a procedural pattern, or person:<name>."""
    if name.startswith("person:"):
        person = name.split(":", 1)[1]
        if person not in PEOPLE:
            raise StillpointError(
                f"unknown person texture '{name}'; known: {', '.join(f'person:{p}' for p in PEOPLE)}"
            )
        photo, polygon = PEOPLE[person]
        import skimage.data

        image = _as_rgb_float(getattr(skimage.data, photo)())
        alpha = np.zeros(image.shape[:2], np.uint8)
        cv2.fillPoly(alpha, [np.array(polygon, np.int32)], 1)
        return Texture(name, [image], alpha.astype(bool))
    if name in PHOTOS:
        return Texture(name, _pyramid(_photo(name)))
    if name in PROCEDURAL:
        return Texture(name, _pyramid(_procedural(name)))
    raise StillpointError(f"unknown texture '{name}'; known: {', '.join(texture_names())}")


REMAP_ROW = 1024  # cv2.remap maps must be under 32767 rows: points go in rows of this length


def _remap_points(image: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """cv2.remap (bilinear, wrapping) at arbitrary points, laid out as rows of REMAP_ROW."""
    count = x.size
    padded = -(-count // REMAP_ROW) * REMAP_ROW
    map_x = np.zeros(padded, np.float32)
    map_y = np.zeros(padded, np.float32)
    map_x[:count], map_y[:count] = x, y
    shape = (padded // REMAP_ROW, REMAP_ROW)
    result = cv2.remap(
        image, map_x.reshape(shape), map_y.reshape(shape), cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP
    )
    return result.reshape(-1, 3)[:count]


def sample(texture: Texture, u: np.ndarray, v: np.ndarray, footprint: np.ndarray) -> np.ndarray:
    """Bilinear samples at texture coordinates (u, v) in repeats (the texture wraps), from the mip
    level that matches each sample's footprint (texels per pixel at level 0). Returns Nx3.
    v runs upwards (v = 0 is the picture's bottom row)."""
    out = np.empty((u.size, 3), np.float32)
    level_of = np.clip(np.floor(np.log2(np.maximum(footprint, 1.0))), 0, len(texture.levels) - 1).astype(int)
    for level in np.unique(level_of):
        chosen = level_of == level
        image = texture.levels[level]
        height, width = image.shape[:2]
        x = np.mod(u[chosen], 1.0) * width - 0.5
        y = (1.0 - np.mod(v[chosen], 1.0)) * height - 0.5
        out[chosen] = _remap_points(image, x, y)
    return out
