"""Direct kernels as records: what a plugin registers, and how the framework runs it.

A plugin registers a :class:`Kernel` through its ``slowfast_direct_kernels(register)``
hook; the framework runs it (:func:`run_springy`, :func:`run_prescribed`): it builds the
record, puts the states in the kernel's frame, sends the members the shape cannot hold to
the generic kernel (:data:`GENERIC`), binds the table's module where the hooks ask for it,
and hands each hooks module to a *build*: the production event loop
(:func:`slowfast.direct.toolkit.run_kernel`), the lanes driver with ``lanes=``, or the
checking build of ``slowfast stress`` (:mod:`slowfast.direct.stress.runner`). A kernel's
code never chooses its build, so every registered kernel is checked exactly as it runs.
See ``docs/toolkit.md``, "Writing a kernel".

This module imports no numba until a kernel runs.
"""

from __future__ import annotations

import contextlib
import functools
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError, PluginError

#: the springy walls every kernel is written for (the spring's exact rotation)
HARMONIC = "harmonic"
#: a ``walls`` entry meaning every wall (the generic kernel)
ANY_WALL = "any"

#: ``build(hooks, record, opt, state0, t_grid, out, tally, table, name, wall)``: runs members
#: with a hooks module on any wall (the signature of :func:`slowfast.direct.toolkit.run_kernel`)
Build = Callable[..., None]


@dataclass(frozen=True)
class Kernel:
    """A direct kernel for tables of one shape.

    ``name``: what ``Table.kernel`` asks for; ``hooks``: the springy hooks module.
    ``table_record(packed) -> record``: the named tuple its hooks read (fields ``k`` and
    ``d`` at least), or :class:`~slowfast.errors.ParameterError` naming what does not fit.
    ``check_shape(packed, record, reach) -> mask``: per member, whether the shape holds a
    bar reaching ``|y_b| <= reach``; the others run with the generic kernel (``None``: all
    fit). ``frame(packed, record, x, v_x) -> (x, v_x) | None``: the members in the kernel's
    own frame (``None``: the table's). ``walls``: the springy walls the hooks are written
    for (another wall runs the generic kernel). ``driven_hooks``, ``driven_harmonic_hooks``
    (a wall moving as one harmonic): hooks for a prescribed wall (``None``: the generic
    driven kernel, resp. ``driven_hooks``); ``driven_record(packed, run) -> record`` (``None``:
    ``table_record``). ``lane_hooks``: for :mod:`slowfast.direct.lanes` (``None``: none).

    Every callable may also be ``"module:name"``, imported on first use, so that loading a
    plugin imports none of its kernel code.
    """

    name: str
    hooks: str
    table_record: Callable[[Any], tuple] | str
    check_shape: Callable[[Any, tuple, np.ndarray], np.ndarray] | str | None = None
    walls: tuple[str, ...] = (HARMONIC,)
    frame: Callable[[Any, tuple, np.ndarray, np.ndarray], tuple] | str | None = None
    driven_hooks: str | None = None
    driven_harmonic_hooks: str | None = None
    driven_record: Callable[[Any, Any], tuple] | str | None = None
    lane_hooks: str | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name and ":" not in self.name):
            raise ParameterError(f"a direct kernel's name must be a non-empty string without "
                                 f"':', got {self.name!r}")
        if not (isinstance(self.hooks, str) and self.hooks):
            raise ParameterError(f"direct kernel {self.name!r}: hooks must name a module")
        if isinstance(self.walls, str) or not all(isinstance(w, str) for w in self.walls):
            raise ParameterError(f"direct kernel {self.name!r}: walls must be a tuple of "
                                 "wall names")

    def supports(self, wall: str) -> bool:
        """Whether the springy hooks are written for the slow wall ``wall``."""
        return ANY_WALL in self.walls or wall in self.walls

    def record(self, packed) -> tuple:
        """The table record of ``packed`` (:class:`ParameterError` if it has another shape)."""
        return _resolve(self.table_record)(packed)

    def driven_table(self, packed, run) -> tuple:
        """The driven hooks' record of ``packed`` for the motion of ``run``."""
        return (self.record(packed) if self.driven_record is None
                else _resolve(self.driven_record)(packed, run))


def _resolve(ref):
    """A callable, or the one ``"module:name"`` names."""
    if not isinstance(ref, str):
        return ref
    module, _, attr = ref.partition(":")
    return getattr(importlib.import_module(module), attr)


#: the generic kernel: every wall, arc, disk and gap of any table after every event
GENERIC = Kernel("generic", "slowfast.direct.toolkit.generic",
                 "slowfast.direct.toolkit:generic_table", walls=(ANY_WALL,),
                 driven_hooks="slowfast.direct.toolkit.generic",
                 driven_record="slowfast.direct.toolkit.driven:driven_table")


# ---------------------------------------------------------------------- running one
def bar_reach(state0: np.ndarray, m: float, k: float) -> np.ndarray:
    """The largest ``|y_b|`` each member's bar can reach with all its energy (springy states
    ``(y_b, v_b, x, y, v_x, v_y)``, a harmonic spring ``k``; relative margins of 1e-9 on the
    energy and on the reach)."""
    Y, V, vx, vy = state0[:, 0], state0[:, 1], state0[:, 4], state0[:, 5]
    E2 = (V**2 + k * Y**2 + m * (vx**2 + vy**2)) * (1.0 + 1e-9)
    return np.sqrt(E2 / k) * (1.0 + 1e-9) if k > 0 else np.abs(Y)


def _table_for(hooks: str, packed) -> str | None:
    """The table's module where ``hooks`` binds ``table`` (else nothing to bind)."""
    from .toolkit import bind_names, table_module

    return table_module(packed) if "table" in bind_names(hooks) else None


def _in_frame(kernel: Kernel, packed, tab, state0: np.ndarray, ix: int, ivx: int):
    """``state0`` in the kernel's frame (a copy where that is not the table's)."""
    moved = None if kernel.frame is None else _resolve(kernel.frame)(
        packed, tab, state0[:, ix], state0[:, ivx])
    if moved is None:
        return state0
    state0 = state0.copy()
    state0[:, ix], state0[:, ivx] = moved
    return state0


def run_springy(kernel: Kernel, packed, opt: tuple, state0: np.ndarray, t_grid: np.ndarray,
                out: np.ndarray, tally: np.ndarray, *, lanes: tuple[int, int] | None = None,
                build: Build | None = None) -> None:
    """Run every member of ``state0`` (rows ``(y_b, v_b, x, y, v_x, v_y)``) with ``kernel``
    on ``packed``, filling ``out`` and ``tally`` as :func:`slowfast.direct.simulate`
    describes.

    ``build``: how a hooks module runs (default the production event loop); ``lanes =
    (K, bits)``: the kernel's lanes version. A kernel not written for the table's slow wall
    (``Kernel.walls``) leaves every member to the generic kernel.
    """
    if not kernel.supports(getattr(packed, "wall_kind", None) or HARMONIC):
        kernel = GENERIC
    _run(kernel, packed, opt, None, state0, t_grid, out, tally, lanes, build)


def run_prescribed(kernel: Kernel, packed, run, wall: str, state0: np.ndarray,
                   t_grid: np.ndarray, out: np.ndarray, tally: np.ndarray, *,
                   build: Build | None = None) -> None:
    """Run every member of ``state0`` (rows ``(x, y, v_x, v_y)``) with ``kernel``'s driven
    hooks, the table's bar moved as the motion of ``run`` prescribes (``wall``: its wall
    module, :func:`slowfast.direct.toolkit.driven.wall_module`); a kernel without driven
    hooks runs the generic kernel."""
    _run(kernel if kernel.driven_hooks is not None else GENERIC, packed, run, wall, state0,
         t_grid, out, tally, None, build)


def _run(kernel: Kernel, packed, opt, wall: str | None, state0, t_grid, out, tally, lanes,
         build) -> None:
    """The one body of :func:`run_springy` (``wall`` None: the table's own slow wall) and
    :func:`run_prescribed` (``wall``: the prescribed wall's module, ``opt`` its run)."""
    from .toolkit import run_kernel, split_members, wall_consts, wall_module

    driven = wall is not None
    if not driven:
        opt = opt._replace(consts=wall_consts(packed))

    def parts(k: Kernel) -> tuple[str, tuple]:
        if not driven:
            return k.hooks, k.record(packed)
        if opt.wk > 0.0 and k.driven_harmonic_hooks is not None:
            return k.driven_harmonic_hooks, k.driven_table(packed, opt)
        return k.driven_hooks, k.driven_table(packed, opt)

    fast = scalar = build or run_kernel
    if lanes is not None:
        if kernel.lane_hooks is None:
            raise ParameterError(f"no lanes version of the direct kernel {kernel.name!r}; "
                                 "use lanes=None")
        from .lanes import run_lanes

        K, bits = lanes

        def fast(hooks, tab, opt, st, t_grid, o, tl, table, name, wall):
            run_lanes(hooks, kernel.lane_hooks, tab, opt, st, t_grid, o, tl, K, table,
                      name=name, bits=bits)

    hooks, tab = parts(kernel)
    # a springy state's (x, v_x) are its columns 2 and 4, a prescribed one's 0 and 2
    state0 = _in_frame(kernel, packed, tab, state0, *((0, 2) if driven else (2, 4)))
    # the specialised springy kernels are written for the harmonic spring, the loop's default
    own_wall = wall if driven else (wall_module(packed) if kernel is GENERIC else None)
    table = _table_for(hooks, packed)

    def own(st, o, tl):
        fast(hooks, tab, opt, st, t_grid, o, tl, table, kernel.name, own_wall)

    if kernel.check_shape is None:
        own(state0, out, tally)
        return
    reach = np.full(state0.shape[0], float(opt.A)) if driven else bar_reach(state0, opt.m, tab.k)
    ok = np.asarray(_resolve(kernel.check_shape)(packed, tab, reach), bool)

    def generic(st, o, tl):
        g_hooks, g_tab = parts(GENERIC)
        scalar(g_hooks, g_tab, opt, st, t_grid, o, tl, _table_for(g_hooks, packed),
               GENERIC.name, wall or wall_module(packed))

    split_members(ok, own, generic, state0, out, tally)


def driven_kernel(name: str | None) -> tuple[str, Callable[..., None]]:
    """``(label, fn)`` of the driven kernel for a table whose kernel is ``name``: that
    kernel's driven hooks where it has them (``label`` ``"<name>:driven"``), else the generic
    driven kernel (``"generic"``; ``name="generic"`` forces it). ``fn(packed, run, wall,
    state0, t_grid, out, tally)`` runs it (:func:`run_prescribed`)."""
    own = GENERIC
    if name and name != "generic":
        with contextlib.suppress(ParameterError):
            own = get(name)
    kernel = own if own.driven_hooks is not None else GENERIC
    return ("generic" if kernel is GENERIC else f"{kernel.name}:driven"), functools.partial(
        run_prescribed, kernel)


def simulate_driven(table, motion, state0: np.ndarray, t_grid: np.ndarray, *,
                    stop_ratio: float | None = None, max_events: float = 1e15,
                    kernel: str | None = None, t_max: float | None = None):
    """Exact event-driven motion of independent members with the table's bar moved as
    ``motion`` prescribes, sampled at ``t_grid``: ``(E_p, W, counters, diagnostics,
    kernel label)`` with ``E_p``, ``W`` arrays (members x times; NaN after a stop).

    ``kernel``: ``None`` for the table's (its driven hooks, else generic),
    ``"generic"`` to force the generic one.
    """
    from .toolkit import new_tally
    from .toolkit.driven import check_state, driven_run, tally_summary, wall_module

    state0 = check_state(state0)
    t_grid = np.ascontiguousarray(np.asarray(t_grid, dtype=np.float64))
    if t_grid.ndim != 1 or t_grid.size == 0 or t_grid[0] < 0 or np.any(np.diff(t_grid) < 0):
        raise ParameterError("t_grid must be a non-empty, non-negative, non-decreasing 1-d "
                             "array")
    run = driven_run(motion, t_max if t_max is not None else float(t_grid[-1]), stop_ratio,
                     max_events)
    name, fn = driven_kernel("generic" if kernel == "generic" else (kernel or table.kernel))
    n = state0.shape[0]
    out = np.empty((2, n, t_grid.size))
    tally = new_tally(n)
    fn(table.pack(), run, wall_module(motion), state0, t_grid, out, tally)
    counters, diagnostics = tally_summary(tally)
    return out[0], out[1], counters, diagnostics, name


# ---------------------------------------------------------------------- the registry
KERNELS: dict[str, Kernel] = {"generic": GENERIC}
_NOT_KERNELS: dict[str, str] = {}
_PLUGINS_LOADED = False


def register(kernel: Kernel) -> None:
    """Make ``kernel`` available to tables whose ``kernel`` is ``kernel.name``."""
    if not isinstance(kernel, Kernel):
        raise ParameterError(f"register a slowfast.direct.kernels.Kernel, not "
                             f"{type(kernel).__name__}")
    if KERNELS.get(kernel.name, kernel) != kernel:
        raise ParameterError(f"a different direct kernel is already registered as "
                             f"{kernel.name!r}")
    KERNELS[kernel.name] = kernel


def _load_plugin_kernels() -> None:
    """Add the kernels of the plugins' ``slowfast_direct_kernels`` hooks (once per process;
    explicitly registered kernels win over plugin ones of the same name)."""
    global _PLUGINS_LOADED
    if _PLUGINS_LOADED:
        return
    _PLUGINS_LOADED = True
    from ..plugins import registry

    reg = registry()
    for name, kernel in reg.direct_kernels.items():
        if isinstance(kernel, Kernel):
            KERNELS.setdefault(name, kernel)
        else:  # the registry holds what a hook registered; only a Kernel can run
            _NOT_KERNELS[name] = type(kernel).__name__


def get(name: str) -> Kernel:
    """The kernel registered as ``name``, looking at the plugins' hooks if needed."""
    if name not in KERNELS:
        _load_plugin_kernels()
    if name in _NOT_KERNELS:
        raise PluginError(f"direct kernel {name!r} was registered as a {_NOT_KERNELS[name]}, "
                          "not a slowfast.direct.kernels.Kernel")
    if name not in KERNELS:
        raise ParameterError(f"unknown direct kernel {name!r}; known: {sorted(KERNELS)} "
                             "(is the plugin that provides it installed? kernel='generic' "
                             "runs any table)")
    return KERNELS[name]


def lane_parts(name: str, packed) -> tuple[str, str, tuple, str | None]:
    """``(scalar hooks, lane hooks, table record, table module)`` of the registered kernel
    ``name`` on ``packed`` (what the lanes checks bind, :mod:`slowfast.direct.lanes.checks`)."""
    from .lanes import lane_width

    kernel = get(name)
    lane_width(kernel)
    return kernel.hooks, kernel.lane_hooks, kernel.record(packed), _table_for(kernel.hooks, packed)


def with_lanes() -> list[str]:
    """Names of the registered kernels that have a lanes version."""
    _load_plugin_kernels()
    return sorted(n for n, k in KERNELS.items() if k.lane_hooks is not None)


__all__ = ["ANY_WALL", "GENERIC", "HARMONIC", "KERNELS", "Build", "Kernel", "bar_reach",
           "driven_kernel", "get", "lane_parts",
           "register", "run_prescribed", "run_springy", "simulate_driven", "with_lanes"]
