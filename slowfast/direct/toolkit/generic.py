"""Hooks of the generic kernel: every wall of every table after every event (a template).

Bound by :func:`slowfast.direct.toolkit.compile_kernel` with ``table`` (the table's walls
and functions of the bar position) and ``wall`` (:mod:`.wall_harmonic`,
:mod:`.wall_smooth` or :mod:`.driven_wall`); never imported as itself. Its table record
is :class:`slowfast.direct.toolkit.tables.GenericTable`. The hooks reach the bar only
through the wall's *bar-facing names* (``docs/toolkit.md``).

The bar state ``(Y, V)`` is kept at ``t_ref`` and moved on only when an event needs it.
A path that stays farther than the reach ``A`` from the bar's rest line, or recedes
faster than the bar's top speed, needs no root search; the gap's ``half_width(y_b)`` is
evaluated only between its bounds ``tab.w_lo``, ``tab.w_hi``.
"""

from collections import namedtuple

import table  # slowfast: bind
import wall  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.toolkit import numerics as nm
from slowfast.direct.toolkit import obstacles as ob
from slowfast.direct.toolkit.numerics import INF
from slowfast.direct.toolkit.obstacles import gap
from slowfast.direct.toolkit.records import EV_BAR, EV_GAP, EV_NONE, EV_SEG, Motion

_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")

#: The generic kernel's own state: which side of a two-sided bar the particle is on, and
#: the wall's own per-member state.
State = namedtuple("State", "side ws")
#: The next event: ``dt`` from now, its kind and wall, the bar state at a bar collision
#: (and the wall's extra there, ``hx``), and the bar side the path is on when it enters
#: the bar's span (at ``t_in``).
Event = namedtuple("Event", "dt kind index Yb Vb hx side_new t_in")


@_hook
def setup(tab, run, mem, P):
    """The particle's side of a two-sided bar (+1 above), the wall's state at the start."""
    return State(-1.0 if tab.two and P.y < tab.rest + P.Y else 1.0, wall.own(run))


@_hook
def finish(tab, run, mem, P, S, ev, tally, t_end):
    """Nothing is counted after the last sample."""
    return


@_hook
def energy_at(tab, run, mem, P, S, t_s):
    """``(E_p, pending work)`` at time ``t_s`` of a particle riding a prescribed wall."""
    return wall.ride_energy(S.ws, tab.d, P, t_s, run)


@_hook
def next_event(tab, run, mem, P, S, tally):
    """Earliest of every wall, arc, disk, the gap and the bar (or a sticking episode's event)."""
    t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar = P
    side, ws = S
    rest = tab.rest
    two = tab.two
    A = mem.A
    ev, idx, t_ev, Yb, Vb, hx = EV_NONE, -1, INF, 0.0, 0.0, wall.NO_HIT
    side_new = side
    t_in = INF
    segs = table.segments(tab)
    if not stuck:
        walls = (segs, table.arcs(tab), table.disks(tab))
        t_ev, ev, idx = ob.earliest(walls, x, yp, vx, vy)
        # the bar matters only if the path enters the band |y - rest| <= A, and then
        # only while the particle does not recede faster than the bar can move
        hb0 = yp - rest
        hb1 = hb0 + vy * t_ev if vy != 0.0 else hb0
        reach = not ((hb0 > A and hb1 > A) or (hb0 < -A and hb1 < -A))
        if two and not reach:
            side = 1.0 if hb0 > 0.0 else -1.0  # wherever it is, it is on this side
        if reach and not skip_bar:
            t_in, t_out = nm.bar_range(x, vx, tab.xmin, tab.xmax, t_ev)
            if t_in < t_out:
                h0 = yp + vy * t_in - rest
                if t_in > 0.0 and two:
                    if h0 > A:
                        side_new = 1.0
                    elif h0 < -A:
                        side_new = -1.0
                    else:
                        ws, Yi = wall.y_after(ws, Y, V, t_ref, t, t_in, run)
                        side_new = 1.0 if h0 - Yi >= 0.0 else -1.0
                z0 = side_new * h0
                w = side_new * vy
                z1 = z0 + w * (t_out - t_in) if vy != 0.0 else z0
                if (z0 <= A or z1 <= A) and not (w > 0.0 and vy * vy > mem.E2max):
                    tb, Yb, Vb, hx, it, ws, Y, V, t_ref = wall.search(
                        ws, Y, V, t_ref, t, side_new * (yp - rest), w, -side_new, z0, w,
                        t_in, t_out, mem, run)
                    tally.iters += it
                    if tb < t_ev:
                        t_ev = tb
                        ev = EV_BAR
        if tab.has_gap:
            tg, dx = gap.time(tab.gh, tab.gc, tab.gx, x, yp, vx, vy, t_ev)
            if tg < t_ev and dx >= tab.w_lo:
                closed = dx >= tab.w_hi
                if not closed:
                    ws, Yg = wall.y_after(ws, Y, V, t_ref, t, tg, run)
                    closed = dx >= table.half_width(Yg, tab)
                if closed:
                    t_ev = tg
                    ev = EV_GAP
    else:
        t_ev, ev, idx, it, ws = wall.ride_event(ws, segs, x, vx, Y, V, side, tab, mem, run)
        tally.iters += it
    return (Event(t_ev, ev, idx, Yb, Vb, hx, side_new, t_in),
            Motion(t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar), State(side, ws))


@_hook
def apply(tab, run, mem, P, S, ev, tally):
    """Move to the event, apply it, repair corners and round-off at the bar."""
    t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar = P
    side, ws = S
    rest = tab.rest
    segs = table.segments(tab)
    walls = (segs, table.arcs(tab), table.disks(tab))
    t_ev = ev.dt
    kind = ev.kind
    idx = ev.index
    vy_in = vy
    # ------------------------------------------------ advance to the event
    if tab.two and ev.t_in <= t_ev:
        side = ev.side_new
    t += t_ev
    ws = wall.tick(ws, t_ev, run)
    x += vx * t_ev
    # ------------------------------------------------ apply it
    if stuck:
        Y, V, t_ref, ws = wall.ride_at(ws, Y, V, t_ref, t, kind, vy, mem, run, tally)
        yp = rest + Y
        vy = V
        if kind == EV_SEG:
            tally.wall += 1
        stuck, skip_bar, vx, vy = wall.ride_end(segs, kind, idx, vx, V)
    else:
        yp += vy * t_ev
        if ob.fixed(kind):
            vx, vy = ob.reflect(walls, kind, idx, x, yp, vx, vy, tally)
            skip_bar = False
        elif kind == EV_GAP:
            tally.gap += 1
            yp, vy = gap.reflect(tab.gh, vy)
            skip_bar = False
        elif kind == EV_BAR:
            Y, V, t_ref, vy, hit, stick, ws = wall.collide(ws, t, ev, vy, side, run, tally)
            yp = rest + Y
            tally.bar += hit
            if stick:
                stuck = True
                tally.stick += 1
    if not stuck:
        if ob.near(walls, x, yp, kind, idx):
            x, yp, vx, vy = ob.relocate(walls, x, yp, vx, vy, tally)
        # round-off at the bar's ends may leave the particle a hair behind it
        if tab.xmin <= x <= tab.xmax and side * (yp - rest) <= mem.A:
            known, Y, V, t_ref, ws = wall.bar_now(ws, kind, side, yp - rest, Y, V, t_ref, t,
                                                  mem, run)
            g = side * (yp - rest - Y)
            if known and g < 0.0:
                if -g > tally.max_violation:
                    tally.max_violation = -g
                yp = rest + Y
    return (Motion(t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar),
            State(side, wall.after(ws, kind, vy, vy_in)))
