"""Per-sequence and whole-shot metrics of a flight: the content of summary.json.

One implementation for dry-run and replay.  Composition errors are in px, distances in m,
angles in degrees, focal length in mm, solve times in ms (the units people read).  A value
that cannot be computed (no tick framed the point, the far limit was infinite) is ``None``.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from runtime.report.perception import perception_metrics
from runtime.report.series import Series, build_series
from runtime.tick import Tick
from shotlang.plan import Plan

#: Solver statuses that count as a successful solve.
GOOD_STATUSES = frozenset({'success'})


def _num(value: float) -> float | None:
    """A JSON-safe float: None for NaN or ±inf."""
    return float(value) if math.isfinite(value) else None


def _abs_stats(err: NDArray[np.float64], scale: float = 1.0) -> dict[str, float | None]:
    """Mean and max of |err| over the finite entries, times ``scale``."""
    finite = np.abs(err[np.isfinite(err)]) * scale
    if finite.size == 0:
        return {'mean': None, 'max': None}
    return {'mean': _num(float(finite.mean())), 'max': _num(float(finite.max()))}


def _in_frame(ser: Series, key: str, m: NDArray[np.bool_], width: int, height: int) -> float | None:
    ps = ser.points[key]
    framed = m & np.isfinite(ps.u_des_px)
    if not framed.any():
        return None
    u, v, z = ps.u_px[framed], ps.v_px[framed], ps.depth_m[framed]
    inside = (z > 0) & (u >= 0) & (u < width) & (v >= 0) & (v < height)
    return float(inside.mean())


def _block(plan: Plan, ser: Series, m: NDArray[np.bool_]) -> dict[str, Any]:
    """Metrics of the ticks selected by mask ``m``."""
    cam = plan.camera
    composition: dict[str, Any] = {}
    for key, ps in ser.points.items():
        err = ps.error_px[m]
        if not np.isfinite(err).any():
            continue
        stats = _abs_stats(err)
        composition[key] = {
            'mean_px': stats['mean'],
            'max_px': stats['max'],
            'mean_abs_u_px': _abs_stats((ps.u_px - ps.u_des_px)[m])['mean'],
            'mean_abs_v_px': _abs_stats((ps.v_px - ps.v_des_px)[m])['mean'],
            'in_frame_fraction': _in_frame(ser, key, m, cam.image_width_px, cam.image_height_px),
        }
    dof: dict[str, Any] = {}
    if np.isfinite(ser.near_des_m[m]).any():
        s = _abs_stats((ser.near_m - ser.near_des_m)[m])
        dof['near'] = {'mean_abs_m': s['mean'], 'max_abs_m': s['max']}
    wants_far = m & np.isfinite(ser.far_des_m)
    if wants_far.any():
        # An infinite actual far limit against a finite desired one is counted, not averaged.
        s = _abs_stats((ser.far_m - ser.far_des_m)[wants_far & np.isfinite(ser.far_m)])
        dof['far'] = {'mean_abs_m': s['mean'], 'max_abs_m': s['max'],
                      'infinite_fraction': float((~np.isfinite(ser.far_m[wants_far])).mean())}
    view: dict[str, Any] = {}
    for name, vs in ser.views.items():
        if not np.isfinite(vs.viewpoint_error_rad[m]).any():
            continue
        d = _abs_stats((vs.distance_m - vs.distance_des_m)[m])
        a = _abs_stats(vs.viewpoint_error_rad[m], 180.0 / math.pi)
        view[name] = {'distance_mean_abs_m': d['mean'], 'distance_max_abs_m': d['max'],
                      'viewpoint_mean_deg': a['mean'], 'viewpoint_max_deg': a['max']}
    focal: dict[str, Any] | None = None
    if np.isfinite(ser.focal_length_des_m[m]).any():
        s = _abs_stats((ser.focal_length_m - ser.focal_length_des_m)[m], 1e3)
        focal = {'mean_abs_mm': s['mean'], 'max_abs_mm': s['max']}
    targets: dict[str, Any] = {}
    for name, uv in ser.target_uv_px.items():
        known = m & np.isfinite(ser.target_depth_m[name])
        if not known.any():
            continue
        u, v, z = uv[known, 0], uv[known, 1], ser.target_depth_m[name][known]
        inside = (z > 0) & (u >= 0) & (u < cam.image_width_px) & (v >= 0) & (v < cam.image_height_px)
        h = ser.target_image_height_px[name][known]
        h = h[np.isfinite(h)]
        targets[name] = {
            'in_frame_fraction': float(inside.mean()),
            'image_height_mean_px': _num(float(h.mean())) if h.size else None,
            'image_height_min_px': _num(float(h.min())) if h.size else None,
            'image_height_max_px': _num(float(h.max())) if h.size else None,
        }
    follow = _abs_stats(ser.plan_following_error_m[m])
    clearance = {
        'min_obstacle_m': _nanmin(ser.min_obstacle_distance_m[m]),
        'min_target_m': _nanmin(ser.min_target_distance_m[m]),
    }
    motion = {
        'max_speed_m_s': _num(float(np.max(ser.speed_m_s[m]))) if m.any() else None,
        'plan_following_mean_m': follow['mean'],
        'plan_following_max_m': follow['max'],
    }
    times = ser.solve_time_s[m]
    times = times[np.isfinite(times)] * 1e3
    iters = ser.iterations[m]
    iters = iters[np.isfinite(iters)]
    statuses = [s for s, keep in zip(ser.solve_status, m, strict=True) if keep]
    solver = {
        'solves': int(times.size),
        'p50_ms': _num(float(np.percentile(times, 50))) if times.size else None,
        'p99_ms': _num(float(np.percentile(times, 99))) if times.size else None,
        'max_ms': _num(float(times.max())) if times.size else None,
        'mean_iterations': _num(float(iters.mean())) if iters.size else None,
        'max_iterations': int(iters.max()) if iters.size else None,
        'failures': sum(1 for s in statuses if s not in GOOD_STATUSES and s != 'none'),
        'fallbacks': sum(1 for s in statuses if s == 'fallback'),
        'holds': sum(1 for s in statuses if s == 'none'),
        # On the fast path, the ticks solved by 'ipopt' are those Ipopt took over from fatrop.
        'solved_by': dict(sorted(Counter(
            s for s, keep in zip(ser.solved_by, m, strict=True) if keep and s).items())),
        'ticks_with_lost_target': int(ser.lost[m].sum()),
    }
    block: dict[str, Any] = {
        'ticks': int(m.sum()),
        'composition': composition,
        'dof': dof,
        'view': view,
        'focal_length': focal,
        'targets': targets,
        'clearance': clearance,
        'motion': motion,
        'solver': solver,
    }
    if ser.perception is not None and ser.perception.scored:
        block['perception'] = perception_metrics(ser.perception, m)
    return block


def _nanmin(values: NDArray[np.float64]) -> float | None:
    finite = values[np.isfinite(values)]
    return float(finite.min()) if finite.size else None


def summarize_series(plan: Plan, ser: Series) -> dict[str, Any]:
    """Metrics per sequence and for the whole shot, from an already built :class:`Series`."""
    sequences = []
    for i, seg in enumerate(plan.segments):
        block = _block(plan, ser, ser.mask(i))
        sequences.append({'name': seg.name, 't0_s': seg.t0_s, 't1_s': seg.t1_s, **block})
    total = _block(plan, ser, np.ones(len(ser.t_s), dtype=bool))
    all_err = np.concatenate([ps.error_px for ps in ser.points.values()]) if ser.points else np.array([])
    overall = _abs_stats(all_err)
    total['composition_all_points'] = {'mean_px': overall['mean'], 'max_px': overall['max']}
    return {
        'shot': plan.name,
        'duration_s': plan.duration_s,
        'flown_s': float(ser.t_s[-1] - ser.t_s[0] + plan.controller.dt_s) if len(ser.t_s) else 0.0,
        'sequences': sequences,
        'total': total,
    }


def summarize(plan: Plan, ticks: Sequence[Tick]) -> dict[str, Any]:
    """The summary.json content: metrics per sequence and for the whole shot (see module doc)."""
    return summarize_series(plan, build_series(plan, ticks))
