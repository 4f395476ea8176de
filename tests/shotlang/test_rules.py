"""The rule registry: every code documented with a failing and a fixed snippet that really behave so."""

import pytest

import shotlang
from shotlang.rules import BASE_SCRIPT, all_rules, get_rule, splice
from tests.shotlang.paths import E3_PATH

RULES = [r for r in all_rules() if r.stage not in ('file', 'internal')]


def test_base_script_is_clean() -> None:
    assert shotlang.check(shotlang.loads(BASE_SCRIPT)) == []


def test_codes_are_unique_and_well_formed() -> None:
    codes = [r.code for r in all_rules()]
    assert len(codes) == len(set(codes))
    assert all(len(c) == 4 and c[0] in 'EWN' and c[1:].isdigit() for c in codes)


@pytest.mark.parametrize('rule', all_rules(), ids=[r.code for r in all_rules()])
def test_every_code_has_a_long_form_with_failing_and_fixed_snippets(rule) -> None:
    assert rule.summary
    assert rule.failing.strip() and rule.fixed.strip()
    assert rule.failing != rule.fixed
    assert 'Failing::' in rule.explain() and 'Fixed::' in rule.explain()


@pytest.mark.parametrize('rule', RULES, ids=[r.code for r in RULES])
def test_failing_snippet_triggers_the_code_and_fixed_snippet_does_not(rule) -> None:
    failing = [d.code for d in shotlang.check(shotlang.loads(splice(rule.failing)))]
    fixed = shotlang.check(shotlang.loads(splice(rule.fixed)))
    assert rule.code in failing
    assert [d.code for d in fixed if d.severity != 'note'] == []


def test_unreadable_file_code_is_reported_for_a_missing_file(tmp_path) -> None:
    _, diags = shotlang.load_and_check(tmp_path / 'missing.yaml')
    assert [d.code for d in diags] == ['E000']
    assert get_rule('E000') is not None


def test_codes_are_looked_up_case_insensitively() -> None:
    assert get_rule('e303').code == 'E303'
    assert get_rule('E998') is None


def test_splice_replaces_a_top_level_section() -> None:
    text = splice('controller: {dt: 0.1s, horizon: 8}\n')
    assert 'controller: {dt: 0.1s, horizon: 8}' in text
    assert 'horizon: 5' not in text
    assert text.count('controller:') == 1


def test_a_crashing_rule_becomes_a_diagnostic(monkeypatch) -> None:
    from shotlang.rules import registry

    def broken(_compiled):
        raise ZeroDivisionError('boom')

    rule = registry._RULES['E401']
    monkeypatch.setitem(registry._RULES, 'E401', registry.Rule(rule.code, rule.name, rule.severity, rule.doc, broken))
    diags = shotlang.check(shotlang.loads(BASE_SCRIPT))
    assert [(d.code, d.message) for d in diags] == [('E999', 'check E401 (point-outside-frame) failed: '
                                                              'ZeroDivisionError: boom')]


def test_the_language_never_imports_the_runtime() -> None:
    import subprocess
    import sys

    code = ('import sys, shotlang, shotlang.cli, shotlang.rules; '
            f'shotlang.check(shotlang.load({str(E3_PATH)!r})); '
            'print(any(m == "runtime" or m.startswith("runtime.") for m in sys.modules))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == 'False'
