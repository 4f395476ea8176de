"""Low-level control: the MPC's N planned states become jerk-limited setpoints at a high rate (Ruckig).

Paper §V-E splits each MPC command with linear interpolation; here every axis — drone x, y, z,
gimbal yaw and pitch, focal length, focus distance, aperture — gets its own Ruckig trajectory
from the current setpoint state (position, velocity, acceleration), with velocity, acceleration
and jerk limits.  Each replan starts from where the previous trajectory is at that instant, so
velocity and acceleration never jump.

The drone and the lens motors follow the *rate* the MPC plans one interval ahead — the
drone's velocity at t + 2ΔT, the lens's rate over [t + ΔT, t + 2ΔT] — through Ruckig's velocity
interface, and hold it until the plan's horizon ends (then brake, if no new plan came); the MPC
closes their position loop, planning from the measured state at every tick.  Steering them to
the exact next planned state instead over-constrains a jerk-limited axis whenever the MPC's
piecewise-constant inputs switch or sit at their bounds: Ruckig's time-optimal profile swings
back and forth inside each ΔT (on the dolly zoom the drone never exceeded 0.5 m/s and the zoom
ran at 3 of its 7 mm/s).  The gimbal, agile next to ΔT, goes to the planned yaw and pitch one
ΔT ahead, arriving at the planned rate; following its rates open loop let the actor drift out
of frame.

The installed Ruckig (community edition) has no intermediate waypoints.  The camera's roll in
the planned R_wc is ignored: the gimbal has yaw and pitch only.

This is the only module that imports ``ruckig``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import ruckig

from runtime.state import Array, VehicleState, camera_rotation
from shotlang.plan import IntrinsicLimits, Plan

#: Time for a gimbal or lens motor to reach its full rate from rest (s); the Plan gives rates only.
RAMP_TO_RATE_S = 0.2
#: Time for such a motor to reach its full acceleration (s), which sets its jerk limit.
RAMP_TO_ACCELERATION_S = 0.1

AXES = ('x', 'y', 'z', 'yaw', 'pitch', 'focal_length', 'focus_distance', 'aperture')


class LowLevelError(ValueError):
    """A plan or limit the low-level controller cannot use."""


class PlannedStates(Protocol):
    """What the low-level controller reads from an MPC result (``runtime.mpc.MpcResult``)."""

    t_s: Array  # (N+1,) s, plan time of each planned state
    p_world: Array  # (N+1, 3) m
    v_world: Array  # (N+1, 3) m/s
    R_wc: Array  # (N+1, 3, 3)
    focal_length_m: Array  # (N+1,)
    focus_distance_m: Array  # (N+1,)
    aperture_fnum: Array  # (N+1,)


@dataclass(frozen=True)
class Setpoint:
    """One command for the vehicle at plan time ``t_s``: drone state, gimbal angles, lens intrinsics."""

    t_s: float
    p_world: Array  # (3,) m
    v_world: Array  # (3,) m/s
    a_world: Array  # (3,) m/s²
    yaw_rad: float  # camera heading, ENU, 0 = east
    pitch_rad: float  # positive looks down; roll is kept 0
    focal_length_m: float
    focus_distance_m: float
    aperture_fnum: float

    @property
    def R_wc(self) -> Array:
        """Camera body (FLU) to world rotation of the commanded gimbal angles."""
        return camera_rotation(self.yaw_rad, self.pitch_rad)

    def to_vehicle_state(self) -> VehicleState:
        """The setpoint as a :class:`VehicleState` (for recording next to the measured state)."""
        return VehicleState(
            t_s=self.t_s,
            p_world=self.p_world.copy(),
            v_world=self.v_world.copy(),
            R_wc=self.R_wc,
            focal_length_m=self.focal_length_m,
            focus_distance_m=self.focus_distance_m,
            aperture_fnum=self.aperture_fnum,
        )


@dataclass(frozen=True)
class AxisLimits:
    """Kinematic limits of one axis (unit of the axis per s, s², s³) and its position range."""

    velocity: float
    acceleration: float
    jerk: float
    minimum: float = -math.inf
    maximum: float = math.inf

    @property
    def fixed(self) -> bool:
        """True when the axis cannot move (a lens without that motor)."""
        return self.velocity <= 0.0 or self.minimum == self.maximum


def _motor_limits(rate: float, minimum: float = -math.inf, maximum: float = math.inf) -> AxisLimits:
    acceleration = rate / RAMP_TO_RATE_S
    return AxisLimits(rate, acceleration, acceleration / RAMP_TO_ACCELERATION_S, minimum, maximum)


def _lens_limits(lim: IntrinsicLimits) -> AxisLimits:
    if lim.fixed:
        return AxisLimits(0.0, 0.0, 0.0, lim.min, lim.max)
    return _motor_limits(lim.rate_max, lim.min, lim.max)


def axis_limits(plan: Plan) -> tuple[AxisLimits, ...]:
    """Limits of every axis in :data:`AXES` order.

    The drone's limits apply per axis (box bounds, as the MPC's C); gimbal and lens motors get
    the Plan's rate bound and accelerations that reach it in :data:`RAMP_TO_RATE_S`.
    """
    d = plan.drone
    for name, value in (('velocity_max_m_s', d.velocity_max_m_s), ('acceleration_max_m_s2', d.acceleration_max_m_s2),
                        ('jerk_max_m_s3', d.jerk_max_m_s3), ('gimbal_rate_max_rad_s', d.gimbal_rate_max_rad_s)):
        if not value > 0.0:
            msg = f'drone {name} {value!r} must be > 0'
            raise LowLevelError(msg)
    drone_axis = AxisLimits(d.velocity_max_m_s, d.acceleration_max_m_s2, d.jerk_max_m_s3)
    cam = plan.camera
    return (
        drone_axis,
        drone_axis,
        drone_axis,
        _motor_limits(d.gimbal_rate_max_rad_s),
        _motor_limits(d.gimbal_rate_max_rad_s, d.gimbal_pitch_min_rad, d.gimbal_pitch_max_rad),
        _lens_limits(cam.focal_length_m),
        _lens_limits(cam.focus_distance_m),
        _lens_limits(cam.aperture_fnum),
    )


def yaw_pitch_from_R_wc(R_wc: Array) -> tuple[float, float]:
    """Heading and pitch (rad, positive looks down) of the optical axis of ``R_wc``; roll is dropped."""
    forward = np.asarray(R_wc, dtype=float)[:, 0]
    yaw = math.atan2(forward[1], forward[0])
    pitch = math.asin(float(np.clip(-forward[2], -1.0, 1.0)))
    return yaw, pitch


def planned_rates(res: PlannedStates, j: int) -> list[float]:
    """Rate of every axis in :data:`AXES` order that the plan holds after its state ``j``.

    Drone axes: the planned velocity at state j+1; gimbal and lens: the rate over [t_j, t_j+1]
    (the MPC's input of that interval), from the unwrapped yaw so a turn across ±π is short.
    """
    times = np.asarray(res.t_s, dtype=float)
    k = min(j, times.size - 2)
    angles = np.array([yaw_pitch_from_R_wc(R) for R in np.asarray(res.R_wc, dtype=float)[k:k + 2]])
    angles[:, 0] = np.unwrap(angles[:, 0])
    lens = np.array([[float(res.focal_length_m[n]), float(res.focus_distance_m[n]), float(res.aperture_fnum[n])]
                     for n in (k, k + 1)])
    others = np.concatenate([angles, lens], axis=1)
    v_drone = np.asarray(res.v_world, dtype=float)[min(j + 1, times.size - 1)]
    return [*map(float, v_drone), *map(float, (others[1] - others[0]) / (times[k + 1] - times[k]))]


def wrap_angle(angle_rad: float) -> float:
    """``angle_rad`` wrapped to [−π, π)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class _AxisTrajectory:
    """A Ruckig trajectory of one axis started at plan time ``t0_s`` (or a constant for a fixed axis).

    A velocity trajectory ends at its target velocity with zero acceleration and coasts at that
    velocity until ``coast_until_s`` (the plan's horizon); others end at rest or at their target.
    """

    t0_s: float
    trajectory: ruckig.Trajectory | None
    hold_value: float
    braking: bool
    coast_until_s: float = -math.inf

    def state(self, t_s: float) -> tuple[float, float, float]:
        if self.trajectory is None:
            return self.hold_value, 0.0, 0.0
        # Ruckig extrapolates past its end with constant acceleration; clamp to the end instead
        # (a braking trajectory ends at rest; a planned one is extended by a brake, see _extend).
        tau = max(0.0, t_s - self.t0_s)
        p, v, a = self.trajectory.at_time(min(tau, self.trajectory.duration))
        coast = min(tau, self.coast_until_s - self.t0_s) - self.trajectory.duration
        if coast > 0.0:
            return p[0] + v[0] * coast, v[0], 0.0
        return p[0], v[0], a[0]

    def end_s(self) -> float:
        if self.trajectory is None:
            return math.inf
        return max(self.t0_s + self.trajectory.duration, self.coast_until_s)


class LowLevel:
    """Turns MPC plans into jerk-limited setpoints at ``rate_hz`` (paper §V-E, with Ruckig instead of lines)."""

    def __init__(self, plan: Plan, rate_hz: float = 50.0) -> None:
        if not rate_hz > 0.0:
            msg = f'rate_hz {rate_hz!r} must be > 0'
            raise LowLevelError(msg)
        self.plan = plan
        self.rate_hz = rate_hz
        self.limits = axis_limits(plan)
        self._ruckig = ruckig.Ruckig(1)
        d, cam = plan.drone, plan.camera
        start = (*d.start_position_world, d.start_yaw_rad, d.start_pitch_rad,
                 cam.focal_length_m.initial, cam.focus_distance_m.initial, cam.aperture_fnum.initial)
        self._axes = [_AxisTrajectory(0.0, None, float(v), True) for v in start]

    # -- queries --------------------------------------------------------------------------

    def state(self, t_s: float) -> Setpoint:
        """The setpoint at plan time ``t_s`` (position, velocity, acceleration of every axis)."""
        self._extend(t_s)
        s = [ax.state(t_s) for ax in self._axes]
        lim = self.limits
        # Ranges are targets' bounds already; clamping guards the commanded value against overshoot.
        pitch, f, F, A = (float(np.clip(s[k][0], lim[k].minimum, lim[k].maximum)) for k in (4, 5, 6, 7))
        return Setpoint(
            t_s=t_s,
            p_world=np.array([s[0][0], s[1][0], s[2][0]]),
            v_world=np.array([s[0][1], s[1][1], s[2][1]]),
            a_world=np.array([s[0][2], s[1][2], s[2][2]]),
            yaw_rad=wrap_angle(s[3][0]),
            pitch_rad=pitch,
            focal_length_m=f,
            focus_distance_m=F,
            aperture_fnum=A,
        )

    def axis_state(self, t_s: float) -> Array:
        """(8, 3) position, velocity, acceleration of every axis in :data:`AXES` order (yaw unwrapped)."""
        self._extend(t_s)
        return np.array([ax.state(t_s) for ax in self._axes])

    def setpoints(self, t0_s: float, t1_s: float) -> list[Setpoint]:
        """Setpoints sampled every 1/rate_hz in [t0_s, t1_s)."""
        step = 1.0 / self.rate_hz
        count = max(0, math.ceil((t1_s - t0_s) / step - 1e-9))
        return [self.state(t0_s + i * step) for i in range(count)]

    # -- commands -------------------------------------------------------------------------

    def replan(self, t_s: float, res: PlannedStates) -> None:
        """Start new trajectories at ``t_s`` from the current setpoint toward the rates the plan holds next."""
        times = np.asarray(res.t_s, dtype=float)
        for name in ('t_s', 'p_world', 'v_world', 'R_wc', 'focal_length_m', 'focus_distance_m', 'aperture_fnum'):
            if not np.all(np.isfinite(np.asarray(getattr(res, name), dtype=float))):
                msg = f'plan at t = {t_s:.3f} s has non-finite {name}; hold instead of replanning'
                raise LowLevelError(msg)
        future = np.nonzero(times > t_s + 1e-6)[0]
        if future.size == 0 or times.size < 2:
            msg = f'plan ends at t = {times[-1]:.3f} s, before the replan time {t_s:.3f} s'
            raise LowLevelError(msg)
        j = int(future[0])
        current = self.axis_state(t_s)
        rates = planned_rates(res, j)
        yaw, pitch = yaw_pitch_from_R_wc(np.asarray(res.R_wc, dtype=float)[j])
        # The gimbal turns the short way: the planned yaw next to the current (unwrapped) one.
        gimbal = {3: float(current[3, 0]) + wrap_angle(yaw - float(current[3, 0])), 4: pitch}
        for i, rate in enumerate(rates):
            if i in gimbal:
                self._axes[i] = self._waypoint_trajectory(i, t_s, current[i], gimbal[i], rate, float(times[j] - t_s))
            else:
                self._axes[i] = self._velocity_trajectory(i, t_s, current[i], rate, float(times[-1]))

    def _waypoint_trajectory(self, i: int, t_s: float, current: Array, target_p: float, target_v: float,
                             duration_s: float) -> _AxisTrajectory:
        """Reach ``target_p`` moving at ``target_v`` in ``duration_s`` (or as soon as the limits allow)."""
        lim = self.limits[i]
        target_p = float(np.clip(target_p, lim.minimum, lim.maximum))
        inp = self._input(lim, current)
        inp.target_position = [target_p]
        inp.target_velocity = [0.0 if target_p in (lim.minimum, lim.maximum) else
                               float(np.clip(target_v, -lim.velocity, lim.velocity))]
        inp.target_acceleration = [0.0]
        inp.minimum_duration = duration_s
        traj = ruckig.Trajectory(1)
        if self._calculate(inp, traj):
            return _AxisTrajectory(t_s, traj, target_p, False)
        return self._brake(i, t_s, current)

    def hold(self, t_s: float) -> None:
        """Safe hold: every axis decelerates to rest from its current setpoint state (jerk-limited)."""
        current = self.axis_state(t_s)
        for i in range(len(AXES)):
            self._axes[i] = self._brake(i, t_s, current[i])

    # -- internals ------------------------------------------------------------------------

    def _velocity_trajectory(self, i: int, t_s: float, current: Array, target_v: float,
                             coast_until_s: float) -> _AxisTrajectory:
        """Reach ``target_v`` as fast as the limits allow and keep it until ``coast_until_s``."""
        lim = self.limits[i]
        if lim.fixed:
            return _AxisTrajectory(t_s, None, float(np.clip(current[0], lim.minimum, lim.maximum)), True)
        inp = self._input(lim, current)
        inp.control_interface = ruckig.ControlInterface.Velocity
        inp.target_velocity = [float(np.clip(target_v, -lim.velocity, lim.velocity))]
        inp.target_acceleration = [0.0]
        traj = ruckig.Trajectory(1)
        if not self._calculate(inp, traj):
            return self._brake(i, t_s, current)
        # Coast no further than a range end (then _extend brakes, just past it; state() clamps).
        p_end, v_end, _ = traj.at_time(traj.duration)
        bound = lim.maximum if v_end[0] > 0.0 else lim.minimum
        if v_end[0] != 0.0 and math.isfinite(bound):
            reach_s = max(0.0, (bound - p_end[0]) / v_end[0])
            coast_until_s = min(coast_until_s, t_s + traj.duration + reach_s)
        return _AxisTrajectory(t_s, traj, float(current[0]), False, coast_until_s)

    def _brake(self, i: int, t_s: float, current: Array) -> _AxisTrajectory:
        lim = self.limits[i]
        if lim.fixed:
            return _AxisTrajectory(t_s, None, float(current[0]), True)
        inp = self._input(lim, current)
        inp.control_interface = ruckig.ControlInterface.Velocity
        inp.target_velocity = [0.0]
        inp.target_acceleration = [0.0]
        traj = ruckig.Trajectory(1)
        if not self._calculate(inp, traj):
            msg = f'Ruckig cannot brake axis {AXES[i]} from state {tuple(current)!r}'
            raise LowLevelError(msg)
        return _AxisTrajectory(t_s, traj, float(current[0]), True)

    def _input(self, lim: AxisLimits, current: Sequence[float] | Array) -> ruckig.InputParameter:
        inp = ruckig.InputParameter(1)
        # Numerical noise of a previous profile can sit a hair outside the limits.
        inp.current_position = [float(current[0])]
        inp.current_velocity = [float(np.clip(current[1], -lim.velocity, lim.velocity))]
        inp.current_acceleration = [float(np.clip(current[2], -lim.acceleration, lim.acceleration))]
        inp.max_velocity = [lim.velocity]
        inp.max_acceleration = [lim.acceleration]
        inp.max_jerk = [lim.jerk]
        return inp

    def _calculate(self, inp: ruckig.InputParameter, traj: ruckig.Trajectory) -> bool:
        try:
            result = self._ruckig.calculate(inp, traj)
        except ruckig.RuckigError:
            return False
        return result in (ruckig.Result.Working, ruckig.Result.Finished)

    def _extend(self, t_s: float) -> None:
        """Past the end of a planned trajectory (no replan came), brake to rest from its end state."""
        for i, ax in enumerate(self._axes):
            end = ax.end_s()
            if not ax.braking and t_s > end:
                self._axes[i] = self._brake(i, end, np.array(ax.state(end)))


__all__ = [
    'AXES',
    'AxisLimits',
    'LowLevel',
    'LowLevelError',
    'PlannedStates',
    'Setpoint',
    'axis_limits',
    'planned_rates',
    'wrap_angle',
    'yaw_pitch_from_R_wc',
]
