"""A solve that never returns is cut off at the worker's time limit, and the next one works."""

from __future__ import annotations

import time

import pytest

from runtime.mpc.worker import ANSWER_SPIN_S, SolveTimeout, SolveWorker


def _slow_square(x: float, sleep_s: float) -> float:
    time.sleep(sleep_s)
    return x * x


def test_worker_returns_the_functions_answer() -> None:
    worker = SolveWorker(_slow_square, timeout_s=5.0)
    assert worker.call(3.0, 0.0) == 9.0
    worker.close()


def test_a_call_that_hangs_times_out_and_the_replaced_worker_answers_the_next() -> None:
    worker = SolveWorker(_slow_square, timeout_s=0.3)
    t0 = time.monotonic()
    with pytest.raises(SolveTimeout, match=r'no answer within 0.3 s'):
        worker.call(2.0, 60.0)
    assert time.monotonic() - t0 < 2.0
    assert worker.call(4.0, 0.0) == 16.0
    worker.close()


def test_an_exception_in_the_worker_reaches_the_caller() -> None:
    worker = SolveWorker(_slow_square, timeout_s=5.0)
    with pytest.raises(TypeError):
        worker.call('a', 0.0)
    assert worker.call(5.0, 0.0) == 25.0
    worker.close()


def test_a_woken_worker_answers_the_call_that_follows_and_one_long_after():
    worker = SolveWorker(_slow_square, timeout_s=5.0)
    worker.wake()
    assert worker.call(6.0, 0.0) == 36.0
    worker.wake()  # a wake-up no call follows within its spin: the worker blocks again
    time.sleep(0.05)
    assert worker.call(7.0, 0.0) == 49.0
    worker.close()


def test_an_answer_after_the_callers_polling_window_still_arrives_and_a_limit_inside_it_holds():
    worker = SolveWorker(_slow_square, timeout_s=5.0)
    assert worker.call(8.0, 3 * ANSWER_SPIN_S) == 64.0  # answered while the caller blocks
    t0 = time.monotonic()
    with pytest.raises(SolveTimeout):
        worker.call(9.0, 60.0, timeout_s=ANSWER_SPIN_S / 2)  # the limit ends inside the polling window
    assert time.monotonic() - t0 < ANSWER_SPIN_S + 1.0
    worker.close()
