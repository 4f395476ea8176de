"""Kalman filter, predictions and orientation from motion (paper §VI-B)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.perception import (
    OrientationEstimator,
    PerceptionError,
    TargetFilter,
    point_world,
    rotation_from_velocity,
    yaw_of,
)
from runtime.state import TargetState, yaw_rotation
from tests.plans import person


def test_rotation_from_velocity_east_is_identity_flu():
    R = rotation_from_velocity(np.array([2.0, 0.0, 0.0]))
    assert R is not None
    np.testing.assert_allclose(R, np.eye(3), atol=1e-12)


def test_rotation_from_velocity_north_has_left_pointing_west_and_up_up():
    R = rotation_from_velocity(np.array([0.0, 3.0, 0.0]))
    assert R is not None
    np.testing.assert_allclose(R[:, 1], [-1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(R[:, 2], [0.0, 0.0, 1.0], atol=1e-12)
    assert yaw_of(R) == pytest.approx(math.pi / 2)


def test_rotation_from_velocity_of_a_climbing_plane_is_right_handed_and_pitched_up():
    R = rotation_from_velocity(np.array([10.0, 0.0, 10.0]))
    assert R is not None
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    # Forward 45° up; up axis tilted back: (-1, 0, 1)/√2.
    np.testing.assert_allclose(R[:, 2], np.array([-1.0, 0.0, 1.0]) / math.sqrt(2), atol=1e-12)


def test_rotation_from_vertical_or_zero_velocity_is_undefined():
    assert rotation_from_velocity(np.array([0.0, 0.0, -4.0])) is None
    assert rotation_from_velocity(np.zeros(3)) is None


def test_orientation_of_a_static_target_keeps_the_script_heading_despite_velocity_noise():
    est = OrientationEstimator(heading_rad=-math.pi / 2)
    rng = np.random.default_rng(1)
    for _ in range(200):
        R = est.update(rng.normal(0.0, 0.15, 3))
    assert yaw_of(R) == pytest.approx(-math.pi / 2)


def test_orientation_follows_motion_above_the_on_speed_and_holds_below_the_off_speed():
    est = OrientationEstimator(heading_rad=0.0, speed_on_m_s=0.6, speed_off_m_s=0.3)
    assert yaw_of(est.update(np.array([0.0, 0.5, 0.0]))) == pytest.approx(0.0)  # below on: heading
    assert yaw_of(est.update(np.array([0.0, 1.0, 0.0]))) == pytest.approx(math.pi / 2)
    # Between off and on while moving: still follows the velocity.
    assert yaw_of(est.update(np.array([-0.4, 0.0, 0.0]))) == pytest.approx(math.pi)
    # Below off: the last motion frame is held, whatever the noise direction.
    assert yaw_of(est.update(np.array([0.0, -0.2, 0.0]))) == pytest.approx(math.pi)


def test_orientation_hysteresis_rejects_off_above_on():
    with pytest.raises(PerceptionError, match='speed_off_m_s'):
        OrientationEstimator(0.0, speed_on_m_s=0.3, speed_off_m_s=0.6)


def test_filter_learns_a_constant_velocity_from_noisy_positions():
    rng = np.random.default_rng(0)
    v_true = np.array([2.0, -1.0, 0.0])
    kf = TargetFilter(0.0, np.zeros(3), 1.0, 3.0, 0.5)
    R = np.eye(3) * 0.1**2
    for k in range(1, 60):
        t = 0.1 * k
        kf.predict(t)
        kf.update(v_true * t + rng.normal(0.0, 0.1, 3), R)
    np.testing.assert_allclose(kf.v_world, v_true, atol=0.15)
    np.testing.assert_allclose(kf.p_world, v_true * 5.9, atol=0.15)


def test_filter_predictions_are_the_constant_velocity_extrapolation():
    kf = TargetFilter(0.0, np.array([1.0, 2.0, 0.9]), 0.5, 1.0, 1.0, v_world=np.array([1.0, 0.0, 0.0]))
    p, v = kf.predict_ahead(0.3, 5)
    assert p.shape == (6, 3) and v.shape == (6, 3)
    np.testing.assert_allclose(p[5], [2.5, 2.0, 0.9])
    np.testing.assert_allclose(v[3], [1.0, 0.0, 0.0])


def test_filter_uncertainty_grows_while_predicting_without_measurements():
    kf = TargetFilter(0.0, np.zeros(3), 0.2, 0.5, 1.0)
    before = np.trace(kf.position_covariance)
    kf.predict(2.0)
    # σ_p² grows by σ_v² t² plus the acceleration term: 3·(0.25·4 + 1·2⁴/4) = 15 m² at t = 2 s.
    assert np.trace(kf.position_covariance) - before == pytest.approx(15.0, rel=1e-9)


def test_named_point_is_placed_from_the_pose_and_size():
    spec = person()  # nose 0.72 m above the centre
    state = TargetState('actor', np.array([1.0, 2.0, 0.9]), np.zeros(3), yaw_rotation(1.0))
    np.testing.assert_allclose(point_world(state, spec, 'nose'), [1.0, 2.0, 1.62])


def test_unknown_named_point_is_an_error():
    state = TargetState('actor', np.zeros(3), np.zeros(3), np.eye(3))
    with pytest.raises(PerceptionError, match="no point 'tail'"):
        point_world(state, person(), 'tail')
