"""Diagnostic formatters: human (caret under the span), JSON and GitHub annotations."""

import json

from shotlang.diagnostics import Diagnostic, Span, format_github, format_human, format_json

SOURCE = 'shot: a\n    duration: 12\n'
DIAG = Diagnostic(Span(2, 15, 2, 17), 'error', 'E101', 'duration is a bare number 12; it needs a unit', 'write 12s',
                  'a.yaml')


def test_human_format_has_location_source_caret_and_help() -> None:
    lines = format_human([DIAG], {'a.yaml': SOURCE}).splitlines()
    assert lines[0] == 'a.yaml:2:15: error[E101]: duration is a bare number 12; it needs a unit'
    assert lines[1] == '   2 |     duration: 12'
    assert lines[2] == ' ' * 21 + '^^'
    assert lines[3] == '  help: write 12s'


def test_caret_sits_under_the_span() -> None:
    lines = format_human([DIAG], {'a.yaml': SOURCE}).splitlines()
    assert lines[1][lines[2].index('^'):lines[2].index('^') + 2] == '12'


def test_json_format_round_trips_the_fields() -> None:
    (data,) = json.loads(format_json([DIAG]))
    assert data['code'] == 'E101' and data['span']['line'] == 2 and data['help'] == 'write 12s'


def test_github_format_is_a_workflow_annotation() -> None:
    assert format_github([DIAG]) == ('::error file=a.yaml,line=2,col=15,endLine=2,endColumn=17,title=E101::'
                                     'duration is a bare number 12; it needs a unit (help: write 12s)')
