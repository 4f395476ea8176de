"""Thin-lens depth of field on floats, for the checker (paper §IV-B; the runtime has its own copy).

H = f²/(A c) + f,  D_n = F (H − f)/(H + F − 2f),  D_f = F (H − f)/(H − F), ∞ when F ≥ H.
With h = H − f these read 1/D_n = 1/F + (F − f)/(F h) and 1/D_f = 1/F − (F − f)/(F h), so a
requested pair (D_n, D_f) fixes F = 2 D_n D_f/(D_n + D_f) and h = 2 (F − f)/(F (1/D_n − 1/D_f)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def hyperfocal(f_m: float, aperture: float, coc_m: float) -> float:
    """Hyperfocal distance H (m) of focal length ``f_m`` at f-number ``aperture`` and circle of confusion ``coc_m``."""
    return f_m * f_m / (aperture * coc_m) + f_m


def near_limit(f_m: float, aperture: float, coc_m: float, focus_m: float) -> float:
    """Near limit D_n (m) of the depth of field when focused at ``focus_m``."""
    h = hyperfocal(f_m, aperture, coc_m)
    return focus_m * (h - f_m) / (h + focus_m - 2 * f_m)


def far_limit(f_m: float, aperture: float, coc_m: float, focus_m: float) -> float:
    """Far limit D_f (m); ``math.inf`` when focused at or beyond the hyperfocal distance."""
    h = hyperfocal(f_m, aperture, coc_m)
    if focus_m >= h:
        return math.inf
    return focus_m * (h - f_m) / (h - focus_m)


@dataclass(frozen=True)
class LensLimits:
    """Ranges of focus distance (m) and aperture (f-number) the lens can take, and its c (m)."""

    focus_min_m: float
    focus_max_m: float
    aperture_min: float
    aperture_max: float
    coc_m: float


def near_range(f_m: float, lens: LensLimits) -> tuple[float, float]:
    """Smallest and largest near limit (m) reachable at focal length ``f_m``.

    D_n grows with F (its F-derivative has the sign of h − f) and with h = f²/(A c) (sign of
    F − f), i.e. it falls with A; both hold whenever F > f and f > A c, true of real lenses.
    So the extremes are at (F_min, A_max) and (F_max, A_min); the corners are all evaluated
    so the range stays right even if a limit were degenerate.
    """
    vals = [near_limit(f_m, a, lens.coc_m, fd) for fd in (lens.focus_min_m, lens.focus_max_m)
            for a in (lens.aperture_min, lens.aperture_max)]
    return min(vals), max(vals)


def far_range(f_m: float, lens: LensLimits) -> tuple[float, float]:
    """Smallest and largest far limit (m, may be ∞) reachable at focal length ``f_m``.

    D_f grows with F and falls with h (sign of f − F), i.e. grows with A: the extremes are at
    (F_min, A_min) and (F_max, A_max).
    """
    vals = [far_limit(f_m, a, lens.coc_m, fd) for fd in (lens.focus_min_m, lens.focus_max_m)
            for a in (lens.aperture_min, lens.aperture_max)]
    return min(vals), max(vals)


def focus_and_aperture_for(f_m: float, near_m: float, far_m: float, coc_m: float) -> tuple[float, float] | None:
    """The one (focus distance m, f-number) giving both limits at ``f_m``, or None when none exists."""
    if not (0 < near_m < far_m) or math.isinf(near_m):
        return None
    inv_far = 0.0 if math.isinf(far_m) else 1.0 / far_m
    focus = 2.0 / (1.0 / near_m + inv_far)
    if focus <= f_m:
        return None
    h = 2.0 * (focus - f_m) / (focus * (1.0 / near_m - inv_far))
    if h <= 0:
        return None
    return focus, f_m * f_m / (h * coc_m)


def _within(x: float, lo: float, hi: float, rel: float = 1e-3) -> bool:
    """lo <= x <= hi allowing 0.1 %: goals are soft costs, and hand-rounded limits should pass."""
    return lo * (1 - rel) <= x <= hi * (1 + rel)


def reachable(f_m: float, lens: LensLimits, near_m: float | None, far_m: float | None) -> bool:
    """True when some focus distance and aperture within ``lens`` give the requested limits at ``f_m``."""
    if near_m is not None and far_m is not None:
        sol = focus_and_aperture_for(f_m, near_m, far_m, lens.coc_m)
        return sol is not None and _within(sol[0], lens.focus_min_m, lens.focus_max_m) and \
            _within(sol[1], lens.aperture_min, lens.aperture_max)
    if near_m is not None:
        lo, hi = near_range(f_m, lens)
        return _within(near_m, lo, hi)
    if far_m is not None:
        lo, hi = far_range(f_m, lens)
        return _within(far_m, lo, hi)
    return True


__all__ = ['LensLimits', 'far_limit', 'far_range', 'focus_and_aperture_for', 'hyperfocal', 'near_limit',
           'near_range', 'reachable']
