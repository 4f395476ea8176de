"""Rules of the depth of field: goals the thin lens cannot reach with any focus distance and aperture in range."""

from __future__ import annotations

from collections.abc import Iterable

from shotlang import expr as ex
from shotlang.compile import Compiled
from shotlang.diagnostics import Diagnostic
from shotlang.plan import Plan, Segment
from shotlang.rules._common import PROGRESS_SAMPLES, m, make, mm, value_at, view_distances
from shotlang.rules.registry import rule
from shotlang.thinlens import LensLimits, focus_and_aperture_for, far_range, near_range, reachable


def _lens(plan: Plan) -> LensLimits:
    cam = plan.camera
    return LensLimits(cam.focus_distance_m.min, cam.focus_distance_m.max, cam.aperture_fnum.min,
                      cam.aperture_fnum.max, cam.circle_of_confusion_m)


def _focal_candidates(plan: Plan, seg: Segment, p: float) -> list[float] | None:
    """Focal lengths in play at progress ``p``: the sequence's goal, else every value the lens can take."""
    lim = plan.camera.focal_length_m
    if seg.focal_length is not None:
        v = value_at(seg.focal_length.value_m, seg, p, view_distances(seg))
        return None if v is None else [min(max(v, lim.min), lim.max)]
    if lim.min >= lim.max:
        return [lim.min]
    n = 48
    return [lim.min * (lim.max / lim.min) ** (k / (n - 1)) for k in range(n)] if lim.min > 0 else [lim.max]


def _explain(f: float, lens: LensLimits, near: float | None, far: float | None) -> str:
    if near is not None and far is not None:
        if near >= far:
            return f'the near limit {m(near)} is not in front of the far limit {m(far)}'
        sol = focus_and_aperture_for(f, near, far, lens.coc_m)
        if sol is None:
            return f'no focus distance gives near {m(near)} and far {m(far)} at {mm(f)}'
        focus, aperture = sol
        return (f'at {mm(f)} near {m(near)} and far {m(far)} need focus {m(focus)} and f/{aperture:.3g}; the lens has '
                f'focus {m(lens.focus_min_m)}-{m(lens.focus_max_m)} and f/{lens.aperture_min:g}-f/{lens.aperture_max:g}')
    if near is not None:
        lo, hi = near_range(f, lens)
        return f'at {mm(f)} the near limit can only be between {m(lo)} and {m(hi)}, not {m(near)}'
    assert far is not None
    lo, hi = far_range(f, lens)
    return f'at {mm(f)} the far limit can only be between {m(lo)} and {m(hi)}, not {m(far)}'


@rule('E303', 'dof-unreachable')
def dof_unreachable(compiled: Compiled) -> Iterable[Diagnostic]:
    """A depth-of-field goal the lens cannot reach with any focus distance and aperture in range.

    With the thin lens, H = f²/(A c) + f, D_n = F (H − f)/(H + F − 2f) and
    D_f = F (H − f)/(H − F) (∞ when F ≥ H).  D_n grows with the focus distance F and falls
    with the f-number A; D_f grows with both.  So at focal length f the near limit can only lie
    between D_n(F_min, A_max) and D_n(F_max, A_min), the far limit between D_f(F_min, A_min)
    and D_f(F_max, A_max); asking for both fixes F = 2 D_n D_f/(D_n + D_f) and one A.  Goals
    that use ``distance(target)`` are evaluated at the viewing distance the sequence sets, at
    the focal lengths in play (the sequence's focal-length goal, else the lens's whole range).

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
            focal_length: {value: 35mm}
            focus: {near: distance(actor) - 7.5m}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
            focal_length: {value: 35mm}
            focus: {near: distance(actor) - 3m}
    """
    plan = compiled.plan
    assert plan is not None
    lens = _lens(plan)
    if lens.coc_m <= 0 or lens.focus_min_m <= 0 or lens.aperture_min <= 0:
        return
    for i, seg in enumerate(plan.segments):
        focus = seg.focus
        if focus is None or not _evaluable(seg):
            continue
        dists = view_distances(seg)
        progress = PROGRESS_SAMPLES if _varies(seg) else (0.0,)
        for p in progress:
            near = value_at(focus.near_m, seg, p, dists) if focus.near_m is not None and focus.weight_near > 0 else None
            far = value_at(focus.far_m, seg, p, dists) if focus.far_m is not None and focus.weight_far > 0 else None
            if near is None and far is None:
                break
            focals = _focal_candidates(plan, seg, p)
            if focals is None:
                break
            bad_near = near is not None and near <= 0
            if not bad_near and any(reachable(f, lens, near, far) for f in focals):
                continue
            key = 'near' if near is not None and (far is None or bad_near or not any(
                reachable(f, lens, near, None) for f in focals)) else 'far'
            span = compiled.source_map.span('seq', i, 'focus', key)
            when = f' at {p:.0%} of the sequence' if len(progress) > 1 else ''
            if bad_near:
                why = f'the near limit would be {m(near)} (at or behind the camera)'  # type: ignore[arg-type]
            else:
                f_show = focals[0] if len(focals) == 1 else focals[-1]
                why = _explain(f_show, lens, near, far)
                if len(focals) > 1:
                    why = f'no focal length in {mm(focals[0])}-{mm(focals[-1])} works; e.g. ' + why
            yield make(compiled, span, 'E303', f'sequence `{seg.name}`: depth of field out of reach{when}: {why}',
                       'change the goal, the viewing distance or the lens limits')
            break


def _varies(seg: Segment) -> bool:
    exprs = [e for e in (seg.focus.near_m if seg.focus else None, seg.focus.far_m if seg.focus else None,
                         seg.focal_length.value_m if seg.focal_length else None) if e is not None]
    exprs += [e for e in view_distances(seg).values()]
    return not all(ex.is_constant(e) or (not _reads_time(e)) for e in exprs)


def _reads_time(e: ex.Expr) -> bool:
    if isinstance(e, ex.Var):
        return True
    if isinstance(e, ex.Call):
        return e.func in ('ramp', 'ease') or any(_reads_time(a) for a in e.args)
    if isinstance(e, ex.Unary):
        return _reads_time(e.operand)
    if isinstance(e, ex.Binary):
        return _reads_time(e.left) or _reads_time(e.right)
    return False


def _needed_distances(seg: Segment) -> set[str]:
    out: set[str] = set()
    for e in (seg.focus.near_m if seg.focus else None, seg.focus.far_m if seg.focus else None,
              seg.focal_length.value_m if seg.focal_length else None):
        if e is not None:
            out |= ex.distances_used(e)
    return out


def _evaluable(seg: Segment) -> bool:
    return _needed_distances(seg) <= set(view_distances(seg))


@rule('N303', 'dof-check-skipped', severity='note')
def dof_check_skipped(compiled: Compiled) -> Iterable[Diagnostic]:
    """The depth-of-field reachability check (E303) was skipped: a goal uses ``distance(target)`` and the sequence fixes no viewing distance for it.

    With ``distance: free`` (or no view of that target) the distance is the solver's choice,
    so the goal cannot be checked before flying.  This is a note, not a problem.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: free}
            focus: {near: distance(actor) - 3m}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
            focus: {near: distance(actor) - 3m}
    """
    plan = compiled.plan
    assert plan is not None
    for i, seg in enumerate(plan.segments):
        if seg.focus is None or _evaluable(seg):
            continue
        missing = sorted(_needed_distances(seg) - set(view_distances(seg)))
        key = 'near' if seg.focus.near_m is not None else 'far'
        yield make(compiled, compiled.source_map.span('seq', i, 'focus', key), 'N303',
                   f'sequence `{seg.name}`: depth-of-field reachability not checked: the viewing distance to '
                   f'{", ".join(missing)} is left to the solver', 'give the view a distance to have it checked',
                   severity='note')



