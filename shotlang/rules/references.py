"""Rules of names: targets, points, sequences (reported while compiling, ``shotlang.compile``)."""

from __future__ import annotations

from collections.abc import Iterable

from shotlang.diagnostics import Diagnostic
from shotlang.rules.registry import rule


@rule('E201', 'unknown-target', stage='compile')
def unknown_target(_compiled: object) -> Iterable[Diagnostic]:
    """A reference to a target or obstacle that is not declared (in ``frame``, ``view``, ``avoid``, ``distance()`` or ``scene``).

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: acter, angle: front, distance: 8m}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
    """
    return ()


@rule('E202', 'unknown-point', stage='compile')
def unknown_point(_compiled: object) -> Iterable[Diagnostic]:
    """A frame entry names a point the target does not have.

    Every target has ``center``, ``top`` and ``bottom``; a person also ``nose``, ``head``,
    ``hips``, ``knees``, ``feet``; a plane ``nose`` and ``tail``; a car ``front`` and ``rear``.
    Others are declared under the target's ``points:``.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            frame:
              actor.neck: {at: [center, upper-third]}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            frame:
              actor.nose: {at: [center, upper-third]}
    """
    return ()


@rule('E203', 'duplicate-name', stage='compile')
def duplicate_name(_compiled: object) -> Iterable[Diagnostic]:
    """The same name is used twice: two sequences, a target and an obstacle, or a key repeated in one mapping.

    Failing::

        sequences:
          - name: wide
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
          - name: wide
            duration: 12s
            view: {target: actor, angle: left, distance: 8m}

    Fixed::

        sequences:
          - name: wide
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
          - name: wide-left
            duration: 12s
            view: {target: actor, angle: left, distance: 8m}
    """
    return ()


@rule('E204', 'bad-same', stage='compile')
def bad_same(_compiled: object) -> Iterable[Diagnostic]:
    """``same:`` must name ``previous`` or an earlier sequence.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
          - name: hold
            duration: 5s
            same: cowboy

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
          - name: hold
            duration: 5s
            same: cowboy-shot
    """
    return ()


@rule('E205', 'missing-motion', stage='compile')
def missing_motion(_compiled: object) -> Iterable[Diagnostic]:
    """A scene is given but does not say how one of the targets moves.

    The simulator needs a motion (``static``, ``waypoints``, ``constant_velocity`` or
    ``circle``) for every target.

    Failing::

        scene:
          ground: desert
          motion: {}

    Fixed::

        scene:
          ground: desert
          motion:
            actor: {static: [0m, 0m, 0.9m]}
    """
    return ()
