"""The check hooks: a kernel's own hooks wrapped with the invariant checks (a template).

Bound by :func:`slowfast.direct.stress.runner.checked_run` with ``inner`` (the checked
kernel's hooks module, itself bound to the table if it asks for it) and ``table`` (the
table's module: its walls as constants and the gap's ``half_width``), then into the
toolkit's own event loop (:mod:`slowfast.direct.toolkit.loop`, unchanged): the checking
build is a separate specialisation of the production loop, so the production kernels
carry no check and the checked ones run exactly their production hooks. Never imported
as itself. Its table record is :class:`~slowfast.direct.stress.records.CheckTable`, its
state :class:`~slowfast.direct.stress.records.Shadow` (the kernel's own state inside).

After the kernel's ``next_event``: the flight to the event is propagated independently
through the fixed walls and the bar gap is scanned along it (:func:`.numerics.flight`),
and the first crossing of a gap's line is judged against ``half_width``. After the
kernel's ``apply``: no NaN, time not decreasing (and no stall of zero-time events), the
position against the propagation, inside the walls, on the particle's side of the bar,
and the energy within the bound. Every finding goes to the member's check buffer
``tab.buf`` (:mod:`.records`).
"""

import math

import inner  # slowfast: bind
import table  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.stress import numerics as cn
from slowfast.direct.stress.records import (
    I_AMBIGUOUS,
    I_DRIFT_END,
    I_EVENTS,
    I_FIRST_EVENT,
    I_FIRST_KIND,
    I_FIRST_VALUE,
    I_REFLECTIONS,
    I_SCAN_ITERS,
    I_TRACE_NEXT,
    I_UNRESOLVED,
    I_WORST_BAR,
    I_WORST_DRIFT,
    I_WORST_OUTSIDE,
    I_WORST_POS,
    I_WORST_RATIO,
    I_WORST_THROAT,
    I_ZERO_DT,
    I_ZERO_RUN,
    NF,
    STALL,
    TW,
    V_BAR,
    V_ENERGY,
    V_NAN,
    V_OUTSIDE,
    V_SHADOW,
    V_STALL,
    V_THROAT,
    V_TIME,
    Shadow,
)
from slowfast.direct.toolkit import numerics as nm

_jit = jit(fastmath={"contract"}, error_model="numpy")
_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")

#: most reflections one flight may fold (a ROB leg at m = 1e-9 folds a few thousand)
MAX_REFL = 10_000_000
#: most evaluations of one bar scan
MAX_SCAN = 20_000


@_hook
def walls(tab):
    """The table's wall arrays (read at run time: the check hooks are bound so)."""
    return table.segments(tab), table.arcs(tab), table.disks(tab)


@_jit
def violate(buf, kind, nev, value):
    """Count a violation of ``kind`` at event ``nev``; the first one is kept in full."""
    buf[kind] += 1.0
    if buf[I_FIRST_EVENT] < 0.0:
        buf[I_FIRST_EVENT] = nev
        buf[I_FIRST_KIND] = kind
        buf[I_FIRST_VALUE] = value


@_jit
def worst(buf, i, value):
    if value > buf[i]:
        buf[i] = value


@_jit
def finite(a, b, c, d, e, f, g):
    return (math.isfinite(a) and math.isfinite(b) and math.isfinite(c) and math.isfinite(d)
            and math.isfinite(e) and math.isfinite(f) and math.isfinite(g))


@_hook
def setup(tab, run, mem, P):
    """The kernel's own state, the shadow's start and the initial state's checks."""
    Si = inner.setup(tab.inner, run, mem, P)
    side = 1.0
    side_ok = True
    if tab.two:
        g = P.y - tab.rest - P.Y
        side = 1.0 if g >= 0.0 else -1.0
        side_ok = abs(g) > tab.tol
    dep = cn.outside_depth(*walls(tab), P.x, P.y)
    worst(tab.buf, I_WORST_OUTSIDE, dep)
    if dep > tab.tol:
        violate(tab.buf, V_OUTSIDE, 0.0, dep)
    return Shadow(Si, P.x, P.vx, side, side_ok, P.x, P.y, P.vx, P.vy, False, 0.0, P.t)


@_hook
def next_event(tab, run, mem, P, S, tally):
    """The kernel's next event, and the flight to it checked."""
    ev, P, Si = inner.next_event(tab.inner, run, mem, P, S.inner, tally)
    buf = tab.buf
    dt = ev.dt
    nev = S.nev + 1.0
    d1 = tab.d == 1
    x0 = S.sx if d1 else P.x
    vx0 = S.svx if d1 else P.vx
    side = S.side
    side_ok = S.side_ok
    px = x0
    py = P.y
    pvx = vx0
    pvy = P.vy
    ok = False
    if dt >= 0.0:
        T = min(dt, tab.t_end - P.t)
        if T < 0.0:
            T = 0.0
        kk = run.ks if P.stuck else run.k
        Yt, Vt = nm.advance_bar(P.Y, P.V, kk, P.t - P.t_ref)
        if not P.stuck:
            (px, py, pvx, pvy, side, side_ok, nr, fmin, its, un, amb, tg, xg, ybg,
             capped) = cn.flight(*walls(tab), tab.xmin, tab.xmax,
                                 tab.rest, tab.two, tab.has_gap, tab.gh, tab.gc, tab.gx,
                                 x0, P.y, vx0, P.vy, Yt, Vt, run.k, mem.M2, mem.A, side,
                                 side_ok, T, tab.tol, tab.tol_x, True, MAX_REFL, MAX_SCAN)
            ok = dt == T
            buf[I_REFLECTIONS] += nr
            buf[I_SCAN_ITERS] += its
            buf[I_UNRESOLVED] += un
            buf[I_AMBIGUOUS] += amb
            if fmin < 0.0:
                worst(buf, I_WORST_BAR, -fmin)
                if -fmin > tab.tol:
                    violate(buf, V_BAR, nev, -fmin)
            if tg >= 0.0:
                margin = abs(xg - tab.gc) - table.half_width(ybg, tab)
                if margin > -tab.tol_x:
                    worst(buf, I_WORST_THROAT, margin + tab.tol_x)
                if margin > tab.tol_x:
                    violate(buf, V_THROAT, nev, margin)
            if capped:
                violate(buf, V_SHADOW, nev, float(nr))
        elif d1:  # riding the bar: only the horizontal motion, for the shadow's x
            (px, _, pvx, _, _, _, nr, _, _, _, _, _, _, _,
             _) = cn.flight(*walls(tab), tab.xmin, tab.xmax,
                            tab.rest, tab.two, tab.has_gap, tab.gh, tab.gc, tab.gx,
                            x0, P.y, vx0, 0.0, Yt, Vt, run.k, mem.M2, mem.A, side,
                            side_ok, T, tab.tol, tab.tol_x, False, MAX_REFL, MAX_SCAN)
            buf[I_REFLECTIONS] += nr
    return ev, P, Shadow(Si, S.sx, S.svx, side, side_ok, px, py, pvx, pvy, ok, S.nev,
                         S.t_prev)


@_hook
def apply(tab, run, mem, P, S, ev, tally):
    """The kernel's event, then the checks at the event point."""
    P2, Si = inner.apply(tab.inner, run, mem, P, S.inner, ev, tally)
    buf = tab.buf
    nev = S.nev + 1.0
    d1 = tab.d == 1
    dt = ev.dt
    # ------------------------------------------------ time
    if not (dt >= 0.0) or P2.t < S.t_prev:
        violate(buf, V_TIME, nev, dt)
    if dt == 0.0:
        buf[I_ZERO_DT] += 1.0
        buf[I_ZERO_RUN] += 1.0
        if buf[I_ZERO_RUN] == STALL + 1:
            violate(buf, V_STALL, nev, buf[I_ZERO_RUN])
    else:
        buf[I_ZERO_RUN] = 0.0
    # ------------------------------------------------ NaN
    x = S.px if d1 else P2.x
    vx = S.pvx if d1 else P2.vx
    if not finite(P2.t, P2.Y, P2.V, P2.y, P2.vy, x, vx):
        violate(buf, V_NAN, nev, 0.0)
    # ------------------------------------------------ the independent propagation
    if S.ok:
        err = abs(P2.y - S.py)
        if not d1:
            err = max(err, abs(P2.x - S.px))
        worst(buf, I_WORST_POS, err)
        if not (err <= tab.tol_pos):
            violate(buf, V_SHADOW, nev, err)
    # ------------------------------------------------ inside the walls
    dep = cn.outside_depth(*walls(tab), x, P2.y)
    worst(buf, I_WORST_OUTSIDE, dep)
    if not (dep <= tab.tol):
        violate(buf, V_OUTSIDE, nev, dep)
    # ------------------------------------------------ the bar
    kk = run.ks if P2.stuck else run.k
    Yt, Vt = nm.advance_bar(P2.Y, P2.V, kk, P2.t - P2.t_ref)
    side = S.side
    side_ok = S.side_ok
    if tab.xmin + tab.tol_x <= x <= tab.xmax - tab.tol_x and not P2.stuck:
        g = P2.y - tab.rest - Yt
        if tab.two and not side_ok:
            if abs(g) > tab.tol:
                side = 1.0 if g > 0.0 else -1.0
                side_ok = True
            elif P2.vy != Vt:  # on the bar: the side it moves away to
                side = 1.0 if P2.vy > Vt else -1.0
                side_ok = True
        if side_ok or not tab.two:
            gs = side * g if tab.two else g
            if gs < 0.0:
                worst(buf, I_WORST_BAR, -gs)
                if -gs > tab.tol:
                    violate(buf, V_BAR, nev, -gs)
    # ------------------------------------------------ energy
    vyE = Vt if P2.stuck else P2.vy
    E, _ = nm.energy(Yt, Vt, P2.vx, vyE, run.k, run.m, tab.d)
    rel = abs(E - mem.E0) / mem.E0
    ratio = rel / (tab.e0 + tab.e1 * math.sqrt(nev))
    worst(buf, I_WORST_DRIFT, rel)
    worst(buf, I_WORST_RATIO, ratio)
    if not (ratio <= 1.0):
        violate(buf, V_ENERGY, nev, rel)
    buf[I_DRIFT_END] = (E - mem.E0) / mem.E0
    buf[I_EVENTS] = nev
    # ------------------------------------------------ the trace ring
    if tab.trace > 0:
        j = int(buf[I_TRACE_NEXT])
        b = NF + TW * (j % tab.trace)
        buf[b] = nev
        buf[b + 1] = P2.t
        buf[b + 2] = x
        buf[b + 3] = P2.y
        buf[b + 4] = vx
        buf[b + 5] = P2.vy
        buf[b + 6] = Yt
        buf[b + 7] = Vt
        buf[b + 8] = tally.bar
        buf[b + 9] = tally.wall
        buf[b + 10] = tally.arc
        buf[b + 11] = tally.gap
        buf[b + 12] = tally.stick
        buf[b + 13] = 1.0 if P2.stuck else 0.0
        buf[I_TRACE_NEXT] = j + 1
    # ------------------------------------------------ a velocity change needs a wall
    if S.ok and not P2.stuck:
        changed = P2.vy != S.pvy or ((not d1) and P2.vx != S.pvx)
        at_bar = (tab.xmin - tab.tol_x <= x <= tab.xmax + tab.tol_x
                  and abs(P2.y - tab.rest - Yt) <= tab.tol)
        if changed and not at_bar:
            at_gap = tab.has_gap and abs(P2.y - tab.gh) <= tab.tol and \
                abs(x - tab.gc) >= table.half_width(Yt, tab) - tab.tol_x
            if not at_gap:
                wd = cn.wall_distance(*walls(tab), x, P2.y)
                if not (wd <= tab.tol_pos):
                    violate(buf, V_SHADOW, nev, wd)
    # ------------------------------------------------ the shadow follows the kernel
    sx = S.px if d1 else P2.x
    svx = S.pvx if d1 else P2.vx
    return P2, Shadow(Si, sx, svx, side, side_ok, sx, P2.y, svx, P2.vy, False, nev, P2.t)


@_hook
def finish(tab, run, mem, P, S, ev, tally, t_end):
    """The kernel's own last stretch."""
    inner.finish(tab.inner, run, mem, P, S.inner, ev, tally, t_end)
