"""Perception scored against ground truth: RMSE of position, velocity and yaw per target."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from runtime.frame import Detection
from runtime.report.metrics import summarize
from runtime.report.plots import plot_perception
from runtime.report.series import build_series
from runtime.state import yaw_rotation
from tests.plans import cowboy_shot_plan
from tests.runtime.report.helpers import actor, tick

BOX = Detection('person', 0.9, 400.0, 100.0, 560.0, 440.0)


def _ticks_with_estimates_off_by(dp, dv, dyaw_rad):
    """Four ticks whose estimate is the truth moved by dp (m), dv (m/s) and turned by dyaw (rad)."""
    truth = actor()
    est = replace(truth, p_world=truth.p_world + np.asarray(dp), v_world=truth.v_world + np.asarray(dv),
                  R_wt=yaw_rotation(-math.pi / 2 + dyaw_rad))
    return [replace(tick(0.3 * k, 'cowboy-shot'), targets_est=(est,), detections=(BOX,) * (k % 2))
            for k in range(4)]


def test_position_velocity_and_yaw_errors_are_rmse_against_the_truth():
    ticks = _ticks_with_estimates_off_by((0.3, 0.4, 0.0), (0.0, 1.0, 0.0), math.radians(10.0))
    pe = summarize(cowboy_shot_plan(), ticks)['total']['perception']
    actor_pe = pe['targets']['actor']
    assert actor_pe['position_rmse_m'] == pytest.approx(0.5)  # |(0.3, 0.4, 0)|
    assert actor_pe['velocity_rmse_m_s'] == pytest.approx(1.0)
    assert actor_pe['yaw_rmse_deg'] == pytest.approx(10.0)
    assert pe['detections_per_tick'] == pytest.approx(0.5)


def test_yaw_error_wraps_across_pi():
    ticks = _ticks_with_estimates_off_by((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), math.radians(355.0))
    pe = summarize(cowboy_shot_plan(), ticks)['total']['perception']
    assert pe['targets']['actor']['yaw_rmse_deg'] == pytest.approx(5.0)


def test_a_flight_without_ground_truth_has_no_perception_score():
    ticks = [replace(t, targets_true=()) for t in _ticks_with_estimates_off_by((1.0, 0, 0), (0, 0, 0), 0.0)]
    assert 'perception' not in summarize(cowboy_shot_plan(), ticks)['total']


def test_perception_plot_is_drawn_only_when_a_detector_ran(tmp_path):
    plan = cowboy_shot_plan()
    ticks = _ticks_with_estimates_off_by((0.3, 0.4, 0.0), (0.0, 0.0, 0.0), 0.0)
    assert plot_perception(plan, build_series(plan, ticks), tmp_path / 'p.png') == tmp_path / 'p.png'
    no_detector = [replace(t, detections=()) for t in ticks]
    assert plot_perception(plan, build_series(plan, no_detector), tmp_path / 'q.png') is None
