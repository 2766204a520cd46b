"""Hooks of the stem-and-cap kernel (a toolkit template; see :mod:`slowfast_stadium.kernel`).

Bound by :func:`slowfast.direct.toolkit.compile_kernel` with the table's module
(its walls and ``table.half_width``, the throat) and then into the toolkit's event loop; never
imported as itself. Its table record is :class:`slowfast_stadium.kernel.StemCapTable`.
"""

import math
from collections import namedtuple

import table  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct import toolkit as tk
from slowfast.direct.toolkit import EV_ARC, EV_BAR, EV_GAP, EV_NONE, EV_SEG, INF, Motion
from slowfast.direct.toolkit import obstacles as ob
from slowfast.direct.toolkit.numerics import to_event
from slowfast.direct.toolkit.obstacles import arc, segment
from slowfast_stadium.arc import CREEPING, arc_exit, creep_inside

_jit = jit(fastmath={"contract"}, error_model="numpy")
_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")

CORNER = 1e-12  # within this of a corner, the generic repair runs

#: Per member: in the cap (else the stem), ``|v|^2`` and its reciprocal (they change
#: only at the bar), and a bound of the bar's speed.
State = namedtuple("State", "cap a inv_a vbar")
#: The next event, its wall, the bar state at a bar collision, and whether the path
#: crosses the open diameter on the way (into the other piece).
Event = namedtuple("Event", "dt kind index Yb Vb crossed")



@_jit
def throat_closed(tab, has_gap, dx, Y, V, k, dt):
    """Is the diameter a wall at offset ``dx`` from the gap's centre, ``dt`` after ``t_ref``?"""
    if not has_gap:
        return False
    Yl, _ = tk.advance_bar(Y, V, k, dt)
    return abs(dx) >= table.half_width(Yl, tab)


@_hook
def stem_event(tab, x, yp, vx, vy, Y, V, t, t_ref, k, mem, skip_bar, t_from, t_until):
    """First stem boundary event in ``[t_from, t_until)``: a wall or the bar.

    Returns ``(t, EV_SEG | EV_BAR | EV_NONE, wall, Y_b, V_b, Y, V, t_ref, iterations)``:
    the bar state at a bar collision, and the bar state carried to ``t`` if the search
    needed it. The bar is searched only if the path comes within its reach ``A`` of
    the rest line and it can meet the particle (the particle moves down, or is slow
    enough to be caught).
    """
    segs = table.segments(tab)
    w0 = tab.w0
    w1 = tab.w1
    tw = segment.time(segs, w0, x, yp, vx, vy)
    iw = w0
    tw1 = segment.time(segs, w1, x, yp, vx, vy)
    if tw1 < tw:
        tw = tw1
        iw = w1
    t_lim = min(tw, t_until)
    ev = EV_SEG if tw < t_until else EV_NONE
    t_ev = tw if tw < t_until else INF
    Yb = 0.0
    Vb = 0.0
    it = 0
    z0 = yp - tab.rest
    z_low = z0 if vy >= 0.0 else (z0 + vy * t_lim if t_lim < INF else -INF)  # path's lowest
    if not skip_bar and z_low <= mem.A and not (vy > 0.0 and vy * vy > mem.E2max):
        if t_ref != t:
            Y, V = tk.advance_bar(Y, V, k, t - t_ref)
            t_ref = t
        tb, Yb, Vb, it = tk.first_root_b(z0, vy, -1.0, Y, V, k, mem.M2, mem.M3, t_from, t_lim)
        if tb < t_ev:
            t_ev = tb
            ev = EV_BAR
    return t_ev, ev, iw, Yb, Vb, Y, V, t_ref, it


@_hook
def setup(tab, run, mem, P):
    """Which piece the particle starts in; ``|v|^2`` and the bar's top speed."""
    a = P.vx * P.vx + P.vy * P.vy
    inv_a = 1.0 / a if a > 0.0 else 0.0
    cap = P.y > tab.cy or (P.y == tab.cy and P.vy > 0.0)
    vbar = 0.0 if run.frozen else math.sqrt(mem.E2max)
    return State(cap, a, inv_a, vbar)


@_hook
def finish(tab, run, mem, P, S, ev, tally, t_end):
    """Nothing is counted after the last sample."""
    return


@_hook
def next_event(tab, run, mem, P, S, tally):
    """The boundary of the piece the particle is in, straight on through the open throat."""
    t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar = P
    cap, a, inv_a, vbar = S
    k = run.k
    cx, cy, r2, gc, has_gap = tab.cx, tab.cy, tab.r * tab.r, tab.gc, tab.has_gap
    ev, idx, t_ev, Yb, Vb = EV_NONE, -1, INF, 0.0, 0.0
    crossed = False
    stem = False  # the stem's boundary is searched in [t_from, t_until) (one call site)
    t_from, t_until = 0.0, INF
    if stuck:
        t_ev, ev, idx, it = tk.sticking_event(table.segments(tab), x, vx, Y, V, run.ks, tab.rest,
                                              tab.xmin, tab.xmax, mem.M2, mem.M3)
        tally.iters += it
    elif a > 0.0 or not cap:  # (at rest in the cap nothing can reach the particle)
        tl = INF  # reaching the diameter
        if cap != (vy > 0.0) and vy != 0.0:
            tl = max(0.0, (cy - yp) / vy)
        if cap:
            ta = arc_exit(x - cx, yp - cy, vx, vy, a, inv_a, r2)
            if ta == INF:
                # on the arc (or a hair outside) and moving out: a particle creeping along
                # it, its angle lost to round-off, meets the arc now (CREEPING: apply puts
                # it back inside), not after a flight outside the cap
                ta = 0.0
                idx = CREEPING
            if ta <= tl:
                t_ev = ta
                ev = EV_ARC
            elif throat_closed(tab, has_gap, x + vx * tl - gc, Y, V, k, t + tl - t_ref):
                t_ev = tl
                ev = EV_GAP
            else:  # down through the throat: the stem's boundary, from the diameter on
                crossed = True
                stem, t_from = True, tl
        else:
            stem, t_until = True, tl
        if stem:
            t_ev, ev, idx, Yb, Vb, Y, V, t_ref, it = stem_event(
                tab, x, yp, vx, vy, Y, V, t, t_ref, k, mem, skip_bar, t_from, t_until)
            tally.iters += it
        if not cap and ev == EV_NONE and tl < INF:
            if throat_closed(tab, has_gap, x + vx * tl - gc, Y, V, k, t + tl - t_ref):
                t_ev = tl
                ev = EV_GAP
            else:  # up through the throat: straight on to the arc
                crossed = True
                ta = arc_exit(x - cx, yp - cy, vx, vy, a, inv_a, r2)
                if ta == INF:
                    # through the diameter at its very end, already on the arc and
                    # moving out: it meets the arc there, as a creeping particle does
                    ta = tl
                    idx = CREEPING
                t_ev = max(tl, ta)
                ev = EV_ARC
    return (Event(t_ev, ev, idx, Yb, Vb, crossed),
            Motion(t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar), S)


@_hook
def apply(tab, run, mem, P, S, ev, tally):
    """Move to the event, apply it; repair only at the corners this shape has."""
    cap, a, inv_a, vbar = S
    segs = table.segments(tab)
    cx, cy, rest = tab.cx, tab.cy, tab.rest
    k = run.k
    kind = ev.kind
    idx = ev.index
    t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar = to_event(P, ev.dt, kind == EV_BAR, ev.Yb,
                                                              ev.Vb, rest, run.ks)
    if ev.crossed:
        cap = not cap
    # ------------------------------------------------ apply it
    repair = False
    if stuck:
        if kind == EV_SEG:
            tally.wall += 1
        stuck, skip_bar, vx, vy = tk.sticking_end(segs, kind, idx, vx, V)
        repair = not stuck
        a = vx * vx + vy * vy
        inv_a = 1.0 / a if a > 0.0 else 0.0
    elif kind == EV_SEG:
        tally.wall += 1
        vx, vy = segment.reflect(segs, idx, x, yp, vx, vy)
        skip_bar = False
        repair = yp - cy > -CORNER  # the wall's top end: the diameter and the arc
    elif kind == EV_ARC:
        tally.arc += 1
        if idx == CREEPING:
            x, yp = creep_inside(x, yp, cx, cy, tab.r)
        vx, vy = arc.reflect(table.arcs(tab), 0, x, yp, vx, vy)
        skip_bar = False
        repair = yp - cy < CORNER
    elif kind == EV_GAP:
        tally.gap += 1
        yp = cy
        vy = -vy
        skip_bar = False
        repair = abs(x - cx) > tab.r * (1.0 - CORNER)
    elif kind == EV_BAR:
        yp = rest + Y
        vy, V, hit, stick = tk.bar_hit(vy, V, Y, 1.0, k, run.m, run.cm, run.stick_dt,
                                       run.frozen)
        tally.bar += hit
        if stick:
            stuck = True
            tally.stick += 1
        a = vx * vx + vy * vy
        inv_a = 1.0 / a if a > 0.0 else 0.0
        # the bar's ends on the walls
        for s_i in (tab.w0, tab.w1):
            dist = segs[s_i].nx * (x - segs[s_i].ax) + segs[s_i].ny * (yp - segs[s_i].ay)
            repair = repair or dist < CORNER
    if repair and not stuck:
        x, yp, vx, vy = ob.relocate((segs, table.arcs(tab), table.disks(tab)), x, yp, vx, vy,
                                    tally)
        if abs(yp - cy) > CORNER:  # at the diameter the piece stays what it was
            cap = yp > cy
        a = vx * vx + vy * vy
        inv_a = 1.0 / a if a > 0.0 else 0.0
    if not stuck and not cap and yp - rest - Y <= vbar * (t - t_ref) + CORNER:
        # round-off at the bar's ends may leave the particle a hair below it
        if t_ref != t:
            Y, V = tk.advance_bar(Y, V, k, t - t_ref)
            t_ref = t
        g = yp - rest - Y
        if g < 0.0:
            if -g > tally.max_violation:
                tally.max_violation = -g
            yp = rest + Y
    return Motion(t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar), State(cap, a, inv_a, vbar)
