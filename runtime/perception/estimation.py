"""Estimation of one target (paper §VI-B): constant-velocity Kalman filter and orientation from motion."""

from __future__ import annotations

import math

import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import KalmanFilter
from numpy.typing import NDArray

from runtime.perception.errors import PerceptionError
from runtime.state import TargetState, yaw_rotation
from shotlang.plan import TargetSpec

Array = NDArray[np.float64]

#: Gravity direction g of paper §VI-B (world ENU, unit).
GRAVITY_DIRECTION = np.array([0.0, 0.0, -1.0])

_H = np.hstack([np.eye(3), np.zeros((3, 3))])


def transition_matrix(dt_s: float) -> Array:
    """F of the double integrator over ``dt_s`` for the state [p (m), v (m/s)] (6,)."""
    F = np.eye(6)
    F[:3, 3:] = dt_s * np.eye(3)
    return F


def process_noise(dt_s: float, acceleration_std_m_s2: float) -> Array:
    """Q over ``dt_s`` for white-noise accelerations of std ``acceleration_std_m_s2`` on each axis."""
    # filterpy's discrete white-noise model: the "small accelerations" of paper §VI-B.
    return np.asarray(Q_discrete_white_noise(
        2, dt=dt_s, var=acceleration_std_m_s2**2, block_size=3, order_by_dim=False))


class TargetFilter:
    """Kalman filter of one target's centre: state [p_world (m), v_world (m/s)], position measured."""

    def __init__(self, t_s: float, p_world: Array, position_std_m: float, velocity_std_m_s: float,
                 acceleration_std_m_s2: float, v_world: Array | None = None) -> None:
        if acceleration_std_m_s2 < 0.0:
            msg = f'acceleration_std_m_s2 {acceleration_std_m_s2!r} must be >= 0'
            raise PerceptionError(msg)
        self.t_s = t_s
        self.acceleration_std_m_s2 = acceleration_std_m_s2
        self._kf = KalmanFilter(dim_x=6, dim_z=3)
        v0 = np.zeros(3) if v_world is None else np.asarray(v_world, dtype=float)
        self._kf.x = np.concatenate([np.asarray(p_world, dtype=float), v0])
        self._kf.P = np.diag([position_std_m**2] * 3 + [velocity_std_m_s**2] * 3)
        self._kf.H = _H.copy()

    @property
    def p_world(self) -> Array:
        """Estimated centre (3,) m."""
        return np.array(self._kf.x[:3], dtype=float)

    @property
    def v_world(self) -> Array:
        """Estimated velocity (3,) m/s."""
        return np.array(self._kf.x[3:], dtype=float)

    @property
    def covariance(self) -> Array:
        """Full state covariance (6, 6)."""
        return np.array(self._kf.P, dtype=float)

    @property
    def position_covariance(self) -> Array:
        """Position covariance (3, 3) m²."""
        return np.array(self._kf.P[:3, :3], dtype=float)

    def predict(self, t_s: float) -> None:
        """Propagate the state to ``t_s`` (s); a time at or before the filter's is a no-op."""
        dt = t_s - self.t_s
        if dt <= 0.0:
            return
        self._kf.predict(F=transition_matrix(dt), Q=process_noise(dt, self.acceleration_std_m_s2))
        self.t_s = t_s

    def innovation(self, z_world: Array, R_world: Array) -> tuple[Array, Array]:
        """Innovation y (3,) m and its covariance S (3, 3) m² for a position measurement."""
        y = np.asarray(z_world, dtype=float) - self._kf.x[:3]
        S = self._kf.P[:3, :3] + R_world
        return y, S

    def mahalanobis_sq(self, z_world: Array, R_world: Array) -> float:
        """Squared Mahalanobis distance of a position measurement to the prediction."""
        y, S = self.innovation(z_world, R_world)
        return float(y @ np.linalg.solve(S, y))

    def update(self, z_world: Array, R_world: Array) -> None:
        """Correct with a measured centre ``z_world`` (3,) m of covariance ``R_world`` (3, 3) m²."""
        self._kf.update(np.asarray(z_world, dtype=float), R=np.asarray(R_world, dtype=float))

    def heading_std_rad(self) -> float:
        """Standard deviation (rad) of the direction of the horizontal velocity, π/2 when it is unknown."""
        v = self._kf.x[3:5]
        speed = float(np.linalg.norm(v))
        if speed < 1e-6:
            return math.pi / 2
        across = np.array([-v[1], v[0]]) / speed
        s_across = math.sqrt(max(float(across @ self._kf.P[3:5, 3:5] @ across), 0.0))
        return min(math.pi / 2, math.atan2(s_across, speed))

    def open_velocity(self, velocity_std_m_s: float) -> None:
        """Forget what is known of the velocity (a manoeuvre): its covariance becomes σ² I, uncorrelated."""
        P = np.array(self._kf.P, dtype=float)
        P[3:, :] = 0.0
        P[:, 3:] = 0.0
        P[3:, 3:] = velocity_std_m_s**2 * np.eye(3)
        self._kf.P = P

    def predict_ahead(self, dt_s: float, steps: int) -> tuple[Array, Array]:
        """Positions (steps+1, 3) m and velocities (steps+1, 3) m/s at t, t+dt, …, t+steps·dt."""
        F = transition_matrix(dt_s)
        x = np.array(self._kf.x, dtype=float)
        out = np.empty((steps + 1, 6))
        for k in range(steps + 1):
            out[k] = x
            x = F @ x
        return out[:, :3], out[:, 3:]


def rotation_from_velocity(v_world: Array) -> Array | None:
    """Target frame (FLU) from its velocity, paper §VI-B: r1 = v, r2 = v × g, r3 = r1 × r2.

    The paper writes r3 = r2 × r1, which points down (a left-handed frame); r1 × r2 is the up
    axis of a right-handed FLU frame.  Returns None when v is zero or vertical (no heading).
    """
    v = np.asarray(v_world, dtype=float)
    speed = float(np.linalg.norm(v))
    if speed < 1e-9:
        return None
    r1 = v / speed
    r2 = np.cross(r1, GRAVITY_DIRECTION)
    n2 = float(np.linalg.norm(r2))
    if n2 < 1e-3:
        return None
    r2 = r2 / n2
    r3 = np.cross(r1, r2)
    return np.column_stack([r1, r2, r3])


class OrientationEstimator:
    """Orientation of one target from its estimated velocity, with speed hysteresis.

    Below ``speed_on_m_s`` a target that has never moved keeps its preliminary heading t_R;
    once it moves faster than ``speed_on_m_s`` its frame follows the velocity until the speed
    falls below ``speed_off_m_s``, where the last motion frame is held, so that the noisy
    direction of a near-zero velocity does not spin the estimate.  The direction is taken from
    the velocity low-passed with time constant ``smoothing_time_s`` (0: the raw velocity, as in
    the paper), which steadies the heading of a slow target at the cost of a lag in turns.
    """

    def __init__(self, heading_rad: float, speed_on_m_s: float = 0.6, speed_off_m_s: float = 0.3,
                 smoothing_time_s: float = 0.0) -> None:
        if not 0.0 <= speed_off_m_s <= speed_on_m_s:
            msg = f'speed_off_m_s {speed_off_m_s!r} must be in [0, speed_on_m_s={speed_on_m_s!r}]'
            raise PerceptionError(msg)
        if smoothing_time_s < 0.0:
            msg = f'smoothing_time_s {smoothing_time_s!r} must be >= 0'
            raise PerceptionError(msg)
        self.speed_on_m_s = speed_on_m_s
        self.speed_off_m_s = speed_off_m_s
        self.smoothing_time_s = smoothing_time_s
        self.R_wt = yaw_rotation(heading_rad)
        self.following_motion = False
        self._v_smooth: Array | None = None

    def update(self, v_world: Array, dt_s: float = 0.0) -> Array:
        """The target frame R_wt (3, 3) given the estimated velocity (3,) m/s, ``dt_s`` after the last call."""
        v = np.asarray(v_world, dtype=float)
        speed = float(np.linalg.norm(v))
        threshold = self.speed_off_m_s if self.following_motion else self.speed_on_m_s
        self.following_motion = speed > threshold
        if not self.following_motion:
            self._v_smooth = None
            return self.R_wt
        if self._v_smooth is None or self.smoothing_time_s == 0.0:
            self._v_smooth = v.copy()
        else:
            alpha = 1.0 - math.exp(-max(dt_s, 0.0) / self.smoothing_time_s)
            self._v_smooth = self._v_smooth + alpha * (v - self._v_smooth)
        R = rotation_from_velocity(self._v_smooth)
        if R is not None:
            self.R_wt = R
        return self.R_wt


def yaw_of(R_wt: Array) -> float:
    """ENU yaw (rad) of a target frame's forward axis."""
    return math.atan2(float(R_wt[1, 0]), float(R_wt[0, 0]))


def point_world(state: TargetState, spec: TargetSpec, point: str) -> Array:
    """World position (3,) m of the named point ``point`` of a target at ``state``."""
    try:
        offset = spec.points[point]
    except KeyError:
        msg = f'target {spec.name!r} has no point {point!r}; it has {sorted(spec.points)}'
        raise PerceptionError(msg) from None
    return np.asarray(state.p_world + state.R_wt @ np.asarray(offset, dtype=float), dtype=float)
