"""Settings for a process of slowfast's own: a ``slowfast`` command, a compile-cache
worker (``python -m slowfast.api.cache``), a worker of a local dask cluster that slowfast
starts (:func:`dask_setup`, dask's preload hook), and (the collector only) the test
processes. Why: see docs/reference/cache.md. Library code never calls these: a
notebook's or a caller's process is theirs.
"""

from __future__ import annotations

import atexit
import gc
import importlib.abc
import importlib.machinery
import importlib.util
import sys
from pathlib import Path

#: The young generation's threshold (CPython's default: 700).
THRESHOLD = 50_000

_BLAS = "scipy.linalg.cython_blas"


def configure() -> None:
    """Both settings, for a command's or a worker's process: :func:`collect_less` and
    :func:`cheap_blas_probe`."""
    collect_less()
    cheap_blas_probe()


def dask_setup(worker: object) -> None:
    """dask's preload hook: a worker of a local cluster slowfast starts
    (:func:`slowfast.sweeps.runner.local_cluster`) is a process of its own."""
    configure()


def collect_less(at_exit: bool = True) -> None:
    """Collect the young generation every :data:`THRESHOLD` allocations instead of 700;
    with ``at_exit``, skip the interpreter's final collection (:func:`gc.freeze`)."""
    gc.set_threshold(THRESHOLD, 10, 10)
    if at_exit:
        # the final collection then skips what the process made: its memory goes back
        # whole at exit. Handlers registered later (dask, numba) run before this one,
        # earlier ones (logging) after it; none of them needs the collector
        atexit.register(gc.freeze)


def cheap_blas_probe() -> bool:
    """Load ``scipy.linalg.cython_blas`` on its own, so that numba's probe finds it
    without executing ``scipy.linalg``; ``True`` if done.

    A later ``import scipy.linalg`` runs the package as usual, and :class:`_Attach` then
    sets its ``cython_blas`` attribute (the import system sets it only for a submodule it
    loads itself). Nothing is done (``False``) where ``scipy.linalg`` or numba's probe has
    run already, or where anything is not as expected.
    """
    if _BLAS in sys.modules or "scipy.linalg" in sys.modules or "numba.np.arraymath" in sys.modules:
        return False
    try:
        spec = importlib.util.find_spec("scipy")
        folder = Path(spec.origin).parent / "linalg"
        path = next(p for s in importlib.machinery.EXTENSION_SUFFIXES
                    if (p := folder / f"cython_blas{s}").is_file())
        blas_spec = importlib.util.spec_from_file_location(_BLAS, path)
        module = importlib.util.module_from_spec(blas_spec)
        sys.modules[_BLAS] = module
        blas_spec.loader.exec_module(module)
    except Exception:
        sys.modules.pop(_BLAS, None)
        return False
    sys.meta_path.insert(0, _Attach())
    return True


class _Attach(importlib.abc.MetaPathFinder):
    """Finds ``scipy.linalg`` with the finders after it, and has its loader set the
    package's ``cython_blas`` attribute once the package has run; then steps aside."""

    def find_spec(self, name, path=None, target=None):
        if name != "scipy.linalg":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:
            return spec

        def exec_module(package, _run=spec.loader.exec_module):
            _run(package)
            package.cython_blas = sys.modules[_BLAS]

        spec.loader.exec_module = exec_module
        return spec
