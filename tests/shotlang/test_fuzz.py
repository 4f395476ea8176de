"""Fuzzing: mutated example scripts give a Plan or diagnostics, never an exception."""

from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import shotlang
from shotlang.compile import compile_script
from shotlang.check import check_compiled
from tests.shotlang.paths import EXAMPLES_DIR

SOURCES = [p.read_text(encoding='utf-8') for p in sorted(EXAMPLES_DIR.glob('*.yaml'))]
SOURCES += [p.read_text(encoding='utf-8') for p in sorted((Path(__file__).parent / 'broken').glob('*.yaml'))]

TOKENS = ['0', '-1', '1e309', 'nan', '0s', '-5m', '12', 'f/0', '0mm', '[]', '{}', 'null', 'true', '"', "'", '{', '[',
          ':', '- ', 'ramp(', ')', 'distance(actor)', 'distance(nobody)', 'same: previous', 'free', '1/0', '*', '&a',
          '*a', '!!binary x', '\t', '\x00', '\u00b2', 'ramp(1m, 2s)', 'sqrt(-1m*1m)', '1m/0s', 'left-third']


@st.composite
def mutated(draw: st.DrawFn) -> str:
    text = draw(st.sampled_from(SOURCES))
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 4))):
        if not lines:
            break
        i = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(['delete', 'swap', 'token', 'number', 'random', 'truncate', 'dedent']))
        if kind == 'delete':
            del lines[i]
        elif kind == 'swap':
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == 'token' or kind == 'number':
            tok = draw(st.sampled_from(TOKENS)) if kind == 'token' else repr(draw(st.floats(allow_nan=True)))
            line = lines[i]
            if ': ' in line:
                head, _, _ = line.partition(': ')
                lines[i] = f'{head}: {tok}'
            else:
                lines[i] = line + tok
        elif kind == 'random':
            pos = draw(st.integers(0, len(lines[i])))
            lines[i] = lines[i][:pos] + draw(st.text(max_size=8)) + lines[i][pos:]
        elif kind == 'dedent':
            lines[i] = lines[i].lstrip()
        else:
            cut = draw(st.integers(0, len('\n'.join(lines))))
            lines = '\n'.join(lines)[:cut].splitlines()
    return '\n'.join(lines) + '\n'


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_scripts_give_a_plan_or_diagnostics(text: str) -> None:
    script = shotlang.loads(text, 'fuzz.yaml')
    compiled = compile_script(script)
    diags = check_compiled(compiled)
    assert compiled.plan is not None or any(d.severity == 'error' for d in diags)
    assert all(d.code and d.span.line >= 1 for d in diags)
    shotlang.format_human(diags, {'fuzz.yaml': text})
