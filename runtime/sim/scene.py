"""The simulated scene: targets moving as the Plan's ``scene`` section says, and static obstacles.

Every target's truth is its centre's position p, velocity v and orientation R_wt (target frame
FLU to world).  A moving target faces along its velocity (yaw and climb); a static one, or one
that has stopped at its last waypoint, keeps its heading (t_R for a static target, the last
heading of travel otherwise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from runtime.sim.errors import SimError
from runtime.state import Array, TargetState
from shotlang.plan import Circle, ConstantVelocity, Motion, ObstacleSpec, Plan, Static, TargetSpec, Waypoints

#: Below this speed (m/s) a target is standing and keeps its previous heading.
STANDING_SPEED_M_S = 1e-6


def heading_rotation(direction_world: Array, fallback_yaw_rad: float = 0.0) -> Array:
    """R_wt whose forward axis points along ``direction_world`` with no roll (z stays in the vertical plane)."""
    d = np.asarray(direction_world, dtype=float)
    n = float(np.linalg.norm(d))
    if n < STANDING_SPEED_M_S:
        d = np.array([math.cos(fallback_yaw_rad), math.sin(fallback_yaw_rad), 0.0])
    else:
        d = d / n
    horizontal = math.hypot(d[0], d[1])
    yaw = math.atan2(d[1], d[0]) if horizontal > 1e-9 else fallback_yaw_rad
    left = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    up = np.cross(d, left)
    return np.stack([d, left, up], axis=1)


@dataclass(frozen=True)
class _Kinematics:
    p_world: Array
    v_world: Array
    #: Heading used when the target stands still (rad).
    standing_yaw_rad: float


def _static(m: Static, heading_rad: float, _t: float) -> _Kinematics:
    return _Kinematics(np.asarray(m.position_world, float), np.zeros(3), heading_rad)


def _constant_velocity(m: ConstantVelocity, heading_rad: float, t: float) -> _Kinematics:
    v = np.asarray(m.velocity_world, float)
    return _Kinematics(np.asarray(m.start_world, float) + v * t, v, heading_rad)


def _circle(m: Circle, heading_rad: float, t: float) -> _Kinematics:
    # Angular rate speed/radius: counter-clockwise seen from above when the speed is positive.
    theta = m.start_angle_rad + m.speed_m_s / m.radius_m * t
    c = np.asarray(m.center_world, float)
    p = c + m.radius_m * np.array([math.cos(theta), math.sin(theta), 0.0])
    v = m.speed_m_s * np.array([-math.sin(theta), math.cos(theta), 0.0])
    return _Kinematics(p, v, heading_rad)


def _waypoint_legs(m: Waypoints) -> list[tuple[Array, Array, float, float]]:
    """(start, end, speed, duration) of every leg, the closing leg included when looping."""
    pts = [np.asarray(p, float) for p in m.points_world]
    if m.loop:
        pts = pts + [pts[0]]
    legs = []
    for i in range(len(pts) - 1):
        length = float(np.linalg.norm(pts[i + 1] - pts[i]))
        speed = m.speeds_m_s[i]
        legs.append((pts[i], pts[i + 1], speed, length / speed))
    return legs


def _waypoints(m: Waypoints, heading_rad: float, t: float) -> _Kinematics:
    legs = _waypoint_legs(m)
    total = sum(leg[3] for leg in legs)
    if m.loop and total > 0.0:
        t = t % total
    for start, end, speed, duration in legs:
        if t < duration:
            direction = (end - start) / np.linalg.norm(end - start)
            return _Kinematics(start + direction * speed * t, direction * speed, heading_rad)
        t -= duration
    # Past the last waypoint: stand there, facing the way the last leg went.
    last_start, last_end, _, _ = legs[-1]
    d = last_end - last_start
    return _Kinematics(last_end.copy(), np.zeros(3), math.atan2(d[1], d[0]))


def validate_motion(name: str, m: Motion) -> None:
    """Raise :class:`SimError` when a motion cannot be simulated (naming the target and the value)."""
    if isinstance(m, Circle) and not m.radius_m > 0.0:
        msg = f'circle radius {m.radius_m!r} m of target {name!r} must be > 0'
        raise SimError(msg)
    if isinstance(m, Waypoints):
        if len(m.points_world) < 2:
            msg = f'target {name!r} needs at least 2 waypoints, got {len(m.points_world)}'
            raise SimError(msg)
        legs = len(m.points_world) if m.loop else len(m.points_world) - 1
        if len(m.speeds_m_s) != legs:
            msg = f'target {name!r} has {len(m.speeds_m_s)} leg speeds for {legs} legs'
            raise SimError(msg)
        for i, s in enumerate(m.speeds_m_s):
            if not s > 0.0:
                msg = f'speed {s!r} m/s of leg {i} of target {name!r} must be > 0'
                raise SimError(msg)
        pts = [*m.points_world, m.points_world[0]] if m.loop else list(m.points_world)
        for i in range(len(pts) - 1):
            if np.allclose(pts[i], pts[i + 1]):
                msg = f'leg {i} of target {name!r} has zero length (waypoints {i} and {i + 1} coincide)'
                raise SimError(msg)


class Scene:
    """Targets and obstacles of a Plan, queried at any plan time."""

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        self.targets: tuple[TargetSpec, ...] = plan.targets
        self.obstacles: tuple[ObstacleSpec, ...] = plan.obstacles
        for tgt in plan.targets:
            if tgt.name not in plan.scene.motions:
                msg = f'target {tgt.name!r} has no motion in the scene (give it at least a static position)'
                raise SimError(msg)
            validate_motion(tgt.name, plan.scene.motions[tgt.name])

    def target_state(self, spec: TargetSpec, t_s: float) -> TargetState:
        """Ground truth of one target at plan time ``t_s``."""
        m = self.plan.scene.motions[spec.name]
        if isinstance(m, Static):
            k = _static(m, spec.heading_rad, t_s)
        elif isinstance(m, ConstantVelocity):
            k = _constant_velocity(m, spec.heading_rad, t_s)
        elif isinstance(m, Circle):
            k = _circle(m, spec.heading_rad, t_s)
        else:
            k = _waypoints(m, spec.heading_rad, t_s)
        return TargetState(spec.name, k.p_world, k.v_world, heading_rotation(k.v_world, k.standing_yaw_rad))

    def target_states(self, t_s: float) -> tuple[TargetState, ...]:
        """Ground truth of every target at plan time ``t_s`` (Plan order)."""
        return tuple(self.target_state(spec, t_s) for spec in self.targets)

    def distances_m(self, p_world: Array, t_s: float) -> dict[str, float]:
        """Distance (m) from ``p_world`` to every target's centre and to every obstacle's surface."""
        out = {s.name: float(np.linalg.norm(np.asarray(p_world) - s.p_world)) for s in self.target_states(t_s)}
        for ob in self.obstacles:
            out[ob.name] = obstacle_distance_m(ob, p_world)
        return out


def obstacle_distance_m(ob: ObstacleSpec, p_world: Array) -> float:
    """Distance (m) from ``p_world`` to the surface of a vertical cylinder standing on the ground (0 inside)."""
    x, y, z = (float(c) for c in p_world)
    bx, by, bz = ob.position_world
    radial = max(0.0, math.hypot(x - bx, y - by) - ob.radius_m)
    vertical = max(0.0, bz - z, z - (bz + ob.height_m))
    return math.hypot(radial, vertical)


__all__ = ['STANDING_SPEED_M_S', 'Scene', 'heading_rotation', 'obstacle_distance_m', 'validate_motion']
