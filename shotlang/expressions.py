"""Parse value expressions (``grammar/expressions.lark``) into ``shotlang.expr`` trees in SI units.

Every quantity carries a dimension (powers of m, s, rad, px and f-stop); arithmetic checks
them, so ``8m + 7mm/s`` is an error.  Constant subtrees are folded, ``ramp``/``ease`` kept.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from lark import Lark, Token, Transformer, Tree
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from shotlang import expr as ex
from shotlang.errors import ShotError

_GRAMMAR = Path(__file__).resolve().parent.parent / 'grammar' / 'expressions.lark'

#: Dimension: exponents of (metre, second, radian, pixel, f-stop).
Dim = tuple[int, int, int, int, int]

NONE: Dim = (0, 0, 0, 0, 0)
LENGTH: Dim = (1, 0, 0, 0, 0)
TIME: Dim = (0, 1, 0, 0, 0)
ANGLE: Dim = (0, 0, 1, 0, 0)
PIXELS: Dim = (0, 0, 0, 1, 0)
FSTOP: Dim = (0, 0, 0, 0, 1)
SPEED: Dim = (1, -1, 0, 0, 0)
ACCELERATION: Dim = (1, -2, 0, 0, 0)
JERK: Dim = (1, -3, 0, 0, 0)
ANGULAR_RATE: Dim = (0, -1, 1, 0, 0)
PER_SECOND: Dim = (0, -1, 0, 0, 0)

_BASE_UNITS = ('m', 's', 'rad', 'px', 'f')

#: Unit name -> (factor to SI as numerator/denominator, dimension); exact decimal scaling.
_UNITS: dict[str, tuple[float, float, Dim]] = {
    'm': (1.0, 1.0, LENGTH), 'mm': (1.0, 1000.0, LENGTH), 'cm': (1.0, 100.0, LENGTH), 'km': (1000.0, 1.0, LENGTH),
    's': (1.0, 1.0, TIME), 'ms': (1.0, 1000.0, TIME), 'min': (60.0, 1.0, TIME),
    'rad': (1.0, 1.0, ANGLE), 'mrad': (1.0, 1000.0, ANGLE), 'deg': (math.pi, 180.0, ANGLE), '°': (math.pi, 180.0, ANGLE),
    'px': (1.0, 1.0, PIXELS),
}

_QUANTITY = re.compile(
    r'^(?P<num>(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?)\s?(?P<unit>[A-Za-z°]*)(/(?P<per>ms|s)(\^(?P<pow>[23])|(?P<sup>[²³]))?)?$'
)

_DIM_NAMES = {NONE: 'a plain number', LENGTH: 'a length (m)', TIME: 'a time (s)', ANGLE: 'an angle (rad)',
              PIXELS: 'pixels (px)', FSTOP: 'an aperture (f-number)', SPEED: 'a speed (m/s)',
              ACCELERATION: 'an acceleration (m/s^2)', JERK: 'a jerk (m/s^3)', ANGULAR_RATE: 'an angular rate (rad/s)',
              PER_SECOND: 'a rate (1/s)'}


def dim_unit(dim: Dim) -> str:
    """SI unit text of a dimension, e.g. ``m/s^2``; '' for a plain number."""
    num, den = [], []
    for name, p in zip(_BASE_UNITS, dim, strict=True):
        if p > 0:
            num.append(name + (f'^{p}' if p > 1 else ''))
        elif p < 0:
            den.append(name + (f'^{-p}' if p < -1 else ''))
    text = '*'.join(num) or ('1' if den else '')
    return text + ''.join('/' + d for d in den)


def dim_name(dim: Dim) -> str:
    """Words for a dimension: ``a length (m)``."""
    return _DIM_NAMES.get(dim, f'a quantity in {dim_unit(dim)}')


def _add(a: Dim, b: Dim, sign: int = 1) -> Dim:
    return tuple(x + sign * y for x, y in zip(a, b, strict=True))  # type: ignore[return-value]


@dataclass(frozen=True)
class Quantity:
    """A compiled expression (SI) and its dimension."""

    expr: ex.Expr
    dim: Dim
    #: True when the text was a bare number (no unit, no operator, no name).
    bare_number: bool = False


class ExprError(ShotError):
    """An expression that cannot be parsed or has inconsistent units.

    ``start``/``end`` are 0-based character offsets into the expression text.
    """

    def __init__(self, message: str, start: int = 0, end: int = 0, code: str = 'E103', help: str = '') -> None:
        super().__init__(message)
        self.message = message
        self.start = start
        self.end = max(end, start + 1)
        self.code = code
        self.help = help


@lru_cache(maxsize=1)
def _parser() -> Lark:
    return Lark(_GRAMMAR.read_text(encoding='utf-8'), parser='lalr', propagate_positions=True,
                maybe_placeholders=False)


def parse_unit_literal(text: str) -> tuple[float, Dim]:
    """SI value and dimension of one quantity literal such as ``7mm/s`` or ``3/s``."""
    m = _QUANTITY.match(text)
    if not m:
        msg = f'not a quantity: {text!r}'
        raise ExprError(msg, 0, len(text))
    value = float(m['num'])
    unit = m['unit']
    dim = NONE
    if unit:
        if unit not in _UNITS:
            msg = f'unknown unit {unit!r}'
            raise ExprError(msg, 0, len(text), 'E102', 'units: m, mm, cm, km, s, ms, min, deg, rad, px (and /s, /s^2)')
        n, d, dim = _UNITS[unit]
        value = value * n / d
    if m['per']:
        power = int(m['pow']) if m['pow'] else {'²': 2, '³': 3}.get(m['sup'] or '', 1)
        per_s = 1000.0 if m['per'] == 'ms' else 1.0
        value = value * per_s**power
        dim = _add(dim, (0, power, 0, 0, 0), -1)
    return value, dim


def _num(value: float) -> ex.Num:
    return ex.Num(float(value))


def _pos(tree: Tree | Token) -> tuple[int, int]:
    if isinstance(tree, Token):
        return (tree.start_pos or 0, tree.end_pos or 0)
    meta = tree.meta
    return (getattr(meta, 'start_pos', 0) or 0, getattr(meta, 'end_pos', 0) or 0)


@dataclass(frozen=True)
class _Q:
    expr: ex.Expr
    dim: Dim
    start: int
    end: int


class _Build(Transformer):  # type: ignore[type-arg]
    def __init__(self, names: Mapping[str, Quantity]) -> None:
        super().__init__()
        self.names = names

    def quantity(self, items: list[Token]) -> _Q:
        tok = items[0]
        s, e = _pos(tok)
        try:
            value, dim = parse_unit_literal(str(tok))
        except ExprError as err:
            raise ExprError(err.message, s, e, err.code, err.help) from None
        return _Q(_num(value), dim, s, e)

    def fnumber(self, items: list[Token]) -> _Q:
        tok = items[0]
        s, e = _pos(tok)
        return _Q(_num(float(str(tok)[2:])), FSTOP, s, e)

    def number(self, items: list[Token]) -> _Q:
        tok = items[0]
        s, e = _pos(tok)
        return _Q(_num(float(str(tok))), NONE, s, e)

    def name(self, items: list[Token]) -> _Q:
        tok = items[0]
        s, e = _pos(tok)
        text = str(tok)
        if text in self.names:
            q = self.names[text]
            return _Q(q.expr, q.dim, s, e)
        if text in ex.VARIABLES:
            return _Q(ex.Var(text), NONE if text == 'progress' else TIME, s, e)
        from shotlang.diagnostics import did_you_mean

        known = [*ex.VARIABLES, *self.names]
        msg = f'unknown name {text!r} in expression'
        raise ExprError(msg, s, e, 'E104', did_you_mean(text, known))

    def distance(self, items: list[Token]) -> _Q:
        tok = items[-1]
        s, e = _pos(tok)
        return _Q(ex.Distance(str(tok)), LENGTH, s - 9, e + 1)

    def _binary(self, op: str, a: _Q, b: _Q) -> _Q:
        if op in '+-':
            if a.dim != b.dim:
                verb = 'add' if op == '+' else 'subtract'
                msg = f'cannot {verb} {dim_name(b.dim)} {"to" if op == "+" else "from"} {dim_name(a.dim)}'
                hint = f'give both sides the same unit, e.g. {dim_unit(a.dim) or "no unit"}'
                if a.dim == NONE or b.dim == NONE:
                    hint = 'a bare number needs a unit here: write e.g. `3m`'
                raise ExprError(msg, a.start, b.end, 'E102', hint)
            dim = a.dim
        elif op == '*':
            dim = _add(a.dim, b.dim)
        else:
            dim = _add(a.dim, b.dim, -1)
            if isinstance(b.expr, ex.Num) and b.expr.value == 0:
                raise ExprError('division by zero', a.start, b.end, 'E103')
        if isinstance(a.expr, ex.Num) and isinstance(b.expr, ex.Num):
            x, y = a.expr.value, b.expr.value
            if op == '/' and y == 0:
                raise ExprError('division by zero', a.start, b.end, 'E103')
            val = {'+': x + y, '-': x - y, '*': x * y, '/': x / y if y else 0.0}[op]
            return _Q(_num(val), dim, a.start, b.end)
        return _Q(ex.Binary(op, a.expr, b.expr), dim, a.start, b.end)

    def add(self, items: list[_Q]) -> _Q:
        return self._binary('+', items[0], items[1])

    def sub(self, items: list[_Q]) -> _Q:
        return self._binary('-', items[0], items[1])

    def mul(self, items: list[_Q]) -> _Q:
        return self._binary('*', items[0], items[1])

    def div(self, items: list[_Q]) -> _Q:
        return self._binary('/', items[0], items[1])

    def neg(self, items: list[_Q]) -> _Q:
        q = items[0]
        if isinstance(q.expr, ex.Num):
            return _Q(_num(-q.expr.value), q.dim, q.start - 1, q.end)
        return _Q(ex.Unary('-', q.expr), q.dim, q.start - 1, q.end)

    def pos(self, items: list[_Q]) -> _Q:
        return items[0]

    def call(self, items: list[Token | _Q | None]) -> _Q:
        tok = items[0]
        assert isinstance(tok, Token)
        s, _ = _pos(tok)
        fname = str(tok)
        args = [a for a in items[1:] if isinstance(a, _Q)]
        end = max([a.end for a in args], default=tok.end_pos or s) + 1
        if fname not in ex.FUNCTIONS:
            from shotlang.diagnostics import did_you_mean

            msg = f'unknown function {fname!r}'
            raise ExprError(msg, s, tok.end_pos or s, 'E104', did_you_mean(fname, [*ex.FUNCTIONS, 'distance']))
        want = ex.FUNCTIONS[fname]
        if len(args) != want:
            msg = f'{fname}() takes {want} argument{"s" if want > 1 else ""}, got {len(args)}'
            raise ExprError(msg, s, end, 'E104')
        if fname in ('ramp', 'ease', 'min', 'max', 'clamp', 'abs'):
            for a in args[1:]:
                if a.dim != args[0].dim:
                    msg = f'{fname}() mixes {dim_name(args[0].dim)} and {dim_name(a.dim)}'
                    raise ExprError(msg, s, end, 'E102', 'give every argument the same unit')
            dim = args[0].dim
        elif fname == 'sqrt':
            if any(p % 2 for p in args[0].dim):
                msg = f'sqrt() of {dim_name(args[0].dim)} has no unit'
                raise ExprError(msg, s, end, 'E102')
            dim = tuple(p // 2 for p in args[0].dim)  # type: ignore[assignment]
        else:
            if args[0].dim not in (NONE, ANGLE):
                msg = f'{fname}() needs an angle, got {dim_name(args[0].dim)}'
                raise ExprError(msg, s, end, 'E102', 'write e.g. `30deg`')
            dim = NONE
        call = ex.Call(fname, tuple(a.expr for a in args))
        if ex.is_constant(call):
            try:
                value = ex.evaluate(call, ex.Env({}, lambda _n: 0.0))
            except (ValueError, ArithmeticError):
                msg = f'{fname}() of this value is undefined'
                raise ExprError(msg, s, end, 'E103') from None
            return _Q(_num(value), dim, s, end)
        return _Q(call, dim, s, end)


def parse_expression(text: str, names: Mapping[str, Quantity] | None = None) -> Quantity:
    """Parse ``text`` into an SI expression with its dimension; raises :class:`ExprError`."""
    if not isinstance(text, str) or not text.strip():
        raise ExprError('empty expression', 0, 1, 'E103', 'write a value with its unit, e.g. `8m`')
    try:
        tree = _parser().parse(text)
    except UnexpectedCharacters as err:
        pos = err.pos_in_stream or 0
        msg = f'unexpected character {text[pos]!r} in expression {text!r}' if pos < len(text) else f'cannot parse {text!r}'
        raise ExprError(msg, pos, pos + 1, 'E103', _syntax_help(text)) from None
    except UnexpectedEOF:
        raise ExprError(f'expression {text!r} ends too early', len(text) - 1, len(text), 'E103',
                        'check the closing parenthesis') from None
    except UnexpectedToken as err:
        if err.token.type == '$END':
            raise ExprError(f'expression {text!r} ends too early', len(text) - 1, len(text), 'E103',
                            'check for a missing closing parenthesis or operand') from None
        pos = err.token.start_pos if err.token.start_pos is not None else len(text) - 1
        shown = str(err.token) or 'the end'
        raise ExprError(f'unexpected {shown!r} in expression {text!r}', pos, pos + max(1, len(str(err.token))),
                        'E103', _syntax_help(text)) from None
    except (UnexpectedInput, LarkError) as err:
        raise ExprError(f'cannot parse expression {text!r}: {err}', 0, len(text), 'E103') from None
    try:
        q = _Build(names or {}).transform(tree)
    except VisitError as err:
        inner = err.orig_exc
        if isinstance(inner, ExprError):
            raise inner from None
        raise ExprError(f'cannot compile expression {text!r}: {inner}', 0, len(text), 'E103') from None
    if isinstance(q, Token):  # a lone name token that escaped the transformer
        raise ExprError(f'cannot compile expression {text!r}', 0, len(text), 'E103')
    bare = isinstance(q.expr, ex.Num) and re.fullmatch(r'\s*[-+]?\s*(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?\s*', text) is not None
    return Quantity(q.expr, q.dim, bare)


def _syntax_help(text: str) -> str:
    if re.search(r'\d\s+[A-Za-z]', text):
        return 'write the unit right after the number, e.g. `35mm`'
    return 'expressions are quantities with units (`8m`), + - * / ( ), distance(<target>), ramp(a, b), ease(a, b), t, progress'


__all__ = [
    'ACCELERATION',
    'ANGLE',
    'ANGULAR_RATE',
    'FSTOP',
    'JERK',
    'LENGTH',
    'NONE',
    'PER_SECOND',
    'PIXELS',
    'SPEED',
    'TIME',
    'Dim',
    'ExprError',
    'Quantity',
    'dim_name',
    'dim_unit',
    'parse_expression',
    'parse_unit_literal',
]
