"""Each deliberately broken script produces exactly the diagnostic code its header names, at that line."""

import re
from pathlib import Path

import pytest

import shotlang

BROKEN = sorted((Path(__file__).parent / 'broken').glob('*.yaml'))
_EXPECT = re.compile(r'#\s*expect:\s*(?P<code>[A-Z]\d{3})\s*@\s*(?P<line>\d+)')


def _expected(path: Path) -> tuple[str, int]:
    m = _EXPECT.search(path.read_text(encoding='utf-8'))
    assert m, f'{path.name} has no "# expect: CODE @ LINE" comment'
    return m['code'], int(m['line'])


def test_there_is_a_broken_script_for_every_checked_code() -> None:
    from shotlang.rules import all_rules

    covered = {_expected(p)[0] for p in BROKEN}
    wanted = {r.code for r in all_rules() if r.stage not in ('file', 'internal') and r.severity != 'note'}
    assert wanted <= covered, f'codes without a broken script: {sorted(wanted - covered)}'


@pytest.mark.parametrize('path', BROKEN, ids=[p.stem for p in BROKEN])
def test_broken_script_reports_its_code_at_its_line(path: Path) -> None:
    code, line = _expected(path)
    _, diags = shotlang.load_and_check(path)
    found = [(d.code, d.span.line) for d in diags if d.severity != 'note']
    assert found == [(code, line)]
