"""Vehicle dynamics: limits of the drone, gimbal and lens motors, tracking, and wind gusts."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from runtime.lowlevel import LowLevel, Setpoint
from runtime.sim import Gusts, SimError, Vehicle, VehicleLimits
from runtime.sim.vehicle import GROUND_CLEARANCE_M
from tests.plans import cowboy_shot_plan
from tests.runtime.test_lowlevel import DT, smooth_reference_plan

DT_SP = 0.02


def hold_at(p, yaw=1.8, pitch=0.0, f=0.035, F=8.0, A=4.0) -> Setpoint:
    """A setpoint at rest."""
    return Setpoint(0.0, np.asarray(p, float), np.zeros(3), np.zeros(3), yaw, pitch, f, F, A)


def fly(vehicle: Vehicle, sp: Setpoint, seconds: float) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Step at 50 Hz; (a_cmd, v, p) after each step."""
    out = []
    for _ in range(round(seconds / DT_SP)):
        vehicle.step(sp, DT_SP)
        out.append((vehicle.a_cmd_world.copy(), vehicle.v_world.copy(), vehicle.p_world.copy()))
    return out


@pytest.fixture(scope='module')
def long_jump():
    """A setpoint 60 m away: every drone limit becomes active."""
    plan = cowboy_shot_plan(start=(3.0, -12.0, 2.0))
    vehicle = Vehicle(plan)
    trace = fly(vehicle, hold_at([63.0, -12.0, 10.0]), 40.0)
    return vehicle.limits, trace


def test_vehicle_limits_default_to_twice_the_plans_acceleration_and_jerk():
    lim = VehicleLimits.from_plan(cowboy_shot_plan())
    assert (lim.acceleration_max_m_s2, lim.jerk_max_m_s3) == (2.0, 8.0)
    assert lim.velocity_max_m_s == pytest.approx(7.2)
    assert lim.focal_length == (0.015, 0.5, 0.007)


def test_commanded_acceleration_stays_within_its_limit(long_jump):
    lim, trace = long_jump
    a = np.array([t[0] for t in trace])
    assert np.abs(a).max() <= lim.acceleration_max_m_s2 + 1e-12
    assert np.abs(a).max() == pytest.approx(lim.acceleration_max_m_s2)


def test_commanded_jerk_stays_within_its_limit(long_jump):
    lim, trace = long_jump
    a = np.array([t[0] for t in trace])
    assert np.abs(np.diff(a, axis=0)).max() / DT_SP <= lim.jerk_max_m_s3 * (1 + 1e-9)


def test_velocity_stays_within_its_limit(long_jump):
    lim, trace = long_jump
    v = np.array([t[1] for t in trace])
    assert np.abs(v).max() <= lim.velocity_max_m_s + 1e-12
    assert np.abs(v).max() == pytest.approx(lim.velocity_max_m_s)


def test_vehicle_settles_on_a_distant_setpoint(long_jump):
    _, trace = long_jump
    assert trace[-1][2] == pytest.approx([63.0, -12.0, 10.0], abs=0.01)


def test_vehicle_tracks_a_ruckig_setpoint_stream_closely():
    plan = cowboy_shot_plan(start=(3.0, -12.0, 2.0))
    vehicle, ll = Vehicle(plan), LowLevel(plan)
    worst = 0.0
    for i in range(60):
        t = i * DT
        ll.replan(t, smooth_reference_plan(t))
        for sp in ll.setpoints(t, t + DT):
            vehicle.step(sp, DT_SP)
            if i > 5:
                worst = max(worst, float(np.linalg.norm(vehicle.p_world - ll.state(vehicle.t_s).p_world)))
    assert worst < 0.05


def test_gimbal_turns_no_faster_than_its_rate():
    vehicle = Vehicle(cowboy_shot_plan())
    start = vehicle.yaw_rad
    fly(vehicle, hold_at(vehicle.p_world, yaw=start + 1.0), 2.0)
    assert vehicle.yaw_rad - start == pytest.approx(0.5, abs=1e-9)  # 0.25 rad/s for 2 s


def test_gimbal_yaw_turns_the_short_way_across_pi():
    vehicle = Vehicle(cowboy_shot_plan())
    vehicle.yaw_rad = 3.0
    fly(vehicle, hold_at(vehicle.p_world, yaw=-3.0), 4.0)
    assert vehicle.yaw_rad == pytest.approx(-3.0, abs=1e-3)  # 0.28 rad through π, not 6 rad back


def test_gimbal_pitch_stays_in_its_range():
    vehicle = Vehicle(cowboy_shot_plan())
    fly(vehicle, hold_at(vehicle.p_world, pitch=2.0), 8.0)
    assert vehicle.pitch_rad == pytest.approx(math.radians(60.0))


def test_focal_length_motor_runs_at_its_rate():
    vehicle = Vehicle(cowboy_shot_plan())
    fly(vehicle, hold_at(vehicle.p_world, f=0.5), 1.0)
    assert vehicle.focal_length_m == pytest.approx(0.042, abs=1e-9)  # 35 mm + 7 mm/s · 1 s


def test_focus_distance_is_clamped_to_the_lens_range():
    vehicle = Vehicle(cowboy_shot_plan())
    vehicle.focus_distance_m = 1990.0
    fly(vehicle, hold_at(vehicle.p_world, F=5000.0), 2.0)
    assert vehicle.focus_distance_m <= 2000.0
    assert vehicle.focus_distance_m == pytest.approx(2000.0)


def test_drone_does_not_sink_below_the_ground():
    vehicle = Vehicle(cowboy_shot_plan())
    fly(vehicle, hold_at([3.0, -12.0, -5.0]), 10.0)
    assert vehicle.p_world[2] == pytest.approx(GROUND_CLEARANCE_M)


def test_gusts_never_exceed_their_peak_and_do_blow():
    gusts = Gusts(peak_m_s2=0.8, seed=3)
    a = np.array([gusts.acceleration(t) for t in np.arange(0.0, 120.0, 0.01)])
    mag = np.linalg.norm(a, axis=1)
    assert mag.max() <= 0.8 + 1e-12
    assert mag.max() > 0.4
    assert (mag > 0.0).mean() > 0.2


def test_gusts_are_reproducible_from_their_seed():
    times = np.arange(0.0, 30.0, 0.1)
    a = [Gusts(0.8, seed=5).acceleration(t) for t in times]
    one = Gusts(0.8, seed=5)
    b = [one.acceleration(t) for t in times]
    assert np.array_equal(np.array(a[-1]), np.array(b[-1]))
    assert np.array_equal(np.array(b), np.array([Gusts(0.8, seed=5).acceleration(t) for t in times]))


def test_calm_air_has_no_gusts():
    gusts = Gusts(peak_m_s2=0.0)
    assert not any(gusts.acceleration(t).any() for t in np.arange(0.0, 30.0, 0.5))


def test_a_gust_pushes_the_drone_off_its_setpoint():
    plan = cowboy_shot_plan()
    windy = dataclasses.replace(plan, scene=dataclasses.replace(plan.scene, wind_gust_m_s2=1.5))
    calm_v, windy_v = Vehicle(plan), Vehicle(windy, seed=1)
    sp = hold_at(plan.drone.start_position_world)
    calm = fly(calm_v, sp, 30.0)
    blown = fly(windy_v, sp, 30.0)
    start = np.asarray(plan.drone.start_position_world)
    assert max(np.linalg.norm(p - start) for _, _, p in calm) < 1e-9
    assert max(np.linalg.norm(p - start) for _, _, p in blown) > 0.05


def test_a_negative_time_step_is_rejected():
    with pytest.raises(SimError, match='time step -0.1 s must be >= 0'):
        Vehicle(cowboy_shot_plan()).step(hold_at([0.0, 0.0, 2.0]), -0.1)
