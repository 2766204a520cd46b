"""One status line before a compile, so a long first call is not a silent hang.

:func:`compiling` wraps the first call of an entry point (the engines call it
with a tiny warm-up input before any progress bar starts, so a bar's rate and
ETA measure simulation, not compilation).
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterable, Iterator
from typing import Any

from .state import directory

#: set False (``slowfast -q``) to silence the status lines
ENABLED = True
_announced: set[str] = set()


@contextlib.contextmanager
def compiling(what: str, dispatchers: Iterable[Any] = (), cold: bool = False
              ) -> Iterator[bool]:
    """Print ``compiling WHAT`` on stderr if ``cold`` or any of ``dispatchers`` is cold.

    A dispatcher is cold when it has no compiled code in memory or in the cache.
    Yields whether a compile is expected. Each ``what`` is announced once per
    process.
    """
    from .compiled import is_warm

    cold = cold or any(not is_warm(d) for d in dispatchers)
    if cold and ENABLED and what not in _announced:
        _announced.add(what)
        tail = "cached for next time" if directory("numba") is not None else "not cached"
        print(f"slowfast: compiling {what} \N{EM DASH} {tail}", file=sys.stderr, flush=True)
    yield cold


__all__ = ["ENABLED", "compiling"]
