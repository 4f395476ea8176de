"""A solve in a forked worker process with a wall-clock limit, for solvers that can hang.

fatrop (CasADi 3.8) has been seen never to return from one solve, and a running C call cannot be
interrupted inside the process.  The worker is forked after the solver is built, so it inherits
it; each call sends the numeric arguments over a pipe and waits at most ``timeout_s``.  A worker
that does not answer in time is killed and a fresh one forked, and the call raises
:class:`SolveTimeout` so the caller can solve the tick another way.

Waking a sleeping process costs time: :meth:`SolveWorker.wake`, sent while the caller still
builds the call's arguments, has the worker poll for the call for up to :data:`WAKE_SPIN_S`
instead.  The controller wakes fatrop's worker before it packs a tick's parameters: on the
benchmark's 3 targets at N = 20 that packing takes 0.9 ms, and the round trip (everything but the
solve) went from 1.26 to 1.04 ms at the median.  Waking the caller costs time too: it polls for
the answer for up to :data:`ANSWER_SPIN_S` (a fatrop solve's p90 is about 10 ms) and only then
blocks; on alternate ticks of the same run the round trip's median was 0.46 ms polling against
0.61 ms blocked.  The polling keeps the other core busy meanwhile (this machine has two).
"""

from __future__ import annotations

import multiprocessing as mp
import time
import weakref
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any


class SolveTimeout(RuntimeError):
    """The worker did not answer within its time limit (it has been replaced)."""


#: After a wake-up (:meth:`SolveWorker.wake`) the worker polls for the call this long (s) before
#: it blocks again.
WAKE_SPIN_S = 0.01
_WAKE = 'wake'
#: The caller polls for the answer this long (s) before it blocks.
ANSWER_SPIN_S = 0.02


def _serve(fn: Callable[..., Any], conn: Connection) -> None:
    while True:
        try:
            args = conn.recv()
        except EOFError:
            return
        if isinstance(args, str):  # _WAKE: the call follows soon
            until = time.perf_counter() + WAKE_SPIN_S
            while not conn.poll(0) and time.perf_counter() < until:
                pass
            continue
        try:
            conn.send((True, fn(*args)))
        except Exception as exc:  # noqa: BLE001 - sent back to the caller, who raises it
            conn.send((False, exc))


def _stop(process: Any, conn: Connection) -> None:
    conn.close()
    if process.is_alive():
        process.kill()
    process.join(timeout=1.0)


class SolveWorker:
    """Calls ``fn(*args)`` in a forked child process, giving up after ``timeout_s`` of wall time."""

    def __init__(self, fn: Callable[..., Any], timeout_s: float) -> None:
        if not timeout_s > 0.0:
            msg = f'worker timeout {timeout_s!r} s must be > 0'
            raise ValueError(msg)
        self._fn = fn
        self.timeout_s = timeout_s
        self._start()

    def _start(self) -> None:
        ctx = mp.get_context('fork')
        parent, child = ctx.Pipe()
        self._process = ctx.Process(target=_serve, args=(self._fn, child), daemon=True)
        self._process.start()
        child.close()
        self._conn = parent
        self._finalizer = weakref.finalize(self, _stop, self._process, parent)

    def wake(self) -> None:
        """Tell the worker a call is coming: it polls for it instead of sleeping (see module doc)."""
        try:
            self._conn.send(_WAKE)
        except OSError:
            pass  # a dead worker is found and replaced by the call

    def call(self, *args: Any, timeout_s: float | None = None) -> Any:
        """``fn(*args)`` from the worker; raises :class:`SolveTimeout` after ``timeout_s``.

        ``timeout_s`` (s) replaces the worker's own limit for this call.
        """
        limit_s = self.timeout_s if timeout_s is None else timeout_s
        try:
            self._conn.send(args)
            if not self._answered(limit_s):
                msg = f'no answer within {limit_s:g} s; the solver process was restarted'
                raise SolveTimeout(msg)
            ok, value = self._conn.recv()
        except (EOFError, OSError):
            msg = 'the solver process died; it was restarted'
            ok, value = False, SolveTimeout(msg)
        except SolveTimeout as exc:
            ok, value = False, exc
        if isinstance(value, SolveTimeout):
            self._finalizer()
            self._start()
        if not ok:
            raise value
        return value

    def _answered(self, limit_s: float) -> bool:
        """Wait for the answer: polling for the first :data:`ANSWER_SPIN_S`, then blocked."""
        t0 = time.perf_counter()
        spin_until = t0 + min(ANSWER_SPIN_S, limit_s)
        while time.perf_counter() < spin_until:
            if self._conn.poll(0):
                return True
        return self._conn.poll(max(0.0, limit_s - (time.perf_counter() - t0)))

    def close(self) -> None:
        """Stop the worker process."""
        self._finalizer()
