"""Rules of image composition: points inside the frame, points of one target in a possible order."""

from __future__ import annotations

from collections.abc import Iterable

from shotlang.compile import Compiled
from shotlang.diagnostics import Diagnostic
from shotlang.rules._common import make, samples
from shotlang.rules.registry import rule

#: Views steeper than this (rad) may put a target's top anywhere relative to its bottom.
_STEEP_ELEVATION_RAD = 1.2


@rule('E401', 'point-outside-frame')
def point_outside_frame(compiled: Compiled) -> Iterable[Diagnostic]:
    """A composition point outside the image (pixels beyond the image size, or a fraction outside 0..1).

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            frame:
              actor.nose: {at: [1.2, upper-third]}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            frame:
              actor.nose: {at: [0.8, upper-third]}
    """
    plan = compiled.plan
    assert plan is not None
    w, h = plan.camera.image_width_px, plan.camera.image_height_px
    for i, seg in enumerate(plan.segments):
        for j, term in enumerate(seg.frame):
            for axis, expr, size in (('u', term.u_px, w), ('v', term.v_px, h)):
                vals = samples(expr, seg)
                if not vals:
                    continue
                bad = [pv for pv in vals if not (-1e-9 <= pv[1] <= size + 1e-9)]
                if bad:
                    p, v = bad[0]
                    when = f' at {p:.0%} of the sequence' if len(vals) > 1 else ''
                    yield make(compiled, compiled.source_map.span('seq', i, 'frame', j, axis), 'E401',
                               f'{term.target}.{term.point} would be at {axis} = {v:.1f} px{when}, outside the image '
                               f'(0-{size} px)', f'use a value between 0 and {size}px (or a fraction between 0 and 1)')


@rule('E402', 'impossible-point-order')
def impossible_point_order(compiled: Compiled) -> Iterable[Diagnostic]:
    """Two points of one target asked in an order the camera cannot see, such as the nose below the hips.

    A point higher on the target (larger z in its frame) appears higher in the image (smaller
    v) for any gimbal pitch short of looking straight down, so asking for the opposite can
    never be met.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            frame:
              actor.nose: {at: [center, lower-third]}
              actor.hips: {at: [center, upper-third]}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            frame:
              actor.nose: {at: [center, upper-third]}
              actor.hips: {at: [center, lower-third]}
    """
    plan = compiled.plan
    assert plan is not None
    points = {t.name: t.points for t in plan.targets}
    for i, seg in enumerate(plan.segments):
        steep = set()
        for v in seg.view:
            vals = samples(v.elevation_rad, seg)
            if vals is None or any(abs(x) > _STEEP_ELEVATION_RAD for _, x in vals):
                steep.add(v.target)
        terms = list(enumerate(seg.frame))
        for ja, a in terms:
            for jb, b in terms:
                if ja >= jb or a.target != b.target or a.target in steep or min(a.weight_v, b.weight_v) <= 0:
                    continue
                pa, pb = points[a.target].get(a.point), points[b.target].get(b.point)
                va, vb = samples(a.v_px, seg), samples(b.v_px, seg)
                if pa is None or pb is None or not va or not vb:
                    continue
                dz = pa[2] - pb[2]
                horiz = max(abs(pa[0] - pb[0]), abs(pa[1] - pb[1]))
                if abs(dz) <= max(horiz, 1e-6):
                    continue
                hi_term, lo_term, hi_v, lo_v, j_hi = (a, b, va, vb, ja) if dz > 0 else (b, a, vb, va, jb)
                n = min(len(hi_v), len(lo_v))
                hv = hi_v if len(hi_v) > 1 else hi_v * len(lo_v)
                lv = lo_v if len(lo_v) > 1 else lo_v * len(hi_v)
                for (p, vh), (_, vl) in zip(hv, lv, strict=False):
                    if vh > vl + 0.5:
                        hp = points[hi_term.target][hi_term.point][2]
                        lp = points[lo_term.target][lo_term.point][2]
                        yield make(compiled, compiled.source_map.span('seq', i, 'frame', j_hi, 'v'), 'E402',
                                   f'{hi_term.target}.{hi_term.point} is above {lo_term.target}.{lo_term.point} on the '
                                   f'target ({hp:.2f} m vs {lp:.2f} m) but is asked lower in the image '
                                   f'(v {vh:.0f} px > {vl:.0f} px)',
                                   f'give {hi_term.target}.{hi_term.point} a smaller v than {lo_term.point}')
                        break
                del n
