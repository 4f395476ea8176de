"""Ticks with known geometry for report tests: a camera south of a person, looking north."""

from __future__ import annotations

import math

import numpy as np

from runtime.state import TargetState, VehicleState, camera_rotation, yaw_rotation
from runtime.tick import SolveSummary, Tick

ACTOR_CENTRE = (0.0, 0.0, 0.9)


def actor(heading_rad: float = -math.pi / 2) -> TargetState:
    """The tests.plans person at the origin, standing (centre 0.9 m up), facing ``heading_rad``."""
    return TargetState('actor', np.array(ACTOR_CENTRE), np.zeros(3), yaw_rotation(heading_rad))


def vehicle(t_s: float = 0.0, p=(0.0, -10.0, 0.9), yaw_rad: float = math.pi / 2, pitch_rad: float = 0.0,
            f_m: float = 0.035, F_m: float = 8.0, A: float = 4.0) -> VehicleState:
    """A camera at ``p`` with heading ``yaw_rad`` (default: 10 m south of the actor, looking north)."""
    return VehicleState(t_s, np.array(p, dtype=float), np.zeros(3), camera_rotation(yaw_rad, pitch_rad),
                        f_m, F_m, A)


def solve(time_s: float = 0.05, iterations: int = 10, status: str = 'success',
          solved_by: str = 'ipopt') -> SolveSummary:
    """A solve summary with the given time and status."""
    return SolveSummary(status, iterations, time_s, {'total': 1.0, 'im': 0.5}, np.zeros((6, 3)),
                        solved_by='' if status == 'fallback' else solved_by)


def tick(t_s: float, segment: str, veh: VehicleState | None = None, sol: SolveSummary | None = None,
         truth: bool = True) -> Tick:
    """A tick at plan time ``t_s`` with the actor as ground truth (or as estimate when ``truth`` is False)."""
    tgt = (actor(),)
    return Tick(t_s=t_s, segment=segment, vehicle=veh or vehicle(t_s),
                targets_true=tgt if truth else (), targets_est=tgt, solve=sol or solve())
