"""Measurement of a target's centre from a detection and the aligned depth (paper §VI-A).

ρ is the median over the box's rows of each row's minimum valid depth (paper eq. depth);
the target pixel is chosen from the box and the target's size; p = ρ K⁻¹ [u v 1]ᵀ with the K
of the camera that took the frame (paper eq. im_calc), moved to the world with the frame's
pose (eq. im_calc1).  ρ is the depth of the *visible surface*; the plan tracks the centre of
the target's box, so the point is pushed further along the viewing ray by the distance from
the surface to the centre of an ellipsoid standing for the target's body (a person's torso,
a plane's fuselage), seen along that ray with the target's current orientation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from runtime.frame import CameraFrame, Detection
from runtime.optics import BODY_TO_OPTICAL, back_project
from runtime.state import yaw_rotation
from shotlang.plan import TargetSpec

Array = NDArray[np.float64]

#: Semi-axes of the ellipsoid that makes most of each class's nearest surface along the
#: target's (x forward, y left, z up) axes, as (fractions of its width W, fractions of its
#: height H): a person's torso is thin front to back; a plane's fuselage is W long (W is a
#: plane's or car's length) and 0.6 H thick.
BODY_SEMI_AXES: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    'person': ((0.14, 0.32, 0.0), (0.0, 0.0, 0.5)),
    'plane': ((0.5, 0.0, 0.0), (0.0, 0.3, 0.3)),
    'car': ((0.5, 0.2, 0.0), (0.0, 0.0, 0.5)),
    'cactus': ((0.18, 0.18, 0.0), (0.0, 0.0, 0.5)),
    'bottle': ((0.5, 0.5, 0.0), (0.0, 0.0, 0.5)),
}

#: A box edge closer than this to the image border (px) is taken as cut by the border.
BORDER_MARGIN_PX = 2.0


@dataclass(frozen=True)
class DepthSettings:
    """Valid depth range and the noise model of a measured centre."""

    #: Depth readings outside [min, max] (m) are invalid, as are 0 and NaN.
    depth_min_m: float = 0.3
    depth_max_m: float = 60.0
    #: Standard deviation of the chosen pixel (px) plus a fraction of the box's width or height
    #: along that axis (blur and box jitter).
    pixel_std_px: float = 2.0
    pixel_std_box_fraction: float = 0.05
    #: Standard deviation of ρ (m) plus a part growing with ρ (m per m).
    depth_std_m: float = 0.05
    depth_std_per_m: float = 0.01
    #: Smallest number of rows with a valid depth for ρ to be trusted.
    min_valid_rows: int = 3


@dataclass(frozen=True)
class Measurement:
    """A target centre measured in one frame (world ENU, m) with its covariance (m²)."""

    detection: Detection
    u_px: float
    v_px: float
    #: ρ: optical depth of the visible surface (m).
    depth_m: float
    p_world: Array
    covariance_world: Array


def box_depth_m(depth_image_m: NDArray[np.floating], det: Detection, depth_min_m: float,
                depth_max_m: float, min_valid_rows: int = 3) -> float | None:
    """ρ of paper eq. (depth): median over the box's rows of the row minimum valid depth (m).

    Invalid readings (0, NaN, outside [depth_min_m, depth_max_m]) are ignored; None when fewer
    than ``min_valid_rows`` rows hold a valid reading.
    """
    h, w = depth_image_m.shape[:2]
    r0, r1 = max(0, int(math.floor(det.v_min_px))), min(h, int(math.ceil(det.v_max_px)))
    c0, c1 = max(0, int(math.floor(det.u_min_px))), min(w, int(math.ceil(det.u_max_px)))
    if r1 <= r0 or c1 <= c0:
        return None
    patch = np.asarray(depth_image_m[r0:r1, c0:c1], dtype=np.float64)
    with np.errstate(invalid='ignore'):
        valid = np.isfinite(patch) & (patch >= depth_min_m) & (patch <= depth_max_m) & (patch > 0.0)
    row_min = np.where(valid, patch, np.inf).min(axis=1)
    row_min = row_min[np.isfinite(row_min)]
    if row_min.size < max(1, min_valid_rows):
        return None
    return float(np.median(row_min))


def _axis_centre(lo: float, hi: float, limit: float, expected_px: float) -> float:
    """Centre of a box along one axis, rebuilt from the visible edge when the other is cut."""
    cut_lo, cut_hi = lo <= BORDER_MARGIN_PX, hi >= limit - BORDER_MARGIN_PX
    if cut_lo and not cut_hi and hi - lo < expected_px:
        return hi - 0.5 * expected_px
    if cut_hi and not cut_lo and hi - lo < expected_px:
        return lo + 0.5 * expected_px
    return 0.5 * (lo + hi)


def target_pixel(det: Detection, spec: TargetSpec, K: Array, depth_m: float,
                 image_width_px: int, image_height_px: int) -> tuple[float, float]:
    """Pixel (u, v) of the target's centre: the box centre, or, when the image border cuts the
    box, the visible edge moved inward by half the size the target should have at ``depth_m``."""
    expected_w_px = K[0, 0] * spec.width_m / depth_m
    expected_h_px = K[1, 1] * spec.height_m / depth_m
    u = _axis_centre(det.u_min_px, det.u_max_px, image_width_px, expected_w_px)
    v = _axis_centre(det.v_min_px, det.v_max_px, image_height_px, expected_h_px)
    return u, v


def body_semi_axes_m(spec: TargetSpec) -> Array:
    """Semi-axes (m) of the target's body ellipsoid along its x, y, z (see BODY_SEMI_AXES)."""
    if spec.cls not in BODY_SEMI_AXES:
        return np.full(3, 0.5 * min(spec.width_m, spec.height_m))
    of_w, of_h = BODY_SEMI_AXES[spec.cls]
    return np.asarray(of_w) * spec.width_m + np.asarray(of_h) * spec.height_m


def centre_offset_m(spec: TargetSpec, ray_world: Array | None = None, R_wt: Array | None = None) -> float:
    """Distance (m) from the visible surface to the target's centre along the viewing ray.

    The body ellipsoid's radius along the ray; without a ray or orientation, the mean of its
    two horizontal semi-axes.
    """
    a = body_semi_axes_m(spec)
    if ray_world is None or R_wt is None:
        return float(0.5 * (a[0] + a[1]))
    d = np.asarray(R_wt, dtype=float).T @ (np.asarray(ray_world, dtype=float) / np.linalg.norm(ray_world))
    return float(1.0 / np.sqrt(np.sum((d / a) ** 2)))


def measure(frame: CameraFrame, det: Detection, spec: TargetSpec,
            settings: DepthSettings = DepthSettings(), R_wt: Array | None = None) -> Measurement | None:
    """The world position of ``spec``'s centre seen as ``det`` in ``frame``; None without valid depth.

    ``R_wt`` is the target's current orientation estimate (for the surface-to-centre offset).
    """
    if frame.depth_m is None:
        return None
    rho = box_depth_m(frame.depth_m, det, settings.depth_min_m, settings.depth_max_m, settings.min_valid_rows)
    if rho is None:
        return None
    h, w = frame.rgb.shape[:2]
    K = np.asarray(frame.K, dtype=float)
    u, v = target_pixel(det, spec, K, rho, w, h)
    surface = np.asarray(back_project(u, v, rho, K, frame.p_world, frame.R_wc), dtype=float)
    ray = surface - np.asarray(frame.p_world, dtype=float)
    ray /= np.linalg.norm(ray)
    offset = centre_offset_m(spec, ray, R_wt if R_wt is not None else yaw_rotation(spec.heading_rad))
    p_world = surface + offset * ray
    # Noise in the optical frame (x right, y down, z forward), then rotated to the world.
    sigma_u = settings.pixel_std_px + settings.pixel_std_box_fraction * (det.u_max_px - det.u_min_px)
    sigma_v = settings.pixel_std_px + settings.pixel_std_box_fraction * (det.v_max_px - det.v_min_px)
    rho_c = rho + offset
    sx, sy = rho_c * sigma_u / K[0, 0], rho_c * sigma_v / K[1, 1]
    sz = math.hypot(settings.depth_std_m + settings.depth_std_per_m * rho, 0.5 * offset)
    R_wo = np.asarray(frame.R_wc, dtype=float) @ BODY_TO_OPTICAL.T
    cov = R_wo @ np.diag([sx**2, sy**2, sz**2]) @ R_wo.T
    return Measurement(det, u, v, rho, p_world, cov)
