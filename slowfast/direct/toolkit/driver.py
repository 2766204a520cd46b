"""Compiling and running toolkit kernels (Python side).

A kernel is a *hooks module* (see :mod:`slowfast.direct.toolkit`). :func:`compile_kernel`
binds it into the shared event loop :mod:`.loop` with :func:`slowfast.cache.specialise`,
so numba inlines the hooks, and the compiled loop is cached across processes. A hooks
module with ``import table  # slowfast: bind`` is specialised first with the module
:func:`table_module` makes for the table. Walls are not arrays in the record, because an
array travelling through inlined hooks is reference-counted at every event
(``docs/toolkit.md``).
"""

from __future__ import annotations

import importlib
import inspect
import math
import re
import sys
import textwrap
import types
from collections.abc import Callable, Mapping

import numpy as np

from ...cache import compiling, generated_module, specialise
from ...cache.modules import template_source
from ...errors import ParameterError
from ...threads import run_members

#: the event-loop template every kernel is bound into
LOOP = "slowfast.direct.toolkit.loop"
#: ``half_width`` of a table without a sliding gap
NO_GAP = "slowfast.direct.toolkit.no_gap"
#: the slow wall bound as ``wall`` unless a kernel names another (:func:`wall_module`)
HARMONIC_WALL = "slowfast.direct.toolkit.wall_harmonic"
#: the functions a hooks module must define
HOOKS = ("setup", "next_event", "apply", "finish")

_BIND = re.compile(r"^\s*import\s+(\w+)\s*#\s*slowfast:\s*bind\s*$", re.MULTILINE)
_KERNELS: dict[tuple, types.ModuleType] = {}
_TABLE_FNS: dict[int, tuple[object, str]] = {}


def bind_names(module: str) -> set[str]:
    """The names module ``module`` leaves to be bound (``import NAME  # slowfast: bind``)."""
    return set(_BIND.findall(template_source(module)))


def compile_kernel(hooks: str, table: str | None = None,
                   bindings: Mapping[str, str] | None = None) -> types.ModuleType:
    """The event loop bound to the hooks module ``hooks``: a module with ``run_members``.

    ``table`` (a module name, from :func:`table_module`) is bound as ``table`` if the
    hooks module asks for it; ``bindings`` gives any other names it binds. ``wall`` (in
    ``bindings``, :func:`wall_module`; default the harmonic wall) is bound into the loop and
    into hooks that bind it. Memoised per process; the compiled code is cached across
    processes under a hash of the generated text and data. Raises ``ValueError`` if a
    name to bind or a hook is missing.
    """
    key = (hooks, table, tuple(sorted((bindings or {}).items())))
    if key in _KERNELS:
        return _KERNELS[key]
    names = bind_names(hooks)
    given = {"wall": HARMONIC_WALL, **({"table": table} if table else {}), **(bindings or {})}
    missing = names - set(given)
    if missing:
        raise ValueError(f"hooks module {hooks} binds {sorted(missing)}: pass the table's "
                         "module (table_module) or the other names in bindings")
    # a template is copied with its names bound; a plain hooks module is used as it is
    bound = specialise(hooks, {n: given[n] for n in names}).__name__ if names else hooks
    mod = importlib.import_module(bound)
    needs = (*HOOKS, *importlib.import_module(given["wall"]).HOOKS)
    absent = [h for h in needs if not hasattr(mod, h)]
    if absent:
        raise ValueError(f"hooks module {hooks} does not define {absent} (needs {list(needs)} "
                         f"on the wall {given['wall']})")
    loop = specialise(LOOP, {"kernel": bound, "wall": given["wall"]},
                      stem="loop_" + hooks.rsplit(".", 1)[-1])
    _KERNELS[key] = loop
    return loop


def run_kernel(hooks: str, tab: tuple, opt: tuple, state0: np.ndarray, t_grid: np.ndarray,
               out: np.ndarray, tally: np.ndarray, table: str | None = None,
               name: str | None = None, wall: str | None = None) -> None:
    """Run every member of ``state0`` with the kernel ``hooks`` on table record ``tab``.

    ``table``: the table's module, if the hooks bind it; ``wall``: the slow wall's module
    (:func:`wall_module` or :func:`.driven.wall_module`, default the harmonic spring).
    ``opt``: an :class:`~.records.Options` on a springy wall, the
    :class:`~.records.DrivenRun` on a prescribed one. A cold kernel is announced on stderr
    as ``name`` (default: the hooks module) before it compiles.
    """
    entry = compile_kernel(hooks, table, {"wall": wall} if wall else None).run_members
    opt, consts = loop_options(opt)
    what = "driven" if hasattr(opt, "mp") else "direct"
    with compiling(f"the {name or hooks} {what} kernel", [entry]):
        run_members(entry, state0.shape[0], tab, opt, consts, state0, t_grid, out, tally)


def loop_options(opt: tuple) -> tuple[tuple, np.ndarray]:
    """``(opt, consts)`` as the loop takes them: the wall's run-time constants (a prescribed
    motion's ``opt.mp``, a tuple; the general wall's ``opt.consts``) as an array: one
    compiled loop serves a family's motions of any length (a tuple's length would be part
    of the compiled signature)."""
    mp = getattr(opt, "mp", None)
    if mp is not None:
        return opt._replace(mp=0.0), np.array(mp, dtype=np.float64)
    consts = getattr(opt, "consts", None)
    if consts is None:
        return opt, _NO_CONSTS
    return opt._replace(consts=None), np.ascontiguousarray(consts, dtype=np.float64)


_NO_CONSTS = np.zeros(0)


def split_members(ok: np.ndarray, fast: Callable, slow: Callable, state0: np.ndarray,
                  out: np.ndarray, tally: np.ndarray) -> None:
    """Members where ``ok`` run with ``fast(state0, out, tally)``, the others with ``slow``.

    For a specialised kernel whose shape cannot hold some members: they run with the
    generic kernel.
    """
    if ok.all():
        fast(state0, out, tally)
        return
    for mask, fn in ((ok, fast), (~ok, slow)):
        idx = np.flatnonzero(mask)
        if len(idx) == 0:
            continue
        # contiguous copies: a strided array would compile the kernel a second time
        o, tl = np.ascontiguousarray(out[:, idx]), np.ascontiguousarray(tally[idx])
        fn(np.ascontiguousarray(state0[idx]), o, tl)
        out[:, idx], tally[idx] = o, tl


# ---------------------------------------------------------------------- the table's module
_HEADER = ('"""The walls and functions of one table, bound into direct kernels (generated by '
           'slowfast.direct.toolkit; do not edit)."""\n\n'
           "from slowfast.cache import jit, module_arrays  # noqa: F401\n\n"
           "globals().update(module_arrays(__file__))  # SEGS, ARCS, DISKS\n\n")


def table_module(packed, runtime: bool = False) -> str:
    """Name of the module a kernel binds as ``table`` for the packed table ``packed``.

    Hooks read the table through ``segments(tab)``, ``arcs(tab)``, ``disks(tab)`` (the
    wall arrays of :meth:`~slowfast.direct.geometry.Table.pack`) and ``half_width(y,
    tab)`` (the sliding gap's opening), ``tab`` being the kernel's table record.

    * ``runtime=False``: walls and gap parameters compiled in as constants (also held as
      ``SEGS``, ``ARCS``, ``DISKS``): the fastest code, one compile per table.
    * ``runtime=True``: read from the record at run time (it must carry the
      :data:`~slowfast.direct.toolkit.FIELDS`): one compile per gap function, as the
      checking builds (:mod:`slowfast.direct.stress`) use.

    The gap's function is imported where it is a module-level jitted function (as
    :func:`slowfast.symbolic.codegen.njit` makes), else its source is copied (a
    ``sympy.lambdify`` function of ``math`` names); otherwise :class:`ParameterError`.
    """
    gap = packed.gap
    n = len(gap.args) if gap is not None else 0
    fn = _gap_source(gap.half_width) if gap is not None else f"from {NO_GAP} import _gap\n"
    if runtime:
        args = "".join(f", a[{i}]" for i in range(n))
        text = (_RUNTIME_HEADER + fn + "\n\n@jit(inline=\"always\")\ndef half_width(y, tab):\n"
                f"    a = gap_args(tab, {n})\n    return _gap(y{args})\n")
        return generated_module("table", text).__name__
    args = "".join(f", {float(v)!r}" for v in (gap.args if gap is not None else ()))
    text = (_HEADER + fn + "\n\n@jit(inline=\"always\")\ndef half_width(y, tab=None):\n"
            f"    return _gap(y{args})\n" + _CONSTANT_WALLS)
    arrays = {"SEGS": packed.segs, "ARCS": packed.arcs, "DISKS": packed.disks}
    return generated_module("table", text, arrays).__name__


def wall_module(packed) -> str:
    """Name of the module a kernel binds as ``wall`` for the slow wall of ``packed``:
    :mod:`.wall_harmonic` for the spring (and a table without a wall, which runs only
    frozen), else :mod:`.wall_smooth` bound to the potential's degree
    (:meth:`slowfast.direct.walls.Smooth.module`; coefficients: :func:`wall_consts`)."""
    w = getattr(packed, "wall", None)
    return HARMONIC_WALL if w is None or w.kind == "harmonic" else w.module()


def wall_consts(packed) -> np.ndarray | None:
    """The run-time constants of ``packed``'s slow wall (:attr:`~.records.Options.consts`):
    the general wall's packed potential, None for the spring."""
    w = getattr(packed, "wall", None)
    return None if w is None or w.kind == "harmonic" else w.consts()


_CONSTANT_WALLS = "".join(f"""

@jit(inline="always")
def {fn}(tab=None):
    return {arr}
""" for fn, arr in (("segments", "SEGS"), ("arcs", "ARCS"), ("disks", "DISKS")))

_RUNTIME_HEADER = ('"""The functions of a table read at run time, bound into direct kernels '
                   '(generated by slowfast.direct.toolkit; do not edit)."""\n\n'
                   "from slowfast.cache import jit  # noqa: F401\n"
                   "from slowfast.direct.toolkit.views import (  # noqa: F401\n"
                   "    arcs, disks, gap_args, segments)\n")


def _gap_source(hw) -> str:
    """Source that defines ``_gap``, the gap's function ``hw`` (imported, or copied)."""
    hit = _TABLE_FNS.get(id(hw))
    if hit is None or hit[0] is not hw:
        hit = (hw, _half_width_source(hw))
        _TABLE_FNS[id(hw)] = hit
    return hit[1]


def _half_width_source(hw) -> str:
    py = getattr(hw, "py_func", None)
    if py is None:
        raise ParameterError("SlidingGap.half_width must be a numba-jitted function")
    mod, name = getattr(py, "__module__", None), py.__name__
    if mod and "<" not in py.__qualname__ and getattr(sys.modules.get(mod), name, None) is hw:
        return f"from {mod} import {name} as _gap  # noqa: E402\n"
    try:
        src = textwrap.dedent(inspect.getsource(py))
    except (OSError, TypeError) as exc:
        raise ParameterError(_NOT_BINDABLE) from exc
    lines = [ln for ln in src.splitlines() if not ln.lstrip().startswith("@")]
    body = re.sub(r"^def\s+\w+\(", "def _gap(", "\n".join(lines), count=1)
    text = ("from math import *  # noqa: E402, F403 - sympy's math printer\n"
            "from slowfast.cache import jit  # noqa: E402\n\n\n@jit\n" + body + "\n")
    # a copy is only right if it computes the same: check it in plain Python
    nargs = len(inspect.signature(py).parameters)
    ns: dict = {}
    exec(compile(text.replace("@jit\n", ""), "<half_width>", "exec"), ns)  # noqa: S102
    rng = np.random.default_rng(0)
    for yy in np.linspace(-3.0, 3.0, 25):
        xs = (float(yy), *rng.uniform(-2.0, 2.0, nargs - 1))
        a, b = ns["_gap"](*xs), py(*xs)
        if not (a == b or (math.isnan(a) and math.isnan(b))):
            raise ParameterError(_NOT_BINDABLE)
    return text


_NOT_BINDABLE = ("SlidingGap.half_width must be a jitted function defined at module level "
                 "(e.g. slowfast.symbolic.codegen.njit) so that kernels can import it")

__all__ = ["HARMONIC_WALL", "HOOKS", "LOOP", "NO_GAP", "bind_names",
           "compile_kernel", "loop_options", "run_kernel", "split_members", "table_module",
           "wall_consts", "wall_module"]
