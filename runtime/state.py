"""States exchanged between the loop's stages: the vehicle (drone, gimbal, lens) and targets.

World frame ENU; camera body frame FLU (x along the optical axis); SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class VehicleState:
    """Drone position/velocity, camera orientation and lens intrinsics at one instant."""

    t_s: float
    p_world: Array  # (3,) m
    v_world: Array  # (3,) m/s
    R_wc: Array  # (3, 3) camera body (FLU) to world
    focal_length_m: float
    focus_distance_m: float
    aperture_fnum: float


@dataclass(frozen=True)
class TargetState:
    """Pose of one target's centre at one instant (ground truth or estimate)."""

    name: str
    p_world: Array  # (3,) m
    v_world: Array  # (3,) m/s
    R_wt: Array  # (3, 3) target frame (FLU) to world
    #: Position covariance (3, 3) m² of an estimate; None for ground truth.
    covariance: Array | None = None


@dataclass(frozen=True)
class TargetPrediction:
    """A target over the MPC horizon: N+1 poses at t, t+ΔT, …, t+NΔT."""

    name: str
    p_world: Array  # (N+1, 3) m
    v_world: Array  # (N+1, 3) m/s
    R_wt: Array  # (N+1, 3, 3)
    #: Position covariance of the first pose (3, 3) m², zeros for ground truth.
    covariance: Array | None = None

    @staticmethod
    def constant_velocity(state: TargetState, dt_s: float, steps: int) -> TargetPrediction:
        """Prediction that holds velocity and orientation (perfect knowledge of a steady target)."""
        k = np.arange(steps + 1)[:, None] * dt_s
        return TargetPrediction(
            name=state.name,
            p_world=state.p_world[None, :] + k * state.v_world[None, :],
            v_world=np.repeat(state.v_world[None, :], steps + 1, axis=0),
            R_wt=np.repeat(state.R_wt[None, :, :], steps + 1, axis=0),
        )


def yaw_rotation(yaw_rad: float) -> Array:
    """Rotation about world z (ENU) by ``yaw_rad``."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def camera_rotation(yaw_rad: float, pitch_rad: float) -> Array:
    """R_wc of a level camera with heading ``yaw_rad`` and pitch ``pitch_rad`` (positive looks down)."""
    c, s = np.cos(pitch_rad), np.sin(pitch_rad)
    # Positive pitch about body y (left) turns the optical axis x down toward -z.
    pitch = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return yaw_rotation(yaw_rad) @ pitch
