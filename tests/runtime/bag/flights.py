"""Ticks built by hand for the recorder and replay tests: a drone sliding past a static actor."""

from __future__ import annotations

import math

import numpy as np

from runtime import optics
from runtime.frame import CameraFrame, Detection
from runtime.state import TargetState, VehicleState, camera_rotation
from runtime.tick import SolveSummary, Tick
from shotlang.plan import Plan

#: Plan time 0 of the test bags (ns): 2026-01-01T00:00:00Z.
T0_NS = 1_767_225_600_000_000_000


def vehicle_at(plan: Plan, t_s: float) -> VehicleState:
    """The drone 12 m south of the actor, sliding east at 0.5 m/s, looking at the actor, zooming slowly."""
    p = np.array([3.0 + 0.5 * t_s, -12.0, 2.0])
    look = np.array([0.0, 0.0, 0.9]) - p
    yaw = math.atan2(look[1], look[0])
    pitch = math.atan2(-look[2], math.hypot(look[0], look[1]))
    return VehicleState(t_s=t_s, p_world=p, v_world=np.array([0.5, 0.0, 0.0]), R_wc=camera_rotation(yaw, pitch),
                        focal_length_m=0.035 + 0.001 * t_s, focus_distance_m=9.0 + 0.1 * t_s, aperture_fnum=4.0)


def actor(t_s: float) -> TargetState:
    """The static actor at (0, 0, 0.9) facing south."""
    return TargetState('actor', np.array([0.0, 0.0, 0.9]), np.zeros(3), camera_rotation(-math.pi / 2, 0.0))


def estimate(t_s: float) -> TargetState:
    """A perception estimate 5 cm off the truth with a covariance."""
    return TargetState('actor', np.array([0.05, 0.0, 0.9]), np.array([0.01, 0.0, 0.0]),
                       camera_rotation(-math.pi / 2, 0.0), covariance=np.diag([0.01, 0.02, 0.03]))


def frame(plan: Plan, vehicle: VehicleState, camera: str, t_s: float, w: int = 48, h: int = 27) -> CameraFrame:
    """A small image whose pixels encode the tick time, and a depth ramp."""
    rgb = np.zeros((h, w, 3), np.uint8)
    rgb[..., 0] = int(t_s * 10) % 256
    rgb[..., 1] = np.arange(w, dtype=np.uint8)[None, :]
    rgb[..., 2] = 200 if camera == 'cine' else 50
    depth = np.tile(np.linspace(1.0, 20.0, w, dtype=np.float32), (h, 1))
    depth[0, 0] = 0.0
    K = (optics.calibration_matrix(plan.camera, vehicle.focal_length_m) if camera == 'cine'
         else optics.pinhole_matrix(w, h, plan.depth_camera.horizontal_fov_rad))
    return CameraFrame(t_s, camera, rgb, depth, K, vehicle.R_wc, vehicle.p_world)


def ticks(plan: Plan, duration_s: float | None = None, frames: bool = True) -> list[Tick]:
    """One Tick every ΔT of the plan for ``duration_s`` (default: the whole plan)."""
    dt = plan.controller.dt_s
    n = int(round((duration_s if duration_s is not None else plan.duration_s) / dt))
    out = []
    for k in range(n):
        t = k * dt
        v = vehicle_at(plan, t)
        solve = SolveSummary('success' if k % 5 else 'max_iterations', 7 + k % 3, 0.01 * (1 + k % 4),
                             {'dof': 1.5, 'im': 2.0 + k, 'p': 0.25, 'f': 0.0, 'total': 3.75 + k},
                             np.array([v.p_world + np.array([0.5 * dt * i, 0.0, 0.0]) for i in range(6)]),
                             solved_by='ipopt' if k % 7 == 3 else 'fatrop')
        sp = tuple(vehicle_at(plan, t + i * dt / 4) for i in range(4))
        out.append(Tick(
            t_s=t, segment=plan.segment_at(t).name, vehicle=v, targets_true=(actor(t),), targets_est=(estimate(t),),
            solve=solve, detections=(Detection('person', 0.9, 10.0, 5.0, 20.0, 25.0),),
            cine_frame=frame(plan, v, 'cine', t) if frames else None,
            perception_frame=frame(plan, v, 'perception', t) if frames else None, setpoints=sp,
            lost_targets=('actor',) if 20 <= k < 23 else (),
        ))
    return out
