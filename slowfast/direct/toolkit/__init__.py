"""The direct-simulation kernel toolkit: one event loop, named records, shared numerics.

Every direct kernel -- the generic one, the plugins' specialised ones, yours --
runs the same compiled event loop (:mod:`.loop`). The loop owns what all of them
share: per-run and per-member constants, the samples on the time grid (the exact
free motion between events, the energy drift), the event limit, counters and
diagnostics, and the parallel loop over members. A kernel supplies only what is
special to its tables, as four jitted *hooks* in one module::

    setup(tab, run, mem, P) -> S                           # the kernel's own state
    next_event(tab, run, mem, P, S, tally) -> (ev, P, S)   # when, and what, comes next
    apply(tab, run, mem, P, S, ev, tally) -> (P, S)        # move there and apply it
    finish(tab, run, mem, P, S, ev, tally, t_end) -> None  # the last, partial stretch

``tab`` is the kernel's table record (a named tuple of numbers, at least ``k`` and ``d``),
``run`` a :class:`Run`, ``mem`` a :class:`Member`, ``P`` the shared :class:`Motion`,
``S`` and ``ev`` the kernel's own named tuples (``ev.dt``: the time to the event),
``tally`` the member's :data:`TALLY` record. Hooks return new records (named tuples stay
in registers). The physics is shared: :mod:`.numerics` (bar motion, root search,
collision law, sticking) and :mod:`.obstacles` (segments, arcs, disks). The slow wall is
a bound module (``import wall  # slowfast: bind``, :func:`wall_module`):
:mod:`.wall_harmonic` or :mod:`.wall_smooth`.

:func:`compile_kernel` binds a hooks module into the loop and caches the compiled code
across processes; :func:`run_kernel` runs it. A hooks module that reads the table's walls
or gap puts ``import table  # slowfast: bind`` in it and is then a template, bound to
:func:`table_module` and never imported as itself (so it uses absolute imports, and its
Python side, which validates the table and raises
:class:`~slowfast.errors.ParameterError`, lives in another module). See
``docs/toolkit.md`` for the contracts and a worked example.
"""

from . import obstacles
from .driver import (
    HOOKS,
    LOOP,
    NO_GAP,
    bind_names,
    compile_kernel,
    loop_options,
    run_kernel,
    split_members,
    table_module,
    wall_consts,
    wall_module,
)
from .numerics import (
    DITHER,
    INF,
    MAX_ITER,
    NEAR,
    STICK_DT,
    TOL,
    abort_samples,
    advance_bar,
    bar_bounds,
    bar_hit,
    bar_hit_rounded,
    bar_range,
    collide,
    collide_c,
    energy,
    first_root,
    first_root_b,
    first_root_inline,
    impulse,
    member_start,
    rot,
    run_constants,
    separation_time,
    sticking_end,
    sticking_event,
)
from .records import (
    ARC,
    BOUNDARY,
    COUNTERS,
    DIAGNOSTICS,
    DISK,
    EV_ARC,
    EV_BAR,
    EV_DISK,
    EV_EXIT,
    EV_GAP,
    EV_NONE,
    EV_SEG,
    EV_SEP,
    EV_USER,
    SEGMENT,
    TALLY,
    Member,
    Motion,
    Options,
    Run,
    new_tally,
)
from .tables import GENERIC, GenericTable, generic_table
from .views import FIELDS, fields

__all__ = [
    "ARC", "BOUNDARY", "COUNTERS", "DIAGNOSTICS", "DISK", "DITHER", "EV_ARC", "EV_BAR",
    "EV_DISK", "EV_EXIT", "EV_GAP", "EV_NONE", "EV_SEG", "EV_SEP", "EV_USER", "GENERIC",
    "HOOKS", "INF", "LOOP", "MAX_ITER", "NEAR", "NO_GAP", "SEGMENT", "STICK_DT", "TALLY", "TOL",
    "FIELDS", "GenericTable", "Member", "Motion", "Options", "Run", "abort_samples",
    "advance_bar", "bar_bounds", "bar_hit", "bar_hit_rounded", "bar_range",
    "bind_names", "collide", "collide_c", "compile_kernel", "loop_options", "energy", "first_root",
    "fields", "first_root_b", "first_root_inline", "generic_table", "impulse",
    "member_start", "new_tally", "obstacles", "rot", "run_constants",
    "run_kernel", "separation_time", "split_members", "sticking_end",
    "sticking_event", "table_module", "wall_consts", "wall_module"
]
