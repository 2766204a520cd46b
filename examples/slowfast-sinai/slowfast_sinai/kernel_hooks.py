"""Hooks of the ``"box-disk"`` kernel (a toolkit template; see :mod:`slowfast_sinai.kernel`).

Bound by :func:`slowfast.direct.toolkit.compile_kernel` with the table's module
(``table.segments(tab)``, ``table.arcs(tab)``, ``table.disks(tab)``: the walls) and then into
the toolkit's event loop; never imported as itself, so its imports are absolute.
"""

import math
from collections import namedtuple

import table  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct import toolkit as tk
from slowfast.direct.toolkit import EV_BAR, EV_DISK, EV_NONE, EV_SEG, INF, Motion
from slowfast.direct.toolkit import obstacles as ob
from slowfast.direct.toolkit.numerics import to_event
from slowfast.direct.toolkit.obstacles import disk

_jit = jit(fastmath={"contract"}, error_model="numpy")
_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")

CORNER = 1e-12  # within this of a second wall, the toolkit's repair runs
#: which wall an ``EV_SEG`` event is
LEFT, RIGHT, CEILING = 0, 1, 2

#: Per member: a bound of the bar's speed (for the round-off check at the bar).
State = namedtuple("State", "vbar")
#: The next event: time, kind, wall (``LEFT``/``RIGHT``/``CEILING``, or a segment index in
#: a sticking episode) and the bar's state at a bar collision.
Event = namedtuple("Event", "dt kind index Yb Vb")


@_hook
def setup(tab, run, mem, P):
    """The bar's top speed, from the member's energy."""
    return State(0.0 if run.frozen else math.sqrt(mem.E2max))


@_hook
def finish(tab, run, mem, P, S, ev, tally, t_end):
    """Nothing is counted after the last sample."""
    return


@_hook
def next_event(tab, run, mem, P, S, tally):
    """The first of: a side wall or the ceiling, the disk, the bar."""
    t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar = P
    if stuck:
        t_ev, kind, idx, it = tk.sticking_event(table.segments(tab), x, vx, Y, V, run.ks, tab.rest,
                                                tab.xl, tab.xr, mem.M2, mem.M3)
        tally.iters += it
        return Event(t_ev, kind, idx, 0.0, 0.0), P, S
    t_ev, kind, idx = INF, EV_NONE, -1
    # a particle a hair outside a wall meets it at once (never later)
    if vx > 0.0:
        t_ev, kind, idx = max(0.0, (tab.xr - x) / vx), EV_SEG, RIGHT
    elif vx < 0.0:
        t_ev, kind, idx = max(0.0, (tab.xl - x) / vx), EV_SEG, LEFT
    if vy > 0.0:
        ty = max(0.0, (tab.top - yp) / vy)
        if ty < t_ev:
            t_ev, kind, idx = ty, EV_SEG, CEILING
    td = disk.time(table.disks(tab), 0, x, yp, vx, vy)
    if td < t_ev:
        t_ev, kind, idx = td, EV_DISK, 0
    Yb = 0.0
    Vb = 0.0
    z0 = yp - tab.rest
    z_low = z0 if vy >= 0.0 else (z0 + vy * t_ev if t_ev < INF else -INF)  # path's lowest
    if not skip_bar and z_low <= mem.A and not (vy > 0.0 and vy * vy > mem.E2max):
        if t_ref != t:
            Y, V = tk.advance_bar(Y, V, run.k, t - t_ref)
            t_ref = t
        tb, Yb, Vb, it = tk.first_root_b(z0, vy, -1.0, Y, V, run.k, mem.M2, mem.M3, 0.0, t_ev)
        tally.iters += it
        if tb < t_ev:
            t_ev, kind = tb, EV_BAR
    return (Event(t_ev, kind, idx, Yb, Vb),
            Motion(t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar), S)


@_hook
def apply(tab, run, mem, P, S, ev, tally):
    """Move to the event and apply it; repair corners and round-off at the bar."""
    k = run.k
    rest = tab.rest
    kind = ev.kind
    t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar = to_event(P, ev.dt, kind == EV_BAR, ev.Yb,
                                                              ev.Vb, rest, run.ks)
    repair = False
    if stuck:
        if kind == EV_SEG:
            tally.wall += 1
        stuck, skip_bar, vx, vy = tk.sticking_end(table.segments(tab), kind, ev.index, vx, V)
        repair = not stuck
    elif kind == EV_SEG:
        tally.wall += 1
        skip_bar = False
        if ev.index == CEILING:
            yp = tab.top
            vy = -vy
        else:
            x = tab.xr if ev.index == RIGHT else tab.xl
            vx = -vx
    elif kind == EV_DISK:
        tally.disk += 1
        vx, vy = disk.reflect(table.disks(tab), 0, x, yp, vx, vy)
        skip_bar = False
    elif kind == EV_BAR:
        yp = rest + Y
        vy, V, hit, stick = tk.bar_hit(vy, V, Y, 1.0, k, run.m, run.cm, run.stick_dt,
                                       run.frozen)
        tally.bar += hit
        if stick:
            stuck = True
            tally.stick += 1
    near_side = x - tab.xl < CORNER or tab.xr - x < CORNER
    if not stuck and near_side and (repair or kind == EV_BAR or tab.top - yp < CORNER):
        x, yp, vx, vy = ob.relocate((table.segments(tab), table.arcs(tab), table.disks(tab)),
                                    x, yp, vx, vy, tally)
    if not stuck and yp - rest - Y <= S.vbar * (t - t_ref) + CORNER:
        # round-off at the bar's ends may leave the particle a hair below it
        if t_ref != t:
            Y, V = tk.advance_bar(Y, V, k, t - t_ref)
            t_ref = t
        g = yp - rest - Y
        if g < 0.0:
            if -g > tally.max_violation:
                tally.max_violation = -g
            yp = rest + Y
    return Motion(t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar), S


