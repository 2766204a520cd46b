"""The check hooks: a kernel's own hooks wrapped with the invariant checks (a template).

Bound by :func:`slowfast.direct.stress.runner.check_loop` with ``inner`` (the checked
kernel's hooks) and ``table``, then into the toolkit's own event loop: a separate
specialisation, so production kernels carry no check and checked ones run exactly their
production hooks. Its record is :class:`~slowfast.direct.stress.records.CheckTable`, its
state :class:`~slowfast.direct.stress.records.Shadow`.

After the kernel's ``next_event``: the flight to the event is propagated independently
and the bar gap scanned along it (:func:`.numerics.flight`, the bar by
:func:`.numerics.bar_at`), and a crossing of the gap's line is judged against
``half_width``. After ``apply``: no NaN, time not decreasing (no stall), the position
against the propagation, inside the walls, on the particle's side of the bar, the
general wall's bar against its independent integration, and the energy (the wall's
own) within the bound. Every finding goes to the check buffer ``tab.buf``.
"""

import inner  # slowfast: bind
import table  # slowfast: bind
import wall  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.stress import checks as ck
from slowfast.direct.stress import numerics as cn
from slowfast.direct.stress.records import I_WORST_POS, V_SHADOW, Shadow

_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")


@_hook
def walls(tab):
    """The table's wall arrays (read at run time: the check hooks are bound so)."""
    return table.segments(tab), table.arcs(tab), table.disks(tab)


@_hook
def setup(tab, run, mem, P):
    """The kernel's own state, the shadow's start and the initial state's checks."""
    Si = inner.setup(tab.inner, run, mem, P)
    segs, arcs, disks = walls(tab)
    side, side_ok = ck.initial_side(tab.buf, segs, arcs, disks, tab, P.x, P.y, P.Y)
    return Shadow(Si, P.x, P.vx, side, side_ok, P.x, P.y, P.vx, P.vy, False, 0.0, P.t)


@_hook
def next_event(tab, run, mem, P, S, tally):
    """The kernel's next event, and the flight to it checked."""
    ev, P, Si = inner.next_event(tab.inner, run, mem, P, S.inner, tally)
    segs, arcs, disks = walls(tab)
    kk = run.ks if P.stuck else run.k
    Yt, Vt = cn.bar_at(P.Y, P.V, wall.force(kk), tab.ucoef, P.t - P.t_ref)
    px, py, pvx, pvy, side, side_ok, ok, tg, xg, ybg = ck.flight_to_event(
        tab.buf, segs, arcs, disks, tab, P, S, ev.dt, Yt, Vt, wall.force(run.k), mem.M2, mem.A,
        tab.rest)
    if tg >= 0.0:
        ck.check_throat(tab.buf, tab, S.nev + 1.0, xg, table.half_width(ybg, tab))
    return ev, P, Shadow(Si, S.sx, S.svx, side, side_ok, px, py, pvx, pvy, ok, S.nev,
                         S.t_prev)


@_hook
def apply(tab, run, mem, P, S, ev, tally):
    """The kernel's event, then the checks at the event point."""
    P2, Si = inner.apply(tab.inner, run, mem, P, S.inner, ev, tally)
    segs, arcs, disks = walls(tab)
    kk = run.ks if P2.stuck else run.k
    Yt, Vt = cn.bar_at(P2.Y, P2.V, wall.force(kk), tab.ucoef, P2.t - P2.t_ref)
    w = table.half_width(Yt, tab) if tab.has_gap else 0.0
    nev, x, vx, side, side_ok = ck.at_event(tab.buf, segs, arcs, disks, tab, P2, S, ev.dt,
                                            Yt, Vt, w, tally)
    Yw, Vw = Yt, Vt
    if tab.ucoef.shape[0] > 0:  # the general wall: its bar against the independent one
        Yw, Vw = wall.advance(P2.Y, P2.V, kk, P2.t - P2.t_ref)
        err = max(abs(Yw - Yt), abs(Vw - Vt))
        ck.worst(tab.buf, I_WORST_POS, err)
        if not err <= tab.tol_pos:
            ck.violate(tab.buf, V_SHADOW, nev, err)
    vyE = Vw if P2.stuck else P2.vy
    E, _ = wall.energy(Yw, Vw, P2.vx, vyE, run.k, run.m, tab.d)
    # relative to the energy above the least potential the bar reaches: E0 in a well (U >=
    # 0 = U(rest)); where a linear U falls below 0, E0 - U_min (E2max = 2 (E0 - U_min)):
    # the events round terms of that size
    scale = mem.E0 if 0.5 * mem.E2max <= mem.E0 * (1.0 + 2e-9) else 0.5 * mem.E2max
    ck.check_energy(tab.buf, tab, nev, (E - mem.E0) / scale)
    # the shadow follows the kernel
    return P2, Shadow(Si, x, vx, side, side_ok, x, P2.y, vx, P2.vy, False, nev, P2.t)


@_hook
def finish(tab, run, mem, P, S, ev, tally, t_end):
    """The kernel's own last stretch."""
    inner.finish(tab.inner, run, mem, P, S.inner, ev, tally, t_end)
