"""Compiled expressions evaluate on floats and on CasADi symbols alike."""

import casadi as ca
import pytest

from shotlang.expr import Binary, Call, Distance, Env, Num, Var, evaluate, from_json, to_json


def env(progress: float, d: float = 10.0) -> Env:
    return Env({'t': 0.0, 'seq_t': 0.0, 'duration': 1.0, 'progress': progress}, lambda name: d)


def test_ramp_is_linear_in_progress() -> None:
    e = Call('ramp', (Num(0.035), Num(0.45)))
    assert evaluate(e, env(0.5)) == pytest.approx(0.2425)


def test_ease_has_the_ramp_endpoints_and_midpoint_but_starts_slower() -> None:
    e = Call('ease', (Num(5.0), Num(55.0)))
    assert evaluate(e, env(0.0)) == 5.0
    assert evaluate(e, env(1.0)) == 55.0
    assert evaluate(e, env(0.5)) == pytest.approx(30.0)
    assert evaluate(e, env(0.1)) < evaluate(Call('ramp', (Num(5.0), Num(55.0))), env(0.1))


def test_distance_reads_the_environment_and_accepts_casadi_symbols() -> None:
    e = Binary('+', Distance('actor'), Call('ramp', (Num(5.0), Num(55.0))))
    d = ca.SX.sym('d')
    sym = evaluate(e, Env({'progress': 0.5}, lambda name: d, backend=ca))  # type: ignore[arg-type]
    assert float(ca.substitute(sym, d, ca.DM(12.0))) == pytest.approx(42.0)


def test_json_form_round_trips() -> None:
    e = Binary('-', Distance('actor'), Call('clamp', (Var('t'), Num(1.0), Num(3.0))))
    assert from_json(to_json(e)) == e
