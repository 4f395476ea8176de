"""Small scenes for simulator tests, built from the hand-made plans."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from shotlang.plan import Motion, ObstacleSpec, Plan, SceneSpec, TargetSpec
from tests.plans import cowboy_shot_plan


def target(name: str, cls: str, height_m: float, width_m: float, heading_rad: float = -math.pi / 2) -> TargetSpec:
    """A target with only its centre as a named point."""
    return TargetSpec(name, cls, height_m, width_m, {'center': (0.0, 0.0, 0.0)}, heading_rad, False)


def scene_plan(targets: list[tuple[TargetSpec, Motion]], obstacles: tuple[ObstacleSpec, ...] = (),
               ground: str = 'grass', exposure: float = 1.0, wind_gust_m_s2: float = 0.0) -> Plan:
    """The cowboy-shot plan (960×540 simulation camera) with other targets, obstacles and scene."""
    base = cowboy_shot_plan(start=(0.0, -20.0, 2.0))
    return dataclasses.replace(
        base,
        targets=tuple(t for t, _ in targets),
        obstacles=obstacles,
        scene=SceneSpec({t.name: m for t, m in targets}, exposure=exposure, ground=ground,
                        wind_gust_m_s2=wind_gust_m_s2),
    )


def look(sim, p_world, yaw_rad: float = math.pi / 2, pitch_rad: float = 0.0, f_m: float = 0.035,
         F_m: float = 10.0, A: float = 4.0) -> None:
    """Put the simulated camera at a pose with given intrinsics (bypassing the dynamics)."""
    v = sim.vehicle
    v.p_world = np.asarray(p_world, dtype=float)
    v.yaw_rad, v.pitch_rad = yaw_rad, pitch_rad
    v.focal_length_m, v.focus_distance_m, v.aperture_fnum = f_m, F_m, A
