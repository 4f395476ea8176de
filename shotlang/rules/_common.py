"""Helpers shared by the post-compile rules: diagnostics at recorded spans, expressions sampled over a sequence."""

from __future__ import annotations

import math
from collections.abc import Callable

from shotlang import expr as ex
from shotlang.compile import Compiled
from shotlang.diagnostics import Diagnostic, Severity, Span
from shotlang.plan import Segment

#: Progress values at which time-varying goals are checked.
PROGRESS_SAMPLES = tuple(i / 20 for i in range(21))


def make(compiled: Compiled, span: Span | None, code: str, message: str, help: str = '',
         severity: Severity = 'error') -> Diagnostic:
    """A diagnostic in the compiled script's file."""
    root = compiled.script.root
    where = span or (Span(root.span.line, root.span.col, root.span.line, root.span.col + 1) if root else Span(1, 1, 1, 1))
    return Diagnostic(where, severity, code, message, help, compiled.script.path)


def seq_span(compiled: Compiled, index: int) -> Span | None:
    """A one-line span at the start of sequence ``index``."""
    s = compiled.source_map.span('seq', index)
    return Span(s.line, s.col, s.line, s.col + 1) if s is not None else None


def view_distances(seg: Segment) -> dict[str, ex.Expr]:
    """Viewing distance expressions of the targets the sequence sets a distance for (no distance() inside)."""
    out = {}
    for v in seg.view:
        if v.distance_m is not None and not ex.distances_used(v.distance_m):
            out[v.target] = v.distance_m
    return out


def value_at(expr: ex.Expr, seg: Segment, progress: float,
             distances: dict[str, ex.Expr] | None = None) -> float | None:
    """Value of ``expr`` at ``progress`` through ``seg``; None when it needs a distance nobody fixed."""
    t = seg.t0_s + progress * seg.duration_s
    variables = {'t': t, 'seq_t': t - seg.t0_s, 'duration': seg.duration_s, 'progress': progress}
    dist = distances or {}
    missing: list[str] = []

    def distance(name: str) -> float:
        if name in dist:
            return float(ex.evaluate(dist[name], ex.Env(variables, lambda _n: math.nan)))
        missing.append(name)
        return math.nan

    try:
        value = float(ex.evaluate(expr, ex.Env(variables, distance)))
    except (ArithmeticError, ValueError, TypeError):
        return None
    if missing or not math.isfinite(value):
        return None
    return value


def samples(expr: ex.Expr, seg: Segment, distances: dict[str, ex.Expr] | None = None,
            progress: tuple[float, ...] = PROGRESS_SAMPLES) -> list[tuple[float, float]] | None:
    """(progress, value) over the sequence; None when any sample cannot be evaluated."""
    if ex.is_constant(expr) and not ex.distances_used(expr):
        progress = (0.0,)
    out = []
    for p in progress:
        v = value_at(expr, seg, p, distances)
        if v is None:
            return None
        out.append((p, v))
    return out


def mm(x: float) -> str:
    """Metres as millimetres for messages."""
    return f'{x * 1000:.4g} mm'


def m(x: float) -> str:
    """Metres for messages."""
    return 'infinity' if math.isinf(x) else f'{x:.4g} m'


Fmt = Callable[[float], str]

__all__ = ['PROGRESS_SAMPLES', 'make', 'm', 'mm', 'samples', 'seq_span', 'value_at', 'view_distances']
