"""Loading: YAML into nodes with 1-based spans; syntax errors become diagnostics."""

import shotlang
from shotlang.load import parse_yaml
from tests.shotlang.paths import E3_PATH


def test_spans_are_one_based_line_and_column() -> None:
    doc = parse_yaml('shot: a\ncamera:\n  circle_of_confusion: 0.03mm\n')
    node = doc.root.at(['camera', 'circle_of_confusion'])
    assert node.value == '0.03mm'
    assert (node.span.line, node.span.col, node.span.end_col) == (3, 24, 30)
    assert (node.key_span.line, node.key_span.col) == (3, 3)


def test_yaml_syntax_error_is_a_diagnostic_not_an_exception() -> None:
    script = shotlang.loads('shot: a\nsequences: [\n', 'bad.yaml')
    assert [d.code for d in script.diagnostics] == ['E001']
    assert script.root is None


def test_comma_inside_an_unquoted_call_in_a_flow_mapping_stays_in_the_expression() -> None:
    doc = parse_yaml('f: {value: ramp(35mm, 450mm), weight: 0.75}\n')
    assert doc.root.plain() == {'f': {'value': 'ramp(35mm, 450mm)', 'weight': 0.75}}


def test_comma_inside_an_unquoted_call_in_a_flow_list_stays_in_the_expression() -> None:
    doc = parse_yaml('at: [ramp(left-third, right-third), center]\n')
    assert doc.root.plain() == {'at': ['ramp(left-third, right-third)', 'center']}


def test_duplicate_mapping_key_is_reported_where_it_repeats() -> None:
    doc = parse_yaml('a: 1\nb: 2\na: 3\n')
    assert [(d.key, d.span.line, d.first.line) for d in doc.duplicates] == [('a', 3, 1)]


def test_empty_script_is_one_diagnostic() -> None:
    script = shotlang.loads('', 'empty.yaml')
    assert [d.code for d in script.diagnostics] == ['E003']


def test_load_keeps_the_typed_declarations_of_the_example() -> None:
    script = shotlang.load(E3_PATH)
    assert script.well_formed
    assert script.name == 'dolly-zoom'
    assert [s.name for s in script.sequences] == ['cowboy-shot', 'dolly-zoom']
    assert script.targets[0].name == 'actor' and script.targets[0].cls == 'person'
