"""NLP solver paths: 'ipopt' (the paper's choice, the reference) and 'fast' (fatrop).

Both solve the same :class:`runtime.mpc.problem.Problem` to the same tolerance (1e-6); a path is
created once per problem and called every tick with the parameters and a warm start (the
previous solution shifted by one step).

'fast' is fatrop, an interior-point method like Ipopt whose linear algebra is a Riccati
recursion over the stages; CasADi detects the stage structure (the variables and constraints
are ordered stage by stage, see ``problem.py``).  Started from the shifted solution, both paths use a
small initial barrier parameter (Ipopt mu_init 1e-6 with bound_push 1e-8, fatrop mu_init 1e-5:
the default mu_init 0.1 throws the warm start away and costs about twice the iterations); a cold
start (first tick, after a reset or a fallback) uses the defaults.  On the benchmark scenarios (``benchmarks/mpc.py``) it reaches
Ipopt's optimum (objective within 1e-4 relative) in about half Ipopt's time.  Alternatives that
were measured: ``sqpmethod`` with ``qrqp`` (eigen-clip convexification) or with fatrop's QP
interface stopped in the first QP, with regularisation it converged linearly (50 iterations);
CasADi's JIT of the NLP functions makes fatrop ~2.5× faster per tick but takes ~60 s of C
compilation per plan window at N = 20, too slow for a tool that compiles a plan and flies it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from runtime.mpc.errors import MpcError
from runtime.mpc.problem import Problem
from runtime.mpc.result import SolveStatus
from runtime.mpc.worker import SolveTimeout, SolveWorker

SOLVERS = ('ipopt', 'fast')

_IPOPT_STATUS = {
    'Solve_Succeeded': SolveStatus.SUCCESS,
    'Solved_To_Acceptable_Level': SolveStatus.SUCCESS,
    'Maximum_Iterations_Exceeded': SolveStatus.MAX_ITERATIONS,
    'Maximum_CpuTime_Exceeded': SolveStatus.MAX_ITERATIONS,
    'Maximum_WallTime_Exceeded': SolveStatus.MAX_ITERATIONS,
    'Infeasible_Problem_Detected': SolveStatus.INFEASIBLE,
    'Restoration_Failed': SolveStatus.INFEASIBLE,
}


@dataclass(frozen=True)
class SolveOutput:
    """Raw answer of one solve."""

    w: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    status: SolveStatus
    iterations: int
    message: str
    wall_time_s: float


#: Barrier settings when the initial guess is the previous solution shifted: a small barrier
#: parameter (and, for Ipopt, bound push) keeps the interior-point method near the warm start.
#: fatrop keeps its default bound push: with bound_push ≤ 1e-4 (or mu_init 1e-6) it entered its
#: restoration phase and never returned more often (examples/e5_focus_pull.yaml).  Known issue:
#: fatrop (CasADi 3.8.2) can still hang inside one solve on some states of that example, with any
#: mu_init tried (1e-5 … 0.1); the call cannot be interrupted in-process, so 'fast' solves in a
#: forked worker (runtime.mpc.worker) that is replaced when it does not answer within the tick's
#: CPU budget; that tick then fails over to the controller's fallback.
_WARM_IPOPT = {'ipopt.mu_init': 1e-6, 'ipopt.bound_push': 1e-8, 'ipopt.bound_frac': 1e-8}
_WARM_FATROP = {'mu_init': 1e-5}


class SolverPath:
    """The CasADi nlpsols of one problem on one path: a cold-start and a warm-start configuration."""

    def __init__(self, problem: Problem, solver: str, max_cpu_time_s: float) -> None:
        """Create the nlpsols (no graph is built after this)."""
        if solver not in SOLVERS:
            msg = f'unknown solver {solver!r}, expected one of {SOLVERS!r}'
            raise MpcError(msg)
        self.problem = problem
        self.kind = solver
        if solver == 'ipopt':
            opts: dict[str, Any] = {
                'print_time': False,
                'ipopt.print_level': 0,
                'ipopt.sb': 'yes',
                'ipopt.max_cpu_time': max_cpu_time_s,
                'ipopt.max_iter': 200,
                'ipopt.tol': 1e-6,
                'ipopt.acceptable_tol': 1e-4,
                'ipopt.acceptable_iter': 5,
            }
            self._cold = ca.nlpsol('mpc_ipopt', 'ipopt', problem.nlp, opts)
            self._warm = ca.nlpsol('mpc_ipopt_warm', 'ipopt', problem.nlp, {**opts, **_WARM_IPOPT})
        else:
            fatrop = {'print_level': 0, 'max_iter': 200, 'tol': 1e-6}
            opts = {'print_time': False, 'structure_detection': 'auto', 'equality': problem.equality}
            self._cold = ca.nlpsol('mpc_fatrop', 'fatrop', problem.nlp, {**opts, 'fatrop': fatrop})
            self._warm = ca.nlpsol('mpc_fatrop_warm', 'fatrop', problem.nlp,
                                   {**opts, 'fatrop': {**fatrop, **_WARM_FATROP}})
        self.max_cpu_time_s = max_cpu_time_s
        self._worker = SolveWorker(self._solve_here, max_cpu_time_s) if solver == 'fast' else None

    def solve(self, w0: np.ndarray, params: np.ndarray, lbg: np.ndarray, lbw: np.ndarray, ubw: np.ndarray,
              warm: bool = False) -> SolveOutput:
        """Solve from the initial guess ``w0`` (``warm``: the previous solution shifted).

        ``lbw``/``ubw`` fix x_0 (see ``Problem.bounds_with_initial_state``); the bounds may be the
        problem's own or relaxed ones for this tick.  A 'fast' solve that does not return within
        the CPU budget is reported as FAILED.
        """
        if self._worker is None:
            return self._solve_here(w0, params, lbg, lbw, ubw, warm)
        try:
            out: SolveOutput = self._worker.call(w0, params, lbg, lbw, ubw, warm)
        except SolveTimeout as exc:
            return SolveOutput(w=np.asarray(w0, float), lam_g=np.zeros(len(lbg)), lam_x=np.zeros(len(w0)),
                               status=SolveStatus.FAILED, iterations=0, message=f'fatrop: {exc}',
                               wall_time_s=self.max_cpu_time_s)
        return out

    def _solve_here(self, w0: np.ndarray, params: np.ndarray, lbg: np.ndarray, lbw: np.ndarray, ubw: np.ndarray,
                    warm: bool) -> SolveOutput:
        """One solve in this process."""
        fn = self._warm if warm else self._cold
        pb = self.problem
        t0 = time.perf_counter()
        sol = fn(x0=w0, p=params, lbx=lbw, ubx=ubw, lbg=lbg, ubg=pb.ubg)
        wall = time.perf_counter() - t0
        stats = fn.stats()
        if self.kind == 'ipopt':
            message = str(stats.get('return_status', ''))
            status = _IPOPT_STATUS.get(message, SolveStatus.FAILED)
        else:
            message = str(stats.get('unified_return_status', stats.get('return_status', '')))
            if stats.get('success', False):
                status = SolveStatus.SUCCESS
            elif 'MAX_ITER' in message.upper():
                status = SolveStatus.MAX_ITERATIONS
            elif 'INFEASIBLE' in message.upper():
                status = SolveStatus.INFEASIBLE
            else:
                status = SolveStatus.FAILED
        return SolveOutput(
            w=np.asarray(sol['x'], float).ravel(),
            lam_g=np.asarray(sol['lam_g'], float).ravel(),
            lam_x=np.asarray(sol['lam_x'], float).ravel(),
            status=status,
            iterations=int(stats.get('iter_count', 0)),
            message=message,
            wall_time_s=wall,
        )


__all__ = ['SOLVERS', 'SolveOutput', 'SolverPath']
