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
``tally`` the member's :data:`TALLY` record (``tally.wall += 1``). Hooks return new
records (named tuples are immutable and stay in registers). The physics is shared:
:mod:`.numerics` (bar motion, the conservative root search, the collision law,
sticking episodes) and :mod:`.obstacles` (segments, arcs, disks: hitting times,
reflections, corner repair; one module per kind) -- use them and a kernel's contract
is the generic kernel's. The slow wall (the bar's motion in the description's
potential) is a bound module too (``import wall  # slowfast: bind``, :func:`wall_module`):
:mod:`.wall_harmonic` for a quadratic ``U``, :mod:`.wall_smooth` for any other polynomial
well; the loop and the generic kernel call only its contract (``docs/toolkit.md``).

:func:`compile_kernel` binds a hooks module into the loop and caches the compiled
code across processes; :func:`run_kernel` runs it. A kernel that reads the table's
walls (``table.segments(tab)``, ``table.arcs(tab)``, ``table.disks(tab)``) or its gap
(``table.half_width(y, tab)``) puts ``import table  # slowfast: bind`` in its hooks
module, which is then a template: copied with that line bound to the table's
module (:func:`table_module`: the walls compiled in as constants, one compile per
table, the fastest), never imported as itself (so it uses absolute imports, and its
Python side lives in another module). A kernel whose record also carries the
:data:`FIELDS` (values from :func:`fields`) and that reads the table only through the
bound module's functions (``table.segments(tab)``, ``table.arcs(tab)``,
``table.disks(tab)``, ``table.half_width(y, tab)``) can also be bound to
``table_module(packed, runtime=True)``, which reads the same from the record at run
time and is shared by every table (the checking builds do this). The Python side validates
the table and builds the record, raising :class:`~slowfast.errors.ParameterError`
that names what does not fit. See ``docs/toolkit.md`` for a worked example.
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
