"""Results of slow pure computations (sympy derivations, quadrature), kept on disk.

:func:`memo` keys a result by a hash of its inputs (:func:`describe`); the generation
folder already separates code versions (:mod:`.location`). Each file is
``sha256(payload) + payload``, so a corrupt file is reported once and recomputed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import pickle
from collections.abc import Callable
from typing import Any, TypeVar

from .state import atomic_write, directory, warn_once

T = TypeVar("T")


def describe(obj: Any) -> str:
    """A canonical text for descriptions: dataclasses, sympy expressions, numbers, names.

    Sympy objects by ``srepr`` (assumptions included), dataclasses field by field,
    callables by qualified name: the same in every process.
    """
    import sympy as sp

    if isinstance(obj, sp.Basic):
        return sp.srepr(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        inner = ", ".join(f"{f.name}={describe(getattr(obj, f.name))}"
                          for f in dataclasses.fields(obj))
        return f"{type(obj).__module__}.{type(obj).__qualname__}({inner})"
    if isinstance(obj, (list, tuple)):
        return "(" + ", ".join(describe(x) for x in obj) + ",)"
    if isinstance(obj, dict):
        return "{" + ", ".join(f"{describe(k)}: {describe(v)}"
                               for k, v in sorted(obj.items(), key=lambda kv: repr(kv[0]))) + "}"
    if isinstance(obj, float):
        return repr(float(obj))
    if obj is None or isinstance(obj, (bool, int, str)):
        return repr(obj)
    if callable(obj):
        return f"<{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', '?')}>"
    return repr(obj)


def key(*parts: Any) -> str:
    """A hex digest of :func:`describe` of ``parts``."""
    return hashlib.sha256(describe(parts).encode()).hexdigest()[:32]


def _path(kind: str, parts: tuple):
    folder = directory("data")
    return None if folder is None else folder / f"{kind}-{key(kind, *parts)}.pkl"


def stored(kind: str, parts: tuple) -> bool:
    """Is there an entry for ``kind`` and ``parts`` (not checked for corruption)?"""
    path = _path(kind, parts)
    return path is not None and path.is_file()


def memo(kind: str, parts: tuple, build: Callable[[], T]) -> T:
    """``build()``, or its stored value for the same ``kind`` and ``parts``."""
    path = _path(kind, parts)
    if path is None:
        return build()
    try:
        raw = path.read_bytes()
    except OSError:
        raw = None
    if raw is not None:
        digest, payload = raw[:32], raw[32:]
        if hashlib.sha256(payload).digest() == digest:
            try:
                return pickle.loads(payload)
            except Exception as exc:  # e.g. a class that moved: recompute
                warn_once(f"ignoring an unreadable cache entry {path.name} ({exc})")
        else:
            warn_once(f"ignoring a corrupt cache entry {path.name}; recomputing")
    value = build()
    try:
        payload = pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
        atomic_write(path, hashlib.sha256(payload).digest() + payload)
    except Exception as exc:  # unpicklable, or the disk is full: the result stands
        warn_once(f"cannot store {kind} in the compile cache ({type(exc).__name__}: {exc})")
    return value


__all__ = ["describe", "key", "memo", "stored"]
