"""CineMPC: the nonlinear MPC over drone, gimbal and lens that turns a Plan into N-step plans."""

from runtime.mpc.controller import Controller
from runtime.mpc.errors import MpcError
from runtime.mpc.result import COST_TERMS, MpcResult, SolveStatus
from runtime.mpc.solvers import SOLVERS

__all__ = ['COST_TERMS', 'Controller', 'MpcError', 'MpcResult', 'SOLVERS', 'SolveStatus']
