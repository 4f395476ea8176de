"""Render compiled values for people: SI numbers back in mm, m, deg and px (used by ``shot compile``)."""

from __future__ import annotations

import math
from collections.abc import Callable

from shotlang import expr as ex
from shotlang.plan import Plan, Segment

NumFmt = Callable[[float], str]


def _fmt(scale: float, unit: str) -> NumFmt:
    def f(v: float) -> str:
        return f'{v * scale:.4g}{unit}'
    return f


MM = _fmt(1000.0, 'mm')
METRES = _fmt(1.0, 'm')
DEGREES = _fmt(180.0 / math.pi, 'deg')
PIXELS = _fmt(1.0, 'px')


def render(e: ex.Expr, num: NumFmt) -> str:
    """Text of ``e`` with its constants shown by ``num``; ramps and distances kept as written."""
    if isinstance(e, ex.Num):
        return num(e.value)
    if isinstance(e, ex.Var):
        return e.name
    if isinstance(e, ex.Distance):
        return f'distance({e.target})'
    if isinstance(e, ex.Unary):
        return f'-{render(e.operand, num)}'
    if isinstance(e, ex.Binary):
        if e.op in '*/':
            # a factor such as `progress * 10m`: show the plain factor without a unit when it is not the value
            left = render(e.left, num)
            right = render(e.right, num)
            return f'{left} {e.op} {right}'
        return f'{render(e.left, num)} {e.op} {render(e.right, num)}'
    return f'{e.func}({", ".join(render(a, num) for a in e.args)})'


def _w(*ws: float) -> str:
    return 'w ' + '/'.join(f'{w:g}' for w in ws)


def segment_rows(seg: Segment) -> list[tuple[str, str, str]]:
    """(term, desired value, weights) rows of one segment."""
    rows = []
    for t in seg.frame:
        rows.append((f'frame {t.target}.{t.point}', f'u {render(t.u_px, PIXELS)}, v {render(t.v_px, PIXELS)}',
                     _w(t.weight_u, t.weight_v)))
    if seg.focus is not None:
        if seg.focus.near_m is not None:
            rows.append(('focus near', render(seg.focus.near_m, METRES), _w(seg.focus.weight_near)))
        if seg.focus.far_m is not None:
            rows.append(('focus far', render(seg.focus.far_m, METRES), _w(seg.focus.weight_far)))
    if seg.focal_length is not None:
        rows.append(('focal length', render(seg.focal_length.value_m, MM), _w(seg.focal_length.weight)))
    for v in seg.view:
        dist = 'free' if v.distance_m is None else render(v.distance_m, METRES)
        rows.append((f'view {v.target}', f'azimuth {render(v.azimuth_rad, DEGREES)}, elevation '
                     f'{render(v.elevation_rad, DEGREES)}, distance {dist}', _w(v.weight_rotation, v.weight_distance)))
    if seg.avoid_occlusion:
        rows.append(('avoid occlusion', ', '.join(seg.avoid_occlusion), ''))
    if seg.avoid_collision:
        rows.append(('avoid collision', ', '.join(seg.avoid_collision), ''))
    return rows


def timeline_table(plan: Plan) -> str:
    """The plan as a readable timeline: one block per sequence, one row per objective term."""
    cam, dr = plan.camera, plan.drone
    lines = [
        f'shot {plan.name!r}: {len(plan.segments)} sequence(s), {plan.duration_s:g} s',
        f'camera {cam.image_width_px}x{cam.image_height_px} px; focal {MM(cam.focal_length_m.min)}-'
        f'{MM(cam.focal_length_m.max)} at {MM(cam.focal_length_m.rate_max)}/s; focus '
        f'{METRES(cam.focus_distance_m.min)}-{METRES(cam.focus_distance_m.max)}; aperture f/{cam.aperture_fnum.min:g}-'
        f'f/{cam.aperture_fnum.max:g}',
        f'drone start ({", ".join(f"{x:g}" for x in dr.start_position_world)}) m; d_min {dr.safety_distance_m:g} m; '
        f'controller dt {plan.controller.dt_s:g} s, N = {plan.controller.horizon_steps}, {plan.controller.solver}',
        f'targets: {", ".join(f"{t.name} ({t.cls})" for t in plan.targets) or "none"}',
        '',
    ]
    for seg in plan.segments:
        lines.append(f'{seg.t0_s:7.2f}-{seg.t1_s:<7.2f} s  {seg.name}')
        rows = segment_rows(seg) or [('(no goals)', '', '')]
        w0 = max(len(r[0]) for r in rows)
        w1 = max(len(r[1]) for r in rows)
        for term, value, weights in rows:
            lines.append(f'    {term:<{w0}}  {value:<{w1}}  {weights}'.rstrip())
    return '\n'.join(lines)


__all__ = ['DEGREES', 'METRES', 'MM', 'PIXELS', 'render', 'segment_rows', 'timeline_table']
