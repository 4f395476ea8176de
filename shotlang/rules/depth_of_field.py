"""Rules of the depth of field: goals the thin lens cannot reach with any focus distance and aperture in range."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable
from dataclasses import dataclass

from shotlang import expr as ex
from shotlang.compile import Compiled
from shotlang.diagnostics import Diagnostic
from shotlang.plan import Plan, Segment, Static
from shotlang.rules._common import PROGRESS_SAMPLES, m, make, mm, value_at, view_distances
from shotlang.rules.registry import rule
from shotlang.thinlens import LensLimits, far_range, focus_and_aperture_for, near_range

#: Drone-target distances tried inside a range the scene implies.
_DISTANCE_SAMPLES = 24


def _lens(plan: Plan) -> LensLimits:
    cam = plan.camera
    return LensLimits(cam.focus_distance_m.min, cam.focus_distance_m.max, cam.aperture_fnum.min,
                      cam.aperture_fnum.max, cam.circle_of_confusion_m)


def distance_range(plan: Plan, target: str) -> tuple[float, float] | None:
    """Drone-target distances (m) the scene allows: a static target seen from anywhere in the geofence beyond d_min.

    None when the target moves or the scene does not place it.
    """
    motion = plan.scene.motions.get(target)
    if not isinstance(motion, Static):
        return None
    fence = plan.drone.geofence
    p = motion.position_world
    nearest = [min(max(x, lo), hi) for x, lo, hi in zip(p, fence.min_world, fence.max_world, strict=True)]
    farthest = [lo if abs(x - lo) > abs(x - hi) else hi for x, lo, hi in zip(p, fence.min_world, fence.max_world,
                                                                                strict=True)]
    lo = max(math.dist(p, nearest), plan.drone.safety_distance_m)
    hi = math.dist(p, farthest)
    if not (0 < lo <= hi):
        return None
    return lo, hi


def _samples_between(lo: float, hi: float, n: int = _DISTANCE_SAMPLES) -> list[float]:
    if hi <= lo * (1 + 1e-9):
        return [lo]
    return [lo * (hi / lo) ** (k / (n - 1)) for k in range(n)]


def _needed_distances(seg: Segment) -> set[str]:
    out: set[str] = set()
    for e in (seg.focus.near_m if seg.focus else None, seg.focus.far_m if seg.focus else None,
              seg.focal_length.value_m if seg.focal_length else None):
        if e is not None:
            out |= ex.distances_used(e)
    return out


def implied_distances(plan: Plan, seg: Segment) -> dict[str, list[float]] | None:
    """Distances to try for each target a goal reads that the sequence gives no viewing distance; None if unknown."""
    fixed = view_distances(seg)
    out: dict[str, list[float]] = {}
    for name in sorted(_needed_distances(seg) - set(fixed)):
        rng = distance_range(plan, name)
        if rng is None:
            return None
        out[name] = _samples_between(*rng)
    return out if len(out) <= 2 else None


def _focal_samples(plan: Plan) -> list[float]:
    """Focal lengths to try when the sequence sets none: the lens's whole range (log-spaced)."""
    lim = plan.camera.focal_length_m
    if lim.min >= lim.max or lim.min <= 0:
        return [lim.max]
    n = 48
    return [lim.min * (lim.max / lim.min) ** (k / (n - 1)) for k in range(n)]


def _margins(f: float, near: float | None, far: float | None, lens: LensLimits) -> list[float]:
    """Relative margins of each condition for the goals at focal length ``f`` (all >= 0 when reachable)."""
    bad = -math.inf
    if near is not None and near <= 0:
        return [near, bad]
    if near is not None and far is not None:
        if far <= near:
            return [(far - near) / near, bad, bad, bad, bad]
        sol = focus_and_aperture_for(f, near, far, lens.coc_m)
        if sol is None:
            return [0.0, bad, bad, bad, bad]
        focus, aperture = sol
        return [0.0, (focus - lens.focus_min_m) / lens.focus_min_m, (lens.focus_max_m - focus) / lens.focus_max_m,
                (aperture - lens.aperture_min) / lens.aperture_min, (lens.aperture_max - aperture) / lens.aperture_max]
    if near is not None:
        lo, hi = near_range(f, lens)
        return [(near - lo) / lo, (hi - near) / hi]
    if far is not None:
        lo, hi = far_range(f, lens)
        return [(far - lo) / lo, 1.0 if math.isinf(hi) else (hi - far) / hi]
    return []


@dataclass(frozen=True)
class _Corner:
    f: float
    near: float | None
    far: float | None
    margins: tuple[float, ...]


def _corner(plan: Plan, seg: Segment, lens: LensLimits, p: float, dists: dict[str, ex.Expr],
            f_free: float | None) -> _Corner | None:
    """Goals and margins at progress ``p`` with these distances (and focal length, when the sequence sets none)."""
    focus = seg.focus
    assert focus is not None
    near = value_at(focus.near_m, seg, p, dists) if focus.near_m is not None and focus.weight_near > 0 else None
    far = value_at(focus.far_m, seg, p, dists) if focus.far_m is not None and focus.weight_far > 0 else None
    if near is None and far is None:
        return None
    lim = plan.camera.focal_length_m
    if f_free is None:
        assert seg.focal_length is not None
        v = value_at(seg.focal_length.value_m, seg, p, dists)
        if v is None:
            return None
        f = min(max(v, lim.min), lim.max)
    else:
        f = f_free
    return _Corner(f, near, far, tuple(_margins(f, near, far, lens)))


def _reachable_at(plan: Plan, seg: Segment, lens: LensLimits, p: float,
                  implied: dict[str, list[float]]) -> tuple[bool, _Corner | None]:
    """Whether the goals at ``p`` can be met for some implied distance and free focal length; the best corner.

    The free parameters (implied distances, the focal length when the sequence sets none) are
    sampled; between neighbouring samples the goals change continuously, so a cell passes when
    each condition holds at one of its corners at least (a goal met exactly at one in-between
    distance, as with a fixed aperture, is then not reported).
    """
    fixed = view_distances(seg)
    axes: list[list[float]] = [implied[n] for n in implied]
    f_axis = _focal_samples(plan) if seg.focal_length is None else [math.nan]
    axes.append(f_axis)
    names = list(implied)
    cache: dict[tuple[int, ...], _Corner | None] = {}

    def corner(idx: tuple[int, ...]) -> _Corner | None:
        if idx not in cache:
            dists = {**fixed, **{n: ex.Num(axes[k][idx[k]]) for k, n in enumerate(names)}}
            f_free = None if seg.focal_length is not None else axes[-1][idx[-1]]
            cache[idx] = _corner(plan, seg, lens, p, dists, f_free)
        return cache[idx]

    best: _Corner | None = None
    cells = itertools.product(*(range(max(1, len(a) - 1)) for a in axes))
    for cell in cells:
        steps = [(0, 1) if len(a) > 1 else (0,) for a in axes]
        corners = [corner(tuple(c + d for c, d in zip(cell, delta, strict=True)))
                   for delta in itertools.product(*steps)]
        valid = [c for c in corners if c is not None]
        if not valid:
            return True, None  # the goals cannot be evaluated here: nothing to report
        for c in valid:
            if best is None or min(c.margins, default=0) > min(best.margins, default=0):
                best = c
        n = len(valid[0].margins)
        if all(max(c.margins[j] for c in valid) >= -1e-3 for j in range(n)):
            return True, best
    return False, best


def _explain(f: float, lens: LensLimits, near: float | None, far: float | None) -> str:
    """Why the goals cannot be met at focal length ``f``, with the numbers."""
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
    are checked at the focal lengths in play (the sequence's focal-length goal, else the lens's
    whole range).  A goal that uses ``distance(target)`` is evaluated at the viewing distance
    the sequence sets; when the distance is free and the target static, at every distance the
    geofence allows beyond d_min, and it is an error only if none of them works.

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
        implied = implied_distances(plan, seg) if seg.focus is not None else None
        if seg.focus is None or implied is None:
            continue
        progress = PROGRESS_SAMPLES if _varies(seg) else (0.0,)
        for p in progress:
            ok, best = _reachable_at(plan, seg, lens, p, implied)
            if ok or best is None:
                continue
            near_ok = best.near is None or (best.near > 0 and best.far is None) or (
                best.near > 0 and _margins(best.f, best.near, None, lens)[0] >= -1e-3
                and _margins(best.f, best.near, None, lens)[1] >= -1e-3)
            key = 'far' if near_ok and best.far is not None else 'near'
            if best.near is not None and best.near <= 0:
                why = f'the near limit would be {m(best.near)} (at or behind the camera)'
            else:
                why = _explain(best.f, lens, best.near, best.far)
            if seg.focal_length is None:
                fs = _focal_samples(plan)
                why = f'no focal length in {mm(fs[0])}-{mm(fs[-1])} works; e.g. {why}'
            if implied:
                ranges = ', '.join(f'distance({n}) {m(implied[n][0])}-{m(implied[n][-1])}' for n in implied)
                why = f'for every {ranges} the geofence allows; e.g. {why}'
            when = f' at {p:.0%} of the sequence' if len(progress) > 1 else ''
            yield make(compiled, compiled.source_map.span('seq', i, 'focus', key), 'E303',
                       f'sequence `{seg.name}`: depth of field out of reach{when}: {why}',
                       'change the goal, the viewing distance or the lens limits')
            break


def _varies(seg: Segment) -> bool:
    exprs = [e for e in (seg.focus.near_m if seg.focus else None, seg.focus.far_m if seg.focus else None,
                         seg.focal_length.value_m if seg.focal_length else None) if e is not None]
    exprs += list(view_distances(seg).values())
    return any(_reads_time(e) for e in exprs)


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


@rule('N303', 'dof-check-skipped', severity='note')
def dof_check_skipped(compiled: Compiled) -> Iterable[Diagnostic]:
    """The depth-of-field reachability check (E303) was skipped: a goal uses ``distance(target)`` and neither the sequence nor the scene bounds that distance.

    With ``distance: free`` and a moving target (or no scene placing it) the distance is the
    solver's and the target's business, so the goal cannot be checked before flying.  This is
    a note, not a problem.

    Failing::

        scene:
          motion:
            actor: {circle: {center: [0m, 0m, 0.9m], radius: 5m, speed: 1m/s}}
        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: free}
            focus: {near: distance(actor) - 3m}

    Fixed::

        scene:
          motion:
            actor: {circle: {center: [0m, 0m, 0.9m], radius: 5m, speed: 1m/s}}
        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
            focus: {near: distance(actor) - 3m}
    """
    plan = compiled.plan
    assert plan is not None
    for i, seg in enumerate(plan.segments):
        if seg.focus is None or implied_distances(plan, seg) is not None:
            continue
        missing = sorted(n for n in _needed_distances(seg) - set(view_distances(seg))
                         if distance_range(plan, n) is None)
        key = 'near' if seg.focus.near_m is not None else 'far'
        yield make(compiled, compiled.source_map.span('seq', i, 'focus', key), 'N303',
                   f'sequence `{seg.name}`: depth-of-field reachability not checked: the distance to '
                   f'{", ".join(missing) or "several targets"} is free and the scene does not bound it',
                   'give the view a distance, or make the target static in the scene, to have it checked',
                   severity='note')
