"""The MPC's prediction model: double integrator, SO(3) exponential map, single-integrator lens.

State x (18): p (3, m, world), v (3, m/s), vec(R_wc) (9, column-major: camera x, y, z axes in
the world), f (m), F (m), A (f-number).  Input u (9): a (3, m/s², world), Ω (3, rad/s, camera
body FLU), v_f (m/s), v_F (m/s), v_A (1/s).  Works on CasADi symbols and NumPy arrays.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

NX = 18
NU = 9
#: Slices of the state vector.
P, V, R, FOCAL, FOCUS, APERTURE = slice(0, 3), slice(3, 6), slice(6, 15), 15, 16, 17
#: Slices of the input vector.
ACC, OMEGA, RATES = slice(0, 3), slice(3, 6), slice(6, 9)
#: Index of R[2, 0] (world z of the optical axis, = −sin(pitch)) and R[2, 1] (world z of the
#: camera's left axis: zero when the horizon is level) in the state vector.
R20, R21 = 8, 11

# Below this θ² the Taylor series of sinθ/θ and (1−cosθ)/θ² to θ¹⁰ is exact to ~1e-14, and
# it avoids the 0/0 of the closed form at θ = 0.
_SERIES_THETA2 = 0.25


def _hat(w: Any, lib: Any) -> Any:
    if lib is ca:
        return ca.vertcat(ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0))
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _rodrigues_coefficients(theta2: Any, lib: Any, series_only: bool = False) -> tuple[Any, Any]:
    """(sinθ/θ, (1 − cosθ)/θ²) of θ² = ‖w‖², smooth through θ = 0 (``series_only``: θ² < 0.25)."""
    t2 = theta2
    a_series = 1 - t2 / 6 + t2**2 / 120 - t2**3 / 5040 + t2**4 / 362880 - t2**5 / 39916800
    b_series = 0.5 - t2 / 24 + t2**2 / 720 - t2**3 / 40320 + t2**4 / 3628800 - t2**5 / 479001600
    if lib is ca and series_only:
        return a_series, b_series
    if lib is ca:
        th = ca.sqrt(ca.fmax(t2, _SERIES_THETA2))
        a = ca.if_else(t2 < _SERIES_THETA2, a_series, ca.sin(th) / th)
        b = ca.if_else(t2 < _SERIES_THETA2, b_series, (1 - ca.cos(th)) / th**2)
        return a, b
    if t2 < _SERIES_THETA2:
        return a_series, b_series
    th = float(np.sqrt(t2))
    return np.sin(th) / th, (1 - np.cos(th)) / th**2


def expm_so3(w: Any, max_angle_rad: float = math.inf) -> Any:
    """exp(w^): the rotation by angle ‖w‖ (rad) about w (Rodrigues' formula).

    When the caller knows ‖w‖ ≤ ``max_angle_rad`` < 0.5 (bounded gimbal rate), the symbolic
    form is the series alone, a smaller graph with the same value to ~1e-14.
    """
    lib = ca if isinstance(w, ca.SX | ca.MX | ca.DM) else np
    W = _hat(w, lib)
    theta2 = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) if lib is ca else float(np.dot(w, w))
    a, b = _rodrigues_coefficients(theta2, lib, series_only=max_angle_rad**2 < _SERIES_THETA2)
    eye = ca.DM.eye(3) if lib is ca else np.eye(3)
    return eye + a * W + b * (W @ W)


def step(x: Any, u: Any, dt_s: float, omega_max_rad_s: float = math.inf) -> Any:
    """x_{k+1} from x_k and u_k over ΔT (paper eqs. dynamics_drone1, dynamics_drone2, dynamics_camera1).

    Position uses the exact zero-order-hold discretisation of the double integrator,
    p_{k+1} = p_k + ΔT v_k + ½ΔT² a_k.  The paper's eq. dynamics_drone1 drops the ½ΔT² a_k
    term; then p_{k+1} ignores a_k and the planned (p, v) pairs are not reachable by a
    continuous low-level controller (a jerk-limited tracker of them runs the wrong way).

    ``omega_max_rad_s`` is the per-axis bound on Ω, if any (it lets the graph be smaller).
    """
    if isinstance(x, ca.SX | ca.MX) or isinstance(u, ca.SX | ca.MX):
        p, v, Rk = x[P], x[V], ca.reshape(x[R], 3, 3)
        R_next = Rk @ expm_so3(dt_s * u[OMEGA], max_angle_rad=dt_s * omega_max_rad_s * math.sqrt(3.0))
        return ca.vertcat(p + dt_s * v + 0.5 * dt_s**2 * u[ACC], v + dt_s * u[ACC], ca.reshape(R_next, 9, 1),
                          x[15:18] + dt_s * u[RATES])
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    Rk = x[R].reshape(3, 3, order='F')
    R_next = Rk @ expm_so3(dt_s * u[OMEGA])
    return np.concatenate([x[P] + dt_s * x[V] + 0.5 * dt_s**2 * u[ACC], x[V] + dt_s * u[ACC],
                           R_next.reshape(9, order='F'),
                           x[15:18] + dt_s * u[RATES]])


def pack_state(p_world: Any, v_world: Any, R_wc: Any, focal_length_m: float, focus_distance_m: float,
               aperture_fnum: float) -> np.ndarray:
    """The state vector of one vehicle state (NumPy)."""
    return np.concatenate([np.asarray(p_world, float), np.asarray(v_world, float),
                           np.asarray(R_wc, float).reshape(9, order='F'),
                           [focal_length_m, focus_distance_m, aperture_fnum]])


def rotation_of(x: np.ndarray) -> np.ndarray:
    """R_wc (3×3) of a NumPy state vector."""
    return np.asarray(x[R], float).reshape(3, 3, order='F')


def orthonormalize(R_wc: np.ndarray) -> np.ndarray:
    """Nearest rotation matrix (polar decomposition): removes solver-tolerance drift from R."""
    U, _, Vt = np.linalg.svd(R_wc)
    Rn = U @ Vt
    if np.linalg.det(Rn) < 0:
        U[:, -1] *= -1
        Rn = U @ Vt
    return Rn


__all__ = ['ACC', 'APERTURE', 'FOCAL', 'FOCUS', 'NU', 'NX', 'OMEGA', 'P', 'R', 'R20', 'R21', 'RATES', 'V',
           'expm_so3', 'orthonormalize', 'pack_state', 'rotation_of', 'step']
