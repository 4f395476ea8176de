"""Simulated vehicle: drone dynamics, a rate-limited gimbal and lens motors, and wind gusts.

Deliberately not the MPC's double integrator, so the loop is honestly closed: the drone's
velocity responds to the setpoint with a first order lag (plus position feedback and the
setpoint's acceleration as feed-forward), its commanded acceleration is limited in magnitude
and in rate of change (jerk), and gusts push it.  The gimbal (yaw, pitch) and the three lens
motors (focal length, focus distance, aperture) each follow their setpoint with a short lag at
a bounded rate and stay in their ranges.  Limits are per axis (box), as in the low-level control.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from runtime.lowlevel import Setpoint, wrap_angle
from runtime.sim.errors import SimError
from runtime.state import Array, VehicleState, camera_rotation
from shotlang.plan import Plan

#: Internal integration step (s): every ``step`` is split into substeps no longer than this.
SUBSTEP_S = 0.01
#: The drone stays at least this high above the ground plane (m).
GROUND_CLEARANCE_M = 0.05


@dataclass(frozen=True)
class VehicleLimits:
    """Physical limits and response of the simulated vehicle (per axis; SI units)."""

    velocity_max_m_s: float
    acceleration_max_m_s2: float
    jerk_max_m_s3: float
    gimbal_rate_max_rad_s: float
    gimbal_pitch_range_rad: tuple[float, float]
    #: (min, max, rate_max) of focal length (m), focus distance (m) and aperture (f-number).
    focal_length: tuple[float, float, float]
    focus_distance: tuple[float, float, float]
    aperture: tuple[float, float, float]
    #: Time constant of the velocity response (s).
    velocity_time_constant_s: float = 0.3
    #: Position feedback gain (1/s): the velocity command gains k·(p_setpoint − p).
    position_gain_1_s: float = 1.0
    #: Time constant of the gimbal and lens motors' response (s).
    motor_time_constant_s: float = 0.05

    @staticmethod
    def from_plan(plan: Plan, margin: float = 2.0) -> VehicleLimits:
        """Limits of a vehicle ``margin`` times as agile as the Plan's drone bounds (motors exactly as given).

        The Plan's velocity, acceleration and jerk are what the shot may use; a real drone has
        authority beyond them to reject gusts.  Gimbal and lens rates are the motors' own.
        """
        if not margin >= 1.0:
            msg = f'vehicle margin {margin!r} must be >= 1'
            raise SimError(msg)
        d, c = plan.drone, plan.camera
        return VehicleLimits(
            velocity_max_m_s=d.velocity_max_m_s * (1.0 + 0.1 * margin),
            acceleration_max_m_s2=d.acceleration_max_m_s2 * margin,
            jerk_max_m_s3=d.jerk_max_m_s3 * margin,
            gimbal_rate_max_rad_s=d.gimbal_rate_max_rad_s,
            gimbal_pitch_range_rad=(d.gimbal_pitch_min_rad, d.gimbal_pitch_max_rad),
            focal_length=(c.focal_length_m.min, c.focal_length_m.max, c.focal_length_m.rate_max),
            focus_distance=(c.focus_distance_m.min, c.focus_distance_m.max, c.focus_distance_m.rate_max),
            aperture=(c.aperture_fnum.min, c.aperture_fnum.max, c.aperture_fnum.rate_max),
        )


@dataclass
class Gusts:
    """Seeded wind gusts: (1 − cos) pulses of random horizontal direction, never above ``peak_m_s2``."""

    peak_m_s2: float
    seed: int = 0
    mean_gap_s: float = 4.0
    duration_range_s: tuple[float, float] = (1.5, 4.0)
    _rng: np.random.Generator = field(init=False, repr=False)
    #: (start, duration, amplitude vector) of generated gusts, in time order.
    _gusts: list[tuple[float, float, Array]] = field(init=False, repr=False, default_factory=list)

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._next_start = float(self._rng.exponential(self.mean_gap_s))

    def acceleration(self, t_s: float) -> Array:
        """Gust acceleration on the drone at plan time ``t_s`` (m/s², world)."""
        if self.peak_m_s2 <= 0.0:
            return np.zeros(3)
        while self._next_start <= t_s:
            duration = float(self._rng.uniform(*self.duration_range_s))
            heading = float(self._rng.uniform(-math.pi, math.pi))
            amplitude = self.peak_m_s2 * float(self._rng.uniform(0.5, 1.0))
            vec = amplitude * np.array([math.cos(heading), math.sin(heading), 0.0])
            self._gusts.append((self._next_start, duration, vec))
            self._next_start += duration + float(self._rng.exponential(self.mean_gap_s))
        for start, duration, vec in reversed(self._gusts):
            if start <= t_s < start + duration:
                return vec * 0.5 * (1.0 - math.cos(2.0 * math.pi * (t_s - start) / duration))
            if start + duration <= t_s:
                break
        return np.zeros(3)


def _follow(value: float, target: float, rate_max: float, tau_s: float, dt_s: float) -> float:
    """One motor step: first-order approach to ``target`` at no more than ``rate_max``."""
    rate = float(np.clip((target - value) / tau_s, -rate_max, rate_max))
    return value + rate * dt_s


class Vehicle:
    """Drone, gimbal and lens under setpoints; the truth the simulator reports."""

    def __init__(self, plan: Plan, limits: VehicleLimits | None = None, seed: int = 0) -> None:
        self.limits = limits if limits is not None else VehicleLimits.from_plan(plan)
        d, c = plan.drone, plan.camera
        self.t_s = 0.0
        self.p_world = np.asarray(d.start_position_world, dtype=float).copy()
        self.v_world = np.zeros(3)
        #: Acceleration commanded to the airframe (m/s²); the gust comes on top.
        self.a_cmd_world = np.zeros(3)
        self.a_gust_world = np.zeros(3)
        self.yaw_rad = float(d.start_yaw_rad)
        self.pitch_rad = float(np.clip(d.start_pitch_rad, *self.limits.gimbal_pitch_range_rad))
        self.focal_length_m = float(c.focal_length_m.initial)
        self.focus_distance_m = float(c.focus_distance_m.initial)
        self.aperture_fnum = float(c.aperture_fnum.initial)
        self.gusts = Gusts(plan.scene.wind_gust_m_s2, seed=seed)

    def state(self) -> VehicleState:
        """The vehicle's true state now."""
        return VehicleState(
            t_s=self.t_s,
            p_world=self.p_world.copy(),
            v_world=self.v_world.copy(),
            R_wc=camera_rotation(self.yaw_rad, self.pitch_rad),
            focal_length_m=self.focal_length_m,
            focus_distance_m=self.focus_distance_m,
            aperture_fnum=self.aperture_fnum,
        )

    def step(self, setpoint: Setpoint, dt_s: float) -> None:
        """Advance ``dt_s`` seconds toward ``setpoint``."""
        if not dt_s >= 0.0:
            msg = f'time step {dt_s!r} s must be >= 0'
            raise SimError(msg)
        n = max(1, math.ceil(dt_s / SUBSTEP_S - 1e-9)) if dt_s > 0.0 else 0
        h = dt_s / n if n else 0.0
        for _ in range(n):
            self._substep(setpoint, h)

    def _substep(self, sp: Setpoint, h: float) -> None:
        lim = self.limits
        v_cmd = sp.v_world + lim.position_gain_1_s * (sp.p_world - self.p_world)
        a_want = sp.a_world + (v_cmd - self.v_world) / lim.velocity_time_constant_s
        a_want = np.clip(a_want, -lim.acceleration_max_m_s2, lim.acceleration_max_m_s2)
        step = lim.jerk_max_m_s3 * h
        self.a_cmd_world = self.a_cmd_world + np.clip(a_want - self.a_cmd_world, -step, step)
        self.a_gust_world = self.gusts.acceleration(self.t_s)
        self.v_world = np.clip(self.v_world + (self.a_cmd_world + self.a_gust_world) * h,
                               -lim.velocity_max_m_s, lim.velocity_max_m_s)
        self.p_world = self.p_world + self.v_world * h
        if self.p_world[2] < GROUND_CLEARANCE_M:
            self.p_world[2] = GROUND_CLEARANCE_M
            self.v_world[2] = max(0.0, self.v_world[2])

        tau = lim.motor_time_constant_s
        yaw_target = self.yaw_rad + wrap_angle(sp.yaw_rad - self.yaw_rad)
        self.yaw_rad = wrap_angle(_follow(self.yaw_rad, yaw_target, lim.gimbal_rate_max_rad_s, tau, h))
        lo, hi = lim.gimbal_pitch_range_rad
        pitch = _follow(self.pitch_rad, float(np.clip(sp.pitch_rad, lo, hi)), lim.gimbal_rate_max_rad_s, tau, h)
        self.pitch_rad = float(np.clip(pitch, lo, hi))
        self.focal_length_m = self._lens(self.focal_length_m, sp.focal_length_m, lim.focal_length, h)
        self.focus_distance_m = self._lens(self.focus_distance_m, sp.focus_distance_m, lim.focus_distance, h)
        self.aperture_fnum = self._lens(self.aperture_fnum, sp.aperture_fnum, lim.aperture, h)
        self.t_s += h

    def _lens(self, value: float, target: float, lim: tuple[float, float, float], h: float) -> float:
        lo, hi, rate = lim
        if rate <= 0.0:
            return value
        nxt = _follow(value, float(np.clip(target, lo, hi)), rate, self.limits.motor_time_constant_s, h)
        return float(np.clip(nxt, lo, hi))


__all__ = ['GROUND_CLEARANCE_M', 'SUBSTEP_S', 'Gusts', 'Vehicle', 'VehicleLimits']
