"""The ``shot`` command: lint, compile and explain shot scripts.

More subcommands (dry-run, replay, bag) register with :func:`subcommand`; each imports
``runtime`` lazily inside its handler, so ``shot lint`` never loads the runtime.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from shotlang.diagnostics import Diagnostic, format_github, format_human, format_json, sort_diagnostics
from shotlang.plan import Plan

Handler = Callable[[argparse.Namespace], int]
Configure = Callable[[argparse.ArgumentParser], None]

EPILOG = """\
examples:
  shot lint examples/e3_dolly_zoom.yaml          check a script; exit 0 clean, 1 errors
  shot lint examples/*.yaml --format github      annotations for a CI job
  shot lint shot.yaml --strict                   exit 2 on warnings too
  shot compile examples/e3_dolly_zoom.yaml       timeline of goals in mm/deg/px
  shot compile examples/e3_dolly_zoom.yaml --json > plan.json
  shot explain E303                              what a diagnostic means, with a failing and a fixed snippet
  shot explain                                   every diagnostic code
"""


@dataclass(frozen=True)
class Subcommand:
    """One ``shot`` subcommand."""

    name: str
    help: str
    configure: Configure
    handler: Handler
    description: str = ''


_SUBCOMMANDS: dict[str, Subcommand] = {}


def subcommand(name: str, help: str, configure: Configure, handler: Handler, description: str = '') -> None:
    """Register ``shot <name>``; ``configure`` adds its arguments, ``handler`` runs it and returns the exit status."""
    _SUBCOMMANDS[name] = Subcommand(name, help, configure, handler, description)


def _print_diags(diags: Sequence[Diagnostic], fmt: str, sources: dict[str, str]) -> None:
    if fmt == 'json':
        print(format_json(diags))
    elif fmt == 'github':
        text = format_github(diags)
        if text:
            print(text)
    else:
        text = format_human(diags, sources)
        if text:
            print(text)


def _lint_configure(p: argparse.ArgumentParser) -> None:
    p.add_argument('files', nargs='+', metavar='FILE', help='shot scripts (YAML)')
    p.add_argument('--format', choices=('human', 'json', 'github'), default='human',
                   help='human: caret under the source (default); json: for editors; github: workflow annotations')
    p.add_argument('--strict', action='store_true', help='exit 2 when there are warnings but no errors')
    p.add_argument('--notes', action='store_true',
                   help='also show notes (checks that were skipped, e.g. a DoF goal at a free distance)')


def _lint(args: argparse.Namespace) -> int:
    from shotlang.check import load_and_check

    all_diags: list[Diagnostic] = []
    sources: dict[str, str] = {}
    for path in args.files:
        script, diags = load_and_check(path)
        if script is not None:
            sources[script.path] = script.text
        all_diags.extend(diags)
    all_diags = sort_diagnostics(all_diags)
    hidden = 0
    if not args.notes and args.format != 'json':
        hidden = sum(d.severity == 'note' for d in all_diags)
        all_diags = [d for d in all_diags if d.severity != 'note']
    _print_diags(all_diags, args.format, sources)
    errors = sum(d.severity == 'error' for d in all_diags)
    warnings = sum(d.severity == 'warning' for d in all_diags)
    if args.format == 'human':
        n = len(args.files)
        summary = f'{n} file{"s" if n != 1 else ""}: {errors} error(s), {warnings} warning(s)'
        summary = summary if all_diags else f'{n} file{"s" if n != 1 else ""} clean'
        if hidden:
            summary += f' ({hidden} note{"s" if hidden != 1 else ""} hidden; --notes shows them)'
        print(summary, file=sys.stderr)
    if errors:
        return 1
    if warnings and args.strict:
        return 2
    return 0


def _compile_configure(p: argparse.ArgumentParser) -> None:
    p.add_argument('file', metavar='FILE', help='shot script (YAML)')
    p.add_argument('--json', action='store_true', help='print the Plan as JSON (Plan.to_json) instead of a table')


def compile_checked(path: str, hint: str = '') -> Plan | None:
    """The Plan of the script at ``path``, printing its warnings; None after printing its errors.

    ``hint`` is a last line printed under the errors (what the refused command needs).
    """
    from shotlang.check import check_compiled
    from shotlang.compile import compile_script
    from shotlang.load import load

    try:
        script = load(path)
    except OSError as exc:
        print(f'shot: error: cannot read {path!r}: {exc.strerror or exc}', file=sys.stderr)
        return None
    compiled = compile_script(script)
    diags = check_compiled(compiled)
    errors = [d for d in diags if d.severity == 'error']
    shown = errors or [d for d in diags if d.severity == 'warning']
    if shown:
        print(format_human(shown, {script.path: script.text}), file=sys.stderr)
    if errors or compiled.plan is None:
        if hint:
            print(hint.format(path=path, errors=len(errors)), file=sys.stderr)
        return None
    return compiled.plan


def _compile(args: argparse.Namespace) -> int:
    from shotlang.render import timeline_table

    plan = compile_checked(args.file)
    if plan is None:
        return 1
    print(plan.to_json() if args.json else timeline_table(plan))
    return 0


def _explain_configure(p: argparse.ArgumentParser) -> None:
    p.add_argument('code', nargs='?', metavar='CODE', help='a diagnostic code such as E303 (omit to list all)')


def _explain(args: argparse.Namespace) -> int:
    from shotlang.rules import all_rules, get_rule

    if not args.code:
        for r in all_rules():
            print(f'{r.code}  {r.severity:<7}  {r.name:<24}  {r.summary}')
        return 0
    found = get_rule(args.code)
    if found is None:
        known = ', '.join(x.code for x in all_rules())
        print(f'shot: error: unknown diagnostic code {args.code!r} (known: {known})', file=sys.stderr)
        return 1
    print(found.explain())
    return 0


subcommand('lint', 'check shot scripts and report problems', _lint_configure, _lint,
           'Check shot scripts: YAML, schema, units, references, camera ranges, rate limits, depth of field, '
           'composition and safety. Exit 0 clean, 1 errors, 2 warnings with --strict.')
subcommand('compile', 'compile a script and print its timeline (or the Plan as JSON)', _compile_configure, _compile,
           'Compile a shot script into the Plan the controller flies; print a timeline table in mm/deg/px, '
           'or --json for the Plan itself.')
subcommand('explain', 'explain a diagnostic code with a failing and a fixed snippet', _explain_configure, _explain)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    from shotlang import flight_commands  # noqa: F401  (registers dry-run, replay and bag)

    parser = argparse.ArgumentParser(
        prog='shot', description='Declarative drone cinematography: check, compile and fly shot scripts.',
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    subs = parser.add_subparsers(dest='command', metavar='COMMAND')
    for sc in _SUBCOMMANDS.values():
        p = subs.add_parser(sc.name, help=sc.help, description=sc.description or sc.help, epilog=EPILOG,
                            formatter_class=argparse.RawDescriptionHelpFormatter)
        sc.configure(p)
        p.set_defaults(_handler=sc.handler)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``shot`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Handler | None = getattr(args, '_handler', None)
    if handler is None:
        parser.print_help()
        return 1
    try:
        return handler(args)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0


if __name__ == '__main__':
    sys.exit(main())
