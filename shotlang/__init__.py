"""shotlang: the shot language (load, check, compile)."""

from shotlang.check import check, check_compiled, load_and_check
from shotlang.compile import Compiled, compile, compile_script
from shotlang.diagnostics import Diagnostic, Span, format_github, format_human, format_json
from shotlang.errors import ScriptError, ShotError
from shotlang.expressions import ExprError, Quantity, parse_expression
from shotlang.load import Script, load, loads
from shotlang.plan import Plan

__all__ = [
    'Compiled',
    'Diagnostic',
    'ExprError',
    'Plan',
    'Quantity',
    'Script',
    'ScriptError',
    'ShotError',
    'Span',
    'check',
    'check_compiled',
    'compile',
    'compile_script',
    'format_github',
    'format_human',
    'format_json',
    'load',
    'load_and_check',
    'loads',
    'parse_expression',
]
