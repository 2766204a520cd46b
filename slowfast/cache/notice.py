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
    Yields whether a compile is expected. Each compile is announced once per process,
    keyed by :func:`compile_key`, so systems that share a kernel share its one line.
    """
    from .compiled import is_warm

    dispatchers = list(dispatchers)
    cold = cold or any(not is_warm(d) for d in dispatchers)
    key = compile_key(what, dispatchers)
    if cold and ENABLED and key not in _announced:
        _announced.add(key)
        tail = "cached for next time" if directory("numba") is not None else "not cached"
        print(f"slowfast: compiling {what} \N{EM DASH} {tail}", file=sys.stderr, flush=True)
    yield cold


def compile_key(what: str, dispatchers: Iterable[Any] = ()) -> str | tuple[str, ...]:
    """What a compile is, for announcing it once: the qualified names of the dispatchers'
    Python functions (a generated module's name carries the hash of its text), else
    ``what``."""
    names = [f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', repr(fn))}"
             for fn in (getattr(d, "py_func", d) for d in dispatchers)]
    return tuple(sorted(names)) if names else what


__all__ = ["ENABLED", "compile_key", "compiling"]
