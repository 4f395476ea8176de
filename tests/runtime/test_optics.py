"""Thin-lens optics: numbers checked by hand, and the same results on floats, NumPy and CasADi."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from runtime import optics
from runtime.state import camera_rotation
from tests.plans import sim_camera

MM = 1e-3
C = 0.03 * MM


def test_hyperfocal_of_50mm_at_f8_is_10_47_m():
    # 0.05² / (8 · 0.03e-3) + 0.05 = 10.4167 + 0.05
    assert optics.hyperfocal_m(50 * MM, 8.0, C) == pytest.approx(10.4667, abs=1e-4)


def test_near_limit_of_50mm_f8_focused_at_5m_is_3_39_m():
    # 5 · 10.4167 / (10.4667 + 5 − 0.1) = 52.083 / 15.367
    assert optics.near_limit_m(50 * MM, 5.0, 8.0, C) == pytest.approx(3.3894, abs=1e-3)


def test_far_limit_of_50mm_f8_focused_at_5m_is_9_53_m():
    # 5 · 10.4167 / (10.4667 − 5)
    assert optics.far_limit_m(50 * MM, 5.0, 8.0, C) == pytest.approx(9.5274, abs=1e-3)


def test_far_limit_is_infinite_when_focused_beyond_the_hyperfocal_distance():
    assert optics.far_limit_m(50 * MM, 20.0, 8.0, C) == math.inf


def test_far_limit_on_arrays_is_infinite_only_where_focus_reaches_the_hyperfocal_distance():
    far = optics.far_limit_m(50 * MM, np.array([5.0, 10.4667, 20.0]), 8.0, C)
    assert far[0] == pytest.approx(9.5274, abs=1e-3)
    assert np.isinf(far[1]) and np.isinf(far[2])


def test_inverse_far_limit_is_negative_past_the_hyperfocal_distance():
    assert optics.inverse_far_limit_per_m(50 * MM, 20.0, 8.0, C) < 0.0
    assert optics.inverse_far_limit_per_m(50 * MM, 5.0, 8.0, C) == pytest.approx(1 / 9.5274, rel=1e-3)


def test_smooth_far_limit_matches_the_far_limit_well_below_the_cap():
    assert optics.far_limit_smooth_m(50 * MM, 5.0, 8.0, C, cap_m=1000.0) == pytest.approx(9.5274, rel=1e-3)


def test_smooth_far_limit_stays_bounded_by_the_cap_past_the_hyperfocal_distance():
    for focus in (10.4667, 20.0, 2000.0):
        far = optics.far_limit_smooth_m(50 * MM, focus, 8.0, C, cap_m=500.0)
        assert 400.0 < far <= 500.0


def test_smooth_far_limit_has_a_finite_gradient_at_the_hyperfocal_distance():
    F = ca.SX.sym('F')
    df = ca.Function('df', [F], [ca.gradient(optics.far_limit_smooth_m(50 * MM, F, 8.0, C, 500.0), F)])
    assert math.isfinite(float(df(10.4667)))


def test_casadi_near_and_far_limits_equal_the_float_values():
    f, F, A = ca.SX.sym('f'), ca.SX.sym('F'), ca.SX.sym('A')
    fun = ca.Function('dof', [f, F, A], [optics.near_limit_m(f, F, A, C), optics.far_limit_m(f, F, A, C)])
    near, far = fun(50 * MM, 5.0, 8.0)
    assert float(near) == pytest.approx(3.3894, abs=1e-3)
    assert float(far) == pytest.approx(9.5274, abs=1e-3)
    assert math.isinf(float(fun(50 * MM, 20.0, 8.0)[1]))


def test_blur_of_an_object_twice_the_focus_distance_away():
    # (0.05/2) · |10 − 5|/10 · 0.05/(5 − 0.05) = 0.025 · 0.5 · 0.010101
    assert optics.blur_diameter_m(50 * MM, 5.0, 2.0, 10.0) == pytest.approx(1.2626e-4, rel=1e-3)


def test_object_at_the_focus_distance_is_sharp():
    assert optics.blur_diameter_m(50 * MM, 5.0, 2.0, 5.0) == 0.0


def test_pixels_per_metre_of_the_simulation_camera():
    bx, by = optics.pixels_per_metre(sim_camera())
    assert bx == pytest.approx(960 / 0.02376)
    assert by == pytest.approx(540 / 0.013365)


def test_calibration_matrix_at_35mm_has_1414_px_focal_length():
    K = optics.calibration_matrix(sim_camera(), 35 * MM)
    # 960 px / 23.76 mm · 35 mm = 1414.14 px
    assert K[0, 0] == pytest.approx(1414.14, abs=0.01)
    assert K[1, 1] == pytest.approx(1414.14, abs=0.1)
    assert (K[0, 2], K[1, 2], K[2, 2]) == (480.0, 270.0, 1.0)


def test_symbolic_calibration_matrix_equals_the_numeric_one():
    f = ca.SX.sym('f')
    K = ca.Function('K', [f], [optics.calibration_matrix(sim_camera(), f)])(35 * MM)
    np.testing.assert_allclose(np.array(K), optics.calibration_matrix(sim_camera(), 35 * MM))


def test_pinhole_matrix_of_a_90_degree_640px_camera_has_320px_focal_length():
    K = optics.pinhole_matrix(640, 360, math.pi / 2)
    np.testing.assert_allclose(K, [[320.0, 0.0, 320.0], [0.0, 320.0, 180.0], [0.0, 0.0, 1.0]], atol=1e-9)


def test_point_on_the_optical_axis_projects_to_the_principal_point():
    K = optics.calibration_matrix(sim_camera(), 35 * MM)
    u, v, depth = optics.project(np.array([10.0, 0.0, 0.0]), np.zeros(3), np.eye(3), K)
    assert (u, v, depth) == pytest.approx((480.0, 270.0, 10.0))


def test_point_left_and_above_projects_left_and_up_in_the_image():
    K = optics.calibration_matrix(sim_camera(), 35 * MM)
    # 1 m left and 0.5 m up at 10 m: u = 480 − 1414.14·0.1, v = 270 − 1414.14·0.05
    u, v, depth = optics.project(np.array([10.0, 1.0, 0.5]), np.zeros(3), np.eye(3), K)
    assert u == pytest.approx(338.59, abs=0.01)
    assert v == pytest.approx(199.29, abs=0.01)
    assert depth == pytest.approx(10.0)


def test_camera_looking_north_and_down_sees_a_point_below_it_ahead_at_the_centre():
    R = camera_rotation(math.pi / 2, math.pi / 4)  # heading north, 45° down
    q = optics.world_to_optical(np.array([0.0, 5.0, -5.0]), np.zeros(3), R)
    np.testing.assert_allclose(q, [0.0, 0.0, math.sqrt(50.0)], atol=1e-9)


def test_projection_of_batched_points_matches_one_by_one():
    K = optics.calibration_matrix(sim_camera(), 50 * MM)
    R = camera_rotation(0.3, 0.1)
    pts = np.array([[10.0, 1.0, 0.5], [8.0, 4.0, -1.0]])
    u, v, _ = optics.project(pts, np.array([0.0, 0.5, 1.0]), R, K)
    for i, p in enumerate(pts):
        ui, vi, _ = optics.project(p, np.array([0.0, 0.5, 1.0]), R, K)
        assert (u[i], v[i]) == pytest.approx((ui, vi))


def test_symbolic_projection_equals_the_numeric_one():
    K = optics.calibration_matrix(sim_camera(), 50 * MM)
    R = camera_rotation(0.3, 0.1)
    c = ca.SX.sym('c', 3)
    fun = ca.Function('proj', [c], list(optics.project(np.array([10.0, 1.0, 0.5]), c, R, K)))
    got = [float(x) for x in fun(np.array([0.0, 0.5, 1.0]))]
    assert got == pytest.approx(list(optics.project(np.array([10.0, 1.0, 0.5]), np.array([0.0, 0.5, 1.0]), R, K)))


def test_back_projection_inverts_projection():
    K = optics.calibration_matrix(sim_camera(), 80 * MM)
    R = camera_rotation(-1.0, 0.2)
    cam = np.array([3.0, -2.0, 4.0])
    p = np.array([9.0, -12.0, 1.0])
    u, v, depth = optics.project(p, cam, R, K)
    np.testing.assert_allclose(optics.back_project(u, v, depth, K, cam, R), p, atol=1e-9)


def test_symbolic_back_projection_equals_the_numeric_one():
    K = optics.calibration_matrix(sim_camera(), 80 * MM)
    R = camera_rotation(-1.0, 0.2)
    d = ca.SX.sym('d')
    fun = ca.Function('bp', [d], [optics.back_project(300.0, 200.0, d, K, np.array([3.0, -2.0, 4.0]), R)])
    np.testing.assert_allclose(np.array(fun(7.0)).ravel(),
                               optics.back_project(300.0, 200.0, 7.0, K, np.array([3.0, -2.0, 4.0]), R))
