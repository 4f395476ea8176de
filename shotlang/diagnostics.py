"""Diagnostics as data: a span in the script, a severity, a stable code, a message and help.

Rendered by one formatter per target: people (caret under the source), JSON (editors, CI)
and GitHub workflow annotations.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Literal

Severity = Literal['error', 'warning', 'note']

_SEVERITY_RANK = {'error': 0, 'warning': 1, 'note': 2}


@dataclass(frozen=True, order=True)
class Span:
    """1-based position of a node in the script: first line/column and end line/column (exclusive)."""

    line: int
    col: int
    end_line: int
    end_col: int

    @classmethod
    def point(cls, line: int, col: int) -> Span:
        """A one-character span at ``line``:``col``."""
        return cls(line, col, line, col + 1)


#: Span for a problem that has no place in the text (an empty file, a missing file).
NOWHERE = Span(1, 1, 1, 1)


@dataclass(frozen=True)
class Diagnostic:
    """One problem found in a script."""

    span: Span
    severity: Severity
    code: str
    message: str
    help: str = ''
    path: str = ''

    @property
    def sort_key(self) -> tuple[str, Span, int, str]:
        """Order: file, position, severity, code."""
        return (self.path, self.span, _SEVERITY_RANK[self.severity], self.code)


def sort_diagnostics(diags: Iterable[Diagnostic]) -> list[Diagnostic]:
    """Diagnostics sorted by file and position, duplicates removed."""
    seen: set[tuple[object, ...]] = set()
    out = []
    for d in sorted(diags, key=lambda d: d.sort_key):
        key = (d.path, d.span, d.code, d.message)
        if key not in seen:
            seen.add(key)
            out.append(d)
    return out


def has_errors(diags: Iterable[Diagnostic]) -> bool:
    """True when any diagnostic is an error."""
    return any(d.severity == 'error' for d in diags)


def format_human(diags: Sequence[Diagnostic], sources: dict[str, str]) -> str:
    """``file:line:col: error[CODE]: message``, the source line, a caret under the span, ``help:``."""
    blocks = []
    for d in diags:
        head = f'{d.path or "<script>"}:{d.span.line}:{d.span.col}: {d.severity}[{d.code}]: {d.message}'
        lines = [head]
        text = sources.get(d.path, '')
        src_lines = text.splitlines()
        if 1 <= d.span.line <= len(src_lines):
            src = src_lines[d.span.line - 1].expandtabs(1)
            start = min(max(d.span.col, 1), len(src) + 1)
            end = d.span.end_col if d.span.end_line == d.span.line else len(src) + 1
            width = max(1, min(end, len(src) + 1) - start)
            gutter = f'{d.span.line:>4} | '
            lines.append(f'{gutter}{src}')
            lines.append(' ' * (len(gutter) + start - 1) + '^' * width)
        if d.help:
            lines.append(f'  help: {d.help}')
        blocks.append('\n'.join(lines))
    return '\n'.join(blocks)


def format_json(diags: Sequence[Diagnostic]) -> str:
    """A JSON list of diagnostics (path, span, severity, code, message, help)."""
    return json.dumps([asdict(d) for d in diags], indent=1, ensure_ascii=False)


def _gh_escape(text: str) -> str:
    return text.replace('%', '%25').replace('\r', '%0D').replace('\n', '%0A')


def format_github(diags: Sequence[Diagnostic]) -> str:
    """GitHub Actions workflow commands (``::error file=…,line=…::message``)."""
    kind = {'error': 'error', 'warning': 'warning', 'note': 'notice'}
    out = []
    for d in diags:
        msg = d.message + (f' (help: {d.help})' if d.help else '')
        out.append(
            f'::{kind[d.severity]} file={d.path},line={d.span.line},col={d.span.col},'
            f'endLine={d.span.end_line},endColumn={d.span.end_col},title={d.code}::{_gh_escape(msg)}'
        )
    return '\n'.join(out)


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """``did you mean `x`?`` for the closest candidate, or '' when none is close."""
    import difflib

    cands = sorted(set(candidates))
    match = difflib.get_close_matches(name, cands, n=1, cutoff=0.6)
    if match:
        return f'did you mean `{match[0]}`?'
    if cands and len(cands) <= 12:
        return 'expected one of: ' + ', '.join(f'`{c}`' for c in cands)
    return ''


__all__ = [
    'NOWHERE',
    'Diagnostic',
    'Severity',
    'Span',
    'did_you_mean',
    'format_github',
    'format_human',
    'format_json',
    'has_errors',
    'sort_diagnostics',
]
