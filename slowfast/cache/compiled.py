"""``jit``: numba's ``njit`` with slowfast's persistent, guarded cache.

A jitted function compiles once per machine and :func:`~.location.fingerprint`; later
processes load the object code. Why not plain ``njit(cache=True)``:

* the object code goes to this generation's ``numba`` folder (numba's own cache is
  keyed on the function's file alone, and would serve a kernel whose callee changed);
* an unreadable entry is reported once, removed and recompiled; an unwritable cache is
  reported once and switched off for that function (numba would raise);
* processes that need the same function at once compile it once: the first locks its
  entry while it compiles, the others wait and load it (a sweep's workers, test workers).

Numba cannot cache functions that take jitted functions as *arguments*; pass them as
module globals (a generated module, :mod:`.modules`) or as ``cfunc`` values.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Callable, Iterator
from typing import Any

import numba
from numba.core import sigutils
from numba.core.compiler_lock import global_compiler_lock

try:
    import fcntl
except ImportError:  # not POSIX: concurrent processes may compile the same function twice
    fcntl = None

from .inlining import patched
from .state import directory, warn_once

patched()  # numba's inliner without its redundant IR copies (.inlining)

_lock = threading.Lock()
#: every dispatcher made here, for ``slowfast cache info`` and tests
DISPATCHERS: list[Any] = []


def jit(fn: Callable | None = None, **options: Any) -> Any:
    """``numba.njit(**options)`` with the persistent cache; usable bare or with options.

    ``cache=False`` among the options compiles in memory only (for functions that
    close over per-call data).
    """
    if fn is None:
        return lambda f: jit(f, **options)
    where = directory("numba") if options.pop("cache", True) else None
    if where is None:
        disp = numba.njit(**options)(fn)
    else:
        with _lock:
            old = numba.config.CACHE_DIR
            numba.config.CACHE_DIR = str(where)
            try:
                disp = numba.njit(cache=True, **options)(fn)
            except RuntimeError as exc:  # no locator for this function's file
                warn_once(f"cannot cache {fn.__qualname__}: {exc}")
                disp = numba.njit(**options)(fn)
            finally:
                numba.config.CACHE_DIR = old
        _guard(disp)
    DISPATCHERS.append(disp)
    return disp


def _guard(disp: Any) -> None:
    """Make a bad cache entry or an unwritable cache a warning, never an exception."""
    cache = getattr(disp, "_cache", None)
    if cache is None or not hasattr(cache, "load_overload"):
        return
    load, save = cache.load_overload, cache.save_overload
    name = getattr(disp, "__qualname__", repr(disp))

    def load_overload(sig, target_context):
        try:
            return load(sig, target_context)
        except Exception as exc:
            warn_once(f"ignoring an unreadable compile-cache entry for {name} "
                      f"({type(exc).__name__}: {exc}); recompiling", "unreadable entry")
            with contextlib.suppress(AttributeError, OSError):
                os.unlink(cache._cache_file._index_path)
            return None

    def save_overload(sig, data):
        try:
            save(sig, data)
        except Exception as exc:
            warn_once(f"cannot write the compile cache for {name} "
                      f"({type(exc).__name__}: {exc}); compiling in memory", "unwritable")
            cache.disable()

    cache.load_overload = load_overload
    cache.save_overload = save_overload
    _compile_once(disp)


def _compile_once(disp: Any) -> None:
    """Compile under a file lock on the function's cache entry: another process needing it
    meanwhile waits, then loads it. Taken inside numba's (reentrant) compiler lock and from
    caller to callee (callees compile inside their callers), so nothing can deadlock."""
    path = index_path(disp)
    if fcntl is None or path is None:
        return
    compile_ = disp.compile

    def compile(sig):
        with global_compiler_lock:
            if tuple(sigutils.normalize_signature(sig)[0]) in disp.overloads:
                return compile_(sig)
            with _entry_lock(path + ".lock"):
                return compile_(sig)

    disp.compile = compile


@contextlib.contextmanager
def _entry_lock(path: str) -> Iterator[None]:
    with contextlib.ExitStack() as held:  # closing the file releases the lock
        with contextlib.suppress(OSError):  # a read-only cache, a filesystem without locks
            fcntl.flock(held.enter_context(open(path, "a")), fcntl.LOCK_EX)
        yield


def cache_stats(disp: Any) -> tuple[int, int]:
    """``(hits, misses)`` of a dispatcher's persistent cache in this process."""
    st = disp.stats
    return sum(st.cache_hits.values()), sum(st.cache_misses.values())


def index_path(disp: Any) -> str | None:
    """Path of the numba index file of ``disp`` (None if it is not cached)."""
    cache = getattr(disp, "_cache", None)
    try:
        return cache._cache_file._index_path
    except AttributeError:
        return None


def is_warm(disp: Any) -> bool:
    """Does ``disp`` have compiled code, in memory or in a fresh cache index?"""
    if disp.signatures:
        return True
    cache = getattr(disp, "_cache", None)
    try:
        return bool(cache._cache_file._load_index())
    except Exception:
        return False


__all__ = ["DISPATCHERS", "cache_stats", "index_path", "is_warm", "jit"]
