"""Validate a script against ``grammar/shot-script.schema.json`` and explain each violation in words.

jsonschema reports paths into plain data; each error is mapped back to the YAML node (and so
to its span) and rewritten as a diagnostic a person can act on.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from functools import lru_cache
from pathlib import Path
from typing import Any

import jsonschema
from jsonschema.exceptions import ValidationError

from shotlang.diagnostics import Diagnostic, Span, did_you_mean
from shotlang.load import Node

SCHEMA_PATH = Path(__file__).resolve().parent.parent / 'grammar' / 'shot-script.schema.json'


@lru_cache(maxsize=1)
def schema() -> dict[str, Any]:
    """The JSON Schema of shot scripts (draft 2020-12)."""
    data: dict[str, Any] = json.loads(SCHEMA_PATH.read_text(encoding='utf-8'))
    return data


@lru_cache(maxsize=1)
def _validator() -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator(schema())


def describe_path(path: list[str | int], root: Node) -> str:
    """Words for a path into the script: ``sequences[1] (dolly-zoom) → focus → near``."""
    parts: list[str] = []
    node: Node | None = root
    for step in path:
        if isinstance(step, int):
            label = f'[{step}]'
            node = node.at([step]) if node is not None else None
            name = node.get('name') if node is not None else None
            if name is not None and isinstance(name.value, str):
                label += f' ({name.value})'
            if parts:
                parts[-1] += label
            else:
                parts.append(label)
        else:
            parts.append(step)
            node = node.at([step]) if node is not None else None
    return ' → '.join(parts) if parts else 'the top level'


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return 'true/false'
    if isinstance(value, dict):
        return 'a mapping'
    if isinstance(value, list):
        return 'a list'
    if isinstance(value, int | float):
        return f'the number {value!r}'
    if value is None:
        return 'nothing'
    return f'the text {value!r}'


_TYPE_WORDS = {'object': 'a mapping (key: value)', 'array': 'a list', 'string': 'a text value',
               'number': 'a number', 'integer': 'a whole number', 'boolean': 'true or false'}


def _expected_type(t: Any) -> str:
    if isinstance(t, list):
        return ' or '.join(_TYPE_WORDS.get(str(x), str(x)) for x in t)
    return _TYPE_WORDS.get(t, str(t))


def _leaf_errors(err: ValidationError) -> Iterator[ValidationError]:
    """The errors to report for ``err``: for oneOf/anyOf, those of the branch that fits best."""
    if err.validator not in ('oneOf', 'anyOf') or not err.context:
        yield err
        return
    by_branch: dict[int, list[ValidationError]] = {}
    for sub in err.context:
        by_branch.setdefault(int(sub.relative_schema_path[0]), []).append(sub)
    branches = err.validator_value
    inst = err.instance

    def score(i: int) -> tuple[int, int]:
        sch = branches[i]
        sch = _resolve(sch)
        fits_type = 0
        t = sch.get('type')
        if t is not None:
            fits_type = int(_type_ok(inst, t))
        keys = 0
        if isinstance(inst, dict):
            keys = sum(1 for k in inst if k in sch.get('properties', {}))
        return (fits_type + 2 * keys, -len(by_branch.get(i, [])))

    if not by_branch:
        yield err
        return
    best = max(by_branch, key=score)
    if isinstance(inst, dict) and score(best)[0] == 0 and len(branches) > 1:
        yield err
        return
    for sub in by_branch[best]:
        yield from _leaf_errors(sub)


def _resolve(sch: dict[str, Any]) -> dict[str, Any]:
    ref = sch.get('$ref')
    if isinstance(ref, str) and ref.startswith('#/$defs/'):
        return schema()['$defs'][ref.split('/')[-1]]
    return sch


def _type_ok(inst: Any, t: Any) -> bool:
    types = t if isinstance(t, list) else [t]
    for x in types:
        if x == 'object' and isinstance(inst, dict):
            return True
        if x == 'array' and isinstance(inst, list):
            return True
        if x == 'string' and isinstance(inst, str):
            return True
        if x in ('number', 'integer') and isinstance(inst, int | float) and not isinstance(inst, bool):
            return True
        if x == 'boolean' and isinstance(inst, bool):
            return True
    return False


def _node_span(node: Node | None, fallback: Span) -> Span:
    if node is None:
        return fallback
    return node.span


def _head_span(node: Node | None, fallback: Span) -> Span:
    """The span of a node's key when it has one (a short, readable caret), else its own span."""
    if node is None:
        return fallback
    if node.key_span is not None:
        return node.key_span
    s = node.span
    return Span(s.line, s.col, s.line, s.col + 1) if s.end_line != s.line else s


def _diag(err: ValidationError, root: Node, path: str) -> list[Diagnostic]:
    where = list(err.absolute_path)
    node = root.at(where)
    here = describe_path(where, root)
    fallback = root.span
    v = err.validator
    inst = err.instance
    sch = err.schema if isinstance(err.schema, dict) else {}
    if v == 'additionalProperties' and isinstance(inst, dict):
        known = list(sch.get('properties', {}))
        out = []
        for key in inst:
            if key in known:
                continue
            child = node.get(key) if node is not None else None
            span = child.key_span if child is not None and child.key_span else _head_span(node, fallback)
            help_text = did_you_mean(key, known) if known else ''
            out.append(Diagnostic(span, 'error', 'E002', f'unknown key `{key}` in {here}', help_text, path))
        return out
    if v == 'required':
        missing = err.message.split("'")[1] if "'" in err.message else str(err.validator_value)
        desc = sch.get('properties', {}).get(missing, {})
        desc = _resolve(desc) if isinstance(desc, dict) else {}
        example = desc.get('examples', [None])[0] if isinstance(desc.get('examples'), list) else None
        hint = f'add `{missing}: {example}`' if example is not None else f'add `{missing}:`'
        return [Diagnostic(_head_span(node, fallback), 'error', 'E003', f'missing key `{missing}` in {here}', hint, path)]
    if v == 'type':
        unit = sch.get('x-unit')
        if unit and isinstance(inst, int | float) and not isinstance(inst, bool):
            num = f'{inst:g}' if isinstance(inst, float) else str(inst)
            sample = f'f/{num}' if unit == 'f/' else f'{num}{unit}'
            return [Diagnostic(_node_span(node, fallback), 'error', 'E101',
                               f'{here} is a bare number {num}; it needs a unit', f'write {sample}', path)]
        return [Diagnostic(_node_span(node, fallback), 'error', 'E004',
                           f'{here} should be {_expected_type(err.validator_value)}, not {_type_name(inst)}',
                           _describe_help(sch), path)]
    if v in ('enum', 'const'):
        allowed = err.validator_value if v == 'enum' else [err.validator_value]
        help_text = did_you_mean(str(inst), [str(a) for a in allowed])
        return [Diagnostic(_node_span(node, fallback), 'error', 'E005',
                           f'{here}: {_type_name(inst)} is not allowed', help_text, path)]
    if v in ('minItems', 'maxItems'):
        n = len(inst) if isinstance(inst, list) else 0
        want = err.validator_value
        bound = 'at least' if v == 'minItems' else 'at most'
        if sch.get('minItems') == sch.get('maxItems'):
            bound = 'exactly'
        return [Diagnostic(_node_span(node, fallback), 'error', 'E004',
                           f'{here} has {n} item{"s" if n != 1 else ""}; it needs {bound} {want}', _describe_help(sch), path)]
    if v in ('minimum', 'exclusiveMinimum'):
        return [Diagnostic(_node_span(node, fallback), 'error', 'E005',
                           f'{here} is {inst!r}; it must be {">=" if v == "minimum" else ">"} {err.validator_value}', '', path)]
    if v == 'minProperties':
        return [Diagnostic(_node_span(node, fallback), 'error', 'E003', f'{here} is empty', _describe_help(sch), path)]
    if v in ('oneOf', 'anyOf'):
        return [Diagnostic(_node_span(node, fallback), 'error', 'E004',
                           f'{here} has the wrong shape', _describe_help(sch), path)]
    return [Diagnostic(_node_span(node, fallback), 'error', 'E004', f'{here}: {err.message}', '', path)]


def _describe_help(sch: dict[str, Any]) -> str:
    desc = sch.get('description')
    return str(desc) if desc else ''


def validate(root: Node, path: str = '') -> list[Diagnostic]:
    """Schema diagnostics (E002-E005, E101) of the script rooted at ``root``."""
    out: list[Diagnostic] = []
    try:
        errors = list(_validator().iter_errors(root.plain()))
    except (RecursionError, ValueError, TypeError) as exc:
        return [Diagnostic(root.span, 'error', 'E004', f'the script cannot be validated: {exc}', '', path)]
    for err in errors:
        for leaf in _leaf_errors(err):
            out.extend(_diag(leaf, root, path))
    # A misspelt key gives "unknown `rnge`" and "missing `range`"; the first says it all.
    suggested = {(d.help, d.message.split(' in ', 1)[-1]) for d in out if d.code == 'E002'}
    return [d for d in out if not (d.code == 'E003' and
            (f'did you mean `{d.message.split("`")[1]}`?', d.message.split(' in ', 1)[-1]) in suggested)]


__all__ = ['SCHEMA_PATH', 'describe_path', 'schema', 'validate']
