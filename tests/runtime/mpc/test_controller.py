"""Controller contract: inputs checked, failures degrade to a finite, continuous fallback."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from benchmarks.mpc import predictions, start_vehicle, three_target_plan
import runtime.mpc.problem as problem
from runtime.mpc import Controller, MpcError, SolveStatus
from runtime.state import TargetPrediction
from tests.plans import cowboy_shot_plan


def test_missing_target_prediction_is_an_error():
    plan = cowboy_shot_plan()
    with pytest.raises(MpcError, match="'actor'"):
        Controller(plan).step(0.0, start_vehicle(plan), {})


def test_prediction_with_the_wrong_horizon_is_an_error():
    plan = cowboy_shot_plan()
    pred = predictions(plan, 0.0)['actor']
    short = TargetPrediction('actor', pred.p_world[:3], pred.v_world[:3], pred.R_wt[:3])
    with pytest.raises(MpcError, match=r'\(6, 3\)'):
        Controller(plan).step(0.0, start_vehicle(plan), {'actor': short})


def test_non_finite_vehicle_state_is_an_error():
    plan = cowboy_shot_plan()
    veh = replace(start_vehicle(plan), p_world=np.array([np.nan, 0.0, 2.0]))
    with pytest.raises(MpcError, match='not finite'):
        Controller(plan).step(0.0, veh, predictions(plan, 0.0))


def _lens_out_of_range():
    # The lens reports 10 mm, below the 15 mm minimum: 7 mm/s cannot reach it within one step.
    plan = cowboy_shot_plan()
    veh = replace(start_vehicle(plan), focal_length_m=0.010, v_world=np.array([0.0, 0.5, 0.0]))
    return plan, veh


def test_drone_measured_under_the_geofence_floor_climbs_back_instead_of_failing():
    plan = cowboy_shot_plan()
    veh = replace(start_vehicle(plan), p_world=np.array([3.0, -12.0, 0.3]))  # floor at 0.5 m
    res = Controller(plan).step(0.0, veh, predictions(plan, 0.0))
    assert res.status is SolveStatus.SUCCESS and not res.fallback
    assert res.p_world[-1, 2] > 0.5


def test_a_slow_drone_measured_under_the_geofence_floor_is_asked_only_for_what_it_can_climb():
    # At 2 cm/s (braking takes 6 mm: no terminal geofence rows) the drone climbs at most 6 mm a
    # step, so 1 cm under the floor it cannot be back above it at step 1.
    plan = cowboy_shot_plan()
    plan = replace(plan, drone=replace(plan.drone, velocity_max_m_s=0.02))
    veh = replace(start_vehicle(plan), p_world=np.array([3.0, -12.0, 0.49]))
    res = Controller(plan).step(0.0, veh, predictions(plan, 0.0))
    assert res.status is SolveStatus.SUCCESS and not res.fallback
    assert np.all(np.diff(res.p_world[:, 2]) > 0.0)
    assert res.p_world[-1, 2] >= 0.5


def test_drone_diving_too_fast_to_stop_above_the_floor_brakes_instead_of_failing():
    # 1.13 m/s down at 1.09 m: braking at 1 m/s² stops at 0.45 m, under the 0.5 m floor.
    plan = cowboy_shot_plan()
    veh = replace(start_vehicle(plan), p_world=np.array([3.0, -12.0, 1.09]), v_world=np.array([0.0, 0.0, -1.13]))
    res = Controller(plan).step(0.0, veh, predictions(plan, 0.0))
    assert res.status is SolveStatus.SUCCESS and not res.fallback
    assert res.p_world[:, 2].min() >= 1.09 - 1.13**2 / 2.0 - 1e-3
    assert res.v_world[-1, 2] > -1e-3  # stopped or climbing at the end of the horizon


def test_drone_found_inside_d_min_is_steered_out_instead_of_failing():
    plan = cowboy_shot_plan()
    veh = replace(start_vehicle(plan), p_world=np.array([0.0, -1.2, 0.9]))  # 1.2 m from the actor, d_min 2 m
    res = Controller(plan).step(0.0, veh, predictions(plan, 0.0))
    assert res.status is SolveStatus.SUCCESS and not res.fallback
    d = np.linalg.norm(res.p_world - np.array([0.0, 0.0, 0.9]), axis=1)
    assert d[-1] > d[0] + 0.2


def test_infeasible_solve_reports_its_status_and_falls_back():
    plan, veh = _lens_out_of_range()
    res = Controller(plan).step(0.0, veh, predictions(plan, 0.0))
    assert res.fallback
    assert res.status is not SolveStatus.SUCCESS
    assert res.summary().status == 'fallback'
    assert res.solved_by == ''


def test_fallback_without_a_previous_plan_brakes_from_the_current_state():
    plan, veh = _lens_out_of_range()
    res = Controller(plan).step(0.0, veh, predictions(plan, 0.0))
    np.testing.assert_allclose(res.p_world[0], veh.p_world)
    np.testing.assert_allclose(res.v_world[0], veh.v_world)
    # 0.5 m/s braked at up to 1 m/s²: at rest after one step of 0.3 s, and then holding.
    np.testing.assert_allclose(res.v_world[-1], 0.0, atol=1e-12)
    assert np.abs(res.acceleration_world).max() <= plan.drone.acceleration_max_m_s2
    np.testing.assert_allclose(res.omega_body, 0.0)


def test_fallback_plan_is_finite():
    plan, veh = _lens_out_of_range()
    res = Controller(plan).step(0.0, veh, predictions(plan, 0.0))
    for a in (res.p_world, res.v_world, res.R_wc, res.focal_length_m, res.acceleration_world):
        assert np.all(np.isfinite(a))
    assert all(np.all(np.isfinite(v)) for v in res.cost_terms.values())


def test_fallback_after_a_good_tick_replays_the_previous_plan_from_the_current_state():
    plan = cowboy_shot_plan()
    ctrl = Controller(plan)
    veh = start_vehicle(plan)
    good = ctrl.step(0.0, veh, predictions(plan, 0.0))
    assert not good.fallback
    moved = good.state_at(1)
    # The next tick is infeasible (the lens reported out of its range): the previous plan is
    # replayed from the reported state.
    moved = replace(moved, focal_length_m=0.010)
    res = ctrl.step(0.3, moved, predictions(plan, 0.3))
    assert res.fallback
    np.testing.assert_allclose(res.p_world[0], moved.p_world)
    np.testing.assert_allclose(res.acceleration_world[:-1], good.acceleration_world[1:], atol=1e-12)


def test_summary_reports_first_step_costs_and_the_planned_path():
    plan = cowboy_shot_plan()
    res = Controller(plan).step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    s = res.summary()
    assert s.status == 'success' and s.iterations == res.iterations
    assert s.cost_terms['im'] == pytest.approx(res.cost_terms['im'][0])
    assert set(s.cost_terms) == {'dof', 'im', 'p', 'f', 'total'}
    assert s.p_world_plan.shape == (plan.controller.horizon_steps + 1, 3)


def test_both_solver_paths_answer_the_same_first_tick():
    plan = cowboy_shot_plan()
    a = Controller(plan, solver='ipopt').step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    b = Controller(plan, solver='fast').step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    assert b.objective == pytest.approx(a.objective, rel=1e-3)
    np.testing.assert_allclose(b.p_world, a.p_world, atol=1e-3)


def test_both_solver_paths_agree_on_a_20_step_horizon_with_three_targets():
    plan = three_target_plan(horizon=20)
    a = Controller(plan, solver='ipopt').step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    b = Controller(plan, solver='fast').step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    assert a.status is SolveStatus.SUCCESS and b.status is SolveStatus.SUCCESS
    assert b.objective == pytest.approx(a.objective, rel=1e-3)


@pytest.mark.parametrize('solver', ['ipopt', 'fast'])
def test_initial_state_as_a_parameter_gives_the_plan_of_a_fixed_decision_variable(monkeypatch, solver):
    plan = cowboy_shot_plan()
    monkeypatch.setattr(problem, 'LIFT_INITIAL_STATE', True)
    lifted_ctrl = Controller(plan, solver=solver)
    assert next(iter(lifted_ctrl._problems.values())).lifted_initial_state
    lifted = lifted_ctrl.step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    monkeypatch.setattr(problem, 'LIFT_INITIAL_STATE', False)
    ctrl = Controller(plan, solver=solver)
    assert not next(iter(ctrl._problems.values())).lifted_initial_state
    res = ctrl.step(0.0, start_vehicle(plan), predictions(plan, 0.0))
    assert res.objective == pytest.approx(lifted.objective, rel=1e-4)
    np.testing.assert_allclose(res.p_world, lifted.p_world, atol=1e-4)
