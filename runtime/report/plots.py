"""Report figures in the style of the CineMPC paper: actual solid, desired dashed, PNG files.

Sequence switches are vertical dashed grey lines.  Matplotlib runs headless (Agg).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from runtime.report.series import Series  # noqa: E402
from shotlang.plan import Plan  # noqa: E402

DPI = 110
COLORS = plt.rcParams['axes.prop_cycle'].by_key()['color']


def _switches(ax: Axes, plan: Plan, ser: Series) -> None:
    """Dashed vertical lines at the sequence boundaries, with the sequence names on top."""
    x0 = float(ser.t_s[0])
    x1 = float(ser.t_s[-1]) + plan.controller.dt_s
    ax.set_xlim(x0, x1)
    for seg in plan.segments:
        if x0 < seg.t0_s < x1:
            ax.axvline(seg.t0_s, color='0.5', linestyle='--', linewidth=0.8)
        lo, hi = max(seg.t0_s, x0), min(seg.t1_s, x1)
        if lo < hi:
            ax.text(0.5 * (lo + hi), 1.0, seg.name, transform=ax.get_xaxis_transform(),
                    ha='center', va='bottom', fontsize=7, color='0.35', clip_on=True)


def _finish(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def plot_image_positions(plan: Plan, ser: Series, path: Path) -> Path | None:
    """u and v of every framed point vs the desired pixel (dashed), as the paper's Fig. 'image positions'."""
    if not ser.points:
        return None
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for j, (key, ps) in enumerate(ser.points.items()):
        c = COLORS[j % len(COLORS)]
        for ax, act, des in ((axes[0], ps.u_px, ps.u_des_px), (axes[1], ps.v_px, ps.v_des_px)):
            ax.plot(ser.t_s, act, color=c, label=key)
            ax.plot(ser.t_s, des, color=c, linestyle='--', linewidth=1.0)
    axes[0].set_ylim(0, plan.camera.image_width_px)
    axes[1].set_ylim(plan.camera.image_height_px, 0)  # v down, as in the image
    axes[0].set_ylabel('u (px)')
    axes[1].set_ylabel('v (px)')
    axes[1].set_xlabel('t (s)')
    axes[0].legend(fontsize=7, loc='upper right')
    for ax in axes:
        _switches(ax, plan, ser)
    return _finish(fig, path)


def plot_depth_of_field(plan: Plan, ser: Series, path: Path) -> Path | None:
    """Near/far DoF limits vs desired (dashed) and the drone-target distances (dotted)."""
    fig, ax = plt.subplots(figsize=(8, 3.6))
    far = np.where(np.isfinite(ser.far_m), ser.far_m, np.nan)
    ax.plot(ser.t_s, ser.near_m, color=COLORS[0], label='Dn')
    ax.plot(ser.t_s, ser.near_des_m, color=COLORS[0], linestyle='--', linewidth=1.0, label='Dn desired')
    ax.plot(ser.t_s, far, color=COLORS[1], label='Df (gap = ∞)')
    ax.plot(ser.t_s, ser.far_des_m, color=COLORS[1], linestyle='--', linewidth=1.0, label='Df desired')
    for j, (name, d) in enumerate(ser.target_distance_m.items()):
        ax.plot(ser.t_s, d, color=COLORS[(j + 2) % len(COLORS)], linestyle=':', label=f'd({name})')
    finite = np.concatenate([v[np.isfinite(v)] for v in (ser.near_m, far, ser.near_des_m, ser.far_des_m,
                                                          *ser.target_distance_m.values())])
    if finite.size:
        ax.set_ylim(0, 1.1 * float(finite.max()))
    ax.set_ylabel('distance (m)')
    ax.set_xlabel('t (s)')
    ax.legend(fontsize=7, loc='upper left', ncol=3)
    _switches(ax, plan, ser)
    return _finish(fig, path)


def plot_focal_and_distance(plan: Plan, ser: Series, path: Path) -> Path:
    """Focal length vs desired (mm) and camera-target distance vs desired (m)."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    axes[0].plot(ser.t_s, ser.focal_length_m * 1e3, color=COLORS[0], label='f')
    axes[0].plot(ser.t_s, ser.focal_length_des_m * 1e3, color=COLORS[0], linestyle='--', linewidth=1.0,
                 label='f desired')
    axes[0].set_ylabel('focal length (mm)')
    axes[0].legend(fontsize=7)
    for j, (name, d) in enumerate(ser.target_distance_m.items()):
        c = COLORS[j % len(COLORS)]
        axes[1].plot(ser.t_s, d, color=c, label=f'd({name})')
        if name in ser.views and np.isfinite(ser.views[name].distance_des_m).any():
            axes[1].plot(ser.t_s, ser.views[name].distance_des_m, color=c, linestyle='--', linewidth=1.0,
                         label=f'd({name}) desired')
    axes[1].set_ylabel('distance (m)')
    axes[1].set_xlabel('t (s)')
    axes[1].legend(fontsize=7)
    for ax in axes:
        _switches(ax, plan, ser)
    return _finish(fig, path)


def plot_image_heights(plan: Plan, ser: Series, path: Path) -> Path | None:
    """Image height of each target (px) over time: constant through a dolly zoom."""
    known = {k: h for k, h in ser.target_image_height_px.items() if np.isfinite(h).any()}
    if not known:
        return None
    fig, ax = plt.subplots(figsize=(8, 3.2))
    for j, (name, h) in enumerate(known.items()):
        ax.plot(ser.t_s, h, color=COLORS[j % len(COLORS)], label=name)
    ax.set_ylim(0, plan.camera.image_height_px * 1.05)
    ax.set_ylabel('image height (px)')
    ax.set_xlabel('t (s)')
    ax.legend(fontsize=7)
    _switches(ax, plan, ser)
    return _finish(fig, path)


def plot_motion(plan: Plan, ser: Series, path: Path) -> Path:
    """Drone speed against its limit, and how far it ended from the MPC's plan one ΔT ahead."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 4.4), sharex=True)
    axes[0].plot(ser.t_s, ser.speed_m_s, color=COLORS[0], label='speed')
    axes[0].axhline(plan.drone.velocity_max_m_s, color=COLORS[0], linestyle='--', linewidth=1.0, label='limit')
    axes[0].set_ylabel('speed (m/s)')
    axes[0].legend(fontsize=7)
    axes[1].plot(ser.t_s, ser.plan_following_error_m, color=COLORS[1])
    axes[1].set_ylabel('plan-following error (m)')
    axes[1].set_xlabel('t (s)')
    for ax in axes:
        _switches(ax, plan, ser)
    return _finish(fig, path)


def plot_intrinsics(plan: Plan, ser: Series, path: Path) -> Path:
    """Focal length (mm), focus distance (m) and aperture (f-number) over time, with their limits."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    cam = plan.camera
    rows = ((ser.focal_length_m * 1e3, 'f (mm)', cam.focal_length_m, 1e3),
            (ser.focus_distance_m, 'F (m)', cam.focus_distance_m, 1.0),
            (ser.aperture_fnum, 'A (f-number)', cam.aperture_fnum, 1.0))
    for j, (ax, (values, label, lim, scale)) in enumerate(zip(axes, rows, strict=True)):
        ax.plot(ser.t_s, values, color=COLORS[j])
        ax.set_ylabel(label)
        lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
        pad = 0.1 * max(hi - lo, 1e-6 + 0.05 * abs(hi))
        y0, y1 = max(lim.min * scale, lo - pad), min(lim.max * scale, hi + pad)
        if not y1 > y0:  # a fixed intrinsic (min = max): a small band around its value
            y0, y1 = lo - 0.05 * abs(lo) - 1e-3, hi + 0.05 * abs(hi) + 1e-3
        ax.set_ylim(y0, y1)
        _switches(ax, plan, ser)
    axes[-1].set_xlabel('t (s)')
    return _finish(fig, path)


def _top_view_extent(plan: Plan, ser: Series) -> tuple[float, float, float, float]:
    pts = [ser.p_world[:, :2]] + [p[:, :2] for p in ser.target_p_world.values()]
    pts.append(np.array([ob.position_world[:2] for ob in plan.obstacles]).reshape(-1, 2))
    allp = np.concatenate(pts)
    allp = allp[np.isfinite(allp).all(axis=1)]
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.1 * float(max(hi - lo)) + 2.0
    return float(lo[0] - pad), float(hi[0] + pad), float(lo[1] - pad), float(hi[1] + pad)


def plot_trajectory_top(plan: Plan, ser: Series, path: Path) -> Path:
    """Top view (x east, y north): drone path by sequence, target paths, obstacles and d_min."""
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    for i, seg in enumerate(plan.segments):
        m = ser.mask(i)
        if m.any():
            ax.plot(ser.p_world[m, 0], ser.p_world[m, 1], color=COLORS[i % len(COLORS)], label=f'drone: {seg.name}')
    if len(ser.t_s):
        ax.plot(*ser.p_world[0, :2], marker='o', color='k', label='start')
        ax.plot(*ser.p_world[-1, :2], marker='s', color='k', label='end')
    for name, p in ser.target_p_world.items():
        ok = np.isfinite(p).all(axis=1)
        if ok.any():
            ax.plot(p[ok, 0], p[ok, 1], color='0.3', linewidth=2.0)
            ax.plot(p[ok, 0][-1], p[ok, 1][-1], marker='*', markersize=12, color='0.2')
            ax.annotate(name, (p[ok, 0][-1], p[ok, 1][-1]), textcoords='offset points', xytext=(5, 5), fontsize=8)
    for ob in plan.obstacles:
        x, y, _ = ob.position_world
        ax.add_patch(plt.Circle((x, y), ob.radius_m, color='tab:brown', alpha=0.7))
        ax.add_patch(plt.Circle((x, y), ob.radius_m + plan.drone.safety_distance_m, fill=False,
                                linestyle=':', color='tab:brown'))
        ax.annotate(ob.name, (x, y), textcoords='offset points', xytext=(5, -10), fontsize=7)
    x0, x1, y0, y1 = _top_view_extent(plan, ser)
    half = 0.5 * max(x1 - x0, y1 - y0)
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)
    ax.set_aspect('equal')
    ax.set_xlabel('x east (m)')
    ax.set_ylabel('y north (m)')
    ax.legend(fontsize=7, loc='best')
    ax.grid(alpha=0.3)
    return _finish(fig, path)


def plot_trajectory_3d(plan: Plan, ser: Series, path: Path) -> Path:
    """3D view of the drone path (by sequence) and the targets' paths."""
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection='3d')
    for i, seg in enumerate(plan.segments):
        m = ser.mask(i)
        if m.any():
            ax.plot(ser.p_world[m, 0], ser.p_world[m, 1], ser.p_world[m, 2], color=COLORS[i % len(COLORS)],
                    label=f'drone: {seg.name}')
    for name, p in ser.target_p_world.items():
        ok = np.isfinite(p).all(axis=1)
        if ok.any():
            ax.plot(p[ok, 0], p[ok, 1], p[ok, 2], color='0.3', linewidth=2.0)
            ax.text(p[ok, 0][-1], p[ok, 1][-1], p[ok, 2][-1], name, fontsize=8)
    for ob in plan.obstacles:
        x, y, _ = ob.position_world
        ax.plot([x, x], [y, y], [0.0, ob.height_m], color='tab:brown', linewidth=4)
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_zlabel('z (m)')
    ax.legend(fontsize=7)
    return _finish(fig, path)


def plot_cost_terms(plan: Plan, ser: Series, path: Path) -> Path | None:
    """The MPC's cost terms at the first horizon step over time (log scale)."""
    if not ser.cost_terms:
        return None
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for j, (key, values) in enumerate(sorted(ser.cost_terms.items())):
        positive = np.where(values > 0, values, np.nan)
        if np.isfinite(positive).any():
            ax.plot(ser.t_s, positive, color=COLORS[j % len(COLORS)], label=f'J_{key}',
                    linewidth=2.0 if key == 'total' else 1.2)
    ax.set_yscale('log')
    ax.set_ylabel('cost')
    ax.set_xlabel('t (s)')
    ax.legend(fontsize=7, ncol=5)
    _switches(ax, plan, ser)
    return _finish(fig, path)


def plot_solver(plan: Plan, ser: Series, path: Path) -> Path | None:
    """Solve time per tick (ms) with failures marked."""
    if not np.isfinite(ser.solve_time_s).any():
        return None
    fig, ax = plt.subplots(figsize=(8, 3.0))
    ax.plot(ser.t_s, ser.solve_time_s * 1e3, color=COLORS[0], label='solve time')
    bad = np.array([s not in ('success', 'none') for s in ser.solve_status], dtype=bool)
    if bad.any():
        ax.plot(ser.t_s[bad], ser.solve_time_s[bad] * 1e3, 'x', color='tab:red', label='not converged / fallback')
    ax.axhline(plan.controller.dt_s * 1e3, color='0.5', linestyle=':', label='ΔT')
    ax.set_ylabel('ms')
    ax.set_xlabel('t (s)')
    ax.legend(fontsize=7)
    _switches(ax, plan, ser)
    return _finish(fig, path)


def plot_perception(plan: Plan, ser: Series, path: Path) -> Path | None:
    """Estimated (solid) vs true (dashed) position, velocity and yaw of each target, and detections (paper E1)."""
    ps = ser.perception
    if ps is None or not ps.scored or not ps.detections.any():
        return None  # no perception ran (true poses were given to the MPC)
    fig, axes = plt.subplots(4, 1, figsize=(8, 8.5), sharex=True)
    for j, (name, tr) in enumerate(ps.tracks.items()):
        for k, axis in enumerate('xyz'):
            c = COLORS[(3 * j + k) % len(COLORS)]
            axes[0].plot(ps.t_s, tr.p_est_world[:, k], color=c, label=f'{name} {axis}')
            axes[0].plot(ps.t_s, tr.p_true_world[:, k], color=c, linestyle='--', linewidth=1.0)
            axes[1].plot(ps.t_s, tr.v_est_world[:, k], color=c)
            axes[1].plot(ps.t_s, tr.v_true_world[:, k], color=c, linestyle='--', linewidth=1.0)
        c = COLORS[j % len(COLORS)]
        axes[2].plot(ps.t_s, np.degrees(tr.yaw_est_rad), color=c, label=name)
        axes[2].plot(ps.t_s, np.degrees(tr.yaw_true_rad), color=c, linestyle='--', linewidth=1.0)
    axes[3].step(ps.t_s, ps.detections, where='post', color='0.2')
    for ax, label in zip(axes, ('position (m)', 'velocity (m/s)', 'yaw (deg)', 'detections'), strict=True):
        ax.set_ylabel(label)
        _switches(ax, plan, ser)
    axes[0].legend(fontsize=6, loc='upper right', ncol=3)
    axes[3].set_xlabel('t (s)')
    return _finish(fig, path)


#: Every figure of the report: file name, title, plotting function.
FIGURES = (
    ('image_positions.png', 'Image positions vs desired', plot_image_positions),
    ('depth_of_field.png', 'Depth of field vs desired, with target distances', plot_depth_of_field),
    ('focal_distance.png', 'Focal length and distance vs desired', plot_focal_and_distance),
    ('image_heights.png', 'Target image heights', plot_image_heights),
    ('intrinsics.png', 'Intrinsics over time', plot_intrinsics),
    ('motion.png', 'Drone speed and plan following', plot_motion),
    ('trajectory_top.png', 'Drone trajectory, top view', plot_trajectory_top),
    ('trajectory_3d.png', 'Drone trajectory, 3D', plot_trajectory_3d),
    ('cost_terms.png', 'Cost terms over time', plot_cost_terms),
    ('solver.png', 'Solver time per tick', plot_solver),
    ('perception.png', 'Perception: estimated (solid) vs true (dashed) targets, and detections', plot_perception),
)


def write_plots(plan: Plan, ser: Series, out_dir: Path) -> list[tuple[str, Path]]:
    """Write every figure that has data to ``out_dir``; returns (title, path) pairs."""
    out: list[tuple[str, Path]] = []
    if not len(ser.t_s):
        return out
    for name, title, func in FIGURES:
        path = func(plan, ser, out_dir / name)
        if path is not None:
            out.append((title, path))
    return out


__all__ = [
    'FIGURES',
    'plot_cost_terms',
    'plot_depth_of_field',
    'plot_focal_and_distance',
    'plot_image_heights',
    'plot_image_positions',
    'plot_intrinsics',
    'plot_motion',
    'plot_perception',
    'plot_solver',
    'plot_trajectory_3d',
    'plot_trajectory_top',
    'write_plots',
]
