"""The registry of diagnostic codes: one :class:`Rule` per code, documented with a failing and a fixed snippet.

A rule's docstring is its long form (``shot explain CODE``): a summary line, an explanation,
then ``Failing::`` and ``Fixed::`` blocks.  A snippet is a piece of a script; its top-level
keys replace those of :data:`BASE_SCRIPT`, so every snippet can be run through the checker.
"""

from __future__ import annotations

import inspect
import re
import textwrap
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from shotlang.diagnostics import Diagnostic, Severity

if TYPE_CHECKING:
    from shotlang.compile import Compiled

CheckFn = Callable[['Compiled'], Iterable[Diagnostic]]

#: A small valid script (the E3 cowboy shot) into which explain snippets are spliced.
BASE_SCRIPT = """\
shot: example
camera:
  image: {width: 960px, height: 540px}
  sensor: {width: 23.76mm, height: 13.365mm}
  circle_of_confusion: 0.03mm
  focal_length: {range: [15mm, 500mm], rate: 7mm/s, initial: 35mm}
  focus_distance: {range: [4m, 2000m], rate: 15m/s, initial: 8m}
  aperture: {range: [f/1.2, f/22], rate: 3/s, initial: f/4}
drone:
  start: {position: [3m, -12m, 2m], yaw: 100deg, pitch: 0deg}
  max_acceleration: 1m/s^2
  gimbal: {max_rate: 0.25rad/s, pitch: [-45deg, 60deg]}
  geofence: {min: [-100m, -100m, 0.5m], max: [100m, 100m, 40m]}
  safety_distance: 2m
controller: {dt: 0.3s, horizon: 5, solver: ipopt}
targets:
  actor:
    class: person
    size: {height: 1.8m, width: 0.5m}
    heading: -90deg
scene:
  ground: desert
  motion:
    actor: {static: [0m, 0m, 0.9m]}
sequences:
  - name: cowboy-shot
    duration: 12s
    frame:
      actor.nose: {at: [center, upper-third], weight: [0.5, 1]}
      actor.hips: {at: [center, lower-third], weight: [0.5, 1]}
    view: {target: actor, angle: front, distance: 8m}
    focal_length: {value: 35mm, weight: 10}
"""

_TOP_KEY = re.compile(r'^([A-Za-z_][A-Za-z0-9_]*)\s*:')


def _blocks(text: str) -> list[tuple[str, str]]:
    blocks: list[tuple[str, str]] = []
    for line in text.splitlines(keepends=True):
        m = _TOP_KEY.match(line)
        if m:
            blocks.append((m.group(1), line))
        elif blocks:
            blocks[-1] = (blocks[-1][0], blocks[-1][1] + line)
        else:
            blocks.append(('', line))
    return blocks


def splice(snippet: str, base: str = BASE_SCRIPT) -> str:
    """``base`` with each top-level section of ``snippet`` replacing (or appended as) the section of that name."""
    new = dict(_blocks(snippet))
    out, used = [], set()
    for key, block in _blocks(base):
        if key in new:
            out.append(new[key] if new[key].endswith('\n') else new[key] + '\n')
            used.add(key)
        else:
            out.append(block)
    for key, block in _blocks(snippet):
        if key not in used:
            out.append(block if block.endswith('\n') else block + '\n')
    return ''.join(out)


@dataclass(frozen=True)
class Rule:
    """One diagnostic code: its name, severity, documentation and (for post-compile rules) its check."""

    code: str
    name: str
    severity: Severity
    doc: str
    check: CheckFn | None = None
    #: Which stage reports the code: 'load' (YAML, schema), 'compile' (units, references) or 'check'.
    stage: str = 'check'

    @property
    def summary(self) -> str:
        """First line of the documentation."""
        return self.doc.strip().splitlines()[0] if self.doc.strip() else self.name

    def _section(self, title: str) -> str:
        m = re.search(rf'^{title}::\n(.*?)(?=^\S|\Z)', self.doc, re.S | re.M)
        return textwrap.dedent(m.group(1)).strip('\n') + '\n' if m else ''

    @property
    def failing(self) -> str:
        """Snippet that triggers the code."""
        return self._section('Failing')

    @property
    def fixed(self) -> str:
        """The same snippet, corrected."""
        return self._section('Fixed')

    def explain(self) -> str:
        """Long form for ``shot explain``."""
        body = self.doc.strip()
        return f'{self.code} ({self.name}, {self.severity})\n\n{body}\n'


_RULES: dict[str, Rule] = {}


def rule(code: str, name: str, severity: Severity = 'error', stage: str = 'check') -> Callable[[CheckFn], CheckFn]:
    """Register the decorated function as the rule ``code``; its docstring is the rule's long form."""

    def deco(fn: CheckFn) -> CheckFn:
        if code in _RULES:
            msg = f'diagnostic code {code!r} registered twice'
            raise ValueError(msg)
        doc = inspect.cleandoc(fn.__doc__ or '')
        _RULES[code] = Rule(code, name, severity, doc, fn if stage == 'check' else None, stage)
        return fn

    return deco


def all_rules() -> list[Rule]:
    """Every registered rule, sorted by code."""
    from shotlang import rules as _load_all  # noqa: F401 - importing registers the rule modules

    return [_RULES[c] for c in sorted(_RULES)]


def get_rule(code: str) -> Rule | None:
    """The rule with ``code`` (case-insensitive), or None."""
    all_rules()
    return _RULES.get(code.upper())


__all__ = ['BASE_SCRIPT', 'Rule', 'all_rules', 'get_rule', 'rule', 'splice']
