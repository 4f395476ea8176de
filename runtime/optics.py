"""Thin-lens optics: hyperfocal distance, depth-of-field limits, calibration K and projection.

Paper §IV-B and §V-A.  Every function works on Python floats, NumPy arrays (elementwise, or
batched points of shape (n, 3)) and CasADi SX/MX symbols, so the simulator, the perception
and the MPC share one implementation.  SI units throughout: focal length, focus distance
and circle of confusion in metres, aperture as an f-number, pixels u right / v down.

Frames: the camera body frame is FLU (x along the optical axis, y left, z up); the optical
frame is x right, y down, z forward, i.e. optical = (−y_body, −z_body, x_body).
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from shotlang.plan import CameraModel

#: Optical frame axes expressed in the camera body frame (rows): x_opt = −y_b, y_opt = −z_b, z_opt = x_b.
BODY_TO_OPTICAL = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


def _is_casadi(*values: Any) -> bool:
    return any(isinstance(v, ca.SX | ca.MX | ca.DM) for v in values)


def hyperfocal_m(focal_length_m: Any, aperture_fnum: Any, coc_m: Any) -> Any:
    """Hyperfocal distance H = f²/(A c) + f (m)."""
    return focal_length_m * focal_length_m / (aperture_fnum * coc_m) + focal_length_m


def near_limit_m(focal_length_m: Any, focus_distance_m: Any, aperture_fnum: Any, coc_m: Any) -> Any:
    """Near limit of the depth of field Dn = F(H − f)/(H + F − 2f) (m from the camera)."""
    f, F = focal_length_m, focus_distance_m
    H = hyperfocal_m(f, aperture_fnum, coc_m)
    return F * (H - f) / (H + F - 2.0 * f)


def inverse_far_limit_per_m(focal_length_m: Any, focus_distance_m: Any, aperture_fnum: Any, coc_m: Any) -> Any:
    """1/Df = (H − F)/(F(H − f)) (1/m): finite and smooth everywhere, ≤ 0 when F ≥ H (Df = ∞)."""
    f, F = focal_length_m, focus_distance_m
    H = hyperfocal_m(f, aperture_fnum, coc_m)
    return (H - F) / (F * (H - f))


def far_limit_m(focal_length_m: Any, focus_distance_m: Any, aperture_fnum: Any, coc_m: Any) -> Any:
    """Far limit Df = F(H − f)/(H − F) (m); infinite where F ≥ H (inf for floats/NumPy, CasADi inf too)."""
    f, F = focal_length_m, focus_distance_m
    H = hyperfocal_m(f, aperture_fnum, coc_m)
    if _is_casadi(f, F, aperture_fnum, coc_m):
        return ca.if_else(F < H, F * (H - f) / ca.fmax(H - F, 1e-300), ca.inf)
    if np.ndim(f) == 0 and np.ndim(F) == 0 and np.ndim(H) == 0:
        return math.inf if F >= H else F * (H - f) / (H - F)
    H_arr, F_arr, f_arr = np.broadcast_arrays(np.asarray(H, float), np.asarray(F, float), np.asarray(f, float))
    finite = F_arr < H_arr
    out = np.full(H_arr.shape, np.inf)
    out[finite] = F_arr[finite] * (H_arr[finite] - f_arr[finite]) / (H_arr[finite] - F_arr[finite])
    return out


def far_limit_smooth_m(focal_length_m: Any, focus_distance_m: Any, aperture_fnum: Any, coc_m: Any,
                       cap_m: float) -> Any:
    """A bounded, differentiable far limit for the optimiser (m), ≤ ``cap_m`` and ≈ Df when Df ≪ cap.

    It is 1 / smoothmax(1/Df, 1/cap): 1/Df is finite and smooth for every F (negative past the
    hyperfocal distance, where Df = ∞), so there is no division blow-up; the smooth maximum
    (sharpness 0.1/cap) keeps the denominator ≥ 1/cap.
    """
    g = inverse_far_limit_per_m(focal_length_m, focus_distance_m, aperture_fnum, coc_m)
    g_cap = 1.0 / cap_m
    eps = 0.1 * g_cap
    sqrt = ca.sqrt if _is_casadi(g) else np.sqrt
    g_smooth = 0.5 * (g + g_cap + sqrt((g - g_cap) ** 2 + eps * eps))
    return 1.0 / g_smooth


def blur_diameter_m(focal_length_m: Any, focus_distance_m: Any, aperture_fnum: Any, object_distance_m: Any) -> Any:
    """Circle-of-confusion diameter on the sensor (m) for an object at ``object_distance_m``.

    (f/A)·|D − F|/D · f/(F − f): the aperture diameter scaled by the defocus of the object.
    """
    f, F, A, D = focal_length_m, focus_distance_m, aperture_fnum, object_distance_m
    fabs = ca.fabs if _is_casadi(f, F, A, D) else np.abs
    return (f / A) * fabs(D - F) / D * f / (F - f)


def pixels_per_metre(camera: CameraModel) -> tuple[float, float]:
    """(βx, βy) = (W_px/W_sensor, H_px/H_sensor) in px/m of sensor."""
    return (camera.image_width_px / camera.sensor_width_m, camera.image_height_px / camera.sensor_height_m)


def calibration_matrix(camera: CameraModel, focal_length_m: Any) -> Any:
    """Calibration matrix K (3×3, px) of the cine camera at focal length f: diag(βx f, βy f, 1) + principal point."""
    bx, by = pixels_per_metre(camera)
    cu, cv = camera.principal_point_px
    if _is_casadi(focal_length_m):
        f = focal_length_m
        zero = 0.0 * f
        return ca.vertcat(
            ca.horzcat(bx * f, zero, cu + zero),
            ca.horzcat(zero, by * f, cv + zero),
            ca.horzcat(zero, zero, 1.0 + zero),
        )
    f = float(focal_length_m)
    return np.array([[bx * f, 0.0, cu], [0.0, by * f, cv], [0.0, 0.0, 1.0]])


def pinhole_matrix(width_px: int, height_px: int, horizontal_fov_rad: float) -> np.ndarray:
    """K of a fixed pinhole camera with square pixels and the principal point at the image centre."""
    fx = 0.5 * width_px / math.tan(0.5 * horizontal_fov_rad)
    return np.array([[fx, 0.0, 0.5 * width_px], [0.0, fx, 0.5 * height_px], [0.0, 0.0, 1.0]])


def _as_casadi(value: Any) -> Any:
    if isinstance(value, ca.SX | ca.MX | ca.DM):
        return value
    arr = np.asarray(value, dtype=float)
    return ca.DM(arr) if arr.ndim == 2 else ca.DM(arr.reshape(-1, 1))


def world_to_optical(p_world: Any, p_cam_world: Any, R_wc: Any) -> Any:
    """Point(s) in the optical frame (x right, y down, z forward, m) of a camera at ``p_cam_world``, ``R_wc``.

    NumPy: ``p_world`` of shape (3,) or (n, 3); CasADi: a 3×1 column.
    """
    if _is_casadi(p_world, p_cam_world, R_wc):
        p, c, R = (_as_casadi(v) for v in (p_world, p_cam_world, R_wc))
        body = ca.mtimes(R.T, p - c)
        return ca.vertcat(-body[1], -body[2], body[0])
    p = np.asarray(p_world, dtype=float)
    d = p - np.asarray(p_cam_world, dtype=float)
    # Row-vector form: body = d R (= (Rᵀ d)ᵀ), then optical = body @ BODY_TO_OPTICALᵀ.
    return d @ np.asarray(R_wc, dtype=float) @ BODY_TO_OPTICAL.T


def project(p_world: Any, p_cam_world: Any, R_wc: Any, K: Any) -> tuple[Any, Any, Any]:
    """Pixel (u, v) and depth (m, optical z) of world point(s) seen by a camera (paper eq. im_position_image)."""
    q = world_to_optical(p_world, p_cam_world, R_wc)
    if _is_casadi(q, K):
        Kc = K if isinstance(K, ca.SX | ca.MX | ca.DM) else ca.DM(np.asarray(K, dtype=float))
        x, y, z = q[0], q[1], q[2]
        u = Kc[0, 0] * x / z + Kc[0, 1] * y / z + Kc[0, 2]
        v = Kc[1, 1] * y / z + Kc[1, 2]
        return u, v, z
    Kn = np.asarray(K, dtype=float)
    x, y, z = (q[i] for i in range(3)) if q.ndim == 1 else (q[..., i] for i in range(3))
    u = Kn[0, 0] * x / z + Kn[0, 1] * y / z + Kn[0, 2]
    v = Kn[1, 1] * y / z + Kn[1, 2]
    return u, v, z


def back_project(u_px: Any, v_px: Any, depth_m: Any, K: Any, p_cam_world: Any, R_wc: Any) -> Any:
    """World point (m) at pixel (u, v) and optical depth ``depth_m``: the inverse of :func:`project`."""
    if _is_casadi(u_px, v_px, depth_m, K, p_cam_world, R_wc):
        Kc, c, R = (_as_casadi(v) for v in (K, p_cam_world, R_wc))
        y = (v_px - Kc[1, 2]) / Kc[1, 1]
        x = (u_px - Kc[0, 2] - Kc[0, 1] * y) / Kc[0, 0]
        body = ca.vertcat(depth_m, -x * depth_m, -y * depth_m)
        return c + ca.mtimes(R, body)
    Kn = np.asarray(K, dtype=float)
    u, v, z = np.asarray(u_px, float), np.asarray(v_px, float), np.asarray(depth_m, float)
    y = (v - Kn[1, 2]) / Kn[1, 1]
    x = (u - Kn[0, 2] - Kn[0, 1] * y) / Kn[0, 0]
    body = np.stack([z, -x * z, -y * z], axis=-1)
    return np.asarray(p_cam_world, float) + body @ np.asarray(R_wc, float).T


__all__ = [
    'BODY_TO_OPTICAL',
    'back_project',
    'blur_diameter_m',
    'calibration_matrix',
    'far_limit_m',
    'far_limit_smooth_m',
    'hyperfocal_m',
    'inverse_far_limit_per_m',
    'near_limit_m',
    'pinhole_matrix',
    'pixels_per_metre',
    'project',
    'world_to_optical',
]
