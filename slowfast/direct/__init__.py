"""Direct event-driven simulation of springy billiards (no averaging).

``geometry`` describes tables as data, ``toolkit`` holds the compiled event loop and
the numerics every kernel shares (public: specialised kernels are written on it),
``engine`` validates, draws ensembles and returns
:class:`~slowfast.analysis.samples.Samples`.
"""

import importlib

#: where each public name lives: imported on first use, so that ``slowfast.direct.kernels``
#: (which plugins import when they load) and the tables import no numba
_LAZY = {**dict.fromkeys(("initial_states", "register_kernel", "run_ensemble", "simulate",
                          "system_table"), "engine"),
         **dict.fromkeys(("Arc", "Bar", "Disk", "Segment", "SlidingGap", "Table"), "geometry")}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    try:  # a submodule, as ``import slowfast.direct`` made them attributes before
        return importlib.import_module(f"{__name__}.{name}")
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = ["Arc", "Bar", "Disk", "Segment", "SlidingGap", "Table", "initial_states",
           "register_kernel", "run_ensemble", "simulate", "system_table"]
