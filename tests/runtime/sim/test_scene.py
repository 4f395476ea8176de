"""Target motion models and obstacle distances, checked against positions computed by hand."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from runtime.sim import Scene, SimError
from runtime.sim.scene import heading_rotation, obstacle_distance_m
from shotlang.plan import Circle, ConstantVelocity, ObstacleSpec, Static, Waypoints
from tests.runtime.sim.helpers import scene_plan, target


def state_at(motion, t_s: float, heading_rad: float = 0.3):
    scene = Scene(scene_plan([(target('t', 'person', 1.8, 0.5, heading_rad), motion)]))
    return scene.target_states(t_s)[0]


def test_static_target_stands_at_its_position_facing_its_heading():
    s = state_at(Static((1.0, 2.0, 0.9)), 5.0, heading_rad=0.3)
    assert s.p_world.tolist() == [1.0, 2.0, 0.9]
    assert s.v_world.tolist() == [0.0, 0.0, 0.0]
    assert s.R_wt[:, 0] == pytest.approx([math.cos(0.3), math.sin(0.3), 0.0])


def test_constant_velocity_target_moves_from_its_start():
    s = state_at(ConstantVelocity((1.0, 2.0, 3.0), (2.0, 0.0, 0.5)), 2.0)
    assert s.p_world == pytest.approx([5.0, 2.0, 4.0])
    assert s.v_world == pytest.approx([2.0, 0.0, 0.5])


def test_moving_target_faces_along_its_velocity_climb_included():
    s = state_at(ConstantVelocity((0.0, 0.0, 0.0), (1.0, 0.0, 1.0)), 1.0)
    r = math.sqrt(0.5)
    assert s.R_wt[:, 0] == pytest.approx([r, 0.0, r])
    assert s.R_wt[:, 2] == pytest.approx([-r, 0.0, r])  # no roll: up stays in the vertical plane
    assert np.allclose(s.R_wt.T @ s.R_wt, np.eye(3))


def test_circle_runs_counter_clockwise_at_its_speed():
    # ω = 2.5 / 5 = 0.5 rad/s, so after π s the target is a quarter turn on, at +y, heading west.
    s = state_at(Circle((0.0, 0.0, 1.0), 5.0, 2.5), math.pi)
    assert s.p_world == pytest.approx([0.0, 5.0, 1.0])
    assert s.v_world == pytest.approx([-2.5, 0.0, 0.0])
    assert s.R_wt[:, 0] == pytest.approx([-1.0, 0.0, 0.0])


def test_circle_with_negative_speed_runs_clockwise():
    s = state_at(Circle((0.0, 0.0, 1.0), 5.0, -2.5), math.pi)
    assert s.p_world == pytest.approx([0.0, -5.0, 1.0])


def test_waypoints_are_flown_at_each_legs_speed():
    m = Waypoints(((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (10.0, 20.0, 0.0)), (2.0, 4.0))
    first, second = state_at(m, 2.5), state_at(m, 7.5)  # legs last 5 s each
    assert first.p_world == pytest.approx([5.0, 0.0, 0.0])
    assert first.v_world == pytest.approx([2.0, 0.0, 0.0])
    assert second.p_world == pytest.approx([10.0, 10.0, 0.0])
    assert second.v_world == pytest.approx([0.0, 4.0, 0.0])


def test_after_the_last_waypoint_the_target_stops_facing_its_last_leg():
    m = Waypoints(((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (10.0, 20.0, 0.0)), (2.0, 4.0))
    s = state_at(m, 20.0)
    assert s.p_world == pytest.approx([10.0, 20.0, 0.0])
    assert s.v_world.tolist() == [0.0, 0.0, 0.0]
    assert s.R_wt[:, 0] == pytest.approx([0.0, 1.0, 0.0])


def test_looping_waypoints_start_over_after_the_closing_leg():
    closing = math.hypot(10.0, 20.0)
    m = Waypoints(((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (10.0, 20.0, 0.0)), (2.0, 4.0, closing / 5.0), loop=True)
    assert state_at(m, 15.0 + 2.5).p_world == pytest.approx([5.0, 0.0, 0.0])
    assert state_at(m, 12.5).p_world == pytest.approx([5.0, 10.0, 0.0])  # half way home


def test_a_target_without_motion_is_rejected():
    plan = scene_plan([(target('a', 'person', 1.8, 0.5), Static((0.0, 0.0, 0.9)))])
    bad = dataclasses.replace(plan, targets=(*plan.targets, target('b', 'car', 1.5, 4.5)))
    with pytest.raises(SimError, match="target 'b' has no motion"):
        Scene(bad)


def test_waypoints_with_a_speed_per_leg_missing_are_rejected():
    m = Waypoints(((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (10.0, 20.0, 0.0)), (2.0,))
    with pytest.raises(SimError, match='1 leg speeds for 2 legs'):
        Scene(scene_plan([(target('t', 'plane', 3.0, 10.0), m)]))


def test_distance_to_a_cylinder_obstacle_is_to_its_surface():
    ob = ObstacleSpec('c', 'cactus', (0.0, 0.0, 0.0), 2.0, 1.0)
    assert obstacle_distance_m(ob, np.array([4.0, 0.0, 1.0])) == pytest.approx(3.0)
    assert obstacle_distance_m(ob, np.array([0.0, 0.0, 5.0])) == pytest.approx(3.0)
    assert obstacle_distance_m(ob, np.array([4.0, 0.0, 6.0])) == pytest.approx(5.0)
    assert obstacle_distance_m(ob, np.array([0.5, 0.0, 1.0])) == 0.0


def test_heading_of_a_standing_target_is_its_fallback_yaw():
    R = heading_rotation(np.zeros(3), fallback_yaw_rad=math.pi / 2)
    assert R == pytest.approx(np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))
