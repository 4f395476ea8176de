"""Load a shot script: YAML (ruamel round-trip composer) into a tree of nodes with 1-based spans.

Spans are converted once here from ruamel's 0-based marks; everything after this module sees
1-based ``Span`` values.  YAML syntax errors become diagnostics, never tracebacks.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.error import MarkedYAMLError, YAMLError
from ruamel.yaml.nodes import MappingNode, ScalarNode, SequenceNode

from shotlang.diagnostics import NOWHERE, Diagnostic, Span

_MAX_DEPTH = 64


@dataclass
class Node:
    """A YAML node: a mapping (dict of str -> Node), a sequence (list of Node) or a scalar."""

    value: Any
    span: Span
    #: Span of the mapping key that names this node (None for the root and list items).
    key_span: Span | None = None

    @property
    def is_map(self) -> bool:
        """True for a mapping node."""
        return isinstance(self.value, dict)

    @property
    def is_seq(self) -> bool:
        """True for a sequence node."""
        return isinstance(self.value, list)

    def get(self, key: str) -> Node | None:
        """Child ``key`` of a mapping node, or None."""
        if isinstance(self.value, dict):
            child = self.value.get(key)
            return child if isinstance(child, Node) else None
        return None

    def items(self) -> list[tuple[str, Node]]:
        """(key, child) pairs of a mapping node (empty for other nodes)."""
        return list(self.value.items()) if isinstance(self.value, dict) else []

    def children(self) -> list[Node]:
        """Items of a sequence node (empty for other nodes)."""
        return list(self.value) if isinstance(self.value, list) else []

    def plain(self) -> Any:
        """The node as plain Python data (dict/list/str/int/float/bool/None)."""
        if isinstance(self.value, dict):
            return {k: v.plain() for k, v in self.value.items()}
        if isinstance(self.value, list):
            return [v.plain() for v in self.value]
        return self.value

    def at(self, path: list[str | int]) -> Node | None:
        """Descendant at ``path`` (keys and list indices), or None."""
        node: Node | None = self
        for step in path:
            if node is None:
                return None
            if isinstance(step, int) and node.is_seq:
                node = node.value[step] if 0 <= step < len(node.value) else None
            elif isinstance(step, str) and node.is_map:
                node = node.get(step)
            else:
                return None
        return node


@dataclass(frozen=True)
class DuplicateKey:
    """A mapping key given twice: where it is repeated and where it was first given."""

    key: str
    span: Span
    first: Span


@dataclass
class Document:
    """The parsed YAML of one script: root node (None on a syntax error) and load problems."""

    path: str
    text: str
    root: Node | None
    duplicates: list[DuplicateKey] = field(default_factory=list)
    diagnostics: list[Diagnostic] = field(default_factory=list)


def _span(node: Any) -> Span:
    s, e = node.start_mark, node.end_mark
    return Span(s.line + 1, s.column + 1, e.line + 1, max(e.column + 1, s.column + 2 if e.line == s.line else 1))


_INT = re.compile(r'^[-+]?(0|[1-9][0-9_]*)$')


def _scalar(node: ScalarNode) -> Any:
    tag, text = node.tag or '', node.value
    try:
        if tag.endswith(':null'):
            return None
        if tag.endswith(':bool'):
            return text.lower() in ('true', 'yes', 'on')
        if tag.endswith(':int'):
            return int(text.replace('_', ''), 0) if not _INT.match(text) else int(text.replace('_', ''))
        if tag.endswith(':float'):
            low = text.lower().replace('_', '')
            if low.lstrip('+-') in ('.inf',):
                return -math.inf if low.startswith('-') else math.inf
            if low == '.nan':
                return math.nan
            return float(low)
    except ValueError:
        return text
    return text


def _open_parens(node: Any) -> int:
    if not isinstance(node, ScalarNode) or node.style is not None or not isinstance(node.value, str):
        return 0
    return node.value.count('(') - node.value.count(')')


def _is_empty(node: Any) -> bool:
    return isinstance(node, ScalarNode) and (node.tag or '').endswith(':null') and node.value == ''


class _Builder:
    """Converts composed ruamel nodes into :class:`Node` trees.

    In a flow collection a comma ends an entry, so ``{value: ramp(35mm, 450mm)}`` would split
    the expression in two; an unquoted scalar with an unclosed parenthesis is therefore
    re-joined with the entries that close it, taking the text straight from the source.
    """

    def __init__(self, text: str = '') -> None:
        self.text = text
        self.duplicates: list[DuplicateKey] = []

    def _joined(self, first: Any, last: Any) -> ScalarNode:
        raw = self.text[first.start_mark.index:last.end_mark.index]
        return ScalarNode('tag:yaml.org,2002:str', raw.strip(), first.start_mark, last.end_mark)

    def _heal_map(self, pairs: list[Any]) -> list[Any]:
        out, i = [], 0
        while i < len(pairs):
            k, v = pairs[i]
            depth = _open_parens(v)
            j, last = i + 1, v
            while (depth > 0 and j < len(pairs) and _is_empty(pairs[j][1])
                   and isinstance(pairs[j][0], ScalarNode) and pairs[j][0].style is None):
                depth += _open_parens(pairs[j][0])
                last = pairs[j][0]
                j += 1
            if last is not v and depth == 0:
                out.append((k, self._joined(v, last)))
                i = j
            else:
                out.append((k, v))
                i += 1
        return out

    def _heal_seq(self, items: list[Any]) -> list[Any]:
        out, i = [], 0
        while i < len(items):
            v = items[i]
            depth = _open_parens(v)
            j, last = i + 1, v
            while depth > 0 and j < len(items) and isinstance(items[j], ScalarNode) and items[j].style is None:
                depth += _open_parens(items[j])
                last = items[j]
                j += 1
            if last is not v and depth == 0:
                out.append(self._joined(v, last))
                i = j
            else:
                out.append(v)
                i += 1
        return out

    def build(self, node: Any, depth: int = 0, key_span: Span | None = None) -> Node:
        span = _span(node)
        if depth > _MAX_DEPTH:
            return Node(None, span, key_span)
        if isinstance(node, MappingNode):
            out: dict[str, Node] = {}
            pairs = self._heal_map(list(node.value)) if node.flow_style and self.text else node.value
            for knode, vnode in pairs:
                kspan = _span(knode)
                key = knode.value if isinstance(knode, ScalarNode) else str(_Builder().build(knode, depth + 1).plain())
                key = str(key) if not isinstance(key, str) else key
                if key in out:
                    first = out[key].key_span or kspan
                    self.duplicates.append(DuplicateKey(key, kspan, first))
                    continue
                out[key] = self.build(vnode, depth + 1, kspan)
            return Node(out, span, key_span)
        if isinstance(node, SequenceNode):
            items = self._heal_seq(list(node.value)) if node.flow_style and self.text else node.value
            return Node([self.build(v, depth + 1) for v in items], span, key_span)
        return Node(_scalar(node), span, key_span)


def parse_yaml(text: str, path: str = '') -> Document:
    """Parse ``text``; a YAML syntax error becomes an E001 diagnostic and ``root`` is None."""
    yaml = YAML(typ='rt')
    try:
        composed = yaml.compose(text)
    except MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        span = Span.point(mark.line + 1, mark.column + 1) if mark is not None else NOWHERE
        problem = exc.problem or exc.context or 'invalid YAML'
        ctx = f' ({exc.context})' if exc.context and exc.problem else ''
        diag = Diagnostic(span, 'error', 'E001', f'YAML syntax error: {problem}{ctx}',
                          'check indentation, colons and closing brackets/quotes on this line or the one above',
                          path)
        return Document(path, text, None, diagnostics=[diag])
    except (YAMLError, RecursionError, ValueError, TypeError, AttributeError) as exc:
        diag = Diagnostic(NOWHERE, 'error', 'E001', f'YAML syntax error: {exc}', '', path)
        return Document(path, text, None, diagnostics=[diag])
    if composed is None:
        diag = Diagnostic(NOWHERE, 'error', 'E003', 'the script is empty',
                          'a script needs at least `shot:` and `sequences:`', path)
        return Document(path, text, None, diagnostics=[diag])
    builder = _Builder(text)
    try:
        root = builder.build(composed)
    except RecursionError:
        diag = Diagnostic(NOWHERE, 'error', 'E001', 'YAML nesting too deep', '', path)
        return Document(path, text, None, diagnostics=[diag])
    return Document(path, text, root, builder.duplicates)


def read_text(path: str | Path) -> str:
    """Text of the script at ``path`` (UTF-8)."""
    return Path(path).read_text(encoding='utf-8')


@dataclass
class TargetDecl:
    """A target as the script declares it (``targets: <name>: ...``)."""

    name: str
    cls: str
    node: Node
    span: Span


@dataclass
class ObstacleDecl:
    """An obstacle as the script declares it."""

    name: str
    cls: str
    node: Node
    span: Span


@dataclass
class SequenceDecl:
    """One entry of ``sequences:``; ``name`` defaults to ``seq<index+1>``."""

    index: int
    name: str
    node: Node
    span: Span


@dataclass
class Script:
    """A loaded shot script: source, node tree and typed declarations.

    ``diagnostics`` holds what loading found (YAML syntax, schema, duplicate keys); the
    declarations are filled only when the document has the script's shape.
    """

    path: str
    text: str
    root: Node | None
    diagnostics: list[Diagnostic] = field(default_factory=list)
    name: str = ''
    targets: list[TargetDecl] = field(default_factory=list)
    obstacles: list[ObstacleDecl] = field(default_factory=list)
    sequences: list[SequenceDecl] = field(default_factory=list)

    @property
    def well_formed(self) -> bool:
        """True when loading found no error, so the checker and compiler can read every node."""
        return self.root is not None and not any(d.severity == 'error' for d in self.diagnostics)

    def section(self, key: str) -> Node | None:
        """Top-level section ``key`` (``camera``, ``drone``, ...), or None."""
        return self.root.get(key) if self.root is not None else None


def loads(text: str, path: str = '<string>') -> Script:
    """Load a script from its text; problems go to ``Script.diagnostics``, nothing raises."""
    from shotlang.schema import validate

    doc = parse_yaml(text, path)
    script = Script(path, text, doc.root, list(doc.diagnostics))
    for dup in doc.duplicates:
        script.diagnostics.append(Diagnostic(
            dup.span, 'error', 'E203', f'`{dup.key}` is given twice in the same mapping',
            f'the first `{dup.key}` is on line {dup.first.line}; rename or remove one', path))
    root = doc.root
    if root is None:
        return script
    script.diagnostics.extend(validate(root, path))
    if not script.well_formed:
        return script
    name = root.get('shot')
    script.name = str(name.value) if name is not None else ''
    targets, obstacles = root.get('targets'), root.get('obstacles')
    for tname, tnode in (targets.items() if targets is not None else []):
        cls = tnode.get('class')
        script.targets.append(TargetDecl(tname, str(cls.value) if cls else '', tnode, tnode.key_span or tnode.span))
    for oname, onode in (obstacles.items() if obstacles is not None else []):
        cls = onode.get('class')
        script.obstacles.append(ObstacleDecl(oname, str(cls.value) if cls else 'obstacle', onode,
                                             onode.key_span or onode.span))
    seqs = root.get('sequences')
    for i, snode in enumerate(seqs.children() if seqs else []):
        sname = snode.get('name')
        script.sequences.append(SequenceDecl(i, str(sname.value) if sname else f'seq{i + 1}', snode, snode.span))
    return script


def load(path: str | Path) -> Script:
    """Load the script at ``path``; raises ``FileNotFoundError``/``OSError`` only for the file itself."""
    try:
        text = read_text(path)
    except UnicodeDecodeError as exc:
        diag = Diagnostic(NOWHERE, 'error', 'E001', f'the script is not UTF-8 text ({exc.reason})', '', str(path))
        return Script(str(path), '', None, [diag])
    return loads(text, str(path))


__all__ = ['Document', 'DuplicateKey', 'Node', 'ObstacleDecl', 'Script', 'SequenceDecl', 'TargetDecl',
           'load', 'loads', 'parse_yaml', 'read_text']
