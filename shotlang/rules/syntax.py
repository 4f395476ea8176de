"""Rules of the YAML layer (reported by ``shotlang.load``)."""

from __future__ import annotations

from collections.abc import Iterable

from shotlang.diagnostics import Diagnostic
from shotlang.rules.registry import rule


@rule('E000', 'unreadable-file', stage='file')
def unreadable_file(_compiled: object) -> Iterable[Diagnostic]:
    """The script file cannot be read (it does not exist, is a directory, or lacks permission).

    Failing::

        shot lint missing.yaml

    Fixed::

        shot lint examples/e3_dolly_zoom.yaml
    """
    return ()


@rule('E999', 'internal-error', stage='internal')
def internal_error(_compiled: object) -> Iterable[Diagnostic]:
    """A check of shotlang itself failed on this script: a bug in shotlang, not in the script.

    The other diagnostics are still reported.  Please report the script that causes it.

    Failing::

        (no script should cause this)

    Fixed::

        (upgrade shotlang, or report the script)
    """
    return ()


@rule('E001', 'yaml-syntax', stage='load')
def yaml_syntax(_compiled: object) -> Iterable[Diagnostic]:
    """The script is not valid YAML.

    The YAML parser stopped at this position: usually an unclosed bracket or quote, a missing
    colon, or an indentation that does not line up with the key above.  Nothing else can be
    checked until the file parses.

    Failing::

        targets:
          actor:
            class: person
            size: {height: 1.8m, width: 0.5m

    Fixed::

        targets:
          actor:
            class: person
            size: {height: 1.8m, width: 0.5m}
    """
    return ()
