"""Measurement of a target's centre from a detection and the aligned depth (paper §VI-A).

ρ is the median over the box's rows of each row's minimum valid depth (paper eq. depth);
the target pixel is chosen from the box and the target's size; p = ρ K⁻¹ [u v 1]ᵀ with the K
of the camera that took the frame (paper eq. im_calc), moved to the world with the frame's
pose (eq. im_calc1).  ρ is the depth of the *nearest surface* and the box is the box of what
is visible, while the plan tracks the centre of the target's box: both are corrected with the
class's body model (:mod:`runtime.perception.body`) at the target's current orientation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.special import ndtri

from runtime.frame import CameraFrame, Detection
from runtime.optics import BODY_TO_OPTICAL, back_project
from runtime.perception.body import expected_view
from runtime.state import yaw_rotation
from shotlang.plan import TargetSpec

Array = NDArray[np.float64]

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
    #: Noise std (m) of the perception camera's depth readings, whose row minima are corrected
    #: for it (0: no correction); cine frames carry exact depth and are never corrected.
    depth_noise_m: float = 0.0
    #: Standard deviation of ρ (m) plus a part growing with ρ (m per m).
    depth_std_m: float = 0.05
    depth_std_per_m: float = 0.01
    #: Standard deviation of the body model's surface-to-centre offset, as a fraction of it.
    offset_std_fraction: float = 0.3
    #: Without valid depth (beyond the depth camera's range, no depth image), range the target
    #: by its apparent size instead, with this relative uncertainty of its size.
    range_from_size: bool = True
    size_std_fraction: float = 0.15
    #: Smallest number of rows with a valid depth for ρ to be trusted.
    min_valid_rows: int = 3


@dataclass(frozen=True)
class Measurement:
    """A target centre measured in one frame (world ENU, m) with its covariance (m²)."""

    detection: Detection
    u_px: float
    v_px: float
    #: ρ: optical depth of the visible surface (m); NaN when ranged by the target's size.
    depth_m: float
    p_world: Array
    covariance_world: Array


def box_depth_m(depth_image_m: NDArray[np.floating], det: Detection, depth_min_m: float,
                depth_max_m: float, min_valid_rows: int = 3, noise_std_m: float = 0.0) -> float | None:
    """ρ of paper eq. (depth): median over the box's rows of the row minimum valid depth (m).

    Invalid readings (0, NaN, outside [depth_min_m, depth_max_m]) are ignored; None when fewer
    than ``min_valid_rows`` rows hold a valid reading.  With depth noise of std ``noise_std_m``
    the minimum of a row of n readings of one surface lies about σ·Φ⁻¹((n − 0.375)/(n + 0.25))
    below it (Blom's approximation); each row minimum is raised by that, with n the readings
    within 3σ of the minimum.
    """
    h, w = depth_image_m.shape[:2]
    r0, r1 = max(0, int(math.floor(det.v_min_px))), min(h, int(math.ceil(det.v_max_px)))
    c0, c1 = max(0, int(math.floor(det.u_min_px))), min(w, int(math.ceil(det.u_max_px)))
    if r1 <= r0 or c1 <= c0:
        return None
    patch = np.asarray(depth_image_m[r0:r1, c0:c1], dtype=np.float64)
    with np.errstate(invalid='ignore'):
        valid = np.isfinite(patch) & (patch >= depth_min_m) & (patch <= depth_max_m) & (patch > 0.0)
    masked = np.where(valid, patch, np.inf)
    row_min = masked.min(axis=1)
    keep = np.isfinite(row_min)
    if int(keep.sum()) < max(1, min_valid_rows):
        return None
    row_min = row_min[keep]
    if noise_std_m > 0.0:
        n = (masked[keep] <= row_min[:, None] + 3.0 * noise_std_m).sum(axis=1)
        row_min = row_min + noise_std_m * np.maximum(ndtri((n - 0.375) / (n + 0.25)), 0.0)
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


def measure(frame: CameraFrame, det: Detection, spec: TargetSpec,
            settings: DepthSettings = DepthSettings(), R_wt: Array | None = None,
            yaw_std_rad: float = 0.0, iterations: int = 3) -> Measurement | None:
    """The world position of ``spec``'s centre seen as ``det`` in ``frame``; None without valid depth.

    ``R_wt`` is the target's current orientation estimate (the script's heading if None), and
    ``yaw_std_rad`` its heading uncertainty.  The centre starts as the box centre a little
    behind ρ and is refined ``iterations`` times with the body model: centre pixel = box centre
    + (expected centre − expected box centre), centre depth = ρ + (expected centre depth −
    expected ρ).  How much these corrections change when the heading is off by ±``yaw_std_rad``
    is added to the measurement's uncertainty (a plane's near wing moves metres as it turns).
    """
    noise = settings.depth_noise_m if frame.camera == 'perception' else 0.0
    rho = None if frame.depth_m is None else box_depth_m(
        frame.depth_m, det, settings.depth_min_m, settings.depth_max_m, settings.min_valid_rows, noise)
    R = yaw_rotation(spec.heading_rad) if R_wt is None else np.asarray(R_wt, dtype=float)
    if rho is None:
        return measure_from_size(frame, det, spec, settings, R) if settings.range_from_size else None
    h, w = frame.rgb.shape[:2]
    K = np.asarray(frame.K, dtype=float)
    u_box = 0.5 * (float(np.clip(det.u_min_px, 0, w)) + float(np.clip(det.u_max_px, 0, w)))
    v_box = 0.5 * (float(np.clip(det.v_min_px, 0, h)) + float(np.clip(det.v_max_px, 0, h)))
    u, v = target_pixel(det, spec, K, rho, w, h)
    z = rho + 0.25 * min(spec.width_m, spec.height_m)
    guess = np.asarray(back_project(u, v, z, K, frame.p_world, frame.R_wc), dtype=float)
    for _ in range(iterations):
        ev = expected_view(spec, guess, R, K, frame.p_world, frame.R_wc, w, h)
        if ev is None:
            break
        u, v = u_box + ev.centre_u_px - ev.box_u_px, v_box + ev.centre_v_px - ev.box_v_px
        z = rho + ev.centre_depth_m - ev.rho_m
        guess = np.asarray(back_project(u, v, z, K, frame.p_world, frame.R_wc), dtype=float)
    p_world = guess
    spread_u = spread_v = spread_z = 0.0
    if yaw_std_rad > 0.0 and iterations > 0:
        base = expected_view(spec, p_world, R, K, frame.p_world, frame.R_wc, w, h)
        for sign in (-1.0, 1.0):
            other = expected_view(spec, p_world, R @ yaw_rotation(sign * yaw_std_rad), K, frame.p_world,
                                  frame.R_wc, w, h)
            if base is None or other is None:
                continue
            spread_u = max(spread_u, abs((other.centre_u_px - other.box_u_px) - (base.centre_u_px - base.box_u_px)))
            spread_v = max(spread_v, abs((other.centre_v_px - other.box_v_px) - (base.centre_v_px - base.box_v_px)))
            spread_z = max(spread_z, abs((other.centre_depth_m - other.rho_m) - (base.centre_depth_m - base.rho_m)))
    # Noise in the optical frame (x right, y down, z forward), then rotated to the world; the
    # body model's offset is uncertain by a part of the target's size.
    sigma_u = math.hypot(settings.pixel_std_px + settings.pixel_std_box_fraction * (det.u_max_px - det.u_min_px),
                         spread_u)
    sigma_v = math.hypot(settings.pixel_std_px + settings.pixel_std_box_fraction * (det.v_max_px - det.v_min_px),
                         spread_v)
    sx, sy = z * sigma_u / K[0, 0], z * sigma_v / K[1, 1]
    sz = math.sqrt((settings.depth_std_m + settings.depth_std_per_m * rho) ** 2
                   + (settings.offset_std_fraction * max(z - rho, 0.0)) ** 2 + spread_z**2)
    R_wo = np.asarray(frame.R_wc, dtype=float) @ BODY_TO_OPTICAL.T
    cov = R_wo @ np.diag([sx**2, sy**2, sz**2]) @ R_wo.T
    return Measurement(det, u, v, rho, p_world, cov)


def measure_from_size(frame: CameraFrame, det: Detection, spec: TargetSpec, settings: DepthSettings,
                      R_wt: Array, iterations: int = 4) -> Measurement | None:
    """The centre of a target seen without valid depth, ranged by its apparent height (m).

    The box's height (px) against the body model's at the current guess: apparent size goes as
    1/distance.  None when the image border cuts the box (its size says nothing then).
    """
    h, w = frame.rgb.shape[:2]
    K = np.asarray(frame.K, dtype=float)
    u0, v0 = float(np.clip(det.u_min_px, 0, w)), float(np.clip(det.v_min_px, 0, h))
    u1, v1 = float(np.clip(det.u_max_px, 0, w)), float(np.clip(det.v_max_px, 0, h))
    if min(u0, v0) <= BORDER_MARGIN_PX or u1 >= w - BORDER_MARGIN_PX or v1 >= h - BORDER_MARGIN_PX:
        return None
    box_h = v1 - v0
    if box_h < 2.0:
        return None
    u_box, v_box = 0.5 * (u0 + u1), 0.5 * (v0 + v1)
    u, v, z = u_box, v_box, K[1, 1] * spec.height_m / box_h
    for _ in range(iterations):
        guess = np.asarray(back_project(u, v, z, K, frame.p_world, frame.R_wc), dtype=float)
        ev = expected_view(spec, guess, R_wt, K, frame.p_world, frame.R_wc, w, h)
        if ev is None or ev.box_h_px <= 0.0:
            return None
        z *= ev.box_h_px / box_h
        u, v = u_box + ev.centre_u_px - ev.box_u_px, v_box + ev.centre_v_px - ev.box_v_px
    p_world = np.asarray(back_project(u, v, z, K, frame.p_world, frame.R_wc), dtype=float)
    sigma_u = settings.pixel_std_px + settings.pixel_std_box_fraction * (u1 - u0)
    sigma_v = settings.pixel_std_px + settings.pixel_std_box_fraction * box_h
    sz = z * math.hypot(sigma_v / box_h, settings.size_std_fraction)
    R_wo = np.asarray(frame.R_wc, dtype=float) @ BODY_TO_OPTICAL.T
    cov = R_wo @ np.diag([(z * sigma_u / K[0, 0]) ** 2, (z * sigma_v / K[1, 1]) ** 2, sz**2]) @ R_wo.T
    return Measurement(det, u, v, math.nan, p_world, cov)
