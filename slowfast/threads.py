"""Compiled loops over an ensemble's members, run on threads side by side.

The engines compile their loop over members as a plain ``nogil`` function of a range of
members, and :func:`run` calls it for several ranges on threads at once. Numba's
``prange`` would do the same in one call, but it compiles the loop through its parallel
pipeline, which optimises the whole kernel linked into it twice more: a cold kernel
takes about a fifth longer to compile that way (``benchmarks/bench_startup.py``).

Members are independent (each reads and writes only its own rows), so the results do
not depend on the number of threads or on which thread ran which range. The number of
threads is numba's (``NUMBA_NUM_THREADS``, :func:`numba.set_num_threads`), as for
``prange``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait

import numba

#: ranges per thread, so that a thread whose members are quick takes another range
#: instead of idling while a slow range finishes
PER_THREAD = 4


def ranges(n: int, parts: int) -> list[tuple[int, int]]:
    """``0 .. n`` cut into ``parts`` contiguous ranges ``(lo, hi)`` as even as can be
    (fewer if ``n < parts``; none if ``n == 0``)."""
    parts = max(1, min(parts, n))
    return [(p * n // parts, (p + 1) * n // parts) for p in range(parts)] if n else []


def run_members(fn: Callable[..., None], n: int, *args: object) -> None:
    """``fn(lo, hi, *args)`` for ranges covering members ``0 .. n``, on numba's threads."""
    threads = numba.get_num_threads()
    run([(fn, (lo, hi, *args)) for lo, hi in ranges(n, PER_THREAD * threads)], threads)


def run(calls: Iterable[tuple[Callable[..., None], tuple]], threads: int | None = None
        ) -> None:
    """``fn(*args)`` for every ``(fn, args)`` of ``calls`` (compiled ``nogil`` code, so they
    run side by side), taken in order by up to ``threads`` threads (default: numba's number
    of threads).

    The first exception a call raises, or an interrupt (Ctrl-C), is raised here once the
    running calls have returned (they write into the caller's arrays), and the calls not
    yet started are not made.
    """
    calls = list(calls)
    n = min(len(calls), threads or numba.get_num_threads())
    if n <= 1:
        for fn, args in calls:
            fn(*args)
        return
    pool = ThreadPoolExecutor(n, thread_name_prefix="slowfast-members")
    try:
        futures = [pool.submit(fn, *args) for fn, args in calls]
        wait(futures, return_when=FIRST_EXCEPTION)
        for future in futures:
            if future.done() and future.exception() is not None:
                raise future.exception()
    finally:
        pool.shutdown(cancel_futures=True)


__all__ = ["PER_THREAD", "ranges", "run", "run_members"]
