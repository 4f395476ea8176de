"""Rules of the cine camera: values inside the lens ranges, ramps the rate limits can follow, sane ranges."""

from __future__ import annotations

import math
from collections.abc import Iterable

from shotlang import expr as ex
from shotlang.compile import Compiled
from shotlang.diagnostics import Diagnostic
from shotlang.rules._common import make, mm, samples
from shotlang.rules.registry import rule

_INTRINSICS = (('focal_length', 'focal length', 'focal_length_m', mm),
               ('focus_distance', 'focus distance', 'focus_distance_m', lambda x: f'{x:.4g} m'),
               ('aperture', 'aperture', 'aperture_fnum', lambda x: f'f/{x:.3g}'))


@rule('E301', 'outside-camera-range')
def outside_camera_range(compiled: Compiled) -> Iterable[Diagnostic]:
    """A value outside the camera's range: a start value of an intrinsic, or a desired focal length the lens cannot reach.

    The MPC keeps every intrinsic inside its range (the constraint set C), so a goal outside
    it can never be met.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            focal_length: {value: 600mm}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            focal_length: {value: 450mm}
    """
    plan = compiled.plan
    assert plan is not None
    smap = compiled.source_map
    for key, words, attr, fmt in _INTRINSICS:
        lim = getattr(plan.camera, attr)
        if lim.min <= lim.max and not (lim.min <= lim.initial <= lim.max):
            yield make(compiled, smap.span('camera', key, 'initial'), 'E301',
                       f'initial {words} {fmt(lim.initial)} is outside the range {fmt(lim.min)} to {fmt(lim.max)}',
                       'move the initial value into the range')
    lim = plan.camera.focal_length_m
    for i, seg in enumerate(plan.segments):
        if seg.focal_length is None:
            continue
        vals = samples(seg.focal_length.value_m, seg)
        if not vals:
            continue
        lo = min(vals, key=lambda pv: pv[1])
        hi = max(vals, key=lambda pv: pv[1])
        for p, v in (lo, hi):
            if v < lim.min * (1 - 1e-9) or v > lim.max * (1 + 1e-9):
                when = '' if len(vals) == 1 else f' at {p:.0%} of the sequence'
                yield make(compiled, smap.span('seq', i, 'focal_length', 'value'), 'E301',
                           f'sequence `{seg.name}` asks for focal length {mm(v)}{when}, outside the lens range '
                           f'{mm(lim.min)} to {mm(lim.max)}', f'keep the focal length within {mm(lim.min)}-{mm(lim.max)}')
                break


def _ramp_rate(expr: ex.Expr, duration_s: float) -> float | None:
    """Largest rate (unit/s) of a ramp/ease of constants; None for other expressions."""
    if isinstance(expr, ex.Call) and expr.func in ('ramp', 'ease') and all(isinstance(a, ex.Num) for a in expr.args):
        a, b = (x.value for x in expr.args)  # type: ignore[union-attr]
        # smoothstep 3p² − 2p³ has its steepest slope, 1.5, at p = 1/2
        return abs(b - a) / duration_s * (1.5 if expr.func == 'ease' else 1.0)
    return None


@rule('E302', 'ramp-too-fast')
def ramp_too_fast(compiled: Compiled) -> Iterable[Diagnostic]:
    """A ramp faster than its rate limit can follow over the sequence's duration.

    ``ramp(a, b)`` changes at |b − a| / duration (``ease`` peaks at 1.5 times that).  A
    focal-length goal is limited by the lens's zoom ``rate``; a viewpoint that moves (a ramped
    azimuth, elevation or distance at a set distance) by the drone's ``max_velocity`` along
    the path it implies around the target.  A faster ramp makes the shot lag behind the script.

    Failing::

        sequences:
          - name: zoom
            duration: 12s
            focal_length: {value: "ramp(35mm, 450mm)"}

    Fixed::

        sequences:
          - name: zoom
            duration: 60s
            focal_length: {value: "ramp(35mm, 450mm)"}
    """
    plan = compiled.plan
    assert plan is not None
    avail = plan.camera.focal_length_m.rate_max
    for i, seg in enumerate(plan.segments):
        if seg.focal_length is None or seg.duration_s <= 0:
            continue
        expr = seg.focal_length.value_m
        need = _ramp_rate(expr, seg.duration_s)
        if need is None:
            vals = samples(expr, seg, progress=tuple(k / 100 for k in range(101)))
            if not vals or len(vals) < 2:
                continue
            dt = seg.duration_s / 100
            need = max(abs(b[1] - a[1]) / dt for a, b in zip(vals, vals[1:], strict=False))
        if need > avail * (1 + 1e-9):
            span = compiled.source_map.span('seq', i, 'focal_length', 'value')
            slowest = need / avail * seg.duration_s if avail > 0 else float('inf')
            yield make(compiled, span, 'E302',
                       f'sequence `{seg.name}` changes the focal length at {mm(need)}/s, but the lens zooms at most '
                       f'{mm(avail)}/s', f'make the sequence at least {slowest:.3g} s long, or ramp over a smaller range')
    yield from _view_too_fast(compiled)


def _view_too_fast(compiled: Compiled) -> Iterable[Diagnostic]:
    """Speed the drone needs to follow a moving viewpoint (relative to the target), against max_velocity."""
    plan = compiled.plan
    assert plan is not None
    vmax = plan.drone.velocity_max_m_s
    n = 100
    progress = tuple(k / n for k in range(n + 1))
    for i, seg in enumerate(plan.segments):
        if seg.duration_s <= 0:
            continue
        for j, view in enumerate(seg.view):
            if view.distance_m is None:
                continue
            series = []
            for e in (view.distance_m, view.azimuth_rad, view.elevation_rad):
                s = samples(e, seg, progress=progress)
                if not s:
                    break
                series.append([v for _, v in s] if len(s) > 1 else [s[0][1]] * (n + 1))
            if len(series) < 3:
                continue
            d, az, el = series
            pts = [(r * math.cos(e) * math.cos(a), r * math.cos(e) * math.sin(a), r * math.sin(e))
                   for r, a, e in zip(d, az, el, strict=True)]
            dt = seg.duration_s / n
            need = max(math.dist(p, q) / dt for p, q in zip(pts, pts[1:], strict=False))
            if need > vmax * (1 + 1e-6):
                key = next((k for k in ('azimuth', 'elevation', 'distance')
                            if compiled.source_map.span('seq', i, 'view', j, k) is not None), 'distance')
                yield make(compiled, compiled.source_map.span('seq', i, 'view', j, key), 'E302',
                           f'sequence `{seg.name}`: the viewpoint around {view.target} moves at {need:.3g} m/s, but the '
                           f'drone flies at most {vmax:g} m/s',
                           f'make the sequence at least {need / vmax * seg.duration_s:.3g} s long, or move less')


@rule('E304', 'inverted-range')
def inverted_range(compiled: Compiled) -> Iterable[Diagnostic]:
    """A range whose minimum is above its maximum (lens intrinsics, gimbal pitch, geofence, depth range).

    Failing::

        drone:
          start: {position: [3m, -12m, 2m]}
          geofence: {min: [-100m, -100m, 40m], max: [100m, 100m, 0.5m]}

    Fixed::

        drone:
          start: {position: [3m, -12m, 2m]}
          geofence: {min: [-100m, -100m, 0.5m], max: [100m, 100m, 40m]}
    """
    plan = compiled.plan
    assert plan is not None
    smap = compiled.source_map
    for key, words, attr, fmt in _INTRINSICS:
        lim = getattr(plan.camera, attr)
        if lim.min > lim.max:
            yield make(compiled, smap.span('camera', key, 'range'), 'E304',
                       f'{words} range goes from {fmt(lim.min)} down to {fmt(lim.max)}', 'write the smaller value first')
    d = plan.drone
    if d.gimbal_pitch_min_rad > d.gimbal_pitch_max_rad:
        yield make(compiled, smap.span('drone', 'gimbal', 'pitch', 0), 'E304',
                   'gimbal pitch range has its minimum above its maximum', 'write the smaller value first')
    for axis, lo, hi in zip('xyz', d.geofence.min_world, d.geofence.max_world, strict=True):
        if lo > hi:
            yield make(compiled, smap.span('drone', 'geofence', 'min', 'xyz'.index(axis)), 'E304',
                       f'geofence min {axis} = {lo:g} m is above max {axis} = {hi:g} m', 'swap the two values')
    dc = plan.depth_camera
    if dc.depth_min_m > dc.depth_max_m:
        yield make(compiled, smap.span('perception_camera', 'depth_range', 0), 'E304',
                   'perception depth range has its minimum above its maximum', 'write the smaller value first')
