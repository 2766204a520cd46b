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

import threading
from collections.abc import Callable, Iterable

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

    The first exception a call raises is raised here once the running calls have
    returned, and the calls not yet started are not made. The same holds for an
    interrupt (Ctrl-C): it lands once the running calls return, not after them all.
    """
    calls = list(calls)
    n = min(len(calls), threads or numba.get_num_threads())
    if n <= 1:
        for fn, args in calls:
            fn(*args)
        return
    todo = iter(calls)
    lock = threading.Lock()
    stop = threading.Event()
    errors: list[BaseException] = []

    def work() -> None:
        while not stop.is_set():
            with lock:
                call = next(todo, None)
            if call is None:
                return
            try:
                call[0](*call[1])
            except BaseException as exc:  # handed to the caller's thread
                errors.append(exc)
                stop.set()

    workers = [threading.Thread(target=work, name=f"slowfast-members-{i}")
               for i in range(n)]
    try:
        for w in workers:
            w.start()
        for w in workers:
            w.join()
    except BaseException:
        # the running calls write into the caller's arrays: let them return first (a
        # thread not yet running when the interrupt came sees the stop and makes none)
        stop.set()
        for w in workers:
            if w.ident is not None:
                w.join()
        raise
    if errors:
        raise errors[0]


__all__ = ["PER_THREAD", "ranges", "run", "run_members"]
