"""The JSON Schema: a valid draft 2020-12 schema with a description on every field, explained in words."""

import json

import jsonschema

import shotlang
from shotlang.schema import SCHEMA_PATH
from tests.shotlang.paths import E3_PATH

E3 = E3_PATH.read_text(encoding='utf-8')


def _walk_properties(node, path='#'):
    if isinstance(node, dict):
        for key, sub in node.get('properties', {}).items():
            yield f'{path}/{key}', sub
            yield from _walk_properties(sub, f'{path}/{key}')
        for key in ('additionalProperties', 'items'):
            if isinstance(node.get(key), dict):
                yield from _walk_properties(node[key], f'{path}/{key}')
        for i, sub in enumerate(node.get('oneOf', [])):
            yield from _walk_properties(sub, f'{path}/oneOf{i}')
        for name, sub in node.get('$defs', {}).items():
            yield from _walk_properties(sub, f'#/$defs/{name}')


def test_schema_is_valid_draft_2020_12() -> None:
    schema = json.loads(SCHEMA_PATH.read_text(encoding='utf-8'))
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema['$schema'].endswith('2020-12/schema')


def test_every_field_has_a_description() -> None:
    schema = json.loads(SCHEMA_PATH.read_text(encoding='utf-8'))
    missing = [path for path, sub in _walk_properties(schema) if 'description' not in sub]
    assert missing == []


def test_misspelt_key_gets_did_you_mean() -> None:
    script = shotlang.loads(E3.replace('rate: 7mm/s', 'rat: 7mm/s'), 'e3.yaml')
    (diag,) = script.diagnostics
    assert diag.code == 'E002'
    assert 'camera → focal_length' in diag.message
    assert diag.help == 'did you mean `rate`?'


def test_bare_number_for_a_duration_asks_for_seconds() -> None:
    script = shotlang.loads(E3.replace('duration: 12s', 'duration: 12'), 'e3.yaml')
    (diag,) = script.diagnostics
    assert diag.code == 'E101'
    assert diag.help == 'write 12s'
    assert 'sequences[0] (cowboy-shot) → duration' in diag.message


def test_fixed_aperture_is_accepted() -> None:
    from shotlang.rules import BASE_SCRIPT

    text = BASE_SCRIPT.replace('aperture: {range: [f/1.2, f/22], rate: 3/s, initial: f/4}', 'aperture: {fixed: f/2.8}')
    assert 'fixed: f/2.8' in text
    plan = shotlang.compile(shotlang.loads(text))
    assert (plan.camera.aperture_fnum.min, plan.camera.aperture_fnum.max) == (2.8, 2.8)
    assert plan.camera.aperture_fnum.fixed
