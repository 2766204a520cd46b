"""slowfast: slow-fast Hamiltonian systems whose fast part is not ergodic.

The calls a notebook needs (:mod:`slowfast.api`: :func:`system`, :func:`derive`,
:func:`model_runs`, :func:`direct_runs`, :func:`compare`, :func:`open_results`, ...) are
here at the top level, imported on first use, so that ``import slowfast`` (and every
``slowfast`` command) starts without loading numba, sympy, xarray or dask. The layers
beneath (spec, symbolic, model, direct, analysis, api, cli): docs/architecture.md.
"""

from __future__ import annotations

import importlib
from typing import Any

from .hookspecs import hookimpl

__version__ = "0.1.0"  # the one version source (pyproject.toml reads it)

#: Public names and the module that defines each; imported by :func:`__getattr__`. A new
#: public name is added here and to ``slowfast.api.__all__``.
_LAZY = {name: "slowfast.api" for name in (
    "BoundSystem", "Comparison", "Derived", "DriveSet", "Replay", "Reproduction", "RunSet", "Scan",
    "compare", "derive", "direct_runs", "drive_runs", "drive_theory", "model_runs", "open_results",
    "replay_reproducer", "reproduce", "scan", "stress", "system", "systems", "warm_cache")}

__all__ = ["__version__", "hookimpl", *sorted(_LAZY)]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value  # later lookups skip this function
        return value
    raise AttributeError(f"module 'slowfast' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
