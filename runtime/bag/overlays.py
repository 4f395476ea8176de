"""What viewers draw over a take: 3-D markers (frustum, DoF planes, targets, obstacles) and image annotations.

Markers are in the ``world`` frame; annotations are in the cine image's pixels (u right, v down)
and show the director's goal points, the thirds grid and the detector's boxes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from runtime.bag import messages as m
from runtime.frame import Detection
from runtime.state import TargetState, VehicleState
from shotlang.expr import Env, evaluate
from shotlang.plan import Plan

#: Far plane drawn for an infinite far limit or a frustum (m).
DRAW_RANGE_M = 60.0


def _color(r: float, g: float, b: float, a: float = 1.0) -> Any:
    return m._t()['std_msgs/msg/ColorRGBA'](r=r, g=g, b=b, a=a)


def _marker(stamp_ns: int, ns: str, ident: int, kind: int, *, p: Any = None, R: Any = None,
            scale: tuple[float, float, float] = (1.0, 1.0, 1.0), color: Any = None,
            points: Sequence[Any] = (), text: str = '') -> Any:
    T = m._t()
    return T['visualization_msgs/msg/Marker'](
        header=m.header(stamp_ns, m.WORLD), ns=ns, id=ident, type=kind, action=0,
        pose=m.pose(np.zeros(3) if p is None else p, np.eye(3) if R is None else R),
        scale=m.vector3(scale), color=color if color is not None else _color(1.0, 1.0, 1.0),
        lifetime=T['builtin_interfaces/msg/Duration'](sec=0, nanosec=0), frame_locked=False,
        points=list(points), colors=[], texture_resource='',
        texture=T['sensor_msgs/msg/CompressedImage'](header=m.header(0), format='', data=np.zeros(0, np.uint8)),
        uv_coordinates=[], text=text, mesh_resource='',
        mesh_file=T['visualization_msgs/msg/MeshFile'](filename='', data=np.zeros(0, np.uint8)),
        mesh_use_embedded_materials=False,
    )


def _image_corners_world(vehicle: VehicleState, K: np.ndarray, width: int, height: int,
                         depth_m: float) -> list[np.ndarray]:
    """World positions of the four image corners at optical depth ``depth_m``."""
    corners = []
    for u, v in ((0.0, 0.0), (width, 0.0), (width, height), (0.0, height)):
        y = (v - K[1, 2]) / K[1, 1]
        x = (u - K[0, 2]) / K[0, 0]
        optical = np.array([x * depth_m, y * depth_m, depth_m])
        body = m.R_BODY_OPTICAL @ optical
        corners.append(vehicle.p_world + vehicle.R_wc @ body)
    return corners


def _rectangle(corners: Sequence[np.ndarray]) -> list[Any]:
    return [m.point(c) for c in (*corners, corners[0])]


def markers(stamp_ns: int, plan: Plan, vehicle: VehicleState, K: np.ndarray,
            targets_true: Sequence[TargetState], targets_est: Sequence[TargetState]) -> Any:
    """visualization_msgs/MarkerArray: frustum, near/far DoF planes, targets and obstacles."""
    from runtime import optics

    cam = plan.camera
    w, h = cam.image_width_px, cam.image_height_px
    coc = cam.circle_of_confusion_m
    near = float(optics.near_limit_m(vehicle.focal_length_m, vehicle.focus_distance_m, vehicle.aperture_fnum, coc))
    far = float(optics.far_limit_m(vehicle.focal_length_m, vehicle.focus_distance_m, vehicle.aperture_fnum, coc))
    far_drawn = min(far, DRAW_RANGE_M) if math.isfinite(far) else DRAW_RANGE_M
    out = []
    far_corners = _image_corners_world(vehicle, K, w, h, far_drawn)
    frustum_points = []
    for c in far_corners:
        frustum_points += [m.point(vehicle.p_world), m.point(c)]
    out.append(_marker(stamp_ns, 'frustum', 0, 5, scale=(0.03, 0.0, 0.0), color=_color(1.0, 1.0, 1.0, 0.6),
                       points=frustum_points))
    out.append(_marker(stamp_ns, 'dof', 0, 4, scale=(0.05, 0.0, 0.0), color=_color(0.2, 0.9, 0.2),
                       points=_rectangle(_image_corners_world(vehicle, K, w, h, max(near, 1e-3)))))
    out.append(_marker(stamp_ns, 'dof', 1, 4, scale=(0.05, 0.0, 0.0), color=_color(0.9, 0.2, 0.2),
                       points=_rectangle(_image_corners_world(vehicle, K, w, h, far_drawn))))
    sizes = {t.name: (t.width_m, t.height_m) for t in plan.targets}
    for i, tgt in enumerate(targets_true):
        width, height = sizes.get(tgt.name, (0.5, 1.0))
        out.append(_marker(stamp_ns, 'targets', i, 3, p=tgt.p_world, R=tgt.R_wt, scale=(width, width, height),
                           color=_color(0.9, 0.6, 0.1, 0.7)))
    for i, tgt in enumerate(targets_est):
        out.append(_marker(stamp_ns, 'estimates', i, 2, p=tgt.p_world, scale=(0.3, 0.3, 0.3),
                           color=_color(0.1, 0.6, 0.9, 0.9)))
    for i, obs in enumerate(plan.obstacles):
        centre = np.array(obs.position_world) + np.array([0.0, 0.0, obs.height_m / 2])
        out.append(_marker(stamp_ns, 'obstacles', i, 3, p=centre,
                           scale=(2 * obs.radius_m, 2 * obs.radius_m, obs.height_m), color=_color(0.4, 0.4, 0.4, 0.8)))
    return m._t()['visualization_msgs/msg/MarkerArray'](markers=out)


def _p2(u: float, v: float) -> Any:
    return m._t()['foxglove_msgs/msg/Point2'](x=float(u), y=float(v))


def _fcolor(r: float, g: float, b: float, a: float = 1.0) -> Any:
    return m._t()['foxglove_msgs/msg/Color'](r=r, g=g, b=b, a=a)


def _points(stamp_ns: int, kind: int, pts: Sequence[tuple[float, float]], color: Any, thickness: float) -> Any:
    return m._t()['foxglove_msgs/msg/PointsAnnotation'](
        timestamp=m.stamp(stamp_ns), type=kind, points=[_p2(u, v) for u, v in pts], outline_color=color,
        outline_colors=[], fill_color=_fcolor(0.0, 0.0, 0.0, 0.0), thickness=thickness)


def goal_points(plan: Plan, t_s: float, vehicle: VehicleState,
                targets: Sequence[TargetState]) -> list[tuple[str, float, float]]:
    """(label, u, v) of each framed point the script asks for at plan time ``t_s`` (px)."""
    seg = plan.segment_at(t_s)
    by_name = {t.name: t for t in targets}

    def distance(name: str) -> float:
        tgt = by_name.get(name)
        return float(np.linalg.norm(tgt.p_world - vehicle.p_world)) if tgt is not None else math.nan

    env = Env(variables=seg.variables(t_s), distance=distance)
    return [(f'{ft.target}.{ft.point}', float(evaluate(ft.u_px, env)), float(evaluate(ft.v_px, env)))
            for ft in seg.frame]


def target_boxes(plan: Plan, vehicle: VehicleState, K: np.ndarray,
                 targets: Sequence[TargetState]) -> list[tuple[str, float, float, float, float]]:
    """(name, u_min, v_min, u_max, v_max) of each target's box projected into the cine image (px).

    The box is the target's width × width × height around its centre; targets behind the camera are left out.
    """
    from runtime import optics

    sizes = {t.name: (t.width_m, t.height_m) for t in plan.targets}
    out = []
    for tgt in targets:
        width, height = sizes.get(tgt.name, (0.5, 1.0))
        half = np.array([width / 2, width / 2, height / 2])
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        world = tgt.p_world + corners @ np.asarray(tgt.R_wt, dtype=float).T
        u, v, z = optics.project(world, vehicle.p_world, vehicle.R_wc, K)
        if not np.all(np.isfinite(z)) or np.any(z <= 0.0):
            continue
        out.append((tgt.name, float(np.min(u)), float(np.min(v)), float(np.max(u)), float(np.max(v))))
    return out


def _box(stamp_ns: int, u0: float, v0: float, u1: float, v1: float, color: Any) -> Any:
    return _points(stamp_ns, 2, [(u0, v0), (u1, v0), (u1, v1), (u0, v1)], color, 2.0)


def image_annotations(stamp_ns: int, plan: Plan, t_s: float, vehicle: VehicleState, targets: Sequence[TargetState],
                      detections: Sequence[Detection], K: np.ndarray | None = None) -> Any:
    """foxglove_msgs/ImageAnnotations on the cine image: thirds grid, goal points, target boxes, cine detections."""
    T = m._t()
    w, h = plan.camera.image_width_px, plan.camera.image_height_px
    grid = [(w / 3, 0), (w / 3, h), (2 * w / 3, 0), (2 * w / 3, h), (0, h / 3), (w, h / 3), (0, 2 * h / 3),
            (w, 2 * h / 3)]
    pts = [_points(stamp_ns, 4, grid, _fcolor(1.0, 1.0, 1.0, 0.5), 1.0)]
    circles, texts = [], []
    for label, u, v in goal_points(plan, t_s, vehicle, targets):
        if not (math.isfinite(u) and math.isfinite(v)):
            continue
        circles.append(T['foxglove_msgs/msg/CircleAnnotation'](
            timestamp=m.stamp(stamp_ns), position=_p2(u, v), diameter=14.0, thickness=2.0,
            fill_color=_fcolor(0.0, 0.0, 0.0, 0.0), outline_color=_fcolor(1.0, 0.85, 0.0)))
        texts.append(_text(stamp_ns, u + 10, v - 10, label, _fcolor(1.0, 0.85, 0.0)))
    if K is not None:
        for name, u0, v0, u1, v1 in target_boxes(plan, vehicle, K, targets):
            pts.append(_box(stamp_ns, u0, v0, u1, v1, _fcolor(0.9, 0.6, 0.1)))
            texts.append(_text(stamp_ns, u0, v0 - 16, name, _fcolor(0.9, 0.6, 0.1)))
    pts += detection_boxes(stamp_ns, [d for d in detections if d.camera == 'cine'])
    return T['foxglove_msgs/msg/ImageAnnotations'](circles=circles, points=pts, texts=texts)


def _text(stamp_ns: int, u: float, v: float, text: str, color: Any) -> Any:
    return m._t()['foxglove_msgs/msg/TextAnnotation'](
        timestamp=m.stamp(stamp_ns), position=_p2(u, v), text=text, font_size=14.0, text_color=color,
        background_color=_fcolor(0.0, 0.0, 0.0, 0.4))


def detection_boxes(stamp_ns: int, detections: Sequence[Detection]) -> list[Any]:
    """A LINE_LOOP PointsAnnotation per detection box."""
    return [_box(stamp_ns, d.u_min_px, d.v_min_px, d.u_max_px, d.v_max_px, _fcolor(0.1, 0.9, 1.0)) for d in detections]


def perception_annotations(stamp_ns: int, detections: Sequence[Detection]) -> Any:
    """foxglove_msgs/ImageAnnotations on the perception image: the detector's boxes with class and score."""
    texts = [_text(stamp_ns, d.u_min_px, d.v_min_px - 16, f'{d.cls} {d.score:.2f}', _fcolor(0.1, 0.9, 1.0))
             for d in detections]
    return m._t()['foxglove_msgs/msg/ImageAnnotations'](circles=[], points=detection_boxes(stamp_ns, detections),
                                                        texts=texts)
