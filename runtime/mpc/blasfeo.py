"""fatrop on a BLASFEO built for this CPU instead of the generic one in CasADi's wheel.

fatrop's linear algebra is BLASFEO, and CasADi's wheel ships BLASFEO's portable GENERIC target
(plain C kernels, no AVX).  A warm fatrop tick at 3 targets, N = 20 spends about half of its
time there (perf, on recorded ticks: 51 % in BLASFEO, 33 % in one 4×4 matrix-product kernel).
With BLASFEO's X64_INTEL_HASWELL target (AVX2, FMA) the same ticks took 1.25 ms instead of
2.08 ms with native code, 1.85 instead of 2.68 ms without, in the same iterations, to solutions
within 3e-11.

Set :data:`BLASFEO_ENV` to such a library (``libblasfeo.so``).  Before CasADi first loads its
fatrop plugin, :func:`load_configured` loads that library and an empty one whose soname is the
one fatrop asks for (``libblasfeo.so.0``): the dynamic loader takes the empty one as fatrop's
BLASFEO, so CasADi's own copy is never loaded, and fatrop's calls resolve to the given library.
It has to happen before the plugin loads, in a fresh process; the controller does it when it
builds a 'fast' path.  The library must be a BLASFEO whose matrices are panels of 4 rows, as
in CasADi's build (every target but X64_INTEL_SKYLAKE_X, whose panels have 8 rows), built for a
CPU this one can run.
"""

from __future__ import annotations

import ctypes
import os
import subprocess
from pathlib import Path

from runtime.mpc.errors import MpcError
from runtime.mpc.native import cache_dir, mapped_files

#: Environment variable naming the BLASFEO shared library fatrop should use.
BLASFEO_ENV = 'SHOTLANG_BLASFEO'
#: The soname CasADi's fatrop plugin links against.
FATROP_BLASFEO_SONAME = 'libblasfeo.so.0'


def loaded_blasfeo() -> list[str]:
    """Paths of the BLASFEO libraries this process has mapped (Linux's /proc/self/maps)."""
    found: list[str] = []
    for name in mapped_files():
        if 'blasfeo' in Path(name).name and name not in found:
            found.append(name)
    return found


_loaded: list[Path] = []  # the library load_configured() loaded in this process


def load_configured() -> Path | None:
    """Load the BLASFEO named by :data:`BLASFEO_ENV` for fatrop; None when it is not set.

    Loads it once per process.  Raises :class:`MpcError` with one line when the library cannot
    be loaded, when fatrop's BLASFEO is already in the process (too late to replace it), or when
    the variable names another library than the one loaded.
    """
    value = os.environ.get(BLASFEO_ENV)
    if not value:
        return None
    library = Path(value).expanduser().resolve()
    if _loaded:
        if _loaded[0] != library:
            msg = f'{BLASFEO_ENV}={value!r}, but this process already runs fatrop on {_loaded[0]}'
            raise MpcError(msg)
        return library
    if not library.is_file():
        msg = f'{BLASFEO_ENV}={value!r}: no such file'
        raise MpcError(msg)
    already = loaded_blasfeo()
    if already:
        msg = (f'{BLASFEO_ENV} is set, but this process already loaded BLASFEO ({already[0]}): '
               'set it before the first fatrop solver is built')
        raise MpcError(msg)
    try:
        ctypes.CDLL(str(library), mode=ctypes.RTLD_GLOBAL)
        ctypes.CDLL(str(_soname_stub()), mode=ctypes.RTLD_GLOBAL)
    except OSError as exc:
        msg = f'{BLASFEO_ENV}={value!r}: cannot load it: {exc}'
        raise MpcError(msg) from None
    _loaded.append(library)
    return library


def _soname_stub() -> Path:
    """An empty shared library whose soname is :data:`FATROP_BLASFEO_SONAME` (built with gcc once)."""
    stub = cache_dir() / 'fatrop-soname-stub.so'  # no 'blasfeo' in the name: loaded_blasfeo() skips it
    if stub.is_file():
        return stub
    stub.parent.mkdir(parents=True, exist_ok=True)
    part = stub.with_name(f'{stub.name}.{os.getpid()}.part')
    cmd = ['gcc', '-shared', '-x', 'c', os.devnull, f'-Wl,-soname,{FATROP_BLASFEO_SONAME}', '-o', str(part)]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as exc:
        msg = f'{BLASFEO_ENV} needs gcc to build a {FATROP_BLASFEO_SONAME} stub: {exc.strerror}'
        raise MpcError(msg) from None
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ['no message'])[-1]
        msg = f'{BLASFEO_ENV}: building the {FATROP_BLASFEO_SONAME} stub failed: {last}'
        raise MpcError(msg)
    os.replace(part, stub)
    return stub


__all__ = ['BLASFEO_ENV', 'FATROP_BLASFEO_SONAME', 'load_configured', 'loaded_blasfeo']
