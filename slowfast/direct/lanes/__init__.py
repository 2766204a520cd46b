"""Lock-step lanes: a direct-simulation driver of the kernel toolkit.

The driver (:mod:`.loop`) advances ``K`` members per thread side by side, their state in
a structure-of-arrays block (:mod:`.block`): the common event of every lane is one
branch-free, vectorised loop; any other event (sticking, corner repairs, a longer search,
samples) is done by the kernel's own scalar hooks, so members make the scalar kernel's
events (``docs/performance.md#lanes``).

A kernel gets lanes from a *lane hooks* module (``NF``, ``store``, ``load``, ``step``;
see :mod:`.loop`) named as ``lane_hooks`` in its
:class:`~slowfast.direct.kernels.Kernel`. ``simulate(..., lanes=K)`` runs it
(:func:`slowfast.direct.kernels.run_springy`).
"""

from __future__ import annotations

import importlib
import types

import numba
import numpy as np

from ...cache import compiling, generated_module, specialise
from ...errors import ParameterError
from ..toolkit import bind_names

#: the lanes driver template
LOOP = "slowfast.direct.lanes.loop"
#: lane widths the driver is compiled for
WIDTHS = (4, 8, 16)
#: the default lane width (measured: ``benchmarks/bench_lanes.py --widths``)
DEFAULT_WIDTH = 8
#: vector widths (bits) the lane steps may be compiled for, and the default (measured)
VECTOR_BITS = (256, 512)
DEFAULT_BITS = 512

_LOOPS: dict[tuple, types.ModuleType] = {}
#: last run's statistics: rounds, events done by the step, by the scalar hooks (one event
#: each), in the scalar loop (stretches where the lanes would idle, and the chunks' tails)
LAST_STATS = np.zeros(4)


def width_module(K: int, bits: int = DEFAULT_BITS) -> str:
    """Name of the generated module bound as ``width``: the lane width ``K`` and the
    vector width ``BITS`` the lane steps ask of LLVM."""
    if K not in WIDTHS:
        raise ParameterError(f"lane width must be one of {WIDTHS}, got {K!r}")
    if bits not in VECTOR_BITS:
        raise ParameterError(f"vector width must be one of {VECTOR_BITS} bits, got {bits!r}")
    text = (f'"""Lane and vector widths of the lanes driver."""\n\n'
            f"from slowfast.direct.lanes.block import PREFER_{bits} as prefer_vectors  # noqa: F401"
            f"\n\nK = {K}\nBITS = {bits}\n")
    return generated_module("lane_width", text).__name__


def _bind(module: str, given: dict[str, str]) -> str:
    names = bind_names(module)
    missing = names - set(given)
    if missing:
        raise ValueError(f"module {module} binds {sorted(missing)}")
    return specialise(module, {n: given[n] for n in names}).__name__ if names else module


def compile_lanes(hooks: str, lane_hooks: str, K: int = DEFAULT_WIDTH,
                  table: str | None = None, bits: int = DEFAULT_BITS) -> types.ModuleType:
    """The lanes driver bound to the scalar ``hooks``, the ``lane_hooks``, lane width ``K``
    and vector width ``bits``.

    ``table`` (from :func:`slowfast.direct.toolkit.table_module`) is bound as ``table``
    where a hooks module asks for it. Memoised per process, cached across processes.
    """
    key = (hooks, lane_hooks, K, table, bits)
    if key in _LOOPS:
        return _LOOPS[key]
    given = {"width": width_module(K, bits), **({"table": table} if table else {})}
    bound_hooks = _bind(hooks, given)
    bound_lanes = _bind(lane_hooks, {**given, "kernel": bound_hooks})
    importlib.import_module(bound_lanes)
    loop = specialise(LOOP, {"kernel": bound_hooks, "lanes": bound_lanes,
                             "width": given["width"]},
                      stem="lanes_" + lane_hooks.rsplit(".", 1)[-1])
    _LOOPS[key] = loop
    return loop


def run_lanes(hooks: str, lane_hooks: str, tab: tuple, opt: tuple, state0: np.ndarray,
              t_grid: np.ndarray, out: np.ndarray, tally: np.ndarray, K: int = DEFAULT_WIDTH,
              table: str | None = None, name: str | None = None,
              bits: int = DEFAULT_BITS) -> np.ndarray:
    """Run every member of ``state0`` through the lanes driver (as ``run_kernel`` does).

    Returns the statistics ``(rounds, events done by the step, by the scalar hooks one
    at a time, in the scalar loop)`` summed over the threads' chunks (also kept in
    :data:`LAST_STATS`).
    """
    n = state0.shape[0]
    chunks = max(1, min(numba.get_num_threads(), n // (2 * K)))
    stats = np.zeros((chunks, 4))
    entry = compile_lanes(hooks, lane_hooks, K, table, bits).run_members
    with compiling(f"the {name or hooks} lanes kernel (K = {K})", [entry]):
        entry(tab, opt, state0, t_grid, out, tally, stats)
    LAST_STATS[:] = stats.sum(axis=0)
    return LAST_STATS.copy()


# ---------------------------------------------------------------------- the kernels
def lane_width(kernel, K: int = DEFAULT_WIDTH, bits: int = DEFAULT_BITS) -> tuple[int, int]:
    """``(K, bits)`` checked for the :class:`~slowfast.direct.kernels.Kernel` ``kernel``,
    which must have lane hooks (:func:`slowfast.direct.kernels.with_lanes` lists them)."""
    if kernel.lane_hooks is None:
        raise ParameterError(f"no lanes version of the direct kernel {kernel.name!r}; use "
                             "lanes=None")
    width_module(K, bits)
    return K, bits


__all__ = ["DEFAULT_BITS", "DEFAULT_WIDTH", "LAST_STATS", "LOOP", "VECTOR_BITS", "WIDTHS",
           "compile_lanes", "lane_width", "run_lanes", "width_module"]
