"""Where the compile cache lives, and the fingerprint that keeps it fresh.

Layout::

    <root>/                       $SLOWFAST_CACHE_DIR, else the platform's user cache dir
        <generation>/             one per fingerprint (see :func:`fingerprint`)
            numba/                numba's object code for every slowfast jitted function
            modules/              generated source modules (laws of a system, kernels)
            data/                 pickled symbolic and tabulated results

Why a generation per fingerprint: numba checks a cached function against its *own*
source file only, and would miss a change in a callee in another file. The fingerprint
hashes the source of slowfast and every installed plugin with the numba, llvmlite,
numpy and Python versions, so any change starts a fresh generation. Older generations
are pruned (:data:`KEEP_GENERATIONS` most recently used are kept).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.metadata
import importlib.util
import os
import platform
import shutil
import sys
import time
from pathlib import Path

#: environment variable that moves the cache
ENV_DIR = "SLOWFAST_CACHE_DIR"
#: environment variable that switches the persistent cache off ("0", "off", "no")
ENV_ENABLE = "SLOWFAST_CACHE"
#: generations kept when a new one starts (the newest by last use)...
KEEP_GENERATIONS = 4
#: ...and none used within this many seconds is ever removed (a long sweep, or another
#: checkout, may still be using it; tests start processes with other plugin sets)
MIN_IDLE_S = 7 * 24 * 3600.0
_STAMP = "last-used"
SUBDIRS = ("numba", "modules", "data")


def root() -> Path:
    """The cache's root directory (not created here)."""
    if env := os.environ.get(ENV_DIR):
        return Path(env).expanduser()
    import platformdirs

    return Path(platformdirs.user_cache_dir("slowfast", appauthor=False))


def enabled() -> bool:
    """False when ``SLOWFAST_CACHE`` says off (everything then compiles in memory)."""
    return os.environ.get(ENV_ENABLE, "1").strip().lower() not in ("0", "off", "no", "false")


def _package_dirs() -> list[Path]:
    """Source folders whose code can end up in compiled kernels: slowfast and its plugins."""
    dirs = [Path(__file__).resolve().parents[1]]
    try:
        eps = importlib.metadata.entry_points(group="slowfast.plugins")
    except Exception:  # pragma: no cover - broken metadata: fingerprint slowfast alone
        eps = ()
    for ep in eps:
        try:
            spec = importlib.util.find_spec(ep.value.split(":")[0].split(".")[0])
        except (ImportError, ValueError):
            continue
        if spec is None:
            continue
        if spec.submodule_search_locations:
            dirs.extend(Path(p).resolve() for p in spec.submodule_search_locations)
        elif spec.origin and spec.origin.endswith(".py"):
            dirs.append(Path(spec.origin).resolve())
    return list(dict.fromkeys(dirs))


def _version(dist: str) -> str:
    """An installed package's version from its metadata (importing numba would slow
    commands that compile nothing)."""
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "absent"


@functools.lru_cache(maxsize=1)
def fingerprint() -> str:
    """Hash of every slowfast and plugin source file and of the compiler stack."""
    h = hashlib.sha256()
    for part in (sys.version, platform.machine(), *map(_version, ("numba", "llvmlite", "numpy"))):
        h.update(part.encode() + b"\0")
    # sorted: entry points come in the order of sys.path, which differs between a pytest
    # worker and the `slowfast cache warm` process that warmed the cache for it
    for d in sorted(_package_dirs()):
        for f in sorted(d.rglob("*.py")) if d.is_dir() else [d]:
            if "__pycache__" not in f.parts:
                with contextlib.suppress(OSError):  # an unreadable file does not count
                    h.update(f.name.encode() + hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()


def generation() -> Path:
    """This fingerprint's folder (not created here)."""
    return root() / fingerprint()[:16]


def touch_generation(path: Path) -> None:
    """Mark ``path`` as used now and prune the least recently used other generations."""
    stamp = path / _STAMP
    first = not stamp.exists()
    stamp.write_text(f"{time.time():.0f}\n")
    if first:
        prune(keep=KEEP_GENERATIONS, current=path)


def _last_used(gen: Path) -> float:
    try:
        return (gen / _STAMP).stat().st_mtime
    except OSError:
        return 0.0


def generations() -> list[Path]:
    """Every generation folder under the root, most recently used first."""
    r = root()
    if not r.is_dir():
        return []
    gens = [p for p in r.iterdir() if p.is_dir() and any((p / s).is_dir() for s in SUBDIRS)]
    return sorted(gens, key=_last_used, reverse=True)


def prune(keep: int, current: Path | None = None, min_idle_s: float = MIN_IDLE_S
          ) -> list[Path]:
    """Remove generations beyond the ``keep`` most recently used that have been idle for
    ``min_idle_s`` (never ``current``)."""
    now = time.time()
    gens = [g for g in generations() if g != current][max(keep - (current is not None), 0):]
    removed = [g for g in gens if now - _last_used(g) >= min_idle_s]
    for g in removed:
        shutil.rmtree(g, ignore_errors=True)
    return removed


def size(path: Path) -> tuple[int, int]:
    """``(files, bytes)`` under ``path``."""
    n = b = 0
    for f in path.rglob("*") if path.exists() else ():
        if f.is_file():
            n += 1
            with contextlib.suppress(OSError):
                b += f.stat().st_size
    return n, b


__all__ = ["ENV_DIR", "ENV_ENABLE", "KEEP_GENERATIONS", "enabled", "fingerprint", "generation",
           "generations", "prune", "root", "size", "touch_generation"]
