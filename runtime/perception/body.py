"""Coarse body models of the target classes, to predict what a box and its depth say about the centre.

The paper's depth ρ (median of row minima) is the depth of the nearest surface in each row,
and a detector's box is the box of what is visible; neither is the centre of the target's box,
which is what the plan tracks.  A body made of a few boxes and ellipsoids (sized as fractions
of the target's width W and height H; W is the length of a plane or a car) lets the tracker
predict both at the current estimate and correct a measurement by the difference: the
surface-to-centre depth offset (a plane's near wing tip can be 5 m closer than its centre)
and the box-centre-to-centre pixel offset (a box cut by the image border, a fin or a wing that
extends the box on one side).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from runtime.optics import world_to_optical
from shotlang.plan import TargetSpec

Array = NDArray[np.float64]


@dataclass(frozen=True)
class BodyPart:
    """A box or an ellipsoid: centre and half extents in the target frame (FLU), as (fraction of
    W, fraction of W, fraction of H) on x, y, z."""

    kind: Literal['box', 'ellipsoid', 'cylinder']  # a cylinder's axis is z
    center: tuple[float, float, float]
    half: tuple[float, float, float]


def _b(c: tuple[float, float, float], h: tuple[float, float, float]) -> BodyPart:
    return BodyPart('box', c, h)


def _e(c: tuple[float, float, float], h: tuple[float, float, float]) -> BodyPart:
    return BodyPart('ellipsoid', c, h)


def _c(c: tuple[float, float, float], h: tuple[float, float, float]) -> BodyPart:
    return BodyPart('cylinder', c, h)


#: The body of each class (a person: legs, torso, arms and head; a plane: fuselage, wing,
#: tailplane and fin; a chair: legs, seat and back; …); a class not listed is its whole box.
BODIES: dict[str, tuple[BodyPart, ...]] = {
    'person': (
        _b((0.0, 0.13, -0.25), (0.12, 0.11, 0.25)),
        _b((0.0, -0.13, -0.25), (0.12, 0.11, 0.25)),
        _b((0.0, 0.0, 0.15), (0.14, 0.32, 0.17)),
        _b((0.0, 0.42, 0.14), (0.08, 0.07, 0.16)),
        _b((0.0, -0.42, 0.14), (0.08, 0.07, 0.16)),
        _e((0.0, 0.0, 0.41), (0.22, 0.2, 0.075)),  # head: 0.4 W across
    ),
    'plane': (
        _e((0.0, 0.0, -0.2), (0.5, 0.09, 0.3)),  # fuselage 0.18 W wide, 0.6 H tall
        _b((0.05, 0.0, -0.15), (0.08, 0.5, 0.03)),
        _b((-0.42, 0.0, -0.1), (0.05, 0.17, 0.025)),
        _b((-0.42, 0.0, 0.27), (0.07, 0.015, 0.23)),
    ),
    'car': (
        _b((0.0, 0.0, -0.12), (0.5, 0.2, 0.22)),
        _b((-0.05, 0.0, 0.25), (0.25, 0.18, 0.2)),
        _b((0.0, 0.0, -0.33), (0.5, 0.23, 0.17)),  # the wheels' footprint
    ),
    'cactus': (
        _c((0.0, 0.0, 0.0), (0.18, 0.18, 0.5)),
        _c((0.0, 0.4, 0.08), (0.1, 0.1, 0.14)),
        _c((0.0, -0.4, 0.16), (0.1, 0.1, 0.12)),
    ),
    'bottle': (
        _c((0.0, 0.0, -0.15), (0.5, 0.5, 0.35)),
        _c((0.0, 0.0, 0.35), (0.2, 0.2, 0.15)),
    ),
    'chair': (
        *(_b((sx * 0.42, sy * 0.42, -0.27), (0.05, 0.05, 0.23)) for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)),
        _b((0.0, 0.0, -0.02), (0.5, 0.5, 0.03)),
        _b((-0.45, 0.0, 0.25), (0.05, 0.5, 0.25)),
    ),
}

_WHOLE_BOX = (_b((0.0, 0.0, 0.0), (0.5, 0.5, 0.5)),)


def _unit_samples(kind: str, n: int) -> Array:
    """Points on the unit box [-1, 1]³ faces, on the unit sphere, or on the unit cylinder (axis z, |z| ≤ 1)."""
    if kind == 'box':
        g = np.linspace(-1.0, 1.0, n)
        ga, gb = np.meshgrid(g, g, indexing='ij')
        a, b = ga.ravel(), gb.ravel()
        one = np.ones_like(a)
        faces = [np.stack(p, axis=1) for s in (-1.0, 1.0)
                 for p in ((s * one, a, b), (a, s * one, b), (a, b, s * one))]
        return np.vstack(faces)
    if kind == 'cylinder':
        ang = np.linspace(0.0, 2 * np.pi, 2 * n, endpoint=False)
        zz = np.linspace(-1.0, 1.0, n)
        ca, cz = np.meshgrid(ang, zz, indexing='ij')
        return np.stack([np.cos(ca).ravel(), np.sin(ca).ravel(), cz.ravel()], axis=1)
    lat = np.linspace(-np.pi / 2, np.pi / 2, n)
    lon = np.linspace(0.0, 2 * np.pi, 2 * n, endpoint=False)
    la, lo = np.meshgrid(lat, lon, indexing='ij')
    return np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], axis=-1).reshape(-1, 3)


@lru_cache(maxsize=64)
def _body_points(cls: str, width_m: float, height_m: float) -> Array:
    scale = np.array([width_m, width_m, height_m])
    pts = []
    for part in BODIES.get(cls, _WHOLE_BOX):
        unit = _unit_samples(part.kind, 9 if part.kind != 'ellipsoid' else 10)
        pts.append(np.asarray(part.center) * scale + unit * np.asarray(part.half) * scale)
    out = np.vstack(pts)
    out.setflags(write=False)
    return out


def body_points(spec: TargetSpec) -> Array:
    """Surface samples (n, 3) of the target's body in its frame (FLU, origin at its box centre, m)."""
    return _body_points(spec.cls, spec.width_m, spec.height_m)


@dataclass(frozen=True)
class ExpectedView:
    """What the body would give at a pose: box centre and ρ, and the centre's pixel and depth."""

    box_u_px: float
    box_v_px: float
    rho_m: float
    centre_u_px: float
    centre_v_px: float
    centre_depth_m: float
    #: Size (px) of the box clipped to the image.
    box_w_px: float = 0.0
    box_h_px: float = 0.0


def expected_view(spec: TargetSpec, p_world: Array, R_wt: Array, K: Array, p_cam_world: Array,
                  R_wc: Array, image_width_px: int, image_height_px: int) -> ExpectedView | None:
    """The box (clipped to the image) and ρ (median of row minima) the body would show at
    ``p_world``/``R_wt``; None when no part of it is in front of the camera and in the image."""
    pts_w = np.asarray(p_world, dtype=float) + body_points(spec) @ np.asarray(R_wt, dtype=float).T
    allp = np.vstack([np.asarray(p_world, dtype=float)[None, :], pts_w])
    opt = world_to_optical(allp, p_cam_world, R_wc)
    z = opt[:, 2]
    if z[0] <= 0.05 or np.any(z <= 0.05):
        return None
    K = np.asarray(K, dtype=float)
    u = K[0, 0] * opt[:, 0] / z + K[0, 1] * opt[:, 1] / z + K[0, 2]
    v = K[1, 1] * opt[:, 1] / z + K[1, 2]
    uc, vc, zc = float(u[0]), float(v[0]), float(z[0])
    u, v, z = u[1:], v[1:], z[1:]
    inside = (u >= 0) & (u <= image_width_px) & (v >= 0) & (v <= image_height_px)
    if not inside.any():
        return None
    ui, vi, zi = u[inside], v[inside], z[inside]
    u0, u1 = float(np.clip(u.min(), 0, image_width_px)), float(np.clip(u.max(), 0, image_width_px))
    v0, v1 = float(np.clip(v.min(), 0, image_height_px)), float(np.clip(v.max(), 0, image_height_px))
    # Row minima in up to 8 bands of the box (no finer than the samples), then their median
    # (paper eq. depth).
    bands = int(np.clip(round(v1 - v0), 1, 8))
    idx = np.minimum(((vi - v0) / max(v1 - v0, 1e-9) * bands).astype(int), bands - 1)
    row_min = np.full(bands, np.inf)
    np.minimum.at(row_min, idx, zi)
    rho = float(np.median(row_min[np.isfinite(row_min)]))
    return ExpectedView(0.5 * (u0 + u1), 0.5 * (v0 + v1), rho, uc, vc, zc, u1 - u0, v1 - v0)
