"""Running members with the checking build (Python side).

:func:`checked_member` runs one member of one table with one kernel, every invariant
checked after every event, and returns what the checks found (:class:`MemberResult`).

The framework runs a registered kernel (:func:`slowfast.direct.kernels.run_springy`) by
handing each hooks module to a *build*; the checking build, :func:`checked_run_kernel`,
binds the same hooks into the same event loop with the check hooks (:mod:`.hooks`)
around them. So every registered kernel is fuzzed through its own record, shape check
and generic fallback, exactly as it runs. Driven kernels alike
(:func:`checked_run_driven`, :mod:`.driven_hooks`, :func:`checked_driven_member`), the
wall moved as a motion the caller builds (``motion_of``).
"""

from __future__ import annotations

import contextlib
import functools
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from ...cache import compiling, specialise
from ...errors import ParameterError
from .. import kernels as kn
from .. import toolkit as tk
from ..toolkit import driven as dk
from ..toolkit.driver import HARMONIC_WALL
from ..toolkit.records import COUNTERS
from ..walls import Smooth
from .records import (
    EPS,
    KINDS,
    V_ABORT,
    CheckTable,
    DrivenCheckTable,
    new_buffer,
    read_buffer,
    read_trace,
)

#: ``motion_of(k, y_b, v_b) -> motion``: the prescribed wall a driven checked member runs
#: against (a :mod:`slowfast.driven.motion` motion; built by the layer above)
MotionOf = Callable[[float, float, float], object]
#: the check hooks template
CHECK_HOOKS = "slowfast.direct.stress.hooks"
#: the driven check hooks template
DRIVEN_CHECK_HOOKS = "slowfast.direct.stress.driven_hooks"


@dataclass(frozen=True)
class Tolerances:
    """What counts as a violation (lengths in the table's units, energies relative).

    ``tol``: a crossing of the bar or a wall deeper than this (the kernels accept a bar
    root within 1e-12 and repair corners within 1e-13); ``tol_x``: the bar's ends and the
    throat's edges are not judged within this of them; ``tol_pos``: the event's position
    against the independent propagation, plus ``checks.FLIGHT_ULPS`` roundings of the
    flight's length; energy: ``|E - E0|/E0 <= EPS (e0 + e1 sqrt(n))`` after ``n`` events
    (``docs/reliability.md`` derives ``e0`` and ``e1``).
    """

    tol: float = 1e-10
    tol_x: float = 1e-9
    tol_pos: float = 1e-10
    e0: float = 64.0
    e1: float = 8.0

    def as_dict(self) -> dict:
        return asdict(self)


class NotCheckableError(ParameterError):
    """The kernel cannot be run in its checking build: nothing was checked."""


@dataclass
class _Context:
    packed: object
    t_end: float
    tol: Tolerances
    trace: int
    runs: list = field(default_factory=list)


_CTX: list[_Context] = []


def _bound_hooks(hooks: str, tmod: str, wall: str) -> str:
    names = tk.bind_names(hooks)
    if not names:
        return hooks
    given = {"table": tmod, "wall": wall}
    if not names <= set(given):
        raise NotCheckableError(f"hooks module {hooks} binds {sorted(names)}: the checking build "
                                f"binds only {sorted(given)}")
    return specialise(hooks, {n: given[n] for n in names}).__name__


def check_loop(hooks: str, packed, table: str | None = None, wall: str | None = None,
               template: str = CHECK_HOOKS):
    """The checking build of kernel ``hooks`` for table ``packed`` (compiled, cached).

    ``table``: the module the kernel's hooks are bound to (default
    :func:`~slowfast.direct.toolkit.table_module`); ``wall``: the slow wall's module
    (default the harmonic spring); ``template``: the check hooks (:data:`DRIVEN_CHECK_HOOKS`
    around a driven kernel). The check hooks read the table at run time, so a kernel whose
    record carries the :data:`~slowfast.direct.toolkit.FIELDS` compiles once for all tables.
    """
    wall = wall or HARMONIC_WALL
    inner = _bound_hooks(hooks, table or tk.table_module(packed), wall)
    return tk.compile_kernel(template, table=tk.table_module(packed, runtime=True),
                             bindings={"inner": inner, "wall": wall})


def _run_checked(driven: bool, hooks, tab, opt, state0, t_grid, out, tally, table, name,
                 wall) -> None:
    """Both checking builds: one member per call of the loop's per-member function, each
    with its own check record and trace buffer, its findings kept in the context."""
    caller = "checked_run_driven" if driven else "checked_run_kernel"
    if not _CTX:
        raise RuntimeError(f"{caller} outside slowfast.direct.stress.checking()")
    ctx = _CTX[-1]
    if all(hasattr(tab, f) for f in tk.FIELDS.split()):
        table = tk.table_module(ctx.packed, runtime=True)  # one build for every table
    loop = check_loop(hooks, ctx.packed, table, wall, DRIVEN_CHECK_HOOKS if driven else CHECK_HOOKS)
    options = tk.loop_options(opt)
    record, extra = (DrivenCheckTable, harmonic_wall(opt)) if driven else (CheckTable, ())
    label = f"{name or hooks}:driven" if driven else name or hooks
    what = f"the checking build of the {name or hooks} {'driven' if driven else 'direct'} kernel"
    for i in range(state0.shape[0]):
        ctab = _check_table(record, ctx, tab, extra, springy=not driven)
        st, o, tl = map(np.ascontiguousarray, (state0[i:i + 1], out[:, i:i + 1], tally[i:i + 1]))
        with compiling(what, [loop.member]):
            loop.member(0, ctab, *options, st, t_grid, o, tl)
        out[:, i:i + 1], tally[i:i + 1] = o, tl
        ctx.runs.append((label, ctab.buf))


def checked_run_kernel(hooks, tab, opt, state0, t_grid, out, tally, table=None, name=None,
                       wall=None):
    """The checking build (a :data:`slowfast.direct.kernels.Build`, in place of
    :func:`slowfast.direct.toolkit.run_kernel`), inside :func:`checking`."""
    _run_checked(False, hooks, tab, opt, state0, t_grid, out, tally, table, name, wall)


def _check_table(record, ctx, tab, extra=(), springy=True):
    g = tk.generic_table(ctx.packed)
    t = ctx.tol
    wall = getattr(ctx.packed, "wall", None)
    # the general wall's U' for the independent propagation; the harmonic spring: none
    uc = np.array(wall.dU if springy and isinstance(wall, Smooth) else (), dtype=np.float64)
    return record(float(tab.k), int(tab.d), tab, g.xmin, g.xmax, g.rest, g.two, g.has_gap,
                  g.gh, g.gc, g.gx, float(ctx.t_end), t.tol, t.tol_x, t.tol_pos, EPS * t.e0,
                  EPS * t.e1, int(ctx.trace), new_buffer(ctx.trace), uc,
                  *tk.fields(ctx.packed), *extra)


def harmonic_wall(run) -> tuple[float, float, float, float]:
    """``(k, a, amplitude, max |y''|)`` of a driven run's wall, which must be harmonic
    (``y'' = -k (y - a)``): the independent propagation follows such a wall only."""
    if not run.wk > 0.0:
        raise NotCheckableError("the driven checking build follows a harmonic wall only "
                                "(y = a + b cos(w t) + c sin(w t)); this motion is not one")
    k, a = float(run.wk), float(run.wa)
    amp = math.sqrt((run.Y0 - a) ** 2 + run.V0 ** 2 / k) * (1.0 + 1e-12)
    return k, a, amp, k * amp


def checked_run_driven(hooks, tab, run, state0, t_grid, out, tally, table=None, name=None,
                       wall=None):
    """The driven checking build (a :data:`slowfast.direct.kernels.Build`), inside
    :func:`checking`: the driven check hooks around the kernel's own."""
    _run_checked(True, hooks, tab, run, state0, t_grid, out, tally, table, name, wall)


@contextlib.contextmanager
def checking(packed, t_end: float, tol: Tolerances, trace: int = 0):
    """The context the checking builds run in (the table, the tolerances, and what each
    checked member found); nothing outside it changes."""
    ctx = _Context(packed, t_end, tol, trace)
    _CTX.append(ctx)
    try:
        yield ctx
    finally:
        _CTX.pop()


@dataclass
class MemberResult:
    """What one checked member did and what the checks found."""

    kernel: str  # the hooks that actually ran ("generic" for a specialised kernel's fallback)
    counters: dict
    checks: dict
    violations: dict
    t_end: float
    max_violation: float  # the kernel's own measure of its repairs (TALLY.max_violation)
    trace: list
    capped: bool = False  # ended at its event limit after time advanced (campaign.capped)

    @property
    def events(self) -> int:
        c = self.counters
        return (c["bar_collisions"] + c["wall_events"] + c["arc_events"] + c["disk_events"]
                + c["gap_events"])

    @property
    def n_violations(self) -> int:
        return sum(self.violations.values())


def checked_member(packed, kernel: str, m: float, state, t_end: float, max_events: float,
                   tol: Tolerances = Tolerances(), trace: int = 0) -> MemberResult:
    """Run one member (``state = (y_b, v_b, x, y, v_x, v_y)``) to ``t_end`` with every
    invariant checked after every event (at most ``max_events`` events: beyond, the
    member is aborted, which counts as an ``abort`` violation)."""
    opt = tk.Options(float(m), False, float(max_events))
    state0 = np.ascontiguousarray(np.asarray(state, float).reshape(1, 6))
    run = functools.partial(kn.run_springy, kn.get(kernel), packed, opt, state0,
                            build=checked_run_kernel)
    return _checked(run, 3, packed, kernel, COUNTERS, t_end, max_events, tol, trace)


def _checked(run, rows, packed, kernel, counters, t_end, max_events, tol, trace
             ) -> MemberResult:
    """``run(t_grid, out, tally)`` of one member to ``t_end`` inside :func:`checking`, and
    what its checks found."""
    t_grid = np.array([0.0, float(t_end)])
    out = np.empty((rows, 1, 2))
    tally = tk.new_tally(1)
    with checking(packed, t_end, tol, trace) as ctx:
        run(t_grid, out, tally)
    if not ctx.runs:  # a build that ran no member (nothing to judge)
        raise NotCheckableError(f"the {kernel!r} direct kernel ran no member in its checking "
                                "build")
    ran, buf = ctx.runs[-1]
    checks = read_buffer(buf)
    viol = dict(checks.pop("violations"))
    if tally["abort"][0]:
        viol["abort"] += 1
        if checks["first_kind"] is None:
            checks["first_kind"] = KINDS[V_ABORT]
            checks["first_event"] = float(max_events)
    mv = float(tally["max_violation"][0])
    return MemberResult(ran, {n: int(tally[f][0]) for n, f in counters.items()}, checks, viol,
                        float(t_end), mv if math.isfinite(mv) else math.inf,
                        read_trace(buf, trace))


def checked_driven_member(packed, kernel: str, m: float, state, t_end: float,
                          max_events: float, tol: Tolerances = Tolerances(),
                          trace: int = 0, *, motion_of: MotionOf | None = None
                          ) -> MemberResult:
    """:func:`checked_member` for a driven kernel (``"generic"`` or ``"<name>:driven"``):
    the wall moved as ``motion_of(k, y_b, v_b)`` gives from the state's ``(y_b, v_b)``
    (e.g. ``slowfast.driven.motion.free_bar_motion``), the particle from ``(x, y, v_x,
    v_y)``. ``m`` only names the mass the state was drawn for."""
    if motion_of is None:
        raise ParameterError("a driven checking build needs the wall's motion: pass "
                             "motion_of (e.g. slowfast.driven.motion.free_bar_motion)")
    st = np.asarray(state, float)
    mo = motion_of(float(packed.k), float(st[0]), float(st[1]))
    run = dk.driven_run(mo, max(float(t_end), 1e-300), None, float(max_events))
    state0 = np.ascontiguousarray(st[2:].reshape(1, 4))
    go = functools.partial(kn.run_prescribed, kn.get(kernel.removesuffix(":driven")), packed,
                           run, dk.wall_module(mo), state0, build=checked_run_driven)
    return _checked(go, 2, packed, kernel, dk.DRIVEN_COUNTERS, t_end, max_events, tol, trace)


__all__ = ["CHECK_HOOKS", "DRIVEN_CHECK_HOOKS", "EPS", "MemberResult", "MotionOf",
           "NotCheckableError", "Tolerances", "check_loop", "checked_driven_member",
           "checked_member", "checked_run_driven", "checked_run_kernel", "checking",
           "harmonic_wall"]
