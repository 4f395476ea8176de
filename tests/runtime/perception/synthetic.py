"""A small ray-cast RGB-D renderer for perception tests: vertical cylinders on a ground plane."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from runtime.classes import CLASS_COLORS_RGB
from runtime.frame import CameraFrame
from runtime.optics import BODY_TO_OPTICAL, pinhole_matrix
from runtime.state import camera_rotation

GROUND_RGB = (170, 150, 110)
SKY_RGB = (150, 180, 225)


@dataclass(frozen=True)
class Body:
    """A target drawn as an upright elliptic cylinder: centre (m), height (m), width (m), class.

    The cross-section is ``width_m`` across and ``depth_m`` (default: a person's torso, 0.28 of
    the width) along the heading ``yaw_rad``.
    """

    cls: str
    center_world: tuple[float, float, float]
    height_m: float
    width_m: float
    yaw_rad: float = -math.pi / 2
    depth_fraction: float = 0.28


def look_at(p_cam, p_target) -> np.ndarray:
    """R_wc of a level-rolled camera at ``p_cam`` looking at ``p_target``."""
    d = np.asarray(p_target, float) - np.asarray(p_cam, float)
    yaw = math.atan2(d[1], d[0])
    pitch = math.atan2(-d[2], math.hypot(d[0], d[1]))
    return camera_rotation(yaw, pitch)


def render(bodies, p_cam, R_wc, width_px=640, height_px=360, fov_rad=1.5184, K=None,
           depth_noise_m=0.04, exposure=1.0, blur_sigma_px=0.0, seed=0, stamp_s=0.0,
           camera='perception', ground_rgb=GROUND_RGB) -> CameraFrame:
    """An RGB-D frame of ``bodies`` seen from ``p_cam``/``R_wc`` (depth = optical z, 0 = sky)."""
    if K is None:
        K = pinhole_matrix(width_px, height_px, fov_rad)
    K = np.asarray(K, float)
    o = np.asarray(p_cam, float)
    u, v = np.meshgrid(np.arange(width_px) + 0.5, np.arange(height_px) + 0.5)
    rays_opt = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], axis=-1)
    d = rays_opt @ (np.asarray(R_wc, float) @ BODY_TO_OPTICAL.T).T  # world direction, optical z = 1
    depth = np.full(u.shape, np.inf)
    rgb = np.empty(u.shape + (3,))
    rgb[:] = SKY_RGB
    # Ground plane z = 0.
    with np.errstate(divide='ignore', invalid='ignore'):
        tg = np.where(d[..., 2] < 0, -o[2] / d[..., 2], np.inf)
    hit = np.isfinite(tg) & (tg > 0)
    depth[hit] = tg[hit]
    rgb[hit] = ground_rgb
    light = np.array([0.4, -0.6, 0.7]) / np.linalg.norm([0.4, -0.6, 0.7])
    for b in bodies:
        c = np.asarray(b.center_world, float)
        r, z0, z1 = 1.0, c[2] - 0.5 * b.height_m, c[2] + 0.5 * b.height_m
        # Body coordinates scaled so the cross-section is the unit circle.
        cy, sy = math.cos(b.yaw_rad), math.sin(b.yaw_rad)
        ax, ay = 0.5 * b.depth_fraction * b.width_m, 0.5 * b.width_m
        wx, wy = o[0] - c[0], o[1] - c[1]
        ox, oy = (cy * wx + sy * wy) / ax, (-sy * wx + cy * wy) / ay
        dxw, dyw = d[..., 0], d[..., 1]
        e = np.stack([(cy * dxw + sy * dyw) / ax, (-sy * dxw + cy * dyw) / ay, d[..., 2]], axis=-1)
        a = e[..., 0] ** 2 + e[..., 1] ** 2
        bb = 2 * (ox * e[..., 0] + oy * e[..., 1])
        cc = ox * ox + oy * oy - r * r
        disc = bb * bb - 4 * a * cc
        with np.errstate(invalid='ignore', divide='ignore'):
            t = (-bb - np.sqrt(disc)) / (2 * a)
        z = o[2] + t * d[..., 2]
        side = (disc >= 0) & (t > 0) & (z >= z0) & (z <= z1)
        # Top cap, seen from above.
        with np.errstate(divide='ignore', invalid='ignore'):
            tt = (z1 - o[2]) / d[..., 2]
        xt, yt = ox + tt * e[..., 0], oy + tt * e[..., 1]
        top = (tt > 0) & (xt * xt + yt * yt <= r * r) & (o[2] > z1)
        t_all = np.where(side, t, np.inf)
        t_all = np.where(top & (tt < t_all), tt, t_all)
        closer = np.isfinite(t_all) & (t_all < depth)
        depth[closer] = t_all[closer]
        with np.errstate(invalid='ignore'):
            bx, by = ox + t_all * e[..., 0], oy + t_all * e[..., 1]
            nx, ny = cy * bx - sy * by, sy * bx + cy * by
            shade = np.where(top, 1.0, 0.6 + 0.4 * np.clip(nx * light[0] + ny * light[1], 0, 1))
        rgb[closer] = np.asarray(CLASS_COLORS_RGB[b.cls], float)[None, :] * shade[closer][:, None]
    img = np.clip(rgb * exposure, 0, 255)
    if blur_sigma_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur_sigma_px)
    rng = np.random.default_rng(seed)
    valid = np.isfinite(depth)
    depth_out = np.zeros(u.shape, dtype=np.float32)
    depth_out[valid] = (depth[valid] + rng.normal(0.0, depth_noise_m, valid.sum())).astype(np.float32)
    return CameraFrame(stamp_s, camera, img.astype(np.uint8), depth_out, K, np.asarray(R_wc, float), o)
