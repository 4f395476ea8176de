"""The NLP's pieces: desired viewpoint, occluders, bounds, and one graph per segment window."""

from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from runtime.mpc import Controller, MpcError
from runtime.mpc import dynamics as dyn
from runtime.mpc.problem import bounds, build_problem, occluders, occlusion_pairs, viewpoint_rotation_tc
from runtime.state import yaw_rotation
from shotlang.plan import IntrinsicLimits
from tests.plans import cowboy_shot_plan, dolly_zoom_plan


def test_viewpoint_in_front_looks_back_along_the_target_forward_axis():
    R = viewpoint_rotation_tc(0.0, 0.0)
    np.testing.assert_allclose(R[:, 0], [-1.0, 0.0, 0.0], atol=1e-15)  # optical axis
    np.testing.assert_allclose(R[:, 2], [0.0, 0.0, 1.0], atol=1e-15)  # camera up = target up


def test_viewpoint_on_the_left_at_30_degrees_elevation_looks_down_and_right():
    R = viewpoint_rotation_tc(math.pi / 2, math.pi / 6)
    # Camera on the target's left (+y), above it: it looks along −y and down by 30°.
    np.testing.assert_allclose(R[:, 0], [0.0, -math.cos(math.pi / 6), -0.5], atol=1e-12)
    assert R[2, 1] == pytest.approx(0.0)  # level horizon
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_desired_camera_for_a_south_facing_actor_seen_from_the_front_looks_north():
    R_wc = yaw_rotation(-math.pi / 2) @ viewpoint_rotation_tc(0.0, 0.0)
    np.testing.assert_allclose(R_wc[:, 0], [0.0, 1.0, 0.0], atol=1e-12)


def test_gimbal_pitch_range_bounds_the_optical_axis_z_component():
    lbx, ubx, _, _ = bounds(cowboy_shot_plan())
    # pitch in [−45°, 60°] (positive down) ⇔ R[2, 0] = −sin(pitch) in [−sin 60°, sin 45°].
    assert lbx[dyn.R20] == pytest.approx(-math.sin(math.radians(60)))
    assert ubx[dyn.R20] == pytest.approx(math.sin(math.radians(45)))


def fixed_aperture_plan():
    plan = cowboy_shot_plan()
    return replace(plan, camera=replace(plan.camera, aperture_fnum=IntrinsicLimits(2.8, 2.8, 0.0, 2.8)))


def fixed_gimbal_plan():
    plan = cowboy_shot_plan()
    return replace(plan, drone=replace(plan.drone, gimbal_rate_max_rad_s=0.0, gimbal_pitch_min_rad=0.0,
                                       gimbal_pitch_max_rad=0.0))


def test_a_fixed_intrinsic_is_held_by_a_zero_rate_not_by_a_state_bound():
    lbx, ubx, lbu, ubu = bounds(fixed_aperture_plan())
    assert (lbx[dyn.APERTURE], ubx[dyn.APERTURE]) == (-math.inf, math.inf)
    assert (lbu[dyn.NU - 1], ubu[dyn.NU - 1]) == (0.0, 0.0)


def test_a_gimbal_with_rate_0_bounds_neither_pitch_nor_roll():
    lbx, ubx, lbu, ubu = bounds(fixed_gimbal_plan())
    assert np.all(np.isinf(lbx[dyn.R])) and np.all(np.isinf(ubx[dyn.R]))
    assert np.all(lbu[dyn.OMEGA] == 0.0) and np.all(ubu[dyn.OMEGA] == 0.0)


@pytest.mark.parametrize('make_plan', [fixed_aperture_plan, fixed_gimbal_plan])
def test_the_equality_rows_fatrop_sees_have_full_rank(make_plan):
    # fatrop turns every variable with lb = ub into an equality row beside the dynamics; the rows
    # must stay independent or its factorisation cannot be regularised.
    plan = make_plan()
    problem = build_problem(plan, (0,))
    x_init = dyn.pack_state(np.array(plan.drone.start_position_world), np.zeros(3), np.eye(3), 35e-3, 8.0, 2.8)
    lbw, ubw = problem.bounds_with_initial_state(x_init)
    w, g = problem.nlp['x'], problem.nlp['g']
    jac = ca.Function('jac_g', [w, problem.nlp['p']], [ca.jacobian(g, w)])
    n_p = problem.nlp['p'].numel()
    J = np.asarray(jac(np.random.default_rng(0).normal(size=w.numel()), np.ones(n_p)), float)
    rows = np.vstack([J[np.asarray(problem.equality)], np.eye(w.numel())[lbw == ubw]])
    assert np.linalg.matrix_rank(rows) == rows.shape[0]


def test_obstacles_named_for_occlusion_become_boxes_of_their_cylinder():
    base = dolly_zoom_plan()
    seg = replace(base.segments[0], avoid_occlusion=('actor', 'cactus'))
    occ = occluders(replace(base, segments=(seg, base.segments[1])))
    assert [o.name for o in occ] == ['actor', 'cactus']
    assert (occ[1].width_m, occ[1].height_m, occ[1].center_world) == (0.8, 2.5, (-2.0, -9.0, 1.25))


def test_occlusion_pairs_come_from_every_segment():
    base = dolly_zoom_plan()
    seg = replace(base.segments[1], avoid_occlusion=('cactus', 'actor'))
    assert occlusion_pairs(replace(base, segments=(base.segments[0], seg))) == ((0, 1),)


def test_unknown_occluder_name_is_an_error():
    base = cowboy_shot_plan()
    seg = replace(base.segments[0], avoid_occlusion=('actor', 'ghost'))
    with pytest.raises(MpcError, match="'ghost'"):
        occluders(replace(base, segments=(seg,)))


def test_controller_builds_one_problem_per_window_of_segments():
    ctrl = Controller(dolly_zoom_plan())
    # A horizon starting in the cowboy shot can reach the dolly zoom; one in the zoom cannot go back.
    assert sorted(ctrl._problems) == [(0, 1), (1,)]


def test_unknown_solver_is_an_error():
    with pytest.raises(MpcError, match="'acados'"):
        Controller(cowboy_shot_plan(), solver='acados')


def test_frame_term_on_an_unknown_point_is_an_error():
    base = cowboy_shot_plan()
    seg = base.segments[0]
    bad = replace(seg, frame=(replace(seg.frame[0], point='elbow'),))
    with pytest.raises(MpcError, match="'elbow'"):
        Controller(replace(base, segments=(bad,)))


def _terminal_fence_rows(p_N_world, v_N_world):
    """Values of the terminal geofence rows of cowboy_shot_plan for a last step at (p_N, v_N)."""
    plan = cowboy_shot_plan()
    pb = build_problem(plan, (0,))
    N = plan.controller.horizon_steps
    X = np.tile(dyn.pack_state([0.0, -12.0, 2.0], [0.0, 0.0, 0.0], np.eye(3), 0.035, 10.0, 4.0), (N + 1, 1))
    X[N, dyn.P], X[N, dyn.V] = p_N_world, v_N_world
    g = np.asarray(pb.constraints(pb.pack_w(X, np.zeros((N, dyn.NU))), np.zeros(pb.nlp['p'].numel()))).ravel()
    return {(row.axis, row.sign): g[row.row] for row in pb.fence_rows}


def test_the_last_step_keeps_room_to_brake_before_each_face_of_the_geofence():
    # Geofence z ≥ 0.5 m, a_max 1 m/s², ΔT 0.3 s: at 1.5 m/s down the braking margin is
    # ΔT·1.5 + 1.5²/2 = 1.575 m.
    rows = _terminal_fence_rows([0.0, -12.0, 2.0], [0.0, 0.0, -1.5])
    assert len(rows) == 6
    assert rows[(2, 1.0)] == pytest.approx(1.5 - 1.575, abs=1e-3)
    assert rows[(2, -1.0)] == pytest.approx(40.0 - 2.0, abs=1e-3)  # climbing away from the ceiling is free
    hover = _terminal_fence_rows([0.0, -12.0, 0.6], [0.0, 0.0, 0.0])
    assert hover[(2, 1.0)] == pytest.approx(0.1, abs=2e-3)


def test_a_drone_that_brakes_within_a_centimetre_gets_no_terminal_geofence_rows():
    # E5 holds the drone at 1 mm/s: braking at full speed takes ΔT·v + v²/(2 a) = 0.3 mm.
    plan = cowboy_shot_plan()
    slow = replace(plan, drone=replace(plan.drone, velocity_max_m_s=0.001))
    assert len(build_problem(plan, (0,)).fence_rows) == 6
    assert build_problem(slow, (0,)).fence_rows == ()
