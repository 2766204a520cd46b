"""The garbage collector's settings for a process of slowfast's own.

A ``slowfast`` command, a compile-cache worker (``python -m slowfast.cache.warm``) or
the test session imports ~1250 modules (sympy, numba, scipy, numpy): about a million
objects that live until the process ends and are not garbage, and numba's compiler
makes many more short-lived ones. With CPython's default thresholds (700, 10, 10) the
cyclic collector walks the long-lived ones ~400 times while they load and once more
when the interpreter shuts down: 0.25-0.35 CPU-s of the ~2 CPU-s a small command
takes, and ~6 % of a cold compile (docs/performance.md, Start-up). Library code never
calls this: a notebook's or a caller's collector is theirs.
"""

from __future__ import annotations

import atexit
import gc

#: The young generation's threshold (CPython's default: 700).
THRESHOLD = 50_000


def own_process(at_exit: bool = True) -> None:
    """Collect the young generation every :data:`THRESHOLD` allocations instead of 700;
    with ``at_exit``, skip the interpreter's final collection (:func:`gc.freeze`)."""
    gc.set_threshold(THRESHOLD, 10, 10)
    if at_exit:
        # atexit runs its handlers last-registered first, so this one runs after every
        # library's (dask, logging) and the final collection skips only what they left;
        # the process's memory goes back whole when it ends, and results are closed files
        atexit.register(gc.freeze)
