"""The compiled shot: camera and drone models, targets (μ_t), constraints C and a timeline.

Everything is SI (m, s, rad; aperture as an f-number) and in the world frame ENU.  The MPC,
the simulator, the recorder and the report read a :class:`Plan`; none of them reads YAML.
"""

from __future__ import annotations

import json
import types
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

from shotlang import expr as _expr
from shotlang.expr import Expr

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class IntrinsicLimits:
    """Range, rate bound and start value of one lens intrinsic (unit of the intrinsic, per s).

    A fixed intrinsic (a lens whose aperture cannot change) has ``min == max`` and
    ``rate_max == 0``.
    """

    min: float
    max: float
    rate_max: float
    initial: float

    @property
    def fixed(self) -> bool:
        """True when the intrinsic cannot change."""
        return self.rate_max == 0.0 or self.min == self.max


@dataclass(frozen=True)
class CameraModel:
    """The cine camera: thin lens on a sensor (paper Table II)."""

    image_width_px: int
    image_height_px: int
    sensor_width_m: float
    sensor_height_m: float
    circle_of_confusion_m: float
    focal_length_m: IntrinsicLimits
    focus_distance_m: IntrinsicLimits
    aperture_fnum: IntrinsicLimits
    #: Principal point (px); the image centre unless the script says otherwise.
    principal_point_px: tuple[float, float]


@dataclass(frozen=True)
class DepthCameraModel:
    """The RGB-D perception camera: pinhole, fixed intrinsics, on the gimbal beside the cine camera."""

    image_width_px: int = 640
    image_height_px: int = 360
    horizontal_fov_rad: float = 1.5184  # 87 deg, as a RealSense D435
    depth_min_m: float = 0.3
    depth_max_m: float = 60.0
    #: Standard deviation of the depth noise (m); the paper's simulation uses 0.04.
    depth_noise_m: float = 0.04


@dataclass(frozen=True)
class Geofence:
    """Axis-aligned box the drone must stay in (world ENU, m)."""

    min_world: Vec3
    max_world: Vec3


@dataclass(frozen=True)
class DroneModel:
    """The drone and gimbal: start pose and the bounds of C."""

    start_position_world: Vec3
    #: Camera heading at start (rad, ENU: 0 = looking east, counter-clockwise positive).
    start_yaw_rad: float
    #: Camera pitch at start (rad, positive looks down).
    start_pitch_rad: float
    velocity_max_m_s: float
    acceleration_max_m_s2: float
    jerk_max_m_s3: float
    gimbal_rate_max_rad_s: float
    #: Gimbal pitch range (rad, positive looks down).
    gimbal_pitch_min_rad: float
    gimbal_pitch_max_rad: float
    geofence: Geofence
    #: d_min: smallest allowed drone distance to any target or obstacle (m).
    safety_distance_m: float


@dataclass(frozen=True)
class ControllerSettings:
    """MPC sampling and solver choice."""

    dt_s: float
    horizon_steps: int
    solver: Literal['ipopt', 'fast'] = 'ipopt'
    #: Ipopt's CPU limit per tick (s); the fast path gives fatrop at most 0.1 s of it (0.3 s cold), then Ipopt.
    max_cpu_time_s: float = 1.0


@dataclass(frozen=True)
class TargetSpec:
    """One target of μ_t: nature, size, named points and preliminary heading t_R."""

    name: str
    cls: str
    height_m: float
    width_m: float
    #: Named points in the target frame (FLU: x forward, y left, z up), origin at the centre
    #: of the target's box, in m.  ``center`` is always present.
    points: dict[str, Vec3]
    #: Preliminary heading t_R (rad, ENU yaw of the target's forward axis).
    heading_rad: float
    moving: bool


@dataclass(frozen=True)
class ObstacleSpec:
    """A static obstacle: a vertical cylinder standing on the ground (m)."""

    name: str
    cls: str
    position_world: Vec3
    height_m: float
    radius_m: float


@dataclass(frozen=True)
class Static:
    """Target stays at ``position_world`` (its centre)."""

    position_world: Vec3
    kind: Literal['static'] = 'static'


@dataclass(frozen=True)
class Waypoints:
    """Target moves through ``points_world`` at ``speeds_m_s[i]`` on leg i (constant per leg)."""

    points_world: tuple[Vec3, ...]
    speeds_m_s: tuple[float, ...]
    loop: bool = False
    kind: Literal['waypoints'] = 'waypoints'


@dataclass(frozen=True)
class ConstantVelocity:
    """Target starts at ``start_world`` and moves at ``velocity_world`` (m/s)."""

    start_world: Vec3
    velocity_world: Vec3
    kind: Literal['constant_velocity'] = 'constant_velocity'


@dataclass(frozen=True)
class Circle:
    """Target circles ``center_world`` at ``radius_m`` and ``speed_m_s`` (CCW when positive)."""

    center_world: Vec3
    radius_m: float
    speed_m_s: float
    start_angle_rad: float = 0.0
    kind: Literal['circle'] = 'circle'


Motion = Union[Static, Waypoints, ConstantVelocity, Circle]


@dataclass(frozen=True)
class SceneSpec:
    """What only the simulator needs: how each target moves, light, ground, wind."""

    motions: dict[str, Motion]
    #: Exposure multiplier applied to the rendered image: 1 normal, <1 dark, >1 over-exposed.
    exposure: float = 1.0
    #: Ground palette for the renderer: 'grass', 'forest', 'desert', 'floor'.
    ground: str = 'grass'
    #: Peak wind gust acceleration on the drone (m/s²); 0 is calm.
    wind_gust_m_s2: float = 0.0


@dataclass(frozen=True)
class FrameTerm:
    """J_im for one point of one target: desired pixel (u right, v down) and per-axis weights."""

    target: str
    point: str
    u_px: Expr
    v_px: Expr
    weight_u: float
    weight_v: float


@dataclass(frozen=True)
class FocusTerm:
    """J_DoF: desired near and far limits (m from the camera) and their weights.

    A limit that is not requested is ``None`` and its weight is 0.
    """

    near_m: Expr | None
    far_m: Expr | None
    weight_near: float
    weight_far: float


@dataclass(frozen=True)
class FocalLengthTerm:
    """J_f: desired focal length (m) and weight."""

    value_m: Expr
    weight: float


@dataclass(frozen=True)
class ViewTerm:
    """J_p for one target: viewpoint and distance.

    The camera sits at azimuth ``azimuth_rad`` around the target's up axis measured from the
    target's forward axis (0 = in front, π/2 = on its left) and ``elevation_rad`` above its
    horizontal plane, looking at it.  ``distance_m`` is ``None`` when the distance is free
    (``weight_distance`` is then 0).
    """

    target: str
    azimuth_rad: Expr
    elevation_rad: Expr
    distance_m: Expr | None
    weight_rotation: float
    weight_distance: float


@dataclass(frozen=True)
class Segment:
    """One sequence of the shot, owning plan time [t0_s, t1_s)."""

    name: str
    t0_s: float
    t1_s: float
    frame: tuple[FrameTerm, ...] = ()
    focus: FocusTerm | None = None
    focal_length: FocalLengthTerm | None = None
    view: tuple[ViewTerm, ...] = ()
    #: Targets whose mutual occlusion the MPC must avoid (paper eq. occ).
    avoid_occlusion: tuple[str, ...] = ()
    #: Targets and obstacles the drone keeps d_min from.
    avoid_collision: tuple[str, ...] = ()

    @property
    def duration_s(self) -> float:
        """Length of the sequence (s)."""
        return self.t1_s - self.t0_s

    def progress(self, t_s: float) -> float:
        """Progress through the sequence at plan time ``t_s``, clamped to 0..1."""
        return min(1.0, max(0.0, (t_s - self.t0_s) / self.duration_s))

    def targets_used(self) -> frozenset[str]:
        """Targets this sequence's goals read: framed, viewed, in a ``distance(...)``, or kept unoccluded."""
        exprs: list[Expr] = [e for term in self.frame for e in (term.u_px, term.v_px)]
        exprs += [e for term in self.view for e in (term.azimuth_rad, term.elevation_rad, term.distance_m) if e]
        if self.focus is not None:
            exprs += [e for e in (self.focus.near_m, self.focus.far_m) if e is not None]
        if self.focal_length is not None:
            exprs.append(self.focal_length.value_m)
        names = {term.target for term in self.frame} | {term.target for term in self.view}
        names |= set(self.avoid_occlusion)
        return frozenset(names).union(*(_expr.distances_used(e) for e in exprs))

    def variables(self, t_s: float) -> dict[str, float]:
        """The expression variables of this sequence at plan time ``t_s``."""
        return {
            't': t_s,
            'seq_t': t_s - self.t0_s,
            'duration': self.duration_s,
            'progress': self.progress(t_s),
        }


@dataclass(frozen=True)
class Plan:
    """A compiled shot script."""

    name: str
    camera: CameraModel
    depth_camera: DepthCameraModel
    drone: DroneModel
    controller: ControllerSettings
    targets: tuple[TargetSpec, ...]
    obstacles: tuple[ObstacleSpec, ...]
    scene: SceneSpec
    segments: tuple[Segment, ...]
    #: The script's text, so a recorded flight is self-describing.
    source_text: str = ''
    source_path: str = ''
    metadata: dict[str, str] = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        """Length of the whole shot (s)."""
        return self.segments[-1].t1_s if self.segments else 0.0

    def segment_index_at(self, t_s: float) -> int:
        """Index of the segment that owns plan time ``t_s`` (the last one after the end)."""
        for i, seg in enumerate(self.segments):
            if t_s < seg.t1_s:
                return i
        return len(self.segments) - 1

    def segment_at(self, t_s: float) -> Segment:
        """The segment that owns plan time ``t_s``."""
        return self.segments[self.segment_index_at(t_s)]

    def target(self, name: str) -> TargetSpec:
        """The target called ``name``."""
        for tgt in self.targets:
            if tgt.name == name:
                return tgt
        msg = f'unknown target {name!r}'
        raise KeyError(msg)

    def to_json(self) -> str:
        """JSON text of the plan (expressions as nested lists, see ``shotlang.expr.to_json``)."""
        return json.dumps(_encode(self), indent=1)

    @classmethod
    def from_json(cls, text: str) -> Plan:
        """Inverse of :meth:`to_json`."""
        return _decode(cls, json.loads(text))


def _encode(value: Any) -> Any:
    if isinstance(value, _expr.Num | _expr.Var | _expr.Distance | _expr.Unary | _expr.Binary | _expr.Call):
        return {'$expr': _expr.to_json(value)}
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: _encode(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, dict):
        return {k: _encode(v) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return [_encode(v) for v in value]
    return value


_MOTIONS = {m.__dataclass_fields__['kind'].default: m for m in (Static, Waypoints, ConstantVelocity, Circle)}


def _decode(tp: Any, data: Any) -> Any:
    if isinstance(data, dict) and '$expr' in data:
        return _expr.from_json(data['$expr'])
    origin = get_origin(tp)
    if origin in (Union, types.UnionType) and Static in get_args(tp):
        return _decode(_MOTIONS[data['kind']], data)
    if origin in (Union, types.UnionType):
        if data is None:
            return None
        args = [a for a in get_args(tp) if a is not type(None)]
        return _decode(args[0], data)
    if is_dataclass(tp):
        hints = get_type_hints(tp)
        return tp(**{k: _decode(hints[k], v) for k, v in data.items()})
    if origin is tuple:
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_decode(args[0], v) for v in data)
        return tuple(_decode(a, v) for a, v in zip(args, data, strict=True))
    if origin is dict:
        _, vt = get_args(tp)
        return {k: _decode(vt, v) for k, v in data.items()}
    if tp is float:
        return float(data)
    return data


__all__ = [
    'Circle',
    'CameraModel',
    'ConstantVelocity',
    'ControllerSettings',
    'DepthCameraModel',
    'DroneModel',
    'FocalLengthTerm',
    'FocusTerm',
    'FrameTerm',
    'Geofence',
    'IntrinsicLimits',
    'Motion',
    'ObstacleSpec',
    'Plan',
    'SceneSpec',
    'Segment',
    'Static',
    'TargetSpec',
    'ViewTerm',
    'Waypoints',
]
