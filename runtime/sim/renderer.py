"""Software renderer of the simulated cameras (NumPy/OpenCV, no GPU).

The cine camera sees through the thin lens: projection with the current focal length
(``optics.calibration_matrix``) and defocus from each pixel's circle of confusion
(``optics.blur_diameter_m``, paper §IV-B): depth is split into layers of similar blur, each
layer is blurred with a disk of its diameter and the layers are composited back to front.  The
perception camera is a fixed pinhole with noisy depth and no blur.  Both draw a textured ground
plane with distance haze, a sky with a horizon, and every target and obstacle as convex parts
in its class colour, in painter's order, together with an aligned depth image (m along the
optical axis, 0 where there is nothing: the sky).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from runtime import optics
from runtime.frame import CameraFrame
from runtime.sim.errors import SimError
from runtime.sim.shapes import Part, class_parts
from runtime.state import Array, TargetState, VehicleState
from shotlang.plan import Plan

#: Objects closer than this to the camera plane (m) are not drawn.
NEAR_PLANE_M = 0.05
#: Pixels whose blur diameter is below this (px) count as sharp.
SHARP_COC_PX = 1.5
#: Largest blur diameter drawn (px at full resolution); the lens can defocus further.
MAX_COC_PX = 64.0
#: Ground texture: size (px) and metres per texel; it repeats every TEXTURE_PX·TEXEL_M metres.
TEXTURE_PX = 1024
TEXEL_M = 0.0625
#: Distance (m) at which the haze has covered 63 % of the ground's contrast.
HAZE_DISTANCE_M = 400.0
SKY_HORIZON_RGB = np.array([205.0, 218.0, 235.0])
SKY_ZENITH_RGB = np.array([80.0, 130.0, 205.0])
#: Direction toward the sun (world), for shading box faces.
SUN_WORLD = np.array([0.45, 0.3, 0.84]) / np.linalg.norm([0.45, 0.3, 0.84])

#: Objects whose lowest point is higher than this (m) cast no contact shadow; how dark it is.
SHADOW_MAX_HEIGHT_M = 0.5
SHADOW_DARKNESS = 0.45

GROUND_BASE_RGB = {
    'grass': (78, 128, 52),
    'forest': (44, 82, 38),
    'desert': (206, 176, 128),
    'floor': (150, 150, 146),
}


@dataclass(frozen=True)
class _Object:
    """A drawable object: name, parts and their surface samples (object frame)."""

    name: str
    parts: tuple[Part, ...]
    #: (P, S, 3) sample points of every part (parts padded to the same count by repetition).
    samples: Array


def _object(name: str, cls: str, height_m: float, width_m: float) -> _Object:
    parts = class_parts(cls, height_m, width_m)
    pts = [p.sample_points() for p in parts]
    count = max(len(p) for p in pts)
    padded = np.stack([np.concatenate([p, np.repeat(p[-1:], count - len(p), axis=0)]) for p in pts])
    return _Object(name, parts, padded)


def _periodic_noise(rng: np.random.Generator, cells: int, size: int) -> NDArray[np.float32]:
    """Smooth value noise in [−1, 1] of ``size``² px that tiles seamlessly (``cells`` lattice cells)."""
    grid = rng.uniform(-1.0, 1.0, size=(cells, cells)).astype(np.float32)
    pad = np.pad(grid, 2, mode='wrap')
    scale = size / cells
    big = cv2.resize(pad, (int(round((cells + 4) * scale)),) * 2, interpolation=cv2.INTER_CUBIC)
    off = int(round(2 * scale))
    return big[off:off + size, off:off + size]


def ground_texture(kind: str, seed: int = 0) -> NDArray[np.uint8]:
    """A seamless RGB ground texture (TEXTURE_PX² px) of the given palette."""
    if kind not in GROUND_BASE_RGB:
        msg = f'unknown ground {kind!r}; expected one of {sorted(GROUND_BASE_RGB)}'
        raise SimError(msg)
    rng = np.random.default_rng(seed)
    n = TEXTURE_PX
    base = np.array(GROUND_BASE_RGB[kind], np.float32)
    light = (0.16 * _periodic_noise(rng, 8, n) + 0.12 * _periodic_noise(rng, 32, n)
             + 0.08 * _periodic_noise(rng, 128, n) + 0.06 * rng.uniform(-1, 1, (n, n)).astype(np.float32))
    ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing='ij')
    cell = int(round(1.0 / TEXEL_M))  # 1 m
    checker = (((ii // cell) + (jj // cell)) % 2).astype(np.float32)
    if kind == 'floor':
        grout = ((ii % cell) < 2) | ((jj % cell) < 2)
        light = 0.3 * light + 0.08 * checker - 0.35 * grout
    elif kind == 'desert':
        ripples = np.sin(2 * np.pi * (ii + 0.3 * jj + 40 * _periodic_noise(rng, 4, n)) / 24.0).astype(np.float32)
        light = 0.6 * light + 0.06 * ripples + 0.04 * checker
    elif kind == 'forest':
        blotch = np.clip(2.5 * _periodic_noise(rng, 16, n), -1.0, 0.0)
        light = light + 0.35 * blotch + 0.04 * checker
    else:
        light = light + 0.06 * checker
    rgb = base[None, None, :] * (1.0 + light[..., None])
    return np.clip(rgb, 0, 255).astype(np.uint8)


def disk_kernel(diameter_px: float) -> NDArray[np.float32]:
    """Normalised disk (pillbox) kernel of the given diameter with antialiased edge."""
    r = max(0.5, 0.5 * diameter_px)
    k = int(math.ceil(r))
    yy, xx = np.mgrid[-k:k + 1, -k:k + 1]
    w = np.clip(r + 0.5 - np.hypot(xx, yy), 0.0, 1.0).astype(np.float32)
    return w / w.sum()


#: Blur layers: edges of |circle of confusion| in px at full resolution, and each layer's diameter.
COC_EDGES_PX = (SHARP_COC_PX, 3.0, 6.0, 12.0, 24.0, 48.0, math.inf)
COC_LAYER_PX = (2.1, 4.2, 8.5, 17.0, 34.0, MAX_COC_PX)
#: Table of blur layer against log-depth: range of ln(depth / m) (256 entries, 6 % apart).
LUT_LOG_DEPTH = (math.log(NEAR_PLANE_M), math.log(1e5))


class Renderer:
    """Draws the cine and perception cameras' images of the scene."""

    def __init__(self, plan: Plan, seed: int = 0, scale: float = 1.0) -> None:
        if not 0.1 <= scale <= 1.0:
            msg = f'render scale {scale!r} must be in [0.1, 1]'
            raise SimError(msg)
        self.plan = plan
        #: Internal resolution factor: images are drawn at ``scale`` and resized to full size.
        self.scale = scale
        self.texture = ground_texture(plan.scene.ground, seed)
        self._mips = [self.texture]
        while self._mips[-1].shape[0] > 8:
            t = self._mips[-1]
            self._mips.append(cv2.resize(t, (t.shape[1] // 2, t.shape[0] // 2), interpolation=cv2.INTER_AREA))
        self._haze_cache: dict[tuple[int, int], NDArray[np.uint8]] = {}
        self.exposure = float(plan.scene.exposure)
        self._rng = np.random.default_rng(seed + 1)
        self._targets = {t.name: _object(t.name, t.cls, t.height_m, t.width_m) for t in plan.targets}
        self._obstacles = []
        for ob in plan.obstacles:
            obj = _object(ob.name, ob.cls, ob.height_m, 2.0 * ob.radius_m)
            centre = np.asarray(ob.position_world, float) + np.array([0.0, 0.0, 0.5 * ob.height_m])
            self._obstacles.append((obj, centre))

    # -- public ---------------------------------------------------------------------------

    def render_cine(self, vehicle: VehicleState, targets: tuple[TargetState, ...]) -> CameraFrame:
        """The cine camera's thin-lens image (defocused) and aligned true depth."""
        cam = self.plan.camera
        W, H = cam.image_width_px, cam.image_height_px
        K = optics.calibration_matrix(cam, vehicle.focal_length_m)
        rgb, depth = self._draw(vehicle, targets, K, W, H)
        coc_per_m = optics.pixels_per_metre(cam)[0] * self.scale
        rgb = self._defocus(rgb, depth, vehicle, coc_per_m)
        rgb, depth = self._finish(rgb, depth, W, H)
        return CameraFrame(vehicle.t_s, 'cine', rgb, depth, K, vehicle.R_wc.copy(), vehicle.p_world.copy())

    def render_perception(self, vehicle: VehicleState, targets: tuple[TargetState, ...]) -> CameraFrame:
        """The RGB-D perception camera: sharp pinhole image, depth with Gaussian noise, 0 out of range."""
        dc = self.plan.depth_camera
        K = optics.pinhole_matrix(dc.image_width_px, dc.image_height_px, dc.horizontal_fov_rad)
        rgb, depth = self._draw(vehicle, targets, K, dc.image_width_px, dc.image_height_px)
        rgb, depth = self._finish(rgb, depth, dc.image_width_px, dc.image_height_px)
        valid = (depth >= dc.depth_min_m) & (depth <= dc.depth_max_m)
        noise = self._rng.standard_normal(depth.shape, dtype=np.float32) * np.float32(dc.depth_noise_m)
        noisy = np.where(valid, np.maximum(depth + noise, np.float32(1e-3)), np.float32(0.0)).astype(np.float32)
        return CameraFrame(vehicle.t_s, 'perception', rgb, noisy, K, vehicle.R_wc.copy(), vehicle.p_world.copy())

    # -- drawing --------------------------------------------------------------------------

    def _draw(self, vehicle: VehicleState, targets: tuple[TargetState, ...], K_full: Array, W_full: int,
              H_full: int) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        """Sharp RGB and depth at the internal resolution."""
        s = self.scale
        W, H = max(1, int(round(W_full * s))), max(1, int(round(H_full * s)))
        K = K_full.copy()
        K[:2, :] *= s
        c = vehicle.p_world
        R_ow = optics.BODY_TO_OPTICAL @ vehicle.R_wc.T  # world → optical
        rgb, depth = self._background(K, R_ow, c, W, H)
        objects = self._visible_objects(targets, c, R_ow)
        if c[2] > 0.0:
            for _, pts_world, _ in objects:
                self._draw_shadow(rgb, pts_world, K, R_ow, c)
        for parts, pts_world, R_wo in objects:
            self._draw_object(rgb, depth, parts, pts_world, R_wo, K, R_ow, c)
        return rgb, depth

    @staticmethod
    def _draw_shadow(rgb: NDArray[np.uint8], pts_world: Array, K: Array, R_ow: Array, c: Array) -> None:
        """A soft contact shadow on the ground under an object standing on it (not under flying ones)."""
        flat = pts_world.reshape(-1, 3)
        if flat[:, 2].min() > SHADOW_MAX_HEIGHT_M:
            return
        centre = flat.mean(axis=0)
        spread = flat[:, :2] - centre[:2]
        radius = max(0.2, float(np.linalg.norm(spread, axis=1).max()))
        ang = np.linspace(0.0, 2.0 * np.pi, 20, endpoint=False)
        # Stretched away from the sun, as a low sun would cast it.
        sun_xy = SUN_WORLD[:2] / max(1e-9, float(np.linalg.norm(SUN_WORLD[:2])))
        ring = np.stack([np.cos(ang), np.sin(ang)], axis=1) * radius
        ring -= sun_xy * radius * 0.4
        ground = np.column_stack([centre[0] + ring[:, 0], centre[1] + ring[:, 1], np.zeros(len(ang))])
        q = (ground - c) @ R_ow.T
        if q[:, 2].min() < NEAR_PLANE_M:
            return
        uv = q[:, :2] / q[:, 2:3] * np.array([K[0, 0], K[1, 1]]) + K[:2, 2]
        H, W = rgb.shape[:2]
        sigma = max(1.0, 0.15 * float(uv[:, 1].max() - uv[:, 1].min()))
        pad = int(3.0 * sigma) + 2  # room for the soft edge to fade out inside the region
        u0, v0 = max(0, int(uv[:, 0].min()) - pad), max(0, int(uv[:, 1].min()) - pad)
        u1, v1 = min(W, int(uv[:, 0].max()) + pad + 1), min(H, int(uv[:, 1].max()) + pad + 1)
        if u1 <= u0 or v1 <= v0:
            return
        mask = np.zeros((v1 - v0, u1 - u0), np.float32)
        poly = np.round((uv - [u0, v0]) * 16.0).astype(np.int32)
        cv2.fillConvexPoly(mask, cv2.convexHull(poly), 1.0, lineType=cv2.LINE_AA, shift=4)
        mask = cv2.GaussianBlur(mask, (0, 0), sigma)
        roi = rgb[v0:v1, u0:u1]
        shade = 1.0 - SHADOW_DARKNESS * mask[..., None]
        roi[:] = (roi.astype(np.float32) * shade).astype(np.uint8)

    def _background(self, K: Array, R_ow: Array, c: Array, W: int, H: int
                    ) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        """Sky with a horizon and the textured, hazy ground plane z = 0; depth 0 in the sky."""
        R_wo = R_ow.T
        Kinv = np.linalg.inv(K)
        # World z of the ray through pixel (u, v) (optical z = 1): linear in u and v.
        row = R_wo[2] @ Kinv
        # Pixel centres sit at integer coordinates, as in OpenCV's drawing and in optics.project.
        u = np.arange(W, dtype=np.float32)
        v = np.arange(H, dtype=np.float32)
        height = float(c[2])
        # Without camera roll (always so for the gimbal's yaw/pitch) the ray's z depends on the
        # row only, and so do the ground's depth, its mip level and its haze.
        no_roll = abs(float(row[0])) < 1e-12
        if no_roll:
            dz = (row[1] * v.astype(np.float64) + row[2])[:, None]
        else:
            dz = np.float32(row[0]) * u[None, :] + (np.float32(row[1]) * v + np.float32(row[2]))[:, None]
        # Ground depth -h/dz where the ray goes down; the sky keeps 0.
        if height > 0.0:
            depth = np.where(dz < 0.0, -height / np.minimum(dz, -1e-12), 0.0).astype(np.float32)
        else:
            depth = np.zeros(dz.shape, np.float32)
        rays = R_wo @ Kinv @ np.stack([np.full(H, K[0, 2]), v, np.ones(H)])
        elev = np.clip(rays[2] / np.linalg.norm(rays, axis=0), 0.0, 1.0) ** 0.6
        sky_rows = SKY_HORIZON_RGB[None, :] * (1 - elev[:, None]) + SKY_ZENITH_RGB[None, :] * elev[:, None]
        rgb = cv2.resize(sky_rows[:, None, :].astype(np.uint8), (W, H), interpolation=cv2.INTER_NEAREST)
        depth_rows = depth
        if no_roll:
            depth = np.repeat(depth, W, axis=1)
        ground = (depth > 0.0).view(np.uint8)
        if not depth_rows.any():
            return rgb, depth
        # Ground texture through the plane's homography: pixel → (x, y) on z = 0 → texel.
        P = K @ np.hstack([R_ow, (-R_ow @ c)[:, None]])
        H_img_to_tex = np.diag([1.0 / TEXEL_M, 1.0 / TEXEL_M, 1.0]) @ np.linalg.inv(P[:, [0, 1, 3]])
        gnd = np.empty_like(rgb)
        # Mip-mapping: where a pixel covers 2^L texels, sample the texture halved L times
        # (no aliasing far away, and small textures are fast to sample).
        texel_depth_m = K[0, 0] * TEXEL_M
        top = len(self._mips) - 1
        # A pixel's footprint is depth/f across and depth/(f sin θ) along the view at grazing angle θ:
        # take their geometric mean (θ of each row's central ray).
        sin_graze = np.maximum(np.abs(rays[2]) / np.linalg.norm(rays, axis=0), 1e-3)[:, None]
        footprint = np.maximum(depth_rows, 1e-9) / (texel_depth_m * np.sqrt(sin_graze))
        level = np.clip(np.floor(np.log2(footprint) + 0.5), 0, top).astype(np.uint8)
        row_lo, row_hi = level.min(axis=1), level.max(axis=1)
        if no_roll:
            row_lo = np.where(depth_rows[:, 0] > 0.0, row_lo, 255)  # sky rows belong to no band
            row_hi = row_lo
        for lv in range(top + 1):
            rows = np.flatnonzero((row_lo <= lv) & (row_hi >= lv))
            if rows.size == 0:
                continue
            r0, r1 = int(rows[0]), int(rows[-1]) + 1
            shift = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, r0], [0.0, 0.0, 1.0]])
            Hm = np.diag([0.5 ** lv, 0.5 ** lv, 1.0]) @ H_img_to_tex @ shift
            part = cv2.warpPerspective(self._mips[lv], Hm, (W, r1 - r0),
                                       flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_WRAP)
            if np.all(row_lo[r0:r1] == row_hi[r0:r1]) and np.all(row_lo[r0:r1] == lv):
                gnd[r0:r1] = part  # the whole band is this level (always so without camera roll)
            else:
                cv2.copyTo(part, (level[r0:r1] == lv).view(np.uint8), gnd[r0:r1])
        haze = cv2.exp(depth_rows * np.float32(-1.0 / HAZE_DISTANCE_M))
        if no_roll:
            haze = np.repeat(haze, W, axis=1)
        gnd = cv2.blendLinear(gnd, self._haze_image(W, H), haze, np.float32(1.0) - haze)
        cv2.copyTo(gnd, ground, rgb)
        return rgb, depth

    def _haze_image(self, W: int, H: int) -> NDArray[np.uint8]:
        key = (W, H)
        if key not in self._haze_cache:
            self._haze_cache[key] = np.full((H, W, 3), SKY_HORIZON_RGB.astype(np.uint8), np.uint8)
        return self._haze_cache[key]

    def _visible_objects(self, targets: tuple[TargetState, ...], c: Array, R_ow: Array):
        """(parts, part samples in world (P, S, 3), R_wo of the object) far to near."""
        items = []
        for tgt in targets:
            obj = self._targets.get(tgt.name)
            if obj is None:
                continue
            items.append((obj, tgt.p_world, tgt.R_wt))
        for obj, centre in self._obstacles:
            items.append((obj, centre, np.eye(3)))
        out = []
        for obj, p, R in items:
            z = float((R_ow @ (np.asarray(p) - c))[2])
            pts = obj.samples @ np.asarray(R).T + np.asarray(p)
            out.append((z, obj.parts, pts, np.asarray(R)))
        out.sort(key=lambda item: -item[0])
        return [(parts, pts, R) for _, parts, pts, R in out]

    def _draw_object(self, rgb, depth, parts, pts_world, R_wo_obj, K, R_ow, c) -> None:
        q = (pts_world - c) @ R_ow.T  # (P, S, 3) optical
        z = q[..., 2]
        centres = q.mean(axis=1)
        order = np.argsort(-centres[:, 2])
        H, W = depth.shape
        for i in order:
            if z[i].min() < NEAR_PLANE_M:
                continue
            uv = (q[i, :, :2] / z[i, :, None]) * np.array([K[0, 0], K[1, 1]]) + K[:2, 2]
            if uv[:, 0].max() < 0 or uv[:, 1].max() < 0 or uv[:, 0].min() >= W or uv[:, 1].min() >= H:
                continue
            fixed = np.round(np.clip(uv, -1e5, 1e5) * 16.0).astype(np.int32)
            hull = cv2.convexHull(fixed)
            part = parts[i]
            # The part's front surface as its nearest sample: a constant depth per part.
            cv2.fillConvexPoly(depth, hull, float(z[i].min()), lineType=cv2.LINE_8, shift=4)
            base = np.array(part.color_rgb, np.float64)
            normals = part.face_normals()
            if normals is None:
                cv2.fillConvexPoly(rgb, hull, (base * 0.92).tolist(), lineType=cv2.LINE_AA, shift=4)
                continue
            cv2.fillConvexPoly(rgb, hull, (base * 0.6).tolist(), lineType=cv2.LINE_AA, shift=4)
            self._draw_box_faces(rgb, fixed, normals @ R_wo_obj.T, pts_world[i], c, base)

    @staticmethod
    def _draw_box_faces(rgb, fixed: NDArray[np.int32], normals_world: Array, pts_world: Array, c: Array,
                        base: Array) -> None:
        """Each visible face of a box, lit by the sun."""
        # Corner index bits: (sx, sy, sz) with sx the most significant (see Part.sample_points).
        faces = ((4, 5, 7, 6), (0, 1, 3, 2), (2, 3, 7, 6), (0, 1, 5, 4), (1, 3, 7, 5), (0, 2, 6, 4))
        for face, n in zip(faces, normals_world, strict=True):
            face_centre = pts_world[list(face)].mean(axis=0)
            if float(n @ (face_centre - c)) >= 0.0:
                continue  # facing away
            light = 0.6 + 0.4 * max(0.0, float(n @ SUN_WORLD))
            poly = fixed[list(face)]
            cv2.fillConvexPoly(rgb, cv2.convexHull(poly), (base * light).tolist(), lineType=cv2.LINE_AA, shift=4)

    # -- lens -----------------------------------------------------------------------------

    def _defocus(self, rgb: NDArray[np.uint8], depth: NDArray[np.float32], vehicle: VehicleState,
                 coc_px_per_m: float) -> NDArray[np.uint8]:
        """Thin-lens defocus: per-pixel circle of confusion, layered disk blur composited back to front."""
        layer = self._blur_layers(depth, vehicle, coc_px_per_m)
        blurred = layer != 0
        rows, cols = np.flatnonzero(blurred.any(axis=1)), np.flatnonzero(blurred.any(axis=0))
        if rows.size == 0:
            return rgb
        # Work only on the region that blurs, grown by the largest blur radius present.
        H, W = depth.shape
        biggest = COC_LAYER_PX[int(np.abs(layer[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]).max()) - 1] * self.scale
        margin = int(math.ceil(biggest / 2.0)) + 4
        v0, v1 = max(0, rows[0] - margin) // 2 * 2, min(H, rows[-1] + 1 + margin)
        u0, u1 = max(0, cols[0] - margin) // 2 * 2, min(W, cols[-1] + 1 + margin)
        if (v0, v1, u0, u1) == (0, H, 0, W):
            return self._defocus_region(rgb, layer)
        out = rgb.copy()
        out[v0:v1, u0:u1] = self._defocus_region(rgb[v0:v1, u0:u1], layer[v0:v1, u0:u1])
        return out

    def _defocus_region(self, rgb: NDArray[np.uint8], layer: NDArray[np.int8]) -> NDArray[np.uint8]:
        """Layered blur of one image region given each pixel's blur layer."""
        H, W = layer.shape
        work = 2 if min(H, W) >= 200 else 1  # the blurred layers are processed at half resolution
        Wh, Hh = max(1, W // work), max(1, H // work)
        small = cv2.resize(rgb, (Wh, Hh), interpolation=cv2.INTER_AREA).astype(np.float32)
        layer_small = cv2.resize(layer, (Wh, Hh), interpolation=cv2.INTER_NEAREST)
        # Holes that nearer layers cut into the background are filled with a coarse blur of the
        # background alone, so that a sharp object does not bleed its colour into them.
        coarse = self._background_fill(small, (layer_small > 0).astype(np.float32))
        counts = np.bincount((layer_small.ravel().astype(np.int16) + 8), minlength=17)
        present = {int(k) - 8 for k in np.flatnonzero(counts)}
        behind = coarse
        for k in range(len(COC_LAYER_PX), 0, -1):  # far layers first
            if k in present:
                cb, mb = self._blur_layer(small, layer_small == k, COC_LAYER_PX[k - 1] * self.scale / work)
                behind = behind * (1.0 - mb[..., None]) + cb
        front_c = np.zeros_like(small)
        front_a = np.zeros((Hh, Wh), np.float32)
        for k in range(1, len(COC_LAYER_PX) + 1):  # layers just in front of the focus first, the nearest last
            if -k in present:
                cb, mb = self._blur_layer(small, layer_small == -k, COC_LAYER_PX[k - 1] * self.scale / work)
                front_c = front_c * (1.0 - mb[..., None]) + cb
                front_a = front_a * (1.0 - mb) + mb
        out = cv2.resize(cv2.convertScaleAbs(behind), (W, H), interpolation=cv2.INTER_LINEAR)
        cv2.copyTo(rgb, (layer == 0).view(np.uint8), out)
        if min(present) < 0 and front_a.max() > 1e-3:
            # Composite the blurred foreground only where it reaches (usually a small region).
            vs, us = np.nonzero(front_a > 1e-3)
            v0, v1 = max(0, vs.min() - 1), min(Hh, vs.max() + 2)
            u0, u1 = max(0, us.min() - 1), min(Wh, us.max() + 2)
            a_roi = front_a[v0:v1, u0:u1]
            colour = front_c[v0:v1, u0:u1] / np.maximum(a_roi, np.float32(1e-6))[..., None]
            V0, V1, U0, U1 = v0 * work, min(H, v1 * work), u0 * work, min(W, u1 * work)
            size = (U1 - U0, V1 - V0)
            fa = cv2.resize(a_roi, size, interpolation=cv2.INTER_LINEAR)
            fc = cv2.resize(cv2.convertScaleAbs(colour), size, interpolation=cv2.INTER_LINEAR)
            out[V0:V1, U0:U1] = cv2.blendLinear(out[V0:V1, U0:U1], fc, np.float32(1.0) - fa, fa)
        return out

    @staticmethod
    def _background_fill(small: NDArray[np.float32], behind: NDArray[np.float32]) -> NDArray[np.float32]:
        """Normalised coarse blur (1/8 resolution) of the pixels behind the focus; the whole image if none."""
        Hh, Wh = behind.shape
        size = (max(1, Wh // 8), max(1, Hh // 8))
        colour = cv2.resize(small * behind[..., None], size, interpolation=cv2.INTER_AREA)
        weight = cv2.resize(behind, size, interpolation=cv2.INTER_AREA)
        whole = cv2.resize(small, size, interpolation=cv2.INTER_AREA)
        # Grow the background into cells it does not reach (a few blur passes of colour and weight).
        for _ in range(3):
            colour = cv2.blur(colour, (5, 5)) if weight.min() < 0.5 else colour
            weight = cv2.blur(weight, (5, 5)) if weight.min() < 0.5 else weight
        fill = np.where(weight[..., None] > 1e-3, colour / np.maximum(weight, 1e-6)[..., None], whole)
        return cv2.resize(fill.astype(np.float32), (Wh, Hh), interpolation=cv2.INTER_LINEAR)

    def _blur_layers(self, depth: NDArray[np.float32], vehicle: VehicleState, coc_px_per_m: float
                     ) -> NDArray[np.int8]:
        """Blur layer of each pixel: 0 sharp, k > 0 behind the focus, −k in front (|coc| in layer k's range)."""
        f, F, A = vehicle.focal_length_m, vehicle.focus_distance_m, vehicle.aperture_fnum
        # The circle of confusion depends on depth only: tabulate it over log-depth once per frame,
        # 255 entries from LUT_LOG_DEPTH[0] to [1] and a last one for the sky (depth 0, at infinity).
        lo, hi = LUT_LOG_DEPTH
        d = np.append(np.exp(np.linspace(lo, hi, 255)), 1e9)
        coc = optics.blur_diameter_m(f, F, A, d) * coc_px_per_m
        edges = np.asarray(COC_EDGES_PX) * self.scale
        k = np.searchsorted(edges, coc, side='right')
        lut = np.where(d < F, -k, k).astype(np.int8)
        if not lut.any():
            return np.zeros(depth.shape, np.int8)
        scale = 254.0 / (hi - lo)
        # ln 0 = −inf saturates to 255 through the absolute value, so the sky takes the last entry;
        # nothing is nearer than the near plane, so the argument is never below entry 0.
        idx = cv2.convertScaleAbs(cv2.log(depth), alpha=scale, beta=-lo * scale + 0.5)
        return cv2.LUT(idx, lut.view(np.uint8)).view(np.int8)

    @staticmethod
    def _blur_layer(img: NDArray[np.float32], where: NDArray[np.bool_], diameter_px: float
                    ) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """Premultiplied colour and coverage of one layer, blurred by a disk of ``diameter_px``."""
        mask = where.astype(np.float32)
        rgba = np.dstack([img * mask[..., None], mask])
        H, W = mask.shape
        down = 1
        while diameter_px / down > 12.0 and min(H, W) // (2 * down) >= 8:
            down *= 2
        if down > 1:
            rgba = cv2.resize(rgba, (W // down, H // down), interpolation=cv2.INTER_AREA)
        out = cv2.filter2D(rgba, -1, disk_kernel(diameter_px / down), borderType=cv2.BORDER_REPLICATE)
        if down > 1:
            out = cv2.resize(out, (W, H), interpolation=cv2.INTER_LINEAR)
        return out[..., :3], out[..., 3]

    # -- output ---------------------------------------------------------------------------

    def _finish(self, rgb: NDArray[np.uint8], depth: NDArray[np.float32], W: int, H: int
                ) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        """Exposure, 8-bit conversion and resize to the camera's resolution."""
        out = cv2.convertScaleAbs(rgb, alpha=self.exposure)
        if out.shape[1] != W or out.shape[0] != H:
            out = cv2.resize(out, (W, H), interpolation=cv2.INTER_LINEAR)
            depth = cv2.resize(depth, (W, H), interpolation=cv2.INTER_NEAREST)
        return out, depth


__all__ = ['COC_EDGES_PX', 'COC_LAYER_PX', 'Renderer', 'disk_kernel', 'ground_texture']
