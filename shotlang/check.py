"""The checker (``shot lint``): load and compile problems plus every post-compile rule."""

from __future__ import annotations

from pathlib import Path

from shotlang.compile import Compiled, compile_script
from shotlang.diagnostics import NOWHERE, Diagnostic, sort_diagnostics
from shotlang.load import Script, load


def check_compiled(compiled: Compiled) -> list[Diagnostic]:
    """All diagnostics of an already compiled script, sorted by position."""
    from shotlang.rules import all_rules

    diags = list(compiled.diagnostics)
    if compiled.plan is not None:
        for r in all_rules():
            if r.check is None:
                continue
            try:
                diags.extend(r.check(compiled))
            except (ArithmeticError, ValueError, TypeError, KeyError, IndexError, AttributeError) as exc:
                # A rule must never crash the tool on a script; report the bug in the checker instead.
                diags.append(Diagnostic(NOWHERE, 'error', 'E999',
                                        f'check {r.code} ({r.name}) failed: {type(exc).__name__}: {exc}',
                                        'this is a bug in shotlang; please report it with the script',
                                        compiled.script.path))
    return sort_diagnostics(diags)


def check(script: Script) -> list[Diagnostic]:
    """Every problem of ``script`` (YAML, schema, units, references, camera, DoF, composition, safety)."""
    return check_compiled(compile_script(script))


def load_and_check(path: str | Path) -> tuple[Script | None, list[Diagnostic]]:
    """Load the script at ``path`` and check it; a missing or unreadable file is one E000 diagnostic."""
    try:
        script = load(path)
    except OSError as exc:
        reason = exc.strerror or str(exc)
        return None, [Diagnostic(NOWHERE, 'error', 'E000', f'cannot read {str(path)!r}: {reason}', '', str(path))]
    return script, check(script)


__all__ = ['check', 'check_compiled', 'load_and_check']
