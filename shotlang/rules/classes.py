"""Rules of target classes."""

from __future__ import annotations

from collections.abc import Iterable

from shotlang.classes import KNOWN_CLASSES
from shotlang.compile import Compiled
from shotlang.diagnostics import Diagnostic, did_you_mean
from shotlang.rules._common import make
from shotlang.rules.registry import rule


@rule('W602', 'unknown-class', severity='warning')
def unknown_class(compiled: Compiled) -> Iterable[Diagnostic]:
    """A target class the simulator cannot draw and the detector does not recognise.

    Known classes: person, plane, car, cactus, bottle, chair, tree, box.  Others are allowed
    (a real detector may know them) but have only the points ``center``, ``top``, ``bottom``.

    Failing::

        targets:
          actor:
            class: person
            size: {height: 1.8m, width: 0.5m}
          pony:
            class: horse
            size: {height: 1.6m, width: 0.6m}
        scene:
          motion:
            actor: {static: [0m, 0m, 0.9m]}
            pony: {static: [3m, 0m, 0.8m]}

    Fixed::

        targets:
          actor:
            class: person
            size: {height: 1.8m, width: 0.5m}
          pony:
            class: box
            size: {height: 1.6m, width: 0.6m}
        scene:
          motion:
            actor: {static: [0m, 0m, 0.9m]}
            pony: {static: [3m, 0m, 0.8m]}
    """
    for decl in compiled.script.targets:
        if decl.cls not in KNOWN_CLASSES:
            cls_node = decl.node.get('class')
            yield make(compiled, cls_node.span if cls_node else decl.span, 'W602',
                       f'target `{decl.name}` has class `{decl.cls}`, which the simulator and detector do not know',
                       did_you_mean(decl.cls, KNOWN_CLASSES), severity='warning')
