"""Rules of the script's shape, checked against ``grammar/shot-script.schema.json`` (reported by ``shotlang.load``)."""

from __future__ import annotations

from collections.abc import Iterable

from shotlang.diagnostics import Diagnostic
from shotlang.rules.registry import rule


@rule('E002', 'unknown-key', stage='load')
def unknown_key(_compiled: object) -> Iterable[Diagnostic]:
    """A key the shot language does not know.

    Every section has a fixed set of keys; a misspelt key would otherwise be ignored
    silently.  The help line names the closest known key.

    Failing::

        controller: {dt: 0.3s, horizon: 5, solvr: ipopt}

    Fixed::

        controller: {dt: 0.3s, horizon: 5, solver: ipopt}
    """
    return ()


@rule('E003', 'missing-key', stage='load')
def missing_key(_compiled: object) -> Iterable[Diagnostic]:
    """A required key is missing.

    For example every sequence needs a ``duration``, every target a ``class`` and a ``size``,
    and an adjustable lens intrinsic a ``range`` and a ``rate``.

    Failing::

        sequences:
          - name: cowboy-shot
            view: {target: actor, angle: front, distance: 8m}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
    """
    return ()


@rule('E004', 'wrong-type', stage='load')
def wrong_type(_compiled: object) -> Iterable[Diagnostic]:
    """A value has the wrong type or shape (a text where a number is needed, a list of the wrong length, ...).

    Failing::

        controller: {dt: 0.3s, horizon: five}

    Fixed::

        controller: {dt: 0.3s, horizon: 5}
    """
    return ()


@rule('E005', 'value-not-allowed', stage='load')
def value_not_allowed(_compiled: object) -> Iterable[Diagnostic]:
    """A value outside the allowed set (a solver, a named angle, a ground, a negative weight, ...).

    Failing::

        controller: {dt: 0.3s, horizon: 5, solver: fastest}

    Fixed::

        controller: {dt: 0.3s, horizon: 5, solver: fast}
    """
    return ()
