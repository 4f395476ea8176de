"""Time series of a flight, derived from its Ticks: actual vs desired composition, focus, view.

One computation feeds the metrics (summary.json) and the plots, for dry-run and replay alike.
Desired values are the Plan's expressions evaluated at each tick's plan time with the actual
drone-target distances; actual values come from the vehicle's camera pose and intrinsics.
Arrays hold NaN where a quantity does not apply (a sequence that does not frame a point).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from runtime import optics
from runtime.report.perception import PerceptionSeries, build_perception_series
from runtime.state import TargetState
from runtime.tick import Tick
from shotlang.expr import Env, evaluate
from shotlang.plan import ObstacleSpec, Plan, Segment

Array = NDArray[np.float64]


@dataclass
class PointSeries:
    """One framed point ``target.point``: its pixel position (px) and desired position per tick."""

    u_px: Array
    v_px: Array
    u_des_px: Array
    v_des_px: Array
    depth_m: Array

    @property
    def error_px(self) -> Array:
        """Euclidean image error |im − im_des| (px), NaN where the point is not framed."""
        return np.hypot(self.u_px - self.u_des_px, self.v_px - self.v_des_px)


@dataclass
class ViewSeries:
    """One view term: actual and desired distance (m) and the viewpoint's angular error (rad)."""

    distance_m: Array
    distance_des_m: Array
    viewpoint_error_rad: Array


@dataclass
class Series:
    """Per-tick arrays of a flight (length n = number of ticks)."""

    t_s: Array
    segment_index: NDArray[np.int64]
    segment_names: list[str]
    p_world: Array  # (n, 3) drone position
    focal_length_m: Array
    focal_length_des_m: Array
    focus_distance_m: Array
    aperture_fnum: Array
    near_m: Array
    far_m: Array  # inf beyond the hyperfocal distance
    near_des_m: Array
    far_des_m: Array
    target_distance_m: dict[str, Array]
    target_p_world: dict[str, Array]  # (n, 3), NaN when unknown
    #: Target centre in the image (n, 2) px and its depth (n,) m; NaN when unknown.
    target_uv_px: dict[str, Array]
    target_depth_m: dict[str, Array]
    #: Image height of each target (px): |v(top) − v(bottom)| of its box's top and bottom points.
    target_image_height_px: dict[str, Array]
    points: dict[str, PointSeries]
    views: dict[str, ViewSeries]
    min_obstacle_distance_m: Array
    #: |p(t_k+1) − p̂_k(t_k+1)|: how far the drone ended from where the MPC planned it one ΔT ahead (m).
    plan_following_error_m: Array
    speed_m_s: Array
    min_target_distance_m: Array
    solve_time_s: Array
    iterations: Array
    solve_status: list[str]
    #: Per tick, the NLP solver that answered ('' for a fallback or a hold).
    solved_by: list[str]
    lost: NDArray[np.bool_]
    cost_terms: dict[str, Array] = field(default_factory=dict)
    #: Estimated vs true target poses (scored only when the ticks carry both).
    perception: PerceptionSeries | None = None

    def mask(self, segment_index: int) -> NDArray[np.bool_]:
        """Ticks that belong to segment ``segment_index``."""
        return self.segment_index == segment_index


def _nan(n: int) -> Array:
    return np.full(n, np.nan)


def _targets_of(tick: Tick) -> dict[str, TargetState]:
    """Target poses used for evaluation: ground truth when the source knows it, else the estimates."""
    chosen = tick.targets_true if tick.targets_true else tick.targets_est
    return {s.name: s for s in chosen}


def obstacle_distance_m(p_world: Array, obstacle: ObstacleSpec) -> float:
    """Distance (m) from a point to the surface of a vertical cylinder standing on the ground (0 inside)."""
    cx, cy, _ = obstacle.position_world
    radial = max(0.0, math.hypot(p_world[0] - cx, p_world[1] - cy) - obstacle.radius_m)
    vertical = max(0.0, p_world[2] - obstacle.height_m, -p_world[2])
    return math.hypot(radial, vertical)


def desired_direction_target(azimuth_rad: float, elevation_rad: float) -> Array:
    """Unit vector from the target toward the desired camera position, in the target frame (FLU)."""
    ce = math.cos(elevation_rad)
    return np.array([ce * math.cos(azimuth_rad), ce * math.sin(azimuth_rad), math.sin(elevation_rad)])


def _lookup(distances: dict[str, float]) -> Callable[[str], float]:
    """distance(name) for expressions: NaN for a target whose pose is unknown at this tick."""
    return lambda name: distances.get(name, math.nan)


def build_series(plan: Plan, ticks: Sequence[Tick]) -> Series:
    """Series of every quantity the report shows, from the ticks of one flight."""
    n = len(ticks)
    names = [s.name for s in plan.segments]
    seg_of = {s.name: i for i, s in enumerate(plan.segments)}
    point_keys = list(dict.fromkeys(f'{ft.target}.{ft.point}' for s in plan.segments for ft in s.frame))
    view_keys = list(dict.fromkeys(vt.target for s in plan.segments for vt in s.view))
    target_names = [t.name for t in plan.targets]
    cost_keys = list(dict.fromkeys(k for tk in ticks if tk.solve is not None for k in tk.solve.cost_terms))

    ser = Series(
        t_s=np.array([tk.t_s for tk in ticks], dtype=float),
        segment_index=np.array([seg_of.get(tk.segment, plan.segment_index_at(tk.t_s)) for tk in ticks],
                               dtype=np.int64),
        segment_names=names,
        p_world=np.array([tk.vehicle.p_world for tk in ticks], dtype=float).reshape(n, 3),
        focal_length_m=np.array([tk.vehicle.focal_length_m for tk in ticks], dtype=float),
        focal_length_des_m=_nan(n),
        focus_distance_m=np.array([tk.vehicle.focus_distance_m for tk in ticks], dtype=float),
        aperture_fnum=np.array([tk.vehicle.aperture_fnum for tk in ticks], dtype=float),
        near_m=_nan(n), far_m=_nan(n), near_des_m=_nan(n), far_des_m=_nan(n),
        target_distance_m={name: _nan(n) for name in target_names},
        target_p_world={name: np.full((n, 3), np.nan) for name in target_names},
        target_uv_px={name: np.full((n, 2), np.nan) for name in target_names},
        target_depth_m={name: _nan(n) for name in target_names},
        target_image_height_px={name: _nan(n) for name in target_names},
        points={k: PointSeries(_nan(n), _nan(n), _nan(n), _nan(n), _nan(n)) for k in point_keys},
        views={k: ViewSeries(_nan(n), _nan(n), _nan(n)) for k in view_keys},
        min_obstacle_distance_m=_nan(n),
        plan_following_error_m=_nan(n),
        speed_m_s=np.array([float(np.linalg.norm(tk.vehicle.v_world)) for tk in ticks], dtype=float),
        min_target_distance_m=_nan(n),
        solve_time_s=_nan(n),
        iterations=_nan(n),
        solve_status=[],
        solved_by=[],
        lost=np.array([bool(tk.lost_targets) for tk in ticks], dtype=bool),
        cost_terms={k: _nan(n) for k in cost_keys},
        perception=build_perception_series(target_names, ticks),
    )
    cam = plan.camera
    coc = cam.circle_of_confusion_m
    for i, tk in enumerate(ticks):
        seg = plan.segments[int(ser.segment_index[i])]
        veh = tk.vehicle
        p_cam = np.asarray(veh.p_world, dtype=float)
        targets = _targets_of(tk)
        dist = {name: float(np.linalg.norm(np.asarray(s.p_world) - p_cam)) for name, s in targets.items()}
        for name, s in targets.items():
            if name in ser.target_distance_m:
                ser.target_distance_m[name][i] = dist[name]
                ser.target_p_world[name][i] = s.p_world
        env = Env(variables=seg.variables(tk.t_s), distance=_lookup(dist))
        _fill_optics(ser, i, seg, env, veh.focal_length_m, veh.focus_distance_m, veh.aperture_fnum, coc)
        K = optics.calibration_matrix(cam, veh.focal_length_m)
        for spec in plan.targets:
            if spec.name not in targets:
                continue
            s = targets[spec.name]
            p_t, R_t = np.asarray(s.p_world, dtype=float), np.asarray(s.R_wt, dtype=float)
            u, v, z = optics.project(p_t, p_cam, veh.R_wc, K)
            ser.target_uv_px[spec.name][i] = (float(u), float(v))
            ser.target_depth_m[spec.name][i] = float(z)
            half = np.array([0.0, 0.0, 0.5 * spec.height_m])
            _, v_top, z_top = optics.project(p_t + R_t @ half, p_cam, veh.R_wc, K)
            _, v_bot, z_bot = optics.project(p_t - R_t @ half, p_cam, veh.R_wc, K)
            if z_top > 0 and z_bot > 0:
                ser.target_image_height_px[spec.name][i] = abs(float(v_bot) - float(v_top))
        for ft in seg.frame:
            if ft.target not in targets:
                continue
            s = targets[ft.target]
            offset = np.asarray(plan.target(ft.target).points[ft.point], dtype=float)
            p_pt = np.asarray(s.p_world, dtype=float) + np.asarray(s.R_wt, dtype=float) @ offset
            u, v, z = optics.project(p_pt, p_cam, veh.R_wc, K)
            ps = ser.points[f'{ft.target}.{ft.point}']
            ps.u_px[i], ps.v_px[i], ps.depth_m[i] = float(u), float(v), float(z)
            ps.u_des_px[i] = float(evaluate(ft.u_px, env))
            ps.v_des_px[i] = float(evaluate(ft.v_px, env))
        for vt in seg.view:
            if vt.target not in targets:
                continue
            s = targets[vt.target]
            vs = ser.views[vt.target]
            rel_target = np.asarray(s.R_wt, dtype=float).T @ (p_cam - np.asarray(s.p_world, dtype=float))
            vs.distance_m[i] = float(np.linalg.norm(rel_target))
            if vt.distance_m is not None:
                vs.distance_des_m[i] = float(evaluate(vt.distance_m, env))
            want = desired_direction_target(float(evaluate(vt.azimuth_rad, env)),
                                            float(evaluate(vt.elevation_rad, env)))
            have = rel_target / max(vs.distance_m[i], 1e-9)
            vs.viewpoint_error_rad[i] = math.acos(max(-1.0, min(1.0, float(want @ have))))
        if plan.obstacles:
            ser.min_obstacle_distance_m[i] = min(obstacle_distance_m(p_cam, ob) for ob in plan.obstacles)
        if dist:
            ser.min_target_distance_m[i] = min(dist.values())
        if tk.solve is not None:
            ser.solve_time_s[i] = tk.solve.solve_time_s
            ser.iterations[i] = tk.solve.iterations
            for k, val in tk.solve.cost_terms.items():
                ser.cost_terms[k][i] = val
        ser.solve_status.append(tk.solve.status if tk.solve is not None else 'none')
        ser.solved_by.append(tk.solve.solved_by if tk.solve is not None else '')
        if i + 1 < n and tk.solve is not None and len(tk.solve.p_world_plan) > 1:
            ser.plan_following_error_m[i] = float(np.linalg.norm(
                np.asarray(ticks[i + 1].vehicle.p_world) - np.asarray(tk.solve.p_world_plan[1])))
    return ser


def _fill_optics(ser: Series, i: int, seg: Segment, env: Env, f: float, F: float, A: float, coc: float) -> None:
    """Actual DoF limits from the lens, desired ones and the desired focal length at tick i."""
    ser.near_m[i] = optics.near_limit_m(f, F, A, coc)
    ser.far_m[i] = optics.far_limit_m(f, F, A, coc)
    if seg.focus is not None:
        if seg.focus.near_m is not None:
            ser.near_des_m[i] = float(evaluate(seg.focus.near_m, env))
        if seg.focus.far_m is not None:
            ser.far_des_m[i] = float(evaluate(seg.focus.far_m, env))
    if seg.focal_length is not None:
        ser.focal_length_des_m[i] = float(evaluate(seg.focal_length.value_m, env))
