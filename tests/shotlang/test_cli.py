"""The `shot` command: exit codes, formats, compile table and JSON, explain."""

import json
from pathlib import Path

from shotlang.cli import main
from shotlang.plan import Plan
from tests.shotlang.paths import E3_PATH

E3 = str(E3_PATH)
BROKEN = Path(__file__).parent / 'broken'


def test_lint_of_a_clean_example_exits_0(capsys) -> None:
    assert main(['lint', E3]) == 0
    assert capsys.readouterr().out == ''


def test_lint_of_a_broken_script_exits_1_and_shows_the_caret(capsys) -> None:
    assert main(['lint', str(BROKEN / 'E101_bare_duration.yaml')]) == 1
    out = capsys.readouterr().out
    assert 'E101_bare_duration.yaml:29:15: error[E101]' in out
    assert '^^' in out and 'help: write 12s' in out


def test_lint_strict_exits_2_on_warnings_only() -> None:
    path = str(BROKEN / 'W602_unknown_class.yaml')
    assert main(['lint', path]) == 0
    assert main(['lint', path, '--strict']) == 2


def test_lint_json_lists_the_diagnostics(capsys) -> None:
    main(['lint', '--format', 'json', str(BROKEN / 'E303_near_limit_too_close.yaml')])
    (diag,) = json.loads(capsys.readouterr().out)
    assert (diag['code'], diag['span']['line']) == ('E303', 35)


def test_lint_github_prints_annotations(capsys) -> None:
    main(['lint', '--format', 'github', str(BROKEN / 'E502_start_above_geofence.yaml')])
    assert capsys.readouterr().out.startswith('::error file=')


def test_missing_file_is_one_clear_line_and_exit_1(capsys) -> None:
    assert main(['compile', 'no/such/shot.yaml']) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["shot: error: cannot read 'no/such/shot.yaml': No such file or directory"]


def test_compile_prints_the_timeline_in_mm_and_px(capsys) -> None:
    assert main(['compile', E3]) == 0
    out = capsys.readouterr().out
    assert 'ramp(35mm, 450mm)' in out
    assert 'u 480px, v 180px' in out
    assert '12.00-72.00' in out


def test_compile_json_is_the_plan(capsys) -> None:
    assert main(['compile', E3, '--json']) == 0
    plan = Plan.from_json(capsys.readouterr().out)
    assert [s.name for s in plan.segments] == ['cowboy-shot', 'dolly-zoom']


def test_compile_of_a_broken_script_prints_diagnostics_and_exits_1(capsys) -> None:
    assert main(['compile', str(BROKEN / 'E201_unknown_view_target.yaml')]) == 1
    assert 'error[E201]' in capsys.readouterr().err


def test_explain_prints_failing_and_fixed_snippets(capsys) -> None:
    assert main(['explain', 'E303']) == 0
    out = capsys.readouterr().out
    assert out.startswith('E303 (dof-unreachable, error)')
    assert 'Failing::' in out and 'Fixed::' in out


def test_explain_of_an_unknown_code_exits_1(capsys) -> None:
    assert main(['explain', 'E998']) == 1
    assert 'unknown diagnostic code' in capsys.readouterr().err


def test_help_teaches_with_examples(capsys) -> None:
    try:
        main(['--help'])
    except SystemExit as exc:
        assert exc.code == 0
    out = capsys.readouterr().out
    assert 'shot lint examples/e3_dolly_zoom.yaml' in out and 'shot explain E303' in out
