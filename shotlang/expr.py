"""Compiled value expressions: a small typed tree, evaluated on floats or CasADi symbols.

The parser (``shotlang.expressions``) turns script text such as ``distance(actor) - 3m`` into
this tree with every number already in SI units.  The MPC evaluates the same tree with CasADi
symbols, so ``distance(actor)`` at horizon step k is the distance at step k.  Nothing here
uses Python ``eval``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol, Union

#: Variables an expression may read: plan time t (s since the shot started), the time since
#: the active sequence started (s), its duration (s) and progress through it (0..1).
VARIABLES = ('t', 'seq_t', 'duration', 'progress')

#: Functions and their argument counts.  ``ramp(a, b)`` is linear over the sequence,
#: ``ease(a, b)`` the same with a smoothstep (zero rate at both ends).
FUNCTIONS: Mapping[str, int] = {
    'ramp': 2,
    'ease': 2,
    'min': 2,
    'max': 2,
    'clamp': 3,
    'abs': 1,
    'sqrt': 1,
    'sin': 1,
    'cos': 1,
}


@dataclass(frozen=True)
class Num:
    """A constant in SI units (m, s, rad, or a plain number such as an f-number)."""

    value: float


@dataclass(frozen=True)
class Var:
    """One of :data:`VARIABLES`."""

    name: str


@dataclass(frozen=True)
class Distance:
    """Drone-to-target distance (m), measured to the target's centre."""

    target: str


@dataclass(frozen=True)
class Unary:
    """Negation: ``op`` is ``'-'``."""

    op: str
    operand: Expr


@dataclass(frozen=True)
class Binary:
    """Arithmetic: ``op`` is one of ``+ - * /``."""

    op: str
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Call:
    """A call of one of :data:`FUNCTIONS`."""

    func: str
    args: tuple[Expr, ...]


Expr = Union[Num, Var, Distance, Unary, Binary, Call]


class Backend(Protocol):
    """Math used by :func:`evaluate`; floats use :data:`FLOAT_BACKEND`, CasADi its own."""

    def fmin(self, a: Any, b: Any) -> Any: ...
    def fmax(self, a: Any, b: Any) -> Any: ...
    def fabs(self, a: Any) -> Any: ...
    def sqrt(self, a: Any) -> Any: ...
    def sin(self, a: Any) -> Any: ...
    def cos(self, a: Any) -> Any: ...


class _FloatBackend:
    fmin = staticmethod(min)
    fmax = staticmethod(max)
    fabs = staticmethod(abs)
    sqrt = staticmethod(math.sqrt)
    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)


FLOAT_BACKEND: Backend = _FloatBackend()


@dataclass(frozen=True)
class Env:
    """What an expression sees: variable values and a drone-target distance function.

    Values may be floats, NumPy arrays or CasADi symbols, as long as ``backend`` matches.
    """

    variables: Mapping[str, Any]
    distance: Callable[[str], Any]
    backend: Backend = FLOAT_BACKEND


def smoothstep(p: Any) -> Any:
    """3p² − 2p³: 0 at p=0, 1 at p=1, zero slope at both ends (works on any numeric type)."""
    return p * p * (3.0 - 2.0 * p)


def evaluate(expr: Expr, env: Env) -> Any:
    """Value of ``expr`` in ``env`` (SI units)."""
    if isinstance(expr, Num):
        return expr.value
    if isinstance(expr, Var):
        return env.variables[expr.name]
    if isinstance(expr, Distance):
        return env.distance(expr.target)
    if isinstance(expr, Unary):
        return -evaluate(expr.operand, env)
    if isinstance(expr, Binary):
        a, b = evaluate(expr.left, env), evaluate(expr.right, env)
        if expr.op == '+':
            return a + b
        if expr.op == '-':
            return a - b
        if expr.op == '*':
            return a * b
        if expr.op == '/':
            return a / b
        msg = f'unknown operator {expr.op!r}'
        raise ValueError(msg)
    if isinstance(expr, Call):
        args = [evaluate(a, env) for a in expr.args]
        be = env.backend
        f = expr.func
        if f in ('ramp', 'ease'):
            p = env.variables['progress']
            w = p if f == 'ramp' else smoothstep(p)
            return args[0] + (args[1] - args[0]) * w
        if f == 'min':
            return be.fmin(args[0], args[1])
        if f == 'max':
            return be.fmax(args[0], args[1])
        if f == 'clamp':
            return be.fmin(be.fmax(args[0], args[1]), args[2])
        if f == 'abs':
            return be.fabs(args[0])
        if f in ('sqrt', 'sin', 'cos'):
            return getattr(be, f)(args[0])
        msg = f'unknown function {f!r}'
        raise ValueError(msg)
    msg = f'not an expression: {expr!r}'
    raise TypeError(msg)


def distances_used(expr: Expr) -> frozenset[str]:
    """Names of the targets whose ``distance(...)`` the expression reads."""
    if isinstance(expr, Distance):
        return frozenset({expr.target})
    if isinstance(expr, Unary):
        return distances_used(expr.operand)
    if isinstance(expr, Binary):
        return distances_used(expr.left) | distances_used(expr.right)
    if isinstance(expr, Call):
        return frozenset().union(*(distances_used(a) for a in expr.args))
    return frozenset()


def is_constant(expr: Expr) -> bool:
    """True when the expression reads no variable and no distance."""
    if isinstance(expr, Num):
        return True
    if isinstance(expr, Unary):
        return is_constant(expr.operand)
    if isinstance(expr, Binary):
        return is_constant(expr.left) and is_constant(expr.right)
    if isinstance(expr, Call):
        return expr.func not in ('ramp', 'ease') and all(is_constant(a) for a in expr.args)
    return False


def to_json(expr: Expr) -> Any:
    """Plain-JSON form: a number, or a list ``[kind, ...]``."""
    if isinstance(expr, Num):
        return expr.value
    if isinstance(expr, Var):
        return ['var', expr.name]
    if isinstance(expr, Distance):
        return ['distance', expr.target]
    if isinstance(expr, Unary):
        return ['neg', to_json(expr.operand)]
    if isinstance(expr, Binary):
        return [expr.op, to_json(expr.left), to_json(expr.right)]
    return ['call', expr.func, *[to_json(a) for a in expr.args]]


def from_json(data: Any) -> Expr:
    """Inverse of :func:`to_json`."""
    if isinstance(data, (int, float)):
        return Num(float(data))
    kind = data[0]
    if kind == 'var':
        return Var(data[1])
    if kind == 'distance':
        return Distance(data[1])
    if kind == 'neg':
        return Unary('-', from_json(data[1]))
    if kind == 'call':
        return Call(data[1], tuple(from_json(a) for a in data[2:]))
    return Binary(kind, from_json(data[1]), from_json(data[2]))


def render(expr: Expr) -> str:
    """Readable text of the expression, in SI units (used by ``shot compile``)."""
    if isinstance(expr, Num):
        return f'{expr.value:g}'
    if isinstance(expr, Var):
        return expr.name
    if isinstance(expr, Distance):
        return f'distance({expr.target})'
    if isinstance(expr, Unary):
        return f'-{render(expr.operand)}'
    if isinstance(expr, Binary):
        return f'({render(expr.left)} {expr.op} {render(expr.right)})'
    return f'{expr.func}({", ".join(render(a) for a in expr.args)})'
