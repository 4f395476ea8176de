"""Perception runs on the simulator's frames with a scripted camera path (no MPC), for tests and benchmarks."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from runtime.frame import CameraFrame
from runtime.perception import SimColorDetector, Tracker, TrackerUpdate, yaw_of
from runtime.sim.renderer import Renderer
from runtime.sim.scene import Scene
from runtime.state import TargetState, VehicleState, camera_rotation
from shotlang.compile import compile as compile_plan
from shotlang.load import load
from shotlang.plan import Plan

EXAMPLES = Path(__file__).resolve().parents[3] / 'examples'


def example_plan(name: str) -> Plan:
    """The compiled example ``examples/<name>.yaml``."""
    return compile_plan(load(EXAMPLES / f'{name}.yaml'))


def look_from(p_cam: np.ndarray, p_target: np.ndarray) -> np.ndarray:
    """R_wc of a level camera at ``p_cam`` aimed at ``p_target``."""
    d = np.asarray(p_target, float) - np.asarray(p_cam, float)
    return camera_rotation(math.atan2(d[1], d[0]), math.atan2(-d[2], math.hypot(d[0], d[1])))


def abeam(distance_m: float = 25.0, below_m: float = 2.0, drift_rad_s: float = 0.05):
    """A camera ``distance_m`` to the left of the first target's path and ``below_m`` under it,
    drifting round it at ``drift_rad_s``, aimed at it: a drone filming from changing viewpoints."""
    def path(t_s: float, targets: tuple[TargetState, ...]) -> tuple[np.ndarray, np.ndarray]:
        tg = targets[0]
        ang = drift_rad_s * t_s + math.pi / 2 + math.atan2(tg.v_world[1], tg.v_world[0])
        cam = tg.p_world + np.array([distance_m * math.cos(ang), distance_m * math.sin(ang), -below_m])
        return cam, look_from(cam, tg.p_world)
    return path


@dataclass
class Run:
    """What a perception run saw: per frame the truth, the frame's detections and the tracker's answer."""

    plan: Plan
    t_s: list[float] = field(default_factory=list)
    truth: list[tuple[TargetState, ...]] = field(default_factory=list)
    updates: list[TrackerUpdate] = field(default_factory=list)

    def errors(self, name: str, skip_s: float = 0.0) -> dict[str, np.ndarray]:
        """Position (m), velocity (m/s) and yaw (rad) errors of target ``name`` after ``skip_s``."""
        pos, vel, yaw = [], [], []
        for t, truth, upd in zip(self.t_s, self.truth, self.updates, strict=True):
            if t < skip_s:
                continue
            true = next(s for s in truth if s.name == name)
            est = next(s for s in upd.estimates if s.name == name)
            pos.append(np.linalg.norm(est.p_world - true.p_world))
            vel.append(np.linalg.norm(est.v_world - true.v_world))
            yaw.append(abs((yaw_of(est.R_wt) - yaw_of(true.R_wt) + math.pi) % (2 * math.pi) - math.pi))
        return {'position': np.array(pos), 'velocity': np.array(vel), 'yaw': np.array(yaw)}


def rmse(values: np.ndarray) -> float:
    """Root mean square of ``values``."""
    return float(np.sqrt(np.mean(np.square(values))))


CameraPath = Callable[[float, tuple[TargetState, ...]], tuple[np.ndarray, np.ndarray]]


def run(plan: Plan, camera_path: CameraPath, duration_s: float, camera: str = 'perception',
        focus_distance_m: float = 25.0, aperture_fnum: float = 8.0, seed: int = 0,
        hide: Callable[[float], bool] = lambda t: False) -> Run:
    """Render ``camera``'s frames along ``camera_path`` every ΔT, detect and track.

    ``hide(t)`` True renders the frame without targets (the camera looks at empty sky).
    """
    scene, renderer = Scene(plan), Renderer(plan, seed=seed)
    detector, tracker = SimColorDetector(plan.targets), Tracker(plan)
    out = Run(plan)
    dt = plan.controller.dt_s
    for k in range(int(round(duration_s / dt)) + 1):
        t = k * dt
        truth = scene.target_states(t)
        cam, R = camera_path(t, truth)
        vehicle = VehicleState(t, cam, np.zeros(3), R, plan.camera.focal_length_m.initial, focus_distance_m,
                               aperture_fnum)
        seen = () if hide(t) else truth
        frame: CameraFrame = (renderer.render_perception(vehicle, seen) if camera == 'perception'
                              else renderer.render_cine(vehicle, seen))
        out.t_s.append(t)
        out.truth.append(truth)
        out.updates.append(tracker.update(t, frame, detector.detect(frame)))
    return out
