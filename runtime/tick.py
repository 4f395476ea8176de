"""What the loop produces every ΔT: the seam that the report, the recorder and replay read."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from runtime.frame import CameraFrame, Detection
from runtime.state import TargetState, VehicleState


@dataclass(frozen=True)
class SolveSummary:
    """The MPC's answer at one tick, reduced to what plots and bags need."""

    status: str  # 'success', 'max_iterations', 'infeasible', 'failed', 'fallback'
    iterations: int
    solve_time_s: float
    #: Value of each cost term (J_DoF, J_im, J_p, J_f, total) at the first horizon step.
    cost_terms: dict[str, float]
    #: Planned drone positions over the horizon (N+1, 3) m, world.
    p_world_plan: NDArray[np.float64]
    #: The NLP solver whose answer this is: 'ipopt' or 'fatrop'; '' for a fallback (or unknown).
    solved_by: str = ''


@dataclass(frozen=True)
class Tick:
    """One control tick: what was measured, estimated, decided and seen."""

    t_s: float
    segment: str
    #: The vehicle as the source reports it at the tick (simulator truth, or telemetry).
    vehicle: VehicleState
    #: Ground truth of the targets when the source knows it (simulator), else empty.
    targets_true: tuple[TargetState, ...]
    #: What the MPC was given (ground truth or perception estimates).
    targets_est: tuple[TargetState, ...]
    solve: SolveSummary | None
    detections: tuple[Detection, ...] = ()
    cine_frame: CameraFrame | None = None
    perception_frame: CameraFrame | None = None
    #: High-rate setpoints sent between this tick and the next (time s, VehicleState-like).
    setpoints: tuple[VehicleState, ...] = field(default=())
    #: Targets whose track was LOST at this tick (the loop held instead of solving).
    lost_targets: tuple[str, ...] = ()
