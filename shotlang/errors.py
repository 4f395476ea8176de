"""Errors of the shot language."""

from __future__ import annotations

from collections.abc import Sequence

from shotlang.diagnostics import Diagnostic


class ShotError(Exception):
    """Base class of shotlang errors."""


class ScriptError(ShotError):
    """A script that cannot be compiled; ``diagnostics`` says why."""

    def __init__(self, diagnostics: Sequence[Diagnostic]) -> None:
        self.diagnostics = list(diagnostics)
        first = self.diagnostics[0] if self.diagnostics else None
        msg = f'{len(self.diagnostics)} error(s) in script' + (f'; first: {first.message}' if first else '')
        super().__init__(msg)


__all__ = ['ScriptError', 'ShotError']
