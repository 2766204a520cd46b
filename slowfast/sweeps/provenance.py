"""Which code computed a stored task: slowfast's version and a fingerprint of its numerics.

Every task file records both (``slowfast_version``, ``slowfast_numerics``); the store
reuses a file only if its fingerprint is this code's (see :mod:`.store`).

Why a fingerprint and not the version alone: between releases (a checkout, an
editable install, a plugin being written) the version stays the same while the code
that produces the numbers changes. Why not a fingerprint of *all* the sources (the
compile cache's, :func:`slowfast.cache.location.fingerprint`): that would discard a
store of days of runs after an edit of the command line, the report's tables or
figures, or this store's own code, none of which changes a stored number. So the
fingerprint hashes every source file of slowfast and of the installed plugins except
the layers listed in :data:`NOT_NUMERICS`, which only plan, run, store or present
tasks (a task's inputs are in its key, so planning code cannot change what a given
task computes). The list is of what is known to be harmless; anything not on it,
including every new module, counts as numerics. A plugin's ``experiments.py``
declares which runs a reproduction makes and the published numbers, not how a run is
computed, and is left out for the same reason.

The version is recorded for the reader, not compared: a release that does not touch
the numerics keeps its stores. Neither covers numpy, numba or the machine: the same
code on another numba may differ in the last bits, which the bit-identity checks of
``docs/reliability.md`` are about, not the store.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from .. import __version__

#: paths under the slowfast package (a folder ends in "/") that cannot change what a task
#: computes: the command line and the Python API's argument checks and wrappers (no task
#: function lives there), file writing, sweep planning and running, the report, the
#: cache's bookkeeping (its code generation and memoisation do count)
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
        files = sorted(d.rglob("*.py")) if d.is_dir() else [d]
        for f in files:
            rel = f.relative_to(d).as_posix() if d.is_dir() else f.name
            if not _counts(rel, d == package):
                continue
            try:
                data = f.read_bytes()
            except OSError:
                continue
            # the path inside its package: a module moved to another folder is other code
            h.update(f"{d.name}/{rel}".encode() + b"\0")
            h.update(hashlib.sha256(data).digest())
    return h.hexdigest()[:16]


def code_attrs() -> dict[str, str]:
    """The attributes a task file records about the code that computed it."""
    return {"slowfast_version": __version__, "slowfast_numerics": numerics_fingerprint()}


__all__ = ["NOT_NUMERICS", "PLUGIN_NOT_NUMERICS", "code_attrs", "numerics_fingerprint"]
