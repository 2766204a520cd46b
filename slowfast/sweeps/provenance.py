"""Which code computed a stored task: slowfast's version and a fingerprint of its numerics.

Every task file records both (``slowfast_version``, ``slowfast_numerics``); the store
reuses a file only if its fingerprint is this code's (see :mod:`.store`).

Not the version alone: between releases (a checkout, a plugin being written) the code
that produces the numbers changes while the version stays. Not a fingerprint of *all*
the sources (the compile cache's): that would discard days of stored runs after an edit
of the command line or a figure. So the fingerprint hashes every source file of
slowfast and the installed plugins except the layers in :data:`NOT_NUMERICS`, which only
plan, run, store or present tasks (a task's inputs are in its key), and plugins'
``experiments.py`` (which runs to make, not how). Anything not listed, every new module
included, counts as numerics.

The version is recorded for the reader, not compared. Neither covers numpy, numba or
the machine (last-bit differences are what ``docs/reliability.md`` checks).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
from pathlib import Path

from .. import __version__

#: paths under the slowfast package (a folder ends in "/") that cannot change what a task
#: computes (the cache's code generation and memoisation do count)
NOT_NUMERICS = (
    "cli/", "api/", "io/", "arguments.py", "errors.py", "__main__.py", "own_process.py",
    "testing.py",
    "sweeps/__init__.py", "sweeps/provenance.py", "sweeps/runner.py", "sweeps/store.py",
    "sweeps/tasks.py",
    "report/__init__.py", "report/aggregate.py", "report/compare.py", "report/figures.py",
    "report/markdown.py", "report/plan.py", "report/portrait.py", "report/scan.py",
    "cache/location.py", "cache/notice.py", "cache/state.py",
)
#: plugin modules that declare experiments, not numerics
PLUGIN_NOT_NUMERICS = ("experiments.py",)


def _counts(rel: str, in_slowfast: bool) -> bool:
    if "__pycache__/" in rel:
        return False
    if not in_slowfast:
        return Path(rel).name not in PLUGIN_NOT_NUMERICS
    return not any(rel == p or (p.endswith("/") and rel.startswith(p)) for p in NOT_NUMERICS)


@functools.lru_cache(maxsize=1)
def numerics_fingerprint() -> str:
    """16 hex digits hashing the numerics sources of slowfast and its plugins."""
    from ..cache.location import _package_dirs

    package = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for d in sorted(_package_dirs()):
        for f in sorted(d.rglob("*.py")) if d.is_dir() else [d]:
            rel = f.relative_to(d).as_posix() if d.is_dir() else f.name
            if not _counts(rel, d == package):
                continue
            with contextlib.suppress(OSError):  # an unreadable file is left out
                digest = hashlib.sha256(f.read_bytes()).digest()
                # the path inside its package: a module moved to another folder is other code
                h.update(f"{d.name}/{rel}".encode() + b"\0")
                h.update(digest)
    return h.hexdigest()[:16]


def code_attrs() -> dict[str, str]:
    """The attributes a task file records about the code that computed it."""
    return {"slowfast_version": __version__, "slowfast_numerics": numerics_fingerprint()}


__all__ = ["NOT_NUMERICS", "PLUGIN_NOT_NUMERICS", "code_attrs", "numerics_fingerprint"]
