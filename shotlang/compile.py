"""Compile a loaded script into a :class:`~shotlang.plan.Plan` (SI units, world ENU).

Resolves ``same:`` inheritance, named image positions (thirds of the image) to pixels, named
viewpoints to azimuth/elevation and every value expression to a ``shotlang.expr`` tree.
Problems found on the way (units, expressions, references) are collected as diagnostics; the
spans of everything compiled are kept in a :class:`SourceMap` so later checks can point at
the script.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from shotlang import expr as ex
from shotlang.classes import default_points
from shotlang.diagnostics import Diagnostic, Span, did_you_mean, has_errors, sort_diagnostics
from shotlang.errors import ScriptError
from shotlang.expressions import (
    ACCELERATION,
    ANGLE,
    ANGULAR_RATE,
    FSTOP,
    JERK,
    LENGTH,
    NONE,
    PER_SECOND,
    PIXELS,
    SPEED,
    TIME,
    Dim,
    ExprError,
    Quantity,
    dim_name,
    parse_expression,
)
from shotlang.load import Node, Script
from shotlang.plan import (
    CameraModel,
    Circle,
    ConstantVelocity,
    ControllerSettings,
    DepthCameraModel,
    DroneModel,
    FocalLengthTerm,
    FocusTerm,
    FrameTerm,
    Geofence,
    IntrinsicLimits,
    Motion,
    ObstacleSpec,
    Plan,
    SceneSpec,
    Segment,
    Static,
    TargetSpec,
    ViewTerm,
    Waypoints,
)

DEG = math.pi / 180.0

#: Named viewpoints: (azimuth, elevation) in rad; azimuth from the target's forward axis, + to its left.
NAMED_ANGLES: dict[str, tuple[float, float]] = {
    'front': (0.0, 0.0),
    'back': (math.pi, 0.0),
    'left': (math.pi / 2, 0.0),
    'right': (-math.pi / 2, 0.0),
    'three-quarter-left': (math.pi / 4, 0.0),
    'three-quarter-right': (-math.pi / 4, 0.0),
    'high-angle': (0.0, 30 * DEG),
    'low-angle': (0.0, -20 * DEG),
    'overhead': (0.0, 89 * DEG),
}

#: Exposure of the named lighting presets.
LIGHTING_EXPOSURE: dict[str, float] = {'normal': 1.0, 'dark': 0.35, 'bright': 2.2}

#: Default weights (paper Table IV "units" row).
DEFAULT_FRAME_WEIGHT = (1.0, 1.0)
DEFAULT_FOCUS_WEIGHT = 10.0
DEFAULT_FOCAL_WEIGHT = 1.0
DEFAULT_ROTATION_WEIGHT = 100.0
DEFAULT_DISTANCE_WEIGHT = 10.0

#: Sequence keys that ``same:`` copies.
INHERITED_KEYS = ('frame', 'focus', 'focal_length', 'view', 'avoid')


def u_positions(width_px: float) -> dict[str, float]:
    """Named horizontal image positions (px): thirds, centre and edges."""
    return {'left': 0.0, 'left-third': width_px / 3, 'center': width_px / 2,
            'right-third': 2 * width_px / 3, 'right': width_px}


def v_positions(height_px: float) -> dict[str, float]:
    """Named vertical image positions (px, v down): thirds, centre and edges."""
    return {'top': 0.0, 'upper-third': height_px / 3, 'center': height_px / 2,
            'lower-third': 2 * height_px / 3, 'bottom': height_px}


Key = tuple[Any, ...]


@dataclass
class SourceMap:
    """Where in the script each compiled value came from (keys are tuples such as ``('seq', 1, 'focus', 'near')``)."""

    spans: dict[Key, Span] = field(default_factory=dict)
    #: The text each value was written as (for messages).
    texts: dict[Key, str] = field(default_factory=dict)

    def span(self, *key: Any) -> Span | None:
        """Span recorded for ``key``, or None."""
        return self.spans.get(tuple(key))

    def find(self, *keys: Key) -> Span | None:
        """The first recorded span among ``keys``, or None."""
        for k in keys:
            if k in self.spans:
                return self.spans[k]
        return None


@dataclass
class Compiled:
    """Result of :func:`compile_script`: the plan (None when compilation failed), problems, spans."""

    script: Script
    plan: Plan | None
    diagnostics: list[Diagnostic]
    source_map: SourceMap
    #: Sequence index -> index of the sequence it inherits from (``same:``), when any.
    inherits: dict[int, int] = field(default_factory=dict)


class _Compiler:
    def __init__(self, script: Script) -> None:
        self.script = script
        self.diags: list[Diagnostic] = []
        self.smap = SourceMap()
        self.target_names: list[str] = [t.name for t in script.targets]
        self.obstacle_names: list[str] = [o.name for o in script.obstacles]
        self.points: dict[str, dict[str, tuple[float, float, float]]] = {}
        self.inherits: dict[int, int] = {}

    # -- reporting -------------------------------------------------------------------------
    def report(self, span: Span, code: str, message: str, help: str = '', severity: str = 'error') -> None:
        self.diags.append(Diagnostic(span, severity, code, message, help, self.script.path))  # type: ignore[arg-type]

    def _expr_span(self, node: Node, start: int, end: int) -> Span:
        s = node.span
        if s.line != s.end_line and not isinstance(node.value, str):
            return s
        lines = self.script.text.splitlines()
        col = s.col
        if 1 <= s.line <= len(lines):
            line = lines[s.line - 1]
            if col - 1 < len(line) and line[col - 1] in '"\'':
                col += 1
            text = str(node.value)
            found = line.find(text, max(0, s.col - 1))
            if found >= 0:
                col = found + 1
        return Span(s.line, col + start, s.line, col + end)

    # -- values ----------------------------------------------------------------------------
    def quantity(self, node: Node | None, dim: Dim | tuple[Dim, ...], key: Key, what: str, *,
                 names: Mapping[str, Quantity] | None = None, constant: bool = True,
                 default: float | None = None, sample: str = '') -> ex.Expr | None:
        """Parse ``node`` as a value of dimension ``dim``; report and return None on a problem."""
        if node is None:
            return ex.Num(default) if default is not None else None
        dims = dim if isinstance(dim[0], tuple) else (dim,)
        self.smap.spans[key] = node.span
        self.smap.texts[key] = str(node.value)
        sample = sample or _sample(dims[0])
        val = node.value
        if isinstance(val, bool) or not isinstance(val, str | int | float):
            self.report(node.span, 'E004', f'{what} should be a value with a unit, like `{sample}`', '')
            return None
        if isinstance(val, int | float):
            if not math.isfinite(val):
                self.report(node.span, 'E103', f'{what} is not a finite number: `{val}`', f'write e.g. `{sample}`')
                return None
            if NONE in dims:
                return ex.Num(float(val))
            self.report(node.span, 'E101', f'{what} is a bare number {val}; it needs a unit',
                        f'write {_with_unit(val, dims[0])}')
            return None
        try:
            q = parse_expression(val, names)
        except ExprError as err:
            self.report(self._expr_span(node, err.start, err.end), err.code, f'{what}: {err.message}', err.help)
            return None
        if q.dim not in dims:
            if q.bare_number and NONE not in dims:
                self.report(node.span, 'E101', f'{what} is a bare number {val.strip()}; it needs a unit',
                            f'write {_with_unit(val.strip(), dims[0])}')
            else:
                self.report(node.span, 'E102', f'{what} should be {dim_name(dims[0])}, but `{val}` is {dim_name(q.dim)}',
                            f'write e.g. `{sample}`')
            return None
        if isinstance(q.expr, ex.Num) and not math.isfinite(q.expr.value):
            self.report(node.span, 'E103', f'{what} is not a finite number: `{val}`', f'write e.g. `{sample}`')
            return None
        if constant and not ex.is_constant(q.expr):
            self.report(node.span, 'E103', f'{what} must be a constant here, not an expression of time or distance',
                        f'write a single value, e.g. `{sample}`')
            return None
        for tname in sorted(ex.distances_used(q.expr)):
            if tname not in self.target_names:
                self.report(node.span, 'E201', f'{what}: distance({tname}) names no target',
                            did_you_mean(tname, self.target_names))
                return None
        return q.expr

    def number(self, node: Node | None, key: Key, what: str, *, dim: Dim | tuple[Dim, ...], default: float) -> float:
        """A constant quantity as a float (``default`` when absent or wrong)."""
        e = self.quantity(node, dim, key, what)
        if isinstance(e, ex.Num):
            return e.value
        return default

    def vec3(self, node: Node | None, key: Key, what: str, default: tuple[float, float, float] = (0.0, 0.0, 0.0),
             dim: Dim = LENGTH) -> tuple[float, float, float]:
        """A list of three constant quantities."""
        if node is None:
            return default
        self.smap.spans[key] = node.span
        items = node.children()
        vals = [self.number(n, (*key, i), f'{what}[{i}]', dim=dim, default=default[i] if i < 3 else 0.0)
                for i, n in enumerate(items[:3])]
        while len(vals) < 3:
            vals.append(0.0)
        return (vals[0], vals[1], vals[2])

    @staticmethod
    def weight(node: Node | None, default: float) -> float:
        """A weight (bare number)."""
        if node is None or isinstance(node.value, bool) or not isinstance(node.value, int | float):
            return default
        return float(node.value)

    # -- sections --------------------------------------------------------------------------
    def camera(self) -> CameraModel:
        cam = self.script.section('camera')
        g = cam.get if cam is not None else (lambda _k: None)
        image, sensor = g('image'), g('sensor')
        w = self.number(image.get('width') if image else None, ('camera', 'image', 'width'), 'camera image width',
                        dim=PIXELS, default=960.0)
        h = self.number(image.get('height') if image else None, ('camera', 'image', 'height'), 'camera image height',
                        dim=PIXELS, default=540.0)
        sw = self.number(sensor.get('width') if sensor else None, ('camera', 'sensor', 'width'), 'sensor width',
                         dim=LENGTH, default=23.76e-3)
        sh = self.number(sensor.get('height') if sensor else None, ('camera', 'sensor', 'height'), 'sensor height',
                         dim=LENGTH, default=13.365e-3)
        coc = self.number(g('circle_of_confusion'), ('camera', 'circle_of_confusion'), 'circle of confusion',
                          dim=LENGTH, default=0.03e-3)
        pp_node = g('principal_point')
        pp = (w / 2, h / 2)
        if pp_node is not None:
            items = pp_node.children()
            pp = (self.number(items[0], ('camera', 'principal_point', 0), 'principal point u', dim=PIXELS, default=w / 2),
                  self.number(items[1], ('camera', 'principal_point', 1), 'principal point v', dim=PIXELS, default=h / 2))
        focal = self.intrinsic(g('focal_length'), 'focal_length', 'focal length', LENGTH, (SPEED,),
                               IntrinsicLimits(0.015, 0.5, 0.007, 0.035))
        focus = self.intrinsic(g('focus_distance'), 'focus_distance', 'focus distance', LENGTH, (SPEED,),
                               IntrinsicLimits(4.0, 2000.0, 15.0, 8.0))
        aperture = self.intrinsic(g('aperture'), 'aperture', 'aperture', FSTOP, (PER_SECOND, (0, -1, 0, 0, 1)),
                                  IntrinsicLimits(1.2, 22.0, 3.0, 4.0))
        self.image_size = (w, h)
        return CameraModel(int(round(w)), int(round(h)), sw, sh, coc, focal, focus, aperture, pp)

    def intrinsic(self, node: Node | None, key: str, what: str, dim: Dim, rate_dims: tuple[Dim, ...],
                  default: IntrinsicLimits) -> IntrinsicLimits:
        if node is None:
            return default
        k = ('camera', key)
        self.smap.spans[k] = node.key_span or node.span
        fixed = node.get('fixed')
        if fixed is not None:
            v = self.number(fixed, (*k, 'fixed'), f'fixed {what}', dim=dim, default=default.initial)
            return IntrinsicLimits(v, v, 0.0, v)
        rng = node.get('range')
        items = rng.children() if rng is not None else []
        self.smap.spans[(*k, 'range')] = rng.span if rng is not None else node.span
        lo = self.number(items[0] if items else None, (*k, 'range', 0), f'{what} range minimum', dim=dim,
                         default=default.min)
        hi = self.number(items[1] if len(items) > 1 else None, (*k, 'range', 1), f'{what} range maximum', dim=dim,
                         default=default.max)
        rate = self.number(node.get('rate'), (*k, 'rate'), f'{what} rate', dim=rate_dims, default=default.rate_max)
        init_node = node.get('initial')
        mid = (lo + hi) / 2
        init = self.number(init_node, (*k, 'initial'), f'initial {what}', dim=dim, default=mid) if init_node else mid
        return IntrinsicLimits(lo, hi, rate, init)

    def depth_camera(self) -> DepthCameraModel:
        node = self.script.section('perception_camera')
        base = DepthCameraModel()
        if node is None:
            return base
        image = node.get('image')
        w = self.number(image.get('width') if image else None, ('perception_camera', 'image', 'width'),
                        'perception image width', dim=PIXELS, default=base.image_width_px)
        h = self.number(image.get('height') if image else None, ('perception_camera', 'image', 'height'),
                        'perception image height', dim=PIXELS, default=base.image_height_px)
        fov = self.number(node.get('fov'), ('perception_camera', 'fov'), 'perception field of view', dim=ANGLE,
                          default=base.horizontal_fov_rad)
        rng = node.get('depth_range')
        items = rng.children() if rng is not None else []
        dmin = self.number(items[0] if items else None, ('perception_camera', 'depth_range', 0), 'depth range minimum',
                           dim=LENGTH, default=base.depth_min_m)
        dmax = self.number(items[1] if len(items) > 1 else None, ('perception_camera', 'depth_range', 1),
                           'depth range maximum', dim=LENGTH, default=base.depth_max_m)
        noise = self.number(node.get('depth_noise'), ('perception_camera', 'depth_noise'), 'depth noise', dim=LENGTH,
                            default=base.depth_noise_m)
        return DepthCameraModel(int(round(w)), int(round(h)), fov, dmin, dmax, noise)

    def drone(self) -> DroneModel:
        node = self.script.section('drone')
        g = node.get if node is not None else (lambda _k: None)
        start = g('start')
        sg = start.get if start is not None else (lambda _k: None)
        pos = self.vec3(sg('position'), ('drone', 'start', 'position'), 'drone start position', (0.0, -10.0, 2.0))
        yaw = self.number(sg('yaw'), ('drone', 'start', 'yaw'), 'start yaw', dim=ANGLE, default=0.0)
        pitch = self.number(sg('pitch'), ('drone', 'start', 'pitch'), 'start pitch', dim=ANGLE, default=0.0)
        vmax = self.number(g('max_velocity'), ('drone', 'max_velocity'), 'max velocity', dim=SPEED, default=6.0)
        amax = self.number(g('max_acceleration'), ('drone', 'max_acceleration'), 'max acceleration',
                           dim=ACCELERATION, default=1.0)
        jmax = self.number(g('max_jerk'), ('drone', 'max_jerk'), 'max jerk', dim=JERK, default=4.0)
        gimbal = g('gimbal')
        gg = gimbal.get if gimbal is not None else (lambda _k: None)
        grate = self.number(gg('max_rate'), ('drone', 'gimbal', 'max_rate'), 'gimbal max rate', dim=ANGULAR_RATE,
                            default=0.25)
        prange = gg('pitch')
        pitems = prange.children() if prange is not None else []
        pmin = self.number(pitems[0] if pitems else None, ('drone', 'gimbal', 'pitch', 0), 'gimbal pitch minimum',
                           dim=ANGLE, default=-45 * DEG)
        pmax = self.number(pitems[1] if len(pitems) > 1 else None, ('drone', 'gimbal', 'pitch', 1),
                           'gimbal pitch maximum', dim=ANGLE, default=60 * DEG)
        fence = g('geofence')
        fmin = self.vec3(fence.get('min') if fence else None, ('drone', 'geofence', 'min'), 'geofence min',
                         (-100.0, -100.0, 0.5))
        fmax = self.vec3(fence.get('max') if fence else None, ('drone', 'geofence', 'max'), 'geofence max',
                         (100.0, 100.0, 40.0))
        if fence is not None:
            self.smap.spans[('drone', 'geofence')] = fence.key_span or fence.span
        dmin = self.number(g('safety_distance'), ('drone', 'safety_distance'), 'safety distance', dim=LENGTH,
                           default=2.0)
        return DroneModel(pos, yaw, pitch, vmax, amax, jmax, grate, pmin, pmax, Geofence(fmin, fmax), dmin)

    def controller(self) -> ControllerSettings:
        node = self.script.section('controller')
        if node is None:
            return ControllerSettings(0.3, 5)
        dt = self.number(node.get('dt'), ('controller', 'dt'), 'controller dt', dim=TIME, default=0.3)
        hn = node.get('horizon')
        horizon = int(hn.value) if hn is not None and isinstance(hn.value, int) else 5
        if hn is not None:
            self.smap.spans[('controller', 'horizon')] = hn.span
        solver = node.get('solver')
        cpu = self.number(node.get('max_cpu_time'), ('controller', 'max_cpu_time'), 'max CPU time', dim=TIME,
                          default=1.0)
        return ControllerSettings(dt, horizon, str(solver.value) if solver else 'ipopt', cpu)  # type: ignore[arg-type]

    def targets(self, moving_by_scene: dict[str, bool]) -> tuple[TargetSpec, ...]:
        out = []
        for decl in self.script.targets:
            n = decl.node
            k = ('target', decl.name)
            self.smap.spans[k] = decl.span
            size = n.get('size')
            h = self.number(size.get('height') if size else None, (*k, 'height'), f'height of {decl.name}',
                            dim=LENGTH, default=1.0)
            w = self.number(size.get('width') if size else None, (*k, 'width'), f'width of {decl.name}',
                            dim=LENGTH, default=1.0)
            pts = default_points(decl.cls, h, w)
            pnode = n.get('points')
            for pname, pn in (pnode.items() if pnode is not None else []):
                pts[pname] = self.vec3(pn, (*k, 'point', pname), f'point {decl.name}.{pname}')
                self.smap.spans[(*k, 'point', pname)] = pn.key_span or pn.span
            self.points[decl.name] = pts
            heading = self.number(n.get('heading'), (*k, 'heading'), f'heading of {decl.name}', dim=ANGLE, default=0.0)
            mv = n.get('moving')
            moving = bool(mv.value) if mv is not None else moving_by_scene.get(decl.name, False)
            out.append(TargetSpec(decl.name, decl.cls, h, w, pts, heading, moving))
        return tuple(out)

    def obstacles(self) -> tuple[ObstacleSpec, ...]:
        out = []
        for decl in self.script.obstacles:
            n = decl.node
            k = ('obstacle', decl.name)
            self.smap.spans[k] = decl.span
            pos = self.vec3(n.get('position'), (*k, 'position'), f'position of {decl.name}')
            h = self.number(n.get('height'), (*k, 'height'), f'height of {decl.name}', dim=LENGTH, default=1.0)
            r = self.number(n.get('radius'), (*k, 'radius'), f'radius of {decl.name}', dim=LENGTH, default=0.5)
            out.append(ObstacleSpec(decl.name, decl.cls, pos, h, r))
        return tuple(out)

    def scene(self) -> SceneSpec:
        node = self.script.section('scene')
        if node is None:
            return SceneSpec(motions={})
        motions: dict[str, Motion] = {}
        mnode = node.get('motion')
        for tname, m in (mnode.items() if mnode is not None else []):
            k = ('scene', 'motion', tname)
            self.smap.spans[k] = m.key_span or m.span
            if tname not in self.target_names:
                self.report(m.key_span or m.span, 'E201', f'scene motion for `{tname}`, which is not a target',
                            did_you_mean(tname, self.target_names))
                continue
            motions[tname] = self.motion(m, k, tname)
        for decl in self.script.targets:
            if decl.name not in motions and (mnode is None or decl.name not in mnode.value):
                self.report(decl.span, 'E205', f'target `{decl.name}` has no motion in `scene:`',
                            f'add `{decl.name}: {{static: [0m, 0m, 0.9m]}}` under scene → motion')
        ground = node.get('ground')
        lighting = node.get('lighting')
        exposure = LIGHTING_EXPOSURE.get(str(lighting.value), 1.0) if lighting is not None else 1.0
        expn = node.get('exposure')
        if expn is not None and isinstance(expn.value, int | float) and not isinstance(expn.value, bool):
            exposure = float(expn.value)
        gust = self.number(node.get('wind_gust'), ('scene', 'wind_gust'), 'wind gust', dim=ACCELERATION, default=0.0)
        return SceneSpec(motions, exposure, str(ground.value) if ground else 'grass', gust)

    def motion(self, m: Node, k: Key, tname: str) -> Motion:
        if m.get('static') is not None:
            return Static(self.vec3(m.get('static'), (*k, 'static'), f'position of {tname}'))
        if m.get('waypoints') is not None:
            pts = tuple(self.vec3(p, (*k, 'waypoints', i), f'waypoint {i} of {tname}')
                        for i, p in enumerate(m.get('waypoints').children()))  # type: ignore[union-attr]
            sp = m.get('speed')
            legs = max(1, len(pts) - 1 + (1 if m.get('loop') is not None and m.get('loop').value else 0))  # type: ignore[union-attr]
            if sp is not None and sp.is_seq:
                speeds = tuple(self.number(s, (*k, 'speed', i), f'speed {i} of {tname}', dim=SPEED, default=1.0)
                               for i, s in enumerate(sp.children()))
            else:
                v = self.number(sp, (*k, 'speed'), f'speed of {tname}', dim=SPEED, default=1.0)
                speeds = (v,) * legs
            loop = m.get('loop')
            return Waypoints(pts, speeds, bool(loop.value) if loop is not None else False)
        if m.get('constant_velocity') is not None:
            cv = m.get('constant_velocity')
            assert cv is not None
            return ConstantVelocity(self.vec3(cv.get('start'), (*k, 'start'), f'start of {tname}'),
                                    self.vec3(cv.get('velocity'), (*k, 'velocity'), f'velocity of {tname}', dim=SPEED))
        c = m.get('circle')
        assert c is not None
        return Circle(self.vec3(c.get('center'), (*k, 'center'), f'circle centre of {tname}'),
                      self.number(c.get('radius'), (*k, 'radius'), f'circle radius of {tname}', dim=LENGTH, default=1.0),
                      self.number(c.get('speed'), (*k, 'speed'), f'circle speed of {tname}', dim=SPEED, default=1.0),
                      self.number(c.get('start_angle'), (*k, 'start_angle'), f'start angle of {tname}', dim=ANGLE,
                                  default=0.0))

    # -- sequences -------------------------------------------------------------------------
    def effective_entries(self) -> list[dict[str, tuple[int, Node]]]:
        """For each sequence, the inherited keys it has: key -> (index of the defining sequence, node)."""
        seqs = self.script.sequences
        names: dict[str, int] = {}
        eff: list[dict[str, tuple[int, Node]]] = []
        for decl in seqs:
            own = {k: (decl.index, n) for k in INHERITED_KEYS if (n := decl.node.get(k)) is not None}
            base: dict[str, tuple[int, Node]] = {}
            same = decl.node.get('same')
            if same is not None:
                ref = str(same.value)
                src: int | None = None
                if ref == 'previous':
                    if decl.index == 0:
                        self.report(same.span, 'E204', '`same: previous` in the first sequence: there is no previous one',
                                    'remove `same:` or move the sequence after the one it copies')
                    else:
                        src = decl.index - 1
                elif ref in names:
                    src = names[ref]
                else:
                    later = [d.name for d in seqs[decl.index + 1:]]
                    hint = (f'`{ref}` comes later; `same:` can only copy an earlier sequence' if ref in later
                            else did_you_mean(ref, [*names, 'previous']))
                    self.report(same.span, 'E204', f'`same: {ref}` names no earlier sequence', hint)
                if src is not None:
                    base = dict(eff[src])
                    self.inherits[decl.index] = src
            base.update(own)
            eff.append(base)
            names.setdefault(decl.name, decl.index)
        return eff

    def sequences(self) -> tuple[Segment, ...]:
        seen: dict[str, Span] = {}
        for decl in self.script.sequences:
            if decl.name in seen:
                nn = decl.node.get('name')
                self.report(nn.span if nn else decl.span, 'E203', f'two sequences are called `{decl.name}`',
                            f'the first is on line {seen[decl.name].line}; give each sequence its own name')
            else:
                seen[decl.name] = decl.span
        eff = self.effective_entries()
        out = []
        t0 = 0.0
        for decl, entries in zip(self.script.sequences, eff, strict=True):
            k = ('seq', decl.index)
            self.smap.spans[k] = decl.span
            dur = self.number(decl.node.get('duration'), (*k, 'duration'), f'duration of sequence `{decl.name}`',
                              dim=TIME, default=1.0)
            seg = self.segment(decl.name, decl.index, t0, t0 + dur, entries)
            out.append(seg)
            t0 += dur
        return tuple(out)

    def segment(self, name: str, index: int, t0: float, t1: float, entries: dict[str, tuple[int, Node]]) -> Segment:
        k = ('seq', index)
        frame: list[FrameTerm] = []
        if 'frame' in entries:
            src, node = entries['frame']
            for j, (fkey, fnode) in enumerate(node.items()):
                term = self.frame_term(fkey, fnode, (*k, 'frame', j), f'sequence `{name}` frame `{fkey}`')
                if term is not None:
                    frame.append(term)
        focus = None
        if 'focus' in entries:
            _, node = entries['focus']
            self.smap.spans[(*k, 'focus')] = node.key_span or node.span
            near = self.quantity(node.get('near'), LENGTH, (*k, 'focus', 'near'), f'sequence `{name}` focus near',
                                 constant=False)
            far = self.quantity(node.get('far'), LENGTH, (*k, 'focus', 'far'), f'sequence `{name}` focus far',
                                constant=False)
            w = node.get('weight')
            wn = self.weight(w.get('near') if w else None, DEFAULT_FOCUS_WEIGHT) if near is not None else 0.0
            wf = self.weight(w.get('far') if w else None, DEFAULT_FOCUS_WEIGHT) if far is not None else 0.0
            if near is not None or far is not None:
                focus = FocusTerm(near, far, wn, wf)
        focal = None
        if 'focal_length' in entries:
            _, node = entries['focal_length']
            self.smap.spans[(*k, 'focal_length')] = node.key_span or node.span
            v = self.quantity(node.get('value'), LENGTH, (*k, 'focal_length', 'value'),
                              f'sequence `{name}` focal length', constant=False, sample='35mm')
            if v is not None:
                focal = FocalLengthTerm(v, self.weight(node.get('weight'), DEFAULT_FOCAL_WEIGHT))
        views: list[ViewTerm] = []
        if 'view' in entries:
            _, node = entries['view']
            items = node.children() if node.is_seq else [node]
            for j, vn in enumerate(items):
                vt = self.view_term(vn, (*k, 'view', j), f'sequence `{name}` view')
                if vt is not None:
                    views.append(vt)
        occ: tuple[str, ...] = ()
        col: tuple[str, ...] = ()
        if 'avoid' in entries:
            _, node = entries['avoid']
            occ = self.names_list(node.get('occlusion'), (*k, 'avoid', 'occlusion'), 'occlusion')
            cn = node.get('collision')
            if cn is not None and cn.value == 'all':
                col = tuple(self.target_names + self.obstacle_names)
            else:
                col = self.names_list(cn, (*k, 'avoid', 'collision'), 'collision')
        return Segment(name, t0, t1, tuple(frame), focus, focal, tuple(views), occ, col)

    def names_list(self, node: Node | None, key: Key, what: str) -> tuple[str, ...]:
        if node is None:
            return ()
        out = []
        known = self.target_names + self.obstacle_names
        for i, item in enumerate(node.children()):
            name = str(item.value)
            self.smap.spans[(*key, i)] = item.span
            if name not in known:
                self.report(item.span, 'E201', f'avoid {what}: `{name}` is neither a target nor an obstacle',
                            did_you_mean(name, known))
                continue
            out.append(name)
        return tuple(out)

    def frame_term(self, fkey: str, node: Node, key: Key, what: str) -> FrameTerm | None:
        self.smap.spans[key] = node.key_span or node.span
        tname, _, pname = fkey.partition('.')
        pname = pname or 'center'
        if tname not in self.target_names:
            self.report(node.key_span or node.span, 'E201', f'frame names unknown target `{tname}`',
                        did_you_mean(tname, self.target_names))
            return None
        pts = self.points.get(tname, {})
        if pname not in pts:
            self.report(node.key_span or node.span, 'E202', f'target `{tname}` has no point `{pname}`',
                        did_you_mean(pname, pts) or f'declare it under targets → {tname} → points')
            return None
        w, h = self.image_size
        at = node.get('at')
        items = at.children() if at is not None else []
        u = self.position(items[0] if items else None, w, u_positions(w), (*key, 'u'), f'{what} u')
        v = self.position(items[1] if len(items) > 1 else None, h, v_positions(h), (*key, 'v'), f'{what} v')
        wnode = node.get('weight')
        wu, wv = DEFAULT_FRAME_WEIGHT
        if wnode is not None and wnode.is_seq:
            ws = wnode.children()
            wu, wv = self.weight(ws[0], 1.0), self.weight(ws[1] if len(ws) > 1 else ws[0], 1.0)
        elif wnode is not None:
            wu = wv = self.weight(wnode, 1.0)
        if u is None or v is None:
            return None
        return FrameTerm(tname, pname, u, v, wu, wv)

    def position(self, node: Node | None, size: float, named: dict[str, float], key: Key, what: str) -> ex.Expr | None:
        """An image coordinate in px: a name, a fraction of ``size``, pixels, or an expression of those."""
        if node is None:
            return None
        names = {n: Quantity(ex.Num(v), PIXELS) for n, v in named.items()}
        raw = node.value
        if isinstance(raw, int | float) and not isinstance(raw, bool) and abs(raw) >= 2:
            # a fraction of the frame is 0..1; 320 is almost surely meant as pixels
            self.report(node.span, 'E101', f'{what} is a bare number {raw}; fractions of the frame are 0 to 1',
                        f'write {raw}px for pixels, or a fraction such as {min(abs(raw) / size, 1):.2g}')
            return None
        e = self.quantity(node, (PIXELS, NONE), key, what, names=names, constant=False)
        if e is None:
            return None
        q_dim = PIXELS
        if isinstance(node.value, int | float):
            q_dim = NONE
        else:
            try:
                q_dim = parse_expression(str(node.value), names).dim
            except ExprError:
                return None
        if q_dim == NONE:
            if isinstance(e, ex.Num):
                return ex.Num(e.value * size)
            return ex.Binary('*', e, ex.Num(size))
        return e

    def view_term(self, node: Node, key: Key, what: str) -> ViewTerm | None:
        self.smap.spans[key] = node.key_span or node.span
        tn = node.get('target')
        tname = str(tn.value) if tn is not None else ''
        if tname not in self.target_names:
            self.report(tn.span if tn else node.span, 'E201', f'view of unknown target `{tname}`',
                        did_you_mean(tname, self.target_names))
            return None
        angle = node.get('angle')
        if angle is not None:
            self.smap.spans[(*key, 'angle')] = angle.span
        az: ex.Expr | None = ex.Num(0.0)
        el: ex.Expr | None = ex.Num(0.0)
        if angle is not None and isinstance(angle.value, str):
            a, e = NAMED_ANGLES.get(angle.value, (0.0, 0.0))
            az, el = ex.Num(a), ex.Num(e)
        elif angle is not None and angle.is_map:
            az = self.quantity(angle.get('azimuth'), ANGLE, (*key, 'azimuth'), f'{what} azimuth', constant=False,
                               default=0.0)
            el = self.quantity(angle.get('elevation'), ANGLE, (*key, 'elevation'), f'{what} elevation',
                               constant=False, default=0.0)
        if node.get('elevation') is not None:
            el = self.quantity(node.get('elevation'), ANGLE, (*key, 'elevation'), f'{what} elevation', constant=False)
        dn = node.get('distance')
        dist: ex.Expr | None = None
        if dn is not None and dn.value != 'free':
            dist = self.quantity(dn, LENGTH, (*key, 'distance'), f'{what} distance', constant=False)
            if dist is None:
                return None
        w = node.get('weight')
        wr = self.weight(w.get('rotation') if w else None, DEFAULT_ROTATION_WEIGHT)
        wd = self.weight(w.get('distance') if w else None, DEFAULT_DISTANCE_WEIGHT) if dist is not None else 0.0
        if az is None or el is None:
            return None
        return ViewTerm(tname, az, el, dist, wr, wd)

    def run(self) -> Plan:
        camera = self.camera()
        depth = self.depth_camera()
        drone = self.drone()
        controller = self.controller()
        scene_node = self.script.section('scene')
        moving_by_scene: dict[str, bool] = {}
        motion_node = scene_node.get('motion') if scene_node is not None else None
        for tname, m in (motion_node.items() if motion_node is not None else []):
            moving_by_scene[tname] = m.get('static') is None
        self.check_names()
        targets = self.targets(moving_by_scene)
        obstacles = self.obstacles()
        scene = self.scene()
        segments = self.sequences()
        return Plan(self.script.name, camera, depth, drone, controller, targets, obstacles, scene, segments,
                    source_text=self.script.text, source_path=self.script.path)

    def check_names(self) -> None:
        targets = {t.name: t.span for t in self.script.targets}
        for o in self.script.obstacles:
            if o.name in targets:
                self.report(o.span, 'E203', f'`{o.name}` is both a target and an obstacle',
                            f'the target is on line {targets[o.name].line}; give each its own name')


def _sample(dim: Dim) -> str:
    return {LENGTH: '8m', TIME: '12s', ANGLE: '30deg', PIXELS: '320px', FSTOP: 'f/4', SPEED: '7mm/s',
            ACCELERATION: '1m/s^2', JERK: '4m/s^3', ANGULAR_RATE: '0.25rad/s', PER_SECOND: '3/s',
            NONE: '0.5'}.get(dim, '1')


def _with_unit(value: Any, dim: Dim) -> str:
    unit = {LENGTH: 'm', TIME: 's', ANGLE: 'deg', PIXELS: 'px', SPEED: 'm/s', ACCELERATION: 'm/s^2',
            JERK: 'm/s^3', ANGULAR_RATE: 'rad/s', PER_SECOND: '/s'}.get(dim)
    if dim == FSTOP:
        return f'f/{value}'
    return f'{value}{unit}' if unit else str(value)


def compile_script(script: Script) -> Compiled:
    """Compile without raising: the plan (None when the script has errors), diagnostics and spans."""
    if not script.well_formed:
        return Compiled(script, None, sort_diagnostics(script.diagnostics), SourceMap())
    comp = _Compiler(script)
    try:
        plan: Plan | None = comp.run()
    except (ArithmeticError, ValueError, TypeError, KeyError, IndexError, AttributeError, AssertionError) as exc:
        # Schema validation should make this unreachable; never let a script crash the tool.
        comp.report(script.root.span if script.root else Span(1, 1, 1, 1), 'E004',
                    f'the script could not be compiled ({type(exc).__name__}: {exc})', '')
        plan = None
    diags = sort_diagnostics([*script.diagnostics, *comp.diags])
    if has_errors(diags):
        plan = None
    return Compiled(script, plan, diags, comp.smap, comp.inherits)


def compile(script: Script, *, check: bool = True) -> Plan:  # noqa: A001 - the language's verb
    """The Plan of ``script``; raises :class:`ScriptError` when the script (or, with ``check``, the checker) finds errors."""
    if check:
        from shotlang.check import check_compiled

        compiled = compile_script(script)
        diags = check_compiled(compiled)
    else:
        compiled = compile_script(script)
        diags = compiled.diagnostics
    if compiled.plan is None or has_errors(diags):
        raise ScriptError([d for d in diags if d.severity == 'error'])
    return compiled.plan


__all__ = ['NAMED_ANGLES', 'Compiled', 'SourceMap', 'compile', 'compile_script', 'u_positions', 'v_positions']
