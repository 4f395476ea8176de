"""Expressions: quantities with units parsed into SI trees, dimensions checked, never eval'd."""

import math

import pytest

from shotlang.expr import Binary, Call, Distance, Num, Var
from shotlang.expressions import (
    ACCELERATION,
    ANGULAR_RATE,
    FSTOP,
    LENGTH,
    NONE,
    PER_SECOND,
    ExprError,
    parse_expression,
)


@pytest.mark.parametrize(('text', 'value'), [
    ('35mm', 0.035), ('0.035m', 0.035), ('500ms', 0.5), ('30deg', math.pi / 6), ('7mm/s', 0.007),
    ('1m/s^2', 1.0), ('1m/s²', 1.0), ('20deg/s', math.radians(20)), ('960px', 960.0), ('f/2.8', 2.8),
    ('3/s', 3.0), ('0.25', 0.25),
])
def test_quantity_literals_become_si_numbers(text: str, value: float) -> None:
    q = parse_expression(text)
    assert isinstance(q.expr, Num)
    assert q.expr.value == pytest.approx(value)


def test_units_give_dimensions() -> None:
    assert parse_expression('1m/s^2').dim == ACCELERATION
    assert parse_expression('0.25rad/s').dim == ANGULAR_RATE
    assert parse_expression('f/4').dim == FSTOP
    assert parse_expression('3/s').dim == PER_SECOND
    assert parse_expression('0.5').dim == NONE


def test_near_limit_is_distance_minus_three_metres() -> None:
    q = parse_expression('distance(actor) - 3m')
    assert q.expr == Binary('-', Distance('actor'), Num(3.0))
    assert q.dim == LENGTH


def test_ramp_of_focal_lengths_keeps_the_ramp_in_si() -> None:
    q = parse_expression('ramp(35mm, 450mm)')
    assert q.expr == Call('ramp', (Num(0.035), Num(0.45)))


def test_constant_arithmetic_is_folded() -> None:
    assert parse_expression('2 * (3m + 500mm)').expr == Num(7.0)
    assert parse_expression('-3m').expr == Num(-3.0)


def test_variables_are_time_or_fraction() -> None:
    q = parse_expression('progress * 10m')
    assert q.expr == Binary('*', Var('progress'), Num(10.0))
    assert q.dim == LENGTH
    assert parse_expression('t').dim == (0, 1, 0, 0, 0)


def test_adding_a_speed_to_a_length_is_a_unit_error() -> None:
    with pytest.raises(ExprError, match='cannot add a speed') as info:
        parse_expression('8m + 7mm/s')
    assert info.value.code == 'E102'


def test_unknown_function_suggests_a_known_one() -> None:
    with pytest.raises(ExprError, match="unknown function 'rmap'") as info:
        parse_expression('rmap(1m, 2m)')
    assert info.value.code == 'E104'
    assert 'ramp' in info.value.help


def test_python_is_never_evaluated() -> None:
    with pytest.raises(ExprError) as info:
        parse_expression("__import__('os').system('true')")
    assert info.value.code in ('E103', 'E104')


def test_syntax_error_points_at_the_offending_character() -> None:
    with pytest.raises(ExprError) as info:
        parse_expression('3m + * 2m')
    assert info.value.code == 'E103'
    assert info.value.start == 5


def test_target_names_with_hyphens_are_allowed_in_distance() -> None:
    assert parse_expression('distance(cactus-front)').expr == Distance('cactus-front')
