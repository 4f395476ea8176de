"""Rules of quantities and expressions (reported while compiling, ``shotlang.compile``)."""

from __future__ import annotations

from collections.abc import Iterable

from shotlang.diagnostics import Diagnostic
from shotlang.rules.registry import rule


@rule('E101', 'missing-unit', stage='compile')
def missing_unit(_compiled: object) -> Iterable[Diagnostic]:
    """A bare number where a unit matters.

    ``duration: 12`` could mean seconds or minutes, ``focal_length: 35`` millimetres or metres;
    the script must say.  Bare numbers are only for weights, the horizon and fractions of the
    frame.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12
            view: {target: actor, angle: front, distance: 8m}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
    """
    return ()


@rule('E102', 'wrong-unit', stage='compile')
def wrong_unit(_compiled: object) -> Iterable[Diagnostic]:
    """A quantity of the wrong kind (an angle where a length is needed), or arithmetic that mixes units (``8m + 2s``).

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            focal_length: {value: 35deg}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            focal_length: {value: 35mm}
    """
    return ()


@rule('E103', 'bad-expression', stage='compile')
def bad_expression(_compiled: object) -> Iterable[Diagnostic]:
    """An expression that does not parse, or an expression where only a constant is allowed.

    Expressions are quantities with units, ``+ - * /``, parentheses, ``distance(<target>)``,
    ``ramp(a, b)``, ``ease(a, b)``, ``min``, ``max``, ``clamp``, ``abs``, ``sqrt``, ``sin``,
    ``cos`` and the variables ``t``, ``seq_t``, ``duration``, ``progress``.  Camera, drone and
    duration values must be constants.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            focal_length: {value: "ramp(35mm, 50mm"}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            focal_length: {value: "ramp(35mm, 50mm)"}
    """
    return ()


@rule('E104', 'unknown-name', stage='compile')
def unknown_name(_compiled: object) -> Iterable[Diagnostic]:
    """An expression uses a function or variable that does not exist, or a function with the wrong number of arguments.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            focal_length:
              value: lerp(35mm, 50mm)

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            focal_length:
              value: ramp(35mm, 50mm)
    """
    return ()
