"""The simulator's interface to the loop: time, truth, setpoints, cameras and clearances."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from runtime import optics
from runtime.lowlevel import LowLevel
from runtime.sim import SimError, Simulator
from shotlang.plan import ConstantVelocity, ObstacleSpec, Static
from tests.plans import dolly_zoom_plan
from tests.runtime.sim.helpers import scene_plan, target


def test_apply_advances_time_and_moves_the_scene():
    walker = target('walker', 'person', 1.8, 0.5)
    sim = Simulator(scene_plan([(walker, ConstantVelocity((0.0, 0.0, 0.9), (1.5, 0.0, 0.0)))]))
    sp = LowLevel(sim.plan).state(0.0)
    for _ in range(100):
        sim.apply(sp, 0.02)
    assert sim.t_s == pytest.approx(2.0)
    assert sim.targets()[0].p_world == pytest.approx([3.0, 0.0, 0.9])


def test_vehicle_state_starts_at_the_plans_start():
    plan = dolly_zoom_plan()
    state = Simulator(plan).vehicle_state()
    assert state.p_world.tolist() == [3.0, -12.0, 2.0]
    assert state.focal_length_m == pytest.approx(0.035)
    assert state.R_wc[:, 0] == pytest.approx([math.cos(plan.drone.start_yaw_rad), math.sin(plan.drone.start_yaw_rad), 0.0])


def test_min_distance_to_obstacles_is_to_the_nearest_surface():
    # The dolly-zoom cactus stands at (-2, -9) with radius 0.4 m; the drone starts at (3, -12, 2).
    sim = Simulator(dolly_zoom_plan())
    assert sim.min_distance_to_obstacles() == pytest.approx(math.hypot(5.0, 3.0) - 0.4)


def test_min_distance_to_targets_is_to_the_nearest_centre():
    sim = Simulator(dolly_zoom_plan())  # actor's centre at (0, 0, 0.9)
    assert sim.min_distance_to_targets() == pytest.approx(math.sqrt(9.0 + 144.0 + 1.21))


def test_without_obstacles_the_clearance_is_infinite():
    sim = Simulator(scene_plan([(target('a', 'person', 1.8, 0.5), Static((0.0, 0.0, 0.9)))]))
    assert sim.min_distance_to_obstacles() == math.inf


def test_cine_frame_carries_the_pose_and_the_current_focal_lengths_K():
    sim = Simulator(dolly_zoom_plan())
    sim.vehicle.focal_length_m = 0.1
    frame = sim.render_cine()
    assert frame.camera == 'cine'
    assert frame.rgb.shape == (540, 960, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth_m.shape == (540, 960) and frame.depth_m.dtype == np.float32
    assert np.allclose(frame.K, optics.calibration_matrix(sim.plan.camera, 0.1))
    assert np.array_equal(frame.p_world, sim.vehicle_state().p_world)


def test_perception_frame_shares_the_cine_cameras_pose():
    sim = Simulator(dolly_zoom_plan())
    cine, perception = sim.render_cine(), sim.render_perception()
    assert perception.camera == 'perception'
    assert perception.rgb.shape == (360, 640, 3)
    assert np.array_equal(perception.R_wc, cine.R_wc) and np.array_equal(perception.p_world, cine.p_world)


def test_reduced_render_scale_keeps_the_image_size():
    sim = Simulator(dolly_zoom_plan(), render_scale=0.5)
    frame = sim.render_cine()
    assert frame.rgb.shape == (540, 960, 3)
    assert frame.depth_m[-1, 480] == pytest.approx(Simulator(dolly_zoom_plan()).render_cine().depth_m[-1, 480], rel=0.02)


def test_an_unknown_ground_is_rejected():
    plan = dolly_zoom_plan()
    bad = dataclasses.replace(plan, scene=dataclasses.replace(plan.scene, ground='lava'))
    with pytest.raises(SimError, match="unknown ground 'lava'"):
        Simulator(bad)


def test_an_obstacle_is_drawn_with_its_depth():
    cactus = ObstacleSpec('cactus', 'cactus', (0.0, 0.0, 0.0), 2.5, 0.4)
    sim = Simulator(scene_plan([(target('a', 'person', 1.8, 0.5), Static((5.0, 0.0, 0.9)))], obstacles=(cactus,)))
    sim.vehicle.p_world = np.array([0.0, -20.0, 1.0])
    sim.vehicle.yaw_rad, sim.vehicle.pitch_rad = math.pi / 2, 0.0
    frame = sim.render_cine()
    u, v, z = optics.project(np.array([0.0, 0.0, 1.0]), frame.p_world, frame.R_wc, frame.K)
    # Trunk radius 0.22 · 0.8 m: its front surface is 0.176 m nearer than the axis.
    assert frame.depth_m[int(round(v)), int(round(u))] == pytest.approx(20.0 - 0.176, abs=0.02)


def test_depth_noise_is_reproducible_from_the_seed():
    a, b, c = (Simulator(dolly_zoom_plan(), seed=s) for s in (4, 4, 5))
    da, db, dc = (sim.render_perception().depth_m for sim in (a, b, c))
    assert np.array_equal(da, db)
    assert not np.array_equal(da, dc)
