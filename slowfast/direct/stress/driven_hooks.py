"""The driven check hooks: a driven kernel's own hooks wrapped with the invariant checks
(a template, never imported as itself).

Bound by :func:`slowfast.direct.stress.runner.checked_run_driven` with ``inner`` (the
checked kernel's hooks), ``table`` (read at run time) and ``wall`` (the motion's
numerics), then into the event loop (:mod:`slowfast.direct.toolkit.loop`). Record:
:class:`~slowfast.direct.stress.records.DrivenCheckTable`; state:
:class:`~slowfast.direct.stress.records.DrivenShadow`.

The checks are the springy ones (:mod:`.checks`) with the bar where the motion puts it,
evaluated at the check's own phase time (not from the kernel's wall cache). The
independent propagation follows a harmonic wall ``y'' = -k (y - a)`` as a springy bar
about ``rest + a``; the runner refuses other motions. The energy check is the
bookkeeping ``E_p - E_p(0) - W`` (``W`` the work booked) relative to the largest ``E_p``
so far, within ``e0 + e1 sqrt(n)`` roundings.
"""

import inner  # slowfast: bind
import table  # slowfast: bind
import wall  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.stress import checks as ck
from slowfast.direct.stress.records import DrivenShadow
from slowfast.direct.toolkit.numerics import particle_energy

_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")


@_hook
def walls(tab):
    """The table's wall arrays (read at run time)."""
    return table.segments(tab), table.arcs(tab), table.disks(tab)


@_hook
def wall_at(tau, run):
    """The wall's ``(y, y')`` at phase time ``tau``, from the motion itself."""
    Y, V, _, _ = wall.exact(tau, run)
    return Y, V


@_hook
def setup(tab, run, mem, P):
    """The kernel's own state, the shadow's start and the initial state's checks."""
    Si = inner.setup(tab.inner, run, mem, P)
    segs, arcs, disks = walls(tab)
    Y, _ = wall_at(0.0, run)
    side, side_ok = ck.initial_side(tab.buf, segs, arcs, disks, tab, P.x, P.y, Y)
    return DrivenShadow(Si, P.x, P.vx, side, side_ok, P.x, P.y, P.vx, P.vy, False, 0.0, P.t,
                        0.0, mem.E0)


@_hook
def next_event(tab, run, mem, P, S, tally):
    """The kernel's next event, and the flight to it checked."""
    ev, P, Si = inner.next_event(tab.inner, run, mem, P, S.inner, tally)
    segs, arcs, disks = walls(tab)
    Y, V = wall_at(S.tau, run)
    px, py, pvx, pvy, side, side_ok, ok, tg, xg, ybg = ck.flight_to_event(
        tab.buf, segs, arcs, disks, tab, P, S, ev.dt, Y - tab.wa, V, tab.wk, tab.wM2,
        tab.wamp, tab.rest + tab.wa)
    if tg >= 0.0:
        ck.check_throat(tab.buf, tab, S.nev + 1.0, xg, table.half_width(ybg + tab.wa, tab))
    return ev, P, DrivenShadow(Si, S.sx, S.svx, side, side_ok, px, py, pvx, pvy, ok, S.nev,
                               S.t_prev, S.tau, S.Emax)


@_hook
def apply(tab, run, mem, P, S, ev, tally):
    """The kernel's event, then the checks at the event point."""
    P2, Si = inner.apply(tab.inner, run, mem, P, S.inner, ev, tally)
    segs, arcs, disks = walls(tab)
    tau = wall.phase(S.tau, ev.dt, run.period)
    Y, V = wall_at(tau, run)
    w = table.half_width(Y, tab) if tab.has_gap else 0.0
    nev, x, vx, side, side_ok = ck.at_event(tab.buf, segs, arcs, disks, tab, P2, S, ev.dt, Y,
                                            V, w, tally)
    E = particle_energy(P2.vx, P2.vy, tab.d)
    Emax = max(S.Emax, E)
    ck.check_energy(tab.buf, tab, nev, (E - mem.E0 - tally.work) / max(Emax, 1e-300))
    return P2, DrivenShadow(Si, x, vx, side, side_ok, x, P2.y, vx, P2.vy, False, nev, P2.t,
                            tau, Emax)


@_hook
def finish(tab, run, mem, P, S, ev, tally, t_end):
    """The kernel's own last stretch."""
    inner.finish(tab.inner, run, mem, P, S.inner, ev, tally, t_end)


@_hook
def energy_at(tab, run, mem, P, S, t_s):
    return inner.energy_at(tab.inner, run, mem, P, S.inner, t_s)
