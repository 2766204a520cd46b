"""Hooks of the generic driven kernel: any table, its bar moved as prescribed (a template).

Bound by :func:`slowfast.direct.toolkit.driven.compile_driven` with ``table`` (the
table's walls and gap function, :func:`slowfast.direct.toolkit.table_module`) and
``wall`` (the motion's numerics, :func:`slowfast.direct.toolkit.driven.wall_module`),
then into :mod:`slowfast.direct.toolkit.driven_loop`; never imported as itself. Its
table record is :class:`slowfast.direct.toolkit.driven.DrivenTable`.

The springy generic kernel's event search (:mod:`slowfast.direct.toolkit.generic`)
with the wall's motion prescribed: every wall, arc and disk after every event; the
bar only if the path enters the band ``|y - rest| <= A`` within the bar's span and the
particle does not recede faster than the wall's top speed; the search starts where the
path enters that band; the gap's opening ``half_width(y(t))`` is evaluated only when the
crossing point lies between its smallest and largest value over the motion
(``tab.w_lo``, ``tab.w_hi``). ``P.t_ref`` is the phase time of the cached wall state
``(P.Y, P.V)``; the state ``S`` keeps the current phase time.
"""

from collections import namedtuple

import table  # slowfast: bind
import wall  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.toolkit import numerics as nm
from slowfast.direct.toolkit.numerics import INF, NEAR
from slowfast.direct.toolkit.records import (
    EV_ARC,
    EV_BAR,
    EV_DISK,
    EV_GAP,
    EV_NONE,
    EV_SEG,
    EV_SEP,
    Motion,
)

_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")

#: Per member: the particle's side of a two-sided bar, the current phase time, the
#: time before which no bar search is needed after a separation, and the wall cache
#: (:mod:`slowfast.direct.toolkit.driven_wall`).
State = namedtuple("State", "side tau t_free wc")
#: The next event: ``dt``, kind, wall; the wall's state at a bar collision (``y, y', y''``,
#: ``A2`` known to ``eA``); the side the path is on when it enters the bar's span at ``t_in``.
Event = namedtuple("Event", "dt kind index Yb Vb Ab eA side_new t_in")


@_hook
def setup(tab, run, mem, P):
    """The particle's side of a two-sided bar (+1 above); phase time 0."""
    return State(-1.0 if tab.two and P.y < tab.rest + P.Y else 1.0, 0.0, -INF,
                 wall.start(0.0, run))


@_hook
def finish(tab, run, mem, P, S, ev, tally, t_end):
    """Nothing is counted after the last sample."""
    return


@_hook
def energy_at(tab, run, mem, P, S, t_s):
    """``(E_p, pending work)`` at time ``t_s`` of a particle riding the wall."""
    return wall.stuck_energy(tab.d, P.vx, P.vy, wall.phase(S.tau, t_s - P.t, run.period),
                             run)


@_hook
def energy_changes(tab, P, ev):
    """Every event: a reflection off a fixed wall rounds ``|v|^2``."""
    return True


@_hook
def next_event(tab, run, mem, P, S, tally):
    """Earliest of every wall, arc, disk, the gap and the bar (or a ride's event)."""
    t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar = P
    side, tau, t_free, wc = S
    rest = tab.rest
    two = tab.two
    A = mem.A
    ev, idx, t_ev = EV_NONE, -1, INF
    Yb, Vb, Ab, eA = 0.0, 0.0, 0.0, 0.0
    side_new = side
    t_in = INF
    segs = table.segments(tab)
    if not stuck:
        arcs = table.arcs(tab)
        disks = table.disks(tab)
        for s_i in range(segs.shape[0]):
            ts = nm.seg_time(segs, s_i, x, yp, vx, vy)
            if ts < t_ev:
                t_ev = ts
                ev = EV_SEG
                idx = s_i
        for a_j in range(arcs.shape[0]):
            ta = nm.arc_time(arcs, a_j, x, yp, vx, vy)
            if ta < t_ev:
                t_ev = ta
                ev = EV_ARC
                idx = a_j
        for d_j in range(disks.shape[0]):
            td = nm.disk_time(disks, d_j, x, yp, vx, vy)
            if td < t_ev:
                t_ev = td
                ev = EV_DISK
                idx = d_j
        hb0 = yp - rest
        hb1 = hb0 + vy * t_ev if vy != 0.0 else hb0
        reach = not ((hb0 > A and hb1 > A) or (hb0 < -A and hb1 < -A))
        if two and not reach:
            side = 1.0 if hb0 > 0.0 else -1.0
        if reach:
            t_in, t_out = nm.bar_range(x, vx, tab.xmin, tab.xmax, t_ev)
            if t_in < t_out:
                h0 = yp + vy * t_in - rest
                if t_in > 0.0 and two:
                    if h0 > A:
                        side_new = 1.0
                    elif h0 < -A:
                        side_new = -1.0
                    else:
                        wc, Yi = wall.y_at(wc, wall.phase(tau, t_in, run.period), run)
                        side_new = 1.0 if h0 - Yi >= 0.0 else -1.0
                z0 = side_new * h0
                w = side_new * vy
                z1 = z0 + w * (t_out - t_in)
                if (z0 <= A or z1 <= A) and not (w > 0.0 and vy * vy > mem.E2max):
                    s0 = t_in
                    if z0 > A and w < 0.0:
                        s0 = t_in + (z0 - A) / (-w)  # where the path enters the band
                    if t_free - t > s0:
                        s0 = t_free - t
                    if s0 < t_out:
                        # (the one search per event: inlined)
                        tb, Yb, Vb, Ab, eA, it, wc = wall.first_root_inline(
                            side_new * (yp - rest), side_new * vy, -side_new, tau, s0, t_out,
                            False, 0.0, 0.0, 0.0, 0.0, wc, run)
                        tally.iters += it
                        if tb < t_ev:
                            t_ev = tb
                            ev = EV_BAR
        if tab.has_gap and vy != 0.0:
            tg = (tab.gh - yp) / vy
            if tg > 0.0 and tg < t_ev:
                dx = abs(x + vx * tg - tab.gc)
                if dx <= tab.gx and dx >= tab.w_lo:
                    closed = dx >= tab.w_hi
                    if not closed:
                        wc, Yg = wall.y_at(wc, wall.phase(tau, tg, run.period), run)
                        closed = dx >= table.half_width(Yg, tab)
                    if closed:
                        t_ev = tg
                        ev = EV_GAP
    else:
        t_ev, ev, idx, it, wc = wall.stick_event(segs, x, vx, tau, rest, tab.xmin,
                                                 tab.xmax, side, wc, run)
        tally.iters += it
    return (Event(t_ev, ev, idx, Yb, Vb, Ab, eA, side_new, t_in),
            Motion(t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar),
            State(side, tau, t_free, wc))


@_hook
def apply(tab, run, mem, P, S, ev, tally):
    """Move to the event, apply it, repair corners and round-off at the bar."""
    t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar = P
    side, tau, t_free, wc = S
    rest = tab.rest
    segs = table.segments(tab)
    arcs = table.arcs(tab)
    disks = table.disks(tab)
    t_ev = ev.dt
    kind = ev.kind
    idx = ev.index
    vy_in = vy
    # ------------------------------------------------ advance to the event
    if tab.two and ev.t_in <= t_ev:
        side = ev.side_new
    t += t_ev
    tau = wall.phase(tau, t_ev, run.period)
    x += vx * t_ev
    if stuck:
        Y, V, A2, J3 = wall.exact(tau, run)
        t_ref = tau
        yp = rest + Y
        tally.work += 0.5 * (V * V - vy * vy)
        vy = V
        if kind == EV_SEG:
            tally.wall += 1
        elif kind == EV_SEP:
            t_free = t + wall.free_time(J3, mem.M4)
        stuck, vx, vy = wall.stick_end(segs, kind, idx, vx, V)
    else:
        yp += vy * t_ev
        if kind == EV_SEG:
            tally.wall += 1
            vx, vy = nm.reflect_seg(segs, idx, vx, vy)
        elif kind == EV_ARC:
            tally.arc += 1
            vx, vy = nm.reflect_arc(arcs, idx, x, yp, vx, vy)
        elif kind == EV_DISK:
            tally.arc += 1  # disks count as circular walls
            vx, vy = nm.reflect_disk(disks, idx, x, yp, vx, vy)
        elif kind == EV_GAP:
            tally.gap += 1
            yp = tab.gh
            vy = -vy
        elif kind == EV_BAR:
            Y = ev.Yb
            V = ev.Vb
            t_ref = tau
            yp = rest + Y
            wc = wall.hop(wc, tau, Y, V, run)
            vy, work, hit, stick = wall.hit(vy, V, ev.Ab, side, run.stick_dt)
            tally.work += work
            tally.bar += hit
            if stick:
                stuck = True
                tally.stick += 1
    if not stuck:
        skip_seg = idx if kind == EV_SEG else -1
        skip_arc = idx if kind == EV_ARC else -1
        skip_disk = idx if kind == EV_DISK else -1
        if nm.near_wall(segs, arcs, disks, x, yp, skip_seg, skip_arc, skip_disk):
            x, yp, vx, vy, vl, nw, na = nm.relocate(segs, arcs, disks, x, yp, vx, vy)
            tally.wall += nw
            tally.arc += na
            if vl > tally.max_violation:
                tally.max_violation = vl
        # round-off at the bar's ends may leave the particle a hair behind it; the cached
        # wall state bounds the gap unless the wall may have moved that far
        if kind != EV_BAR and tab.xmin <= x <= tab.xmax and side * (yp - rest) <= mem.A \
                and not (tau >= t_ref
                         and side * (yp - rest - Y) > mem.vmax * (tau - t_ref) + NEAR):
            wc, Y, V, _, _ = wall.at(wc, tau, run)
            t_ref = tau
            g = side * (yp - rest - Y)
            if g < 0.0:
                if -g > tally.max_violation:
                    tally.max_violation = -g
                yp = rest + Y
    if kind != EV_SEP and vy != vy_in:
        # free_time bounds the gap for the velocity the particle left the wall with only
        # (a disk sent one back down before it: seed 20, sinai case 14)
        t_free = -INF
    return (Motion(t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar),
            State(side, tau, t_free, wc))
