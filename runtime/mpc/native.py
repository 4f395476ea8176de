"""NLP solvers whose functions run as machine code: CasADi's JIT through gcc, cached on disk.

CasADi evaluates an nlpsol's functions (objective, constraints, their derivatives and the
Hessian of the Lagrangian) in its SX virtual machine.  Compiled to C at :data:`NATIVE_FLAGS`,
the same functions reach the same iterates in less time: a warm fatrop tick's p50 on
``benchmarks/mpc.py`` is 0.89–0.91 of the virtual machine's at 3 targets, N = 20, and 0.74–0.85
in the other cases; on recorded ticks solved back to back 0.80.  -O0 code was slower than the
virtual machine, -Og gained 6 %, and -O2 took twice as long to compile as -O1.

Compiling is slow (gcc -O1 takes about 30 s and 0.7 GB for that problem), so each compiled
solver is saved (CasADi's serialisation with the binary embedded) in :func:`cache_dir`, under a
hash of everything that goes into it: the NLP's expressions, the solver and its options, CasADi's
and gcc's versions and the flags.  Later runs load it in about 0.3 s.  Missing solvers are
compiled in forked child processes, one per core at a time, each in a temporary directory of its
own (CasADi writes its C file into the current directory).  Loading a saved solver writes its
library out again (see :func:`_loading`).  Deleting the cache is always safe.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import multiprocessing as mp
import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import casadi as ca

from runtime.mpc.errors import MpcError

#: gcc's flags for the generated C code.
NATIVE_FLAGS = ('-O1',)
#: Environment variable naming the cache folder (default ``$XDG_CACHE_HOME/shotlang/solvers``).
CACHE_ENV = 'SHOTLANG_CACHE_DIR'
COMPILER = 'gcc'


@dataclass(frozen=True)
class NlpsolRecipe:
    """What ``ca.nlpsol(name, plugin, nlp, options)`` is made of."""

    name: str
    plugin: str
    #: {'x', 'p', 'f', 'g'}: SX expressions.
    nlp: dict[str, Any]
    options: dict[str, Any]

    def key(self) -> str:
        """Hex digest naming the compiled solver in the cache."""
        nlp = ca.Function('nlp', [self.nlp['x'], self.nlp['p']], [self.nlp['f'], self.nlp['g']])
        head = json.dumps([getattr(ca, '__version__', ''), _compiler_version(), NATIVE_FLAGS, self.name, self.plugin, self.options],
                          sort_keys=True, default=repr)
        return hashlib.sha256(head.encode() + nlp.serialize().encode()).hexdigest()[:24]


def cache_dir() -> Path:
    """The folder of compiled solvers: ``$SHOTLANG_CACHE_DIR``, else ``$XDG_CACHE_HOME/shotlang/solvers``."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache'
    return Path(base) / 'shotlang' / 'solvers'


def native_nlpsols(recipes: Sequence[NlpsolRecipe], cache: Path | None = None,
                   log: Callable[[str], None] | None = None) -> list[ca.Function]:
    """Each recipe's nlpsol with native code: loaded from the cache, compiled first if missing.

    Raises :class:`MpcError` with one line when gcc is missing or a compilation fails.
    """
    folder = cache if cache is not None else cache_dir()
    paths = [folder / f'{r.name}-{r.key()}.casadi' for r in recipes]
    missing = [(r, p) for r, p in zip(recipes, paths, strict=True) if not p.exists()]
    if missing:
        _compile(missing, folder, log)
    out = []
    with _loading():
        for recipe, path in zip(recipes, paths, strict=True):
            try:
                out.append(ca.Function.load(str(path)))
            except RuntimeError:  # unreadable (another CasADi build, a damaged disk): compile it again
                path.unlink(missing_ok=True)
                _compile([(recipe, path)], folder, log)
                out.append(ca.Function.load(str(path)))
    return out


def _library_dir() -> Path:
    """Where CasADi writes the compiled library, when compiling and again when loading a saved solver."""
    return Path(tempfile.gettempdir()) / f'shotlang-jit-{os.getuid()}'


@contextmanager
def _loading() -> Iterator[None]:
    """Load saved solvers one process at a time, then delete the libraries they wrote out.

    A saved solver writes its library under the name it was compiled with, so two loads of one
    solver write the same file; the lock keeps one from rewriting it while the other maps it.  A
    loaded library stays valid when its file is deleted.
    """
    folder = _library_dir()
    folder.mkdir(exist_ok=True)
    with (folder / 'load.lock').open('w') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            for name in mapped_files():
                if name.startswith(f'{folder}{os.sep}') and name.endswith('.so'):
                    Path(name).unlink(missing_ok=True)


def mapped_files() -> list[str]:
    """Paths of the files this process maps (Linux's /proc/self/maps; none elsewhere)."""
    try:
        lines = Path('/proc/self/maps').read_text().splitlines()
    except OSError:
        return []
    fields = [line.split(maxsplit=5) for line in lines]
    return [f[5].removesuffix(' (deleted)') for f in fields if len(f) == 6]


@cache
def _compiler_version() -> str:
    """gcc's full version, or '' when there is no gcc."""
    if shutil.which(COMPILER) is None:
        return ''
    done = subprocess.run([COMPILER, '-dumpfullversion'], capture_output=True, text=True, check=False)
    return done.stdout.strip()


def _compile(jobs: Sequence[tuple[NlpsolRecipe, Path]], folder: Path, log: Callable[[str], None] | None) -> None:
    """Compile and save each (recipe, path), at most one per core at a time."""
    if not _compiler_version():
        msg = f'native solver code needs a C compiler: {COMPILER!r} is not on PATH'
        raise MpcError(msg)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        msg = f'cannot create the solver cache {str(folder)!r}: {exc.strerror}'
        raise MpcError(msg) from None
    if log is not None:
        log(f'compiling {len(jobs)} solver(s) to native code with {COMPILER} {" ".join(NATIVE_FLAGS)}, once '
            f'(about 30 s each at 3 targets, N = 20); cache: {folder}')
    ctx = mp.get_context('fork')
    pending = list(jobs)
    running: list[tuple[Any, Connection, NlpsolRecipe, float]] = []
    errors: list[str] = []
    while pending or running:
        while pending and len(running) < (os.cpu_count() or 1):
            recipe, path = pending.pop(0)
            parent, child = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_compile_one, args=(recipe, path, child), daemon=True)
            proc.start()
            child.close()
            running.append((proc, parent, recipe, time.monotonic()))
        proc, conn, recipe, t0 = running.pop(0)
        try:
            error = conn.recv()
        except EOFError:  # the child died before it could say why
            error = None
        proc.join()
        conn.close()
        if error is None and proc.exitcode != 0:
            error = f'the compiler process exited with code {proc.exitcode}'
        if error is not None:
            errors.append(f'{recipe.name}: {error}')
        elif log is not None:
            log(f'  {recipe.name} compiled in {time.monotonic() - t0:.0f} s')
    if errors:
        msg = f'compiling the solver to native code failed: {errors[0]}'
        raise MpcError(msg)


def _compile_one(recipe: NlpsolRecipe, path: Path, conn: Connection) -> None:
    """In a forked child: build the JIT nlpsol in a temporary directory and save it to ``path``."""
    work = tempfile.mkdtemp(prefix='shotlang-jit-work-')
    try:
        os.chdir(work)  # CasADi's C file
        libraries = _library_dir()  # its object file and library
        libraries.mkdir(exist_ok=True)
        jit: dict[str, Any] = {'jit': True, 'compiler': 'shell', 'jit_serialize': 'embed', 'jit_name': 'shotlang_nlp',
               'jit_options': {'compiler': COMPILER, 'flags': list(NATIVE_FLAGS), 'verbose': False,
                               'directory': f'{libraries}{os.sep}'}}
        fn = ca.nlpsol(recipe.name, recipe.plugin, recipe.nlp, {**recipe.options, **jit})
        part = path.with_name(f'{path.name}.{os.getpid()}.part')
        fn.save(str(part))
        del fn  # CasADi deletes its C file and library now, before the folder goes
        os.replace(part, path)
        conn.send(None)
    except Exception as exc:  # noqa: BLE001 - sent to the parent, who raises it as one line
        lines = [line for line in str(exc).splitlines() if line.strip()]
        conn.send(lines[-1] if lines else type(exc).__name__)
    finally:
        conn.close()
        shutil.rmtree(work, ignore_errors=True)


__all__ = ['CACHE_ENV', 'NATIVE_FLAGS', 'NlpsolRecipe', 'cache_dir', 'mapped_files', 'native_nlpsols']
