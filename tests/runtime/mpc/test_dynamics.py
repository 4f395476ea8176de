"""The prediction model: double integrator, exponential map on SO(3), single-integrator lens."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from scipy.linalg import expm

from runtime.mpc import dynamics as dyn
from runtime.state import camera_rotation


def _hat(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


@pytest.mark.parametrize('w', [(0.0, 0.0, 0.0), (1e-9, 0.0, -2e-9), (0.05, -0.02, 0.03), (0.4, 0.3, -0.2), (1.2, -0.7, 2.0)])
def test_exponential_map_equals_the_matrix_exponential(w):
    np.testing.assert_allclose(dyn.expm_so3(np.array(w)), expm(_hat(w)), atol=1e-13)


@pytest.mark.parametrize('w', [(0.0, 0.0, 0.0), (0.05, -0.02, 0.03), (1.2, -0.7, 2.0)])
def test_symbolic_exponential_map_equals_the_matrix_exponential(w):
    s = ca.SX.sym('w', 3)
    fun = ca.Function('e', [s], [dyn.expm_so3(s)])
    np.testing.assert_allclose(np.array(fun(w)), expm(_hat(w)), atol=1e-13)


def test_series_only_exponential_map_is_exact_for_a_bounded_gimbal_step():
    # 0.3 s at 0.25 rad/s on every axis: θ = 0.13 rad.
    s = ca.SX.sym('w', 3)
    w = np.array([0.075, -0.075, 0.075])
    fun = ca.Function('e', [s], [dyn.expm_so3(s, max_angle_rad=0.075 * math.sqrt(3))])
    np.testing.assert_allclose(np.array(fun(w)), expm(_hat(w)), atol=1e-14)


def test_exponential_map_gradient_at_zero_is_the_hat_operator():
    s = ca.SX.sym('w', 3)
    J = np.array(ca.Function('J', [s], [ca.jacobian(ca.reshape(dyn.expm_so3(s), 9, 1), s)])([0, 0, 0]))
    # d vec(exp(w^))/dw at 0 = vec of the generators: column j is vec(hat(e_j)).
    for j in range(3):
        e = np.zeros(3)
        e[j] = 1.0
        np.testing.assert_allclose(J[:, j], _hat(e).reshape(9, order='F'), atol=1e-15)


def test_step_integrates_position_velocity_and_intrinsics():
    x = dyn.pack_state([1.0, 2.0, 3.0], [0.5, 0.0, -1.0], np.eye(3), 0.035, 8.0, 4.0)
    u = np.array([1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.007, -2.0, 0.5])
    x1 = dyn.step(x, u, 0.3)
    # Zero-order hold: p+ = p + ΔT v + ½ΔT² a, v+ = v + ΔT a; eq. dynamics_camera1: x_c+ = x_c + ΔT u_c.
    np.testing.assert_allclose(x1[dyn.P], [1.195, 1.955, 2.7])
    np.testing.assert_allclose(x1[dyn.V], [0.8, -0.3, -1.0])
    np.testing.assert_allclose(x1[15:18], [0.0371, 7.4, 4.15])


def test_step_turns_the_camera_about_its_own_up_axis():
    R0 = camera_rotation(0.0, 0.0)
    x = dyn.pack_state(np.zeros(3), np.zeros(3), R0, 0.035, 8.0, 4.0)
    u = np.zeros(dyn.NU)
    u[dyn.OMEGA] = [0.0, 0.0, 0.25]  # yaw left at 0.25 rad/s
    R1 = dyn.rotation_of(dyn.step(x, u, 2.0))
    np.testing.assert_allclose(R1, camera_rotation(0.5, 0.0), atol=1e-12)


def test_symbolic_step_equals_the_numeric_step():
    xs, us = ca.SX.sym('x', dyn.NX), ca.SX.sym('u', dyn.NU)
    fun = ca.Function('f', [xs, us], [dyn.step(xs, us, 0.3, 0.25)])
    x = dyn.pack_state([1.0, 2.0, 3.0], [0.5, 0.0, -1.0], camera_rotation(0.4, 0.2), 0.035, 8.0, 4.0)
    u = np.array([1.0, -1.0, 0.3, 0.1, -0.2, 0.25, 0.007, -2.0, 0.5])
    np.testing.assert_allclose(np.array(fun(x, u)).ravel(), dyn.step(x, u, 0.3), atol=1e-13)


def test_orthonormalize_removes_drift_from_a_rotation():
    R = camera_rotation(0.3, 0.2) + 1e-4 * np.arange(9).reshape(3, 3)
    Rn = dyn.orthonormalize(R)
    np.testing.assert_allclose(Rn.T @ Rn, np.eye(3), atol=1e-12)
    assert np.linalg.det(Rn) == pytest.approx(1.0)
    assert np.abs(Rn - camera_rotation(0.3, 0.2)).max() < 1e-3
