"""Ruckig low-level control: limits, waypoints and continuity across replans."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime.lowlevel import (
    AXES,
    LowLevel,
    LowLevelError,
    Setpoint,
    axis_limits,
    planned_rates,
    yaw_pitch_from_R_wc,
)
from runtime.state import camera_rotation
from tests.plans import cowboy_shot_plan

DT = 0.3
N = 5


@dataclass
class FakePlan:
    """The part of an MPC result the low-level controller reads."""

    t_s: np.ndarray
    p_world: np.ndarray
    v_world: np.ndarray
    R_wc: np.ndarray
    focal_length_m: np.ndarray
    focus_distance_m: np.ndarray
    aperture_fnum: np.ndarray


def plan_from(t_s: float, p, v, yaw, pitch, f, F, A) -> FakePlan:
    """A plan of N+1 states at t_s + kΔT from per-step arrays."""
    return FakePlan(
        t_s=t_s + DT * np.arange(N + 1),
        p_world=np.asarray(p, float),
        v_world=np.asarray(v, float),
        R_wc=np.array([camera_rotation(y, q) for y, q in zip(yaw, pitch, strict=True)]),
        focal_length_m=np.asarray(f, float),
        focus_distance_m=np.asarray(F, float),
        aperture_fnum=np.asarray(A, float),
    )


def smooth_reference_plan(t_s: float) -> FakePlan:
    """States of a slow sinusoidal motion well inside every limit, sampled on the horizon."""
    t = t_s + DT * np.arange(N + 1)
    w = 0.4
    p = np.stack([3.0 + 1.0 * np.sin(w * t), -12.0 + 0.5 * np.sin(w * t), 2.0 + 0.2 * np.sin(w * t)], axis=1)
    v = np.stack([1.0 * w * np.cos(w * t), 0.5 * w * np.cos(w * t), 0.2 * w * np.cos(w * t)], axis=1)
    yaw = 1.75 + 0.2 * np.sin(w * t)
    pitch = 0.1 * np.sin(w * t)
    f = 0.035 + 0.005 * np.sin(w * t)
    F = 8.0 + 2.0 * np.sin(w * t)
    A = 4.0 + 0.5 * np.sin(w * t)
    return plan_from(t_s, p, v, yaw, pitch, f, F, A)


def random_plan(rng: np.random.Generator, t_s: float, start: Setpoint) -> FakePlan:
    """An aggressive random plan: jumps the limits cannot follow within ΔT, drifting toward +x."""
    k = np.arange(N + 1)[:, None]
    step = np.array([2.5, 0.0, 0.0]) + rng.normal(0.0, 2.0, size=(1, 3))
    p = start.p_world + step * k
    v = step / DT + rng.normal(0.0, 3.0, size=(N + 1, 3))
    yaw = start.yaw_rad + rng.normal(0.0, 1.5) * k[:, 0]
    pitch = rng.uniform(-1.2, 1.2, size=N + 1)
    f = rng.uniform(0.01, 0.6, size=N + 1)
    F = rng.uniform(1.0, 2500.0, size=N + 1)
    A = rng.uniform(1.0, 25.0, size=N + 1)
    return plan_from(t_s, p, v, yaw, pitch, f, F, A)


def stream(ll: LowLevel, plans, ticks: int) -> list[Setpoint]:
    """Replan every ΔT with ``plans(t, current)`` and collect the 50 Hz setpoints."""
    out: list[Setpoint] = []
    for i in range(ticks):
        t = i * DT
        ll.replan(t, plans(t, ll.state(t)))
        out += ll.setpoints(t, t + DT)
    return out


def axis_samples(sps: list[Setpoint]) -> np.ndarray:
    """(n, 8) commanded values of every axis (yaw unwrapped)."""
    cols = [[s.p_world[0], s.p_world[1], s.p_world[2], s.yaw_rad, s.pitch_rad, s.focal_length_m,
             s.focus_distance_m, s.aperture_fnum] for s in sps]
    arr = np.array(cols)
    arr[:, 3] = np.unwrap(arr[:, 3])
    return arr


@pytest.fixture(scope='module')
def random_stream() -> tuple[LowLevel, list[Setpoint]]:
    plan = cowboy_shot_plan()
    ll = LowLevel(plan, rate_hz=50.0)
    rng = np.random.default_rng(7)
    return ll, stream(ll, lambda t, cur: random_plan(rng, t, cur), ticks=60)


def test_setpoints_are_sampled_at_the_rate():
    ll = LowLevel(cowboy_shot_plan(), rate_hz=50.0)
    sps = ll.setpoints(0.0, 0.3)
    assert [round(s.t_s, 6) for s in sps] == [round(0.02 * i, 6) for i in range(15)]


def test_setpoints_start_at_the_plans_start_state():
    plan = cowboy_shot_plan(start=(3.0, -12.0, 2.0))
    sp = LowLevel(plan).state(0.0)
    assert sp.p_world.tolist() == [3.0, -12.0, 2.0]
    assert sp.focal_length_m == pytest.approx(0.035)
    assert sp.focus_distance_m == pytest.approx(8.0)
    assert sp.aperture_fnum == pytest.approx(4.0)
    assert sp.yaw_rad == pytest.approx(math.atan2(12.0, -3.0))


def test_drone_velocity_stays_within_its_limit_under_random_replanning(random_stream):
    ll, sps = random_stream
    v = np.array([s.v_world for s in sps])
    assert np.abs(v).max() <= ll.limits[0].velocity + 1e-9
    assert np.abs(v).max() > 0.9 * ll.limits[0].velocity  # the stream really pushes the limit


def test_drone_acceleration_stays_within_its_limit_under_random_replanning(random_stream):
    ll, sps = random_stream
    a = np.array([s.a_world for s in sps])
    assert np.abs(a).max() <= 1.0 + 1e-9
    assert np.abs(a).max() > 0.9


def test_drone_jerk_stays_within_its_limit_under_random_replanning(random_stream):
    _, sps = random_stream
    a = np.array([s.a_world for s in sps])
    jerk = np.diff(a, axis=0) * 50.0
    assert np.abs(jerk).max() <= 4.0 + 1e-6


def test_position_samples_agree_with_commanded_velocity(random_stream):
    _, sps = random_stream
    p = np.array([s.p_world for s in sps])
    v = np.array([s.v_world for s in sps])
    # Trapezoidal integration of the commanded velocity reproduces the commanded position.
    assert np.allclose(np.diff(p, axis=0), 0.5 * (v[1:] + v[:-1]) * 0.02, atol=2e-4)


@pytest.mark.parametrize('axis', [3, 4, 5, 6, 7], ids=AXES[3:])
def test_gimbal_and_lens_rates_stay_within_their_limits_under_random_replanning(random_stream, axis):
    ll, sps = random_stream
    values = axis_samples(sps)[:, axis]
    rate = np.diff(values) * 50.0
    assert np.abs(rate).max() <= ll.limits[axis].velocity * (1 + 1e-6)
    assert np.abs(rate).max() > 0.5 * ll.limits[axis].velocity


@pytest.mark.parametrize('axis', [4, 5, 6, 7], ids=AXES[4:])
def test_pitch_and_lens_stay_within_their_ranges_under_random_replanning(random_stream, axis):
    ll, sps = random_stream
    values = axis_samples(sps)[:, axis]
    lim = ll.limits[axis]
    assert values.min() >= lim.minimum and values.max() <= lim.maximum


def test_focal_length_limits_are_the_lens_motors():
    lim = axis_limits(cowboy_shot_plan())[5]
    assert (lim.velocity, lim.minimum, lim.maximum) == (0.007, 0.015, 0.5)


def test_replan_mid_motion_keeps_velocity_and_acceleration_continuous():
    ll = LowLevel(cowboy_shot_plan())
    rng = np.random.default_rng(3)
    for i in range(20):
        t = i * DT + 0.13  # replan between samples, in the middle of a profile
        before = ll.axis_state(t)
        ll.replan(t, random_plan(rng, t, ll.state(t)))
        after = ll.axis_state(t)
        assert np.allclose(before, after, atol=1e-9)


def test_every_axis_reaches_the_rate_its_plan_holds_next_and_the_gimbal_its_planned_angles():
    ll = LowLevel(cowboy_shot_plan(start=(3.0, -12.0, 2.0)))
    offsets_m = []
    for i in range(60):
        t = i * DT
        res = smooth_reference_plan(t)
        ll.replan(t, res)
        if i < 20:
            continue  # starting at rest, the first ticks catch up with the reference's velocity
        # One ΔT later (the next replan) every axis moves at the rate the plan holds after state 1.
        rates = ll.axis_state(res.t_s[1])[:, 1]
        assert rates == pytest.approx(planned_rates(res, 1), abs=1e-6)
        # The gimbal also arrives at the planned angles.
        end = ll.state(res.t_s[1])
        assert (end.yaw_rad, end.pitch_rad) == pytest.approx(yaw_pitch_from_R_wc(res.R_wc[1]), abs=1e-6)
        offsets_m.append(ll.state(res.t_s[1]).p_world - res.p_world[1])
    # Open loop (the reference ignores where the drone is) the position keeps the ≈0.43 m lag built
    # up while catching up from rest, give or take the lead of following the velocity one ΔT early
    # (|v| ΔT ≤ 0.4 m/s · 0.3 s); it does not grow.  In flight the MPC plans from the measured position.
    offsets = np.linalg.norm(np.array(offsets_m), axis=1)
    assert offsets.max() < offsets[0] + 0.4 * DT


def test_planned_rates_are_the_next_velocity_and_the_next_interval_slopes():
    res = smooth_reference_plan(0.0)
    rates = planned_rates(res, 1)
    assert rates[:3] == pytest.approx(res.v_world[2])
    assert rates[5] == pytest.approx((res.focal_length_m[2] - res.focal_length_m[1]) / DT)
    assert rates[6] == pytest.approx((res.focus_distance_m[2] - res.focus_distance_m[1]) / DT)


def test_yaw_and_pitch_come_from_the_optical_axis_of_R_wc():
    yaw, pitch = yaw_pitch_from_R_wc(camera_rotation(2.0, 0.3))
    assert (yaw, pitch) == (pytest.approx(2.0), pytest.approx(0.3))


def test_yaw_turns_the_short_way_across_pi():
    plan = cowboy_shot_plan()
    ll = LowLevel(plan)
    start = ll.state(0.0).yaw_rad
    # A plan whose yaw is 0.1 rad counter-clockwise of the start, written 2π lower.
    yaw = np.full(N + 1, start + 0.1 - 2.0 * math.pi)
    p = np.repeat(ll.state(0.0).p_world[None, :], N + 1, axis=0)
    res = plan_from(0.0, p, np.zeros((N + 1, 3)), yaw, np.zeros(N + 1), np.full(N + 1, 0.035),
                    np.full(N + 1, 8.0), np.full(N + 1, 4.0))
    ll.replan(0.0, res)
    later = ll.axis_state(3.0)[3, 0]
    assert later == pytest.approx(start + 0.1, abs=1e-6)


def test_hold_brings_every_axis_to_rest_without_a_jump():
    ll = LowLevel(cowboy_shot_plan())
    rng = np.random.default_rng(5)
    for i in range(5):
        ll.replan(i * DT, random_plan(rng, i * DT, ll.state(i * DT)))
    t = 5 * DT
    before = ll.axis_state(t)
    ll.hold(t)
    assert np.allclose(ll.axis_state(t), before, atol=1e-9)
    assert np.abs(before[:3, 1]).max() > 0.1  # it was moving
    rest = ll.axis_state(t + 30.0)
    assert np.abs(rest[:, 1:]).max() < 1e-9


def test_without_a_new_plan_the_drone_brakes_to_rest():
    ll = LowLevel(cowboy_shot_plan())
    rng = np.random.default_rng(11)
    ll.replan(0.0, random_plan(rng, 0.0, ll.state(0.0)))
    later = ll.axis_state(60.0)
    assert np.abs(later[:, 1:]).max() < 1e-9


def test_replan_rejects_a_plan_that_is_already_over():
    ll = LowLevel(cowboy_shot_plan())
    with pytest.raises(LowLevelError, match='before the replan time'):
        ll.replan(10.0, smooth_reference_plan(0.0))


def test_a_nonpositive_rate_is_rejected():
    with pytest.raises(LowLevelError, match='rate_hz 0.0 must be > 0'):
        LowLevel(cowboy_shot_plan(), rate_hz=0.0)


def test_replan_rejects_a_plan_with_non_finite_numbers_and_keeps_the_old_one():
    ll = LowLevel(cowboy_shot_plan())
    ll.replan(0.0, smooth_reference_plan(0.0))
    before = ll.axis_state(0.2)
    bad = smooth_reference_plan(0.1)
    bad.focal_length_m[2] = float('nan')
    with pytest.raises(LowLevelError, match='non-finite focal_length_m'):
        ll.replan(0.1, bad)
    assert np.array_equal(ll.axis_state(0.2), before)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), offset_s=st.floats(0.0, 0.29))
def test_any_random_replanning_stream_respects_every_limit(seed, offset_s):
    ll = LowLevel(cowboy_shot_plan())
    rng = np.random.default_rng(seed)
    states = []
    for i in range(25):
        t = i * DT + offset_s  # replans off the sample grid too
        ll.replan(t, random_plan(rng, t, ll.state(t)))
        states += [ll.axis_state(t + k * 0.02) for k in range(15)]
    s = np.array(states)  # (n, 8, 3): position, velocity, acceleration of each axis
    for axis, lim in enumerate(ll.limits):
        assert np.abs(s[:, axis, 1]).max() <= lim.velocity * (1 + 1e-9) + 1e-12, AXES[axis]
        assert np.abs(s[:, axis, 2]).max() <= lim.acceleration * (1 + 1e-9) + 1e-12, AXES[axis]
        assert np.abs(np.diff(s[:, axis, 2])).max() / 0.02 <= lim.jerk * (1 + 1e-6) + 1e-9, AXES[axis]
