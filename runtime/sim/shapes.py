"""What the simulator draws for each class: convex parts (boxes, cylinders, ellipsoids) in the object frame.

An object's frame is the target frame (FLU: x forward, y left, z up) with its origin at the
centre of the object's box; parts are sized as fractions of its height H and width W (for a
plane or a car, W is the length along x, as the classes' ``nose``/``front`` points assume).
Colours are the class colours of :mod:`runtime.classes` (the perception's detector relies on
them), with a few parts (wheels, trunk, bottle cap) in neutral tones.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from runtime.classes import CLASS_COLORS_RGB
from runtime.state import Array

PartKind = Literal['box', 'cylinder', 'ellipsoid']

#: Colour of a class the palette does not know.
DEFAULT_COLOR_RGB = (160, 160, 160)
WHEEL_RGB = (35, 35, 35)
TRUNK_RGB = (95, 65, 35)


@dataclass(frozen=True)
class Part:
    """One convex part: centre (m, object frame), half extents (m) and colour.

    A cylinder's axis is ``axis`` (0 = x, 1 = y, 2 = z); its radius is the half extent of the
    other two axes (the first of them).
    """

    kind: PartKind
    center: tuple[float, float, float]
    half: tuple[float, float, float]
    color_rgb: tuple[int, int, int]
    axis: int = 2

    def sample_points(self) -> Array:
        """Points on the part's surface whose convex hull is (nearly) its silhouette from anywhere (m)."""
        c, h = np.asarray(self.center, float), np.asarray(self.half, float)
        if self.kind == 'box':
            signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
            return c + signs * h
        if self.kind == 'cylinder':
            n = 20
            ang = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
            ring = np.stack([np.cos(ang), np.sin(ang)], axis=1)
            others = [k for k in range(3) if k != self.axis]
            pts = np.zeros((2 * n, 3))
            for end, sign in enumerate((-1.0, 1.0)):
                block = pts[n * end:n * (end + 1)]
                block[:, others[0]] = ring[:, 0] * h[others[0]]
                block[:, others[1]] = ring[:, 1] * h[others[1]]
                block[:, self.axis] = sign * h[self.axis]
            return c + pts
        lat = np.linspace(-np.pi / 2, np.pi / 2, 13)[1:-1]
        lon = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
        la, lo = np.meshgrid(lat, lon, indexing='ij')
        unit = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], axis=-1).reshape(-1, 3)
        unit = np.vstack([unit, [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
        return c + unit * h

    def face_normals(self) -> Array | None:
        """Outward normals of a box's faces (6, 3) in the object frame; None for round parts."""
        if self.kind != 'box':
            return None
        return np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


def _box(c, h, rgb) -> Part:
    return Part('box', c, h, rgb)


def _cyl(c, radius, half_length, rgb, axis: int = 2) -> Part:
    h = [radius, radius, radius]
    h[axis] = half_length
    return Part('cylinder', c, (h[0], h[1], h[2]), rgb, axis)


def _ell(c, h, rgb) -> Part:
    return Part('ellipsoid', c, h, rgb)


def _shade(rgb: tuple[int, int, int], k: float) -> tuple[int, int, int]:
    return tuple(int(min(255, round(v * k))) for v in rgb)  # type: ignore[return-value]


def class_parts(cls: str, height_m: float, width_m: float) -> tuple[Part, ...]:
    """The parts of an object of class ``cls`` with box height H and width W (m)."""
    H, W = height_m, width_m
    rgb = CLASS_COLORS_RGB.get(cls, DEFAULT_COLOR_RGB)
    if cls == 'person':
        return (
            _box((0.0, 0.13 * W, -0.25 * H), (0.12 * W, 0.11 * W, 0.25 * H), _shade(rgb, 0.8)),
            _box((0.0, -0.13 * W, -0.25 * H), (0.12 * W, 0.11 * W, 0.25 * H), _shade(rgb, 0.8)),
            _box((0.0, 0.0, 0.15 * H), (0.14 * W, 0.32 * W, 0.17 * H), rgb),
            _box((0.0, 0.42 * W, 0.14 * H), (0.08 * W, 0.07 * W, 0.16 * H), _shade(rgb, 0.9)),
            _box((0.0, -0.42 * W, 0.14 * H), (0.08 * W, 0.07 * W, 0.16 * H), _shade(rgb, 0.9)),
            _ell((0.0, 0.0, 0.41 * H), (0.06 * H, 0.055 * H, 0.075 * H), _shade(rgb, 1.1)),
        )
    if cls == 'plane':
        # Each wing and tailplane half is its own part so that painter's order puts the near
        # half in front of the fuselage and the far half behind it.
        halves = tuple(part for sy in (-1, 1) for part in (
            _box((0.05 * W, sy * 0.27 * W, -0.15 * H), (0.08 * W, 0.23 * W, 0.03 * H), _shade(rgb, 0.95)),
            _box((-0.42 * W, sy * 0.1 * W, -0.1 * H), (0.05 * W, 0.07 * W, 0.025 * H), _shade(rgb, 0.95)),
        ))
        return (
            _ell((0.0, 0.0, -0.2 * H), (0.5 * W, 0.3 * H, 0.3 * H), rgb),
            *halves,
            _box((-0.42 * W, 0.0, 0.27 * H), (0.07 * W, 0.015 * W, 0.23 * H), _shade(rgb, 0.9)),
        )
    if cls == 'cactus':
        return (
            _cyl((0.0, 0.0, 0.0), 0.22 * W, 0.5 * H, rgb),
            _cyl((0.0, 0.3 * W, -0.05 * H), 0.09 * W, 0.12 * W, _shade(rgb, 0.9), axis=1),
            _cyl((0.0, 0.39 * W, 0.08 * H), 0.11 * W, 0.14 * H, _shade(rgb, 0.9)),
            _cyl((0.0, -0.3 * W, 0.05 * H), 0.09 * W, 0.12 * W, _shade(rgb, 0.9), axis=1),
            _cyl((0.0, -0.39 * W, 0.16 * H), 0.11 * W, 0.12 * H, _shade(rgb, 0.9)),
        )
    if cls == 'car':
        wheels = tuple(_cyl((sx * 0.32 * W, sy * 0.2 * W, -0.33 * H), 0.17 * H, 0.03 * W, WHEEL_RGB, axis=1)
                       for sx in (-1, 1) for sy in (-1, 1))
        return (
            _box((0.0, 0.0, -0.12 * H), (0.5 * W, 0.2 * W, 0.22 * H), rgb),
            _box((-0.05 * W, 0.0, 0.25 * H), (0.25 * W, 0.18 * W, 0.2 * H), _shade(rgb, 0.85)),
            *wheels,
        )
    if cls == 'bottle':
        return (
            _cyl((0.0, 0.0, -0.15 * H), 0.5 * W, 0.35 * H, rgb),
            _cyl((0.0, 0.0, 0.3 * H), 0.2 * W, 0.15 * H, _shade(rgb, 0.9)),
            _cyl((0.0, 0.0, 0.47 * H), 0.22 * W, 0.03 * H, _shade(rgb, 0.5)),
        )
    if cls == 'chair':
        legs = tuple(_box((sx * 0.42 * W, sy * 0.42 * W, -0.27 * H), (0.05 * W, 0.05 * W, 0.23 * H), _shade(rgb, 0.8))
                     for sx in (-1, 1) for sy in (-1, 1))
        return (
            *legs,
            _box((0.0, 0.0, -0.02 * H), (0.5 * W, 0.5 * W, 0.03 * H), rgb),
            _box((-0.45 * W, 0.0, 0.25 * H), (0.05 * W, 0.5 * W, 0.25 * H), _shade(rgb, 0.9)),
        )
    if cls == 'tree':
        return (
            _cyl((0.0, 0.0, -0.3 * H), 0.08 * W, 0.2 * H, TRUNK_RGB),
            _ell((0.0, 0.0, 0.15 * H), (0.5 * W, 0.5 * W, 0.35 * H), rgb),
        )
    return (_box((0.0, 0.0, 0.0), (0.5 * W, 0.5 * W, 0.5 * H), rgb),)


__all__ = ['DEFAULT_COLOR_RGB', 'Part', 'PartKind', 'class_parts']
