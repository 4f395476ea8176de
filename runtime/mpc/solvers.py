"""NLP solver paths: 'ipopt' (the paper's choice, the reference) and 'fast' (fatrop, rescued by Ipopt).

Both solve the same :class:`runtime.mpc.problem.Problem` to the same tolerance (1e-6); a path is
created once per problem and called every tick with the parameters and a warm start (the
previous solution shifted by one step).

'fast' is fatrop, an interior-point method like Ipopt whose linear algebra is a Riccati
recursion over the stages; CasADi detects the stage structure (the variables and constraints
are ordered stage by stage, see ``problem.py``).  Started from the shifted solution, both paths
use a small initial barrier parameter (see :data:`_WARM_IPOPT`, :data:`_WARM_FATROP`); a cold start
(first tick, after a reset or a fallback) uses the defaults.  fatrop can fail on states where
Ipopt converges, and its inertia correction has no limit: fatrop 1.1.8 retries the search
direction with a larger (or, for a rank-deficient Jacobian, the same) regularisation until the
factorisation succeeds, and never returned on examples/e5_focus_pull.yaml.  The two causes found
there are removed in ``problem.py`` (a fixed intrinsic's repeated equality rows; the speed row's
scaling at a 1 mm/s bound), but a C loop cannot be interrupted inside the process (a thread stuck
in C cannot be stopped), so a fatrop solve runs in a forked worker (``runtime.mpc.worker``) with a
budget of :data:`FATROP_BUDGET_S`; when it fails or runs out of time, Ipopt solves the same tick
from the same initial guess.  On the benchmark scenarios (``benchmarks/mpc.py``) 'fast' reaches Ipopt's
optimum (objective within 3e-4 relative) in 0.25–0.57 of Ipopt's time.

CasADi 3.8.2 keeps fatrop's solver from call to call and rebuilds it when a stage's count of fixed
(lb = ub) or bounded entries changes; the rebuilt solver runs without the options given here
(mu_init back to 0.1).  The controller's bound relaxations therefore move bounds but never fix,
free or unbound one.

Alternatives that were measured: ``sqpmethod`` with ``qrqp`` or fatrop's QP interface (stopped in
the first QP; with regularisation it converged linearly, 50 iterations); a Gauss-Newton SQP with
hpipm (one QP takes 11 interior-point iterations, ~2.4 ms at N = 20 with 3 targets, and 2–3 SQP
iterations a tick: slower than fatrop).  CasADi's JIT of the NLP functions is an option of the
controller (``native``, see ``runtime.mpc.native``): it compiles the warm-start solver.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import casadi as ca
import numpy as np

from runtime.mpc.errors import MpcError
from runtime.mpc.native import NlpsolRecipe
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
    status: SolveStatus
    iterations: int
    message: str
    wall_time_s: float
    #: The NLP solver whose answer this is: 'ipopt' or 'fatrop'.
    solved_by: str
    #: Of ``wall_time_s``, the time inside the NLP solver calls (the rest: the hop to fatrop's worker).
    solver_time_s: float


#: Barrier settings when the initial guess is the previous solution shifted: a small barrier
#: parameter (and, for Ipopt, bound push) keeps the interior-point method near the warm start;
#: the default mu_init 0.1 throws the warm start away.  fatrop, 3 targets, N = 20, on 57 ticks
#: recorded from benchmarks/mpc.py: mu_init 1e-5 takes 8.2 iterations a tick, 1e-7 takes 2.5 and
#: 1e-8 3.3, to the same optimum (objective within 5e-4 of Ipopt's at tol 1e-9).  Smaller values
#: make fatrop fail more often on hard ticks of the examples (E5, before its fixes in problem.py:
#: 3 failed solves of 96 at 1e-5, 8 at 1e-7), which the Ipopt rescue absorbs.  fatrop keeps its
#: default bound push (1e-2), which moves the warm start away from the bounds it touches: at 1e-8,
#: as for Ipopt, the benchmark's 3 targets at N = 20 took 2.6 iterations a tick instead of 3.1
#: (p50 unchanged at 2), but E4 with its active collision bound took 51 instead of 19 (truth;
#: images 72 against 52) and E6 58 instead of 51; 1e-4 and 1e-6 fall in between.  Capping the warm
#: solve at 50 iterations (instead of 200) would hand 61 of E1's 240 ticks (image perception) to
#: Ipopt instead of 12.
_WARM_IPOPT = {'ipopt.mu_init': 1e-6, 'ipopt.bound_push': 1e-8, 'ipopt.bound_frac': 1e-8}
_WARM_FATROP = {'mu_init': 1e-7}
#: Wall-time budget (s) of one warm fatrop solve on the 'fast' path before Ipopt takes the tick
#: over: about five times fatrop's p99 at N = 20, a third of a 0.3 s tick.
FATROP_BUDGET_S = 0.1
#: The same for a cold solve (first tick, after a reset or a fallback): at N = 20 it takes 40–90 ms
#: (86 ms on the benchmark's first 1-target tick), and on a slow run it passed 0.1 s, so that
#: Ipopt's cold rescue made that tick 305 ms.
FATROP_COLD_BUDGET_S = 0.3


class _BufferedNlpsol:
    """An nlpsol evaluated on NumPy arrays bound once (CasADi's ``Function.buffer``).

    A keyword call converts every argument to a DM and every output back, about 70 ns an entry:
    at 3 targets and N = 20 that call costs 0.9 ms a tick beyond fatrop's own time, this one
    0.33 ms.  Only the solution x is written out; the dual warm starts lam_x0, lam_g0 stay 0,
    as in a keyword call that leaves them out.  The evaluation releases the GIL but takes it back from time to time, so a thread
    that keeps Python busy meanwhile slows the solve down (a fatrop solve went from 2.8 to 95 ms
    next to one spinning thread; a thread that sleeps between its work, as I/O does, cost
    nothing measurable).  The runtime starts no such thread, and fatrop runs in its worker.
    """

    def __init__(self, fn: ca.Function) -> None:
        self._buffer, self._evaluate = fn.buffer()
        self._args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        for i, arg in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(arg))
        self._x = np.zeros(fn.nnz_out('x'))
        self._buffer.set_res(fn.index_out('x'), memoryview(self._x))
        self._slots = [self._args[fn.index_in(name)] for name in ('x0', 'p', 'lbx', 'ubx', 'lbg', 'ubg')]

    def __call__(self, *values: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        """(x, stats) of one solve from (x0, p, lbx, ubx, lbg, ubg)."""
        for slot, value in zip(self._slots, values, strict=True):
            slot[:] = value
        self._evaluate()
        return self._x.copy(), self._buffer.stats()


def nlpsol_options(problem: Problem, solver: str, max_cpu_time_s: float) -> tuple[str, dict[str, Any], dict[str, Any]]:
    """(CasADi plugin, cold-start options, warm-start options) of a path's NLP solver."""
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
        return 'ipopt', opts, {**opts, **_WARM_IPOPT}
    fatrop = {'print_level': 0, 'max_iter': 200, 'tol': 1e-6}
    opts = {'print_time': False, 'structure_detection': 'auto', 'equality': problem.equality}
    return 'fatrop', {**opts, 'fatrop': fatrop}, {**opts, 'fatrop': {**fatrop, **_WARM_FATROP}}


def warm_recipe(problem: Problem, solver: str, max_cpu_time_s: float) -> NlpsolRecipe:
    """The warm-start nlpsol of a path, the one that solves nearly every tick."""
    plugin, _, warm = nlpsol_options(problem, solver, max_cpu_time_s)
    return NlpsolRecipe(f'mpc_{plugin}_warm', plugin, problem.nlp, warm)


class SolverPath:
    """The CasADi nlpsols of one problem on one path: a cold-start and a warm-start configuration."""

    def __init__(self, problem: Problem, solver: str, max_cpu_time_s: float,
                 warm_nlpsol: ca.Function | None = None) -> None:
        """Create the nlpsols (no graph is built after this).

        ``warm_nlpsol`` replaces the warm-start one, e.g. by its native build (``runtime.mpc.native``).
        """
        if solver not in SOLVERS:
            msg = f'unknown solver {solver!r}, expected one of {SOLVERS!r}'
            raise MpcError(msg)
        self.problem = problem
        self.kind = solver
        self.max_cpu_time_s = max_cpu_time_s
        self._worker: SolveWorker | None = None
        self._rescue: SolverPath | None = None
        plugin, cold, _ = nlpsol_options(problem, solver, max_cpu_time_s)
        self._cold = _BufferedNlpsol(ca.nlpsol(f'mpc_{plugin}', plugin, problem.nlp, cold))
        if warm_nlpsol is None:
            recipe = warm_recipe(problem, solver, max_cpu_time_s)
            warm_nlpsol = ca.nlpsol(recipe.name, recipe.plugin, recipe.nlp, recipe.options)
        self._warm = _BufferedNlpsol(warm_nlpsol)
        if solver == 'fast':
            self._worker = SolveWorker(self._solve_here, min(FATROP_BUDGET_S, max_cpu_time_s))
            self._cold_budget_s = min(FATROP_COLD_BUDGET_S, max_cpu_time_s)
            self._rescue = SolverPath(problem, 'ipopt', max_cpu_time_s)

    def prepare(self) -> None:
        """A solve follows soon: wake fatrop's worker now, while the caller builds the parameters."""
        if self._worker is not None:
            self._worker.wake()

    def solve(self, w0: np.ndarray, params: np.ndarray, lbg: np.ndarray, lbw: np.ndarray, ubw: np.ndarray,
              warm: bool = False) -> SolveOutput:
        """Solve from the initial guess ``w0`` (``warm``: the previous solution shifted).

        ``lbw``/``ubw`` fix x_0 (see ``Problem.bounds_with_initial_state``); the bounds may be the
        problem's own or relaxed ones for this tick.  On the 'fast' path a fatrop solve that fails
        or outlasts :data:`FATROP_BUDGET_S` (cold: :data:`FATROP_COLD_BUDGET_S`) is redone by Ipopt;
        the wall time counts both, and the pipe to fatrop's worker process.
        """
        if self._worker is None or self._rescue is None:
            return self._solve_here(w0, params, lbg, lbw, ubw, warm)
        budget_s = self._worker.timeout_s if warm else self._cold_budget_s
        t0 = time.perf_counter()  # the pipe to the worker counts
        try:
            out: SolveOutput = self._worker.call(w0, params, lbg, lbw, ubw, warm, timeout_s=budget_s)
        except SolveTimeout as exc:
            reason, iterations, in_solver = f'fatrop: {exc}', 0, budget_s
        else:
            if out.status is SolveStatus.SUCCESS:
                return replace(out, wall_time_s=time.perf_counter() - t0)
            reason, iterations, in_solver = f'fatrop: {out.message}', out.iterations, out.solver_time_s
        spent = time.perf_counter() - t0
        rescue = self._rescue.solve(w0, params, lbg, lbw, ubw, warm)
        return replace(rescue, iterations=iterations + rescue.iterations, wall_time_s=spent + rescue.wall_time_s,
                       solver_time_s=in_solver + rescue.solver_time_s, message=f'{reason}; ipopt: {rescue.message}')

    def _solve_here(self, w0: np.ndarray, params: np.ndarray, lbg: np.ndarray, lbw: np.ndarray, ubw: np.ndarray,
                    warm: bool) -> SolveOutput:
        """One solve in this process."""
        fn = self._warm if warm else self._cold
        t0 = time.perf_counter()
        w, stats = fn(w0, params, lbw, ubw, lbg, self.problem.ubg)
        wall = time.perf_counter() - t0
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
            w=w,
            status=status,
            iterations=int(stats.get('iter_count', 0)),
            message=message,
            wall_time_s=wall,
            solver_time_s=wall,
            solved_by='ipopt' if self.kind == 'ipopt' else 'fatrop',
        )


__all__ = ['FATROP_BUDGET_S', 'FATROP_COLD_BUDGET_S', 'SOLVERS', 'SolveOutput', 'SolverPath', 'nlpsol_options',
           'warm_recipe']
