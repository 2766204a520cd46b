"""Persistent compile cache: jitted code (:func:`jit`), generated modules
(:func:`generated_module`, :func:`specialise`) and slow results (:func:`memo`), per machine.

Where: ``$SLOWFAST_CACHE_DIR``, else the platform's user cache folder;
``SLOWFAST_CACHE=0`` compiles everything in memory (docs/reference/environment.md).
Entries live in a folder per fingerprint of the sources and compiler versions
(:mod:`.location`), so a stale entry is never used.
"""

from __future__ import annotations

import importlib
import shutil
from typing import Any

from . import location

#: public names and the submodule each comes from (imported on first use: numba loads
#: only when something is compiled, so ``slowfast list`` never pays for it)
_LAZY = {"jit": "compiled", "cache_stats": "compiled", "describe": "results", "key": "results",
         "memo": "results", "stored": "results", "generated_module": "modules",
         "module_arrays": "modules", "specialise": "modules", "compiling": "notice",
         "warn_once": "state"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def info() -> dict[str, Any]:
    """Location, fingerprint and size of the cache, per generation and kind."""
    root = location.root()
    current = location.generation()
    gens = [{"path": str(g), "current": g == current,
             **{sub: dict(zip(("files", "bytes"), location.size(g / sub), strict=True))
                for sub in location.SUBDIRS}} for g in location.generations()]
    files, size = location.size(root)
    return {"root": str(root), "enabled": location.enabled(),
            "fingerprint": location.fingerprint(), "current": str(current),
            "generations": gens, "files": files, "bytes": size}


def clear() -> dict[str, Any]:
    """Remove every generation under the root; returns what was removed."""
    before = info()
    for g in location.generations():
        shutil.rmtree(g, ignore_errors=True)
    return {"root": before["root"], "removed_files": before["files"],
            "removed_bytes": before["bytes"]}


__all__ = ["cache_stats", "clear", "compiling", "describe", "generated_module", "info", "jit",
           "key", "memo", "module_arrays", "specialise", "stored", "warn_once"]
