"""What one MPC solve returns: the N-step plan, per-step cost terms and solver diagnostics."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from runtime.mpc.dynamics import orthonormalize
from runtime.state import VehicleState
from runtime.tick import SolveSummary

Array = NDArray[np.float64]

#: Keys of :attr:`MpcResult.cost_terms`.
COST_TERMS = ('dof', 'im', 'p', 'f', 'total')


class SolveStatus(enum.Enum):
    """Outcome of the NLP solve."""

    SUCCESS = 'success'
    MAX_ITERATIONS = 'max_iterations'
    INFEASIBLE = 'infeasible'
    FAILED = 'failed'


@dataclass(frozen=True)
class MpcResult:
    """The optimal (or fallback) N-step plan at one tick; world ENU, camera body FLU, SI units."""

    status: SolveStatus
    #: True when the plan is not the solver's answer but the previous plan shifted, or a hold.
    fallback: bool
    t_s: Array  # (N+1,) plan time of each step
    p_world: Array  # (N+1, 3) m
    v_world: Array  # (N+1, 3) m/s
    R_wc: Array  # (N+1, 3, 3)
    focal_length_m: Array  # (N+1,)
    focus_distance_m: Array  # (N+1,)
    aperture_fnum: Array  # (N+1,)
    acceleration_world: Array  # (N, 3) m/s²
    omega_body: Array  # (N, 3) rad/s, camera body FLU
    intrinsic_rates: Array  # (N, 3) (m/s, m/s, 1/s) of (f, F, A)
    #: Value of each cost term at each step, in the paper's units (see runtime.mpc.problem).
    cost_terms: dict[str, Array]
    iterations: int
    #: Wall time (s) the controller waited for the solve(s) of this tick.
    solve_time_s: float
    #: The objective of the returned plan (paper units: Σ_{k≥1} J_k plus the input regularisation).
    objective: float = 0.0
    #: The solver's own return status text (e.g. Ipopt's 'Solve_Succeeded').
    solver_message: str = ''
    #: The NLP solver whose answer the plan is ('ipopt' or 'fatrop'; '' for a fallback).
    solved_by: str = ''
    #: Of ``solve_time_s``, the time (s) inside the NLP solvers (the rest: the hop to fatrop's worker).
    solver_time_s: float = 0.0
    #: Name of the sequence active at each step's own time.
    segments: tuple[str, ...] = ()

    @property
    def horizon_steps(self) -> int:
        """N."""
        return len(self.t_s) - 1

    def state_at(self, k: int) -> VehicleState:
        """The planned vehicle state at step ``k`` (R re-orthonormalised against solver tolerance)."""
        return VehicleState(
            t_s=float(self.t_s[k]),
            p_world=self.p_world[k].copy(),
            v_world=self.v_world[k].copy(),
            R_wc=orthonormalize(self.R_wc[k]),
            focal_length_m=float(self.focal_length_m[k]),
            focus_distance_m=float(self.focus_distance_m[k]),
            aperture_fnum=float(self.aperture_fnum[k]),
        )

    def summary(self) -> SolveSummary:
        """The reduced record that ticks, plots and bags keep."""
        return SolveSummary(
            status='fallback' if self.fallback else self.status.value,
            iterations=self.iterations,
            solve_time_s=self.solve_time_s,
            cost_terms={k: float(v[0]) for k, v in self.cost_terms.items()},
            p_world_plan=self.p_world.copy(),
            solved_by=self.solved_by,
        )


__all__ = ['COST_TERMS', 'MpcResult', 'SolveStatus']
