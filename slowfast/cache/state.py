"""Whether the persistent cache can be used in this process, and where.

The cache is an optimisation, never a requirement: a root that cannot be created or
written gives one warning (once per process) and everything compiles in memory.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import tempfile
from pathlib import Path

from . import location

_warned: set[str] = set()


def warn_once(message: str, kind: str | None = None) -> None:
    """One line on stderr, the first time ``kind`` (default: the message) comes up."""
    if (kind := kind or message) not in _warned:
        _warned.add(kind)
        print(f"slowfast: warning: {message}", file=sys.stderr)


@functools.lru_cache(maxsize=1)
def _generation() -> Path | None:
    if not location.enabled():
        return None
    gen = location.generation()
    try:
        for sub in location.SUBDIRS:
            (gen / sub).mkdir(parents=True, exist_ok=True)
        # writable? (a read-only or full disk fails here, not in the middle of a compile)
        with tempfile.NamedTemporaryFile(dir=gen / "data", prefix=".probe-"):
            pass
        location.touch_generation(gen)
    except OSError as exc:
        warn_once(f"compile cache at {gen} is unusable ({exc.strerror or exc}); "
                  "compiling in memory")
        return None
    return gen


def directory(kind: str) -> Path | None:
    """``numba``, ``modules`` or ``data`` folder of this generation, or None (no cache)."""
    gen = _generation()
    return None if gen is None else gen / kind


def reset() -> None:
    """Forget the checks above (tests that move the cache with the environment)."""
    _generation.cache_clear()
    location.fingerprint.cache_clear()
    _warned.clear()


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the whole new one.

    A temporary file in the same folder, then :func:`os.replace`: concurrent writers of
    the same content both succeed; a failure removes the temporary file.
    """
    # the folder may have been cleared meanwhile (`slowfast cache clear` during a sweep)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


__all__ = ["atomic_write", "directory", "reset", "warn_once"]
