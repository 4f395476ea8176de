"""The 'fast' path: fatrop, and Ipopt for the ticks fatrop fails or does not finish in its budget."""

from __future__ import annotations

import time
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from benchmarks.mpc import predictions, start_vehicle
from runtime.mpc import Controller, SolveStatus
from runtime.mpc import dynamics as dyn
from runtime.mpc.solvers import FATROP_COLD_BUDGET_S, SolveOutput, _BufferedNlpsol
from runtime.mpc.worker import SolveWorker
from tests.plans import cowboy_shot_plan


def _never_returns(*_args: object) -> None:
    time.sleep(60.0)


def _fails_at_once(w0: np.ndarray, *_rest: object) -> SolveOutput:
    return SolveOutput(w=np.asarray(w0), status=SolveStatus.FAILED, iterations=7, message='SOLVER_RET_UNKNOWN',
                       wall_time_s=0.01, solved_by='fatrop', solver_time_s=0.01)


def _fast_controller_whose_fatrop_runs(fn, timeout_s: float):
    plan = cowboy_shot_plan()
    ctrl = Controller(plan, solver='fast')
    for path in ctrl._paths.values():
        path._worker.close()
        path._worker = SolveWorker(fn, timeout_s)
    return plan, ctrl


def test_fatrop_answers_the_fast_paths_ticks():
    plan = cowboy_shot_plan()
    res = Controller(plan, solver='fast').step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    assert res.status is SolveStatus.SUCCESS and res.solved_by == 'fatrop'


def test_a_cold_fatrop_solve_that_never_returns_is_redone_by_ipopt_after_the_cold_budget():
    plan, ctrl = _fast_controller_whose_fatrop_runs(_never_returns, timeout_s=0.2)
    reference = Controller(plan, solver='ipopt').step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    res = ctrl.step(0.0, start_vehicle(plan), predictions(plan, 0.0))  # the first tick starts cold
    assert res.status is SolveStatus.SUCCESS and not res.fallback
    assert res.solved_by == 'ipopt'
    assert f'no answer within {FATROP_COLD_BUDGET_S:g} s' in res.solver_message
    assert res.objective == pytest.approx(reference.objective, rel=1e-6)
    assert res.solve_time_s >= FATROP_COLD_BUDGET_S


def test_a_warm_fatrop_solve_that_never_returns_is_redone_by_ipopt_after_the_worker_limit():
    plan = cowboy_shot_plan()
    ctrl = Controller(plan, solver='fast')
    first = ctrl.step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    assert first.solved_by == 'fatrop'
    for path in ctrl._paths.values():
        path._worker.close()
        path._worker = SolveWorker(_never_returns, 0.2)
    res = ctrl.step(0.3, first.state_at(1), predictions(plan, 0.3))
    assert res.status is SolveStatus.SUCCESS and res.solved_by == 'ipopt'
    assert 'no answer within 0.2 s' in res.solver_message
    assert 0.2 <= res.solve_time_s < FATROP_COLD_BUDGET_S


def test_a_failed_fatrop_solve_is_redone_by_ipopt_and_counts_both_solvers_iterations():
    plan, ctrl = _fast_controller_whose_fatrop_runs(_fails_at_once, timeout_s=5.0)
    reference = Controller(plan, solver='ipopt').step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    res = ctrl.step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    assert res.status is SolveStatus.SUCCESS and res.solved_by == 'ipopt'
    assert res.solver_message.startswith('fatrop: SOLVER_RET_UNKNOWN; ipopt: Solve_Succeeded')
    assert res.iterations == 7 + reference.iterations
    assert res.objective == pytest.approx(reference.objective, rel=1e-6)


def _structure(lbw: np.ndarray, ubw: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> list[np.ndarray]:
    """What fatrop's solver is built for: which variables and rows are fixed, and which bounds finite."""
    return [lbw == ubw, np.isfinite(lbw), np.isfinite(ubw), lbg == ubg, np.isfinite(lbg), np.isfinite(ubg)]


@pytest.mark.parametrize('p_world', [(3.0, -12.0, 2.0), (3.0, -12.0, 0.3), (0.0, -1.2, 0.9)],
                         ids=['free', 'under-the-geofence-floor', 'inside-d_min'])
def test_relaxed_bounds_keep_the_structure_fatrops_solver_was_built_for(p_world):
    # CasADi 3.8.2 keeps fatrop's solver between calls and rebuilds it when a stage's count of
    # fixed or bounded entries changes; the rebuilt solver drops the options (mu_init back to 0.1:
    # a warm tick of the benchmark took 29 iterations instead of 2).
    plan = cowboy_shot_plan()
    ctrl = Controller(plan, solver='fast')
    problem = ctrl._problems[ctrl._window_of[0]]
    veh = replace(start_vehicle(plan), p_world=np.array(p_world))
    x_init = dyn.pack_state(veh.p_world, veh.v_world, veh.R_wc, veh.focal_length_m, veh.focus_distance_m,
                            veh.aperture_fnum)
    target_p, _ = ctrl._target_params(predictions(plan, 0.0))
    lbg, lbw, ubw = ctrl._relaxed_bounds(problem, x_init, target_p)
    lbw0, ubw0 = problem.bounds_with_initial_state(x_init)
    collision = [row.row for row in problem.collision_rows]
    fence = [row.row for row in problem.fence_rows]
    assert (p_world[2] < 0.5) == np.any(lbw != lbw0) == np.any(lbg[fence] != problem.lbg[fence])
    assert (p_world[1] > -2.0) == np.any(lbg[collision] != problem.lbg[collision])
    for relaxed, built in zip(_structure(lbw, ubw, lbg, problem.ubg),
                              _structure(lbw0, ubw0, problem.lbg, problem.ubg), strict=True):
        np.testing.assert_array_equal(relaxed, built)


def _tiny_nlpsol():
    x = ca.SX.sym('x', 2)
    p = ca.SX.sym('p')
    nlp = {'x': x, 'p': p, 'f': ca.sumsqr(x - p), 'g': x[0] + x[1]}
    return ca.nlpsol('tiny', 'ipopt', nlp, {'print_time': False, 'ipopt.print_level': 0, 'ipopt.sb': 'yes'})


def test_a_buffered_solve_returns_the_keyword_calls_solution_and_stats():
    fn = _tiny_nlpsol()
    args = (np.array([0.0, 0.0]), np.array([2.0]), np.full(2, -np.inf), np.full(2, np.inf), np.array([1.0]),
            np.array([1.0]))
    x, stats = _BufferedNlpsol(fn)(*args)
    reference = fn(x0=args[0], p=args[1], lbx=args[2], ubx=args[3], lbg=args[4], ubg=args[5])
    assert stats['return_status'] == 'Solve_Succeeded'
    np.testing.assert_allclose(x, np.asarray(reference['x']).ravel(), atol=1e-12)
    np.testing.assert_allclose(x, [0.5, 0.5], atol=1e-6)
