"""CineMPC in closed loop with perfect knowledge: the plant moves to the first planned state.

These are the correctness requirements of the MPC: framing, depth of field, dolly zoom,
collision, bounds, occlusion, agreement of the two solver paths and convergence.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from benchmarks.mpc import closed_loop, objective_gap, one_target_plan, three_target_plan
from runtime import optics
from runtime.mpc import Controller, SolveStatus
from shotlang.expr import Call, Num
from shotlang.plan import ObstacleSpec, Plan, SceneSpec, Static
from tests.plans import MM, cowboy_shot_plan, dolly_zoom_plan, person

ACTOR_CENTER = np.array([0.0, 0.0, 0.9])
NOSE = ACTOR_CENTER + [0.0, 0.0, 0.72]
HIPS = ACTOR_CENTER
TOL = 1e-6


def _pixels(plan: Plan, veh, point):
    K = optics.calibration_matrix(plan.camera, veh.focal_length_m)
    u, v, _ = optics.project(point, veh.p_world, veh.R_wc, K)
    return float(u), float(v)


@pytest.fixture(scope='module')
def cowboy():
    # The framing goal is the camera at (0, −5.66, 1.26): this start is 10.0 m from it.
    plan = cowboy_shot_plan(start=(6.0, -13.66, 2.0), duration_s=12.0)
    return plan, closed_loop(plan, 41)


def test_cowboy_shot_puts_nose_and_hips_within_5px_of_the_thirds_within_10s(cowboy):
    plan, loop = cowboy
    settled = [v for v in loop.vehicles if v.t_s >= 10.0 - 1e-9]
    assert settled
    for veh in settled:
        nose, hips = _pixels(plan, veh, NOSE), _pixels(plan, veh, HIPS)
        assert np.hypot(nose[0] - 480.0, nose[1] - 180.0) <= 5.0
        assert np.hypot(hips[0] - 480.0, hips[1] - 360.0) <= 5.0


def test_cowboy_shot_starts_far_from_its_framing(cowboy):
    plan, loop = cowboy
    nose = _pixels(plan, loop.vehicles[0], NOSE)
    assert abs(nose[1] - 180.0) > 50.0


def test_near_limit_tracks_distance_minus_3m_once_settled(cowboy):
    plan, loop = cowboy
    c = plan.camera.circle_of_confusion_m
    for veh in (v for v in loop.vehicles if v.t_s >= 10.0 - 1e-9):
        near = optics.near_limit_m(veh.focal_length_m, veh.focus_distance_m, veh.aperture_fnum, c)
        assert abs(near - (np.linalg.norm(veh.p_world - ACTOR_CENTER) - 3.0)) <= 0.3


def test_depth_of_field_is_reached_by_stopping_the_aperture_down(cowboy):
    # Near = 2.66 m at 35 mm needs H ≤ 7.9 m even at the 4 m minimum focus: A ≥ f²/(c (H − f)) = f/5.2,
    # so the f/4 start cannot do it and the MPC must close the aperture.
    _, loop = cowboy
    assert loop.vehicles[0].aperture_fnum == 4.0
    assert all(v.aperture_fnum >= 5.1 for v in loop.vehicles if v.t_s >= 10.0 - 1e-9)


def test_camera_horizon_stays_level_within_a_tenth_of_a_degree(cowboy):
    _, loop = cowboy
    roll = max(abs(r.R_wc[:, 2, 1]).max() for r in loop.results)
    assert roll <= np.sin(np.radians(0.1)) + TOL


def test_planned_orientations_are_rotations(cowboy):
    _, loop = cowboy
    for r in loop.results:
        for R in r.R_wc:
            np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-6)


def _short_dolly_zoom(solver: str = 'ipopt') -> Plan:
    """The E3 dolly zoom shortened to 35 → 120 mm over 20 s (4.25 mm/s, within the 7 mm/s limit)."""
    plan = dolly_zoom_plan(solver=solver)
    first, zoom = plan.segments
    zoom = replace(zoom, t1_s=zoom.t0_s + 20.0,
                   focal_length=replace(zoom.focal_length, value_m=Call('ramp', (Num(35 * MM), Num(120 * MM)))))
    return replace(plan, segments=(first, zoom))


@pytest.fixture(scope='module')
def dolly():
    plan = _short_dolly_zoom()
    return plan, closed_loop(plan, 107)


def test_dolly_zoom_ramps_the_focal_length_to_120mm(dolly):
    _, loop = dolly
    assert loop.vehicles[-1].focal_length_m == pytest.approx(120 * MM, abs=3 * MM)


def test_dolly_zoom_keeps_distance_over_focal_length_constant_within_5_percent(dolly):
    _, loop = dolly
    # After a 2 s transient at the start of the zoom (t = 12 s).
    ratios = [np.linalg.norm(v.p_world - ACTOR_CENTER) / v.focal_length_m for v in loop.vehicles if v.t_s >= 14.0]
    assert max(ratios) / min(ratios) - 1.0 <= 0.05


def test_horizon_straddling_the_switch_sees_both_sequences(dolly):
    plan, loop = dolly
    res = next(r for r in loop.results if r.t_s[0] == pytest.approx(11.4))
    assert res.segments == ('cowboy-shot',) * 2 + ('dolly-zoom',) * 4
    # J_DoF of a zoom step carries the zoom's far-limit term, evaluated at that step's own time.
    k = 4
    c = plan.camera.circle_of_confusion_m
    f, F, A = res.focal_length_m[k], res.focus_distance_m[k], res.aperture_fnum[k]
    d = np.linalg.norm(res.p_world[k] - ACTOR_CENTER)
    far_goal = d + 5.0 + 50.0 * (res.t_s[k] - 12.0) / 20.0  # ramp(5, 55) over the 20 s zoom
    inv_far = optics.inverse_far_limit_per_m(f, F, A, c)
    expected = 10.0 * (optics.near_limit_m(f, F, A, c) - (d - 3.0)) ** 2 \
        + 10.0 * (far_goal**2 * (inv_far - 1.0 / far_goal)) ** 2
    assert res.cost_terms['dof'][k] == pytest.approx(expected, rel=1e-4)  # distance smoothed by 1e-6 m²


def _collision_plan(start) -> Plan:
    """The cowboy shot with two cacti across the way from the start to the framing position."""
    plan = cowboy_shot_plan(start=start, duration_s=12.0)
    cacti = (ObstacleSpec('cactus-1', 'cactus', (0.0, -8.0, 0.0), 2.5, 0.4),
             ObstacleSpec('cactus-2', 'cactus', (1.5, -11.0, 0.0), 2.5, 0.4))
    return replace(plan, obstacles=cacti)


@pytest.fixture(scope='module')
def random_starts():
    rng = np.random.default_rng(7)
    runs = []
    while len(runs) < 4:
        start = (float(rng.uniform(-3, 3)), float(rng.uniform(-16, -13)), float(rng.uniform(1.5, 3.0)))
        plan = _collision_plan(start)
        if any(np.hypot(start[0] - o.position_world[0], start[1] - o.position_world[1]) < 3.0 for o in plan.obstacles):
            continue  # a start must itself keep d_min + radius (with 0.6 m to spare)
        runs.append((plan, closed_loop(plan, 30)))
    return runs


def test_drone_never_comes_closer_than_d_min_to_targets_or_obstacles(random_starts):
    closest_obstacle_margin = np.inf
    for plan, loop in random_starts:
        dmin = plan.drone.safety_distance_m
        for veh in loop.vehicles:
            assert np.linalg.norm(veh.p_world - ACTOR_CENTER) >= dmin - TOL
            for obs in plan.obstacles:
                gap = np.linalg.norm(veh.p_world[:2] - np.array(obs.position_world[:2])) - (dmin + obs.radius_m)
                assert gap >= -TOL
                closest_obstacle_margin = min(closest_obstacle_margin, gap)
    # The constraint was really in play: some run skirted a cactus's safety circle.
    assert closest_obstacle_margin < 0.25


def test_bounds_are_never_violated(random_starts):
    for plan, loop in random_starts:
        d, cam = plan.drone, plan.camera
        for r in loop.results:
            assert np.abs(r.acceleration_world).max() <= d.acceleration_max_m_s2 + TOL
            assert np.abs(r.omega_body).max() <= d.gimbal_rate_max_rad_s + TOL
            rates = np.abs(r.intrinsic_rates).max(axis=0)
            assert rates[0] <= cam.focal_length_m.rate_max + TOL
            assert rates[1] <= cam.focus_distance_m.rate_max + TOL
            assert rates[2] <= cam.aperture_fnum.rate_max + TOL
            assert np.linalg.norm(r.v_world[1:], axis=1).max() <= d.velocity_max_m_s + TOL
            assert (r.p_world[1:] >= np.array(d.geofence.min_world) - TOL).all()
            assert (r.p_world[1:] <= np.array(d.geofence.max_world) + TOL).all()
            for lim, values in ((cam.focal_length_m, r.focal_length_m), (cam.focus_distance_m, r.focus_distance_m),
                                (cam.aperture_fnum, r.aperture_fnum)):
                assert lim.min - TOL <= values[1:].min() and values[1:].max() <= lim.max + TOL
            pitch = -np.arcsin(np.clip(r.R_wc[1:, 2, 0], -1, 1))
            assert (pitch >= d.gimbal_pitch_min_rad - TOL).all() and (pitch <= d.gimbal_pitch_max_rad + TOL).all()


def _occlusion_plan(avoid: tuple[str, ...]) -> Plan:
    """E4-like: a bystander stands between the framing position and the actor, slightly aside."""
    base = cowboy_shot_plan(start=(-4.0, -12.0, 1.5), duration_s=15.0)
    seg = replace(base.segments[0], avoid_occlusion=avoid)
    scene = SceneSpec({'actor': Static((0.0, 0.0, 0.9)), 'bystander': Static((0.2, -2.8, 0.9))}, ground='desert')
    cactus = ObstacleSpec('cactus', 'cactus', (3.0, -7.0, 0.0), 2.5, 0.4)
    return replace(base, targets=(base.targets[0], person('bystander')), obstacles=(cactus,), scene=scene,
                   segments=(seg,))


def _box_gaps(plan: Plan, loop) -> list[float]:
    """Pixels between the actor's box right edge and the bystander's box left edge, per tick."""
    gaps = []
    for veh in loop.vehicles:
        K = optics.calibration_matrix(plan.camera, veh.focal_length_m)
        ua, _, za = optics.project(ACTOR_CENTER, veh.p_world, veh.R_wc, K)
        ub, _, zb = optics.project(np.array([0.2, -2.8, 0.9]), veh.p_world, veh.R_wc, K)
        gaps.append(float((ub - K[0, 0] * 0.25 / zb) - (ua + K[0, 0] * 0.25 / za)))
    return gaps


def test_unconstrained_solve_lets_the_bystander_occlude_the_actor():
    plan = _occlusion_plan(())
    gaps = _box_gaps(plan, closed_loop(plan, 50))
    assert gaps[0] > 50.0 and min(gaps) < -50.0


def test_occlusion_constraint_keeps_the_boxes_apart():
    plan = _occlusion_plan(('actor', 'bystander'))
    gaps = _box_gaps(plan, closed_loop(plan, 50))
    assert min(gaps) >= -0.5


def _assert_paths_agree_and_converge(plan, ticks):
    loop = closed_loop(plan, ticks, shadows={'fast': Controller(plan, solver='fast')})
    fast = loop.shadow['fast']
    assert all(r.status is SolveStatus.SUCCESS and not r.fallback for r in loop.results)
    assert all(r.status is SolveStatus.SUCCESS and not r.fallback for r in fast)
    assert all(r.solved_by == 'fatrop' for r in fast)
    assert max(objective_gap(a, b) for a, b in zip(loop.results, fast, strict=True)) <= 0.01


def test_fast_path_reaches_the_ipopt_optimum_on_the_dolly_zoom_and_every_tick_converges():
    # 18 s: the cowboy shot, the switch at 12 s and the start of the zoom.
    _assert_paths_agree_and_converge(one_target_plan(horizon=5), 60)


def test_fast_path_reaches_the_ipopt_optimum_with_three_targets_and_every_tick_converges():
    _assert_paths_agree_and_converge(three_target_plan(horizon=5), 40)


def test_every_plan_value_is_finite(cowboy):
    _, loop = cowboy
    for r in loop.results:
        assert all(np.all(np.isfinite(a)) for a in (r.p_world, r.v_world, r.R_wc, r.acceleration_world))
        assert all(np.all(np.isfinite(v)) for v in r.cost_terms.values())


def test_first_planned_state_is_the_current_state(cowboy):
    _, loop = cowboy
    for r, veh in zip(loop.results, loop.vehicles, strict=False):
        np.testing.assert_allclose(r.p_world[0], veh.p_world)
        np.testing.assert_allclose(r.R_wc[0], veh.R_wc, atol=1e-12)
        assert r.focal_length_m[0] == veh.focal_length_m


def test_full_dolly_zoom_to_450mm_keeps_distance_over_focal_length_within_5_percent():
    plan = dolly_zoom_plan(solver='fast')
    loop = closed_loop(plan, 241)  # 72 s: the cowboy shot, then the 60 s zoom
    assert loop.vehicles[-1].focal_length_m == pytest.approx(450 * MM, abs=5 * MM)
    ratios = [np.linalg.norm(v.p_world - ACTOR_CENTER) / v.focal_length_m for v in loop.vehicles if v.t_s >= 14.0]
    assert max(ratios) / min(ratios) - 1.0 <= 0.05
    nose = _pixels(plan, loop.vehicles[-1], NOSE)
    assert np.hypot(nose[0] - 480.0, nose[1] - 180.0) <= 5.0
