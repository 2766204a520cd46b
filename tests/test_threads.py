"""Compiled loops over members on threads (:mod:`slowfast.threads`)."""

from __future__ import annotations

import subprocess
import sys
import threading
import time

import numba
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from slowfast.cache import jit
from slowfast.threads import ranges, run, run_members


@given(st.integers(0, 10_000), st.integers(1, 64))
def test_ranges_cover_every_member_once_in_order_and_evenly(n, parts):
    rs = ranges(n, parts)
    assert [i for lo, hi in rs for i in range(lo, hi)] == list(range(n))
    assert len(rs) == min(parts, n)
    sizes = [hi - lo for lo, hi in rs]
    assert not sizes or (min(sizes) >= 1 and max(sizes) - min(sizes) <= 1)


@jit(nogil=True)
def _square_rows(lo, hi, x, out):
    for i in range(lo, hi):
        s = 0.0
        for j in range(x.shape[1]):
            s += x[i, j] * x[i, j]
        out[i] = s


@pytest.mark.parametrize("threads", [1, 2, 3])
@pytest.mark.parametrize("n", [0, 1, 5, 97])
def test_run_members_fills_every_row_whatever_the_threads(n, threads):
    x = np.random.default_rng(n).normal(size=(n, 7))
    out = np.full(n, np.nan)
    before = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        run_members(_square_rows, n, x, out)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(out, (x * x).sum(axis=1))


def test_calls_run_side_by_side_on_the_threads_asked_for():
    seen, gate = set(), threading.Barrier(3, timeout=10)

    def call(i):
        seen.add(threading.get_ident())
        gate.wait()  # returns only once three calls are running at once

    run([(call, (i,)) for i in range(3)], threads=3)
    assert len(seen) == 3 and threading.get_ident() not in seen


def test_the_first_error_is_raised_after_the_running_calls_and_no_more_start():
    started, finished = [], []

    def call(i):
        started.append(i)
        if i == 1:
            raise ValueError("member 1")
        time.sleep(0.05)
        finished.append(i)

    with pytest.raises(ValueError, match="member 1"):
        run([(call, (i,)) for i in range(50)], threads=2)
    assert 0 in finished  # the call beside the failing one ran to its end
    assert len(started) < 10  # the rest were never made


INTERRUPTED = """
import signal, threading, time
from slowfast.threads import run
signal.signal(signal.SIGINT, signal.default_int_handler)  # a test runner's child ignores it
started = []
def call(i):
    started.append(i)
    if i == 1:  # Ctrl-C while the caller waits on the threads
        signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
    time.sleep(0.2)
t0 = time.perf_counter()
try:
    run([(call, (i,)) for i in range(40)], threads=2)
except KeyboardInterrupt:
    n, seconds = len(started), time.perf_counter() - t0
    time.sleep(1.0)  # no call may start after run has raised
    print(n, len(started), seconds)
"""


def test_an_interrupt_lands_once_the_running_calls_return():
    out = subprocess.run([sys.executable, "-c", INTERRUPTED], capture_output=True, text=True,
                         timeout=120)
    started, later, seconds = out.stdout.split()
    assert int(started) <= 4 and float(seconds) < 1.5  # not the 40 calls' 4 s
    assert later == started  # and nothing ran on behind the caller's back
